//! Time stepping of the modified lattice spring model.
//!
//! State is structure-of-arrays over the padded lattice grid (see [`crate::lattice`]):
//! displacements `u_x, u_y` (mm) and rotation `θ` (rad) at integer times, velocities
//! `v_x, v_y` (km/s = mm/µs) and angular velocity `ω` (rad/µs) at half times (leapfrog,
//! Eqs. 51–54). One step is one parallel sweep that reads the current displacements and writes
//! the next ones into a second buffer; the buffers are then swapped. Nothing is allocated
//! inside [`Simulation::step`].
//!
//! Boundary handling: missing bonds simply do not act (free); fixed nodes have Δt/m = Δt/I = 0
//! so they never move; sponge nodes multiply their velocities by `exp(−γΔt)` each step; a
//! periodic box refreshes its ghost rows and columns after every step.

pub mod field;
pub mod kernel;
pub mod record;
pub mod run;
pub mod source;

use std::sync::Arc;

use rayon::prelude::*;

use crate::lattice::{EdgeCondition, Lattice, DIRECTIONS, FULL_MASK};
use field::Field;
use kernel::{boundary_node, interior_run, Inputs, KernelConsts, RowOut, Stencil};
pub use source::{Source, SourceMode, Wavelet};

/// Everything that defines a run, in model units. Built by the config layer after validation.
#[derive(Debug, Clone)]
pub struct ModelSpec {
    /// Shared with the [`crate::config::Setup`] it came from (a run does not copy it).
    pub lattice: Arc<Lattice>,
    /// Normal stiffness Kn (kN/mm).
    pub kn: f64,
    /// Shear stiffness Ks (kN/mm).
    pub ks: f64,
    /// Node mass m (mg); per padded index, only entries of existing nodes are read.
    pub mass: PerNode,
    /// Rotational inertia I (mg·mm²), like `mass`.
    pub inertia: PerNode,
    pub edge: EdgeCondition,
    /// Cundall damping ζ ∈ [0, 1] (Eq. 57).
    pub zeta: f64,
    /// Time step Δt (µs).
    pub dt: f64,
    pub source: Option<Source>,
    /// Ω_max (rad/µs) the run reports, with Δt_cr = 2/Ω_max: for uniform parameters the
    /// infinite lattice's ([`crate::bloch::LatticeParams::omega_max`]).
    pub omega_max: f64,
}

/// A per-node quantity: one value at every node (the uniform lattice, with no per-node
/// array to build), or a value per padded index.
#[derive(Debug, Clone, PartialEq)]
pub enum PerNode {
    Uniform(f64),
    Values(Vec<f64>),
}

impl PerNode {
    /// The value at padded index `p`.
    #[inline]
    pub fn at(&self, p: usize) -> f64 {
        self.view().at(p)
    }

    /// A borrowed view, as [`record::step_factors`] takes it.
    pub fn view(&self) -> PerNodeRef<'_> {
        match self {
            PerNode::Uniform(v) => PerNodeRef::Uniform(*v),
            PerNode::Values(v) => PerNodeRef::Values(v),
        }
    }
}

/// A borrowed [`PerNode`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PerNodeRef<'a> {
    Uniform(f64),
    Values(&'a [f64]),
}

impl PerNodeRef<'_> {
    /// The value at padded index `p`.
    #[inline]
    pub fn at(&self, p: usize) -> f64 {
        match self {
            PerNodeRef::Uniform(v) => *v,
            PerNodeRef::Values(v) => v[p],
        }
    }
}

/// Which damping kernel a run uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DampingKernel {
    /// The damped kernel when ζ > 0, the undamped one when ζ = 0.
    Auto,
    /// Always the damped kernel (for verifying that ζ = 0 is bit-identical to no damping).
    AlwaysDamped,
}

#[derive(Debug, Clone, Copy)]
struct Run {
    /// Padded index of the first node.
    start: usize,
    len: usize,
    interior: bool,
}

