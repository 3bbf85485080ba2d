//! One recording loop for every time stepper: the lattice spring model
//! ([`super::Simulation`]) and the FEM cross-check ([`crate::fem::FemSimulation`]) both
//! implement [`Stepper`], and [`record`] steps either one through a [`RecordPlan`]: receiver
//! traces every `sample_every` steps, snapshots at their steps, energy samples, a finiteness
//! check every [`FINITE_CHECK_EVERY`] steps and at the end, and progress reports.
//!
//! The set-up both steppers share (Δt/m with held nodes, the sponge's velocity decay, the
//! displacement source's value at t = 0) is here too, so it exists once.

use std::time::Instant;

use super::run::{Receiver, Snapshot, Traces};
use super::{EnergySample, Source, SourceMode};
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
}

/// The state became non-finite at `t_us`, after `step` steps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NonFinite {
    pub t_us: f64,
    pub step: u64,
}

/// Step `sim` through `plan`. `progress(done, total)` is called now and then.
pub fn record<S: Stepper>(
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
    let energy_every = if plan.energy_samples == 0 {
        u64::MAX
    } else {
        (steps / plan.energy_samples as u64).max(1)
    };
    let mut energy = Vec::new();
    sample(sim, &mut times, &mut data);
    take_snapshots(sim, &mut snapshots);
    let t_loop = Instant::now();
    let report_every = (steps / 200).max(1);
    for n in 0..steps {
        if n % energy_every == 0 {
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
    })
}

/// What the edge condition does to an explicit step, per padded index: the sponge's velocity
/// decay exp(−γΔt), γ(δ) = γ_max (1 − δ/W)² within W of the outer edge (1 elsewhere), and the
/// nodes held fixed (the outer boundary for [`EdgeCondition::Fixed`]), whose Δt/m is 0.
#[derive(Debug, Clone, PartialEq)]
pub struct EdgeFactors {
    pub decay: Vec<f64>,
    pub held: Vec<usize>,
}

impl EdgeFactors {
    pub fn new(lat: &Lattice, edge: EdgeCondition, dt: f64) -> EdgeFactors {
        let mut decay = vec![1.0; lat.exists.len()];
        if let EdgeCondition::Absorbing { width, strength } = edge {
            for &p in &lat.nodes {
                let (x, y) = lat.position(p);
                if let Some(delta) = lat.distance_to_outer_edge(x, y) {
                    if delta < width {
                        let r = 1.0 - delta.max(0.0) / width;
                        decay[p] = (-strength * r * r * dt).exp();
                    }
                }
            }
        }
        let held = if edge == EdgeCondition::Fixed {
            lat.outer_boundary()
        } else {
            Vec::new()
        };
        EdgeFactors { decay, held }
    }

    /// Δt/m per padded index for the masses (or inertias) `mass`: 0 at held nodes, at
    /// entries without mass and off the nodes.
    pub fn dt_over(&self, lat: &Lattice, dt: f64, mass: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; lat.exists.len()];
        for &p in &lat.nodes {
            if mass[p] > 0.0 {
                out[p] = dt / mass[p];
            }
        }
        for &p in &self.held {
            out[p] = 0.0;
        }
        out
    }
}

/// The prescribed displacement of a displacement source at t = 0: (node, u_y).
pub fn initial_displacement(source: Option<Source>) -> Option<(usize, f64)> {
    let src = source.filter(|s| s.mode == SourceMode::Displacement)?;
    src.wavelet.value(0.0).map(|u| (src.node, u))
}
