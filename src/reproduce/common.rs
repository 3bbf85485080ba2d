//! What the studies of Figs. 1, 4–8, 10 and 11 and Table 2 share: the paper's inputs, the two
//! half-disc models they run, parallel runs, and small table and figure helpers (no I/O).
//!
//! # Models
//! Every run is a configuration built here as TOML text and validated by
//! [`crate::config::load`], then stepped by [`crate::config::Setup::run`]; independent runs of
//! a study go through rayon (`par_iter`), and every run is itself bit-identical for any thread
//! count, so the outputs do not depend on `--threads`.
//! - **Paper model** (Figs. 4–6, 8): the half-disc of Fig. 3 with an absorbing arc (sponge;
//!   the paper does not state its arc condition), the paper's source as written (Eq. 60 or 61,
//!   T = 0.5 µs, f = 2 MHz, no delay), Δt = 10 ns, 10 µs, surface receivers. Full: R = 20 mm,
//!   d = 0.08 mm, Table 2's m = 49.72 mg and I = 0.04 mg·mm². Quick: R = 14 mm, d = 0.2 mm,
//!   m from copper's cell density (8970 kg/m³), I = I⁰ = m d²/8.
//! - **Picking model** (Figs. 7, 10, 11): the same half-disc with a buried line of receivers
//!   at 45° below the surface (S cannot be picked on the surface line, which the Rayleigh
//!   pulse dominates: docs/physics.md) plus a surface line for the Rayleigh peak, and a Ricker
//!   delayed to start at rest (the paper's starts at u(0) = 0.33·A0). Full: R = 20 mm,
//!   d = 0.08 mm, 2 MHz, receivers 4–14 mm. Quick: R = 12 mm, d = 0.2 mm, 1 MHz (so that the
//!   source sits at the same fraction of the rotational resonance Ω_r as the full model's),
//!   receivers 3–8 mm. Velocities are least-squares fits of the picks
//!   ([`crate::analysis::analyze`]): P first break, S onset (buried), R peak (surface).
//! - "Without rotation" (the paper's classical LSM) is I = 10⁴·I⁰, which freezes the node
//!   rotation at the source frequencies (Ω_r ≪ ω): Sec. 4 of the paper sets "the lattice node
//!   inertia to a significant value" for it.

use rayon::prelude::*;

use super::{NamedFigure, ReportRow, ReproduceError, Scale};
use crate::analysis::dispersion::{Branches, Wave};
use crate::analysis::{analyze, Analysis};
use crate::bloch::LatticeParams;
use crate::config::{self, Override, RawConfig, Setup, Value};
use crate::error::ConfigError;
use crate::plot::Figure;
use crate::sim::run::RunOutput;

/// Copper, Table 1: c_P/c_S = 4965/2572.
pub const COPPER_RATIO: f64 = 1.9304;
/// I/I⁰ standing for "without rotation" (frozen rotation at the source frequencies).
pub const FROZEN_INERTIA_RATIO: f64 = 1.0e4;
/// Table 2 (docs/physics.md's reading): d (mm), m (mg), I (mg·mm²), Kn (kN/mm), ξ, ζ.
pub const TABLE2: Table2 = Table2 {
    d: 0.08,
    mass: 49.72,
    inertia: 0.04,
    kn: 77_890.0,
    ks: 15_580.0,
    zeta: 0.12,
};
/// Copper's density (kg/m³, Table 1).
pub const COPPER_DENSITY: f64 = 8970.0;

/// Table 2's inputs in mm, mg, kN/mm.
#[derive(Debug, Clone, Copy)]
pub struct Table2 {
    pub d: f64,
    pub mass: f64,
    pub inertia: f64,
    pub kn: f64,
    pub ks: f64,
    pub zeta: f64,
}

// ---------------------------------------------------------------------------------------
// Models and runs
// ---------------------------------------------------------------------------------------

#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum MassSpec {
    /// Node mass (mg).
    Mass(f64),
    /// Cell density (kg/m³ at 1 m thickness).
    Density(f64),
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum InertiaSpec {
    /// I (mg·mm²).
    Abs(f64),
    /// I/I⁰.
    Ratio(f64),
}