/// Energies at a synchronised time (kN·mm = J·1e-3... in model units mg·mm²/µs² = kN·mm).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EnergySample {
    /// Time (µs).
    pub t: f64,
    pub kinetic_translation: f64,
    pub kinetic_rotation: f64,
    pub potential: f64,
    /// kinetic + potential.
    pub total: f64,
    /// The leapfrog invariant ½ v_{n+½}ᵀ M v_{n+½} + ½ u_nᵀ K u_{n+1}, exactly conserved by an
    /// undamped, unforced run.
    pub shadow: f64,
}

/// Partial sums of one energy pass (see [`Simulation::energy_sums`]).
#[derive(Debug, Clone, Copy, Default)]
struct EnergySums {
    potential: f64,
    cross: f64,
    kinetic_translation: f64,
    kinetic_rotation: f64,
    half_step: f64,
}

impl EnergySums {
    fn add(self, o: &EnergySums) -> EnergySums {
        EnergySums {
            potential: self.potential + o.potential,
            cross: self.cross + o.cross,
            kinetic_translation: self.kinetic_translation + o.kinetic_translation,
            kinetic_rotation: self.kinetic_rotation + o.kinetic_rotation,
            half_step: self.half_step + o.half_step,
        }
    }
}

/// A running simulation.
pub struct Simulation {
    pub lattice: Arc<Lattice>,
    consts: KernelConsts,
    mass: PerNode,
    inertia: PerNode,
    dtm: Field,
    dti: Field,
    decay: Field,
    runs: Vec<Run>,
    /// Per real row: range into `runs`.
    row_runs: Vec<(usize, usize)>,
    offsets: [[isize; 6]; 2],
    source: Option<Source>,
    pub damping_kernel: DampingKernel,
    // State.
    pub ux: Field,
    pub uy: Field,
    pub th: Field,
    pub vx: Field,
    pub vy: Field,
    pub w: Field,
    nx: Field,
    ny: Field,
    nt: Field,
    /// Scratch for energy sampling (previous half-step velocities).
    prev_v: [Vec<f64>; 3],
    step: u64,
    simd: Simd,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Simd {
    Baseline,
    #[cfg(target_arch = "x86_64")]
    Avx2,
    #[cfg(target_arch = "x86_64")]
    Avx512,
}

/// The widest instruction set the sweep may use: the CLI narrows it (`MLSM_NO_AVX512`,
/// `MLSM_NO_SIMD`) for every simulation of the process; the default is the widest the CPU has.
/// Results are the same bits on every path, so this only changes the speed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SimdLimit {
    /// Baseline code only (SSE2 on x86-64).
    Baseline,
    /// At most AVX2 + FMA.
    Avx2,
    /// The widest the CPU supports (AVX-512F, else AVX2 + FMA, else baseline).
    Widest,
}

static SIMD_LIMIT: std::sync::atomic::AtomicU8 = std::sync::atomic::AtomicU8::new(2);

/// Set the [`SimdLimit`] for simulations created from now on.
pub fn set_simd_limit(limit: SimdLimit) {
    let v = match limit {
        SimdLimit::Baseline => 0,
        SimdLimit::Avx2 => 1,
        SimdLimit::Widest => 2,
    };
    SIMD_LIMIT.store(v, std::sync::atomic::Ordering::Relaxed);
}

fn detect_simd() -> Simd {
    #[cfg(target_arch = "x86_64")]
    {
        let limit = SIMD_LIMIT.load(std::sync::atomic::Ordering::Relaxed);
        if limit >= 2
            && std::is_x86_feature_detected!("avx512f")
            && std::is_x86_feature_detected!("fma")
        {
            return Simd::Avx512;
        }
        if limit >= 1
            && std::is_x86_feature_detected!("avx2")
            && std::is_x86_feature_detected!("fma")
        {
            return Simd::Avx2;
        }
    }
    Simd::Baseline
}

