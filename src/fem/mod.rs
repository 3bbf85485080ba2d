//! Explicit linear-triangle FEM on the lattice's own nodes: the cross-check of paper Sec. 4
//! (Figs. 13–14), where the classical LSM is validated against Nastran on the same node
//! positions.
//!
//! # Model
//! - Mesh: exactly the lattice's nodes and its triangles ([`crate::lattice::Lattice::triangles`]), linear (P1,
//!   constant-strain) elements; a periodic box is meshed everywhere.
//! - Material: plane elasticity with the 2D Lamé constants of paper Eqs. 66–67,
//!   λ = √3 (Kn − Ks)/4, µ = √3 (Kn + Ks)/4 (kN/mm: force per length at unit thickness,
//!   1 GPa·m = 1000 kN/mm as in docs/physics.md), and the cell density ρ_cell = m/(√3 d²/2)
//!   (mg/mm²): [`Continuum::Relaxed`], the LSM with its rotation relaxed. With
//!   [`Continuum::FrozenRotation`] the energy gains ½η(∂_x u_y − ∂_y u_x)², η = √3 Ks/2: the
//!   Cauchy–Born continuum of the lattice with θ held at 0 (the classical, I → ∞ LSM), whose
//!   c_S is the frozen one ([`element`] derives it).
//! - Lumped mass: ρ_cell × (area of the incident triangles)/3, i.e. m at an interior node and
//!   m·(triangles)/6 on the boundary.
//! - Stiffness: a per-node gather, not a global sparse matrix. On this mesh a node couples only
//!   to itself and its ≤ 6 lattice neighbours; its stencil is six 2×2 blocks that depend only
//!   on which of its six triangles ("wedges") exist, so the whole stiffness is a 64-entry table
//!   indexed by a per-node 6-bit mask ([`element`]). The force is written with displacement
//!   differences, f_p = −Σ_b B_b (u_{q_b} − u_p), so rigid translations give exactly zero.
//! - Time stepping, Cundall damping (Eq. 57), sponge, fixed edges and sources: the same form
//!   as the lattice spring leapfrog of [`crate::sim`] ([`FemSimulation`]).
//! - Stability: Ω_max² ≤ λ_max(K_e)/(m/6) for any mesh of these triangles (Irons' element
//!   eigenvalue theorem), = 9 Kn/m for Ks ≤ Kn. A Δt above 2/Ω_bound is refused
//!   ([`FemError::Unstable`]); [`FemModel::omega_max_power`] estimates the actual Ω_max.
//!   The lattice's Bloch bound is not used: free-edge nodes carry less lumped mass, so a
//!   finite FEM mesh can exceed the interior stencil's maximum. For Table 2 inputs the bound
//!   is 118.74 rad/µs (Δt_cr = 16.8 ns), a free half-disc of R = 0.5 mm has 103.44 (dense
//!   eigen-solve) and the interior stencil peaks at 100.13.
//!
//! # Relation to the lattice
//! Long waves travel at c_P = √((λ + 2µ)/ρ) and c_S = √(µ/ρ), the LSM's c_P and its *relaxed*
//! c_S (docs/physics.md); with the frozen-rotation material c_S = √((µ + η)/ρ), the LSM's frozen c_S. With Ks = 0 the interior P1 stencil equals the central-spring lattice
//! stiffness exactly (each triangle acts as three springs Kn/2 along its edges); on a free
//! edge a bond belongs to one triangle only, so the FEM edge is half as stiff as the LSM's.
//! The FEM has no rotational degree of freedom: traces and snapshots report in θ's place the
//! infinitesimal rotation ½(∂u_y/∂x − ∂u_x/∂y) averaged over a node's triangles.
//!
//! Units: mm, µs, mg; force kN, stiffness kN/mm, velocity km/s, Ω rad/µs.

pub mod convergence;
pub mod element;
mod model;
mod stepper;

#[cfg(test)]
mod tests;

use std::time::Instant;

use thiserror::Error;

pub use convergence::{standing_wave_convergence, ConvergenceRow, WaveMode};
pub use element::{lame, Block, Continuum, Material, Stencil};
pub use model::FemModel;
pub use stepper::FemSimulation;

use crate::bloch::LatticeParams;
use crate::lattice::Lattice;
use crate::sim::record::{record, RecordPlan, Stepper};
use crate::sim::run::{RunOutput, RunStats};
use crate::sim::{EnergySample, ModelSpec};

