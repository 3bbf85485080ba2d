//! What the calibrated lattice is: c_P/c_S across the source band, its stop band and its
//! static constants, for the points the copper calibration identified (the Dakota NL2SOL and
//! the built-in runs of the deck that [`super::history`] reads).
//!
//! # Inputs
//! The deck's base configuration (its driver's `--config` file) gives d, m, Kn, Δt and the
//! `[dakota]` mapping of the deck's descriptors to configuration keys; each run's summary JSON
//! gives the best point, which is applied through that mapping. A run without a summary is
//! skipped, and the report says so.
//!
//! # What is computed, per point and direction (0° = along a bond, 30° = between bonds)
//! - Exact Bloch c_P/c_S(f) = k_S/k_P at ω = 2πf ([`bloch_phase_speeds`]: the lower S branch,
//!   or above Ω_r the upper one; none in the stop band);
//! - the same on the leapfrog-stepped lattice at the base configuration's Δt: the mode of
//!   wave vector k oscillates at ω̃ with sin(ω̃Δt/2) = (Δt/2)Ω(k) (docs/physics.md), so the k
//!   observed at ω is the exact k at Ω = (2/Δt) sin(ωΔt/2);
//! - the simulated ratio: the Sec. 5 phase-velocity measurement ([`crate::study::dispersion`])
//!   with one clean-onset Ricker run per frequency on the Fig. 15 model with the calibrated
//!   springs and inertia, ζ = 0, the base Δt, buried receivers every 2 mm from 4 to 24 mm on a
//!   ray at −60° (a bond) or −30° (30° from the bonds). Where the S wave cannot be measured (in
//!   or near the stop band, or where P and S overlap in time at every receiver) the reason is
//!   given instead of a point;
//! - the stop band: from the end of the lattice's lower S branch (the Bloch cut-off along the
//!   direction) up to Ω_r = √(3Ks d²/I), and the continuum's estimate ω_c = Ω_r√((1+ξ)/(1+3ξ));
//! - the static constants: c_P, c_S relaxed (finite I, k → 0) and frozen (I → ∞), and the
//!   long-wave Poisson ratios (1 − ξ)/(3 + ξ) and (1 − 5ξ)/(3 + ξ) ([`static_poisson`]).

use std::fmt::Write as _;

use super::common::bloch_phase_speeds;
use super::dispersion_fig::MODEL_BASE;
use super::history::{parse_summary, HistoryInput, Solver, SolverRun};
use super::report::fmt_sig;
use super::{NamedFigure, ReportRow, ReproduceError, Scale, StudyOutput, Table};
use crate::analysis::dispersion::{
    Branches, DispersionOptions, DispersionStudy, MeasureStatus, Wave,
};
use crate::bloch::LatticeParams;
use crate::config::{self, Override, RawConfig, Setup, Value as ConfigValue};
use crate::plot::PALETTE;
use crate::plot::{Axis, Figure, LegendPosition, LinePlot, LineStyle, Marker, RefLine, Series};
use crate::study::dispersion;
use crate::theory::{poisson_from_ratio, static_poisson, LatticeLongWave, RotationLimit};

const STUDY: &str = "calibrated lattice band";
const TWO_PI: f64 = 2.0 * std::f64::consts::PI;
/// Directions from a bond (degrees) and the downward rays of the half-disc that have them.
const DIRECTIONS_DEG: [f64; 2] = [0.0, 30.0];
/// (Not straight down for 30°: under a vertical surface source the S radiation vanishes.)
const RAY_DEG: [f64; 2] = [-60.0, -30.0];

fn err(e: impl std::fmt::Display) -> ReproduceError {
    ReproduceError::Study {
        study: STUDY.to_string(),
        message: e.to_string(),
    }
}

/// The report frequencies (MHz): 0.25 to 3 in steps of 0.25.
pub fn band_frequencies() -> Vec<f64> {
    (1..=12).map(|i| 0.25 * i as f64).collect()
}

/// Frequencies simulated at a scale (those outside the measurable range are reported as such).
fn simulated_frequencies(scale: Scale) -> Vec<f64> {
    match scale {
        Scale::Full => band_frequencies(),
        Scale::Quick => vec![1.0, 1.5, 2.0],
    }
}

/// c_P/c_S of the exact lattice at `f` (MHz) along `angle` (rad), with Δt = `dt` (µs) the
/// leapfrog lattice's; `None` in the stop band (or beyond a cut-off).
pub fn bloch_ratio(params: LatticeParams, angle: f64, f: f64, dt: Option<f64>) -> Option<f64> {
    let omega = TWO_PI * f;
    let omega_exact = match dt {
        None => omega,
        Some(dt) => {
            let s = 0.5 * omega * dt;
            if s >= std::f64::consts::FRAC_PI_2 {
                return None;
            }
            2.0 / dt * s.sin()
        }
    };
    // k at Ω on the exact lattice; the ratio of phase speeds at ω is k_S/k_P.
    let (cp, cs) = bloch_phase_speeds(params, angle, omega_exact);
    Some(cp? / cs?)
}

