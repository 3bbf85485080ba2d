//! Figs. 1, 4–8, 10 and 11 of the paper, Table 2's derived numbers, and the Sec. 3.5 ratios:
//! pure functions `fn(Scale) -> Result<StudyOutput, ReproduceError>` (no I/O).
//!
//! # Models
//! Every run is a configuration built here as TOML text and validated by
//! [`crate::config::load`], then stepped by [`crate::sim::run::execute`]; independent runs of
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

use std::f64::consts::PI;
use std::fmt::Write as _;

use rayon::prelude::*;

use super::{NamedFigure, ReportRow, ReproduceError, Scale, StudyOutput, Table};
use crate::analysis::dispersion::{Branches, Wave};
use crate::analysis::spectra::{receiver_spectra, Component};
use crate::analysis::{analyze, window_speeds, Analysis};
use crate::bloch::LatticeParams;
use crate::config::{self, Setup};
use crate::plot::{
    Axis, Figure, LegendPosition, LinePlot, LineStyle, Marker, RefLine, Series, PALETTE,
};
use crate::sim::run::RunOutput;
use crate::theory::{self, RotationLimit};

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
enum MassSpec {
    /// Node mass (mg).
    Mass(f64),
    /// Cell density (kg/m³ at 1 m thickness).
    Density(f64),
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum InertiaSpec {
    /// I (mg·mm²).
    Abs(f64),
    /// I/I⁰.
    Ratio(f64),
}

#[derive(Debug, Clone, PartialEq)]
struct Model {
    d: f64,
    radius: f64,
    sponge: f64,
    mass: MassSpec,
    inertia: InertiaSpec,
    xi: f64,
    zeta: f64,
    duration: f64,
    /// Fixed Δt (µs), or `None` for 0.5·Δt_cr.
    dt: Option<f64>,
    sample: f64,
    wavelet: &'static str,
    freq: f64,
    period: f64,
    delay: f64,
    /// Surface line (start, stop, step) in mm.
    surface: Option<(f64, f64, f64)>,
    /// Buried points (mm).
    points: Vec<[f64; 2]>,
}

impl Model {
    fn toml(&self) -> String {
        let mut s = String::from("version = 1\n[lattice]\ndomain = \"half-disc\"\n");
        let _ = writeln!(s, "spacing = {:?}\nradius = {:?}", self.d, self.radius);
        match self.mass {
            MassSpec::Mass(m) => writeln!(s, "mass = {m:?}"),
            MassSpec::Density(r) => writeln!(s, "density = {r:?}"),
        }
        .ok();
        match self.inertia {
            InertiaSpec::Abs(i) => writeln!(s, "inertia = {i:?}"),
            InertiaSpec::Ratio(r) => writeln!(s, "inertia_ratio = {r:?}"),
        }
        .ok();
        let _ = writeln!(
            s,
            "normal_stiffness = {:?}\nstiffness_ratio = {:?}",
            TABLE2.kn, self.xi
        );
        let _ = writeln!(
            s,
            "[boundary]\nedge = \"absorbing\"\nsponge_width = {:?}\nsponge_strength = 10.0",
            self.sponge
        );
        let _ = writeln!(s, "[damping]\nzeta = {:?}", self.zeta);
        let _ = writeln!(s, "[time]\nduration = {:?}", self.duration);
        match self.dt {
            Some(dt) => writeln!(s, "dt = {dt:?}"),
            None => writeln!(s, "safety = 0.5"),
        }
        .ok();
        let _ = writeln!(s, "sample_interval = {:?}", self.sample);
        let _ = writeln!(
            s,
            "[source]\nwavelet = \"{}\"\nmode = \"displacement\"\namplitude = 0.001\n\
             frequency = {:?}\nperiod = {:?}\ndelay = {:?}\nx = 0.0\ny = 0.0",
            self.wavelet, self.freq, self.period, self.delay
        );
        s.push_str("[receivers]\n");
        if let Some((a, b, c)) = self.surface {
            let _ = writeln!(
                s,
                "surface = {{ start = {a:?}, stop = {b:?}, step = {c:?} }}"
            );
        }
        s.push_str("points = [");
        for (i, p) in self.points.iter().enumerate() {
            if i > 0 {
                s.push_str(", ");
            }
            let _ = write!(s, "[{:?}, {:?}]", p[0], p[1]);
        }
        s.push_str("]\n[output]\nsnapshots = []\nenergy_samples = 0\n");
        s.push_str("[analysis]\nmin_distance = 1.0\n");
        s
    }
}

/// The paper model (module docs) with its Ricker as written, surface receivers 0, 5, 10 mm.
fn paper_model(scale: Scale) -> Model {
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
fn picking_model(scale: Scale) -> Model {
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

fn fail(study: &str, e: impl std::fmt::Display) -> ReproduceError {
    ReproduceError::Study {
        study: study.to_string(),
        message: e.to_string(),
    }
}

/// One validated run.
struct Run {
    setup: Setup,
    out: RunOutput,
}

impl Run {
    /// Vertical displacement (mm) of receiver `r`.
    fn uy(&self, r: usize) -> Vec<f64> {
        self.out.traces.component(r, 1)
    }

    /// The receiver whose surface offset is nearest `x` (mm).
    fn surface_index(&self, x: f64) -> Option<usize> {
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

    fn analysis(&self, study: &str) -> Result<Analysis, ReproduceError> {
        let settings = self.setup.analysis_settings();
        analyze(&self.setup, &self.out.traces, &settings).map_err(|e| fail(study, e))
    }
}

/// Run every model (in parallel; outputs in input order).
fn run_all(study: &str, models: &[Model]) -> Result<Vec<Run>, ReproduceError> {
    models
        .par_iter()
        .enumerate()
        .map(|(i, m)| {
            let name = format!("{study} run {i}");
            let setup = config::load(&m.toml(), &name, &[]).map_err(|e| fail(study, e))?;
            let out = setup.run(|_, _| {}).map_err(|e| fail(study, e))?;
            Ok(Run { setup, out })
        })
        .collect()
}

// ---------------------------------------------------------------------------------------
// Small helpers
// ---------------------------------------------------------------------------------------

#[allow(clippy::too_many_arguments)] // one argument per column of the report table
fn row(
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
const TOL_EXACT: f64 = 1e-12;
/// Tolerance of a simulated number: runs are deterministic and thread-independent, so a re-run
/// gives the same bits; the margin only absorbs text round trips.
const TOL_RUN: f64 = 1e-9;

/// CSV text from a header and rows of numbers (shortest round-trip floats).
fn csv(header: &[&str], rows: &[Vec<f64>]) -> String {
    let mut s = header.join(",");
    s.push('\n');
    for r in rows {
        let cells: Vec<String> = r.iter().map(|v| fmt_csv(*v)).collect();
        s.push_str(&cells.join(","));
        s.push('\n');
    }
    s
}

fn fmt_csv(v: f64) -> String {
    if v.is_finite() {
        format!("{v:?}")
    } else {
        String::new()
    }
}

/// `opt` as a number, NaN when absent (plotted as a gap, written as an empty CSV cell).
fn or_nan(o: Option<f64>) -> f64 {
    o.unwrap_or(f64::NAN)
}

fn figure(name: &str, figure: Figure, width: u32, height: u32) -> NamedFigure {
    NamedFigure {
        name: name.to_string(),
        figure,
        width,
        height,
    }
}

fn scale_note(scale: Scale) -> &'static str {
    match scale {
        Scale::Full => "full scale (the paper's model sizes)",
        Scale::Quick => "quick scale (coarse CI-sized models; not the paper's sizes)",
    }
}

fn fmt4(v: f64) -> String {
    super::report::fmt_sig(v, 4)
}

/// Normalised inner product ⟨a, b⟩/(‖a‖‖b‖) over index range `r`; 0 if either is zero.
fn similarity(a: &[f64], b: &[f64], r: std::ops::Range<usize>) -> f64 {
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
fn index_at(times: &[f64], t: f64) -> usize {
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

// ---------------------------------------------------------------------------------------
// Table 2 and Table 1: derived numbers, no runs
// ---------------------------------------------------------------------------------------

/// Table 2's inputs checked against copper (Table 1) and the lattice's own numbers.
pub fn table2(_scale: Scale) -> Result<StudyOutput, ReproduceError> {
    let study = "table2";
    let t = TABLE2;
    let rho_area = COPPER_DENSITY; // mg/mm² for a 1 m thick 2D cell: 8970 kg/m² = 8970 mg/mm²
    let m_cell = rho_area * 3f64.sqrt() / 2.0 * t.d * t.d;
    let m_eq65 = rho_area * PI * t.d * t.d / 4.0;
    let i0 = t.mass * t.d * t.d / 8.0;
    let params = LatticeParams {
        d: t.d,
        mass: t.mass,
        inertia: t.inertia,
        kn: t.kn,
        ks: t.ks,
    };
    let lw = params.long_wave(0.0);
    let om = params.omega_max();
    let dt_cr = params.dt_critical();
    let cu_ratio_c = (221.1f64 / 59.3).sqrt();
    let rows = vec![
        row(
            "table2_node_mass",
            "Table 2 node mass m from copper's ρ = 8970 kg/m³ at d = 0.08 mm",
            "49.72",
            Some(t.mass),
            m_cell,
            "mg",
            TOL_EXACT,
            format!(
                "Reading chosen: m = ρ·(√3/2)d² (the triangular cell's area, 1 m thick), which gives \
                 {} mg; the paper's Eq. 65 (m = ρπd²/4) would give {} mg, so Table 2 was computed \
                 with the cell area, not Eq. 65.",
                fmt4(m_cell),
                fmt4(m_eq65)
            ),
        ),
        row(
            "table2_inertia_ratio",
            "Table 2 inertia I against the disc value I⁰ = m d²/8 (Eq. 76)",
            "0.04 mg·mm²",
            Some(t.inertia / i0),
            t.inertia / i0,
            "I/I⁰",
            TOL_EXACT,
            format!(
                "I⁰ = {} mg·mm², so Table 2's I = 0.04 is I⁰ rounded: the 'identified' inertia is \
                 the classical disc value, i.e. no micro-inertia beyond the disc.",
                fmt4(i0)
            ),
        ),
        row(
            "table2_xi",
            "Table 2 stiffness ratio ξ = Ks/Kn",
            "15.58/77.89",
            Some(0.2),
            t.ks / t.kn,
            "",
            TOL_EXACT,
            String::new(),
        ),
        row(
            "table2_dt_crit",
            "Critical step Δt_cr = 2/Ω_max for Table 2 (the paper steps at 10 ns)",
            "10 ns used",
            None,
            dt_cr * 1000.0,
            "ns",
            1e-9,
            format!(
                "Ω_max = {} rad/µs (Bloch, at k = ({}, {}) 1/mm); 10 ns is 0.50·Δt_cr.",
                fmt4(om.omega),
                fmt4(om.k.0),
                fmt4(om.k.1)
            ),
        ),
        row(
            "table2_cp_vs_copper",
            "Lattice c_P with Table 2 inputs against copper's c_P (Table 1)",
            "4965 m/s (copper)",
            Some(4.965),
            lw.c_p,
            "km/s",
            1e-9,
            format!(
                "The paper identifies only the ratio c_P/c_S (Eq. 78); the absolute speeds of the \
                 Table 2 lattice are c_P = {} and c_S = {} km/s (relaxed), not copper's 4.965 and \
                 2.572. dakota/calibrate_copper_absolute.in matches them as an extension.",
                fmt4(lw.c_p),
                fmt4(lw.c_s_relaxed)
            ),
        ),
        row(
            "table1_copper_ratio",
            "Copper's c_P/c_S from C11, C44 (Table 1) against the printed speeds' 4965/2572",
            "1.9304",
            Some(4965.0 / 2572.0),
            cu_ratio_c,
            "",
            TOL_EXACT,
            "Table 1's speeds are rounded; √(C11/C44) = √(221.1/59.3).".to_string(),
        ),
    ];
    let tables = vec![Table {
        name: "table2_inputs".into(),
        csv: csv(
            &[
                "d_mm",
                "mass_mg",
                "inertia_mg_mm2",
                "disc_inertia_mg_mm2",
                "kn_kN_per_mm",
                "ks_kN_per_mm",
                "zeta",
                "c_p_km_s",
                "c_s_relaxed_km_s",
                "c_s_frozen_km_s",
                "omega_r_rad_us",
                "omega_max_rad_us",
                "dt_crit_us",
            ],
            &[vec![
                t.d,
                t.mass,
                t.inertia,
                i0,
                t.kn,
                t.ks,
                t.zeta,
                lw.c_p,
                lw.c_s_relaxed,
                lw.c_s_frozen,
                params.omega_r(),
                om.omega,
                dt_cr,
            ]],
        ),
    }];
    let mut md = String::new();
    let _ = writeln!(
        md,
        "Table 2 read as in docs/physics.md: d = 0.08 mm, m = 49.72 mg, I = 0.04 mg·mm², Kn = 77.89 GPa·m \
         (= 77 890 kN/mm), Ks = 15.58 GPa·m, ζ = 0.12. The lattice's exact long-wave speeds \
         (Bloch): c_P = {} km/s, c_S = {} km/s (rotation relaxed) and {} km/s (frozen); \
         Ω_r = {} rad/µs; Ω_max = {} rad/µs; Δt_cr = {} ns.",
        fmt4(lw.c_p),
        fmt4(lw.c_s_relaxed),
        fmt4(lw.c_s_frozen),
        fmt4(params.omega_r()),
        fmt4(om.omega),
        fmt4(dt_cr * 1000.0)
    );
    let _ = study;
    Ok(StudyOutput {
        tables,
        figures: Vec::new(),
        rows,
        markdown: md,
    })
}

// ---------------------------------------------------------------------------------------
// Fig. 1: MCST phase and group velocity
// ---------------------------------------------------------------------------------------

/// Fig. 1: c₂* = √(1 + l²k₁²) (Eq. 37) and c_g* = (1 + 2l²k₁²)/√(1 + l²k₁²) (Eq. 38) against
/// l·k₁ on log–log axes.
pub fn fig01(_scale: Scale) -> Result<StudyOutput, ReproduceError> {
    let study = "fig01_mcst";
    let pts = theory::fig1_curve(1e-2, 1e2, 201).map_err(|e| fail(study, e))?;
    // Eq. 36: the real wave reaches c₁ at l·k₁ = √((λ+µ)/µ); for the Table 2 lattice
    // λ/µ = (1 − ξ)/(1 + ξ).
    let xi = TABLE2.ks / TABLE2.kn;
    let lk_c1 = (1.0 + (1.0 - xi) / (1.0 + xi)).sqrt();
    let phase: Vec<(f64, f64)> = pts.iter().map(|p| (p.lk1, p.c2_star)).collect();
    let group: Vec<(f64, f64)> = pts.iter().map(|p| (p.lk1, p.cg_star)).collect();
    let a = LinePlot::new(
        "(a) phase velocity c₂* = c₂/c₂⁰ (Eq. 37)",
        Axis::log10("l·k₁"),
        Axis::log10("c₂* (dimensionless)"),
    )
    .series(Series::new("c₂* (Eq. 37)", phase))
    .ref_line(RefLine::vertical(lk_c1).label("c₂ = c₁ (Eq. 36, ξ = 0.2)"))
    .legend(LegendPosition::UpperLeft);
    let b = LinePlot::new(
        "(b) group velocity c_g* = c_g/c₂⁰ (Eq. 38)",
        Axis::log10("l·k₁"),
        Axis::log10("c_g* (dimensionless)"),
    )
    .series(Series::new("c_g* (Eq. 38)", group).color(PALETTE[1]))
    .legend(LegendPosition::UpperLeft);
    let fig = Figure::new(
        "Fig. 1 Dimensionless phase and group velocities of the modified couple stress theory against l·k₁",
    )
    .panel(a)
    .panel(b);
    let rows_csv: Vec<Vec<f64>> = pts
        .iter()
        .map(|p| vec![p.lk1, p.c2_star, p.cg_star])
        .collect();
    Ok(StudyOutput {
        tables: vec![Table {
            name: study.into(),
            csv: csv(&["lk1", "c2_star", "cg_star"], &rows_csv),
        }],
        figures: vec![figure(study, fig, 1200, 600)],
        rows: Vec::new(),
        markdown: format!(
            "![{study}]({study}.png)\n\nClosed forms (`crate::theory::mcst`). Both velocities rise monotonically with l·k₁; the \
             phase velocity reaches c₁ at l·k₁ = √((λ+µ)/µ) = {} for the Table 2 lattice (Eq. 36). \
             The paper states no numbers for this figure.\n",
            fmt4(lk_c1)
        ),
    })
}

// ---------------------------------------------------------------------------------------
// Figs. 4 and 5: the cosine and Ricker sources
// ---------------------------------------------------------------------------------------

/// Local maxima of `amp` (normalised spectrum) ≥ `floor` within `[0, fmax]`, merged when closer
/// than `sep` MHz (the larger kept). Returns their frequencies, largest first.
fn spectral_peaks(freq: &[f64], amp: &[f64], floor: f64, fmax: f64, sep: f64) -> Vec<(f64, f64)> {
    let mut peaks: Vec<(f64, f64)> = Vec::new();
    for i in 1..amp.len().saturating_sub(1) {
        if freq[i] > fmax {
            break;
        }
        if amp[i] >= floor && amp[i] >= amp[i - 1] && amp[i] > amp[i + 1] {
            match peaks.last_mut() {
                Some(last) if freq[i] - last.0 < sep => {
                    if amp[i] > last.1 {
                        *last = (freq[i], amp[i]);
                    }
                }
                _ => peaks.push((freq[i], amp[i])),
            }
        }
    }
    peaks.sort_by(|a, b| b.1.total_cmp(&a.1));
    peaks
}

/// A spectral maximum counts as a "sharp peak" when it reaches half the largest.
pub const PEAK_FLOOR: f64 = 0.5;

/// Figs. 4 and 5: receiver traces at 0, 5 and 10 mm and the source node's spectrum, for the
/// cosine (Eq. 60) and Ricker (Eq. 61) sources as the paper writes them.
pub fn fig04_05(scale: Scale) -> Result<StudyOutput, ReproduceError> {
    let study = "fig04_05_sources";
    let ricker = paper_model(scale);
    let mut cosine = ricker.clone();
    cosine.wavelet = "cosine";
    let runs = run_all(study, &[cosine, ricker])?;
    let mut out = StudyOutput::default();
    let mut md = String::new();
    let names = [
        (
            "fig04_cosine",
            "Fig. 4",
            "cosine (Eq. 60, released after T/2)",
        ),
        (
            "fig05_ricker",
            "Fig. 5",
            "Ricker (Eq. 61, as written: no delay)",
        ),
    ];
    for (k, run) in runs.iter().enumerate() {
        let (name, figno, what) = names[k];
        let times = &run.out.traces.times;
        let mut trace_series = Vec::new();
        let mut table_cols: Vec<Vec<f64>> = vec![times.clone()];
        let mut header = vec!["time_us".to_string()];
        for (j, x) in [0.0, 5.0, 10.0].iter().enumerate() {
            let i = run
                .surface_index(*x)
                .ok_or_else(|| fail(study, format!("no surface receiver at {x} mm")))?;
            let off = run.setup.receivers[i].offset.unwrap_or(*x);
            let uy: Vec<f64> = run.uy(i).iter().map(|v| v * 1000.0).collect();
            let pts: Vec<(f64, f64)> = times.iter().copied().zip(uy.iter().copied()).collect();
            let style = [LineStyle::Solid, LineStyle::Dashed, LineStyle::Solid][j];
            trace_series.push(Series::new(format!("{off:.1} mm"), pts).line(style));
            table_cols.push(uy);
            header.push(format!("uy_um_{off:.1}mm"));
        }
        let src = run
            .surface_index(0.0)
            .ok_or_else(|| fail(study, "no source receiver"))?;
        let spectra =
            receiver_spectra(&run.out.traces, Component::Uy).map_err(|e| fail(study, e))?;
        let freq = &spectra.freq_mhz;
        let amp = &spectra.amplitude[src];
        let fmax = 10.0;
        let spec_pts: Vec<(f64, f64)> = freq
            .iter()
            .zip(amp)
            .filter(|(f, _)| **f <= fmax)
            .map(|(f, a)| (*f, *a))
            .collect();
        let peaks = spectral_peaks(freq, amp, PEAK_FLOOR, fmax, 0.5);
        let minor = spectral_peaks(freq, amp, 0.2, fmax, 0.5);
        let a = LinePlot::new(
            format!("(a) vertical displacement, {what}"),
            Axis::linear("Time (µs)").range(0.0, 10.0),
            Axis::linear("u_y (µm)"),
        );
        let a = trace_series.into_iter().fold(a, |p, s| p.series(s));
        let b = LinePlot::new(
            "(b) normalised amplitude spectrum of the source node (0 mm)",
            Axis::linear("Frequency (MHz)").range(0.0, fmax),
            Axis::linear("Normalised amplitude"),
        )
        .series(Series::new("source node", spec_pts.clone()))
        .ref_line(RefLine::vertical(2.0).label("f = 2 MHz"))
        .legend(LegendPosition::UpperRight);
        let title = format!(
            "{figno} Time-domain vertical displacements at 0, 5 and 10 mm and the source spectrum: {what}; {}",
            scale_note(scale)
        );
        out.figures.push(figure(
            name,
            Figure::new(title).panel(a).panel(b),
            1400,
            600,
        ));
        let n = times.len();
        let rows_t: Vec<Vec<f64>> = (0..n)
            .map(|i| table_cols.iter().map(|c| c[i]).collect())
            .collect();
        let hdr: Vec<&str> = header.iter().map(String::as_str).collect();
        out.tables.push(Table {
            name: format!("{name}_traces"),
            csv: csv(&hdr, &rows_t),
        });
        out.tables.push(Table {
            name: format!("{name}_spectrum"),
            csv: csv(
                &["freq_mhz", "amplitude_normalised"],
                &spec_pts
                    .iter()
                    .map(|(f, a)| vec![*f, *a])
                    .collect::<Vec<_>>(),
            ),
        });
        let peak_txt: Vec<String> = minor
            .iter()
            .take(5)
            .map(|(f, a)| format!("{} MHz ({})", fmt4(*f), fmt4(*a)))
            .collect();
        if k == 0 {
            out.rows.push(row(
                "fig04_cosine_spectrum_peaks",
                "Fig. 4b: sharp peaks of the cosine source node's spectrum (local maxima ≥ half the largest, 0–10 MHz)",
                "two sharp peaks",
                Some(2.0),
                peaks.len() as f64,
                "peaks",
                TOL_RUN,
                format!(
                    "Local maxima ≥ 0.2 (normalised): {}. After T/2 = 0.25 µs the source node is released and rings at \
                     the lattice's own frequencies, so the spectrum is not that of the prescribed \
                     half cosine.",
                    peak_txt.join(", ")
                ),
            ));
        } else {
            let w = run.setup.source.map(|s| s.wavelet);
            let jump = w.map(|w| w.initial_jump()).unwrap_or(0.0);
            // The same wavelet delayed by the picking runs' t0 = 0.5 µs.
            let delayed_jump = match w {
                Some(crate::sim::Wavelet::Ricker {
                    amplitude,
                    frequency,
                    period,
                    ..
                }) => crate::sim::Wavelet::Ricker {
                    amplitude,
                    frequency,
                    period,
                    delay: 0.5,
                }
                .initial_jump(),
                _ => f64::NAN,
            };
            let fpk = peaks.first().map(|p| p.0).unwrap_or(f64::NAN);
            out.rows.push(row(
                "fig05_ricker_spectrum_peak",
                "Fig. 5b: peak frequency of the Ricker source node's spectrum",
                "f = 2 MHz (source input)",
                Some(2.0),
                fpk,
                "MHz",
                TOL_RUN,
                format!(
                    "Eq. 61 with T = 0.5 µs, f = 2 MHz centres the wavelet at T/2 = 0.25 µs, only \
                     0.5/f after t = 0, so the prescribed displacement starts at u(0) = {}·A0 (a \
                     jump) and the recorded pulse is truncated at t = 0; that shifts the spectral \
                     peak away from f. Maxima ≥ 0.2: {}.",
                    fmt4(jump),
                    peak_txt.join(", ")
                ),
            ));
            out.rows.push(row(
                "fig05_ricker_initial_jump",
                "Eq. 61 as written: u(0)/A0 of the Ricker source (T = 0.5 µs, f = 2 MHz)",
                "not stated (Fig. 5a starts near 0)",
                None,
                jump,
                "A0",
                TOL_EXACT,
                format!(
                    "The picking runs (Figs. 7, 10, 11) delay the Ricker by t0 = 0.5 µs so that it \
                     starts at rest (|u(0)| = {delayed_jump:.1e}·A0); Figs. 4–6 and 8 use Eq. 61 as written."
                ),
            ));
        }
        let _ = writeln!(
            md,
            "**{figno}** ({what}): ![{name}]({name}.png)\n\nSource-node spectral maxima ≥ 0.2: {}.\n",
            if peak_txt.is_empty() {
                "none".to_string()
            } else {
                peak_txt.join(", ")
            }
        );
    }
    let _ = writeln!(
        md,
        "Model: {}; d = {} mm, R = {} mm, absorbing arc, Δt = 10 ns, 10 µs, ζ = 0.",
        scale_note(scale),
        runs[0].setup.params.d,
        match runs[0].setup.lattice.domain {
            crate::lattice::Domain::HalfDisc { radius } => radius,
            _ => f64::NAN,
        }
    );
    out.markdown = md;
    Ok(out)
}

// ---------------------------------------------------------------------------------------
// Fig. 6: the damping sweep
// ---------------------------------------------------------------------------------------

/// ζ values of the sweep: the paper's 0, 0.2, …, 1.0 and, to resolve the paper's 0.1, 0.05 steps
/// up to 0.3.
const ZETAS: [f64; 10] = [0.0, 0.05, 0.1, 0.15, 0.2, 0.3, 0.4, 0.6, 0.8, 1.0];
/// Smallest similarity of a damped pulse to the undamped one that still "keeps the waveform".
pub const FIDELITY_MIN: f64 = 0.9;

/// Fig. 6: the 10 mm surface trace for ζ ∈ {0, 0.2, …, 1.0} (plus 0.05 steps to 0.3), with
/// rotation (I = I⁰) and without (I = 10⁴·I⁰), on the paper's d = 0.2 mm model.
///
/// "Optimal" read from the paper's text (Sec. 3.3): the largest damping whose P and S
/// waveforms still "keep well" while the residual oscillation is removed. Measured as: the
/// largest ζ of the grid whose main pulse (t ≤ t_c + 1.5/f + r/(0.85·c_R)) keeps a normalised
/// inner product ≥ [`FIDELITY_MIN`] with the undamped pulse; the residual (tail) oscillation
/// after that window, RMS about its mean relative to the undamped peak, is reported beside it.
pub fn fig06(scale: Scale) -> Result<StudyOutput, ReproduceError> {
    let study = "fig06_damping";
    let mut base = paper_model(scale);
    base.d = 0.2;
    base.mass = MassSpec::Density(COPPER_DENSITY);
    base.surface = Some((10.0, 10.0, 1.0));
    if scale == Scale::Full {
        base.radius = 20.0;
        base.sponge = 4.0;
    }
    let cases = [
        ("with rotation (I = I⁰)", 1.0),
        ("without rotation (I = 10⁴·I⁰)", FROZEN_INERTIA_RATIO),
    ];
    let mut models = Vec::new();
    for (_, ir) in cases {
        for z in ZETAS {
            let mut m = base.clone();
            m.inertia = InertiaSpec::Ratio(ir);
            m.zeta = z;
            models.push(m);
        }
    }
    let runs = run_all(study, &models)?;
    let nz = ZETAS.len();
    let mut out = StudyOutput::default();
    let mut panels = Vec::new();
    let mut crit_rows = Vec::new();
    let mut fid_series = Vec::new();
    let mut tail_series = Vec::new();
    let mut md = String::new();
    let mut optimal = [0.0f64; 2];
    for (c, (label, ir)) in cases.iter().enumerate() {
        let group = &runs[c * nz..(c + 1) * nz];
        let r0 = &group[0];
        let times = &r0.out.traces.times;
        let rec = r0
            .surface_index(10.0)
            .ok_or_else(|| fail(study, "no receiver at 10 mm"))?;
        let dist = r0.setup.receivers[rec].offset.unwrap_or(10.0);
        let sp = window_speeds(&r0.setup).map_err(|e| fail(study, e))?;
        let f = base.freq;
        let tc = base.delay + 0.5 * base.period;
        let t_main = tc + 1.5 / f + dist / (0.85 * sp.c_r);
        let i_main = index_at(times, t_main).min(times.len());
        let u0 = r0.uy(rec);
        let peak0 = u0[..i_main].iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let mut plot = LinePlot::new(
            format!("({}) 10 mm surface trace, {label}", ["a", "b"][c]),
            Axis::linear("Time (µs)").range(0.0, 10.0),
            Axis::linear("ζ + 0.09·u_y/max|u_y| (each trace at its ζ)").range(-0.12, 1.12),
        )
        .ref_line(RefLine::vertical(t_main).label("end of main pulse"))
        .legend(LegendPosition::Hidden);
        let mut fid = Vec::new();
        let mut tails = Vec::new();
        let mut best = 0.0;
        for (k, run) in group.iter().enumerate() {
            let z = ZETAS[k];
            let u = run.uy(rec);
            let sim = similarity(&u, &u0, 0..i_main);
            let tail = &u[i_main..];
            let tail_rms = if tail.is_empty() || peak0 == 0.0 {
                f64::NAN
            } else {
                let mean = tail.iter().sum::<f64>() / tail.len() as f64;
                (tail.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / tail.len() as f64).sqrt()
                    / peak0
            };
            let tail_mean = if tail.is_empty() || peak0 == 0.0 {
                f64::NAN
            } else {
                tail.iter().sum::<f64>() / tail.len() as f64 / peak0
            };
            if sim >= FIDELITY_MIN && z > best {
                best = z;
            }
            fid.push((z, sim));
            tails.push((z, tail_rms));
            crit_rows.push(vec![*ir, z, sim, tail_rms, tail_mean]);
            // The paper's six curves.
            // The paper's six curves, each normalised to its own peak and drawn at its ζ
            // (Cundall damping shrinks the 10 mm pulse by orders of magnitude).
            if (z * 5.0 - (z * 5.0).round()).abs() < 1e-9 {
                let peak = u.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                let g = if peak > 0.0 { 0.09 / peak } else { 0.0 };
                let pts: Vec<(f64, f64)> = times
                    .iter()
                    .copied()
                    .zip(u.iter().map(|v| z + g * v))
                    .collect();
                plot = plot.series(Series::new(format!("ζ = {z:.1}"), pts));
                plot = plot.ref_line(
                    RefLine::horizontal(z)
                        .label(format!("ζ = {z:.1}: peak {} µm", fmt4(peak * 1000.0))),
                );
            }
        }
        optimal[c] = best;
        panels.push(plot);
        let marker = [Marker::Circle, Marker::Square][c];
        fid_series.push(
            Series::new(format!("similarity, {label}"), fid)
                .marker(marker)
                .color(PALETTE[c]),
        );
        tail_series.push(
            Series::new(format!("tail RMS, {label}"), tails)
                .marker(marker)
                .color(PALETTE[c]),
        );
        let _ = writeln!(
            md,
            "- {label}: optimal ζ = {best} (main pulse up to {} µs at {} mm).",
            fmt4(t_main),
            fmt4(dist)
        );
    }
    let c = LinePlot::new(
        "(c) main-pulse similarity to ζ = 0",
        Axis::linear("ζ"),
        Axis::linear("⟨u, u₀⟩ / (‖u‖‖u₀‖)"),
    )
    .ref_line(RefLine::horizontal(FIDELITY_MIN).label("keeps the waveform"))
    .legend(LegendPosition::LowerLeft);
    let c = fid_series.into_iter().fold(c, |p, s| p.series(s));
    let d = LinePlot::new(
        "(d) residual oscillation after the main pulse",
        Axis::linear("ζ"),
        Axis::linear("tail RMS / undamped peak"),
    )
    .legend(LegendPosition::UpperRight);
    let d = tail_series.into_iter().fold(d, |p, s| p.series(s));
    let mut fig = Figure::new(format!(
        "Fig. 6 Vertical displacement at 10 mm under different numerical damping ζ (d = 0.2 mm); {}",
        scale_note(scale)
    ))
    .rows(2);
    for p in panels {
        fig = fig.panel(p);
    }
    fig = fig.panel(c).panel(d);
    out.figures.push(figure(study, fig, 1400, 1000));
    out.tables.push(Table {
        name: study.into(),
        csv: csv(
            &[
                "inertia_ratio",
                "zeta",
                "similarity",
                "tail_rms_rel",
                "tail_mean_rel",
            ],
            &crit_rows,
        ),
    });
    let crit = format!(
        "Criterion (from Sec. 3.3's text: waveforms kept, residual oscillation removed): the largest \
         ζ whose main pulse keeps a normalised inner product ≥ {FIDELITY_MIN} with the undamped \
         pulse, on the grid {:?}.",
        ZETAS
    );
    let sim_at = |c: usize, z: f64| {
        crit_rows
            .iter()
            .filter(|r| (r[0] - cases[c].1).abs() < 1e-9 && (r[1] - z).abs() < 1e-9)
            .map(|r| r[2])
            .next()
            .unwrap_or(f64::NAN)
    };
    let crit = format!(
        "{crit} Similarities with rotation: ζ = 0.1 → {}, 0.2 → {}, 0.4 → {}. By eye ζ = 0.2 \
         behaves as the paper describes (panel a: first arrivals kept, the coda gone, the node at \
         rest after ~7 µs), but it also removes the dispersive coda inside the main window and \
         shifts the pulse, which the similarity counts against it.",
        fmt4(sim_at(0, 0.1)),
        fmt4(sim_at(0, 0.2)),
        fmt4(sim_at(0, 0.4))
    );
    out.rows.push(row(
        "fig06_optimal_zeta_with_rotation",
        "Optimal damping ζ with micro-rotation (Sec. 3.3)",
        "0.2",
        Some(0.2),
        optimal[0],
        "",
        TOL_RUN,
        crit.clone(),
    ));
    out.rows.push(row(
        "fig06_optimal_zeta_without_rotation",
        "Optimal damping ζ without micro-rotation (Sec. 3.3: 0.2 for Fig. 6, 'usually 0.1' in the text)",
        "0.1 (text) / 0.2 (Fig. 6)",
        Some(0.1),
        optimal[1],
        "",
        TOL_RUN,
        format!(
            "{crit} The paper is inconsistent here: Fig. 6 is stated to be without micro-rotation \
             and its optimum is 0.2, while the text then gives 0.1 without and 0.2 with rotation; \
             the row compares with the text's 0.1. 'Without rotation' is I = 10⁴·I⁰ here."
        ),
    ));
    let z1 = &runs[nz - 1];
    let rec = z1.surface_index(10.0).unwrap_or(0);
    let moved = z1.uy(rec).iter().fold(0.0f64, |m, v| m.max(v.abs()));
    out.rows.push(row(
        "fig06_zeta1_motion",
        "Largest |u_y| at 10 mm with ζ = 1 (the paper: the node does not move)",
        "0",
        Some(0.0),
        moved * 1000.0,
        "µm",
        TOL_RUN,
        String::new(),
    ));
    out.markdown = format!(
        "![{study}]({study}.png)\n\n{crit}\n\n{md}\nModel: {}, d = 0.2 mm (the paper's), the paper's \
         Ricker (Eq. 61 as written), Δt = 10 ns, 10 µs, absorbing arc.\n",
        scale_note(scale)
    );
    Ok(out)
}

// ---------------------------------------------------------------------------------------
// Fig. 7: velocity ratio against ξ
// ---------------------------------------------------------------------------------------

/// Fig. 7: c_P/c_S against ξ: both rotation limits in closed form and simulated picks (buried
/// P/S at I = I⁰ and at I = 10⁴·I⁰; surface P/R at I = I⁰).
pub fn fig07(scale: Scale) -> Result<StudyOutput, ReproduceError> {
    let study = "fig07_ratio_xi";
    let xis: Vec<f64> = match scale {
        Scale::Full => vec![0.05, 0.1, 0.2, 0.3, 0.4, 0.6, 0.8, 1.0],
        Scale::Quick => vec![0.05, 0.2, 0.5, 1.0],
    };
    let base = {
        let mut m = picking_model(scale);
        m.dt = None; // ξ up to 1 at I⁰ halves Δt_cr (Ω_r² = 24 Ks/m)
        m.inertia = InertiaSpec::Ratio(1.0);
        m.mass = match m.mass {
            MassSpec::Mass(_) => MassSpec::Density(COPPER_DENSITY),
            x => x,
        };
        m
    };
    let mut models = Vec::new();
    for ir in [1.0, FROZEN_INERTIA_RATIO] {
        for &xi in &xis {
            let mut m = base.clone();
            m.xi = xi;
            m.inertia = InertiaSpec::Ratio(ir);
            models.push(m);
        }
    }
    let runs = run_all(study, &models)?;
    let n = xis.len();
    let curve = theory::fig7_ratio_vs_xi(0.0, 1.0, 101).map_err(|e| fail(study, e))?;
    let mut sim_rel = Vec::new();
    let mut sim_frz = Vec::new();
    let mut sim_pr = Vec::new();
    let mut table = Vec::new();
    let mut dev_rel = 0.0f64;
    let mut dev_frz = 0.0f64;
    for (k, &xi) in xis.iter().enumerate() {
        let a_rel = runs[k].analysis(study)?;
        let a_frz = runs[n + k].analysis(study)?;
        let rel = theory::ratio_sq(xi, RotationLimit::Relaxed)
            .map_err(|e| fail(study, e))?
            .sqrt();
        let frz = theory::ratio_sq(xi, RotationLimit::Frozen)
            .map_err(|e| fail(study, e))?
            .sqrt();
        let (r1, r2, r3) = (
            or_nan(a_rel.ratio_ps),
            or_nan(a_frz.ratio_ps),
            or_nan(a_rel.ratio_pr),
        );
        dev_rel = dev_rel.max((r1 / rel - 1.0).abs());
        dev_frz = dev_frz.max((r2 / frz - 1.0).abs());
        sim_rel.push((xi, r1));
        sim_frz.push((xi, r2));
        sim_pr.push((xi, r3));
        table.push(vec![xi, rel, frz, r1, r2, r3]);
    }
    let fig = Figure::new(format!(
        "Fig. 7 Velocity ratio c_P/c_S against stiffness ratio ξ: rotation limits and simulated picks; {}",
        scale_note(scale)
    ))
    .panel(
        LinePlot::new(
            "c_P/c_S against ξ = Ks/Kn",
            Axis::linear("ξ = Ks/Kn").range(0.0, 1.0),
            Axis::linear("c_P/c_S"),
        )
        .series(Series::new(
            "relaxed √((3+ξ)/(1+ξ)) (Eq. 71)",
            curve.iter().map(|p| (p.xi, p.relaxed)).collect(),
        ))
        .series(
            Series::new(
                "frozen √((3+ξ)/(1+3ξ))",
                curve.iter().map(|p| (p.xi, p.frozen)).collect(),
            )
            .line(LineStyle::Dashed),
        )
        .series(
            Series::new("simulated P/S, I = I⁰", sim_rel)
                .line(LineStyle::None)
                .marker(Marker::Circle)
                .color(PALETTE[0]),
        )
        .series(
            Series::new("simulated P/S, I = 10⁴·I⁰", sim_frz)
                .line(LineStyle::None)
                .marker(Marker::Square)
                .color(PALETTE[1]),
        )
        .series(
            Series::new("simulated P/R (surface Rayleigh), I = I⁰", sim_pr)
                .line(LineStyle::None)
                .marker(Marker::Triangle)
                .color(PALETTE[3]),
        )
        .ref_line(RefLine::horizontal(3f64.sqrt()).label("√3"))
        .ref_line(RefLine::horizontal(COPPER_RATIO).label("copper 1.9304"))
        .legend(LegendPosition::LowerLeft),
    );
    let rows = vec![
        row(
            "fig07_ratio_xi0",
            "c_P/c_S of the LSM at Ks = 0 (Eq. 71; both limits)",
            "√3",
            Some(3f64.sqrt()),
            theory::ratio_sq(0.0, RotationLimit::Relaxed)
                .map_err(|e| fail(study, e))?
                .sqrt(),
            "",
            TOL_EXACT,
            String::new(),
        ),
        row(
            "fig07_sim_relaxed_max_dev",
            "Largest |simulated P/S ÷ Eq. 71 − 1| over ξ, I = I⁰",
            "0 (Eq. 71 plotted)",
            None,
            dev_rel,
            "",
            TOL_RUN,
            "Finite-frequency dispersion of the lattice at the source band (kd and ω/Ω_r not zero) \
             and the pick lags not removed by the fitted intercepts."
                .to_string(),
        ),
        row(
            "fig07_sim_frozen_max_dev",
            "Largest |simulated P/S ÷ frozen limit − 1| over ξ, I = 10⁴·I⁰",
            "not shown by the paper",
            None,
            dev_frz,
            "",
            TOL_RUN,
            "The paper's Fig. 7 ('classical LSM') plots Eq. 71, which is the relaxed limit, although \
             it calls the large-inertia model classical; with I → ∞ the simulated ratios follow \
             the frozen curve √((3+ξ)/(1+3ξ)) instead."
                .to_string(),
        ),
    ];
    Ok(StudyOutput {
        tables: vec![Table {
            name: study.into(),
            csv: csv(
                &[
                    "xi",
                    "ratio_relaxed",
                    "ratio_frozen",
                    "sim_ps_inertia_1",
                    "sim_ps_inertia_1e4",
                    "sim_pr_inertia_1",
                ],
                &table,
            ),
        }],
        figures: vec![figure(study, fig, 1200, 800)],
        rows,
        markdown: format!(
            "![{study}]({study}.png)\n\nSimulated ratios: least-squares P and S (or R) velocities \
             over the buried (surface) receivers, {}; Ricker delayed to start at rest.\n",
            scale_note(scale)
        ),
    })
}

// ---------------------------------------------------------------------------------------
// Fig. 8: the lattice-spacing sweep
// ---------------------------------------------------------------------------------------

/// Fig. 8: the 10 mm surface trace for d = 0.08 … 2 mm (Ricker T = 0.5 µs, f = 2 MHz,
/// Δt = 10 ns, 10 µs), its waveform similarity to the finest spacing's trace, and the stability
/// margin Δt/Δt_cr. A trace is "clean" when the similarity (normalised inner product, so the
/// amplitude, which a one-node displacement source makes grow with d, does not count) is at
/// least [`FIDELITY_MIN`], the same threshold as Fig. 6's "keeps the waveform".
pub fn fig08(scale: Scale) -> Result<StudyOutput, ReproduceError> {
    let study = "fig08_spacing";
    // Spacings that divide 10 mm, so the receiver sits exactly at 10 mm.
    let ds: Vec<f64> = match scale {
        Scale::Full => vec![0.08, 0.1, 0.125, 0.2, 0.25, 0.4, 0.5, 1.0, 2.0],
        Scale::Quick => vec![0.1, 0.2, 0.25, 0.4, 0.5, 1.0, 2.0],
    };
    let mut base = paper_model(scale);
    base.radius = 20.0;
    base.sponge = 4.0;
    base.mass = MassSpec::Density(COPPER_DENSITY);
    base.inertia = InertiaSpec::Ratio(1.0);
    base.surface = Some((10.0, 10.0, 1.0));
    // The paper's Ricker as written (u(0) = 0.33·A0) and the same Ricker delayed to start at rest.
    let onsets = [
        ("Eq. 61 as written (t0 = 0)", 0.0),
        ("delayed, t0 = 0.5 µs (clean onset)", 0.5),
    ];
    let mut models = Vec::new();
    for (_, delay) in onsets {
        for &d in &ds {
            let mut m = base.clone();
            m.d = d;
            m.delay = delay;
            models.push(m);
        }
    }
    let runs = run_all(study, &models)?;
    let nd = ds.len();
    let mut panels = Vec::new();
    let mut sim_series = Vec::new();
    let mut table = Vec::new();
    let mut clean = [f64::NAN; 2];
    let mut bad = [f64::NAN; 2];
    let mut sims: Vec<Vec<(f64, f64)>> = Vec::new();
    for (c, (label, delay)) in onsets.iter().enumerate() {
        let group = &runs[c * nd..(c + 1) * nd];
        let reference = group[0].uy(0);
        let times = group[0].out.traces.times.clone();
        let mut plot = LinePlot::new(
            format!("({}) 10 mm trace, Ricker {label}", ["a", "b"][c]),
            Axis::linear("Time (µs)").range(0.0, 10.0),
            Axis::linear("offset + 0.45·u_y/max|u_y|"),
        )
        .legend(LegendPosition::Hidden);
        let mut shown = 0usize;
        let mut sim = Vec::new();
        for (k, run) in group.iter().enumerate() {
            let u = run.uy(0);
            if u.len() != reference.len() {
                return Err(fail(study, "traces of different lengths"));
            }
            let s = similarity(&u, &reference, 0..u.len());
            let off = run.setup.receivers[0].offset.unwrap_or(f64::NAN);
            sim.push((ds[k], s));
            table.push(vec![
                *delay,
                ds[k],
                off,
                s,
                run.setup.dt_crit,
                run.setup.dt / run.setup.dt_crit,
            ]);
            if [0.08, 0.2, 0.5, 1.0, 2.0]
                .iter()
                .any(|d| (d - ds[k]).abs() < 1e-12)
                || k == 0
            {
                let peak = u.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                let g = if peak > 0.0 { 0.45 / peak } else { 0.0 };
                let y0 = shown as f64;
                let pts: Vec<(f64, f64)> = times
                    .iter()
                    .copied()
                    .zip(u.iter().map(|v| y0 + g * v))
                    .collect();
                plot = plot
                    .series(Series::new(format!("d = {} mm", ds[k]), pts))
                    .ref_line(RefLine::horizontal(y0).label(format!(
                        "d = {} mm (peak {} µm)",
                        ds[k],
                        fmt4(peak * 1000.0)
                    )));
                shown += 1;
            }
        }
        for &(d, m) in &sim {
            if m >= FIDELITY_MIN && bad[c].is_nan() {
                clean[c] = d;
            } else if m < FIDELITY_MIN && bad[c].is_nan() {
                bad[c] = d;
            }
        }
        sim_series.push(
            Series::new(format!("Ricker {label}"), sim.clone())
                .marker([Marker::Circle, Marker::Square][c])
                .color(PALETTE[c]),
        );
        sims.push(sim);
        panels.push(plot);
    }
    // Stability at Δt = 10 ns: Δt_cr ∝ d at fixed density and I/I⁰, so the smallest stable d.
    let dt_cr0 = runs[0].setup.dt_crit;
    let d_min_stable = ds[0] * 0.01 / dt_cr0;
    let c = LinePlot::new(
        "(c) waveform similarity to the finest spacing",
        Axis::log10("d (mm)"),
        Axis::linear("⟨u_d, u_ref⟩ / (‖u_d‖‖u_ref‖)"),
    )
    .ref_line(RefLine::horizontal(FIDELITY_MIN).label("clean above"))
    .ref_line(RefLine::vertical(0.5).label("paper: clean to 0.5 mm"))
    .legend(LegendPosition::LowerLeft);
    let c = sim_series.into_iter().fold(c, |p, s| p.series(s));
    let mut fig = Figure::new(format!(
        "Fig. 8 Vertical displacement at 10 mm under different lattice spacings (Ricker 2 MHz, T = 0.5 µs, Δt = 10 ns); reference d = {} mm; {}",
        ds[0],
        scale_note(scale)
    ))
    .rows(2);
    for p in panels {
        fig = fig.panel(p);
    }
    fig = fig.panel(c);
    let s_at = |c: usize, d: f64| {
        sims[c]
            .iter()
            .find(|p| (p.0 - d).abs() < 1e-12)
            .map(|p| p.1)
            .unwrap_or(f64::NAN)
    };
    let crit = format!(
        "Clean = waveform similarity (normalised inner product over 0–10 µs) to the d = {} mm trace ≥ \
         {FIDELITY_MIN}, the threshold of Fig. 6.",
        ds[0]
    );
    let rows = vec![
        row(
            "fig08_largest_clean_d",
            "Largest lattice spacing giving a clean 10 mm trace (Sec. 3.4; Ricker as written)",
            "0.5 mm",
            Some(0.5),
            clean[0],
            "mm",
            TOL_RUN,
            format!(
                "{crit} With Eq. 61 as written the source jumps to 0.33·A0 at t = 0, a step whose \
                 energy reaches the lattice's cut-off (∝ 1/d). Similarities d = 0.2 → {}, 0.5 → {}, \
                 1.0 → {}. At every spacing above the finest the 10 mm surface trace carries a \
                 ringing coda whose frequency falls with d (panels a, b: the surface wave of the \
                 lattice is dispersive), with either onset, so the waveforms converge only near \
                 the finest spacing. The paper's 'clean' is qualitative (arrival times \
                 identifiable); the reading chosen here is waveform convergence.",
                fmt4(s_at(0, 0.2)),
                fmt4(s_at(0, 0.5)),
                fmt4(s_at(0, 1.0))
            ),
        ),
        row(
            "fig08_largest_clean_d_delayed",
            "Largest clean lattice spacing, Ricker delayed to start at rest (t0 = 0.5 µs)",
            "0.5 mm",
            Some(0.5),
            clean[1],
            "mm",
            TOL_RUN,
            format!(
                "{crit} Similarities d = 0.2 → {}, 0.25 → {}, 0.5 → {}, 1.0 → {}, 2.0 → {}. The \
                 2 MHz Ricker's S wavelength is ≈ 1.06 mm, so at d = 0.5 mm it spans about two \
                 spacings and its upper band (≈ 4 MHz) about one.",
                fmt4(s_at(1, 0.2)),
                fmt4(s_at(1, 0.25)),
                fmt4(s_at(1, 0.5)),
                fmt4(s_at(1, 1.0)),
                fmt4(s_at(1, 2.0))
            ),
        ),
        row(
            "fig08_first_dispersed_d_delayed",
            "Smallest spacing whose 10 mm trace disperses badly (delayed Ricker)",
            "1.0 mm",
            Some(1.0),
            bad[1],
            "mm",
            TOL_RUN,
            String::new(),
        ),
        row(
            "fig08_smallest_stable_d",
            "Smallest spacing stable at Δt = 10 ns (Eqs. 55–56; density and I/I⁰ fixed)",
            "0.08 mm (smallest used)",
            Some(0.08),
            d_min_stable,
            "mm",
            TOL_RUN,
            format!(
                "Δt_cr = 2/Ω_max ∝ d: {} ns at d = {} mm, so 10 ns stays stable down to d ≈ {} mm; \
                 the paper's 0.08 mm is the smallest it used, with Δt = 0.5·Δt_cr there.",
                fmt4(dt_cr0 * 1000.0),
                ds[0],
                fmt4(d_min_stable)
            ),
        ),
    ];
    Ok(StudyOutput {
        tables: vec![Table {
            name: study.into(),
            csv: csv(
                &[
                    "delay_us",
                    "d_mm",
                    "receiver_offset_mm",
                    "similarity",
                    "dt_crit_us",
                    "dt_over_dt_crit",
                ],
                &table,
            ),
        }],
        figures: vec![figure(study, fig, 1400, 1000)],
        rows,
        markdown: format!(
            "![{study}]({study}.png)\n\n{crit} Every spacing divides 10 mm, so the receiver is \
             exactly at 10 mm; mass from copper's cell density (m ∝ d²) and I = I⁰, so the \
             long-wave speeds do not change with d and only the dispersion does. Traces are drawn \
             normalised to their peaks: a one-node displacement source radiates an amplitude that \
             depends on d. {}.\n",
            scale_note(scale)
        ),
    })
}

// ---------------------------------------------------------------------------------------
// Fig. 10 and the Sec. 3.5 ratios
// ---------------------------------------------------------------------------------------

/// Fig. 10 and the Sec. 3.5 numbers: Poisson's ratio against c_P/c_S (Eq. 75), the paper's
/// two points, and the simulated ratios with rotation (Table 2) and without (I = 10⁴·I⁰).
pub fn fig10(scale: Scale) -> Result<StudyOutput, ReproduceError> {
    let study = "fig10_poisson";
    let base = picking_model(scale);
    let mut frozen = base.clone();
    frozen.inertia = InertiaSpec::Ratio(FROZEN_INERTIA_RATIO);
    let runs = run_all(study, &[base.clone(), frozen])?;
    let a_rot = runs[0].analysis(study)?;
    let a_frz = runs[1].analysis(study)?;
    let nu = |r: f64| theory::poisson_from_ratio(r).unwrap_or(f64::NAN);
    let rot_ps = or_nan(a_rot.ratio_ps);
    let frz_ps = or_nan(a_frz.ratio_ps);
    let rot_pr = or_nan(a_rot.ratio_pr);
    let xi = 0.2;
    let relaxed = theory::ratio_sq(xi, RotationLimit::Relaxed)
        .map_err(|e| fail(study, e))?
        .sqrt();
    let frozen_lim = theory::ratio_sq(xi, RotationLimit::Frozen)
        .map_err(|e| fail(study, e))?
        .sqrt();
    let curve = theory::fig10_poisson_vs_ratio(1.2, 2.2, 201).map_err(|e| fail(study, e))?;
    let params = runs[0].setup.params;
    let omega_src = 2.0 * PI * base.freq;
    let pt = |name: &str, x: f64, m: Marker, c: usize| {
        Series::new(name, vec![(x, nu(x))])
            .line(LineStyle::None)
            .marker(m)
            .color(PALETTE[c])
    };
    let fig = Figure::new(format!(
        "Fig. 10 Poisson's ratio against velocity ratio (Eq. 75): the paper's points and this model's; {}",
        scale_note(scale)
    ))
    .panel(
        LinePlot::new(
            "ν = 1 − 2/(c_P/c_S)² (Eq. 75)",
            Axis::linear("c_P/c_S").range(1.2, 2.2),
            Axis::linear("Poisson's ratio ν"),
        )
        .series(Series::new("Eq. 75", curve.iter().map(|p| (p.ratio, p.poisson)).collect()).color(PALETTE[7]))
        .series(pt("paper: classical LSM 1.63", 1.63, Marker::Square, 0))
        .series(pt("paper: modified LSM 1.93", 1.93, Marker::Square, 3))
        .series(pt("ours: P/S, Table 2 (I = I⁰)", rot_ps, Marker::Circle, 2))
        .series(pt("ours: P/S, I = 10⁴·I⁰", frz_ps, Marker::Circle, 1))
        .series(pt("ours: P/R (surface), Table 2", rot_pr, Marker::Triangle, 4))
        .ref_line(RefLine::horizontal(1.0 / 3.0).label("ν = 1/3 (2D lattice limit)"))
        .ref_line(RefLine::vertical(3f64.sqrt()).label("√3"))
        .legend(LegendPosition::LowerRight),
    );
    let increase = rot_ps / frz_ps - 1.0;
    let rows = vec![
        row(
            "sec35_ratio_without_rotation",
            "c_P/c_S without rotation (Sec. 3.5, simulated, I = 10⁴·I⁰)",
            "1.63",
            Some(1.63),
            frz_ps,
            "",
            TOL_RUN,
            format!(
                "The paper's 1.63 is Eq. 71 at ξ = 0.2: √(3.2/1.2) = {} — the rotation-relaxed limit. \
                 Freezing the rotation (the paper's 'classical LSM', large I) gives the frozen limit \
                 √(3.2/1.6) = {} instead, which the simulation follows.",
                fmt4(relaxed),
                fmt4(frozen_lim)
            ),
        ),
        row(
            "sec35_ratio_with_rotation",
            "c_P/c_S with rotation (Sec. 3.5, simulated P/S, Table 2 inputs)",
            "1.93",
            Some(1.93),
            rot_ps,
            "",
            TOL_RUN,
            format!(
                "With Table 2's I = I⁰ the rotational resonance Ω_r = {} rad/µs lies far above the \
                 source's ω = {} rad/µs, so the rotation is relaxed and c_P/c_S stays near Eq. 71's \
                 {}; in both limits c_P/c_S ≤ √3 = 1.732. A ratio of 1.93 needs the source band \
                 close below Ω_r (larger I, see Fig. 11 and the calibration), or a Rayleigh pick: \
                 the surface P/R ratio of the same run is {}.",
                fmt4(params.omega_r()),
                fmt4(omega_src),
                fmt4(relaxed),
                fmt4(rot_pr)
            ),
        ),
        row(
            "sec35_ratio_pr_with_rotation",
            "c_P/c_R on the surface line with rotation (the Rayleigh pulse read as 'S')",
            "1.93",
            Some(1.93),
            rot_pr,
            "",
            TOL_RUN,
            format!(
                "The largest surface arrival is the Rayleigh wave (continuum c_R/c_S = {} for these \
                 inputs); picking it as S inflates the ratio by that factor.",
                fmt4(
                    theory::rayleigh_speed_ratio(relaxed, 1.0).unwrap_or(f64::NAN)
                )
            ),
        ),
        row(
            "sec35_ratio_increase",
            "Increase of c_P/c_S by the rotation (Sec. 3.5)",
            "18.41 %",
            Some(0.1841),
            increase,
            "fraction",
            TOL_RUN,
            "Here 'with' is Table 2 (I = I⁰) and 'without' I = 10⁴·I⁰; the increase comes from the \
             frozen S being faster (√((1+3ξ)/(1+ξ)) = 1.155 at ξ = 0.2), not from a micro-inertia \
             effect above √3."
                .to_string(),
        ),
        row(
            "sec35_poisson_without_rotation",
            "Poisson's ratio without rotation (Eq. 75 of the simulated ratio)",
            "0.247",
            Some(0.247),
            nu(frz_ps),
            "",
            TOL_RUN,
            String::new(),
        ),
        row(
            "sec35_poisson_with_rotation",
            "Poisson's ratio with rotation (Eq. 75 of the simulated ratio)",
            "0.463",
            Some(0.463),
            nu(rot_ps),
            "",
            TOL_RUN,
            "ν ≤ 1/3 whenever c_P/c_S ≤ √3 (Eq. 75), so it follows the ratio rows.".to_string(),
        ),
        row(
            "fig10_eq75_at_163",
            "Eq. 75 at the paper's c_P/c_S = 1.63",
            "0.247",
            Some(0.247),
            nu(1.63),
            "",
            TOL_EXACT,
            String::new(),
        ),
        row(
            "fig10_eq75_at_193",
            "Eq. 75 at the paper's c_P/c_S = 1.93",
            "0.463",
            Some(0.463),
            nu(1.93),
            "",
            TOL_EXACT,
            String::new(),
        ),
        row(
            "sec35_excess_over_sqrt3",
            "How far 1.93 exceeds √3 (Sec. 3.5)",
            "6.13 %",
            Some(0.0613),
            1.93 / 3f64.sqrt() - 1.0,
            "fraction",
            TOL_EXACT,
            "Computed from the paper's own numbers: 1.93/√3 − 1 = 11.43 %, not 6.13 %. (1.93/1.8188 − 1 \
             = 6.13 % would need a limit of 1.8188, which no formula of the paper gives.)"
                .to_string(),
        ),
        row(
            "sec35_poisson_increase",
            "Increase of Poisson's ratio 0.247 → 0.463 (Sec. 3.5)",
            "87.45 %",
            Some(0.8745),
            0.463 / 0.247 - 1.0,
            "fraction",
            TOL_EXACT,
            "From the paper's own numbers (consistent).".to_string(),
        ),
    ];
    Ok(StudyOutput {
        tables: vec![Table {
            name: study.into(),
            csv: csv(
                &[
                    "case",
                    "inertia_ratio",
                    "ratio_ps",
                    "ratio_pr",
                    "poisson_ps",
                    "c_p_km_s",
                    "c_s_km_s",
                    "c_r_km_s",
                ],
                &[
                    vec![
                        1.0,
                        params.inertia / params.reference_inertia(),
                        rot_ps,
                        rot_pr,
                        nu(rot_ps),
                        or_nan(a_rot.p.velocity()),
                        or_nan(a_rot.s.velocity()),
                        or_nan(a_rot.r.velocity()),
                    ],
                    vec![
                        2.0,
                        FROZEN_INERTIA_RATIO,
                        frz_ps,
                        or_nan(a_frz.ratio_pr),
                        nu(frz_ps),
                        or_nan(a_frz.p.velocity()),
                        or_nan(a_frz.s.velocity()),
                        or_nan(a_frz.r.velocity()),
                    ],
                ],
            ),
        }],
        figures: vec![figure(study, fig, 1200, 800)],
        rows,
        markdown: format!(
            "![{study}]({study}.png)\n\nCase 1: Table 2 inputs (rotation free, I = I⁰); case 2: \
             I = 10⁴·I⁰ (rotation frozen). {}; Ricker {} MHz delayed to start at rest; P/S on the \
             buried 45° line, P/R on the surface line.\n",
            scale_note(scale),
            base.freq
        ),
    })
}

// ---------------------------------------------------------------------------------------
// Fig. 11: velocities against micro-inertia
// ---------------------------------------------------------------------------------------

/// Fig. 11: dimensionless P and S velocities (c/c⁰, c⁰ the smallest of the sweep, as in the
/// paper) against I/I⁰ from 1 to 10⁵, simulated picks and the exact (Bloch) phase velocity at
/// the source's centre frequency along the receivers' ray.
pub fn fig11(scale: Scale) -> Result<StudyOutput, ReproduceError> {
    let study = "fig11_inertia";
    let ratios: Vec<f64> = match scale {
        Scale::Full => vec![1.0, 3.0, 10.0, 30.0, 100.0, 300.0, 1e3, 1e4, 1e5],
        Scale::Quick => vec![1.0, 10.0, 100.0, 1e3, 1e5],
    };
    let mut base = picking_model(scale);
    base.mass = MassSpec::Density(COPPER_DENSITY);
    let models: Vec<Model> = ratios
        .iter()
        .map(|&r| {
            let mut m = base.clone();
            m.inertia = InertiaSpec::Ratio(r);
            m
        })
        .collect();
    let runs = run_all(study, &models)?;
    let mut cp = Vec::new();
    let mut cs = Vec::new();
    for run in &runs {
        let a = run.analysis(study)?;
        cp.push(or_nan(a.p.velocity()));
        cs.push(or_nan(a.s.velocity()));
    }
    let min_finite = |v: &[f64]| {
        v.iter()
            .copied()
            .filter(|x| x.is_finite())
            .fold(f64::INFINITY, f64::min)
    };
    let (cp0, cs0) = (min_finite(&cp), min_finite(&cs));
    // Bloch along the buried ray (−45°) at ω = 2πf, on a fine log grid.
    let p0 = runs[0].setup.params;
    let i0 = p0.reference_inertia();
    let omega = 2.0 * PI * base.freq;
    let angle = -PI / 4.0;
    let grid: Vec<f64> = (0..=100)
        .map(|i| 10f64.powf(5.0 * i as f64 / 100.0))
        .collect();
    let bloch: Vec<(f64, Option<f64>, Option<f64>)> = grid
        .par_iter()
        .map(|&r| {
            let mut p = p0;
            p.inertia = r * i0;
            let (a, b) = bloch_phase_speeds(p, angle, omega);
            (r, a, b)
        })
        .collect();
    let series_sim = |v: &[f64], c0: f64| -> Vec<(f64, f64)> {
        ratios.iter().zip(v).map(|(r, c)| (*r, c / c0)).collect()
    };
    let b_p: Vec<(f64, f64)> = bloch
        .iter()
        .map(|(r, a, _)| (*r, or_nan(*a) / cp0))
        .collect();
    let b_s: Vec<(f64, f64)> = bloch
        .iter()
        .map(|(r, _, b)| (*r, or_nan(*b) / cs0))
        .collect();
    let lw = theory::LatticeLongWave::new(p0.kn, p0.ks, p0.mass, p0.d, i0)
        .map_err(|e| fail(study, e))?;
    // I/I⁰ at which Ω_r equals the source's ω (Ω_r² ∝ 1/I).
    let res_ratio = (lw.omega_r() / omega).powi(2);
    let a = LinePlot::new("(a) P wave", Axis::log10("I/I⁰"), Axis::linear("c_P/c_P⁰"))
        .series(Series::new("Bloch phase velocity at f", b_p).line(LineStyle::Dashed))
        .series(
            Series::new("simulated (first break)", series_sim(&cp, cp0))
                .line(LineStyle::None)
                .marker(Marker::Circle)
                .color(PALETTE[0]),
        )
        .legend(LegendPosition::Auto);
    let b = LinePlot::new("(b) S wave", Axis::log10("I/I⁰"), Axis::linear("c_S/c_S⁰"))
        .series(
            Series::new("Bloch phase velocity at f", b_s)
                .line(LineStyle::Dashed)
                .color(PALETTE[1]),
        )
        .series(
            Series::new("simulated (onset)", series_sim(&cs, cs0))
                .line(LineStyle::None)
                .marker(Marker::Square)
                .color(PALETTE[1]),
        )
        .ref_line(RefLine::vertical(res_ratio).label("Ω_r = ω"))
        .ref_line(
            RefLine::horizontal(lw.cs(RotationLimit::Relaxed) / cs0).label("long-wave relaxed"),
        )
        .ref_line(RefLine::horizontal(lw.cs(RotationLimit::Frozen) / cs0).label("long-wave frozen"))
        .legend(LegendPosition::UpperLeft);
    let fig = Figure::new(format!(
        "Fig. 11 Dimensionless P and S velocities against dimensionless micro-inertia I/I⁰ (c⁰: smallest simulated); {}",
        scale_note(scale)
    ))
    .panel(a)
    .panel(b);
    let idx = |r: f64| ratios.iter().position(|x| (x - r).abs() < 1e-9);
    let cs_at = |r: f64| idx(r).map(|i| cs[i]).unwrap_or(f64::NAN);
    let cp_var = cp
        .iter()
        .copied()
        .filter(|x| x.is_finite())
        .fold(f64::NEG_INFINITY, f64::max)
        / cp0
        - 1.0;
    let rows = vec![
        row(
            "fig11_cp_variation",
            "Spread of c_P over I/I⁰ = 1 … 10⁵ (max/min − 1)",
            "little effect",
            None,
            cp_var,
            "",
            TOL_RUN,
            String::new(),
        ),
        row(
            "fig11_cs_rise_1e3",
            "c_S(10³·I⁰)/c_S(I⁰) − 1: the S wave speeds up with I (Sec. 3.5)",
            "considerable (tends to the classical LSM)",
            None,
            cs_at(1e3) / cs_at(1.0) - 1.0,
            "",
            TOL_RUN,
            format!(
                "Long-wave limits: frozen/relaxed c_S = √((1+3ξ)/(1+ξ)) = {}. Between them the S \
                 speed dips where the source band meets the rotational resonance (Ω_r = ω at \
                 I/I⁰ = {}): the S branch ends at ω_c = Ω_r√((1+ξ)/(1+3ξ)) and a stop band follows.",
                fmt4((1.6f64 / 1.2).sqrt()),
                fmt4(res_ratio)
            ),
        ),
        row(
            "fig11_cs_settled_1e3",
            "|c_S(10³·I⁰)/c_S(10⁵·I⁰) − 1|: S settled by 10³·I⁰ (Sec. 3.5)",
            "≈ 0 ('stable by 10³')",
            Some(0.0),
            (cs_at(1e3) / cs_at(1e5) - 1.0).abs(),
            "",
            TOL_RUN,
            String::new(),
        ),
    ];
    let mut table = Vec::new();
    for (i, r) in ratios.iter().enumerate() {
        let mut p = p0;
        p.inertia = r * i0;
        let (bp, bs) = bloch_phase_speeds(p, angle, omega);
        table.push(vec![*r, cp[i], cs[i], or_nan(bp), or_nan(bs)]);
    }
    Ok(StudyOutput {
        tables: vec![Table {
            name: study.into(),
            csv: csv(
                &[
                    "inertia_ratio",
                    "c_p_sim_km_s",
                    "c_s_sim_km_s",
                    "c_p_bloch_km_s",
                    "c_s_bloch_km_s",
                ],
                &table,
            ),
        }],
        figures: vec![figure(study, fig, 1400, 600)],
        rows,
        markdown: format!(
            "![{study}]({study}.png)\n\nc⁰ = {} km/s (P) and {} km/s (S), the smallest simulated \
             speeds. Bloch: phase velocity ω/k of the exact lattice at ω = 2πf = {} rad/µs along \
             the buried ray; the S curve has a gap where ω falls in the stop band ω_c < ω < Ω_r. \
             {}.\n",
            fmt4(cp0),
            fmt4(cs0),
            fmt4(omega),
            scale_note(scale)
        ),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The model text is accepted by the configuration layer for both scales.
    #[test]
    fn models_validate() {
        for s in [Scale::Quick, Scale::Full] {
            for m in [paper_model(s), picking_model(s)] {
                let setup = config::load(&m.toml(), "test", &[]).expect("valid model");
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

    /// Spectral peaks: two separated maxima are found, largest first; close ones merge.
    #[test]
    fn spectral_peaks_finds_and_merges() {
        let f: Vec<f64> = (0..200).map(|i| i as f64 * 0.05).collect();
        let g = |x: f64, c: f64, w: f64| (-(x - c).powi(2) / w).exp();
        let a: Vec<f64> = f
            .iter()
            .map(|&x| g(x, 2.0, 0.1) + 0.6 * g(x, 6.0, 0.1))
            .collect();
        let p = spectral_peaks(&f, &a, 0.25, 10.0, 0.5);
        assert_eq!(p.len(), 2);
        assert!((p[0].0 - 2.0).abs() < 0.06 && (p[1].0 - 6.0).abs() < 0.06);
    }
}
