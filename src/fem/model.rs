//! The assembled FEM model: which triangles exist around each node, the stencil table, the
//! lumped masses, the stability bound and the Bloch (dispersion) analysis of the interior
//! stencil.

use std::sync::Arc;

use nalgebra::{Complex, Matrix2};

use super::element::{
    shape_gradients, stencil_table, wedge_vertices, Continuum, Material, Stencil,
};
use super::FemError;
use crate::bloch::LatticeParams;
use crate::lattice::{Lattice, DIRECTIONS, FULL_MASK};

type C64 = Complex<f64>;

/// Linear-triangle FEM on the nodes and triangles of a lattice, built once.
///
/// Storage follows the lattice's padded grid: per padded index the wedge mask (bit `e` set when
/// the triangle between neighbour directions `e` and `e + 1` is a mesh element; 0 for
/// non-nodes) and the lumped mass. The stiffness is the 64-entry stencil table of
/// [`super::element`]: a node's force needs its wedge mask and the displacements of itself and
/// its six neighbours, read through the same padded offsets as the lattice spring kernel.
#[derive(Debug, Clone)]
pub struct FemModel {
    pub(crate) lattice: Arc<Lattice>,
    /// Spacing d (mm) and the node mass m of a full cell (mg).
    d: f64,
    cell_mass: f64,
    /// Material constants (kN/mm) and the continuum they come from.
    material: Material,
    continuum: Continuum,
    /// Per padded index: wedge mask.
    pub(crate) wedges: Vec<u8>,
    /// Per padded index: lumped mass (mg).
    pub(crate) mass: Vec<f64>,
    pub(crate) table: Vec<Stencil>,
    /// Shape-function gradients (1/mm) of the three vertices (node, along e, along e + 1) of
    /// wedge e.
    grads: [[[f64; 2]; 3]; 6],
    pub(crate) offsets: [[isize; 6]; 2],
    elements: usize,
    omega_bound: f64,
}

impl FemModel {
    /// Build the model on `lattice` with the spacing, node mass and spring stiffnesses of
    /// `params` (the inertia is not used: the FEM has no rotational degree of freedom).
    ///
    /// The mesh is exactly [`Lattice::triangles`]; a periodic box is meshed everywhere (each
    /// node has all six triangles). The density is ρ_cell = m / (√3 d²/2) (mg/mm²), so the
    /// lumped mass ρ_cell·(area of the incident triangles)/3 is m at an interior node and
    /// m·(triangles)/6 at a boundary node. A node in no triangle has no mass and no stiffness;
    /// it is held at rest.
    ///
    /// `continuum` chooses the material: Eqs. 66–67 alone, or with the frozen-rotation
    /// modulus η = √3 Ks/2 ([`Continuum`]).
    pub fn new(
        lattice: impl Into<Arc<Lattice>>,
        params: &LatticeParams,
        continuum: Continuum,
    ) -> Result<FemModel, FemError> {
        let lattice = lattice.into();
        let check = |name: &'static str, v: f64, ok: bool, allowed: &'static str| {
            if v.is_finite() && ok {
                Ok(())
            } else {
                Err(FemError::InvalidParameter {
                    name,
                    value: v,
                    allowed,
                })
            }
        };
        let (d, m, kn, ks) = (params.d, params.mass, params.kn, params.ks);
        check("d", d, d > 0.0, "a finite spacing > 0 (mm)")?;
        check("mass", m, m > 0.0, "a finite node mass > 0 (mg)")?;
        check("kn", kn, kn > 0.0, "a finite normal stiffness > 0 (kN/mm)")?;
        check("ks", ks, ks >= 0.0, "a finite shear stiffness ≥ 0 (kN/mm)")?;
        if (lattice.d - d).abs() > 1e-12 * d {
            return Err(FemError::InvalidParameter {
                name: "d",
                value: d,
                allowed: "the spacing of the lattice the model is built on",
            });
        }
        let material = Material::of_lattice(kn, ks, continuum);
        let total = lattice.exists.len();
        let mut wedges = vec![0u8; total];
        if lattice.periodic {
            for &p in &lattice.nodes {
                wedges[p] = FULL_MASK;
            }
        } else {
            for t in lattice.triangles() {
                let corners = t.map(|k| lattice.nodes.get(k).copied());
                let [Some(a), Some(b), Some(c)] = corners else {
                    continue;
                };
                for (p, q, r) in [(a, b, c), (b, c, a), (c, a, b)] {
                    if let Some(e) = (0..6).find(|&e| {
                        lattice.neighbour(p, e) == q && lattice.neighbour(p, (e + 1) % 6) == r
                    }) {
                        wedges[p] |= 1 << e;
                    }
                }
            }
        }
        let mut mass = vec![0.0; total];
        let mut elements = 0;
        for &p in &lattice.nodes {
            let n = wedges[p].count_ones();
            mass[p] = m * n as f64 / 6.0;
            elements += n as usize;
        }
        let mut grads = [[[0.0; 2]; 3]; 6];
        for (e, g) in grads.iter_mut().enumerate() {
            *g = shape_gradients(wedge_vertices(d, e)).0;
        }
        // The element's lumped mass is m/6 per vertex (ρ_cell · (√3 d²/4) / 3).
        let omega_bound = super::fem_omega_max_bound(params, continuum);
        Ok(FemModel {
            offsets: [lattice.offsets(false), lattice.offsets(true)],
            table: stencil_table(d, &material),
            lattice,
            d,
            cell_mass: m,
            material,
            continuum,
            wedges,
            mass,
            grads,
            elements: elements / 3,
            omega_bound,
        })
    }