/// A calibrated point: its lattice, base Δt and identified inputs.
#[derive(Debug, Clone)]
pub struct Point {
    pub solver: Solver,
    pub params: LatticeParams,
    pub dt: f64,
    pub zeta: f64,
    /// The best point as (descriptor, value).
    pub best: Vec<(String, f64)>,
    /// Copper's target ratio from the base configuration.
    pub target: f64,
}

impl Point {
    fn label(&self) -> &'static str {
        match self.solver {
            Solver::Dakota => "Dakota NL2SOL",
            Solver::Builtin => "built-in LM",
        }
    }

    fn xi(&self) -> f64 {
        self.params.xi()
    }

    fn i_ratio(&self) -> f64 {
        self.params.inertia / self.params.reference_inertia()
    }
}

/// The calibrated point of `run` on the base configuration `base`, or why there is none.
fn point_of(
    run: &SolverRun,
    base: &RawConfig,
    base_name: &str,
) -> Result<Result<Point, String>, ReproduceError> {
    let Some(summary) = &run.summary else {
        return Ok(Err("no summary JSON of the run was given".into()));
    };
    let best = parse_summary(summary)?.best;
    if best.is_empty() {
        return Ok(Err(format!("{}: no best parameters", summary.name)));
    }
    let setup = Setup::from_raw(base, base_name).map_err(err)?;
    let Some(dk) = &setup.dakota else {
        return Ok(Err(format!(
            "{base_name} has no [dakota] table mapping the deck's descriptors"
        )));
    };
    let mut ov = Vec::new();
    for (desc, v) in &best {
        let Some(key) = dk.variables.get(desc) else {
            return Ok(Err(format!(
                "descriptor `{desc}` is not in {base_name}'s [dakota] variables"
            )));
        };
        ov.push(Override::new(key, *v).map_err(err)?);
    }
    let raw = base.with(&ov, base_name).map_err(err)?;
    let s = Setup::from_raw(&raw, base_name).map_err(err)?;
    Ok(Ok(Point {
        solver: run.solver,
        params: s.params,
        dt: s.dt,
        zeta: s.zeta,
        best,
        target: dk.targets.ratio,
    }))
}

/// The Sec. 5 model of one point along one ray, and its frequencies.
fn sim_model(p: &Point, ray_deg: f64, name: &str) -> Result<RawConfig, ReproduceError> {
    let q = &p.params;
    let (c, s) = (ray_deg.to_radians().cos(), ray_deg.to_radians().sin());
    // Receivers on nodes: along a bond nodes are d apart, 30° from the bonds √3·d.
    let step = if (ray_deg + 60.0).abs() < 1e-9 {
        q.d
    } else {
        3f64.sqrt() * q.d
    };
    let points = (2..=12)
        .map(|k| {
            let r = (2.0 * k as f64 / step).round() * step;
            toml::Value::Array(vec![toml::Value::Float(r * c), toml::Value::Float(r * s)])
        })
        .collect();
    let ov = vec![
        Override::new("lattice.spacing", q.d),
        Override::new("lattice.mass", q.mass),
        Override::new("lattice.inertia", q.inertia),
        Override::new("lattice.normal_stiffness", q.kn),
        Override::new("lattice.stiffness_ratio", q.xi()),
        Override::new("time.dt", p.dt),
        Override::new("time.sample_interval", p.dt.max(0.02)),
        Override::new(
            "receivers.points",
            ConfigValue::Toml(toml::Value::Array(points)),
        ),
    ]
    .into_iter()
    .collect::<Result<Vec<_>, _>>()
    .map_err(err)?;
    config::parse_raw(MODEL_BASE, name, &ov).map_err(err)
}

/// One simulated frequency: the ratio, or why there is none.
#[derive(Debug, Clone, PartialEq)]
pub enum SimPoint {
    Ratio { ratio: f64, c_p: f64, c_s: f64 },
    None(String),
}

