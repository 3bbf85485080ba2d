//! Paper Sec. 5, Fig. 15: ω against the normalised wave number k·d for P and S — the
//! simulated points of the dispersion study ([`crate::analysis::dispersion`]), the exact
//! lattice (Bloch) branches, the classical (non-dispersive) line, the free Eq. 32 fit and the
//! modified-couple-stress curve with the paper's l = 71.32 µm.
//!
//! # The model
//! Table 2 exactly at full scale (d = 0.08 mm, m = 49.72 mg, I = 0.04 mg·mm², Kn = 77.89 GPa·m,
//! ξ = 0.2), undamped (ζ = 0: the Cundall term is non-linear and not part of a dispersion
//! relation; the paper does not say which ζ Sec. 5 used), on a half-disc of R = 30 mm with a
//! 5 mm sponge, the source at the surface centre and buried receivers every 2 mm from 4 to
//! 24 mm along a bond (−60°). Ricker sources at 1–4 MHz and at ω = 20.65 rad/µs, the paper's
//! frequency. Quick scale: d = 0.2 mm at the same cell density and I/I⁰, 1–2 MHz, so k·d spans
//! about the same range (0.3–1.2 against 0.24–0.95).
//!
//! k is normalised by d (k·d), not by l: the free fit gives l² < 0, so there is no real l.

use std::fmt::Write as _;

use super::fem_check::TABLE2_INERTIA_RATIO;
use super::report::fmt_sig;
use super::{NamedFigure, ReportRow, ReproduceError, Scale, StudyOutput, Table};
use crate::analysis::dispersion::{
    Branches, DispersionOptions, DispersionStudy, Eq32Outcome, Wave, WaveMeasurement,
};
use crate::bloch::LatticeParams;
use crate::config::{self, Override, RawConfig, Setup, Value};
use crate::error::ConfigError;
use crate::plot::{Axis, Figure, LegendPosition, LinePlot, LineStyle, Marker, Series, PALETTE};
use crate::signal::{fit_eq32, DispersionPoint, Eq32Fit, Eq32FitOptions};
use crate::study::dispersion;
use crate::theory::CoupleStress;

const STUDY: &str = "Fig. 15 dispersion";
/// The paper's characteristic length (mm) and the ω (rad/µs) of its λ_S = 218.19 µm.
const PAPER_L_MM: f64 = 0.07132;
const PAPER_OMEGA: f64 = 20.65;
const PAPER_LAMBDA_S_UM: f64 = 218.19;
const TWO_PI: f64 = 2.0 * std::f64::consts::PI;

fn err(e: impl std::fmt::Display) -> ReproduceError {
    ReproduceError::Study {
        study: STUDY.to_string(),
        message: e.to_string(),
    }
}

/// What the Sec. 5 model is at both scales; [`plan`] adds the lattice and the receivers (so
/// does [`super::calib_band`] for the calibrated lattices).
pub(super) const MODEL_BASE: &str = r#"version = 1
[lattice]
domain = "half-disc"
radius = 30.0
normal_stiffness = 77890.0
stiffness_ratio = 0.2
[boundary]
edge = "absorbing"
sponge_width = 5.0
sponge_strength = 10.0
[damping]
zeta = 0.0
[time]
duration = 1.0
safety = 0.5
sample_interval = 0.02
[output]
energy_samples = 0
"#;

/// The configuration (the base with typed overrides) and the frequencies (MHz) at a scale.
fn plan(scale: Scale, name: &str) -> Result<(RawConfig, Vec<f64>), ConfigError> {
    let mut ov = match scale {
        Scale::Full => vec![
            Override::new("lattice.spacing", 0.08)?,
            Override::new("lattice.mass", 49.72)?,
            Override::new("lattice.inertia", 0.04)?,
        ],
        Scale::Quick => vec![
            Override::new("lattice.spacing", 0.2)?,
            Override::new("lattice.density", 8970.0)?,
            Override::new("lattice.inertia_ratio", TABLE2_INERTIA_RATIO)?,
        ],
    };
    let freqs = match scale {
        Scale::Full => vec![1.0, 1.5, 2.0, 2.5, 3.0, PAPER_OMEGA / TWO_PI, 3.5, 4.0],
        Scale::Quick => vec![1.0, 1.25, 1.5, 1.75, 2.0],
    };
    let (c, s) = ((-60f64).to_radians().cos(), (-60f64).to_radians().sin());
    let points = (2..=12)
        .map(|k| {
            let r = 2.0 * k as f64;
            toml::Value::Array(vec![toml::Value::Float(r * c), toml::Value::Float(r * s)])
        })
        .collect();
    ov.push(Override::new(
        "receivers.points",
        Value::Toml(toml::Value::Array(points)),
    )?);
    Ok((config::parse_raw(MODEL_BASE, name, &ov)?, freqs))
}

