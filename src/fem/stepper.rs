//! Explicit central-difference stepping of the FEM model, in the same form as the lattice
//! spring leapfrog (Eqs. 51–54) so that both codes differ only in their stiffness:
//! ```text
//! G ← G (1 − ζ sgn(G) sgn(v + G Δt/(2M)))      Cundall damping, Eq. 57 (exact at ζ = 0)
//! v ← decay · (v + G Δt/M),   u' = u + v Δt     decay = exp(−γΔt), 1 outside a sponge
//! ```
//! with the lumped mass M of each node. Displacements live at integer times, velocities at
//! half times. One step is one parallel sweep over blocks of rows; each node gathers from its
//! neighbours and writes only its own slots, so the result is bit-identical for any thread
//! count. Nothing is allocated inside [`FemSimulation::step`].
//!
//! Edges and sources follow [`crate::sim`]: fixed = the lattice's `outer_boundary()` nodes
//! held (Δt/M = 0); absorbing = the sponge γ(δ) = γ_max (1 − δ/W)²; a displacement source sets
//! the source node's next displacement (and the matching velocity) from the wavelet, a force
//! source adds the wavelet (kN) to the node's vertical force.

use rayon::prelude::*;

use super::{FemError, FemModel};
use crate::lattice::{EdgeCondition, Lattice};
use crate::sim::record::{initial_displacement, step_factors};
use crate::sim::{EnergySample, PerNodeRef, Source, SourceMode};

/// Rows handled by one parallel task. Results do not depend on it.
const ROWS_PER_TASK: usize = 4;

/// A running FEM simulation.
pub struct FemSimulation {
    model: FemModel,
    dt: f64,
    zeta: f64,
    /// Δt/M per padded index (0 for held nodes, nodes in no triangle and non-nodes).
    dtm: Vec<f64>,
    /// Velocity decay per step (1 outside a sponge).
    decay: Vec<f64>,
    source: Option<Source>,
    /// Per real row: range into `lattice.nodes`.
    row_nodes: Vec<(usize, usize)>,
    /// Displacements u_x, u_y (mm) at the current time, padded layout.
    pub ux: Vec<f64>,
    pub uy: Vec<f64>,
    /// Velocities v_x, v_y (km/s) at the previous half step, padded layout.
    pub vx: Vec<f64>,
    pub vy: Vec<f64>,
    nx: Vec<f64>,
    ny: Vec<f64>,
    /// Scratch for energy sampling.
    prev_vx: Vec<f64>,
    prev_vy: Vec<f64>,
    step: u64,
}