    /// The lattice the mesh lives on.
    pub fn lattice(&self) -> &Lattice {
        &self.lattice
    }

    /// 2D Lamé constants (λ, µ) in kN/mm (Eqs. 66–67).
    pub fn lame(&self) -> (f64, f64) {
        (self.material.lambda, self.material.mu)
    }

    /// The material constants (λ, µ, η) in kN/mm.
    pub fn material(&self) -> Material {
        self.material
    }

    /// The continuum the model discretises.
    pub fn continuum(&self) -> Continuum {
        self.continuum
    }

    /// Cell density ρ_cell = m / (√3 d²/2) (mg/mm², unit thickness).
    pub fn density(&self) -> f64 {
        self.cell_mass / (3f64.sqrt() * 0.5 * self.d * self.d)
    }

    /// Continuum speeds (c_P, c_S) = (√((λ + 2µ)/ρ), √((µ + η)/ρ)) in km/s.
    pub fn continuum_speeds(&self) -> (f64, f64) {
        let rho = self.density();
        let Material { lambda, mu, eta } = self.material;
        (
            ((lambda + 2.0 * mu) / rho).sqrt(),
            ((mu + eta) / rho).sqrt(),
        )
    }

    /// Number of triangles.
    pub fn element_count(&self) -> usize {
        self.elements
    }

    /// Number of mesh edges (bonds that belong to at least one triangle).
    pub fn edge_count(&self) -> usize {
        let lat = &self.lattice;
        lat.nodes
            .iter()
            .map(|&p| {
                let w = self.wedges[p];
                (0..3)
                    .filter(|&b| lat.mask[p] & (1 << b) != 0)
                    .filter(|&b| w & (1 << b) != 0 || w & (1 << ((b + 5) % 6)) != 0)
                    .count()
            })
            .sum()
    }

    /// Lumped mass (mg) of the node at padded index `p`; 0 for non-nodes and nodes in no
    /// triangle.
    pub fn nodal_mass(&self, p: usize) -> f64 {
        self.mass.get(p).copied().unwrap_or(0.0)
    }

    /// The stiffness blocks of node `p`'s stencil: `B_b` couples it to its neighbour along
    /// direction `b` (`K(p, q_b) = B_b`, `K(p, p) = −Σ_b B_b`), kN/mm. `None` for a non-node.
    pub fn stencil(&self, p: usize) -> Option<Stencil> {
        if !self.lattice.exists.get(p).copied().unwrap_or(false) {
            return None;
        }
        self.table.get(self.wedges[p] as usize).copied()
    }

    /// The upper bound on the largest eigenfrequency of any mesh of these triangles
    /// (rad/µs): Ω_max² ≤ λ_max(K_e)/(m/6) (Irons' element theorem). For Ks ≤ Kn it equals
    /// √(9 Kn/m); holding nodes fixed only lowers the spectrum, sponges and Cundall damping
    /// only take energy out.
    pub fn omega_max_bound(&self) -> f64 {
        self.omega_bound
    }