/// Why an FEM model or run could not be built or finished.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum FemError {
    /// A parameter outside its allowed range.
    #[error("FEM: `{name}` = {value}: must be {allowed}")]
    InvalidParameter {
        name: &'static str,
        value: f64,
        allowed: &'static str,
    },
    /// The time step exceeds the FEM's stability limit.
    #[error(
        "FEM: Δt = {dt} µs exceeds the critical step Δt_cr = 2/Ω_max = {dt_crit} µs \
         (Ω_max ≤ {omega_max} rad/µs, element eigenvalue bound); choose Δt ≤ Δt_cr"
    )]
    Unstable {
        dt: f64,
        dt_crit: f64,
        omega_max: f64,
    },
    /// A source or receiver node that belongs to no triangle (it would never move).
    #[error("FEM: the {role} node at ({x}, {y}) mm belongs to no triangle of the mesh")]
    DetachedNode { role: String, x: f64, y: f64 },
    /// The state became non-finite.
    #[error(
        "FEM: the state became non-finite at t = {t_us} µs (step {step}): the run is unstable"
    )]
    NonFinite { t_us: f64, step: u64 },
    /// Bad arguments to the convergence study.
    #[error("FEM convergence study: {message}")]
    InvalidStudy { message: String },
}

/// Run the FEM counterpart of [`crate::sim::run::execute`], discretising `continuum` (the
/// LSM's relaxed or frozen-rotation limit) of the lattice with `params` on the nodes of
/// `spec.lattice`: the same edge condition, ζ, Δt, source and [`RecordPlan`] (`spec`'s masses
/// and Ω_max are the lattice's and not used), so its [`RunOutput`] compares directly with the
/// LSM's. Trace and snapshot θ hold the FEM's nodal rotation (see the module docs).
/// `progress(done, total)` is called now and then.
///
/// `stats.dt_crit` and `stats.omega_max` are the FEM's (element bound), `stats.bonds` the
/// number of mesh edges, `stats.simd` is `"fem-scalar"`.
pub fn execute_fem(
    spec: ModelSpec,
    params: &LatticeParams,
    continuum: Continuum,
    plan: &RecordPlan,
    progress: impl FnMut(u64, u64),
) -> Result<RunOutput, FemError> {
    let t_start = Instant::now();
    let model = FemModel::new(spec.lattice, params, continuum)?;
    for r in &plan.receivers {
        if model.nodal_mass(r.node) <= 0.0 {
            return Err(FemError::DetachedNode {
                role: format!("receiver {}", r.id),
                x: r.position.0,
                y: r.position.1,
            });
        }
    }
    let (omega_max, dt_crit) = (model.omega_max_bound(), model.dt_critical());
    let edges = model.edge_count();
    let mut sim = FemSimulation::new(model, spec.edge, spec.zeta, spec.dt, spec.source)?;
    let rec = record(&mut sim, plan, progress).map_err(|e| FemError::NonFinite {
        t_us: e.t_us,
        step: e.step,
    })?;
    let nodes = sim.lattice().node_count();
    let stats = RunStats {
        steps: plan.steps,
        nodes,
        bonds: edges,
        dt: spec.dt,
        dt_crit,
        omega_max,
        wall_s: t_start.elapsed().as_secs_f64(),
        stepping_s: rec.stepping_s,
        node_steps_per_s: nodes as f64 * plan.steps as f64 / rec.stepping_s.max(1e-12),
        energy: rec.energy,
        simd: "fem-scalar",
    };
    Ok(RunOutput {
        traces: rec.traces,
        snapshots: rec.snapshots,
        stats,
    })
}

impl Stepper for FemSimulation {
    fn lattice(&self) -> &Lattice {
        FemSimulation::lattice(self)
    }
    fn steps(&self) -> u64 {
        FemSimulation::steps(self)
    }
    fn time(&self) -> f64 {
        FemSimulation::time(self)
    }
    fn step(&mut self) {
        FemSimulation::step(self)
    }
    fn step_with_energy(&mut self) -> EnergySample {
        FemSimulation::step_with_energy(self)
    }
    fn is_finite(&self) -> bool {
        FemSimulation::is_finite(self)
    }
    #[inline]
    fn sample(&self, p: usize) -> [f64; 3] {
        [self.ux[p], self.uy[p], self.rotation_at(p)]
    }
}

/// The FEM's bound Ω_bound (rad/µs) on the largest eigenfrequency of any mesh of lattice
/// triangles with these parameters (it does not depend on the mesh), so a caller can choose
/// one Δt ≤ 2/Ω_bound valid for both the LSM and the FEM before running either.
pub fn fem_omega_max_bound(params: &LatticeParams, continuum: Continuum) -> f64 {
    let mat = Material::of_lattice(params.kn, params.ks, continuum);
    (element::element_max_eigenvalue(params.d, &mat) * 6.0 / params.mass).sqrt()
}