impl FemSimulation {
    /// Set up a simulation at rest at t = 0 (a displacement source is applied at t = 0).
    ///
    /// Refuses Δt > [`FemModel::dt_critical`], ζ outside [0, 1], a sponge with a non-positive
    /// width or strength, and a source node that is not a node of the mesh.
    pub fn new(
        model: FemModel,
        edge: EdgeCondition,
        zeta: f64,
        dt: f64,
        source: Option<Source>,
    ) -> Result<FemSimulation, FemError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(FemError::InvalidParameter {
                name: "dt",
                value: dt,
                allowed: "a finite time step > 0 (µs)",
            });
        }
        if dt > model.dt_critical() {
            return Err(FemError::Unstable {
                dt,
                dt_crit: model.dt_critical(),
                omega_max: model.omega_max_bound(),
            });
        }
        if !(zeta.is_finite() && (0.0..=1.0).contains(&zeta)) {
            return Err(FemError::InvalidParameter {
                name: "zeta",
                value: zeta,
                allowed: "a Cundall damping coefficient in [0, 1]",
            });
        }
        let lat = &model.lattice;
        if let Some(src) = source {
            if model.nodal_mass(src.node) <= 0.0 {
                let (x, y) = if lat.exists.get(src.node).copied().unwrap_or(false) {
                    lat.position(src.node)
                } else {
                    (f64::NAN, f64::NAN)
                };
                return Err(FemError::DetachedNode {
                    role: "source".into(),
                    x,
                    y,
                });
            }
        }
        if let EdgeCondition::Absorbing { width, strength } = edge {
            for (name, v) in [("sponge_width", width), ("sponge_strength", strength)] {
                if !(v.is_finite() && v > 0.0) {
                    return Err(FemError::InvalidParameter {
                        name,
                        value: v,
                        allowed: "a finite number > 0 (mm, 1/µs)",
                    });
                }
            }
        }
        let total = lat.exists.len();
        let mut dtm = vec![0.0; total];
        let mut decay = vec![1.0; total];
        step_factors(
            lat,
            edge,
            dt,
            &[PerNodeRef::Values(&model.mass)],
            &mut [&mut dtm],
            &mut decay,
        );
        let mut row_nodes = Vec::with_capacity(lat.ny);
        let mut k = 0;
        for j in 0..lat.ny {
            let first = k;
            while k < lat.nodes.len() && lat.coords(lat.nodes[k]).1 == j as isize {
                k += 1;
            }
            row_nodes.push((first, k));
        }
        let mut sim = FemSimulation {
            dt,
            zeta,
            dtm,
            decay,
            source,
            row_nodes,
            ux: vec![0.0; total],
            uy: vec![0.0; total],
            vx: vec![0.0; total],
            vy: vec![0.0; total],
            nx: vec![0.0; total],
            ny: vec![0.0; total],
            prev_vx: vec![0.0; total],
            prev_vy: vec![0.0; total],
            step: 0,
            model,
        };
        if let Some((node, u)) = initial_displacement(sim.source) {
            sim.uy[node] = u;
        }
        Ok(sim)
    }

    /// The model.
    pub fn model(&self) -> &FemModel {
        &self.model
    }

    /// The lattice.
    pub fn lattice(&self) -> &Lattice {
        &self.model.lattice
    }

    /// Time step Δt (µs).
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.step
    }

    /// Current time (µs).
    pub fn time(&self) -> f64 {
        self.step as f64 * self.dt
    }

    /// Set the state from a function of position returning (u_x, u_y) at t = 0 (mm) and
    /// (v_x, v_y) at t = −Δt/2 (km/s). Held nodes stay at rest.
    pub fn set_state<F>(&mut self, f: F)
    where
        F: Fn(f64, f64) -> ([f64; 2], [f64; 2]),
    {
        let lat = &self.model.lattice;
        for &p in &lat.nodes {
            if self.dtm[p] == 0.0 {
                continue;
            }
            let (x, y) = lat.position(p);
            let (u, v) = f(x, y);
            (self.ux[p], self.uy[p]) = (u[0], u[1]);
            (self.vx[p], self.vy[p]) = (v[0], v[1]);
        }
        if lat.periodic {
            fill_ghosts(lat, &mut self.ux);
            fill_ghosts(lat, &mut self.uy);
        }
    }

    /// Advance one time step.
    pub fn step(&mut self) {
        let t = self.time();
        let t_next = (self.step + 1) as f64 * self.dt;
        let (mut force_node, mut fy_extra) = (usize::MAX, 0.0);
        if let Some(src) = self.source {
            if src.mode == SourceMode::Force {
                force_node = src.node;
                fy_extra = src.wavelet.value(t).unwrap_or(0.0);
            }
        }
        self.sweep(force_node, fy_extra);
        if let Some(src) = self.source {
            if src.mode == SourceMode::Displacement {
                if let Some(u) = src.wavelet.value(t_next) {
                    let p = src.node;
                    self.vy[p] = (u - self.uy[p]) / self.dt;
                    self.ny[p] = u;
                }
            }
        }
        let lat = &self.model.lattice;
        if lat.periodic {
            fill_ghosts(lat, &mut self.nx);
            fill_ghosts(lat, &mut self.ny);
        }
        std::mem::swap(&mut self.ux, &mut self.nx);
        std::mem::swap(&mut self.uy, &mut self.ny);
        self.step += 1;
    }

    fn sweep(&mut self, force_node: usize, fy_extra: f64) {
        let lat = &self.model.lattice;
        let s = lat.stride;
        let nrows = lat.ny;
        let body = s..s * (nrows + 1);
        let chunk = s * ROWS_PER_TASK;
        let ctx = Sweep {
            model: &self.model,
            ux: &self.ux,
            uy: &self.uy,
            dtm: &self.dtm,
            decay: &self.decay,
            row_nodes: &self.row_nodes,
            dt: self.dt,
            zeta: self.zeta,
            force_node,
            fy_extra,
        };
        let damped = self.zeta > 0.0;
        self.vx[body.clone()]
            .par_chunks_mut(chunk)
            .zip(self.vy[body.clone()].par_chunks_mut(chunk))
            .zip(self.nx[body.clone()].par_chunks_mut(chunk))
            .zip(self.ny[body].par_chunks_mut(chunk))
            .enumerate()
            .for_each(|(c, (((vx, vy), nx), ny))| {
                let j0 = c * ROWS_PER_TASK;
                let j1 = (j0 + ROWS_PER_TASK).min(nrows);
                if damped {
                    ctx.rows::<true>(vx, vy, nx, ny, j0, j1);
                } else {
                    ctx.rows::<false>(vx, vy, nx, ny, j0, j1);
                }
            });
    }

    /// Internal forces f = −K u (kN) at every node, in `lattice.nodes` order.
    pub fn forces(&self) -> Vec<[f64; 2]> {
        let m = &self.model;
        m.lattice
            .nodes
            .iter()
            .map(|&p| {
                let (fx, fy) = m.force_at(&self.ux, &self.uy, p, m.offsets_of(p));
                [fx, fy]
            })
            .collect()
    }

    /// Stress `[σ_xx, σ_yy, σ_xy]` (kN/mm at unit thickness; ÷ 1000 for GPa at 1 m) at node
    /// `p` (padded index), averaged over its triangles; `None` for a node in no triangle.
    pub fn stress_at(&self, p: usize) -> Option<[f64; 3]> {
        let g = self.model.nodal_gradient(&self.ux, &self.uy, p)?;
        Some(self.model.stress_of(g))
    }

    /// The infinitesimal rotation ½(∂u_y/∂x − ∂u_x/∂y) (rad) at node `p`, averaged over its
    /// triangles; 0 for a node in no triangle. This is what the FEM reports in place of the
    /// lattice's θ.
    pub fn rotation_at(&self, p: usize) -> f64 {
        self.model
            .nodal_gradient(&self.ux, &self.uy, p)
            .map_or(0.0, |g| 0.5 * (g[1][0] - g[0][1]))
    }

    /// ½ aᵀ K b (kN·mm) for two displacement states, via the internal forces of `b`.
    fn bilinear(&self, a: (&[f64], &[f64]), b: (&[f64], &[f64])) -> f64 {
        let m = &self.model;
        let mut e = 0.0;
        for &p in &m.lattice.nodes {
            let (fx, fy) = m.force_at(b.0, b.1, p, m.offsets_of(p));
            e -= 0.5 * (a.0[p] * fx + a.1[p] * fy);
        }
        e
    }

    /// Advance one step and return the energies at the time before the step (kN·mm): kinetic
    /// from the average of the half-step velocities on either side, strain ½uᵀKu, and the
    /// leapfrog invariant ½ v_{n+½}ᵀ M v_{n+½} + ½ u_nᵀ K u_{n+1}, exactly conserved by an
    /// undamped, unforced run. `kinetic_rotation` is 0 (no rotational degree of freedom).
    pub fn step_with_energy(&mut self) -> EnergySample {
        let t = self.time();
        self.prev_vx.copy_from_slice(&self.vx);
        self.prev_vy.copy_from_slice(&self.vy);
        self.step();
        // After the swap (nx, ny) hold u_n and (ux, uy) hold u_{n+1}.
        let un = (&self.nx[..], &self.ny[..]);
        let potential = self.bilinear(un, un);
        let cross = self.bilinear(un, (&self.ux, &self.uy));
        let (mut kt, mut half) = (0.0, 0.0);
        for &p in &self.model.lattice.nodes {
            let m = self.model.mass[p];
            let vx = 0.5 * (self.prev_vx[p] + self.vx[p]);
            let vy = 0.5 * (self.prev_vy[p] + self.vy[p]);
            kt += 0.5 * m * (vx * vx + vy * vy);
            half += 0.5 * m * (self.vx[p] * self.vx[p] + self.vy[p] * self.vy[p]);
        }
        EnergySample {
            t,
            kinetic_translation: kt,
            kinetic_rotation: 0.0,
            potential,
            total: kt + potential,
            shadow: half + cross,
        }
    }

    /// Whether every displacement is finite.
    pub fn is_finite(&self) -> bool {
        self.model
            .lattice
            .nodes
            .iter()
            .all(|&p| self.ux[p].is_finite() && self.uy[p].is_finite())
    }

    /// Largest |u| over all nodes (mm).
    pub fn max_displacement(&self) -> f64 {
        self.model
            .lattice
            .nodes
            .iter()
            .map(|&p| self.ux[p].hypot(self.uy[p]))
            .fold(0.0, f64::max)
    }
}