/// Rows handled by one parallel task. Results do not depend on it.
const ROWS_PER_TASK: usize = 4;

impl Simulation {
    /// Set up a simulation at rest (all displacements zero) at t = 0.
    pub fn new(spec: ModelSpec) -> Simulation {
        let lat = spec.lattice;
        let total = lat.exists.len();
        let dt = spec.dt;
        // One arena (sim::field): slots 0–8 the state, 9–11 the coefficients; decay starts at 1.
        let mut fills = [0.0; 12];
        fills[11] = 1.0;
        let [ux, uy, th, vx, vy, w, nx, ny, nt, mut dtm, mut dti, mut decay]: [Field; 12] =
            Field::set(total, &fills).try_into().expect("twelve fields");
        record::step_factors(
            &lat,
            spec.edge,
            dt,
            &[spec.mass.view(), spec.inertia.view()],
            &mut [&mut dtm, &mut dti],
            &mut decay,
        );
        let force_node = spec
            .source
            .filter(|s| s.mode == SourceMode::Force)
            .map(|s| s.node);
        let mut runs = Vec::new();
        let mut row_runs = Vec::with_capacity(lat.ny);
        for j in 0..lat.ny {
            let first = runs.len();
            let mut cur: Option<Run> = None;
            for i in 0..lat.nx {
                let p = lat.index(i, j);
                let kind = if !lat.exists[p] {
                    None
                } else {
                    Some(lat.mask[p] == FULL_MASK && Some(p) != force_node)
                };
                match (kind, cur.as_mut()) {
                    (Some(int), Some(r)) if r.interior == int && int => r.len += 1,
                    (Some(int), _) => {
                        if let Some(r) = cur.take() {
                            runs.push(r);
                        }
                        cur = Some(Run {
                            start: p,
                            len: 1,
                            interior: int,
                        });
                    }
                    (None, _) => {
                        if let Some(r) = cur.take() {
                            runs.push(r);
                        }
                    }
                }
            }
            if let Some(r) = cur.take() {
                runs.push(r);
            }
            row_runs.push((first, runs.len()));
        }
        let offsets = [lat.offsets(false), lat.offsets(true)];
        let mut sim = Simulation {
            consts: KernelConsts {
                kn: spec.kn,
                ks: spec.ks,
                hd: 0.5 * lat.d,
                dt,
                zeta: spec.zeta,
            },
            mass: spec.mass,
            inertia: spec.inertia,
            dtm,
            dti,
            decay,
            runs,
            row_runs,
            offsets,
            source: spec.source,
            damping_kernel: DampingKernel::Auto,
            ux,
            uy,
            th,
            vx,
            vy,
            w,
            nx,
            ny,
            nt,
            prev_v: [Vec::new(), Vec::new(), Vec::new()],
            step: 0,
            simd: detect_simd(),
            lattice: lat,
        };
        sim.apply_source_at_start();
        sim
    }

    fn apply_source_at_start(&mut self) {
        if let Some((node, u)) = record::initial_displacement(self.source) {
            self.uy[node] = u;
        }
    }

    /// Time step Δt (µs).
    pub fn dt(&self) -> f64 {
        self.consts.dt
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.step
    }

    /// Current time (µs).
    pub fn time(&self) -> f64 {
        self.step as f64 * self.consts.dt
    }

