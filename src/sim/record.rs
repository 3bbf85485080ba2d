//! One recording loop for every time stepper: the lattice spring model
//! ([`super::Simulation`]) and the FEM cross-check ([`crate::fem::FemSimulation`]) both
//! implement [`Stepper`], and [`record`] steps either one through a [`RecordPlan`]: receiver
//! traces every `sample_every` steps, snapshots at their steps, energy samples, a finiteness
//! check every [`FINITE_CHECK_EVERY`] steps and at the end, and progress reports.
//!
//! The set-up both steppers share ([`step_factors`]: Δt/m with held nodes, the sponge's
//! velocity decay; [`initial_displacement`]: the displacement source at t = 0) is here too,
//! so it exists once.

use std::time::Instant;

use rayon::prelude::*;

use super::run::{Receiver, RunOutput, RunStats, Snapshot, Traces};
use super::{EnergySample, PerNodeRef, Source, SourceMode};
use crate::lattice::{EdgeCondition, Lattice};

/// What a run records, in steps of its Δt.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordPlan {
    /// Steps to take.
    pub steps: u64,
    /// Record the receivers every this many steps (0 is taken as 1).
    pub sample_every: u64,
    /// The receivers, in trace order.
    pub receivers: Vec<Receiver>,
    /// Snapshot steps with their requested times (µs), in any order.
    pub snapshots: Vec<(u64, f64)>,
    /// Number of energy samples over the run (0: none).
    pub energy_samples: u32,
}

/// A time stepper on the lattice's nodes.
pub trait Stepper {
    /// The lattice whose padded indices the state uses.
    fn lattice(&self) -> &Lattice;
    /// Steps taken.
    fn steps(&self) -> u64;
    /// Current time (µs).
    fn time(&self) -> f64;
    /// One step.
    fn step(&mut self);
    /// One step, with the energies at the synchronised time.
    fn step_with_energy(&mut self) -> EnergySample;
    /// Whether every degree of freedom is finite.
    fn is_finite(&self) -> bool;
    /// (u_x (mm), u_y (mm), θ (rad)) at padded index `p`.
    fn sample(&self, p: usize) -> [f64; 3];
}

/// How often (steps) the whole state is checked for non-finite values.
pub const FINITE_CHECK_EVERY: u64 = 256;

/// What [`record`] gives.
#[derive(Debug, Clone)]
pub struct Recording {
    pub traces: Traces,
    pub snapshots: Vec<Snapshot>,
    pub energy: Vec<EnergySample>,
    /// Wall time of the time stepping (s).
    pub stepping_s: f64,
    /// Steps taken and the stepper's node count.
    pub steps: u64,
    pub nodes: usize,
}

/// What a stepper reports about its model in [`RunStats`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Figures {
    /// Bonds (lattice) or mesh edges (FEM).
    pub bonds: usize,
    /// Δt, Δt_cr (µs) and Ω_max (rad/µs).
    pub dt: f64,
    pub dt_crit: f64,
    pub omega_max: f64,
    /// The instruction set of the sweep.
    pub simd: &'static str,
}

impl Recording {
    /// The run's output, its wall time counted from `t_start`.
    pub fn output(self, t_start: Instant, f: Figures) -> RunOutput {
        let nodes = self.nodes;
        RunOutput {
            stats: RunStats {
                steps: self.steps,
                nodes,
                bonds: f.bonds,
                dt: f.dt,
                dt_crit: f.dt_crit,
                omega_max: f.omega_max,
                wall_s: t_start.elapsed().as_secs_f64(),
                stepping_s: self.stepping_s,
                node_steps_per_s: nodes as f64 * self.steps as f64 / self.stepping_s.max(1e-12),
                energy: self.energy,
                simd: f.simd,
            },
            traces: self.traces,
            snapshots: self.snapshots,
        }
    }
}

/// The state became non-finite at `t_us`, after `step` steps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NonFinite {
    pub t_us: f64,
    pub step: u64,
}

/// Step `sim` through `plan`. `progress(done, total)` is called now and then.
pub fn record<S: Stepper + Send>(
    sim: &mut S,
    plan: &RecordPlan,
    progress: impl FnMut(u64, u64) + Send,
) -> Result<Recording, NonFinite> {
    // The whole loop runs on a worker of the thread pool: from any other thread, every step's
    // parallel sweep would be a hand-over to the pool and a wait for it, two context switches
    // per step (docs/performance.md, change 7).
    rayon::scope(|_| record_on_worker(sim, plan, progress))
}