/// Read-only context of one sweep.
struct Sweep<'a> {
    model: &'a FemModel,
    ux: &'a [f64],
    uy: &'a [f64],
    dtm: &'a [f64],
    decay: &'a [f64],
    row_nodes: &'a [(usize, usize)],
    dt: f64,
    zeta: f64,
    force_node: usize,
    fy_extra: f64,
}

#[inline(always)]
fn sgn(x: f64) -> f64 {
    ((x > 0.0) as u8 as f64) - ((x < 0.0) as u8 as f64)
}

impl Sweep<'_> {
    /// Rows `j0..j1`; the output slices start at the first grid point of row `j0`.
    #[inline(always)]
    fn rows<const DAMPED: bool>(
        &self,
        vx: &mut [f64],
        vy: &mut [f64],
        nx: &mut [f64],
        ny: &mut [f64],
        j0: usize,
        j1: usize,
    ) {
        let lat = &self.model.lattice;
        let base = (j0 + 1) * lat.stride;
        let (Some(&(k0, _)), Some(&(_, k1))) = (self.row_nodes.get(j0), self.row_nodes.get(j1 - 1))
        else {
            return;
        };
        let mut j_cur = usize::MAX;
        let mut off = &self.model.offsets[0];
        for &p in &lat.nodes[k0..k1] {
            let j = p / lat.stride - 1;
            if j != j_cur {
                j_cur = j;
                off = &self.model.offsets[lat.row_shifted(j as isize) as usize];
            }
            let (fx, mut fy) = self.model.force_at(self.ux, self.uy, p, off);
            if p == self.force_node {
                fy += self.fy_extra;
            }
            let l = p - base;
            let (dtm, dec) = (self.dtm[p], self.decay[p]);
            (vx[l], nx[l]) = self.advance::<DAMPED>(fx, vx[l], self.ux[p], dtm, dec);
            (vy[l], ny[l]) = self.advance::<DAMPED>(fy, vy[l], self.uy[p], dtm, dec);
        }
    }

    /// Damping and leapfrog update of one degree of freedom; returns (v', u').
    #[inline(always)]
    fn advance<const DAMPED: bool>(
        &self,
        g: f64,
        v: f64,
        u: f64,
        dtm: f64,
        decay: f64,
    ) -> (f64, f64) {
        let g = if DAMPED {
            g * (1.0 - self.zeta * sgn(g) * sgn(v + 0.5 * g * dtm))
        } else {
            g
        };
        let v = (v + g * dtm) * decay;
        (v, u + v * self.dt)
    }
}

/// Copy wrapped values into the ghost columns and rows of a periodic box.
pub(crate) fn fill_ghosts(lat: &Lattice, f: &mut [f64]) {
    let (s, nx, ny) = (lat.stride, lat.nx, lat.ny);
    for j in 0..ny {
        let r = (j + 1) * s;
        f[r] = f[r + nx];
        f[r + nx + 1] = f[r + 1];
    }
    f.copy_within(ny * s..(ny + 1) * s, 0);
    f.copy_within(s..2 * s, (ny + 1) * s);
}
