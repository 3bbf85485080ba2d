//! The linear (P1, constant-strain) triangle in plane elasticity, and the per-node stencil it
//! assembles to on the equilateral lattice.
//!
//! Shape-function gradients of a triangle with CCW vertices x₀, x₁, x₂ and area A (mm²):
//! `∇N_i = (y_j − y_k, x_k − x_j) / (2A)` for (i, j, k) cyclic (1/mm). With the 2D Lamé
//! constants λ, µ and the rotation modulus η (kN/mm, unit thickness included) the energy
//! `A(½λ(tr ε)² + µ ε:ε + ½η w²)`, w = ∂_x u_y − ∂_y u_x, gives the 2×2 blocks
//! ```text
//! K_ij^{ab} = A [ λ ∂_a N_i ∂_b N_j + µ ( δ_ab ∇N_i·∇N_j + ∂_b N_i ∂_a N_j ) + η c_i^a c_j^b ]
//! ```
//! (kN/mm) with c_i = (−∂_y N_i, ∂_x N_i), so that w = Σ_i c_i·u_i. η = 0 is plane elasticity.
//!
//! # The two continua of the lattice ([`Continuum`])
//! Cauchy–Born on the three bond directions n (cell area √3 d²/2): the normal springs store
//! (Kn/√3)Σ(n·εn)² and the shear springs (Ks/√3)(3/2 |∇u − θ·J|² − Σ(n·εn)²) per unit area,
//! with Σ(n·εn)² = 3/8 ((tr ε)² + 2 ε:ε). When the node rotation θ follows the rigid rotation
//! w/2 (the relaxed limit, I → 0 or Ω ≪ Ω_r) the antisymmetric part cancels and λ, µ are Eqs.
//! 66–67. When θ stays 0 (the frozen limit, the paper's classical I → ∞ LSM) the shear springs
//! also resist the rigid rotation: ½η w² with η = √3 Ks/2, so that a shear wave sees
//! µ + η = √3 (Kn + 3Ks)/4 — the frozen c_S of docs/physics.md.
//! Every triangle of the lattice is one of the six "wedges" of a node: wedge `e` has the node
//! at the origin and its neighbours along directions `e` and `e + 1` (60° apart, CCW). Because
//! the element rows sum to zero (a rigid translation strains nothing), the force on a node is
//! written with displacement differences only,
//! ```text
//! f_p = −Σ_b B_b (u_{q_b} − u_p),   B_b = [e = b present] K^b_{01} + [e = b − 1 present] K^{b−1}_{02}
//! ```
//! where `q_b` is the neighbour along direction `b`. The six blocks depend only on which of the
//! six wedges exist, so all stencils of a mesh are a table of 64 entries.

use nalgebra::{SMatrix, SymmetricEigen};

use crate::lattice::DIRECTIONS;

/// A 2×2 block `[[k_xx, k_xy], [k_yx, k_yy]]` (kN/mm).
pub type Block = [[f64; 2]; 2];

/// The six neighbour blocks of one node's stencil, in direction order.
pub type Stencil = [Block; 6];

/// 2D Lamé constants (λ, µ) in kN/mm from the spring stiffnesses Kn, Ks (kN/mm), paper
/// Eqs. 66–67: λ = √3 (Kn − Ks)/4, µ = √3 (Kn + Ks)/4.
pub fn lame(kn: f64, ks: f64) -> (f64, f64) {
    let s = 3f64.sqrt() / 4.0;
    (s * (kn - ks), s * (kn + ks))
}

/// Which long-wave continuum of the lattice the FEM discretises (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Continuum {
    /// Plane elasticity with Eqs. 66–67: the LSM with its rotation relaxed, c_S = √(µ/ρ).
    Relaxed,
    /// Eqs. 66–67 plus the rotation modulus η = √3 Ks/2: the LSM with θ frozen (I → ∞),
    /// c_S = √((µ + η)/ρ).
    FrozenRotation,
}

impl Continuum {
    /// A short label for reports.
    pub fn label(self) -> &'static str {
        match self {
            Continuum::Relaxed => "Eqs. 66-67 (relaxed rotation)",
            Continuum::FrozenRotation => "Eqs. 66-67 + frozen-rotation modulus",
        }
    }
}

/// The FEM's material constants (kN/mm, unit thickness included).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Material {
    /// 2D Lamé constants (kN/mm).
    pub lambda: f64,
    pub mu: f64,
    /// Rotation modulus η (kN/mm): energy ½η(∂_x u_y − ∂_y u_x)² per unit area.
    pub eta: f64,
}

