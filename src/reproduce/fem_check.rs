//! Paper Sec. 4 and the snapshots of Sec. 3.5: Fig. 9 (u_y at t = 4 µs, classical against
//! micro-polar), Figs. 13–14 (the classical LSM against an FEM on the same nodes) and the
//! FEM's own convergence on refinement.
//!
//! # The model (Sec. 4)
//! The half-disc of Fig. 3 (R = 20 mm, free flat surface on top, the arc absorbing: a 4 mm
//! sponge, as the `paper-table2` preset), Table 2's springs (Kn = 77.89 GPa·m, ξ = 0.2) at
//! copper's cell density (8970 kg/m³, so m = 49.72 mg at d = 0.08 mm and 77.69 mg at
//! d = 0.1 mm), Cundall damping ζ = 0.06, Δt = 10 ns, and the paper's Ricker (T = 0.5 µs,
//! f = 2 MHz) with a delay t₀ = 0.5 µs so that it starts at rest (|u(0)| ≈ 1e-8·A0 instead of
//! the formula's 0.33·A0, docs/physics.md; the wavelet centre is at t_c = 0.75 µs). The receiver is
//! the surface node 10 mm from the source. Both scales use the paper's d = 0.1 mm and R (the
//! window below needs R); quick runs 7 µs instead of the paper's 10 µs.
//!
//! # The two rotation limits
//! - "Classical" (the paper's I → ∞): I = 10⁸·I⁰ (I⁰ = m d²/8, Eq. 76), Ω_r = √(3 Ks d²/I)
//!   ≈ 0.009 rad/µs, so over the 10 µs run θ stays frozen and c_S is the *frozen*
//!   √(3(Kn + 3Ks)d²/8m).
//! - Micro-polar: Table 2's identified I = 0.04 mg·mm² ≈ 1.006·I⁰ (kept as the ratio I/I⁰ at
//!   other d). Its Ω_r ≈ 69 rad/µs (d = 0.1 mm) lies far above the source band (ω ≤ 25
//!   rad/µs), so it is the *relaxed* limit, c_S = √(µ/ρ) — the same long-wave speeds as the
//!   FEM with Eqs. 66–67.
//!
//! # The two FEMs
//! The FEM of Eqs. 66–67 is the *relaxed* continuum; the classical (I → ∞) LSM's long-wave
//! continuum is the *frozen-rotation* one, Eqs. 66–67 plus ½η w² with η = √3 Ks/2
//! ([`crate::fem::Continuum`]). Both run on the same nodes. The acceptance of the cross-check is
//! a refinement study (d = 0.1, 0.05 and, at full scale, 0.025 mm; ζ = 0 in both codes, since
//! Cundall's damping is nonlinear): the classical LSM's difference from the frozen-rotation FEM
//! must fall at an order of at least [`MIN_REFINEMENT_ORDER`], and from the Eqs. 66–67 FEM it
//! must not.
//!
//! # The comparison window
//! Reflections: the earliest wave that has touched the sponge (inner radius R − W) reaches
//! the receiver at offset r after the path (R − W) + (R − W − r) at c_P, so the traces are
//! compared on [0, t_on + (2(R − W) − r)/c_P] with the wavelet onset t_on = t_c − 1/f (the
//! Ricker envelope is 5e-5 there). The P window ends where the fastest S could arrive,
//! t_on + r/c_S,frozen.

use std::fmt::Write as _;

use super::{NamedFigure, ReportRow, ReproduceError, Scale, StudyOutput, Table};
use crate::analysis::dispersion::{Branches, Wave};
use crate::bloch::LatticeParams;
use crate::config::{self, Override, Setup, Value};
use crate::error::ConfigError;
use crate::fem::{
    standing_wave_convergence, Continuum, ConvergenceRow, FemModel, Material, WaveMode,
};
use crate::plot::{
    robust_colour_limit, Axis, FieldImage, Figure, LegendPosition, LinePlot, LineStyle, Marker,
    RefLine, Series,
};
use crate::signal::compare::{normalised_l2, onset_time};
use crate::signal::xcorr::windowed_delay;
use crate::sim::run::RunOutput;
use crate::theory::{
    rayleigh_speed, rayleigh_speed_frozen_rotation, LatticeLongWave, RotationLimit,
};

const STUDY_SNAP: &str = "Fig. 9 snapshots";
const STUDY_FEM: &str = "Figs. 13-14 FEM cross-check";

/// I/I⁰ of the "classical" (rotation frozen) LSM.
pub const CLASSICAL_INERTIA_RATIO: f64 = 1e8;
/// Table 2's identified inertia as a ratio: 0.04 mg·mm² / (49.72 mg · (0.08 mm)² / 8).
pub const TABLE2_INERTIA_RATIO: f64 = 0.04 / (49.72 * 0.08 * 0.08 / 8.0);
/// Snapshot time (µs), Sec. 3.5 and Sec. 4.
pub const SNAPSHOT_US: f64 = 4.0;
/// Receiver offset along the surface (mm), Fig. 14.
pub const RECEIVER_MM: f64 = 10.0;
/// Source delay t₀ (µs) for a clean onset.
const SOURCE_DELAY_US: f64 = 0.5;

/// The Sec. 4 model at a scale.
#[derive(Debug, Clone, Copy)]
struct Sec4 {
    /// Spacing (mm), radius (mm), sponge width (mm), run length (µs), Cundall ζ.
    d: f64,
    radius: f64,
    sponge: f64,
    duration: f64,
    zeta: f64,
}

/// The paper's Sec. 4 spacing (mm) and its Δt (µs); finer levels keep Δt/d.
const PAPER_D: f64 = 0.1;
const PAPER_DT: f64 = 0.01;

impl Sec4 {
    fn at(scale: Scale) -> Sec4 {
        Sec4 {
            // d = 0.2 mm (kd_S = 1.18 at 2 MHz) disperses the surface waves so much that the
            // S/Rayleigh delay can no longer be read off by cross-correlation, so the quick
            // scale keeps the paper's d and only stops shortly after the window.
            d: PAPER_D,
            radius: 20.0,
            sponge: 4.0,
            duration: match scale {
                Scale::Quick => 7.0,
                Scale::Full => 10.0,
            },
            zeta: 0.06,
        }
    }

    /// The same model at spacing `d`, undamped, run to just past the pre-reflection window:
    /// a level of the refinement study.
    fn refined(self, d: f64) -> Sec4 {
        Sec4 {
            d,
            duration: 7.0,
            zeta: 0.0,
            ..self
        }
    }

    fn setup(&self, inertia_ratio: f64, study: &str) -> Result<Setup, ReproduceError> {
        let name = "preset paper-table2 (Sec. 4)";
        let e = |e: ConfigError| err(study, e);
        let text = config::preset_text("paper-table2").map_err(e)?;
        let dt = PAPER_DT * self.d / PAPER_D;
        let float = toml::Value::Float;
        let mut surface = toml::Table::new();
        surface.insert("start".into(), float(RECEIVER_MM));
        surface.insert("stop".into(), float(RECEIVER_MM));
        surface.insert("step".into(), float(1.0));
        let ov = [
            Override::new("lattice.spacing", self.d),
            Override::new("lattice.radius", self.radius),
            Override::new("lattice.density", 8970.0),
            Override::new("lattice.inertia_ratio", inertia_ratio),
            Override::new("boundary.edge", "absorbing"),
            Override::new("boundary.sponge_width", self.sponge),
            Override::new("damping.zeta", self.zeta),
            Override::new("time.dt", dt),
            Override::new("time.duration", self.duration),
            Override::new("time.sample_interval", 0.01),
            Override::new("source.delay", SOURCE_DELAY_US),
            Override::new("receivers.surface", Value::Toml(surface.into())),
            Override::new(
                "output.snapshots",
                Value::Toml(toml::Value::Array(vec![float(SNAPSHOT_US)])),
            ),
            Override::new("output.energy_samples", 0i64),
        ]
        .into_iter()
        .collect::<Result<Vec<_>, _>>()
        .map_err(e)?;
        let raw = config::parse_raw(text, name, &ov).map_err(e)?;
        Setup::from_raw(&raw, name).map_err(e)
    }
}

fn err(study: &str, e: impl std::fmt::Display) -> ReproduceError {
    ReproduceError::Study {
        study: study.to_string(),
        message: e.to_string(),
    }
}

fn run_lsm(setup: &Setup, study: &str) -> Result<RunOutput, ReproduceError> {
    setup.run(|_, _| {}).map_err(|e| err(study, e))
}

fn run_fem(setup: &Setup, continuum: Continuum, study: &str) -> Result<RunOutput, ReproduceError> {
    setup
        .run_fem(continuum, |_, _| {})
        .map_err(|e| err(study, e))
}

/// Long-wave speeds (c_P, c_S relaxed, c_S frozen) in km/s.
fn speeds(p: &LatticeParams) -> (f64, f64, f64) {
    match LatticeLongWave::new(p.kn, p.ks, p.mass, p.d, p.inertia) {
        Ok(lw) => (
            lw.cp(),
            lw.cs(RotationLimit::Relaxed),
            lw.cs(RotationLimit::Frozen),
        ),
        Err(_) => (f64::NAN, f64::NAN, f64::NAN),
    }
}

/// Wavelet centre t_c (µs) and frequency f (MHz) of the setup's source.
fn source_timing(setup: &Setup) -> (f64, f64) {
    match setup.source {
        Some(s) => (
            crate::analysis::wavelet_centre(&s.wavelet),
            s.wavelet.frequency(),
        ),
        None => (f64::NAN, f64::NAN),
    }
}