/// Run the Sec. 5 study at a scale; also returns the model's lattice parameters.
pub fn run(scale: Scale) -> Result<(DispersionStudy, LatticeParams), ReproduceError> {
    let name = "Fig. 15 dispersion model";
    let (raw, freqs) = plan(scale, name).map_err(err)?;
    let params = Setup::from_raw(&raw, name).map_err(err)?.params;
    let options = DispersionOptions {
        freqs_mhz: freqs,
        ..DispersionOptions::default()
    };
    let st = dispersion(&raw, name, &options, &|_| {}).map_err(err)?;
    Ok((st, params))
}

/// Largest |c/c_Bloch − 1| over the measured P and S points; `None` if any point is missing.
pub fn max_dev_bloch(study: &DispersionStudy) -> Option<f64> {
    max_dev(study, |w| w.rel_diff_bloch)
}

/// Largest |c/c_leapfrog − 1| over the measured P and S points (the simulated lattice is the
/// leapfrog-stepped one); `None` if any point is missing.
pub fn max_dev_leapfrog(study: &DispersionStudy) -> Option<f64> {
    max_dev(study, |w| w.rel_diff_leapfrog)
}

fn max_dev(study: &DispersionStudy, dev: fn(&WaveMeasurement) -> Option<f64>) -> Option<f64> {
    let mut m = 0.0f64;
    for fr in &study.frequencies {
        for w in [&fr.p, &fr.s] {
            m = m.max(dev(w)?.abs());
        }
    }
    Some(m)
}

/// The time-step correction of `wave`: the largest c_leapfrog/c_Bloch − 1 (signed, by
/// magnitude) over the study's frequencies, and the frequency (MHz) where it is.
pub fn dt_correction(study: &DispersionStudy, wave: Wave) -> Option<(f64, f64)> {
    let mut best: Option<(f64, f64)> = None;
    for fr in &study.frequencies {
        let m = if wave == Wave::P { &fr.p } else { &fr.s };
        let c = m.c_leapfrog_km_s? / m.c_bloch_km_s - 1.0;
        if best.is_none_or(|(b, _)| c.abs() > b.abs()) {
            best = Some((c, fr.f_mhz));
        }
    }
    best
}

/// The Eq. 32 fit (equal weights) of the Bloch S points at the measured frequencies: exact
/// (`leapfrog` false) or on the leapfrog-stepped lattice; l² in mm².
fn eq32_of_bloch(study: &DispersionStudy, leapfrog: bool) -> Option<f64> {
    let points: Vec<DispersionPoint> = study
        .frequencies
        .iter()
        .filter(|fr| fr.s.k_per_mm.is_some())
        .filter_map(|fr| {
            let k = if leapfrog {
                fr.s.k_leapfrog_per_mm?
            } else {
                fr.s.k_bloch_per_mm
            };
            Some(DispersionPoint::new(k, fr.omega_rad_us))
        })
        .collect();
    fit_eq32(&points, &Eq32FitOptions::default())
        .ok()
        .map(|ft| ft.l_sq_mm2)
}

/// A row with no paper value (a number of this implementation only), no cause text.
fn info_row(id: &str, quantity: String, ours: f64, unit: &str) -> ReportRow {
    ReportRow {
        id: id.into(),
        quantity,
        paper: "— (not in the paper)".into(),
        paper_value: None,
        ours,
        unit: unit.into(),
        tolerance: 1e-9,
        cause: String::new(),
    }
}

fn f(v: f64, n: usize) -> String {
    format!("{v:.n$}")
}

/// ω of the Eq. 32 curve ω² = k²c₀²(1 + l²k²), NaN where the bracket is not positive.
fn eq32_omega(fit: &Eq32Fit, k: f64) -> f64 {
    let w2 = k * k * (fit.c0_sq + fit.b * k * k);
    if w2 > 0.0 {
        w2.sqrt()
    } else {
        f64::NAN
    }
}