/// The simulated ratios of `p` along ray `ray_deg` at `freqs`.
fn simulate(
    p: &Point,
    angle: f64,
    ray_deg: f64,
    freqs: &[f64],
) -> Result<Vec<SimPoint>, ReproduceError> {
    let name = format!("{} band model ({ray_deg}° ray)", p.solver.id());
    let raw = sim_model(p, ray_deg, &name)?;
    let br = Branches::new(p.params, angle);
    let lw = p.params.long_wave(angle);
    let cut_s = br.cutoff(Wave::S) / TWO_PI;
    let mut out = vec![SimPoint::None(String::new()); freqs.len()];
    let mut run_freqs = Vec::new();
    for (i, &f) in freqs.iter().enumerate() {
        let omega = TWO_PI * f;
        let k_s = br.k_of(Wave::S, omega);
        let why = match k_s {
            None if omega < p.params.omega_r() => Some(format!(
                "in the stop band ({} – {} MHz): no propagating S",
                fmt_sig(cut_s, 4),
                fmt_sig(p.params.omega_r() / TWO_PI, 4)
            )),
            None => Some(format!(
                "above Ω_r = {} MHz: S only on the upper (rotational) branch, which the \
                 measurement (lower-branch windows) does not follow",
                fmt_sig(p.params.omega_r() / TWO_PI, 4)
            )),
            Some(k) => {
                let vg = br.group_velocity(Wave::S, k);
                let vg_p = br.group_velocity(Wave::P, br.k_of(Wave::P, omega).unwrap_or(k));
                // P and S windows (±(0.75 + 0.25)/f) separate beyond r = 2/(f (1/v_S − 1/v_P)).
                let r_sep = 2.0 / (f * (1.0 / vg - 1.0 / vg_p));
                if vg < 0.25 * lw.c_s_relaxed {
                    Some(format!(
                        "S group velocity {} km/s at the edge of the stop band: the Ricker's band \
                         straddles the branch end ({} MHz)",
                        fmt_sig(vg, 3),
                        fmt_sig(cut_s, 4)
                    ))
                } else if r_sep > 22.0 {
                    Some(format!(
                        "P and S overlap in time at every receiver but the last (separate beyond \
                         r = {} mm; receivers 4–24 mm)",
                        fmt_sig(r_sep, 3)
                    ))
                } else {
                    None
                }
            }
        };
        match why {
            Some(w) => out[i] = SimPoint::None(w),
            None => run_freqs.push(i),
        }
    }
    if run_freqs.is_empty() {
        return Ok(out);
    }
    let options = DispersionOptions {
        freqs_mhz: run_freqs.iter().map(|&i| freqs[i]).collect(),
        ..DispersionOptions::default()
    };
    let st: DispersionStudy = dispersion(&raw, &name, &options, &|_| {}).map_err(err)?;
    for (&i, fr) in run_freqs.iter().zip(&st.frequencies) {
        out[i] = match (fr.p.c_km_s, fr.s.c_km_s) {
            (Some(cp), Some(cs)) => SimPoint::Ratio {
                ratio: cp / cs,
                c_p: cp,
                c_s: cs,
            },
            _ => SimPoint::None(format!(
                "not measured (P: {}, S: {})",
                status(fr.p.status),
                status(fr.s.status)
            )),
        };
    }
    Ok(out)
}

fn status(s: MeasureStatus) -> &'static str {
    match s {
        MeasureStatus::Measured => "measured",
        MeasureStatus::TooFewReceivers => "fewer than two usable receivers",
        MeasureStatus::NonPositiveK => "phase does not grow with distance",
    }
}

/// Everything computed for one point and one direction.
#[derive(Debug, Clone)]
pub struct DirectionBand {
    pub direction_deg: f64,
    /// End of the lower S branch (MHz, Bloch).
    pub s_end_mhz: f64,
    /// At [`band_frequencies`]: exact, leapfrog and simulated.
    pub exact: Vec<Option<f64>>,
    pub leapfrog: Vec<Option<f64>>,
    pub simulated: Vec<(f64, SimPoint)>,
    /// Fine curves (f, ratio) for the figure.
    pub curve_exact: Vec<(f64, f64)>,
    pub curve_leapfrog: Vec<(f64, f64)>,
}

/// The band of a point.
pub fn band(p: &Point, scale: Scale) -> Result<Vec<DirectionBand>, ReproduceError> {
    let freqs = band_frequencies();
    let fine: Vec<f64> = (1..=120).map(|i| 0.025 * i as f64).collect();
    let mut out = Vec::new();
    for (j, &deg) in DIRECTIONS_DEG.iter().enumerate() {
        let angle = deg.to_radians();
        let exact = freqs
            .iter()
            .map(|&f| bloch_ratio(p.params, angle, f, None))
            .collect();
        let leapfrog = freqs
            .iter()
            .map(|&f| bloch_ratio(p.params, angle, f, Some(p.dt)))
            .collect();
        let curve = |dt: Option<f64>| -> Vec<(f64, f64)> {
            fine.iter()
                .map(|&f| (f, bloch_ratio(p.params, angle, f, dt).unwrap_or(f64::NAN)))
                .collect()
        };
        let sim_f = simulated_frequencies(scale);
        let sims = simulate(p, angle, RAY_DEG[j], &sim_f)?;
        out.push(DirectionBand {
            direction_deg: deg,
            s_end_mhz: Branches::new(p.params, angle).cutoff(Wave::S) / TWO_PI,
            exact,
            leapfrog,
            simulated: sim_f.into_iter().zip(sims).collect(),
            curve_exact: curve(None),
            curve_leapfrog: curve(Some(p.dt)),
        });
    }
    Ok(out)
}

/// `2.00` → `2_00mhz` (report ids).
fn f_id(f: f64) -> String {
    format!("{f:.2}mhz").replace('.', "_")
}

fn dir_id(deg: f64) -> String {
    format!("{deg:.0}deg")
}

fn dir_text(deg: f64) -> &'static str {
    if deg == 0.0 {
        "along a bond (0°)"
    } else {
        "30° from a bond"
    }
}