/// The u_y snapshot of a run as a field panel (coordinates in mm).
fn field_panel(
    setup: &Setup,
    out: &RunOutput,
    title: &str,
    limit: f64,
    study: &str,
) -> Result<FieldImage, ReproduceError> {
    let snap = out
        .snapshots
        .first()
        .ok_or_else(|| err(study, "the run recorded no snapshot"))?;
    let lat = &setup.lattice;
    let (x, y): (Vec<f64>, Vec<f64>) = lat.nodes.iter().map(|&p| lat.position(p)).unzip();
    Ok(FieldImage::new(title, "u_y (mm)", x, y, snap.uy.clone()).limit(limit))
}

/// Colour limit shared by panels: the 99th percentile of |u_y| over the nodes at least 1.5 mm
/// from the source (the prescribed source node and the surface wave near it would otherwise
/// wash out the body waves), [`crate::plot::robust_colour_limit`].
fn colour_limit(setup: &Setup, outs: &[&RunOutput]) -> f64 {
    let lat = &setup.lattice;
    let (x, y): (Vec<f64>, Vec<f64>) = lat.nodes.iter().map(|&p| lat.position(p)).unzip();
    let fields: Vec<&[f64]> = outs
        .iter()
        .filter_map(|o| o.snapshots.first().map(|s| s.uy.as_slice()))
        .collect();
    robust_colour_limit(&x, &y, &fields, (0.0, 0.0), 1.5)
}

/// 2-D Poisson's ratio ν = 1 − 2/(c_P/c_S)² (Eq. 75), with rounding noise about 0 removed.
fn poisson_2d(ratio: f64) -> f64 {
    let nu = 1.0 - 2.0 / (ratio * ratio);
    if nu.abs() < 1e-12 {
        0.0
    } else {
        nu
    }
}

/// `fmt` helper: fixed decimals.
fn f(v: f64, n: usize) -> String {
    format!("{v:.n$}")
}

/// Fig. 9: u_y at t = 4 µs for the classical (I = 10⁸ I⁰, rotation frozen) and the micro-polar
/// (Table 2's I ≈ I⁰) LSM on the Sec. 4 model.
pub fn snapshots(scale: Scale) -> Result<StudyOutput, ReproduceError> {
    let st = STUDY_SNAP;
    let case = Sec4::at(scale);
    let classical = case.setup(CLASSICAL_INERTIA_RATIO, st)?;
    let polar = case.setup(TABLE2_INERTIA_RATIO, st)?;
    let (oc, op) = (run_lsm(&classical, st)?, run_lsm(&polar, st)?);
    let limit = colour_limit(&classical, &[&oc, &op]);
    let (cp, csr, csf) = speeds(&polar.params);
    let (tc, _) = source_timing(&polar);
    let t = SNAPSHOT_US - tc;
    let fig = Figure::new(format!(
        "Fig. 9 Vertical displacement u_y at t = {SNAPSHOT_US} µs (d = {} mm, ζ = 0.06): classical against micro-polar LSM",
        case.d
    ))
    .panel(field_panel(
        &classical,
        &oc,
        &format!("(a) classical, I = 1e8·I⁰ (c_P/c_S = {})", f(cp / csf, 3)),
        limit,
        st,
    )?)
    .panel(field_panel(
        &polar,
        &op,
        &format!(
            "(b) micro-polar, I = {}·I⁰ (c_P/c_S = {})",
            f(TABLE2_INERTIA_RATIO, 3),
            f(cp / csr, 3)
        ),
        limit,
        st,
    )?);
    let lat = &classical.lattice;
    let mut csv = String::from("x_mm,y_mm,uy_classical_mm,uy_micropolar_mm\n");
    if let (Some(a), Some(b)) = (oc.snapshots.first(), op.snapshots.first()) {
        for (k, &p) in lat.nodes.iter().enumerate() {
            let (x, y) = lat.position(p);
            let _ = writeln!(csv, "{x:?},{y:?},{:?},{:?}", a.uy[k], b.uy[k]);
        }
    }
    let omega_r = polar.params.omega_r();
    let mut md = String::new();
    let _ = writeln!(
        md,
        "## Fig. 9 Wavefield snapshots at t = {SNAPSHOT_US} µs: classical against micro-polar\n"
    );
    let _ = writeln!(md, "![Fig. 9](fig09_snapshots.png)\n");
    let _ = writeln!(
        md,
        "Setup: the Sec. 4 model (half-disc R = {} mm, d = {} mm, {} nodes, Table 2 springs at copper's cell density, \
         ζ = 0.06, Δt = 10 ns, 4 mm absorbing sponge on the arc), the paper's Ricker (T = 0.5 µs, f = 2 MHz) delayed by \
         t₀ = {SOURCE_DELAY_US} µs for a clean onset (centre t_c = {tc} µs). Colour scale ±{:.3e} mm (99th percentile of |u_y| \
         beyond 1.5 mm of the source; larger values saturate).\n",
        case.radius,
        case.d,
        lat.node_count(),
        limit
    );
    let _ = writeln!(
        md,
        "- (a) *classical*, the paper's I → ∞: I = 10⁸·I⁰ (Ω_r = {:.4} rad/µs, a period far beyond the run), so θ stays \
         frozen: c_P = {} km/s, frozen c_S = {} km/s, c_P/c_S = {}.\n\
         - (b) *micro-polar*, Table 2's identified inertia ratio at this spacing: I = {}·I⁰ = {} mg·mm² at d = {} mm \
         (Table 2's 0.04 mg·mm² is that ratio at d = 0.08 mm): Ω_r = {} rad/µs lies far above the source band \
         (ω ≈ 12.6 rad/µs), so the rotation is relaxed: c_S = {} km/s, c_P/c_S = {}.\n",
        classical.params.omega_r(),
        f(cp, 3),
        f(csf, 3),
        f(cp / csf, 3),
        f(polar.params.inertia / polar.params.reference_inertia(), 4),
        f(polar.params.inertia, 4),
        polar.params.d,
        f(omega_r, 1),
        f(csr, 3),
        f(cp / csr, 3)
    );
    let _ = writeln!(
        md,
        "Expected front radii {} µs after the wavelet centre: P {} mm in both; S {} mm (a) and {} mm (b). \
         The paper reads 1.63 off (a) and 1.93 off (b). The order is the same here: the classical (I → ∞) model has \
         the lower ratio, {} against {}, because freezing the rotation *stiffens* S (factor √((1+3ξ)/(1+ξ)) = {}). \
         What differs is the values: neither reaches √3, and the paper's \"without rotation\" 1.63 is this model's \
         *with-rotation* (relaxed) value, Eq. 71's {}, since the Table 2 inertia is in the relaxed regime. A ratio \
         above √3 needs a source band close to Ω_r (docs/physics.md); this Ricker is not.\n",
        f(t, 2),
        f(cp * t, 1),
        f(csf * t, 1),
        f(csr * t, 1),
        f(cp / csf, 3),
        f(cp / csr, 3),
        f(csf / csr, 3),
        f(cp / csr, 3)
    );
    let rows = vec![
        ReportRow {
            id: "fig09_ratio_classical".into(),
            quantity: "c_P/c_S of the Fig. 9 classical model (I = 1e8·I⁰, long-wave, rotation frozen)".into(),
            paper: "1.63".into(),
            paper_value: Some(1.63),
            ours: cp / csf,
            unit: String::new(),
            tolerance: 1e-9,
            cause: format!(
                "The paper's 1.63 is the relaxed ratio √((3+ξ)/(1+ξ)) of Eq. 71; with I → ∞ the rotation is frozen and \
                 c_S rises by √((1+3ξ)/(1+ξ)) = {}, giving √((3+ξ)/(1+3ξ)) = {} (docs/physics.md).",
                f(csf / csr, 4),
                f(cp / csf, 4)
            ),
        },
        ReportRow {
            id: "fig09_ratio_micropolar".into(),
            quantity: "c_P/c_S of the Fig. 9 micro-polar model (Table 2 I ≈ I⁰, long-wave)".into(),
            paper: "1.93".into(),
            paper_value: Some(1.93),
            ours: cp / csr,
            unit: String::new(),
            tolerance: 1e-9,
            cause: format!(
                "Table 2's I puts Ω_r = {} rad/µs far above the 2 MHz band (12.6 rad/µs), the relaxed limit: \
                 c_P/c_S = √((3+ξ)/(1+ξ)) = {} ≤ √3. Above √3 only near the rotational resonance.",
                f(omega_r, 1),
                f(cp / csr, 4)
            ),
        },
    ];
    Ok(StudyOutput {
        tables: vec![Table {
            name: "fig09_snapshots".into(),
            csv,
        }],
        figures: vec![NamedFigure {
            name: "fig09_snapshots".into(),
            figure: fig,
            width: 1400,
            height: 520,
        }],
        rows,
        markdown: md,
    })
}

/// The comparison windows of a setup (µs): (t_on, end of the P window, end before reflections).
fn windows(case: &Sec4, setup: &Setup) -> (f64, f64, f64) {
    let (cp, _, csf) = speeds(&setup.params);
    let (tc, freq) = source_timing(setup);
    let t_on = tc - 1.0 / freq;
    let r = RECEIVER_MM;
    let path = 2.0 * (case.radius - case.sponge) - r;
    (t_on, t_on + r / csf, t_on + path / cp)
}

/// Bloch P phase speeds (km/s) at angular frequency ω (rad/µs) along the surface (0°, a
/// bond) of the lattice and of the FEM's interior stencil.
fn p_speeds_at(params: &LatticeParams, fem: &FemModel, omega: f64) -> (f64, f64) {
    let lsm = Branches::new(*params, 0.0)
        .k_of(Wave::P, omega)
        .map_or(f64::NAN, |k| omega / k);
    // The FEM's P branch along a bond rises monotonically to the zone edge K = 4π/(3d).
    let (mut a, mut b) = (0.0, 4.0 * std::f64::consts::PI / (3.0 * params.d));
    if fem.bloch_frequencies(b, 0.0)[1] < omega {
        return (lsm, f64::NAN);
    }
    for _ in 0..100 {
        let m = 0.5 * (a + b);
        if fem.bloch_frequencies(m, 0.0)[1] < omega {
            a = m;
        } else {
            b = m;
        }
    }
    (lsm, omega / (0.5 * (a + b)))
}

