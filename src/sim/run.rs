//! A whole run of the lattice from its [`ModelSpec`] and a [`RecordPlan`]: time stepping,
//! receiver recording, energy sampling and snapshots (the loop is [`super::record::record`],
//! shared with the FEM). No I/O; progress goes through an observer callback.

use std::time::Instant;

use super::record::{record, RecordPlan, Stepper};
use super::{EnergySample, ModelSpec, Simulation};
use crate::error::PhysicalFailure;
use crate::lattice::Lattice;

/// A receiver after snapping to a node.
#[derive(Debug, Clone, PartialEq)]
pub struct Receiver {
    /// Identifier used in outputs (`s00`, `s01`, … for the surface line, `p00`, … for points).
    pub id: String,
    /// Requested position (mm).
    pub requested: (f64, f64),
    /// Padded lattice index of the node.
    pub node: usize,
    /// Snapped position (mm).
    pub position: (f64, f64),
    /// Offset from the source along the surface (mm), for surface receivers.
    pub offset: Option<f64>,
}

/// Recorded receiver traces: `data[s * n_receivers + r] = [u_x (mm), u_y (mm), θ (rad)]` at
/// `times[s]` (µs).
#[derive(Debug, Clone, PartialEq)]
pub struct Traces {
    pub times: Vec<f64>,
    pub receivers: Vec<Receiver>,
    pub data: Vec<[f64; 3]>,
}

impl Traces {
    /// One component (0 = u_x, 1 = u_y, 2 = θ) of receiver `r` over time.
    pub fn component(&self, r: usize, c: usize) -> Vec<f64> {
        let n = self.receivers.len();
        (0..self.times.len())
            .map(|s| self.data[s * n + r][c])
            .collect()
    }

    /// Sample interval (µs).
    pub fn dt(&self) -> f64 {
        if self.times.len() > 1 {
            self.times[1] - self.times[0]
        } else {
            0.0
        }
    }

    /// Bytes held by the recorded data.
    pub fn bytes(&self) -> usize {
        self.data.len() * 24 + self.times.len() * 8
    }
}

/// The displacement field at one time, per node in `lattice.nodes` order.
#[derive(Debug, Clone, PartialEq)]
pub struct Snapshot {
    /// Requested and actual time (µs).
    pub requested: f64,
    pub t: f64,
    pub ux: Vec<f64>,
    pub uy: Vec<f64>,
    pub th: Vec<f64>,
}

/// Figures of a finished run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunStats {
    pub steps: u64,
    pub nodes: usize,
    pub bonds: usize,
    /// Δt, Δt_cr (µs), Ω_max (rad/µs).
    pub dt: f64,
    pub dt_crit: f64,
    pub omega_max: f64,
    /// Wall time of the whole run and of the time stepping alone (s).
    pub wall_s: f64,
    pub stepping_s: f64,
    /// nodes × steps / stepping seconds.
    pub node_steps_per_s: f64,
    pub energy: Vec<EnergySample>,
    pub simd: &'static str,
}

/// Everything a run produces.
#[derive(Debug, Clone)]
pub struct RunOutput {
    pub traces: Traces,
    pub snapshots: Vec<Snapshot>,
    pub stats: RunStats,
}

/// Run the lattice model `spec` through `plan`. `progress(done, total)` is called now and
/// then.
pub fn execute(
    spec: ModelSpec,
    plan: &RecordPlan,
    progress: impl FnMut(u64, u64),
) -> Result<RunOutput, PhysicalFailure> {
    let t_start = Instant::now();
    let (dt, omega_max) = (spec.dt, spec.omega_max);
    let mut sim = Simulation::new(spec);
    let rec = record(&mut sim, plan, progress).map_err(|e| PhysicalFailure::NonFinite {
        t_us: e.t_us,
        step: e.step,
    })?;
    let nodes = sim.lattice.node_count();
    let stats = RunStats {
        steps: plan.steps,
        nodes,
        bonds: sim.lattice.bond_count(),
        dt,
        dt_crit: 2.0 / omega_max,
        omega_max,
        wall_s: t_start.elapsed().as_secs_f64(),
        stepping_s: rec.stepping_s,
        node_steps_per_s: nodes as f64 * plan.steps as f64 / rec.stepping_s.max(1e-12),
        energy: rec.energy,
        simd: sim.simd_name(),
    };
    Ok(RunOutput {
        traces: rec.traces,
        snapshots: rec.snapshots,
        stats,
    })
}

impl Stepper for Simulation {
    fn lattice(&self) -> &Lattice {
        &self.lattice
    }
    fn steps(&self) -> u64 {
        Simulation::steps(self)
    }
    fn time(&self) -> f64 {
        Simulation::time(self)
    }
    fn step(&mut self) {
        Simulation::step(self)
    }
    fn step_with_energy(&mut self) -> EnergySample {
        Simulation::step_with_energy(self)
    }
    fn is_finite(&self) -> bool {
        Simulation::is_finite(self)
    }
    #[inline]
    fn sample(&self, p: usize) -> [f64; 3] {
        [self.ux[p], self.uy[p], self.th[p]]
    }
}