/// The study: every point the history input has a summary for.
pub fn study(input: &HistoryInput, scale: Scale) -> Result<StudyOutput, ReproduceError> {
    let Some(base) = &input.base_config else {
        return Ok(StudyOutput {
            markdown: "Not computed: the deck's base configuration (its driver's `--config` file) \
                       was not found next to the deck."
                .into(),
            ..StudyOutput::default()
        });
    };
    let raw =
        config::parse_raw(&base.text, &base.name, &[]).map_err(|e| ReproduceError::Input {
            file: base.name.clone(),
            line: 0,
            message: e.to_string(),
        })?;
    let mut points = Vec::new();
    let mut skipped = Vec::new();
    for run in &input.runs {
        match point_of(run, &raw, &base.name)? {
            Ok(p) => points.push(p),
            Err(why) => skipped.push((run.solver, why)),
        }
    }
    if let Some(why) = &input.dakota_absent {
        if !input.runs.iter().any(|r| r.solver == Solver::Dakota) {
            skipped.push((Solver::Dakota, why.clone()));
        }
    }
    let mut bands = Vec::new();
    for p in &points {
        bands.push(band(p, scale)?);
    }
    build(&input.deck.name, &points, &bands, &skipped)
}

fn opt(v: Option<f64>) -> String {
    v.map(|x| format!("{x:?}")).unwrap_or_default()
}