fn record_on_worker<S: Stepper>(
    sim: &mut S,
    plan: &RecordPlan,
    mut progress: impl FnMut(u64, u64),
) -> Result<Recording, NonFinite> {
    let steps = plan.steps;
    let sample_every = plan.sample_every.max(1);
    let nrec = plan.receivers.len();
    let n_samples = (steps / sample_every + 1) as usize;
    let mut times = Vec::with_capacity(n_samples);
    let mut data = Vec::with_capacity(n_samples * nrec);
    let sample = |sim: &S, times: &mut Vec<f64>, data: &mut Vec<[f64; 3]>| {
        times.push(sim.time());
        data.extend(plan.receivers.iter().map(|r| sim.sample(r.node)));
    };
    let mut pending = plan.snapshots.clone();
    pending.sort_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)));
    let mut next_snap = 0;
    let mut snapshots = Vec::new();
    let mut take_snapshots = |sim: &S, out: &mut Vec<Snapshot>| {
        while let Some(&(step, requested)) = pending.get(next_snap) {
            if step != sim.steps() {
                break;
            }
            let nodes = &sim.lattice().nodes;
            let component = |c: usize| nodes.iter().map(|&p| sim.sample(p)[c]).collect();
            out.push(Snapshot {
                requested,
                t: sim.time(),
                ux: component(0),
                uy: component(1),
                th: component(2),
            });
            next_snap += 1;
        }
    };
    // Energy every this many steps, from step 0; none when no samples are asked for.
    let energy_every =
        (plan.energy_samples > 0).then(|| (steps / plan.energy_samples as u64).max(1));
    let mut energy = Vec::new();
    sample(sim, &mut times, &mut data);
    take_snapshots(sim, &mut snapshots);
    let t_loop = Instant::now();
    let report_every = (steps / 200).max(1);
    for n in 0..steps {
        if energy_every.is_some_and(|e| n % e == 0) {
            energy.push(sim.step_with_energy());
        } else {
            sim.step();
        }
        let done = n + 1;
        if done % sample_every == 0 {
            sample(sim, &mut times, &mut data);
        }
        take_snapshots(sim, &mut snapshots);
        if (done % FINITE_CHECK_EVERY == 0 || done == steps) && !sim.is_finite() {
            return Err(NonFinite {
                t_us: sim.time(),
                step: done,
            });
        }
        if done % report_every == 0 {
            progress(done, steps);
        }
    }
    Ok(Recording {
        traces: Traces {
            times,
            receivers: plan.receivers.clone(),
            data,
        },
        snapshots,
        energy,
        stepping_s: t_loop.elapsed().as_secs_f64(),
        steps,
        nodes: sim.lattice().node_count(),
    })
}

/// Fill the per-node factors of an explicit step, per padded index, in place (the arrays
/// come preallocated, `dt_over` zeroed and `decay` at 1): `dt_over[k][p] = Δt/masses[k][p]`
/// at the nodes with mass (Δt/m, Δt/I, …), 0 at the nodes held fixed (the outer boundary for
/// [`EdgeCondition::Fixed`]); and the sponge's velocity decay exp(−γΔt), γ(δ) = γ_max
/// (1 − δ/W)² within W of the outer edge.
pub fn step_factors(
    lat: &Lattice,
    edge: EdgeCondition,
    dt: f64,
    masses: &[PerNodeRef],
    dt_over: &mut [&mut [f64]],
    decay: &mut [f64],
) {
    for (m, out) in masses.iter().zip(dt_over.iter_mut()) {
        match *m {
            PerNodeRef::Uniform(m) => {
                if m > 0.0 {
                    let q = dt / m;
                    for &p in &lat.nodes {
                        out[p] = q;
                    }
                }
            }
            PerNodeRef::Values(v) => {
                for &p in &lat.nodes {
                    if v[p] > 0.0 {
                        out[p] = dt / v[p];
                    }
                }
            }
        }
    }
    if let EdgeCondition::Absorbing { width, strength } = edge {
        // Rows in parallel (an exp per sponge node is most of the set-up); each row writes
        // only its own slots, so the values do not depend on the thread count.
        let s = lat.stride;
        decay[s..s * (lat.ny + 1)]
            .par_chunks_mut(s)
            .enumerate()
            .for_each(|(j, row)| {
                for (p, x, y) in lat.row_nodes(j) {
                    if let Some(delta) = lat.distance_to_outer_edge(x, y) {
                        if delta < width {
                            let r = 1.0 - delta.max(0.0) / width;
                            row[p - (j + 1) * s] = (-strength * r * r * dt).exp();
                        }
                    }
                }
            });
    }
    if edge == EdgeCondition::Fixed {
        for p in lat.outer_boundary() {
            for out in dt_over.iter_mut() {
                out[p] = 0.0;
            }
        }
    }
}

/// The prescribed displacement of a displacement source at t = 0: (node, u_y).
pub fn initial_displacement(source: Option<Source>) -> Option<(usize, f64)> {
    let src = source.filter(|s| s.mode == SourceMode::Displacement)?;
    src.wavelet.value(0.0).map(|u| (src.node, u))
}