/// The box side (mm) of the standing-wave convergence study and its mesh columns.
fn convergence_levels(scale: Scale) -> (f64, Vec<usize>) {
    match scale {
        Scale::Quick => (0.4, vec![8, 16, 32, 64]),
        Scale::Full => (0.4, vec![8, 16, 32, 64, 128]),
    }
}

/// Spacings (mm) of the LSM–FEM refinement study; the first is the paper's.
fn refinement_levels(scale: Scale) -> Vec<f64> {
    match scale {
        Scale::Quick => vec![PAPER_D, PAPER_D / 2.0],
        Scale::Full => vec![PAPER_D, PAPER_D / 2.0, PAPER_D / 4.0],
    }
}

/// The smallest order of convergence accepted for the classical LSM against the FEM of its own
/// (frozen-rotation) continuum. The two codes differ at O(d) near the free surface (the LSM's
/// surface node carries m and whole bonds, the FEM's m/2 and half-stiff edges), so their
/// difference is expected to fall at first order; 0.75 leaves room for the pre-asymptotic
/// range (kd_S up to 0.5 at the paper's d).
pub const MIN_REFINEMENT_ORDER: f64 = 0.75;

/// One level of the refinement study: the classical LSM (I = 1e8·I⁰) against the FEM of the
/// frozen-rotation continuum and the FEM of Eqs. 66–67 on the same nodes, all undamped
/// (ζ = 0: Cundall's damping is nonlinear, so it is left out of a convergence study).
#[derive(Debug, Clone, PartialEq)]
pub struct RefinementRow {
    /// Spacing (mm) and k_S d at the source centre frequency (frozen c_S).
    pub d: f64,
    pub kd_s: f64,
    /// ‖LSM − FEM‖/‖FEM‖ of the 10 mm u_y trace against the frozen-rotation FEM, over the P
    /// window and before reflections.
    pub frozen_p: f64,
    pub frozen_all: f64,
    /// The same against the Eqs. 66–67 FEM.
    pub relaxed_p: f64,
    pub relaxed_all: f64,
    /// Cross-correlation delay (µs) of the Eqs. 66–67 FEM's S/surface part behind the LSM's,
    /// over [t_p_end, t_end].
    pub delay_relaxed: f64,
    /// Observed orders log(L2_prev/L2)/log(d_prev/d) before reflections.
    pub order_frozen: Option<f64>,
    pub order_relaxed: Option<f64>,
}

/// The finest level's traces (µs, mm) for the refinement figure.
#[derive(Debug, Clone, Default)]
struct LevelTraces {
    d: f64,
    times: Vec<f64>,
    lsm: Vec<f64>,
    frozen: Vec<f64>,
    relaxed: Vec<f64>,
}

/// The refinement study over `levels` (mm).
fn refinement(
    case: &Sec4,
    levels: &[f64],
    study: &str,
) -> Result<(Vec<RefinementRow>, LevelTraces), ReproduceError> {
    let mut rows: Vec<RefinementRow> = Vec::with_capacity(levels.len());
    let mut finest = LevelTraces::default();
    for &d in levels {
        let level = case.refined(d);
        let setup = level.setup(CLASSICAL_INERTIA_RATIO, study)?;
        let lsm = run_lsm(&setup, study)?;
        let frozen = run_fem(&setup, Continuum::FrozenRotation, study)?;
        let relaxed = run_fem(&setup, Continuum::Relaxed, study)?;
        let times = lsm.traces.times.clone();
        if frozen.traces.times != times || relaxed.traces.times != times {
            return Err(err(
                study,
                "the LSM and FEM traces have different sample times",
            ));
        }
        let (ul, uz, ur) = (
            lsm.traces.component(0, 1),
            frozen.traces.component(0, 1),
            relaxed.traces.component(0, 1),
        );
        let (_, t_p_end, t_end) = windows(&level, &setup);
        let (_, _, csf) = speeds(&setup.params);
        let (_, freq) = source_timing(&setup);
        let prev = rows.last();
        let order = |a: Option<f64>, b: f64, d0: f64| a.map(|a| (a / b).ln() / (d0 / d).ln());
        let frozen_all = normalised_l2(&times, &ul, &uz, 0.0, t_end);
        let relaxed_all = normalised_l2(&times, &ul, &ur, 0.0, t_end);
        let d_prev = prev.map_or(d, |r| r.d);
        rows.push(RefinementRow {
            d,
            kd_s: 2.0 * std::f64::consts::PI * freq / csf * d,
            frozen_p: normalised_l2(&times, &ul, &uz, 0.0, t_p_end),
            frozen_all,
            relaxed_p: normalised_l2(&times, &ul, &ur, 0.0, t_p_end),
            relaxed_all,
            delay_relaxed: windowed_delay(&times, &ul, &ur, t_p_end, t_end, 1.5)
                .unwrap_or(f64::NAN),
            order_frozen: order(prev.map(|r| r.frozen_all), frozen_all, d_prev),
            order_relaxed: order(prev.map(|r| r.relaxed_all), relaxed_all, d_prev),
        });
        finest = LevelTraces {
            d,
            times,
            lsm: ul,
            frozen: uz,
            relaxed: ur,
        };
    }
    Ok((rows, finest))
}

/// What [`fem_comparison`] measured, for the tests and the report.
#[derive(Debug, Clone, PartialEq)]
pub struct FemNumbers {
    /// Windows (µs): wavelet onset, end of the P window, end before reflections.
    pub t_on: f64,
    pub t_p_end: f64,
    pub t_end: f64,
    /// ‖LSM − FEM‖/‖FEM‖ of the 10 mm u_y trace: classical LSM over the P window and the
    /// whole pre-reflection window; relaxed (Table 2) LSM over the same two windows.
    pub l2_classical_p: f64,
    pub l2_classical_all: f64,
    pub l2_relaxed_p: f64,
    pub l2_relaxed_all: f64,
    /// The physics tolerance on the P-window difference (see the markdown).
    pub tol_p: f64,
    /// P onset (|u_y| first reaches 1 % of the FEM's P-window peak), µs: FEM, classical LSM,
    /// and the tolerance on their difference.
    pub onset_fem: f64,
    pub onset_classical: f64,
    pub tol_onset: f64,
    /// ‖LSM − FEM‖/‖FEM‖ of the classical LSM against the frozen-rotation FEM at the paper's
    /// d and ζ, over the P window and before reflections.
    pub l2_frozen_p: f64,
    pub l2_frozen_all: f64,
    /// Delay of the Eqs. 66–67 FEM's S/surface part behind the classical LSM's at the finest
    /// refinement level (cross-correlation over [t_p_end, t_end], µs) and the continuum
    /// prediction r(1/c_R,relaxed − 1/c_R,frozen) with the frozen continuum's own surface wave.
    pub delay_r: f64,
    pub delay_r_theory: f64,
    /// Surface-wave speeds (km/s): Rayleigh of the relaxed continuum, the frozen continuum's
    /// surface wave, and Rayleigh's formula applied to (c_P, c_S,frozen), which is not it.
    pub cr_relaxed: f64,
    pub cr_frozen: f64,
    pub cr_frozen_navier: f64,
    /// The refinement study, coarse to fine.
    pub refinement: Vec<RefinementRow>,
    /// Convergence rows of the standing P and S waves.
    pub conv_p: Vec<ConvergenceRow>,
    pub conv_s: Vec<ConvergenceRow>,
}

/// Everything the Figs. 13–14 study computes, before any figure or text: its runs, their
/// 10 mm u_y traces, the speeds and windows, and the numbers ([`FemNumbers`]).
struct FemComputation {
    case: Sec4,
    classical: Setup,
    relaxed: Setup,
    oc: RunOutput,
    or: RunOutput,
    of: RunOutput,
    ofz: RunOutput,
    times: Vec<f64>,
    uc: Vec<f64>,
    ur: Vec<f64>,
    uf: Vec<f64>,
    uz: Vec<f64>,
    p: LatticeParams,
    frozen_material: Material,
    finest: LevelTraces,
    cols: Vec<usize>,
    cp: f64,
    csr: f64,
    csf: f64,
    omega: f64,
    cp_lsm_f: f64,
    cp_fem_f: f64,
    kd_p: f64,
    dphase: f64,
    d0: f64,
    rate_p: f64,
    rate_s: f64,
    numbers: FemNumbers,
}

/// Figs. 13–14 and the FEM convergence, with the numbers as data.
pub fn fem_numbers(scale: Scale) -> Result<(StudyOutput, FemNumbers), ReproduceError> {
    let c = compute(scale)?;
    let (fig13, table13) = fig13_snapshot(&c)?;
    let (fig14, table14) = fig14_trace(&c)?;
    let (fig_conv, table_conv) = convergence_figure(&c);
    let (fig_ref, table_ref, table_fine) = refinement_figure(&c)?;
    let out = StudyOutput {
        tables: vec![table13, table14, table_conv, table_ref, table_fine],
        figures: vec![fig13, fig14, fig_conv, fig_ref],
        rows: report_rows(&c),
        markdown: markdown(&c),
    };
    Ok((out, c.numbers))
}