fn build(
    deck: &str,
    points: &[Point],
    bands: &[Vec<DirectionBand>],
    skipped: &[(Solver, String)],
) -> Result<StudyOutput, ReproduceError> {
    let freqs = band_frequencies();
    let mut rows = Vec::new();
    let mut md = String::new();
    let mut csv = String::from(
        "solver,direction_deg,f_mhz,ratio_bloch,ratio_bloch_leapfrog,ratio_simulated,c_p_simulated_km_s,c_s_simulated_km_s,note\n",
    );
    let mut fig = Figure::new(
        "c_P/c_S of the calibrated lattices against frequency: exact Bloch, leapfrog Bloch, simulated",
    );
    let _ = writeln!(
        md,
        "The lattices that the copper calibration (`{deck}`) identified, across the source band. \
         The calibration matched c_P/c_S to copper's at one frequency (2 MHz); this is what the \
         identified lattice does at the others, and what it is in the long-wave (static) limit. \
         Bloch: the exact infinite lattice; leapfrog: the same with the base configuration's Δt \
         (sin(ω̃Δt/2) = (Δt/2)Ω(k)); simulated: the Sec. 5 phase-velocity measurement (one \
         clean-onset Ricker run per frequency, Fig. 15's model with the calibrated springs and \
         inertia, ζ = 0, buried receivers 4–24 mm on a ray at −60° (a bond) or −30° (30° from \
         the bonds)).\n"
    );
    for (s, why) in skipped {
        let _ = writeln!(md, "- **{}**: not computed: {why}.", s.id());
    }
    if !skipped.is_empty() {
        md.push('\n');
    }
    for (p, band) in points.iter().zip(bands) {
        let q = &p.params;
        let sid = p.solver.id();
        let lw = LatticeLongWave::new(q.kn, q.ks, q.mass, q.d, q.inertia).map_err(err)?;
        let (cp, csr, csf) = (
            lw.cp(),
            lw.cs(RotationLimit::Relaxed),
            lw.cs(RotationLimit::Frozen),
        );
        let nu_r = static_poisson(q.xi(), RotationLimit::Relaxed).map_err(err)?;
        let nu_f = static_poisson(q.xi(), RotationLimit::Frozen).map_err(err)?;
        let omega_r_mhz = q.omega_r() / TWO_PI;
        let omega_c_mhz = lw.omega_c() / TWO_PI;
        let point_text = format!(
            "{} point: ξ = {}, I = {} mg·mm² = {}·I⁰",
            p.label(),
            fmt_sig(p.xi(), 4),
            fmt_sig(q.inertia, 4),
            fmt_sig(p.i_ratio(), 4)
        );
        let _ = writeln!(md, "#### {point_text}\n");
        let _ = writeln!(
            md,
            "Base: d = {} mm, m = {} mg, Kn = {} kN/mm, Δt = {} ns; identified {} (ζ = {} is \
             not used here: the band is that of the undamped lattice).\n",
            q.d,
            fmt_sig(q.mass, 4),
            fmt_sig(q.kn, 5),
            fmt_sig(p.dt * 1e3, 3),
            p.best
                .iter()
                .map(|(k, v)| format!("{k} = {}", fmt_sig(*v, 5)))
                .collect::<Vec<_>>()
                .join(", "),
            fmt_sig(p.zeta, 3)
        );
        let _ = writeln!(
            md,
            "- Static (long-wave) constants: c_P = {} km/s; c_S = {} km/s relaxed (k → 0 at this \
             finite I), {} km/s frozen (I → ∞); c_P/c_S = {} relaxed, {} frozen; static Poisson \
             ratio (Eq. 75 of them) ν = (1 − ξ)/(3 + ξ) = {} relaxed, (1 − 5ξ)/(3 + ξ) = {} frozen \
             — copper's 1.9304 would need ν = 0.463 (2-D).",
            fmt_sig(cp, 4),
            fmt_sig(csr, 4),
            fmt_sig(csf, 4),
            fmt_sig(cp / csr, 4),
            fmt_sig(cp / csf, 4),
            fmt_sig(nu_r, 4),
            fmt_sig(nu_f, 4)
        );
        let ends: Vec<String> = band
            .iter()
            .map(|b| {
                format!(
                    "{} MHz {}",
                    fmt_sig(b.s_end_mhz, 4),
                    dir_text(b.direction_deg)
                )
            })
            .collect();
        let _ = writeln!(
            md,
            "- Stop band: the lower S branch ends at {} (Bloch), the band reaches up to \
             Ω_r/2π = {} MHz; the continuum's estimate of the branch end, \
             Ω_r√((1+ξ)/(1+3ξ))/2π = {} MHz, is higher. The 2 MHz Ricker's spectrum \
             reaches into it.",
            ends.join(", "),
            fmt_sig(omega_r_mhz, 4),
            fmt_sig(omega_c_mhz, 4)
        );
        let at2 = freqs.iter().position(|&f| f == 2.0);
        if let Some(i2) = at2 {
            if let (Some(r0), Some(r30)) = (band[0].exact[i2], band[1].exact[i2]) {
                let nu2 = poisson_from_ratio(r0).map_err(err)?;
                let _ = writeln!(
                    md,
                    "- At 2 MHz the exact ratio is {} along a bond and {} at 30° ({} % higher); \
                     Eq. 75 of the 2 MHz ratio gives {} — not a material constant (the static \
                     value is {}).\n",
                    fmt_sig(r0, 5),
                    fmt_sig(r30, 5),
                    fmt_sig(100.0 * (r30 / r0 - 1.0), 2),
                    fmt_sig(nu2, 3),
                    fmt_sig(nu_r, 3)
                );
                rows.push(ReportRow {
                    id: format!("calib_eq75_nu_2mhz_{sid}"),
                    quantity: format!(
                        "Eq. 75 of the exact 2 MHz c_P/c_S along a bond ({}): a near-resonance \
                         value, not a material constant",
                        p.label()
                    ),
                    paper: "0.463 (Eq. 75 of 1.93)".into(),
                    paper_value: Some(0.463),
                    ours: nu2,
                    unit: String::new(),
                    tolerance: 1e-9,
                    cause: format!(
                        "The calibration matched the ratio at 2 MHz, {} % below the lattice's S \
                         branch end; the static (long-wave) Poisson ratio of the same lattice is \
                         {}.",
                        fmt_sig(100.0 * (1.0 - 2.0 / band[0].s_end_mhz), 2),
                        fmt_sig(nu_r, 4)
                    ),
                });
            }
        }
        let _ = writeln!(
            md,
            "| f (MHz) | Bloch 0° | leapfrog 0° | simulated 0° | Bloch 30° | leapfrog 30° | simulated 30° |\n\
             |---|---|---|---|---|---|---|"
        );
        let cell = |v: Option<f64>| v.map_or("stop band".to_string(), |x| fmt_sig(x, 5));
        let sim_cell = |b: &DirectionBand, f: f64| -> String {
            match b.simulated.iter().find(|(g, _)| *g == f) {
                Some((_, SimPoint::Ratio { ratio, .. })) => fmt_sig(*ratio, 5),
                Some((_, SimPoint::None(_))) => "—¹".into(),
                None => "not run".into(),
            }
        };
        for (i, &f) in freqs.iter().enumerate() {
            let _ = writeln!(
                md,
                "| {} | {} | {} | {} | {} | {} | {} |",
                fmt_sig(f, 3),
                cell(band[0].exact[i]),
                cell(band[0].leapfrog[i]),
                sim_cell(&band[0], f),
                cell(band[1].exact[i]),
                cell(band[1].leapfrog[i]),
                sim_cell(&band[1], f)
            );
        }
        md.push('\n');
        let mut notes = Vec::new();
        for b in band {
            for (f, s) in &b.simulated {
                if let SimPoint::None(why) = s {
                    notes.push(format!(
                        "{} MHz, {}: {why}",
                        fmt_sig(*f, 3),
                        dir_text(b.direction_deg)
                    ));
                }
            }
        }
        if !notes.is_empty() {
            let _ = writeln!(md, "¹ No simulated point: {}.\n", notes.join("; "));
        }
        // Above Ω_r the Bloch ratio is the upper (rotational) branch's.
        let _ = writeln!(
            md,
            "Above Ω_r the Bloch S speed is the upper branch's (it comes down from infinite phase \
             speed at Ω_r), so the ratio there is far below the lower branch's.\n"
        );

        // CSV and rows.
        let mut max_dev = [0.0f64; 2];
        for (j, b) in band.iter().enumerate() {
            for (i, &f) in freqs.iter().enumerate() {
                let sim = b.simulated.iter().find(|(g, _)| *g == f).map(|(_, s)| s);
                let (rs, cps, css, note) = match sim {
                    Some(SimPoint::Ratio { ratio, c_p, c_s }) => {
                        if let Some(l) = b.leapfrog[i] {
                            max_dev[j] = max_dev[j].max((ratio / l - 1.0).abs());
                        }
                        (Some(*ratio), Some(*c_p), Some(*c_s), String::new())
                    }
                    Some(SimPoint::None(w)) => (None, None, None, w.clone()),
                    None => (None, None, None, "not simulated at this scale".into()),
                };
                let _ = writeln!(
                    csv,
                    "{sid},{:?},{f:?},{},{},{},{},{},\"{}\"",
                    b.direction_deg,
                    opt(b.exact[i]),
                    opt(b.leapfrog[i]),
                    opt(rs),
                    opt(cps),
                    opt(css),
                    note.replace('"', "'")
                );
                if let Some(r) = b.exact[i] {
                    rows.push(ReportRow {
                        id: format!("calib_band_{sid}_{}_{}", dir_id(b.direction_deg), f_id(f)),
                        quantity: format!(
                            "c_P/c_S at {} MHz {}, exact Bloch, calibrated lattice ({})",
                            fmt_sig(f, 3),
                            dir_text(b.direction_deg),
                            p.label()
                        ),
                        paper: format!("{} (copper, matched at 2 MHz)", p.target),
                        paper_value: Some(p.target),
                        ours: r,
                        unit: String::new(),
                        tolerance: 1e-9,
                        cause: String::new(),
                    });
                }
            }
        }
        if let Some(i2) = at2 {
            if let (Some(e), Some(l)) = (band[0].exact[i2], band[0].leapfrog[i2]) {
                rows.push(ReportRow {
                    id: format!("calib_band_{sid}_0deg_2_00mhz_leapfrog"),
                    quantity: format!(
                        "c_P/c_S at 2 MHz along a bond, leapfrog Bloch at Δt = {} ns, calibrated \
                         lattice ({})",
                        fmt_sig(p.dt * 1e3, 3),
                        p.label()
                    ),
                    paper: format!("{} (copper, matched at 2 MHz)", p.target),
                    paper_value: Some(p.target),
                    ours: l,
                    unit: String::new(),
                    tolerance: 1e-9,
                    cause: format!(
                        "The time step moves the 2 MHz ratio by {} % from the exact {}: the \
                         simulation the calibration ran is the leapfrog lattice.",
                        fmt_sig(100.0 * (l / e - 1.0), 3),
                        fmt_sig(e, 5)
                    ),
                });
            }
        }
        for (j, b) in band.iter().enumerate() {
            let n = b
                .simulated
                .iter()
                .filter(|(_, s)| matches!(s, SimPoint::Ratio { .. }))
                .count();
            if n > 0 {
                rows.push(ReportRow {
                    id: format!("calib_band_sim_dev_{sid}_{}", dir_id(b.direction_deg)),
                    quantity: format!(
                        "Max |simulated c_P/c_S ÷ leapfrog Bloch − 1| {} over {n} frequencies ({})",
                        dir_text(b.direction_deg),
                        p.label()
                    ),
                    paper: "—".into(),
                    paper_value: None,
                    ours: max_dev[j],
                    unit: String::new(),
                    tolerance: 1e-9,
                    cause: String::new(),
                });
            }
        }
        let static_row = |id: String,
                          quantity: String,
                          ours: f64,
                          unit: &str,
                          paper: &str,
                          pv: Option<f64>,
                          cause: String| ReportRow {
            id,
            quantity,
            paper: paper.into(),
            paper_value: pv,
            ours,
            unit: unit.into(),
            tolerance: 1e-12,
            cause,
        };
        rows.push(static_row(
            format!("calib_static_poisson_{sid}"),
            format!("Static (long-wave) Poisson ratio of the calibrated lattice, rotation relaxed, (1 − ξ)/(3 + ξ) ({})", p.label()),
            nu_r,
            "",
            "0.463 (Eq. 75 of 1.93)",
            Some(0.463),
            format!(
                "The k → 0 limit at the identified finite I: c_P/c_S = {}. The calibrated lattice does \
                 not have copper's Poisson ratio; its 2 MHz ratio is a near-resonance value.",
                fmt_sig(cp / csr, 4)
            ),
        ));
        rows.push(static_row(
            format!("calib_static_poisson_frozen_{sid}"),
            format!("Static (long-wave) Poisson ratio of the calibrated springs with the rotation frozen (I → ∞), (1 − 5ξ)/(3 + ξ) ({})", p.label()),
            nu_f,
            "",
            "—",
            None,
            String::new(),
        ));
        for (id, q, v) in [
            ("cp", "c_P", cp),
            ("cs_relaxed", "c_S, rotation relaxed", csr),
            ("cs_frozen", "c_S, rotation frozen (I → ∞)", csf),
        ] {
            rows.push(static_row(
                format!("calib_static_{id}_{sid}"),
                format!(
                    "Static (long-wave) {q} of the calibrated lattice ({})",
                    p.label()
                ),
                v,
                "km/s",
                "—",
                None,
                String::new(),
            ));
        }
        for b in band {
            rows.push(ReportRow {
                id: format!("calib_stopband_start_{sid}_{}", dir_id(b.direction_deg)),
                quantity: format!(
                    "End of the lower S branch {} (Bloch), calibrated lattice ({})",
                    dir_text(b.direction_deg),
                    p.label()
                ),
                paper: "—".into(),
                paper_value: None,
                ours: b.s_end_mhz,
                unit: "MHz".into(),
                tolerance: 1e-9,
                cause: String::new(),
            });
        }
        rows.push(static_row(
            format!("calib_stopband_end_{sid}"),
            format!(
                "Top of the S stop band, Ω_r/2π, calibrated lattice ({})",
                p.label()
            ),
            omega_r_mhz,
            "MHz",
            "—",
            None,
            String::new(),
        ));
        rows.push(static_row(
            format!("calib_omega_c_continuum_{sid}"),
            format!("Continuum estimate of the S branch end, Ω_r√((1+ξ)/(1+3ξ))/2π, calibrated lattice ({})", p.label()),
            omega_c_mhz,
            "MHz",
            "—",
            None,
            format!(
                "Long-wave theory; the lattice's branch ends lower ({} MHz along a bond, Bloch), \
                 because the S branch also softens with kd.",
                fmt_sig(band[0].s_end_mhz, 4)
            ),
        ));

        // Figure panel.
        let mut plot = LinePlot::new(
            format!(
                "({}) {}: ξ = {}, I = {}·I⁰",
                ["a", "b"][fig.panels.len().min(1)],
                p.label(),
                fmt_sig(p.xi(), 4),
                fmt_sig(p.i_ratio(), 4)
            ),
            Axis::linear("Frequency f (MHz)").range(0.0, 3.0),
            Axis::linear("c_P/c_S").range(1.3, 2.6),
        );
        let styles = [LineStyle::Solid, LineStyle::Dashed];
        for (j, b) in band.iter().enumerate() {
            plot = plot
                .series(
                    Series::new(format!("Bloch {}°", b.direction_deg), b.curve_exact.clone())
                        .color(PALETTE[2 * j])
                        .line(styles[j]),
                )
                .series(
                    Series::new(
                        format!(
                            "leapfrog Bloch {}° (Δt = {} ns)",
                            b.direction_deg,
                            fmt_sig(p.dt * 1e3, 3)
                        ),
                        b.curve_leapfrog.clone(),
                    )
                    .color(PALETTE[2 * j + 1])
                    .line(LineStyle::Dotted),
                );
            let sim: Vec<(f64, f64)> = b
                .simulated
                .iter()
                .filter_map(|(f, s)| match s {
                    SimPoint::Ratio { ratio, .. } => Some((*f, *ratio)),
                    SimPoint::None(_) => None,
                })
                .collect();
            if !sim.is_empty() {
                plot = plot.series(
                    Series::new(format!("simulated {}°", b.direction_deg), sim)
                        .color(PALETTE[2 * j])
                        .line(LineStyle::None)
                        .marker([Marker::Circle, Marker::Square][j]),
                );
            }
        }
        plot = plot
            .ref_line(RefLine::horizontal(p.target).label(format!("copper {}", p.target)))
            .ref_line(
                RefLine::horizontal(cp / csr)
                    .label(format!("static (relaxed) {}", fmt_sig(cp / csr, 4))),
            )
            .ref_line(RefLine::vertical(band[0].s_end_mhz).label(format!(
                "S branch end {} MHz",
                fmt_sig(band[0].s_end_mhz, 3)
            )))
            .ref_line(
                RefLine::vertical(omega_r_mhz)
                    .label(format!("Ω_r {} MHz", fmt_sig(omega_r_mhz, 3))),
            )
            .legend(LegendPosition::UpperLeft);
        fig = fig.panel(plot);
    }
    let figures = if fig.panels.is_empty() {
        Vec::new()
    } else {
        let n = fig.panels.len();
        vec![NamedFigure {
            name: "calib_band".into(),
            figure: fig,
            width: 700 * n as u32,
            height: 600,
        }]
    };
    let _ = writeln!(
        md,
        "{}Data: `calib_band.csv` (per point, direction and frequency: exact, leapfrog and simulated \
         ratios, and why a point is missing).",
        if figures.is_empty() {
            String::new()
        } else {
            "![calib_band](calib_band.png)\n\n".to_string()
        }
    );
    Ok(StudyOutput {
        tables: vec![Table {
            name: "calib_band".into(),
            csv,
        }],
        figures,
        rows,
        markdown: md,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The Dakota run's best point on copper.toml (d = 0.08 mm, m = 49.72 mg, Kn = 77.89 GPa·m):
    /// ξ = 0.10807433018, I = 0.55757538701 mg·mm² (results/calibration/dakota.json).
    fn dakota_point() -> LatticeParams {
        let xi = 0.10807433018;
        LatticeParams {
            d: 0.08,
            mass: 49.72,
            inertia: 0.55757538701,
            kn: 77_890.0,
            ks: xi * 77_890.0,
        }
    }

    /// The ratio at the Dakota point at 2 MHz along a bond: 1.9287 exact and 1.9277 with the
    /// 10 ns step, as an independent Bloch computation found (issue 14); 0.8 % higher at 30°.
    #[test]
    fn dakota_point_ratio_at_2_mhz() {
        let p = dakota_point();
        let exact = bloch_ratio(p, 0.0, 2.0, None).unwrap();
        let leap = bloch_ratio(p, 0.0, 2.0, Some(0.01)).unwrap();
        eprintln!("exact {exact} leapfrog {leap}");
        // Quoted to four decimals there: agreement to 1e-4.
        assert!((exact - 1.9287).abs() < 1e-4, "{exact}");
        assert!((leap - 1.9277).abs() < 1e-4, "{leap}");
        assert!(leap < exact);
        let at30 = bloch_ratio(p, 30f64.to_radians(), 2.0, None).unwrap();
        assert!((at30 / exact - 1.008).abs() < 1e-3, "{at30}");
        // Low frequency: the static (relaxed) ratio √((3+ξ)/(1+ξ)).
        let low = bloch_ratio(p, 0.0, 0.01, None).unwrap();
        let stat = ((3.0 + p.xi()) / (1.0 + p.xi())).sqrt();
        assert!((low / stat - 1.0).abs() < 1e-5, "{low} {stat}");
    }

    /// The stop band at the Dakota point: the lattice's lower S branch ends at about 2.27 MHz
    /// along a bond, below the continuum's 2.48 MHz, and the band reaches up to Ω_r ≈ 2.71 MHz;
    /// no S below Ω_r above the branch end, an S just below it.
    #[test]
    fn dakota_point_stop_band_edges() {
        let p = dakota_point();
        let br = Branches::new(p, 0.0);
        let end = br.cutoff(Wave::S) / TWO_PI;
        let lw = LatticeLongWave::new(p.kn, p.ks, p.mass, p.d, p.inertia).unwrap();
        let (wc, wr) = (lw.omega_c() / TWO_PI, p.omega_r() / TWO_PI);
        eprintln!("end {end} continuum {wc} Ω_r {wr}");
        assert!((end - 2.27).abs() < 0.01, "{end}");
        assert!((wc - 2.48).abs() < 0.01, "{wc}");
        assert!((wr - 2.71).abs() < 0.01, "{wr}");
        assert!(end < wc && wc < wr);
        assert!(br.k_of(Wave::S, TWO_PI * end * 0.999).is_some());
        assert!(br.k_of(Wave::S, TWO_PI * end * 1.001).is_none());
        for f in [end * 1.001, 0.5 * (end + wr), wr * 0.999] {
            assert!(bloch_ratio(p, 0.0, f, None).is_none(), "S at {f} MHz");
        }
        // Above Ω_r the upper branch carries S again.
        assert!(bloch_ratio(p, 0.0, wr * 1.05, None).is_some());
    }

    #[test]
    fn report_ids() {
        assert_eq!(f_id(2.0), "2_00mhz");
        assert_eq!(f_id(0.25), "0_25mhz");
        assert_eq!(dir_id(30.0), "30deg");
    }
}

#[cfg(test)]
mod input_tests {
    use super::*;
    use crate::reproduce::history::TextFile;

    fn input(summary: Option<&str>) -> HistoryInput {
        HistoryInput {
            deck: TextFile {
                name: "ci_copper_nl2sol.in".into(),
                text: include_str!("../../dakota/ci_copper_nl2sol.in").into(),
            },
            reference_inertia: None,
            runs: vec![SolverRun {
                solver: Solver::Builtin,
                tabular: TextFile {
                    name: "builtin.dat".into(),
                    text: String::new(),
                },
                summary: summary.map(|t| TextFile {
                    name: "builtin.json".into(),
                    text: t.into(),
                }),
                log: None,
            }],
            dakota_absent: Some("Dakota not installed".into()),
            base_config: Some(TextFile {
                name: "ci_copper.toml".into(),
                text: include_str!("../../dakota/ci_copper.toml").into(),
            }),
        }
    }

    /// A run without a summary, and an absent Dakota, are skipped with the reason; nothing is
    /// computed for them.
    #[test]
    fn missing_runs_are_skipped_and_said() {
        let out = study(&input(None), Scale::Quick).unwrap();
        assert!(out.rows.is_empty() && out.figures.is_empty());
        assert!(out
            .markdown
            .contains("**builtin**: not computed: no summary JSON"));
        assert!(out
            .markdown
            .contains("**dakota**: not computed: Dakota not installed"));
    }

    /// A malformed summary is bad input naming the file; a descriptor the base configuration
    /// does not map is a skipped point.
    #[test]
    fn bad_summaries() {
        let e = study(&input(Some("{")), Scale::Quick).unwrap_err();
        assert!(
            matches!(&e, ReproduceError::Input { file, .. } if file == "builtin.json"),
            "{e}"
        );
        let odd = r#"{"best_parameters": [{"descriptor": "kappa", "value": 1.0}]}"#;
        let out = study(&input(Some(odd)), Scale::Quick).unwrap();
        assert!(
            out.markdown.contains("descriptor `kappa` is not in"),
            "{}",
            out.markdown
        );
    }
}