impl Material {
    /// The continuum of a lattice with springs Kn, Ks (kN/mm).
    pub fn of_lattice(kn: f64, ks: f64, continuum: Continuum) -> Material {
        let (lambda, mu) = lame(kn, ks);
        let eta = match continuum {
            Continuum::Relaxed => 0.0,
            Continuum::FrozenRotation => 0.5 * 3f64.sqrt() * ks,
        };
        Material { lambda, mu, eta }
    }
}

/// Shape-function gradients (1/mm) and area (mm²) of a triangle with CCW vertices (mm).
pub(crate) fn shape_gradients(x: [[f64; 2]; 3]) -> ([[f64; 2]; 3], f64) {
    let two_a =
        (x[1][0] - x[0][0]) * (x[2][1] - x[0][1]) - (x[2][0] - x[0][0]) * (x[1][1] - x[0][1]);
    let mut g = [[0.0; 2]; 3];
    for i in 0..3 {
        let (j, k) = ((i + 1) % 3, (i + 2) % 3);
        g[i] = [(x[j][1] - x[k][1]) / two_a, (x[k][0] - x[j][0]) / two_a];
    }
    (g, 0.5 * two_a)
}

/// All nine 2×2 blocks `K[i][j]` of the P1 element stiffness (kN/mm).
pub(crate) fn element_stiffness(x: [[f64; 2]; 3], mat: &Material) -> [[Block; 3]; 3] {
    let (g, area) = shape_gradients(x);
    let Material { lambda, mu, eta } = *mat;
    let curl = |i: usize| [-g[i][1], g[i][0]];
    let mut k = [[[[0.0; 2]; 2]; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            let dot = g[i][0] * g[j][0] + g[i][1] * g[j][1];
            let (ci, cj) = (curl(i), curl(j));
            for a in 0..2 {
                for b in 0..2 {
                    let delta = if a == b { dot } else { 0.0 };
                    k[i][j][a][b] = area
                        * (lambda * g[i][a] * g[j][b]
                            + mu * (delta + g[i][b] * g[j][a])
                            + eta * ci[a] * cj[b]);
                }
            }
        }
    }
    k
}

/// Vertices (mm) of wedge `e` of a node at the origin: the node, its neighbour along
/// direction `e` and its neighbour along direction `e + 1`.
pub(crate) fn wedge_vertices(d: f64, e: usize) -> [[f64; 2]; 3] {
    let (a, c) = (DIRECTIONS[e % 6], DIRECTIONS[(e + 1) % 6]);
    [[0.0, 0.0], [d * a.0, d * a.1], [d * c.0, d * c.1]]
}

/// The stencils for all 64 wedge masks (bit `e` set when wedge `e` is a mesh triangle).
pub(crate) fn stencil_table(d: f64, mat: &Material) -> Vec<Stencil> {
    let wedge_k: Vec<[[Block; 3]; 3]> = (0..6)
        .map(|e| element_stiffness(wedge_vertices(d, e), mat))
        .collect();
    (0..64u32)
        .map(|mask| {
            let mut st = [[[0.0; 2]; 2]; 6];
            for b in 0..6 {
                let prev = (b + 5) % 6;
                for r in 0..2 {
                    for c in 0..2 {
                        let mut v = 0.0;
                        if mask & (1 << b) != 0 {
                            v += wedge_k[b][0][1][r][c];
                        }
                        if mask & (1 << prev) != 0 {
                            v += wedge_k[prev][0][2][r][c];
                        }
                        st[b][r][c] = v;
                    }
                }
            }
            st
        })
        .collect()
}

/// The largest eigenvalue (kN/mm) of the 6×6 stiffness of one lattice triangle. With the
/// element's own lumped mass m/6 per vertex this bounds Ω_max² of any mesh made of such
/// triangles (Irons' element eigenvalue theorem): uᵀKu = Σ_e u_eᵀK_e u_e ≤ λ_e Σ_e u_eᵀM_e u_e.
pub(crate) fn element_max_eigenvalue(d: f64, mat: &Material) -> f64 {
    let k = element_stiffness(wedge_vertices(d, 0), mat);
    let mut m = SMatrix::<f64, 6, 6>::zeros();
    for i in 0..3 {
        for j in 0..3 {
            for a in 0..2 {
                for b in 0..2 {
                    // Symmetrise: K is symmetric up to rounding.
                    m[(2 * i + a, 2 * j + b)] = 0.5 * (k[i][j][a][b] + k[j][i][b][a]);
                }
            }
        }
    }
    SymmetricEigen::new(m).eigenvalues.max()
}