#[derive(Debug, Clone, PartialEq)]
pub(super) struct Model {
    pub(super) d: f64,
    pub(super) radius: f64,
    pub(super) sponge: f64,
    pub(super) mass: MassSpec,
    pub(super) inertia: InertiaSpec,
    pub(super) xi: f64,
    pub(super) zeta: f64,
    pub(super) duration: f64,
    /// Fixed Δt (µs), or `None` for 0.5·Δt_cr.
    pub(super) dt: Option<f64>,
    pub(super) sample: f64,
    pub(super) wavelet: &'static str,
    pub(super) freq: f64,
    pub(super) period: f64,
    pub(super) delay: f64,
    /// Surface line (start, stop, step) in mm.
    pub(super) surface: Option<(f64, f64, f64)>,
    /// Buried points (mm).
    pub(super) points: Vec<[f64; 2]>,
}

impl Model {
    /// The model as a typed configuration: the parts every model shares ([`MODEL_BASE`])
    /// with this model's values set as typed overrides.
    pub(super) fn raw(&self, name: &str) -> Result<RawConfig, ConfigError> {
        let num = |t: f64| toml::Value::Float(t);
        let mut ov = vec![
            Override::new("lattice.spacing", self.d)?,
            Override::new("lattice.radius", self.radius)?,
            match self.mass {
                MassSpec::Mass(m) => Override::new("lattice.mass", m)?,
                MassSpec::Density(r) => Override::new("lattice.density", r)?,
            },
            match self.inertia {
                InertiaSpec::Abs(i) => Override::new("lattice.inertia", i)?,
                InertiaSpec::Ratio(r) => Override::new("lattice.inertia_ratio", r)?,
            },
            Override::new("lattice.normal_stiffness", TABLE2.kn)?,
            Override::new("lattice.stiffness_ratio", self.xi)?,
            Override::new("boundary.sponge_width", self.sponge)?,
            Override::new("damping.zeta", self.zeta)?,
            Override::new("time.duration", self.duration)?,
            match self.dt {
                Some(dt) => Override::new("time.dt", dt)?,
                None => Override::new("time.safety", 0.5)?,
            },
            Override::new("time.sample_interval", self.sample)?,
            Override::new("source.wavelet", self.wavelet)?,
            Override::new("source.frequency", self.freq)?,
            Override::new("source.period", self.period)?,
            Override::new("source.delay", self.delay)?,
        ];
        if let Some((a, b, c)) = self.surface {
            let mut t = toml::Table::new();
            t.insert("start".into(), num(a));
            t.insert("stop".into(), num(b));
            t.insert("step".into(), num(c));
            ov.push(Override::new("receivers.surface", Value::Toml(t.into()))?);
        }
        let points = self
            .points
            .iter()
            .map(|p| toml::Value::Array(vec![num(p[0]), num(p[1])]))
            .collect();
        ov.push(Override::new(
            "receivers.points",
            Value::Toml(toml::Value::Array(points)),
        )?);
        config::parse_raw(MODEL_BASE, name, &ov)
    }
}

/// What every reproduction model shares; [`Model::raw`] adds the rest.
const MODEL_BASE: &str = r#"version = 1
[lattice]
domain = "half-disc"
[boundary]
edge = "absorbing"
sponge_strength = 10.0
[source]
mode = "displacement"
amplitude = 0.001
x = 0.0
y = 0.0
[output]
snapshots = []
energy_samples = 0
[analysis]
min_distance = 1.0
"#;

/// The paper model (module docs) with its Ricker as written, surface receivers 0, 5, 10 mm.
pub(super) fn paper_model(scale: Scale) -> Model {
    let (d, radius, sponge, mass, inertia) = match scale {
        Scale::Full => (
            TABLE2.d,
            20.0,
            4.0,
            MassSpec::Mass(TABLE2.mass),
            InertiaSpec::Abs(TABLE2.inertia),
        ),
        Scale::Quick => (
            0.2,
            14.0,
            3.0,
            MassSpec::Density(COPPER_DENSITY),
            InertiaSpec::Ratio(1.0),
        ),
    };
    Model {
        d,
        radius,
        sponge,
        mass,
        inertia,
        xi: 0.2,
        zeta: 0.0,
        duration: 10.0,
        dt: Some(0.01),
        sample: 0.01,
        wavelet: "ricker",
        freq: 2.0,
        period: 0.5,
        delay: 0.0,
        surface: Some((0.0, 10.0, 5.0)),
        points: Vec::new(),
    }
}