    /// The instruction set the rows are swept with (runtime detection; same results either way).
    pub fn simd_name(&self) -> &'static str {
        match self.simd {
            Simd::Baseline => "baseline",
            #[cfg(target_arch = "x86_64")]
            Simd::Avx2 => "avx2",
            #[cfg(target_arch = "x86_64")]
            Simd::Avx512 => "avx512f",
        }
    }

    /// Use the given instruction set (for tests comparing variants bit for bit).
    #[doc(hidden)]
    pub fn force_simd(&mut self, name: &str) {
        self.simd = match name {
            #[cfg(target_arch = "x86_64")]
            "avx2"
                if std::is_x86_feature_detected!("avx2")
                    && std::is_x86_feature_detected!("fma") =>
            {
                Simd::Avx2
            }
            #[cfg(target_arch = "x86_64")]
            "avx512f" if std::is_x86_feature_detected!("avx512f") => Simd::Avx512,
            _ => Simd::Baseline,
        };
    }

    /// Set the state from a function of position: returns (u_x, u_y, θ) and (v_x, v_y, ω) at
    /// t = 0 and t = −Δt/2 respectively. Fixed nodes stay at rest. Ghosts of a periodic box
    /// are refreshed.
    pub fn set_state<F>(&mut self, f: F)
    where
        F: Fn(f64, f64) -> ([f64; 3], [f64; 3]),
    {
        for k in 0..self.lattice.nodes.len() {
            let p = self.lattice.nodes[k];
            if self.dtm[p] == 0.0 {
                continue;
            }
            let (x, y) = self.lattice.position(p);
            let (u, v) = f(x, y);
            (self.ux[p], self.uy[p], self.th[p]) = (u[0], u[1], u[2]);
            (self.vx[p], self.vy[p], self.w[p]) = (v[0], v[1], v[2]);
        }
        if self.lattice.periodic {
            fill_ghosts(&self.lattice, &mut self.ux);
            fill_ghosts(&self.lattice, &mut self.uy);
            fill_ghosts(&self.lattice, &mut self.th);
        }
    }

    /// Advance one time step.
    pub fn step(&mut self) {
        let t = self.time();
        let t_next = (self.step + 1) as f64 * self.consts.dt;
        let mut fy_extra = 0.0;
        let mut force_node = usize::MAX;
        if let Some(src) = self.source {
            if src.mode == SourceMode::Force {
                fy_extra = src.wavelet.value(t).unwrap_or(0.0);
                force_node = src.node;
            }
        }
        let damped = match self.damping_kernel {
            DampingKernel::Auto => self.consts.zeta > 0.0,
            DampingKernel::AlwaysDamped => true,
        };
        self.sweep(damped, force_node, fy_extra);
        if let Some(src) = self.source {
            if src.mode == SourceMode::Displacement {
                if let Some(u) = src.wavelet.value(t_next) {
                    let p = src.node;
                    self.vy[p] = (u - self.uy[p]) / self.consts.dt;
                    self.ny[p] = u;
                }
            }
        }
        if self.lattice.periodic {
            fill_ghosts(&self.lattice, &mut self.nx);
            fill_ghosts(&self.lattice, &mut self.ny);
            fill_ghosts(&self.lattice, &mut self.nt);
        }
        std::mem::swap(&mut self.ux, &mut self.nx);
        std::mem::swap(&mut self.uy, &mut self.ny);
        std::mem::swap(&mut self.th, &mut self.nt);
        self.step += 1;
    }

    fn sweep(&mut self, damped: bool, force_node: usize, fy_extra: f64) {
        let s = self.lattice.stride;
        let nrows = self.lattice.ny;
        let body = s..s * (nrows + 1);
        let chunk = s * ROWS_PER_TASK;
        let inp = Inputs {
            ux: &self.ux,
            uy: &self.uy,
            th: &self.th,
            dtm: &self.dtm,
            dti: &self.dti,
            decay: &self.decay,
            mask: &self.lattice.mask,
        };
        let ctx = SweepCtx {
            stencil: Stencil::new(&self.consts),
            runs: &self.runs,
            row_runs: &self.row_runs,
            offsets: &self.offsets,
            lattice: &self.lattice,
            force_node,
            fy_extra,
            stride: s,
            simd: self.simd,
        };
        self.vx[body.clone()]
            .par_chunks_mut(chunk)
            .zip(self.vy[body.clone()].par_chunks_mut(chunk))
            .zip(self.w[body.clone()].par_chunks_mut(chunk))
            .zip(self.nx[body.clone()].par_chunks_mut(chunk))
            .zip(self.ny[body.clone()].par_chunks_mut(chunk))
            .zip(self.nt[body].par_chunks_mut(chunk))
            .enumerate()
            .for_each(|(c, (((((vx, vy), w), ux), uy), th))| {
                let mut out = RowOut {
                    vx,
                    vy,
                    w,
                    ux,
                    uy,
                    th,
                };
                let j0 = c * ROWS_PER_TASK;
                let j1 = (j0 + ROWS_PER_TASK).min(nrows);
                if damped {
                    ctx.rows::<true>(&inp, &mut out, j0, j1);
                } else {
                    ctx.rows::<false>(&inp, &mut out, j0, j1);
                }
            });
    }

    /// Forces and moment on every node from the current displacements (kN, kN·mm), undamped.
    pub fn forces(&self) -> Vec<(usize, [f64; 3])> {
        let inp = Inputs {
            ux: &self.ux,
            uy: &self.uy,
            th: &self.th,
            dtm: &self.dtm,
            dti: &self.dti,
            decay: &self.decay,
            mask: &self.lattice.mask,
        };
        self.lattice
            .nodes
            .iter()
            .map(|&p| {
                let (_, j) = self.lattice.coords(p);
                let off = &self.offsets[self.lattice.row_shifted(j) as usize];
                let (fx, fy, m) = kernel::forces_at(&self.consts, &inp, p, off);
                (p, [fx, fy, m])
            })
            .collect()
    }

    /// Strain energy ½ Σ (Kn u_n² + Ks u_s²) of the current displacements (kN·mm).
    pub fn potential_energy(&self) -> f64 {
        let (ux, uy, th) = (&self.ux[..], &self.uy[..], &self.th[..]);
        self.energy_sums(ux, uy, th, ux, uy, th, None).potential
    }

    /// One pass over the nodes: Σ over bonds of ½ Kn u_n(a)² + ½ Ks u_s(a)², the same with
    /// the two states a and b (the leapfrog invariant's cross term) and, given the previous
    /// half-step velocities, the kinetic sums. Nodes are cut into fixed chunks summed in
    /// parallel and then in chunk order, so the sums do not depend on the thread count.
    #[allow(clippy::too_many_arguments)]
    fn energy_sums(
        &self,
        ax: &[f64],
        ay: &[f64],
        at: &[f64],
        bx: &[f64],
        by: &[f64],
        bt: &[f64],
        prev_v: Option<&[Vec<f64>; 3]>,
    ) -> EnergySums {
        const CHUNK: usize = 2048;
        let lat = &self.lattice;
        let (kn, ks, hd) = (self.consts.kn, self.consts.ks, self.consts.hd);
        let strain = |x: &[f64], y: &[f64], t: &[f64], p: usize, q: usize, b: usize| {
            let (nx, ny) = DIRECTIONS[b];
            let (dx, dy) = (x[p] - x[q], y[p] - y[q]);
            (dx * nx + dy * ny, -dx * ny + dy * nx + hd * (t[p] + t[q]))
        };
        let parts: Vec<EnergySums> = lat
            .nodes
            .par_chunks(CHUNK)
            .map(|nodes| {
                // Squares of the front's tiny tail would be subnormal (see FlushToZero).
                let _ftz = FlushToZero::new();
                let mut e = EnergySums::default();
                for &p in nodes {
                    let off = &self.offsets[lat.row_shifted(lat.coords(p).1) as usize];
                    for b in 0..3 {
                        if lat.mask[p] & (1 << b) == 0 {
                            continue;
                        }
                        let q = (p as isize + off[b]) as usize;
                        let (una, usa) = strain(ax, ay, at, p, q, b);
                        let (unb, usb) = strain(bx, by, bt, p, q, b);
                        e.potential += 0.5 * (kn * una * una + ks * usa * usa);
                        e.cross += 0.5 * (kn * una * unb + ks * usa * usb);
                    }
                    if let Some(prev) = prev_v {
                        let (m, i) = (self.mass.at(p), self.inertia.at(p));
                        let (vx, vy, w) = (self.vx[p], self.vy[p], self.w[p]);
                        let sx = 0.5 * (prev[0][p] + vx);
                        let sy = 0.5 * (prev[1][p] + vy);
                        let sw = 0.5 * (prev[2][p] + w);
                        e.kinetic_translation += 0.5 * m * (sx * sx + sy * sy);
                        e.kinetic_rotation += 0.5 * i * sw * sw;
                        e.half_step += 0.5 * (m * (vx * vx + vy * vy) + i * w * w);
                    }
                }
                e
            })
            .collect();
        parts
            .iter()
            .fold(EnergySums::default(), |acc, e| acc.add(e))
    }

    /// Advance one step and return the energies at the time *before* the step, with kinetic
    /// energy from the average of the half-step velocities on either side (synchronised).
    pub fn step_with_energy(&mut self) -> EnergySample {
        let t = self.time();
        if self.prev_v[0].len() != self.vx.len() {
            // Allocated on first use, outside the time loop's steady state.
            self.prev_v = [self.vx.to_vec(), self.vy.to_vec(), self.w.to_vec()];
        }
        self.prev_v[0].copy_from_slice(&self.vx);
        self.prev_v[1].copy_from_slice(&self.vy);
        self.prev_v[2].copy_from_slice(&self.w);
        self.step();
        // After the swap, (nx, ny, nt) hold u_n and (ux, uy, th) hold u_{n+1}.
        let e = self.energy_sums(
            &self.nx,
            &self.ny,
            &self.nt,
            &self.ux,
            &self.uy,
            &self.th,
            Some(&self.prev_v),
        );
        let (kt, kr) = (e.kinetic_translation, e.kinetic_rotation);
        EnergySample {
            t,
            kinetic_translation: kt,
            kinetic_rotation: kr,
            potential: e.potential,
            total: kt + kr + e.potential,
            shadow: e.half_step + e.cross,
        }
    }

    /// Whether every degree of freedom is finite.
    pub fn is_finite(&self) -> bool {
        self.lattice
            .nodes
            .iter()
            .all(|&p| self.ux[p].is_finite() && self.uy[p].is_finite() && self.th[p].is_finite())
    }

    /// Largest |u| over all nodes (mm).
    pub fn max_displacement(&self) -> f64 {
        self.lattice
            .nodes
            .iter()
            .map(|&p| self.ux[p].hypot(self.uy[p]))
            .fold(0.0, f64::max)
    }
}