/// Fig. 15 and its numbers.
pub fn study(scale: Scale) -> Result<StudyOutput, ReproduceError> {
    let (st, params) = run(scale)?;
    build(&st, params)
}

fn build(st: &DispersionStudy, params: LatticeParams) -> Result<StudyOutput, ReproduceError> {
    let d = st.spacing_mm;
    let max_dev = max_dev_bloch(st).ok_or_else(|| {
        err("a P or S phase velocity was not measured at some frequency (see the table)")
    })?;
    let fit = match &st.eq32_s {
        Eq32Outcome::Fitted(fit) => Some(*fit),
        Eq32Outcome::NoFit { .. } => None,
    };
    let k_max = st
        .frequencies
        .iter()
        .filter_map(|fr| fr.s.k_per_mm)
        .fold(0.0f64, f64::max)
        * 1.25;
    let curve_k: Vec<f64> = (1..=200).map(|i| k_max * i as f64 / 200.0).collect();
    let angle = st.direction_deg.to_radians();
    let branches = Branches::new(params, angle);
    let mcst_ref = CoupleStress::from_speeds(st.c_p_long_wave, st.c_s_relaxed, PAPER_L_MM).ok();

    let pts = |wave: Wave| -> Vec<(f64, f64)> {
        st.frequencies
            .iter()
            .filter_map(|fr| {
                let m = if wave == Wave::P { &fr.p } else { &fr.s };
                m.k_per_mm.map(|k| (k * d, fr.omega_rad_us))
            })
            .collect()
    };
    let vel = |wave: Wave| -> Vec<(f64, f64)> {
        st.frequencies
            .iter()
            .filter_map(|fr| {
                let m = if wave == Wave::P { &fr.p } else { &fr.s };
                m.k_per_mm.map(|k| (k * d, fr.omega_rad_us / k))
            })
            .collect()
    };
    let curve = |g: &dyn Fn(f64) -> f64| -> Vec<(f64, f64)> {
        curve_k.iter().map(|&k| (k * d, g(k))).collect()
    };
    let as_speed = |pts: Vec<(f64, f64)>| -> Vec<(f64, f64)> {
        pts.into_iter().map(|(kd, w)| (kd, w / (kd / d))).collect()
    };
    let x = Axis::linear("Normalised wave number k·d");
    let bloch_p = curve(&|k| branches.omega(Wave::P, k));
    let bloch_s = curve(&|k| branches.omega(Wave::S, k));
    let classical_p = curve(&|k| st.c_p_long_wave * k);
    let classical_s = curve(&|k| st.c_s_relaxed * k);
    let frozen_s = curve(&|k| st.c_s_frozen * k);
    let fit_s = fit.map(|ft| curve(&|k| eq32_omega(&ft, k)));
    let mcst_s = mcst_ref.map(|m| curve(&|k| m.omega(k)));
    let fit_label = fit.map_or("Eq. 32 fit: none".to_string(), |ft| {
        format!("Eq. 32 fit, l² = {} d²", f(ft.l_sq_mm2 / (d * d), 4))
    });

    let pa = LinePlot::new(
        "(a) P wave",
        x.clone(),
        Axis::linear("Angular frequency ω (rad/µs)"),
    )
    .series(Series::new("Bloch (exact lattice)", bloch_p.clone()).color(PALETTE[0]))
    .series(
        Series::new("classical, c_P k", classical_p.clone())
            .color(PALETTE[1])
            .line(LineStyle::Dashed),
    )
    .series(
        Series::new("simulated", pts(Wave::P))
            .color(PALETTE[5])
            .line(LineStyle::None)
            .marker(Marker::Circle),
    )
    .legend(LegendPosition::UpperLeft);
    let mut pb = LinePlot::new(
        "(b) S wave",
        x.clone(),
        Axis::linear("Angular frequency ω (rad/µs)"),
    )
    .series(Series::new("Bloch (exact lattice)", bloch_s.clone()).color(PALETTE[0]))
    .series(
        Series::new("classical, relaxed c_S k", classical_s.clone())
            .color(PALETTE[1])
            .line(LineStyle::Dashed),
    )
    .series(
        Series::new("frozen c_S k (I → ∞)", frozen_s.clone())
            .color(PALETTE[2])
            .line(LineStyle::Dotted),
    );
    if let Some(m) = &mcst_s {
        pb = pb.series(
            Series::new("MCST, paper's l = 71.32 µm", m.clone())
                .color(PALETTE[3])
                .line(LineStyle::Dashed),
        );
    }
    if let Some(c) = &fit_s {
        pb = pb.series(
            Series::new(fit_label.clone(), c.clone())
                .color(PALETTE[4])
                .line(LineStyle::Dotted),
        );
    }
    pb = pb
        .series(
            Series::new("simulated", pts(Wave::S))
                .color(PALETTE[5])
                .line(LineStyle::None)
                .marker(Marker::Circle),
        )
        .legend(LegendPosition::UpperLeft);
    let pc = LinePlot::new(
        "(c) P phase velocity",
        x.clone(),
        Axis::linear("c = ω/k (km/s)"),
    )
    .series(Series::new("Bloch (exact lattice)", as_speed(bloch_p)).color(PALETTE[0]))
    .series(
        Series::new("classical c_P", as_speed(classical_p))
            .color(PALETTE[1])
            .line(LineStyle::Dashed),
    )
    .series(
        Series::new("simulated", vel(Wave::P))
            .color(PALETTE[5])
            .line(LineStyle::None)
            .marker(Marker::Circle),
    )
    .legend(LegendPosition::LowerLeft);
    let mut pd = LinePlot::new("(d) S phase velocity", x, Axis::linear("c = ω/k (km/s)"))
        .series(Series::new("Bloch (exact lattice)", as_speed(bloch_s)).color(PALETTE[0]))
        .series(
            Series::new("classical, relaxed c_S", as_speed(classical_s))
                .color(PALETTE[1])
                .line(LineStyle::Dashed),
        );
    if let Some(m) = mcst_s {
        pd = pd.series(
            Series::new("MCST, l = 71.32 µm", as_speed(m))
                .color(PALETTE[3])
                .line(LineStyle::Dashed),
        );
    }
    if let Some(c) = fit_s {
        pd = pd.series(
            Series::new(fit_label.clone(), as_speed(c))
                .color(PALETTE[4])
                .line(LineStyle::Dotted),
        );
    }
    pd = pd
        .series(
            Series::new("simulated", vel(Wave::S))
                .color(PALETTE[5])
                .line(LineStyle::None)
                .marker(Marker::Circle),
        )
        .legend(LegendPosition::UpperLeft);
    let fig = Figure::new(format!(
        "Fig. 15 Angular frequency against normalised wave number for P and S (d = {d} mm, along a bond)"
    ))
    .rows(2)
    .panel(pa)
    .panel(pb)
    .panel(pc)
    .panel(pd);

    // Table.
    let mut csv = String::from(
        "f_mhz,omega_rad_us,wave,k_per_mm,se_k_per_mm,kd,c_km_s,se_c_km_s,k_bloch_per_mm,c_bloch_km_s,rel_diff_bloch,receivers\n",
    );
    let opt = |v: Option<f64>| v.map(|x| format!("{x:?}")).unwrap_or_default();
    for fr in &st.frequencies {
        for m in [&fr.p, &fr.s] {
            let _ = writeln!(
                csv,
                "{:?},{:?},{},{},{},{},{},{},{:?},{:?},{},{}",
                fr.f_mhz,
                fr.omega_rad_us,
                m.wave.name(),
                opt(m.k_per_mm),
                opt(m.se_k_per_mm),
                opt(m.k_per_mm.map(|k| k * d)),
                opt(m.c_km_s),
                opt(m.se_c_km_s),
                m.k_bloch_per_mm,
                m.c_bloch_km_s,
                opt(m.rel_diff_bloch),
                m.receivers.len()
            );
        }
    }

    // λ_S at the paper's ω.
    let lambda_s_um = branches
        .k_of(Wave::S, PAPER_OMEGA)
        .map_or(f64::NAN, |k| TWO_PI / k * 1e3);
    let d2 = d * d;
    let (l_sq_um2, ci_text, c0) = match fit {
        Some(ft) => (
            ft.l_sq_mm2 * 1e6,
            ft.ci95_l_sq_mm2
                .map(|(a, b)| {
                    format!(
                        "[{}, {}] µm² ([{}, {}] d²)",
                        f(a * 1e6, 1),
                        f(b * 1e6, 1),
                        f(a / d2, 4),
                        f(b / d2, 4)
                    )
                })
                .unwrap_or_else(|| "n/a".into()),
            ft.c0_km_s.unwrap_or(f64::NAN),
        ),
        None => (f64::NAN, "n/a".into(), f64::NAN),
    };
    let (lo_kd, hi_kd) = st
        .frequencies
        .iter()
        .filter_map(|fr| fr.s.k_per_mm)
        .fold((f64::INFINITY, 0.0f64), |(a, b), k| {
            (a.min(k * d), b.max(k * d))
        });
    let beta_long = -(1.0 / 72.0 + params.inertia / (4.0 * params.mass) / d2);
    let max_dev_leap = max_dev_leapfrog(st).unwrap_or(f64::NAN);
    let (corr_p, corr_p_f) = dt_correction(st, Wave::P).unwrap_or((f64::NAN, f64::NAN));
    let (corr_s, corr_s_f) = dt_correction(st, Wave::S).unwrap_or((f64::NAN, f64::NAN));
    let l_sq_exact = eq32_of_bloch(st, false).unwrap_or(f64::NAN);
    let l_sq_leap = eq32_of_bloch(st, true).unwrap_or(f64::NAN);
    let dt_ns = st.frequencies.first().map_or(f64::NAN, |fr| fr.dt_us * 1e3);

    let mut md = String::new();
    let _ = writeln!(md, "## Fig. 15 Dispersion: ω against k·d for P and S\n");
    let _ = writeln!(md, "![Fig. 15](fig15_dispersion.png)\n");
    let _ = writeln!(
        md,
        "Setup: d = {d} mm, m = {} mg, I = {} mg·mm² (I/I⁰ = {}), Kn = 77.89 GPa·m, ξ = 0.2, ζ = 0 (half-disc R = 30 mm, \
         5 mm sponge); one clean-onset Ricker run per centre frequency ({} MHz); P and S phase velocities from the phase \
         slope over the buried receivers at 4–24 mm along a bond (−60°). k is normalised by d.\n",
        f(params.mass, 3),
        f(params.inertia, 5),
        f(params.inertia / params.reference_inertia(), 4),
        st.frequencies.iter().map(|fr| f(fr.f_mhz, 3)).collect::<Vec<_>>().join(", ")
    );
    let _ = writeln!(
        md,
        "- Simulated against the exact (semi-discrete) Bloch branches: max |c/c_Bloch − 1| = {} % over all P and S \
         points (acceptance 1 %); against the leapfrog branches at the run's Δt = {} ns, which is the lattice \
         actually simulated: {} %. The time-step correction c_leapfrog/c_Bloch − 1 itself reaches {} % for S \
         (at {} MHz) and {} % for P (at {} MHz).\n\
         - Free Eq. 32 fit of the S points (k·d = {}–{}): c₀ = {} km/s (relaxed long-wave c_S = {}), \
         l² = {} µm² = {} d², 95 % interval {}. The interval covers the points' scatter only, not the \
         systematic part: the same fit of the Bloch S points at the same frequencies gives l² = {} d² exact and \
         {} d² with the {} ns step. l² < 0 either way: there is no real characteristic length. The paper reports \
         l ≈ 71.32 µm (l² = {} µm²).\n\
         - λ_S at ω = 20.65 rad/µs on this lattice (Bloch): {} µm; the paper: 218.19 µm.\n",
        f(100.0 * max_dev, 3),
        fmt_sig(dt_ns, 3),
        f(100.0 * max_dev_leap, 3),
        f(100.0 * corr_s, 3),
        fmt_sig(corr_s_f, 4),
        f(100.0 * corr_p, 3),
        fmt_sig(corr_p_f, 4),
        f(lo_kd, 2),
        f(hi_kd, 2),
        f(c0, 4),
        f(st.c_s_relaxed, 4),
        f(l_sq_um2, 1),
        f(l_sq_um2 * 1e-6 / d2, 4),
        ci_text,
        f(l_sq_exact / d2, 4),
        f(l_sq_leap / d2, 4),
        fmt_sig(dt_ns, 3),
        f(PAPER_L_MM * PAPER_L_MM * 1e6, 1),
        f(lambda_s_um, 1)
    );
    let _ = writeln!(
        md,
        "Why l² < 0: the lattice's long-wave S dispersion is v²/c_S² = 1 + βk² with β = β_lattice − I/(4m) = \
         −d²/72 − I/(4m) = {} d² along a bond (docs/physics.md): both the discreteness and the rotational inertia *soften* S, \
         so the exact branch bends below the classical line (panels b, d), whereas Eq. 32 with l² > 0 stiffens it (the \
         MCST curve with the paper's l lies above). A free fit therefore returns l² ≈ β; the higher-order terms over this \
         k range move it to {} d². The paper's positive l and its statement that the lattice's S is faster than the \
         classical continuum cannot come from this model's S branch, which is monotonically slower. \
         The paper's λ_S = 218.19 µm at 20.65 rad/µs implies a phase speed of {} km/s, far below any S speed of Table 2's \
         lattice ({} km/s relaxed), so the two numbers cannot both refer to this lattice's S wave.\n",
        f(beta_long, 4),
        f(l_sq_um2 * 1e-6 / d2, 4),
        f(PAPER_LAMBDA_S_UM * 1e-3 * PAPER_OMEGA / TWO_PI, 3),
        f(st.c_s_relaxed, 3)
    );

    let mut rows = vec![
        ReportRow {
            id: "dispersion_max_dev_bloch".into(),
            quantity: "Max |c_sim/c_Bloch − 1| over the Fig. 15 P and S points".into(),
            paper: "— (acceptance: within 1 %)".into(),
            paper_value: None,
            ours: max_dev,
            unit: String::new(),
            tolerance: 1e-9,
            cause: format!(
                "The time-domain lattice follows its Bloch branches. c_Bloch here is the exact (semi-discrete) \
                 dispersion; the leapfrog step Δt = {} ns alone moves c by up to {} % (S) and {} % (P) \
                 (dispersion_dt_correction_* rows), so part of this residual is the time step, the rest the \
                 phase-slope measurement (finite receiver range, near field).",
                fmt_sig(dt_ns, 3),
                f(100.0 * corr_s, 3),
                f(100.0 * corr_p, 3)
            ),
        },
        info_row(
            "dispersion_max_dev_leapfrog",
            "Max |c_sim/c_leapfrog − 1| over the Fig. 15 P and S points (Bloch of the time-stepped lattice)".into(),
            max_dev_leap,
            "",
        ),
        info_row(
            "eq32_l_sq_bloch_exact",
            "Eq. 32 fit of the exact Bloch S points at the Fig. 15 frequencies: l²/d²".into(),
            l_sq_exact / d2,
            "d²",
        ),
        ReportRow {
            id: "eq32_l_sq_bloch_leapfrog".into(),
            quantity: "Eq. 32 fit of the leapfrog Bloch S points (the run's Δt) at the Fig. 15 frequencies: l²/d²".into(),
            paper: "—".into(),
            paper_value: None,
            ours: l_sq_leap / d2,
            unit: "d²".into(),
            tolerance: 1e-9,
            cause: "The simulated fit's 95 % interval (eq32_l_sq) covers the points' scatter only; the difference \
                    from this value is the systematic error of the phase-slope measurement."
                .into(),
        },
        ReportRow {
            id: "eq32_l_sq".into(),
            quantity: "Eq. 32 fit of the S points: l² (signed)".into(),
            paper: "l ≈ 71.32 µm (l² = 5086.5 µm²)".into(),
            paper_value: Some(PAPER_L_MM * PAPER_L_MM * 1e6),
            ours: l_sq_um2,
            unit: "µm²".into(),
            tolerance: 1e-9,
            cause: format!(
                "l² < 0 ({} d², 95 % interval {}, which covers scatter only; the leapfrog Bloch points give {} d²): \
                 the lattice's S branch softens (β = −d²/72 − I/(4m) = {} d²), the opposite sign to the \
                 couple-stress stiffening; no real l exists.",
                f(l_sq_um2 * 1e-6 / d2, 4),
                ci_text,
                f(l_sq_leap / d2, 4),
                f(beta_long, 4)
            ),
        },
        ReportRow {
            id: "eq32_c0".into(),
            quantity: "Eq. 32 fit of the S points: c₀".into(),
            paper: "— (not stated)".into(),
            paper_value: None,
            ours: c0,
            unit: "km/s".into(),
            tolerance: 1e-9,
            cause: format!(
                "Tends to the relaxed long-wave c_S = {} km/s, as it must for finite I.",
                f(st.c_s_relaxed, 4)
            ),
        },
        ReportRow {
            id: "lambda_s_at_omega_20_65".into(),
            quantity: "S wavelength at ω = 20.65 rad/µs (Bloch, along a bond)".into(),
            paper: "218.19 µm".into(),
            paper_value: Some(PAPER_LAMBDA_S_UM),
            ours: lambda_s_um,
            unit: "µm".into(),
            tolerance: 1e-9,
            cause: format!(
                "λ = 2π c/ω with the lattice's c_S ≈ {} km/s; the paper's value implies {} km/s, inconsistent with \
                 Table 2's lattice (and with copper's 2.572 km/s).",
                f(st.c_s_relaxed, 3),
                f(PAPER_LAMBDA_S_UM * 1e-3 * PAPER_OMEGA / TWO_PI, 3)
            ),
        },
    ];
    for (wave, (corr, at)) in [("s", (corr_s, corr_s_f)), ("p", (corr_p, corr_p_f))] {
        rows.push(info_row(
            &format!("dispersion_dt_correction_{wave}"),
            format!(
                "Time-step correction of the {} phase speed, c_leapfrog/c_Bloch − 1, largest over the \
                 Fig. 15 frequencies (at {} MHz)",
                wave.to_uppercase(),
                fmt_sig(at, 4)
            ),
            corr,
            "",
        ));
    }
    Ok(StudyOutput {
        tables: vec![Table {
            name: "fig15_dispersion".into(),
            csv,
        }],
        figures: vec![NamedFigure {
            name: "fig15_dispersion".into(),
            figure: fig,
            width: 1200,
            height: 1000,
        }],
        rows,
        markdown: md,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::Panel;

    /// Quick Sec. 5: simulated points within 1 % of the Bloch branches, the free Eq. 32 fit
    /// gives l² < 0 near β = −d²/72 − I/(4m), and the figure has its curves.
    #[test]
    fn quick_dispersion_points_follow_bloch_and_eq32_gives_negative_l_squared() {
        let (st, params) = run(Scale::Quick).unwrap();
        let dev = max_dev_bloch(&st).unwrap();
        eprintln!("max dev {dev}");
        assert!(dev < 0.01, "max |c/c_Bloch − 1| = {dev}");
        let Eq32Outcome::Fitted(fit) = &st.eq32_s else {
            panic!("{:?}", st.eq32_s)
        };
        let d2 = params.d * params.d;
        eprintln!("l² = {} d²", fit.l_sq_mm2 / d2);
        assert!(fit.l_sq_mm2 < 0.0 && fit.ci95_l_sq_mm2.unwrap().1 < 0.0);
        assert!(
            (fit.l_sq_mm2 / d2 + 0.047).abs() < 0.015,
            "{}",
            fit.l_sq_mm2 / d2
        );
        let out = build(&st, params).unwrap();
        let fig = &out.figures[0];
        assert_eq!(fig.figure.panels.len(), 4);
        for p in &fig.figure.panels {
            let Panel::Line(lp) = p else { panic!() };
            assert!(lp.series.len() >= 3);
            for s in &lp.series {
                assert!(
                    s.points
                        .iter()
                        .filter(|(x, y)| x.is_finite() && y.is_finite())
                        .count()
                        >= 2,
                    "{}",
                    s.name
                );
            }
        }
        let png = crate::plot::render_png(&fig.figure, fig.width, fig.height).unwrap();
        assert!(
            png.len() > 10_000 && png.len() < 300_000,
            "{} bytes",
            png.len()
        );
        let row = |id: &str| out.rows.iter().find(|r| r.id == id).unwrap().ours;
        assert!((row("dispersion_max_dev_bloch") - dev).abs() < 1e-15);
        assert!(row("eq32_l_sq") < 0.0);
        assert!(out.tables[0].csv.starts_with("f_mhz,omega_rad_us,wave,"));
    }

    /// Renders the figure to /tmp (`cargo test -- --ignored`); `MLSM_FULL=1` for full scale.
    #[test]
    #[ignore]
    fn render_to_tmp() {
        let scale = if std::env::var("MLSM_FULL").is_ok() {
            Scale::Full
        } else {
            Scale::Quick
        };
        let t = std::time::Instant::now();
        let out = study(scale).unwrap();
        eprintln!("dispersion {scale:?} {:?}", t.elapsed());
        for nf in &out.figures {
            let png = crate::plot::render_png(&nf.figure, nf.width, nf.height).unwrap();
            std::fs::write(format!("/tmp/{scale:?}_{}.png", nf.name), &png).unwrap();
            eprintln!("{}: {} bytes", nf.name, png.len());
        }
        eprintln!("{}\n{}", out.markdown, out.tables[0].csv);
        for r in &out.rows {
            eprintln!("{} = {:?}", r.id, r.ours);
        }
    }
}