/// The picking model (module docs).
pub(super) fn picking_model(scale: Scale) -> Model {
    let mut m = paper_model(scale);
    let (dists, duration, freq, period, radius): (Vec<f64>, f64, f64, f64, f64) = match scale {
        Scale::Full => (vec![4.0, 6.0, 8.0, 10.0, 12.0, 14.0], 12.0, 2.0, 0.5, 20.0),
        Scale::Quick => (vec![3.0, 4.0, 5.0, 6.0, 7.0, 8.0], 8.0, 1.0, 1.0, 12.0),
    };
    let s = std::f64::consts::FRAC_1_SQRT_2;
    m.points = dists.iter().map(|r| [r * s, -r * s]).collect();
    m.surface = Some((dists[0], dists[dists.len() - 1], dists[1] - dists[0]));
    m.duration = duration;
    m.freq = freq;
    m.period = period;
    m.delay = 0.5;
    m.radius = radius;
    if scale == Scale::Quick {
        m.dt = Some(0.02);
        m.sample = 0.02;
    }
    m
}

pub(super) fn fail(study: &str, e: impl std::fmt::Display) -> ReproduceError {
    ReproduceError::Study {
        study: study.to_string(),
        message: e.to_string(),
    }
}

/// One validated run.
pub(super) struct Run {
    pub(super) setup: Setup,
    pub(super) out: RunOutput,
}

impl Run {
    /// Vertical displacement (mm) of receiver `r`.
    pub(super) fn uy(&self, r: usize) -> Vec<f64> {
        self.out.traces.component(r, 1)
    }

    /// The receiver whose surface offset is nearest `x` (mm).
    pub(super) fn surface_index(&self, x: f64) -> Option<usize> {
        let mut best: Option<(usize, f64)> = None;
        for (i, r) in self.setup.receivers.iter().enumerate() {
            if let Some(o) = r.offset {
                let e = (o - x).abs();
                if best.is_none_or(|(_, b)| e < b) {
                    best = Some((i, e));
                }
            }
        }
        best.map(|b| b.0)
    }

    pub(super) fn analysis(&self, study: &str) -> Result<Analysis, ReproduceError> {
        let settings = self.setup.analysis_settings();
        analyze(&self.setup, &self.out.traces, &settings).map_err(|e| fail(study, e))
    }
}

/// Run every model (in parallel; outputs in input order).
pub(super) fn run_all(study: &str, models: &[Model]) -> Result<Vec<Run>, ReproduceError> {
    models
        .par_iter()
        .enumerate()
        .map(|(i, m)| {
            let name = format!("{study} run {i}");
            let setup = m
                .raw(&name)
                .and_then(|raw| Setup::from_raw(&raw, &name))
                .map_err(|e| fail(study, e))?;
            let out = setup.run(|_, _| {}).map_err(|e| fail(study, e))?;
            Ok(Run { setup, out })
        })
        .collect()
}

// ---------------------------------------------------------------------------------------
// Small helpers
// ---------------------------------------------------------------------------------------

#[allow(clippy::too_many_arguments)] // one argument per column of the report table
pub(super) fn row(
    id: &str,
    quantity: &str,
    paper: &str,
    paper_value: Option<f64>,
    ours: f64,
    unit: &str,
    tolerance: f64,
    cause: String,
) -> ReportRow {
    ReportRow {
        id: id.to_string(),
        quantity: quantity.to_string(),
        paper: paper.to_string(),
        paper_value,
        ours,
        unit: unit.to_string(),
        tolerance,
        cause,
    }
}

/// Tolerance of a closed-form number (evaluated in f64).
pub(super) const TOL_EXACT: f64 = 1e-12;
/// Tolerance of a simulated number: runs are deterministic and thread-independent, so a re-run
/// gives the same bits; the margin only absorbs text round trips.
pub(super) const TOL_RUN: f64 = 1e-9;

/// CSV text from a header and rows of numbers (shortest round-trip floats).
pub(super) fn csv(header: &[&str], rows: &[Vec<f64>]) -> String {
    let mut s = header.join(",");
    s.push('\n');
    for r in rows {
        let cells: Vec<String> = r.iter().map(|v| fmt_csv(*v)).collect();
        s.push_str(&cells.join(","));
        s.push('\n');
    }
    s
}

pub(super) fn fmt_csv(v: f64) -> String {
    if v.is_finite() {
        format!("{v:?}")
    } else {
        String::new()
    }
}

/// `opt` as a number, NaN when absent (plotted as a gap, written as an empty CSV cell).
pub(super) fn or_nan(o: Option<f64>) -> f64 {
    o.unwrap_or(f64::NAN)
}

pub(super) fn figure(name: &str, figure: Figure, width: u32, height: u32) -> NamedFigure {
    NamedFigure {
        name: name.to_string(),
        figure,
        width,
        height,
    }
}

