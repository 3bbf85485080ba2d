//! A whole run from a validated [`Setup`]: time stepping, receiver recording, energy
//! sampling and snapshots. No I/O; progress goes through an observer callback.

use std::time::Instant;

use super::{EnergySample, Simulation};
use crate::config::{Receiver, Setup};
use crate::error::PhysicalFailure;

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

/// How often (steps) the whole state is checked for non-finite values.
const FINITE_CHECK_EVERY: u64 = 256;

/// Run the simulation described by `setup`. `progress(done, total)` is called now and then.
pub fn execute(
    setup: &Setup,
    progress: impl FnMut(u64, u64) + Send,
) -> Result<RunOutput, PhysicalFailure> {
    // The whole loop runs on a worker of the thread pool: from any other thread, every step's
    // parallel sweep would be a hand-over to the pool and a wait for it (two context switches
    // per step).
    rayon::scope(|_| execute_on_worker(setup, progress))
}

fn execute_on_worker(
    setup: &Setup,
    mut progress: impl FnMut(u64, u64),
) -> Result<RunOutput, PhysicalFailure> {
    let t_start = Instant::now();
    let mut sim = Simulation::new(setup.model());
    let nrec = setup.receivers.len();
    let n_samples = (setup.steps / setup.sample_every + 1) as usize;
    let mut times = Vec::with_capacity(n_samples);
    let mut data = Vec::with_capacity(n_samples * nrec);
    let record = |sim: &Simulation, times: &mut Vec<f64>, data: &mut Vec<[f64; 3]>| {
        times.push(sim.time());
        for r in &setup.receivers {
            data.push([sim.ux[r.node], sim.uy[r.node], sim.th[r.node]]);
        }
    };
    let mut snapshots = Vec::new();
    let mut pending: Vec<(u64, f64)> = setup.snapshots.clone();
    pending.sort_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)));
    let take_snapshots =
        |sim: &Simulation, pending: &mut Vec<(u64, f64)>, out: &mut Vec<Snapshot>| {
            while let Some(&(step, requested)) = pending.first() {
                if step != sim.steps() {
                    break;
                }
                let nodes = &sim.lattice.nodes;
                out.push(Snapshot {
                    requested,
                    t: sim.time(),
                    ux: nodes.iter().map(|&p| sim.ux[p]).collect(),
                    uy: nodes.iter().map(|&p| sim.uy[p]).collect(),
                    th: nodes.iter().map(|&p| sim.th[p]).collect(),
                });
                pending.remove(0);
            }
        };
    let energy_every = if setup.energy_samples == 0 {
        u64::MAX
    } else {
        (setup.steps / setup.energy_samples as u64).max(1)
    };
    let mut energy = Vec::new();
    record(&sim, &mut times, &mut data);
    take_snapshots(&sim, &mut pending, &mut snapshots);
    let t_loop = Instant::now();
    let report_every = (setup.steps / 200).max(1);
    for n in 0..setup.steps {
        if n % energy_every == 0 {
            energy.push(sim.step_with_energy());
        } else {
            sim.step();
        }
        let done = n + 1;
        if done % setup.sample_every == 0 {
            record(&sim, &mut times, &mut data);
        }
        take_snapshots(&sim, &mut pending, &mut snapshots);
        if (done % FINITE_CHECK_EVERY == 0 || done == setup.steps) && !sim.is_finite() {
            return Err(PhysicalFailure::NonFinite {
                t_us: sim.time(),
                step: done,
            });
        }
        if done % report_every == 0 {
            progress(done, setup.steps);
        }
    }
    let stepping_s = t_loop.elapsed().as_secs_f64();
    let nodes = sim.lattice.node_count();
    let stats = RunStats {
        steps: setup.steps,
        nodes,
        bonds: sim.lattice.bond_count(),
        dt: setup.dt,
        dt_crit: setup.dt_crit,
        omega_max: setup.omega_max,
        wall_s: t_start.elapsed().as_secs_f64(),
        stepping_s,
        node_steps_per_s: nodes as f64 * setup.steps as f64 / stepping_s.max(1e-12),
        energy,
        simd: sim.simd_name(),
    };
    Ok(RunOutput {
        traces: Traces {
            times,
            receivers: setup.receivers.clone(),
            data,
        },
        snapshots,
        stats,
    })
}