/// The runs and the numbers of Figs. 13–14: the Sec. 4 model by the classical and the relaxed
/// LSM and by both FEMs, the refinement study and the FEM's own convergence.
fn compute(scale: Scale) -> Result<FemComputation, ReproduceError> {
    let st = STUDY_FEM;
    let case = Sec4::at(scale);
    let classical = case.setup(CLASSICAL_INERTIA_RATIO, st)?;
    let relaxed = case.setup(TABLE2_INERTIA_RATIO, st)?;
    let oc = run_lsm(&classical, st)?;
    let or = run_lsm(&relaxed, st)?;
    let of = run_fem(&classical, Continuum::Relaxed, st)?;
    let ofz = run_fem(&classical, Continuum::FrozenRotation, st)?;
    let times = oc.traces.times.clone();
    if of.traces.times != times || or.traces.times != times || ofz.traces.times != times {
        return Err(err(
            st,
            "the LSM and FEM traces have different sample times",
        ));
    }
    let (uc, ur, uf, uz) = (
        oc.traces.component(0, 1),
        or.traces.component(0, 1),
        of.traces.component(0, 1),
        ofz.traces.component(0, 1),
    );
    let (t_on, t_p_end, t_end) = windows(&case, &classical);
    let l2_classical_p = normalised_l2(&times, &uc, &uf, 0.0, t_p_end);
    let l2_classical_all = normalised_l2(&times, &uc, &uf, 0.0, t_end);
    let l2_relaxed_p = normalised_l2(&times, &ur, &uf, 0.0, t_p_end);
    let l2_relaxed_all = normalised_l2(&times, &ur, &uf, 0.0, t_end);
    let l2_frozen_p = normalised_l2(&times, &uc, &uz, 0.0, t_p_end);
    let l2_frozen_all = normalised_l2(&times, &uc, &uz, 0.0, t_end);

    let p = classical.params;
    let (cp, csr, csf) = speeds(&p);
    let cr_relaxed = rayleigh_speed(cp, csr).unwrap_or(f64::NAN);
    let cr_frozen = rayleigh_speed_frozen_rotation(cp, csr, csf).unwrap_or(f64::NAN);
    let cr_frozen_navier = rayleigh_speed(cp, csf).unwrap_or(f64::NAN);
    let (_, freq) = source_timing(&classical);
    let omega = 2.0 * std::f64::consts::PI * freq;
    let fem_model =
        FemModel::new(classical.lattice.clone(), &p, Continuum::Relaxed).map_err(|e| err(st, e))?;
    let frozen_material = Material::of_lattice(p.kn, p.ks, Continuum::FrozenRotation);
    let (cp_lsm_f, cp_fem_f) = p_speeds_at(&p, &fem_model, omega);
    let kd_p = omega / cp * p.d;
    // Tolerance on the P window: the phase mismatch k r |Δc/c| accumulated by the two
    // discretisations' Bloch P speeds at the centre frequency, plus the O(kd) difference of
    // their free-surface boundary layers (the receiver is a surface node: the LSM's surface
    // node carries m and full bonds, the FEM's m/2 and half-stiff edges).
    let dphase = omega / cp * RECEIVER_MM * (cp_lsm_f / cp_fem_f - 1.0).abs();
    let tol_p = dphase + kd_p;
    // P onset: one absolute level for all traces, 1 % of the FEM's P-window peak.
    let p_peak = times
        .iter()
        .zip(&uf)
        .filter(|(t, _)| **t <= t_p_end)
        .fold(0.0f64, |m, (_, v)| m.max(v.abs()));
    let level = 0.01 * p_peak;
    let onset_fem = onset_time(&times, &uf, level).unwrap_or(f64::NAN);
    let onset_classical = onset_time(&times, &uc, level).unwrap_or(f64::NAN);
    let sample = classical.dt * classical.sample_every as f64;
    let tol_onset = sample + RECEIVER_MM * (1.0 / cp_lsm_f - 1.0 / cp_fem_f).abs();
    let (refine, finest) = refinement(&case, &refinement_levels(scale), st)?;
    let delay_r = refine.last().map_or(f64::NAN, |r| r.delay_relaxed);
    let delay_r_theory = RECEIVER_MM * (1.0 / cr_relaxed - 1.0 / cr_frozen);

    // FEM convergence.
    let (d0, cols) = convergence_levels(scale);
    let conv_params = LatticeParams {
        d: d0,
        mass: p.mass * (d0 / p.d).powi(2),
        ..p
    };
    let conv_p = standing_wave_convergence(&conv_params, Continuum::Relaxed, WaveMode::P, &cols)
        .map_err(|e| err(st, e))?;
    let conv_s = standing_wave_convergence(&conv_params, Continuum::Relaxed, WaveMode::S, &cols)
        .map_err(|e| err(st, e))?;

    let rate = |rows: &[ConvergenceRow]| rows.last().and_then(|r| r.rate).unwrap_or(f64::NAN);
    let (rate_p, rate_s) = (rate(&conv_p), rate(&conv_s));

    let numbers = FemNumbers {
        t_on,
        t_p_end,
        t_end,
        l2_classical_p,
        l2_classical_all,
        l2_relaxed_p,
        l2_relaxed_all,
        tol_p,
        onset_fem,
        onset_classical,
        tol_onset,
        l2_frozen_p,
        l2_frozen_all,
        delay_r,
        delay_r_theory,
        cr_relaxed,
        cr_frozen,
        cr_frozen_navier,
        refinement: refine,
        conv_p,
        conv_s,
    };

    Ok(FemComputation {
        case,
        classical,
        relaxed,
        oc,
        or,
        of,
        ofz,
        times,
        uc,
        ur,
        uf,
        uz,
        p,
        frozen_material,
        finest,
        cols,
        cp,
        csr,
        csf,
        omega,
        cp_lsm_f,
        cp_fem_f,
        kd_p,
        dphase,
        d0,
        rate_p,
        rate_s,
        numbers,
    })
}

/// Fig. 13: the u_y snapshots of the four runs on the same nodes, and their table.
fn fig13_snapshot(c: &FemComputation) -> Result<(NamedFigure, Table), ReproduceError> {
    let st = STUDY_FEM;
    let lat = &c.classical.lattice;
    let case = c.case;
    let classical = &c.classical;
    let relaxed = &c.relaxed;
    let oc = &c.oc;
    let or = &c.or;
    let of = &c.of;
    let ofz = &c.ofz;
    // Fig. 13.
    let limit = colour_limit(classical, &[oc, or, of, ofz]);
    let fig13 = Figure::new(format!(
        "Fig. 13 Vertical displacement u_y at t = {SNAPSHOT_US} µs on the same nodes (d = {} mm): FEM against LSM",
        case.d
    ))
    .rows(2)
    .panel(field_panel(classical, of, "(a) FEM (P1, lumped mass, Eqs. 66-67)", limit, st)?)
    .panel(field_panel(classical, oc, "(b) classical LSM, I = 1e8·I⁰", limit, st)?)
    .panel(field_panel(relaxed, or, "(c) LSM, Table 2 I (relaxed)", limit, st)?)
    .panel(field_panel(
        classical,
        ofz,
        "(d) FEM, frozen-rotation continuum (Eqs. 66-67 + η)",
        limit,
        st,
    )?);
    let mut csv13 = String::from(
        "x_mm,y_mm,uy_fem_mm,uy_lsm_classical_mm,uy_lsm_relaxed_mm,uy_fem_frozen_mm\n",
    );
    if let (Some(a), Some(b), Some(c), Some(z)) = (
        of.snapshots.first(),
        oc.snapshots.first(),
        or.snapshots.first(),
        ofz.snapshots.first(),
    ) {
        for (k, &q) in lat.nodes.iter().enumerate() {
            let (x, y) = lat.position(q);
            let _ = writeln!(
                csv13,
                "{x:?},{y:?},{:?},{:?},{:?},{:?}",
                a.uy[k], b.uy[k], c.uy[k], z.uy[k]
            );
        }
    }
    Ok((
        NamedFigure {
            name: "fig13_fem_snapshot".into(),
            figure: fig13,
            width: 1400,
            height: 860,
        },
        Table {
            name: "fig13_fem_snapshot".into(),
            csv: csv13,
        },
    ))
}