pub(super) fn scale_note(scale: Scale) -> &'static str {
    match scale {
        Scale::Full => "full scale (the paper's model sizes)",
        Scale::Quick => "quick scale (coarse CI-sized models; not the paper's sizes)",
    }
}

pub(super) fn fmt4(v: f64) -> String {
    super::report::fmt_sig(v, 4)
}

/// Normalised inner product ⟨a, b⟩/(‖a‖‖b‖) over index range `r`; 0 if either is zero.
pub(super) fn similarity(a: &[f64], b: &[f64], r: std::ops::Range<usize>) -> f64 {
    let (mut ab, mut aa, mut bb) = (0.0, 0.0, 0.0);
    for i in r {
        ab += a[i] * b[i];
        aa += a[i] * a[i];
        bb += b[i] * b[i];
    }
    if aa == 0.0 || bb == 0.0 {
        0.0
    } else {
        ab / (aa * bb).sqrt()
    }
}

/// Index of the first time ≥ t.
pub(super) fn index_at(times: &[f64], t: f64) -> usize {
    times.partition_point(|&x| x < t)
}

/// P and S phase speeds (km/s) of the exact lattice at angular frequency `omega` (rad/µs)
/// along `angle` (rad). S: the smallest k at which either non-P branch (the lower acoustic
/// S branch or, above Ω_r, the upper one) reaches ω; `None` in the stop band.
pub fn bloch_phase_speeds(
    params: LatticeParams,
    angle: f64,
    omega: f64,
) -> (Option<f64>, Option<f64>) {
    let br = Branches::new(params, angle);
    let p = br.k_of(Wave::P, omega).map(|k| omega / k);
    let non_p = |k: f64| br.non_p_omegas(k);
    const N: usize = 2000;
    let kmax = br.k_edge;
    let mut prev = non_p(kmax * 1e-6);
    let mut s_speed = None;
    'scan: for i in 1..=N {
        let k = kmax * i as f64 / N as f64;
        let cur = non_p(k);
        for b in 0..2 {
            if prev[b] < omega && cur[b] >= omega {
                let (mut lo, mut hi) = (kmax * (i - 1) as f64 / N as f64, k);
                lo = lo.max(kmax * 1e-6);
                for _ in 0..100 {
                    let mid = 0.5 * (lo + hi);
                    if non_p(mid)[b] < omega {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                s_speed = Some(omega / (0.5 * (lo + hi)));
                break 'scan;
            }
        }
        prev = cur;
    }
    (p, s_speed)
}

/// Smallest similarity of a damped pulse to the undamped one that still "keeps the waveform"
/// (Fig. 6); Fig. 8 calls a trace clean by the same threshold.
pub const FIDELITY_MIN: f64 = 0.9;

#[cfg(test)]
mod tests {
    use super::*;

    /// The model text is accepted by the configuration layer for both scales.
    #[test]
    fn models_validate() {
        for s in [Scale::Quick, Scale::Full] {
            for m in [paper_model(s), picking_model(s)] {
                let raw = m.raw("test").expect("valid model");
                let setup = Setup::from_raw(&raw, "test").expect("valid model");
                assert!(setup.dt <= setup.dt_crit);
            }
        }
    }

    /// Bloch phase speeds at low frequency approach the long-wave limits (relaxed for I⁰,
    /// frozen above Ω_r for a large I).
    #[test]
    fn bloch_speeds_match_long_wave_limits() {
        let p = LatticeParams {
            d: TABLE2.d,
            mass: TABLE2.mass,
            inertia: TABLE2.mass * TABLE2.d * TABLE2.d / 8.0,
            kn: TABLE2.kn,
            ks: TABLE2.ks,
        };
        let lw = p.long_wave(0.0);
        let (cp, cs) = bloch_phase_speeds(p, 0.3, 0.5);
        assert!((cp.unwrap() / lw.c_p - 1.0).abs() < 1e-3);
        assert!((cs.unwrap() / lw.c_s_relaxed - 1.0).abs() < 1e-3);
        let mut big = p;
        big.inertia *= 1e6;
        // Ω_r = 0.0865 rad/µs; at ω = 5 the upper branch is near the frozen speed.
        let (_, cs) = bloch_phase_speeds(big, 0.3, 5.0);
        assert!((cs.unwrap() / lw.c_s_frozen - 1.0).abs() < 2e-2, "{cs:?}");
    }
}