    /// The leapfrog stability limit Δt_cr = 2/Ω_bound (µs) used to refuse a time step.
    pub fn dt_critical(&self) -> f64 {
        2.0 / self.omega_bound
    }

    /// Internal force f = −K u (kN) at node `p` from the displacement arrays (mm, padded
    /// layout). `p` must be a node and the arrays lattice-sized (the callers guarantee it).
    #[inline(always)]
    pub(crate) fn force_at(
        &self,
        ux: &[f64],
        uy: &[f64],
        p: usize,
        off: &[isize; 6],
    ) -> (f64, f64) {
        let st = &self.table[self.wedges[p] as usize];
        let (uxp, uyp) = (ux[p], uy[p]);
        let (mut fx, mut fy) = (0.0, 0.0);
        for b in 0..6 {
            let q = (p as isize + off[b]) as usize;
            let (dx, dy) = (ux[q] - uxp, uy[q] - uyp);
            let k = &st[b];
            fx -= k[0][0] * dx + k[0][1] * dy;
            fy -= k[1][0] * dx + k[1][1] * dy;
        }
        (fx, fy)
    }

    /// Offsets of the row of node `p`.
    #[inline]
    pub(crate) fn offsets_of(&self, p: usize) -> &[isize; 6] {
        let (_, j) = self.lattice.coords(p);
        &self.offsets[self.lattice.row_shifted(j) as usize]
    }

    /// The displacement gradient G_ab = ∂u_a/∂x_b (dimensionless) at node `p`, averaged over
    /// its triangles (all of equal area); `None` when `p` is in no triangle.
    pub(crate) fn nodal_gradient(&self, ux: &[f64], uy: &[f64], p: usize) -> Option<[[f64; 2]; 2]> {
        let w = *self.wedges.get(p)?;
        if w == 0 {
            return None;
        }
        let lat = &self.lattice;
        let mut g = [[0.0; 2]; 2];
        for e in 0..6 {
            if w & (1 << e) == 0 {
                continue;
            }
            let gr = &self.grads[e];
            for (v, b) in [(1usize, e), (2, (e + 1) % 6)] {
                let q = lat.neighbour(p, b);
                let du = [ux[q] - ux[p], uy[q] - uy[p]];
                for a in 0..2 {
                    for c in 0..2 {
                        g[a][c] += du[a] * gr[v][c];
                    }
                }
            }
        }
        let n = w.count_ones() as f64;
        Some(g.map(|r| r.map(|x| x / n)))
    }

    /// Stress `[σ_xx, σ_yy, σ_xy]` (kN/mm, i.e. force per length at unit thickness;
    /// ÷ 1000 for GPa at the 1 m thickness of docs/physics.md) from a displacement gradient:
    /// the symmetric part σ = λ tr ε I + 2µ ε (with η > 0 the antisymmetric part
    /// ±η(∂_x u_y − ∂_y u_x) is left out).
    pub(crate) fn stress_of(&self, g: [[f64; 2]; 2]) -> [f64; 3] {
        let (exx, eyy, exy) = (g[0][0], g[1][1], 0.5 * (g[0][1] + g[1][0]));
        let tr = exx + eyy;
        let Material { lambda, mu, .. } = self.material;
        [
            lambda * tr + 2.0 * mu * exx,
            lambda * tr + 2.0 * mu * eyy,
            2.0 * mu * exy,
        ]
    }

    /// The Bloch matrix H(k) (kN/mm) of the interior stencil: a displacement
    /// U e^{ik·x} solves H(k) U = m Ω² U, with H(k) = Σ_b B_b (e^{iφ_b} − 1), φ_b = d k·n_b.
    /// The real part is evaluated as −2 sin²(φ/2) so small k keep full relative accuracy.
    /// k in 1/mm.
    pub fn bloch_matrix(&self, kx: f64, ky: f64) -> Matrix2<C64> {
        let st = &self.table[FULL_MASK as usize];
        let mut h = Matrix2::<C64>::zeros();
        for (b, &(nx, ny)) in DIRECTIONS.iter().enumerate() {
            let phi = self.d * (kx * nx + ky * ny);
            let s = (0.5 * phi).sin();
            let z = C64::new(-2.0 * s * s, phi.sin());
            for r in 0..2 {
                for c in 0..2 {
                    h[(r, c)] += z * st[b][r][c];
                }
            }
        }
        h
    }