/// Fig. 14: the 10 mm u_y traces of the four runs, and their table.
fn fig14_trace(c: &FemComputation) -> Result<(NamedFigure, Table), ReproduceError> {
    let r = RECEIVER_MM;
    let case = c.case;
    let times = &c.times;
    let uc = &c.uc;
    let ur = &c.ur;
    let uf = &c.uf;
    let uz = &c.uz;
    let cp = c.cp;
    // Fig. 14.
    let marks = |lp: LinePlot, cs: f64, cr: f64| {
        lp.ref_line(RefLine::vertical(c.numbers.t_on + r / cp).label("P"))
            .ref_line(RefLine::vertical(c.numbers.t_on + r / cs).label("S"))
            .ref_line(RefLine::vertical(c.numbers.t_on + r / cr).label("R"))
            .ref_line(RefLine::vertical(c.numbers.t_end).label("reflections"))
    };
    let series = |name: &str, u: &[f64]| {
        Series::from_xy(name, times, &u.iter().map(|v| v * 1e3).collect::<Vec<_>>())
    };
    let fem_s = series("FEM, Eqs. 66-67", uf)?;
    let ya = Axis::linear("u_y (µm)");
    let xa = Axis::linear("Time (µs)").range(0.0, case.duration);
    let panel_a = marks(
        LinePlot::new(
            format!("(a) FEM (Eqs. 66-67) against classical LSM (I = 1e8·I⁰): L2 = {} (P window), {} (before reflections)", f(c.numbers.l2_classical_p, 3), f(c.numbers.l2_classical_all, 3)),
            xa.clone(),
            ya.clone(),
        )
        .series(fem_s.clone())
        .series(series("classical LSM", uc)?.line(LineStyle::Dashed))
        .legend(LegendPosition::LowerRight),
        c.csf,
        c.numbers.cr_frozen,
    );
    let panel_b = marks(
        LinePlot::new(
            format!("(c) FEM against relaxed LSM (Table 2 I): L2 = {} (P window), {} (before reflections)", f(c.numbers.l2_relaxed_p, 3), f(c.numbers.l2_relaxed_all, 3)),
            xa,
            ya,
        )
        .series(fem_s)
        .series(series("LSM, Table 2 I", ur)?.line(LineStyle::Dashed))
        .legend(LegendPosition::LowerRight),
        c.csr,
        c.numbers.cr_relaxed,
    );
    let panel_z = marks(
        LinePlot::new(
            format!(
                "(b) frozen-rotation FEM against classical LSM: L2 = {} (P window), {} (before reflections)",
                f(c.numbers.l2_frozen_p, 3),
                f(c.numbers.l2_frozen_all, 3)
            ),
            Axis::linear("Time (µs)").range(0.0, case.duration),
            Axis::linear("u_y (µm)"),
        )
        .series(series("FEM, frozen rotation", uz)?)
        .series(series("classical LSM", uc)?.line(LineStyle::Dashed))
        .legend(LegendPosition::LowerRight),
        c.csf,
        c.numbers.cr_frozen,
    );
    let zoom = |u: &[f64]| -> Vec<(f64, f64)> {
        times
            .iter()
            .zip(u)
            .filter(|(t, _)| **t >= c.numbers.t_on + r / cp - 0.4 && **t <= c.numbers.t_p_end)
            .map(|(t, v)| (*t, v * 1e3))
            .collect()
    };
    let panel_c = LinePlot::new(
        format!(
            "(d) the P window: onsets agree (FEM {} µs, classical LSM {} µs); the surface P amplitude follows c_S",
            f(c.numbers.onset_fem, 3),
            f(c.numbers.onset_classical, 3)
        ),
        Axis::linear("Time (µs)"),
        Axis::linear("u_y (µm)"),
    )
    .series(Series::new("FEM, Eqs. 66-67", zoom(uf)))
    .series(Series::new("classical LSM", zoom(uc)).line(LineStyle::Dashed))
    .series(Series::new("LSM, Table 2 I", zoom(ur)).line(LineStyle::Dotted))
    .series(Series::new("FEM, frozen rotation", zoom(uz)))
    .ref_line(RefLine::vertical(c.numbers.t_on + r / cp).label("P"))
    .legend(LegendPosition::LowerLeft);
    let fig14 = Figure::new(format!(
        "Fig. 14 Vertical displacement at the surface receiver {r} mm from the source: FEM against LSM (d = {} mm)",
        case.d
    ))
    .rows(4)
    .panel(panel_a)
    .panel(panel_z)
    .panel(panel_b)
    .panel(panel_c);
    let mut csv14 =
        String::from("time_us,uy_fem_mm,uy_lsm_classical_mm,uy_lsm_relaxed_mm,uy_fem_frozen_mm\n");
    for (k, t) in times.iter().enumerate() {
        let _ = writeln!(
            csv14,
            "{t:?},{:?},{:?},{:?},{:?}",
            uf[k], uc[k], ur[k], uz[k]
        );
    }
    Ok((
        NamedFigure {
            name: "fig14_fem_trace".into(),
            figure: fig14,
            width: 1200,
            height: 1700,
        },
        Table {
            name: "fig14_fem_trace".into(),
            csv: csv14,
        },
    ))
}

/// The FEM's convergence on standing plane waves: figure and table.
fn convergence_figure(c: &FemComputation) -> (NamedFigure, Table) {
    let conv_p = &c.numbers.conv_p;
    let conv_s = &c.numbers.conv_s;
    // Convergence figure and table.
    let pts = |rows: &[ConvergenceRow]| rows.iter().map(|r| (r.h, r.error)).collect::<Vec<_>>();
    // The slope-2 reference runs a factor 2 below the S errors, so that it overlays neither.
    let (h_lo, h_hi) = (
        conv_s.last().map_or(1.0, |r| r.h),
        conv_s.first().map_or(1.0, |r| r.h),
    );
    let e_lo = 0.5 * conv_s.last().map_or(1.0, |r| r.error);
    let slope2 = vec![(h_hi, e_lo * (h_hi / h_lo).powi(2)), (h_lo, e_lo)];
    let fig_conv = Figure::new("FEM convergence on refinement: standing plane waves in a periodic box (P1, lumped mass, leapfrog)")
        .panel(
            LinePlot::new(
                format!("max nodal error after 2¼ periods; observed rates P {}, S {}", f(c.rate_p, 3), f(c.rate_s, 3)),
                Axis::log10("Mesh spacing h (mm)"),
                Axis::log10("Error max|u − u_exact|/A"),
            )
            .series(Series::new("P wave", pts(conv_p)).marker(Marker::Circle))
            .series(Series::new("S wave", pts(conv_s)).marker(Marker::Square))
            .series(Series::new("slope 2 (reference)", slope2).line(LineStyle::Dotted))
            .legend(LegendPosition::LowerRight),
        );
    let mut csv_conv = String::from("wave,columns,h_mm,dt_us,steps,error,rate\n");
    for (w, rows) in [("P", &conv_p), ("S", &conv_s)] {
        for r in rows.iter() {
            let _ = writeln!(
                csv_conv,
                "{w},{},{:?},{:?},{},{:?},{}",
                r.columns,
                r.h,
                r.dt,
                r.steps,
                r.error,
                r.rate.map(|v| format!("{v:?}")).unwrap_or_default()
            );
        }
    }
    (
        NamedFigure {
            name: "fem_convergence".into(),
            figure: fig_conv,
            width: 1000,
            height: 750,
        },
        Table {
            name: "fem_convergence".into(),
            csv: csv_conv,
        },
    )
}

/// An observed order as the report prints it ("—" for the coarsest level).
fn order_text(o: Option<f64>) -> String {
    o.map_or_else(|| "—".to_string(), |v| f(v, 2))
}

/// The observed orders of the refinement study, level by level after the coarsest: against the
/// frozen-rotation FEM and against the Eqs. 66–67 FEM.
fn refinement_orders(refine: &[RefinementRow]) -> (Vec<String>, Vec<String>) {
    let orders = |g: fn(&RefinementRow) -> Option<f64>| {
        refine.iter().skip(1).map(|r| order_text(g(r))).collect()
    };
    (orders(|r| r.order_frozen), orders(|r| r.order_relaxed))
}

/// The refinement study: figure, its table and the finest level's traces.
fn refinement_figure(c: &FemComputation) -> Result<(NamedFigure, Table, Table), ReproduceError> {
    let r = RECEIVER_MM;
    let case = c.case;
    let finest = &c.finest;
    let refine = &c.numbers.refinement;
    let cp = c.cp;
    // The refinement study: figure and tables.
    let ref_pts =
        |g: fn(&RefinementRow) -> f64| refine.iter().map(|r| (r.d, g(r))).collect::<Vec<_>>();
    let (d_lo, d_hi) = (
        refine.last().map_or(1.0, |r| r.d),
        refine.first().map_or(1.0, |r| r.d),
    );
    // A slope-1 reference a factor 2 below the finest frozen difference.
    let e1 = 0.5 * refine.last().map_or(1.0, |r| r.frozen_all);
    let slope1 = vec![(d_hi, e1 * d_hi / d_lo), (d_lo, e1)];
    let (orders_frozen, orders_relaxed) = refinement_orders(refine);
    let panel_ref = LinePlot::new(
        format!(
            "(a) ‖LSM − FEM‖/‖FEM‖ at 10 mm, ζ = 0; orders before reflections: frozen FEM {}, Eqs. 66-67 FEM {}",
            orders_frozen.join(", "),
            orders_relaxed.join(", ")
        ),
        Axis::log10("Lattice spacing d (mm)"),
        Axis::log10("Normalised L2 difference"),
    )
    .series(Series::new("vs frozen-rotation FEM, before reflections", ref_pts(|r| r.frozen_all)).marker(Marker::Circle))
    .series(Series::new("vs frozen-rotation FEM, P window", ref_pts(|r| r.frozen_p)).marker(Marker::Square).line(LineStyle::Dashed))
    .series(Series::new("vs Eqs. 66-67 FEM, before reflections", ref_pts(|r| r.relaxed_all)).marker(Marker::Triangle))
    .series(Series::new("slope 1 (reference)", slope1).line(LineStyle::Dotted))
    .legend(LegendPosition::LowerRight);
    let fine_series = |name: &str, u: &[f64]| {
        Series::from_xy(
            name,
            &finest.times,
            &u.iter().map(|v| v * 1e3).collect::<Vec<_>>(),
        )
    };
    let panel_fine = LinePlot::new(
        format!(
            "(b) the 10 mm u_y trace at d = {} mm, ζ = 0: c_R = {} km/s (frozen continuum) against {} km/s (Eqs. 66-67)",
            finest.d,
            f(c.numbers.cr_frozen, 3),
            f(c.numbers.cr_relaxed, 3)
        ),
        Axis::linear("Time (µs)").range(0.0, case.refined(finest.d).duration),
        Axis::linear("u_y (µm)"),
    )
    .series(fine_series("classical LSM", &finest.lsm)?)
    .series(fine_series("FEM, frozen rotation", &finest.frozen)?.line(LineStyle::Dashed))
    .series(fine_series("FEM, Eqs. 66-67", &finest.relaxed)?.line(LineStyle::Dotted))
    .ref_line(RefLine::vertical(c.numbers.t_on + r / cp).label("P"))
    .ref_line(RefLine::vertical(c.numbers.t_on + r / c.numbers.cr_frozen).label("R frozen"))
    .ref_line(RefLine::vertical(c.numbers.t_on + r / c.numbers.cr_relaxed).label("R relaxed"))
    .ref_line(RefLine::vertical(c.numbers.t_end).label("reflections"))
    .legend(LegendPosition::LowerLeft);
    let fig_ref = Figure::new(
        "Figs. 13-14 cross-check on refinement: the classical LSM converges to the FEM of its own (frozen-rotation) continuum",
    )
    .rows(2)
    .panel(panel_ref)
    .panel(panel_fine);
    let mut csv_ref = String::from(
        "d_mm,kd_s,l2_frozen_p_window,l2_frozen_before_reflection,l2_relaxed_p_window,l2_relaxed_before_reflection,\
         delay_relaxed_fem_us,order_frozen,order_relaxed\n",
    );
    for r in refine.iter() {
        let o = |v: Option<f64>| v.map(|x| format!("{x:?}")).unwrap_or_default();
        let _ = writeln!(
            csv_ref,
            "{:?},{:?},{:?},{:?},{:?},{:?},{:?},{},{}",
            r.d,
            r.kd_s,
            r.frozen_p,
            r.frozen_all,
            r.relaxed_p,
            r.relaxed_all,
            r.delay_relaxed,
            o(r.order_frozen),
            o(r.order_relaxed)
        );
    }
    let mut csv_fine =
        String::from("time_us,uy_lsm_classical_mm,uy_fem_frozen_mm,uy_fem_relaxed_mm\n");
    for (k, t) in finest.times.iter().enumerate() {
        let _ = writeln!(
            csv_fine,
            "{t:?},{:?},{:?},{:?}",
            finest.lsm[k], finest.frozen[k], finest.relaxed[k]
        );
    }
    Ok((
        NamedFigure {
            name: "fem_refinement".into(),
            figure: fig_ref,
            width: 1200,
            height: 1000,
        },
        Table {
            name: "fem_refinement".into(),
            csv: csv_ref,
        },
        Table {
            name: "fem_refinement_traces".into(),
            csv: csv_fine,
        },
    ))
}