struct SweepCtx<'a> {
    stencil: Stencil,
    runs: &'a [Run],
    row_runs: &'a [(usize, usize)],
    offsets: &'a [[isize; 6]; 2],
    lattice: &'a Lattice,
    force_node: usize,
    fy_extra: f64,
    stride: usize,
    simd: Simd,
}

impl SweepCtx<'_> {
    #[inline(always)]
    fn rows_body<const DAMPED: bool>(&self, inp: &Inputs, out: &mut RowOut, j0: usize, j1: usize) {
        let base = (j0 + 1) * self.stride;
        for j in j0..j1 {
            let off = &self.offsets[self.lattice.row_shifted(j as isize) as usize];
            let (r0, r1) = self.row_runs[j];
            for run in &self.runs[r0..r1] {
                if run.interior {
                    interior_run::<DAMPED>(
                        &self.stencil,
                        inp,
                        out,
                        run.start,
                        run.start - base,
                        run.len,
                        off,
                    );
                } else {
                    for p in run.start..run.start + run.len {
                        let extra = if p == self.force_node {
                            self.fy_extra
                        } else {
                            0.0
                        };
                        boundary_node::<DAMPED>(&self.stencil, inp, out, p, p - base, off, extra);
                    }
                }
            }
        }
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn rows_avx2<const DAMPED: bool>(
        &self,
        inp: &Inputs,
        out: &mut RowOut,
        j0: usize,
        j1: usize,
    ) {
        self.rows_body::<DAMPED>(inp, out, j0, j1)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,fma")]
    unsafe fn rows_avx512<const DAMPED: bool>(
        &self,
        inp: &Inputs,
        out: &mut RowOut,
        j0: usize,
        j1: usize,
    ) {
        self.rows_body::<DAMPED>(inp, out, j0, j1)
    }

    fn rows<const DAMPED: bool>(&self, inp: &Inputs, out: &mut RowOut, j0: usize, j1: usize) {
        let _ftz = FlushToZero::new();
        match self.simd {
            #[cfg(target_arch = "x86_64")]
            // SAFETY: Simd::Avx2 is only chosen after runtime detection of AVX2.
            Simd::Avx2 => unsafe { self.rows_avx2::<DAMPED>(inp, out, j0, j1) },
            #[cfg(target_arch = "x86_64")]
            // SAFETY: Simd::Avx512 is only chosen after runtime detection of AVX-512F.
            Simd::Avx512 => unsafe { self.rows_avx512::<DAMPED>(inp, out, j0, j1) },
            Simd::Baseline => self.rows_body::<DAMPED>(inp, out, j0, j1),
        }
    }
}

/// Subnormal numbers flushed to zero (inputs and results) while this guard lives, on this
/// thread; the previous mode is restored on drop.
///
/// A wave front in an explicit lattice drags a tail that falls off super-exponentially ahead
/// of it, one node per step, so every run passes through a band of subnormal values
/// (|u| < 2.2e-308 mm), and on x86 every operation on them is a slow microcode assist. Flushed,
/// they become exact zeros, physically the same field. The x86 control register (MXCSR)
/// governs scalar and vector code alike, so every instruction-set path flushes identically.
struct FlushToZero {
    #[cfg(target_arch = "x86_64")]
    saved: u32,
}

impl FlushToZero {
    /// MXCSR bits FTZ (15) and DAZ (6).
    #[cfg(target_arch = "x86_64")]
    const BITS: u32 = (1 << 15) | (1 << 6);

    #[inline(always)]
    fn new() -> FlushToZero {
        #[cfg(target_arch = "x86_64")]
        {
            let mut saved: u32 = 0;
            // SAFETY: stmxcsr/ldmxcsr read and write the calling thread's SSE control word
            // through a valid pointer; FTZ and DAZ only change how subnormals are rounded.
            unsafe {
                std::arch::asm!("stmxcsr [{}]", in(reg) &mut saved, options(nostack));
                let on = saved | Self::BITS;
                std::arch::asm!("ldmxcsr [{}]", in(reg) &on, options(nostack, readonly));
            }
            FlushToZero { saved }
        }
        #[cfg(not(target_arch = "x86_64"))]
        FlushToZero {}
    }
}

impl Drop for FlushToZero {
    #[inline(always)]
    fn drop(&mut self) {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: restores the control word saved in `new` on the same thread.
        unsafe {
            std::arch::asm!("ldmxcsr [{}]", in(reg) &self.saved, options(nostack, readonly));
        }
    }
}

/// Copy wrapped values into the ghost columns and rows of a periodic box.
fn fill_ghosts(lat: &Lattice, f: &mut [f64]) {
    let (s, nx, ny) = (lat.stride, lat.nx, lat.ny);
    for j in 0..ny {
        let r = (j + 1) * s;
        f[r] = f[r + nx];
        f[r + nx + 1] = f[r + 1];
    }
    f.copy_within(ny * s..(ny + 1) * s, 0);
    f.copy_within(s..2 * s, (ny + 1) * s);
}

#[cfg(test)]
mod tests;