    /// The two eigenfrequencies Ω (rad/µs, ascending) of the interior stencil at wave vector
    /// k (1/mm).
    pub fn bloch_frequencies(&self, kx: f64, ky: f64) -> [f64; 2] {
        let h = self.bloch_matrix(kx, ky);
        // Hermitian 2×2: λ = (a + b)/2 ± √(((a − b)/2)² + |c|²).
        let (a, b, c) = (h[(0, 0)].re, h[(1, 1)].re, h[(0, 1)]);
        let mean = 0.5 * (a + b);
        let rad = (0.25 * (a - b) * (a - b) + c.norm_sqr()).sqrt();
        let hi = mean + rad;
        // The smaller root from the determinant avoids cancellation.
        let det = a * b - c.norm_sqr();
        let lo = if hi > 0.0 { det / hi } else { mean - rad };
        let m = self.cell_mass;
        [(lo.max(0.0) / m).sqrt(), (hi.max(0.0) / m).sqrt()]
    }

    /// Long-wave phase speeds (c_P, c_S) in km/s of the interior stencil along `angle`
    /// (radians from x), from the Bloch frequencies at k d = 1e-6, where the dispersive
    /// correction is O((k d)²) ≈ 1e-12 relative.
    pub fn long_wave_speeds(&self, angle: f64) -> (f64, f64) {
        let k = 1e-6 / self.d;
        let [lo, hi] = self.bloch_frequencies(k * angle.cos(), k * angle.sin());
        (hi / k, lo / k)
    }

    /// The largest eigenfrequency (rad/µs) of this free-edged mesh, estimated by power
    /// iteration on M^{-1/2} K M^{-1/2} from a fixed start vector. A Rayleigh quotient: a lower
    /// estimate of the true Ω_max, for diagnostics (how tight [`Self::omega_max_bound`] is).
    pub fn omega_max_power(&self, iterations: usize) -> f64 {
        let lat = &self.lattice;
        let n = lat.exists.len();
        let inv_sqrt_m: Vec<f64> = self
            .mass
            .iter()
            .map(|&m| if m > 0.0 { 1.0 / m.sqrt() } else { 0.0 })
            .collect();
        // Start: an alternating (checkerboard-like) field, rich in short waves.
        let mut x = vec![0.0; n];
        let mut y = vec![0.0; n];
        for (k, &p) in lat.nodes.iter().enumerate() {
            let s = if k % 2 == 0 { 1.0 } else { -1.0 };
            x[p] = s * inv_sqrt_m[p].signum();
            y[p] = 0.7 * s * (1.0 - 2.0 * ((k / 3) % 2) as f64) * inv_sqrt_m[p].signum();
        }
        let (mut ux, mut uy) = (vec![0.0; n], vec![0.0; n]);
        let mut rayleigh = 0.0;
        for _ in 0..iterations.max(1) {
            let norm = lat
                .nodes
                .iter()
                .map(|&p| x[p] * x[p] + y[p] * y[p])
                .sum::<f64>()
                .sqrt();
            if norm == 0.0 || !norm.is_finite() {
                return 0.0;
            }
            for &p in &lat.nodes {
                x[p] /= norm;
                y[p] /= norm;
                ux[p] = x[p] * inv_sqrt_m[p];
                uy[p] = y[p] * inv_sqrt_m[p];
            }
            if lat.periodic {
                super::stepper::fill_ghosts(lat, &mut ux);
                super::stepper::fill_ghosts(lat, &mut uy);
            }
            let mut r = 0.0;
            for &p in &lat.nodes {
                let (fx, fy) = self.force_at(&ux, &uy, p, self.offsets_of(p));
                // (M^{-1/2} K M^{-1/2} x)_p = −f_p / √m_p.
                let (ax, ay) = (-fx * inv_sqrt_m[p], -fy * inv_sqrt_m[p]);
                r += x[p] * ax + y[p] * ay;
                x[p] = ax;
                y[p] = ay;
            }
            rayleigh = r;
        }
        rayleigh.max(0.0).sqrt()
    }
}