/// The REPORT.md section of Figs. 13–14.
fn markdown(c: &FemComputation) -> String {
    let r = RECEIVER_MM;
    let lat = &c.classical.lattice;
    let case = c.case;
    let relaxed = &c.relaxed;
    let p = c.p;
    let finest = &c.finest;
    let refine = &c.numbers.refinement;
    let conv_p = &c.numbers.conv_p;
    let conv_s = &c.numbers.conv_s;
    let cols = &c.cols;
    let cp = c.cp;
    let d0 = c.d0;
    let (orders_frozen, orders_relaxed) = refinement_orders(refine);
    // Markdown.
    let mut md = String::new();
    let _ = writeln!(
        md,
        "## Figs. 13 and 14 The classical LSM against an FEM on the same nodes\n"
    );
    let _ = writeln!(
        md,
        "![Fig. 13](fig13_fem_snapshot.png)\n\n![Fig. 14](fig14_fem_trace.png)\n"
    );
    let _ = writeln!(
        md,
        "Setup: the Sec. 4 model of Fig. 9 (d = {} mm, {} nodes, ζ = 0.06 in both codes, Δt = 10 ns, clean-onset Ricker). \
         The FEM is the explicit linear-triangle solver on exactly the lattice's nodes and triangles, with lumped mass, \
         λ = √3(Kn − Ks)/4 and µ = √3(Kn + Ks)/4 (Eqs. 66–67), the same Cundall damping, sponge and source. \
         The paper used Nastran on the same nodes.\n",
        case.d,
        lat.node_count()
    );
    let _ = writeln!(
        md,
        "Speeds (km/s): c_P = {} everywhere; c_S = {} in the FEM with Eqs. 66–67 (√(µ/ρ)) and the relaxed LSM, against \
         {} in the classical (I → ∞, rotation frozen) LSM, a factor {}. The FEM of *that* continuum needs one more \
         term: with θ held at 0 the shear springs also resist the rigid rotation w = ∂u_y/∂x − ∂u_x/∂y, which \
         Cauchy–Born turns into the energy ½η w² with η = √3 Ks/2 = {} kN/mm (next to λ = {} and µ = {} kN/mm); its \
         long waves are the frozen lattice's to 1e-8 (unit test). This *frozen-rotation FEM* is run on the same nodes \
         as a second FEM. Surface waves: Rayleigh {} km/s for Eqs. 66–67; the frozen continuum's surface wave travels \
         at {} km/s = {}·c_S,frozen — not the {} km/s of Rayleigh's formula with (c_P, c_S,frozen), because its energy \
         differs from plane elasticity with those speeds by the null Lagrangian 2η det ∇u, which changes the \
         free-surface traction (theory::rayleigh_speed_frozen_rotation).\n",
        f(cp, 3),
        f(c.csr, 3),
        f(c.csf, 3),
        f(c.csf / c.csr, 3),
        f(c.frozen_material.eta, 1),
        f(c.frozen_material.lambda, 1),
        f(c.frozen_material.mu, 1),
        f(c.numbers.cr_relaxed, 3),
        f(c.numbers.cr_frozen, 3),
        f(c.numbers.cr_frozen / c.csf, 3),
        f(c.numbers.cr_frozen_navier, 3)
    );
    let _ = writeln!(
        md,
        "Windows at the {r} mm receiver: onset c.numbers.t_on = t_c − 1/f = {} µs; P window [0, c.numbers.t_on + r/c_S,frozen] = [0, {}] µs \
         (before the fastest S can arrive); before reflections [0, c.numbers.t_on + (2(R − W) − r)/c_P] = [0, {}] µs, the earliest \
         P that has reached the sponge (R − W = {} mm). Normalised L2 ‖u_LSM − u_FEM‖/‖u_FEM‖ of u_y at the paper's \
         d = {} mm and ζ = 0.06:\n",
        f(c.numbers.t_on, 2),
        f(c.numbers.t_p_end, 3),
        f(c.numbers.t_end, 3),
        case.radius - case.sponge,
        case.d
    );
    let _ = writeln!(
        md,
        "| LSM | FEM | P window | before reflections |\n|---|---|---|---|"
    );
    for (lsm, fem, a, b) in [
        (
            "classical, I = 1e8·I⁰ (frozen)",
            "Eqs. 66–67",
            c.numbers.l2_classical_p,
            c.numbers.l2_classical_all,
        ),
        (
            "classical, I = 1e8·I⁰ (frozen)",
            "frozen rotation",
            c.numbers.l2_frozen_p,
            c.numbers.l2_frozen_all,
        ),
        (
            "Table 2 I (relaxed)",
            "Eqs. 66–67",
            c.numbers.l2_relaxed_p,
            c.numbers.l2_relaxed_all,
        ),
    ] {
        let _ = writeln!(md, "| {lsm} | {fem} | {} | {} |", f(a, 4), f(b, 4));
    }
    md.push('\n');
    let _ = writeln!(
        md,
        "What agrees and what must not:\n\n\
         - **P arrival agrees.** The P onset (|u_y| first reaching 1 % of the FEM's P peak) is at {} µs in the FEM and \
         {} µs in the classical LSM (difference {} µs; tolerance {} µs = one sample + r·|1/c_P,LSM − 1/c_P,FEM| from \
         the Bloch P speeds along the surface at the centre frequency, {} and {} km/s).\n\
         - **The surface P amplitude against the Eqs. 66–67 FEM does not**, even in the P window (L2 = {}): the vertical \
         motion of a P wave grazing a free surface is set by the free-surface conversion, which depends on c_P/c_S — {} \
         (frozen, 2-D Poisson's ratio {}) against {} (relaxed, ν = {}). Against the frozen-rotation FEM the P window \
         gives L2 = {}.\n\
         - **With the FEM's own long-wave speeds the P window agrees**: the relaxed (Table 2 I) LSM gives L2 = {} \
         against a physics tolerance {} = k r|Δc/c| ({} rad, the Bloch P speed mismatch over {r} mm) + kd_P ({}, the \
         O(kd) difference of the two free-surface boundary layers: the LSM's surface node has mass m and full bonds, \
         the FEM's m/2 and half-stiff edges).\n\
         - **S and the surface wave must differ from the Eqs. 66–67 FEM.** The classical LSM's are early: at the finest \
         level of the refinement below (d = {} mm) the cross-correlation delay of that FEM's S/surface part ([{}, {}] µs) \
         behind the classical LSM's is {} µs against the continuum r(1/c_R,relaxed − 1/c_R,frozen) = {} µs, hence the \
         O(1) L2 = {} before reflections. (At d = {} mm the classical LSM's surface pulse is too dispersed for the \
         cross-correlation: its best lag there is one Ricker period off. An earlier version of this report compared \
         that side lobe, 0.50 µs, with Rayleigh's formula for (c_P, c_S,frozen), 0.50 µs; both were wrong.)\n\
         - **The relaxed LSM's surface wave is slower than the Eqs. 66–67 FEM's** (L2 = {} before reflections): the \
         lattice's own surface wave is dispersive, 10–18 % slower than bulk S over 0.5–4 MHz (docs/physics.md) against the \
         continuum's c_R/c_S = {}, and the Table 2 rotation softens S further (Ω_r = {} rad/µs at this d). The FEM's \
         surface layer disperses differently. This is a property of the discretisations at kd_S = {}, not an error of \
         either.\n",
        f(c.numbers.onset_fem, 4),
        f(c.numbers.onset_classical, 4),
        f(c.numbers.onset_classical - c.numbers.onset_fem, 4),
        f(c.numbers.tol_onset, 4),
        f(c.cp_lsm_f, 4),
        f(c.cp_fem_f, 4),
        f(c.numbers.l2_classical_p, 3),
        f(cp / c.csf, 3),
        f(poisson_2d(cp / c.csf), 3),
        f(cp / c.csr, 3),
        f(poisson_2d(cp / c.csr), 3),
        f(c.numbers.l2_frozen_p, 3),
        f(c.numbers.l2_relaxed_p, 3),
        f(c.numbers.tol_p, 3),
        f(c.dphase, 3),
        f(c.kd_p, 3),
        finest.d,
        f(c.numbers.t_p_end, 2),
        f(c.numbers.t_end, 2),
        f(c.numbers.delay_r, 3),
        f(c.numbers.delay_r_theory, 3),
        f(c.numbers.l2_classical_all, 3),
        case.d,
        f(c.numbers.l2_relaxed_all, 3),
        f(c.numbers.cr_relaxed / c.csr, 3),
        f(relaxed.params.omega_r(), 1),
        f(c.omega / c.csr * p.d, 3)
    );
    let _ = writeln!(
        md,
        "### The cross-check on refinement (acceptance: classical LSM against the FEM on the same nodes)\n\n\
         ![FEM refinement](fem_refinement.png)\n\n\
         The same model at d = {} mm (Δt ∝ d, 10 mm receiver, same windows), **undamped in both codes** (Cundall's \
         damping is a nonlinear, per-node device, so it is left out of a convergence study; the paper's Nastran run had \
         none either). At every level the classical LSM is compared with both FEMs on its nodes. The criterion stated in \
         advance: the classical LSM solves the frozen-rotation continuum, so its difference from that FEM is \
         discretisation error — O(d) from the two free-surface layers — and must fall at an observed order of at least \
         {MIN_REFINEMENT_ORDER} per refinement; against the Eqs. 66–67 FEM it must not fall (a different continuum).\n",
        refine
            .iter()
            .map(|r| r.d.to_string())
            .collect::<Vec<_>>()
            .join(", ")
    );
    let _ = writeln!(
        md,
        "| d (mm) | k_S d | vs frozen FEM: P window | before reflections | order | vs Eqs. 66–67 FEM: P window | before reflections | order | delay of the Eqs. 66–67 FEM (µs) |\n\
         |---|---|---|---|---|---|---|---|---|"
    );
    for rr in refine.iter() {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            rr.d,
            f(rr.kd_s, 3),
            f(rr.frozen_p, 4),
            f(rr.frozen_all, 4),
            order_text(rr.order_frozen),
            f(rr.relaxed_p, 4),
            f(rr.relaxed_all, 4),
            order_text(rr.order_relaxed),
            f(rr.delay_relaxed, 3)
        );
    }
    let _ = writeln!(
        md,
        "\nSo the classical LSM and the FEM of its own continuum converge to each other (before reflections {} at \
         d = {} mm, orders {}), while the Eqs. 66–67 FEM stays about its own norm away at every d (orders {}). The \
         paper's Fig. 14 comparison, a classical LSM against an FEM with Eqs. 66–67, cannot agree beyond the P arrival \
         in this model: the \"classical\" lattice with I → ∞ is not the continuum of Eqs. 66–67.\n",
        f(refine.last().map_or(f64::NAN, |r| r.frozen_all), 3),
        finest.d,
        orders_frozen.join(", "),
        orders_relaxed.join(", ")
    );
    let _ = writeln!(
        md,
        "### FEM convergence\n\n![FEM convergence](fem_convergence.png)\n"
    );
    let _ = writeln!(
        md,
        "A standing plane wave (one wavelength across a periodic box of side {} mm, 49° from the bonds) against the exact \
         continuum solution after 2¼ periods, Δt ∝ h. Expected order 2 (P1 with lumped mass, leapfrog).\n",
        d0 * cols[0] as f64
    );
    let _ = writeln!(
        md,
        "| wave | columns | h (mm) | error | rate |\n|---|---|---|---|---|"
    );
    for (w, rows) in [("P", &conv_p), ("S", &conv_s)] {
        for r in rows.iter() {
            let _ = writeln!(
                md,
                "| {w} | {} | {} | {:.3e} | {} |",
                r.columns,
                r.h,
                r.error,
                r.rate.map(|v| f(v, 3)).unwrap_or_else(|| "—".into())
            );
        }
    }
    md.push('\n');
    md
}

/// The report rows of Figs. 13–14.
fn report_rows(c: &FemComputation) -> Vec<ReportRow> {
    let case = c.case;
    let p = c.p;
    let finest = &c.finest;
    let refine = &c.numbers.refinement;
    let cp = c.cp;
    let (orders_frozen, orders_relaxed) = refinement_orders(refine);
    let row =
        |id: &str, quantity: &str, paper: &str, ours: f64, unit: &str, cause: String| ReportRow {
            id: id.into(),
            quantity: quantity.into(),
            paper: paper.into(),
            paper_value: None,
            ours,
            unit: unit.into(),
            tolerance: 1e-9,
            cause,
        };
    let rows = vec![
        row(
            "fem_trace_l2_p_window",
            "Normalised L2 difference, classical LSM vs FEM, 10 mm u_y trace, P window",
            "\"generally consistent ... minor departures in amplitude\" (Fig. 14, no number)",
            c.numbers.l2_classical_p,
            "",
            format!(
                "P window [0, {}] µs. The P arrival agrees (onsets {} and {} µs), but the surface P amplitude depends \
                 on c_P/c_S ({} frozen against {} relaxed in the FEM), so the classical LSM's P is about twice the FEM's.",
                f(c.numbers.t_p_end, 3),
                f(c.numbers.onset_classical, 4),
                f(c.numbers.onset_fem, 4),
                f(cp / c.csf, 3),
                f(cp / c.csr, 3)
            ),
        ),
        row(
            "fem_trace_l2_p_window_relaxed",
            "Normalised L2 difference, relaxed LSM (Table 2 I) vs FEM, 10 mm u_y trace, P window",
            "— (not in the paper)",
            c.numbers.l2_relaxed_p,
            "",
            format!(
                "Within the physics tolerance {} = Bloch P phase mismatch {} rad + surface boundary layer kd_P = {}.",
                f(c.numbers.tol_p, 3),
                f(c.dphase, 3),
                f(c.kd_p, 3)
            ),
        ),
        row(
            "fem_p_onset_difference",
            "P onset at 10 mm, classical LSM minus FEM",
            "— (Fig. 14: the P arrivals coincide)",
            c.numbers.onset_classical - c.numbers.onset_fem,
            "µs",
            format!(
                "Tolerance {} µs (one sample + the Bloch P travel-time mismatch): both have c_P = √((λ+2µ)/ρ).",
                f(c.numbers.tol_onset, 4)
            ),
        ),
        row(
            "fem_rayleigh_delay",
            "Delay of the Eqs. 66-67 FEM's S/surface part behind the classical LSM's at 10 mm (cross-correlation, finest refinement level, ζ = 0)",
            "— (Fig. 14 shows no such offset)",
            c.numbers.delay_r,
            "µs",
            format!(
                "Continuum prediction r(1/c_R,relaxed − 1/c_R,frozen) = {} µs (c_R = {} against {} km/s, the frozen \
                 continuum's own surface wave): the FEM with Eqs. 66–67 is the relaxed medium, the I → ∞ lattice the \
                 frozen one. Measured at d = {} mm; at the paper's d the lattice's surface pulse is too dispersed.",
                f(c.numbers.delay_r_theory, 3),
                f(c.numbers.cr_relaxed, 3),
                f(c.numbers.cr_frozen, 3),
                finest.d
            ),
        ),
        row(
            "fem_frozen_surface_wave_speed",
            "Surface-wave speed of the frozen-rotation continuum (the I → ∞ lattice's long-wave limit)",
            "— (not in the paper)",
            c.numbers.cr_frozen,
            "km/s",
            format!(
                "{}·c_S,frozen. Rayleigh's formula with (c_P, c_S,frozen) would give {} km/s: the frozen continuum's \
                 free-surface traction differs (null Lagrangian 2η det ∇u).",
                f(c.numbers.cr_frozen / c.csf, 4),
                f(c.numbers.cr_frozen_navier, 3)
            ),
        ),
        row(
            "fem_trace_l2_before_reflection",
            "Normalised L2 difference, classical LSM vs FEM (Eqs. 66-67), 10 mm u_y trace, before edge reflections",
            "\"generally consistent\" (Fig. 14, no number)",
            c.numbers.l2_classical_all,
            "",
            format!(
                "Window [0, {}] µs. The FEM (Eqs. 66–67) has the relaxed c_S = {} km/s, the I → ∞ LSM the frozen {} km/s \
                 (×{}): the S and surface pulses are offset, so the difference is O(1) by physics, not by error; it does \
                 not fall on refinement (orders {}).",
                f(c.numbers.t_end, 3),
                f(c.csr, 3),
                f(c.csf, 3),
                f(c.csf / c.csr, 3),
                orders_relaxed.join(", ")
            ),
        ),
        row(
            "fem_frozen_trace_l2_before_reflection",
            "Normalised L2 difference, classical LSM vs frozen-rotation FEM, 10 mm u_y trace, before edge reflections (paper's d, ζ = 0.06)",
            "— (not in the paper)",
            c.numbers.l2_frozen_all,
            "",
            format!(
                "The same continuum, discretised twice at kd_S = {}; P window {}. It falls on refinement (next rows).",
                f(c.omega / c.csf * p.d, 3),
                f(c.numbers.l2_frozen_p, 3)
            ),
        ),
        row(
            "fem_refined_l2_before_reflection",
            "Normalised L2 difference, classical LSM vs frozen-rotation FEM, before edge reflections, finest refinement level (ζ = 0)",
            "— (not in the paper)",
            refine.last().map_or(f64::NAN, |r| r.frozen_all),
            "",
            format!(
                "d = {} mm (levels {}: {}); the P window gives {}.",
                finest.d,
                refine.iter().map(|r| r.d.to_string()).collect::<Vec<_>>().join(", "),
                refine.iter().map(|r| f(r.frozen_all, 3)).collect::<Vec<_>>().join(", "),
                f(refine.last().map_or(f64::NAN, |r| r.frozen_p), 3)
            ),
        ),
        row(
            "fem_refined_order_frozen",
            "Observed order of the classical-LSM/frozen-FEM difference on refinement (finest pair, before reflections)",
            "— (expected 1: O(d) free-surface layers)",
            refine.last().and_then(|r| r.order_frozen).unwrap_or(f64::NAN),
            "",
            format!(
                "Criterion: at least {MIN_REFINEMENT_ORDER} at every refinement (orders {}).",
                orders_frozen.join(", ")
            ),
        ),
        row(
            "fem_refined_order_relaxed",
            "Observed order of the classical-LSM/Eqs. 66-67 FEM difference on refinement (finest pair, before reflections)",
            "— (expected 0: different continua)",
            refine.last().and_then(|r| r.order_relaxed).unwrap_or(f64::NAN),
            "",
            format!(
                "Stays at {} of the FEM's norm: the I → ∞ lattice is not the Eqs. 66–67 continuum.",
                f(refine.last().map_or(f64::NAN, |r| r.relaxed_all), 2)
            ),
        ),
        row(
            "fem_trace_l2_relaxed_before_reflection",
            "Normalised L2 difference, relaxed LSM (Table 2 I) vs FEM, 10 mm u_y trace, before edge reflections",
            "— (not in the paper)",
            c.numbers.l2_relaxed_all,
            "",
            format!(
                "Same long-wave speeds as the FEM; the remainder is the two discretisations' dispersion and surface \
                 layers at kd_P = {} (d = {} mm).",
                f(c.kd_p, 3),
                case.d
            ),
        ),
        row(
            "fem_convergence_rate_p",
            "FEM observed convergence rate, standing P wave (finest pair)",
            "— (expected 2 for P1 + lumped mass + leapfrog)",
            c.rate_p,
            "",
            "Second order as expected; the rate is from the two finest meshes.".into(),
        ),
        row(
            "fem_convergence_rate_s",
            "FEM observed convergence rate, standing S wave (finest pair)",
            "— (expected 2 for P1 + lumped mass + leapfrog)",
            c.rate_s,
            "",
            "Second order as expected; the rate is from the two finest meshes.".into(),
        ),
    ];
    rows
}

/// Figs. 13–14: the classical LSM (and the relaxed one) against the P1 FEM on the same nodes,
/// and the FEM's convergence on refinement.
pub fn fem_comparison(scale: Scale) -> Result<StudyOutput, ReproduceError> {
    fem_numbers(scale).map(|(o, _)| o)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::Panel;

    fn check_figures(out: &StudyOutput) {
        for nf in &out.figures {
            assert!(!nf.figure.panels.is_empty(), "{}", nf.name);
            for p in &nf.figure.panels {
                match p {
                    Panel::Field(fi) => {
                        assert!(fi.value.len() > 1000, "{}: {}", nf.name, fi.title);
                        assert!(fi.value.iter().all(|v| v.is_finite()));
                        assert!(
                            fi.value.iter().any(|v| v.abs() > 1e-9),
                            "{}: empty field",
                            nf.name
                        );
                    }
                    Panel::Line(lp) => {
                        for s in &lp.series {
                            assert!(s.points.len() >= 2, "{}: {}", nf.name, s.name);
                        }
                    }
                }
            }
            let png = crate::plot::render_png(&nf.figure, nf.width, nf.height).unwrap();
            assert!(
                png.len() > 10_000 && png.len() < 300_000,
                "{}: {} bytes",
                nf.name,
                png.len()
            );
        }
        // A header and at least two data rows (the quick refinement table has exactly two).
        for t in &out.tables {
            assert!(t.csv.lines().count() >= 3, "{}", t.name);
        }
        for r in &out.rows {
            assert!(r.ours.is_finite(), "{}", r.id);
        }
    }

    /// The quick Sec. 4 cross-check: what must agree agrees, what must differ differs.
    #[test]
    fn quick_fem_cross_check_agrees_on_p_and_differs_on_s_as_the_physics_says() {
        let (out, n) = fem_numbers(Scale::Quick).unwrap();
        eprintln!("{n:#?}");
        // Same long-wave speeds (relaxed LSM against FEM): the P window agrees within the
        // physics tolerance.
        assert!(n.l2_relaxed_p < n.tol_p, "{} ≥ {}", n.l2_relaxed_p, n.tol_p);
        // The classical LSM's P arrives with the FEM's.
        let d_on = n.onset_classical - n.onset_fem;
        assert!(
            d_on.abs() < n.tol_onset,
            "onset difference {d_on} ≥ {}",
            n.tol_onset
        );
        // Its S/surface part is early by the frozen/relaxed surface-wave speed difference,
        // within a quarter period of the 2 MHz centre frequency (measured at the finest level;
        // the prediction is one Ricker period, so a side lobe would be caught).
        assert!(
            (n.delay_r - n.delay_r_theory).abs() < 0.125,
            "delay {} against {}",
            n.delay_r,
            n.delay_r_theory
        );
        assert!(n.delay_r_theory > 0.9, "{}", n.delay_r_theory);
        assert!(n.cr_frozen > 1.1 * n.cr_frozen_navier && n.cr_frozen > n.cr_relaxed);
        // ... so its whole-window difference is of order one.
        assert!(n.l2_classical_all > 0.5);
        // The FEM of the classical LSM's own continuum matches its P window far better.
        assert!(
            n.l2_frozen_p < 0.5 * n.l2_classical_p,
            "{} vs {}",
            n.l2_frozen_p,
            n.l2_classical_p
        );
        // Refinement: the difference from the frozen-rotation FEM is discretisation error and
        // falls at the stated order; the difference from the Eqs. 66-67 FEM does not fall.
        assert!(n.refinement.len() >= 2);
        for r in &n.refinement[1..] {
            let (of, or) = (r.order_frozen.unwrap(), r.order_relaxed.unwrap());
            assert!(of >= MIN_REFINEMENT_ORDER, "d = {}: order {of}", r.d);
            assert!(or < 0.3, "d = {}: Eqs. 66-67 order {or}", r.d);
            assert!(r.frozen_all < r.relaxed_all && r.frozen_p < r.relaxed_p);
        }
        assert!(n.t_on < n.t_p_end && n.t_p_end < n.t_end);
        // The FEM converges at second order.
        for rows in [&n.conv_p, &n.conv_s] {
            let rate = rows.last().and_then(|r| r.rate).unwrap();
            assert!((rate - 2.0).abs() < 0.05, "rate {rate}");
        }
        check_figures(&out);
        assert!(out.markdown.contains("![Fig. 13](fig13_fem_snapshot.png)"));
        assert!(out
            .rows
            .iter()
            .any(|r| r.id == "fem_trace_l2_before_reflection"));
    }

    #[test]
    fn quick_snapshots_show_both_limits() {
        let out = snapshots(Scale::Quick).unwrap();
        check_figures(&out);
        let fig = &out.figures[0].figure;
        assert_eq!(fig.panels.len(), 2);
        let (Panel::Field(a), Panel::Field(b)) = (&fig.panels[0], &fig.panels[1]) else {
            panic!("field panels expected")
        };
        assert_eq!(a.limit, b.limit);
        // The two models differ only in I: the fields must differ (the S fronts move apart).
        let diff: f64 = a
            .value
            .iter()
            .zip(&b.value)
            .map(|(x, y)| (x - y).abs())
            .sum();
        let norm: f64 = a.value.iter().map(|x| x.abs()).sum();
        assert!(diff > 0.1 * norm, "{diff} vs {norm}");
        // Rows: the frozen and relaxed long-wave ratios for ξ = 0.2.
        let get = |id: &str| out.rows.iter().find(|r| r.id == id).unwrap().ours;
        assert!((get("fig09_ratio_classical") - (3.2f64 / 1.6).sqrt()).abs() < 1e-9);
        assert!((get("fig09_ratio_micropolar") - (3.2f64 / 1.2).sqrt()).abs() < 1e-9);
    }

    /// Renders the quick figures to /tmp for looking at (`cargo test -- --ignored`).
    #[test]
    #[ignore]
    fn render_quick_to_tmp() {
        for out in [
            snapshots(Scale::Quick).unwrap(),
            fem_comparison(Scale::Quick).unwrap(),
        ] {
            for nf in &out.figures {
                let png = crate::plot::render_png(&nf.figure, nf.width, nf.height).unwrap();
                std::fs::write(format!("/tmp/{}.png", nf.name), &png).unwrap();
            }
            eprintln!("{}", out.markdown);
        }
    }

    /// Full-scale numbers and figures to /tmp.
    #[test]
    #[ignore]
    fn render_full_to_tmp() {
        let t = std::time::Instant::now();
        let s = snapshots(Scale::Full).unwrap();
        eprintln!("snapshots full {:?}", t.elapsed());
        let t = std::time::Instant::now();
        let o = fem_comparison(Scale::Full).unwrap();
        eprintln!("fem full {:?}", t.elapsed());
        for out in [s, o] {
            for nf in &out.figures {
                let png = crate::plot::render_png(&nf.figure, nf.width, nf.height).unwrap();
                eprintln!("{}: {} bytes", nf.name, png.len());
                std::fs::write(format!("/tmp/full_{}.png", nf.name), &png).unwrap();
            }
            eprintln!("{}", out.markdown);
            for r in &out.rows {
                eprintln!("{} = {:?}", r.id, r.ours);
            }
        }
    }
}
