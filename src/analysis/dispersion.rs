//! The dispersion study of the paper's Sec. 5: phase velocities of P and S against
//! frequency, ω against k, the Eq. 32 fit, and the comparison with the exact lattice
//! (Bloch) and the modified couple stress theory (MCST).
//!
//! # Runs
//! One simulation per Ricker centre frequency f (MHz) of the base configuration, with
//! `source.wavelet = "ricker"`, `source.frequency = f`, `source.period = 1/f` and
//! `source.delay = 1/f` (centre at t_c = 1.5/f, so u(0) ≈ 1e-8·A0: a clean onset), and
//! `time.duration` raised, if needed, until the S window of the farthest receiver has
//! passed. The runs are independent and go in parallel (rayon); each writes its own result
//! slot, so the study is the same for any thread count.
//!
//! # Receivers and Bloch branches
//! The receivers are the base configuration's buried receivers (not on the free surface),
//! which must lie on one ray from the source (directions within 2°). Along the ray's
//! direction α the exact branches come from [`crate::bloch::LatticeParams::modes`] ([`Branches`]): P is the mode whose
//! displacement is most nearly parallel to k, S the lower of the other two. A branch is
//! followed from k = 0 to the Brillouin-zone edge along α,
//! k_edge = (2π/(√3 d))/cos δ, with δ (|δ| ≤ 30°) the angle from α to the nearest M
//! direction (30° + n·60°). Its largest ω on that path is the branch's cut-off; a
//! frequency at or above the S or P cut-off is refused. Lines along a lattice symmetry
//! direction (a bond, 0° + n·60°, or 30° + n·60°) have the ray and the wave vector
//! parallel at every k; elsewhere the finite-kd anisotropy makes them differ slightly.
//!
//! # Phase velocity (the measurement)
//! At each receiver at distance r the radial (P) or transverse (S) component about the
//! source is multiplied by a Tukey window: 1 within L = `window_periods`/f of the
//! predicted arrival t_a = t_c + r/v_g, a cos² taper over τ = `taper_periods`/f outside
//! that, 0 beyond; v_g = dω/dk is the Bloch group velocity at ω = 2πf (the window position
//! only; the phase is measured). Its Fourier coefficient at f,
//! X(r) = Σ_n x_n w_n e^{−iωt_n} dt, has arg X = φ₀ − k r for a wave travelling outwards.
//! The phases ψ = −arg X are unwrapped in order of distance, choosing the whole cycles so
//! that consecutive receivers differ by the nearest value to k_Bloch·Δr (right when the
//! true travel time between them is within half a period of the Bloch one), and
//! k = dψ/dr is the least-squares slope over the receivers, with its standard error;
//! c = ω/k, se(c) = ω se(k)/k². A receiver is used for a wave only where the P and S
//! windows do not overlap (t_a,P + L + τ ≤ t_a,S − L − τ) and |X| is at least 1e-6 of
//! Σ|x_n w_n|dt. The 2-D far field adds a constant −π/4 (absorbed in φ₀); its first
//! near-field correction shifts k by about 1/(8k²r₁r₂) relative, below 1e-3 for kr > 10.
//!
//! Comparison: k_Bloch(ω) on the semi-discrete lattice, and k_leapfrog(ω) of the time-stepped
//! lattice, whose mode of wave vector k oscillates at ω̃ with sin(ω̃Δt/2) = (Δt/2)Ω(k)
//! (docs/physics.md), i.e. k_leapfrog(ω) = k_Bloch((2/Δt) sin(ωΔt/2)).
//!
//! # Eq. 32 and MCST
//! The S points (k, ω) are fitted with ω² = k²c₀²(1 + l²k²) ([`fit_eq32`]), with σ_k the
//! standard errors of k when every point has one (else equal weights). A negative l² is
//! reported as such (the lattice's S branch softens: docs/physics.md). The MCST phase speed at
//! each ω is given for the fitted (c₀, l) when l² > 0, and for the relaxed long-wave c_S with
//! the comparison length `mcst_l_mm` (the paper's l = 71.32 µm by default; not a target).

use num_complex::Complex;
use serde::{Deserialize, Serialize};

use super::{wavelet_centre, AnalysisError, AnalysisInput};
pub use crate::bloch::{Branches, Wave};
use crate::error::{ConfigError, PhysicalFailure};
use crate::signal::{
    fit_eq32, linear_fit, rotate_to_ray, DispersionPoint, Eq32Fit, Eq32FitOptions,
};
use crate::sim::run::Traces;
use crate::theory::{CoupleStress, LatticeLongWave, RotationLimit};

const TWO_PI: f64 = 2.0 * std::f64::consts::PI;

/// Options of the study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DispersionOptions {
    /// Ricker centre frequencies (MHz, > 0, at least one, no repeats).
    pub freqs_mhz: Vec<f64>,
    /// Flat half-width L of the measurement window, in periods 1/f (> 0). Default 0.75: the
    /// Ricker envelope is down to 4% there and to 1e-3 at the end of the default taper.
    pub window_periods: f64,
    /// Cosine-taper length τ outside the flat part, in periods 1/f (≥ 0). Default 0.25.
    pub taper_periods: f64,
    /// Material length l of the MCST comparison curve (mm, ≥ 0). Default 0.07132 (paper).
    pub mcst_l_mm: f64,
    /// Options of the Eq. 32 fit.
    pub eq32: Eq32FitOptions,
}

impl Default for DispersionOptions {
    fn default() -> Self {
        DispersionOptions {
            freqs_mhz: Vec::new(),
            window_periods: 0.75,
            taper_periods: 0.25,
            mcst_l_mm: 0.07132,
            eq32: Eq32FitOptions::default(),
        }
    }
}

/// Errors of the study: bad input (frequencies, receivers, configuration) or a failed run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DispersionError {
    #[error(transparent)]
    Config(#[from] ConfigError),
    #[error("the frequency list is empty: give at least one Ricker centre frequency (MHz), e.g. --freqs-mhz 0.5,1,2")]
    NoFrequencies,
    #[error("frequency #{index} = {value} MHz: must be a finite number > 0")]
    BadFrequency { index: usize, value: f64 },
    #[error("frequency {value} MHz is listed twice")]
    RepeatedFrequency { value: f64 },
    #[error("frequency {f_mhz} MHz is at or above the lattice's {wave} cut-off {cutoff_mhz:.6} MHz (ω = {cutoff_rad_us:.6} rad/µs, the top of the {wave} branch along {direction_deg:.2}°; the other cut-off: {other_wave} {other_mhz:.6} MHz): allowed 0 < f < {limit_mhz:.6} MHz")]
    AboveCutoff {
        f_mhz: f64,
        wave: &'static str,
        cutoff_mhz: f64,
        cutoff_rad_us: f64,
        direction_deg: f64,
        other_wave: &'static str,
        other_mhz: f64,
        limit_mhz: f64,
    },
    #[error("the configuration has no source (source.enabled = false): nothing to measure")]
    NoSource,
    #[error("phase velocities at the source frequency need a Ricker source (source.wavelet = \"ricker\"): its centre frequency is the frequency measured")]
    NotRicker,
    #[error("the dispersion study needs at least 2 buried receivers on one ray from the source (receivers.points below the surface); found {found}")]
    TooFewReceivers { found: usize },
    #[error("the buried receivers must lie on one ray from the source: their directions span {spread_deg:.3}° (allowed ≤ 2°)")]
    NotOnOneRay { spread_deg: f64 },
    #[error("time.sample_interval = {sample_us} µs is too coarse for {f_mhz} MHz: allowed ≤ 1/(8f) = {limit_us} µs")]
    SampleIntervalTooCoarse {
        sample_us: f64,
        f_mhz: f64,
        limit_us: f64,
    },
    #[error("dispersion options: {0}")]
    Options(String),
    #[error("the run at {f_mhz} MHz failed: {failure}")]
    Run {
        f_mhz: f64,
        failure: PhysicalFailure,
    },
    #[error("analysis at {f_mhz} MHz: {error}")]
    Analysis { f_mhz: f64, error: AnalysisError },
}

impl DispersionError {
    /// True for errors caused by the input (frequencies, receivers, configuration), as opposed
    /// to a physical failure of a run.
    pub fn is_input(&self) -> bool {
        !matches!(
            self,
            DispersionError::Run { .. }
                | DispersionError::Analysis { .. }
                | DispersionError::Config(ConfigError::Unstable { .. })
        )
    }
}

/// Outcome of one phase-velocity measurement.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum MeasureStatus {
    /// k and c were measured.
    Measured,
    /// Fewer than two receivers have separated P and S windows and energy at f.
    TooFewReceivers,
    /// The unwrapped phase does not increase with distance (k ≤ 0).
    NonPositiveK,
}

/// Phase velocity of one wave at one frequency, with the exact lattice values.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WaveMeasurement {
    pub wave: Wave,
    pub status: MeasureStatus,
    /// Receivers used (ids, in order of distance).
    pub receivers: Vec<String>,
    /// Their distances (mm) and unwrapped phases ψ = −arg X (rad).
    pub distances_mm: Vec<f64>,
    pub phases_rad: Vec<f64>,
    /// Measured wave number (1/mm) and its standard error (`None` with two receivers).
    pub k_per_mm: Option<f64>,
    pub se_k_per_mm: Option<f64>,
    /// Measured phase velocity ω/k (km/s) and its standard error.
    pub c_km_s: Option<f64>,
    pub se_c_km_s: Option<f64>,
    /// Bloch wave number and phase velocity at ω (semi-discrete lattice).
    pub k_bloch_per_mm: f64,
    pub c_bloch_km_s: f64,
    /// The same for the leapfrog-discretised lattice at the run's Δt (`None` above its cut-off).
    pub k_leapfrog_per_mm: Option<f64>,
    pub c_leapfrog_km_s: Option<f64>,
    /// Bloch group velocity dω/dk at ω (km/s), used to place the windows.
    pub group_velocity_km_s: f64,
    /// c/c_Bloch − 1 and c/c_leapfrog − 1.
    pub rel_diff_bloch: Option<f64>,
    pub rel_diff_leapfrog: Option<f64>,
}

/// Results at one frequency.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FrequencyResult {
    /// Ricker centre frequency (MHz) and ω = 2πf (rad/µs).
    pub f_mhz: f64,
    pub omega_rad_us: f64,
    /// Time step (µs) and run duration (µs).
    pub dt_us: f64,
    pub duration_us: f64,
    /// k d of the S wave (Bloch) at this frequency.
    pub kd_s: f64,
    pub p: WaveMeasurement,
    pub s: WaveMeasurement,
    /// MCST S phase speed (km/s) with the fitted (c₀, l), when l² > 0.
    pub c_s_mcst_fit_km_s: Option<f64>,
    /// MCST S phase speed (km/s) with c₀ = relaxed long-wave c_S and l = `mcst_l_mm`.
    pub c_s_mcst_reference_km_s: Option<f64>,
}

/// The Eq. 32 fit of the S points, or why there is none.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "status", rename_all = "snake_case")]
pub enum Eq32Outcome {
    Fitted(Eq32Fit),
    NoFit { reason: String },
}

/// One point of the comparison curves along the receiver direction.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CurvePoint {
    pub k_per_mm: f64,
    /// Bloch P and S branches (rad/µs).
    pub omega_p_bloch: f64,
    pub omega_s_bloch: f64,
    /// Long-wave (non-dispersive) c_S k (rad/µs).
    pub omega_s_long_wave: f64,
    /// MCST ω(k) with the fitted (c₀, l) (when l² > 0) and with the reference l (rad/µs).
    pub omega_s_mcst_fit: Option<f64>,
    pub omega_s_mcst_reference: Option<f64>,
}

/// The whole study.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DispersionStudy {
    /// Direction of the receiver ray (degrees from +x).
    pub direction_deg: f64,
    /// Zone-edge wave number along it (1/mm).
    pub k_edge_per_mm: f64,
    /// Cut-off frequencies of the P and S branches along it (MHz).
    pub cutoff_p_mhz: f64,
    pub cutoff_s_mhz: f64,
    /// Long-wave speeds (km/s).
    pub c_p_long_wave: f64,
    pub c_s_relaxed: f64,
    pub c_s_frozen: f64,
    /// The lattice spacing d (mm).
    pub spacing_mm: f64,
    /// Buried receivers (ids and distances, mm).
    pub receivers: Vec<(String, f64)>,
    pub frequencies: Vec<FrequencyResult>,
    pub eq32_s: Eq32Outcome,
    /// The reference MCST length (mm).
    pub mcst_l_mm: f64,
    pub options: DispersionOptions,
    pub curves: Vec<CurvePoint>,
}

/// A receiver of the ray: (index in the setup, id, distance from the source (mm)).
type RayReceiver = (usize, String, f64);

/// The buried receivers of a setup, by distance, and the ray's direction (rad).
fn line_receivers(setup: &AnalysisInput) -> Result<(Vec<RayReceiver>, f64), DispersionError> {
    let src = setup.source.ok_or(DispersionError::NoSource)?;
    let (sx, sy) = setup.lattice.position(src.node);
    let surface_row = setup.lattice.surface_row.map(|r| r as isize);
    let mut out = Vec::new();
    let mut dirs = Vec::new();
    for (i, rec) in setup.receivers.iter().enumerate() {
        let on_surface = surface_row.is_some_and(|row| setup.lattice.coords(rec.node).1 == row);
        let (dx, dy) = (rec.position.0 - sx, rec.position.1 - sy);
        let r = dx.hypot(dy);
        if on_surface || r.is_nan() || r <= 0.0 {
            continue;
        }
        out.push((i, rec.id.clone(), r));
        dirs.push(dy.atan2(dx));
    }
    if out.len() < 2 {
        return Err(DispersionError::TooFewReceivers { found: out.len() });
    }
    // Mean direction from the summed unit vectors; spread as the largest deviation from it.
    let (cx, cy) = dirs
        .iter()
        .fold((0.0, 0.0), |(a, b), t| (a + t.cos(), b + t.sin()));
    let mean = cy.atan2(cx);
    let spread = dirs
        .iter()
        .map(|t| (t - mean + std::f64::consts::PI).rem_euclid(TWO_PI) - std::f64::consts::PI)
        .map(f64::abs)
        .fold(0.0, f64::max);
    if spread.to_degrees() > 2.0 {
        return Err(DispersionError::NotOnOneRay {
            spread_deg: 2.0 * spread.to_degrees(),
        });
    }
    out.sort_by(|a, b| a.2.total_cmp(&b.2));
    Ok((out, mean))
}

/// Window value at time `t`: 1 on the flat part [a, b], a cos² taper of length `tau` on
/// either side, 0 beyond (a Tukey window when centred).
fn window(t: f64, a: f64, b: f64, tau: f64) -> f64 {
    let d = if t < a {
        a - t
    } else if t > b {
        t - b
    } else {
        return 1.0;
    };
    if tau > 0.0 && d < tau {
        (0.5 * std::f64::consts::PI * d / tau).cos().powi(2)
    } else {
        0.0
    }
}

/// Windowed Fourier coefficient Σ x_n w(t_n) e^{−iωt_n} dt (flat part [a, b], taper `tau`)
/// and the bound Σ|x_n w_n| dt.
fn windowed_coefficient(
    x: &[f64],
    times: &[f64],
    dt: f64,
    omega: f64,
    (a, b): (f64, f64),
    tau: f64,
) -> (Complex<f64>, f64) {
    let mut s = Complex::new(0.0, 0.0);
    let mut bound = 0.0;
    for (v, t) in x.iter().zip(times) {
        let w = window(*t, a, b, tau);
        if w == 0.0 {
            continue;
        }
        let (sin, cos) = (-omega * t).sin_cos();
        s += Complex::new(cos, sin) * (v * w);
        bound += (v * w).abs();
    }
    (s * dt, bound * dt)
}

struct Plan<'a> {
    setup: AnalysisInput<'a>,
    receivers: Vec<RayReceiver>,
    branches: Branches,
    c_s_relaxed: f64,
    c_p: f64,
    c_s_frozen: f64,
}

/// Everything known at one frequency before its run.
struct FreqPlan {
    f: f64,
    omega: f64,
    /// Window half-width and taper (µs) of P and of S.
    l: f64,
    tau: f64,
    l_s: f64,
    tau_s: f64,
    k_p: f64,
    k_s: f64,
    vg_p: f64,
    vg_s: f64,
    duration: f64,
}

/// One run of the study: a Ricker source of centre frequency `f_mhz` with period and delay
/// 1/f (module docs), for `duration_us`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RickerRun {
    pub f_mhz: f64,
    pub period_us: f64,
    pub delay_us: f64,
    pub duration_us: f64,
}

/// The study before its runs: the base run's ray, branches and speeds, and per frequency the
/// run to make ([`StudyPlan::runs`]). Whoever runs them (the configuration layer, which
/// turns a [`RickerRun`] into overrides of the base) hands each run's traces to
/// [`StudyPlan::measure`] and all results to [`StudyPlan::finish`].
pub struct StudyPlan<'a> {
    plan: Plan<'a>,
    freqs: Vec<FreqPlan>,
    options: DispersionOptions,
}

impl<'a> StudyPlan<'a> {
    /// Check the options and plan the study on the base run `base`.
    pub fn new(
        base: impl Into<AnalysisInput<'a>>,
        options: &DispersionOptions,
    ) -> Result<StudyPlan<'a>, DispersionError> {
        options.check()?;
        let plan = plan_for(base.into())?;
        let freqs = plan_frequencies(&plan, options)?;
        Ok(StudyPlan {
            plan,
            freqs,
            options: options.clone(),
        })
    }

    /// The runs, one per frequency, in the order of the options.
    pub fn runs(&self) -> Vec<RickerRun> {
        self.freqs
            .iter()
            .map(|fp| RickerRun {
                f_mhz: fp.f,
                period_us: 1.0 / fp.f,
                delay_us: 1.0 / fp.f,
                duration_us: fp.duration,
            })
            .collect()
    }

    /// Measure run `k` (of [`StudyPlan::runs`]) from its setup and traces.
    pub fn measure<'b>(
        &self,
        k: usize,
        run: impl Into<AnalysisInput<'b>>,
        traces: &Traces,
    ) -> Result<FrequencyResult, DispersionError> {
        measure(
            &self.plan,
            &self.freqs[k],
            &run.into(),
            traces,
            &self.options,
            Separation::Time,
        )
    }

    /// The study from the results of every run, in order.
    pub fn finish(self, frequencies: Vec<FrequencyResult>) -> DispersionStudy {
        finish(self.plan, frequencies, &self.options)
    }
}

/// A progress line for a finished frequency.
pub fn progress_line(res: &FrequencyResult, done: usize, total: usize) -> String {
    format!(
        "dispersion: {} MHz done ({done}/{total}): c_P = {}, c_S = {} km/s",
        res.f_mhz,
        fmt_opt(res.p.c_km_s),
        fmt_opt(res.s.c_km_s)
    )
}

fn fmt_opt(v: Option<f64>) -> String {
    v.map(|x| format!("{x:.5}"))
        .unwrap_or_else(|| "none".into())
}

impl DispersionOptions {
    /// Check the frequencies and the window and MCST options.
    pub fn check(&self) -> Result<(), DispersionError> {
        if self.freqs_mhz.is_empty() {
            return Err(DispersionError::NoFrequencies);
        }
        for (index, &value) in self.freqs_mhz.iter().enumerate() {
            if !(value.is_finite() && value > 0.0) {
                return Err(DispersionError::BadFrequency {
                    index: index + 1,
                    value,
                });
            }
            if self.freqs_mhz[..index].contains(&value) {
                return Err(DispersionError::RepeatedFrequency { value });
            }
        }
        let bad = |k: &str, v: f64, allowed: &str| {
            Err(DispersionError::Options(format!("{k} = {v}: {allowed}")))
        };
        if !(self.window_periods.is_finite() && self.window_periods > 0.0) {
            return bad("window_periods", self.window_periods, "must be > 0");
        }
        if !(self.taper_periods.is_finite() && self.taper_periods >= 0.0) {
            return bad("taper_periods", self.taper_periods, "must be ≥ 0");
        }
        if !(self.mcst_l_mm.is_finite() && self.mcst_l_mm >= 0.0) {
            return bad("mcst_l_mm", self.mcst_l_mm, "must be ≥ 0 (mm)");
        }
        Ok(())
    }
}

/// The receivers, branches and long-wave speeds of a validated setup.
fn plan_for(setup: AnalysisInput<'_>) -> Result<Plan<'_>, DispersionError> {
    let (receivers, angle) = line_receivers(&setup)?;
    let branches = Branches::new(setup.params, angle);
    let p = &setup.params;
    let lw = LatticeLongWave::new(p.kn, p.ks, p.mass, p.d, p.inertia).map_err(|e| {
        DispersionError::Analysis {
            f_mhz: 0.0,
            error: AnalysisError::Signal(e.into()),
        }
    })?;
    Ok(Plan {
        receivers,
        branches,
        c_s_relaxed: lw.cs(RotationLimit::Relaxed),
        c_p: lw.cp(),
        c_s_frozen: lw.cs(RotationLimit::Frozen),
        setup,
    })
}

fn plan_frequencies(
    plan: &Plan,
    options: &DispersionOptions,
) -> Result<Vec<FreqPlan>, DispersionError> {
    let sample_us = plan.setup.sample_interval;
    let r_max = plan.receivers.iter().map(|r| r.2).fold(0.0, f64::max);
    let mut out = Vec::with_capacity(options.freqs_mhz.len());
    for &f in &options.freqs_mhz {
        let mut fp = freq_plan(plan, f, options.window_periods, options.taper_periods)?;
        let tc = 1.5 / f;
        // The S window of the farthest receiver must have passed (group velocity floored
        // at a tenth of c_S so that a flat branch cannot ask for an endless run).
        let vg_floor = fp.vg_s.max(0.1 * plan.c_s_relaxed);
        let needed = tc + r_max / vg_floor + fp.l_s + fp.tau_s + 2.0 * sample_us;
        fp.duration = plan.setup.duration.max(needed);
        out.push(fp);
    }
    Ok(out)
}

/// Wave numbers, group velocities and windows at one frequency `f` (MHz); the run's duration
/// and overrides are left to the caller.
fn freq_plan(
    plan: &Plan,
    f: f64,
    window_periods: f64,
    taper_periods: f64,
) -> Result<FreqPlan, DispersionError> {
    let b = &plan.branches;
    let (top_p, top_s) = (b.cutoff(Wave::P), b.cutoff(Wave::S));
    let (fc_p, fc_s) = (top_p / TWO_PI, top_s / TWO_PI);
    let direction_deg = b.angle.to_degrees();
    let sample_us = plan.setup.sample_interval;
    let omega = TWO_PI * f;
    let above = |wave: &'static str, cutoff: f64, other: &'static str, other_f: f64| {
        DispersionError::AboveCutoff {
            f_mhz: f,
            wave,
            cutoff_mhz: cutoff,
            cutoff_rad_us: cutoff * TWO_PI,
            direction_deg,
            other_wave: other,
            other_mhz: other_f,
            limit_mhz: fc_p.min(fc_s),
        }
    };
    let k_s = b
        .k_of(Wave::S, omega)
        .ok_or_else(|| above("S", fc_s, "P", fc_p))?;
    let k_p = b
        .k_of(Wave::P, omega)
        .ok_or_else(|| above("P", fc_p, "S", fc_s))?;
    let limit = 1.0 / (8.0 * f);
    if sample_us > limit * (1.0 + 1e-12) {
        return Err(DispersionError::SampleIntervalTooCoarse {
            sample_us,
            f_mhz: f,
            limit_us: limit,
        });
    }
    Ok(FreqPlan {
        f,
        omega,
        l: window_periods / f,
        tau: taper_periods / f,
        l_s: window_periods / f,
        tau_s: taper_periods / f,
        k_p,
        k_s,
        vg_p: b.group_velocity(Wave::P, k_p),
        vg_s: b.group_velocity(Wave::S, k_s),
        duration: plan.setup.duration,
    })
}

/// Windows of [`phase_at_source_frequency`] (periods of the source frequency).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhaseWindows {
    pub p_window_periods: f64,
    pub p_taper_periods: f64,
    pub s_window_periods: f64,
    pub s_taper_periods: f64,
}

/// How a receiver's P and S are told apart.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Separation {
    /// By time: a receiver is used only where the P and S windows do not overlap.
    Time,
    /// By polarisation only: P on the radial, S on the transverse component (their far fields
    /// are orthogonal; the other wave's near field, O(1/kr), is not removed).
    Polarisation,
}

/// Phase velocities of P and S at the run's own Ricker centre frequency f, on its buried ray:
/// the measurement of the study (module docs) applied to one finished run, for the Dakota
/// driver's `*_phase*` responses (Table 1's speeds are "at a given frequency", Eq. 78).
///
/// P and S are told apart by polarisation, not by time: near the rotational resonance the
/// S group velocity at f changes several-fold with the inputs, so a time-separation rule
/// would change the receiver set (and jump the response) during a calibration. A receiver is
/// used for a wave when its whole window lies inside the record. The windows (flat
/// half-width and taper, in periods 1/f) are given per wave: P is hardly dispersive at f, so
/// a narrow window keeps the S near field out of it; the S packet near the resonance is
/// spread over several periods and needs a wide one.
pub fn phase_at_source_frequency<'a>(
    input: impl Into<AnalysisInput<'a>>,
    traces: &Traces,
    windows: &PhaseWindows,
) -> Result<FrequencyResult, DispersionError> {
    let setup = &input.into();
    let src = setup.source.ok_or(DispersionError::NoSource)?;
    let f = match src.wavelet {
        crate::sim::source::Wavelet::Ricker { frequency, .. } => frequency,
        crate::sim::source::Wavelet::Cosine { .. } => return Err(DispersionError::NotRicker),
    };
    let plan = plan_for(*setup)?;
    let mut fp = freq_plan(&plan, f, windows.p_window_periods, windows.p_taper_periods)?;
    fp.l_s = windows.s_window_periods / f;
    fp.tau_s = windows.s_taper_periods / f;
    let options = DispersionOptions {
        freqs_mhz: vec![f],
        window_periods: windows.p_window_periods,
        taper_periods: windows.p_taper_periods,
        ..DispersionOptions::default()
    };
    measure(
        &plan,
        &fp,
        setup,
        traces,
        &options,
        Separation::Polarisation,
    )
}

fn measure(
    plan: &Plan,
    fp: &FreqPlan,
    setup: &AnalysisInput,
    traces: &Traces,
    options: &DispersionOptions,
    separation: Separation,
) -> Result<FrequencyResult, DispersionError> {
    let aerr = |e: AnalysisError| DispersionError::Analysis {
        f_mhz: fp.f,
        error: e,
    };
    if traces.times.len() < 2 {
        return Err(aerr(AnalysisError::TooFewSamples(traces.times.len())));
    }
    let src = setup.source.ok_or(DispersionError::NoSource)?;
    let (sx, sy) = setup.lattice.position(src.node);
    let tc = wavelet_centre(&src.wavelet);
    let dt = traces.dt();
    let mut pol = Vec::with_capacity(plan.receivers.len());
    for (idx, id, _) in &plan.receivers {
        let Some(rec) = traces.receivers.get(*idx).filter(|r| &r.id == id) else {
            return Err(aerr(AnalysisError::Settings(format!(
                "receiver {id} is missing from the traces"
            ))));
        };
        let ux = traces.component(*idx, 0);
        let uy = traces.component(*idx, 1);
        pol.push(
            rotate_to_ray(&ux, &uy, [sx, sy], [rec.position.0, rec.position.1])
                .map_err(|e| aerr(e.into()))?,
        );
    }
    let separated: Vec<bool> = plan
        .receivers
        .iter()
        .map(|(_, _, r)| {
            let p_end = tc + r / fp.vg_p + fp.l + fp.tau;
            let s_start = tc + r / fp.vg_s - fp.l_s - fp.tau_s;
            separation == Separation::Polarisation || p_end <= s_start
        })
        .collect();
    let b = &plan.branches;
    let one = |wave: Wave, k_bloch: f64, vg: f64| -> WaveMeasurement {
        let mut ids: Vec<String> = Vec::new();
        let mut dist: Vec<f64> = Vec::new();
        let mut psi: Vec<f64> = Vec::new();
        for (j, (_, id, r)) in plan.receivers.iter().enumerate() {
            if !separated[j] {
                continue;
            }
            let x = match wave {
                Wave::P => &pol[j].radial,
                Wave::S => &pol[j].transverse,
            };
            let centre = tc + r / vg;
            let (span, tau) = match wave {
                Wave::P => ((centre - fp.l, centre + fp.l), fp.tau),
                Wave::S => ((centre - fp.l_s, centre + fp.l_s), fp.tau_s),
            };
            let (first, last) = (traces.times[0], traces.times[traces.times.len() - 1]);
            if span.0 - tau < first || span.1 + tau > last {
                continue;
            }
            let (c, bound) = windowed_coefficient(x, &traces.times, dt, fp.omega, span, tau);
            if !(bound > 0.0 && c.norm() >= 1e-6 * bound) {
                continue;
            }
            let wrapped = -c.arg();
            let value = match (dist.last(), psi.last()) {
                (Some(&r0), Some(&p0)) => {
                    let expected = p0 + k_bloch * (r - r0);
                    wrapped + TWO_PI * ((expected - wrapped) / TWO_PI).round()
                }
                _ => wrapped,
            };
            ids.push(id.clone());
            dist.push(*r);
            psi.push(value);
        }
        let omega_leap = 2.0 / setup.dt * (0.5 * fp.omega * setup.dt).sin();
        let k_leap = b.k_of(wave, omega_leap);
        let mut m = WaveMeasurement {
            wave,
            status: MeasureStatus::TooFewReceivers,
            receivers: ids,
            distances_mm: dist,
            phases_rad: psi,
            k_per_mm: None,
            se_k_per_mm: None,
            c_km_s: None,
            se_c_km_s: None,
            k_bloch_per_mm: k_bloch,
            c_bloch_km_s: fp.omega / k_bloch,
            k_leapfrog_per_mm: k_leap,
            c_leapfrog_km_s: k_leap.map(|k| fp.omega / k),
            group_velocity_km_s: vg,
            rel_diff_bloch: None,
            rel_diff_leapfrog: None,
        };
        if m.distances_mm.len() < 2 {
            return m;
        }
        let Ok(line) = linear_fit(&m.distances_mm, &m.phases_rad) else {
            return m;
        };
        let k = line.slope;
        if !(k.is_finite() && k > 0.0) {
            m.status = MeasureStatus::NonPositiveK;
            return m;
        }
        let c = fp.omega / k;
        m.status = MeasureStatus::Measured;
        m.k_per_mm = Some(k);
        m.se_k_per_mm = line.se_slope;
        m.c_km_s = Some(c);
        m.se_c_km_s = line.se_slope.map(|s| fp.omega * s / (k * k));
        m.rel_diff_bloch = Some(c / m.c_bloch_km_s - 1.0);
        m.rel_diff_leapfrog = m.c_leapfrog_km_s.map(|cl| c / cl - 1.0);
        m
    };
    let p = one(Wave::P, fp.k_p, fp.vg_p);
    let s = one(Wave::S, fp.k_s, fp.vg_s);
    let reference = CoupleStress::from_speeds(plan.c_p, plan.c_s_relaxed, options.mcst_l_mm)
        .ok()
        .map(|m| m.phase_velocity_at(fp.omega));
    Ok(FrequencyResult {
        f_mhz: fp.f,
        omega_rad_us: fp.omega,
        dt_us: setup.dt,
        duration_us: fp.duration,
        kd_s: fp.k_s * plan.setup.params.d,
        p,
        s,
        c_s_mcst_fit_km_s: None,
        c_s_mcst_reference_km_s: reference,
    })
}

/// The Eq. 32 fit of measured S points.
fn fit_s(frequencies: &[FrequencyResult], options: &Eq32FitOptions) -> Eq32Outcome {
    let measured: Vec<&FrequencyResult> = frequencies
        .iter()
        .filter(|f| f.s.k_per_mm.is_some())
        .collect();
    let all_se = measured
        .iter()
        .all(|f| f.s.se_k_per_mm.is_some_and(|s| s > 0.0));
    let points: Vec<DispersionPoint> = measured
        .iter()
        .filter_map(|f| {
            f.s.k_per_mm.map(|k| DispersionPoint {
                k_per_mm: k,
                omega_rad_us: f.omega_rad_us,
                sigma_k: if all_se {
                    f.s.se_k_per_mm.unwrap_or(0.0)
                } else {
                    0.0
                },
                sigma_omega: 0.0,
            })
        })
        .collect();
    match fit_eq32(&points, options) {
        Ok(f) => Eq32Outcome::Fitted(f),
        Err(e) => Eq32Outcome::NoFit {
            reason: e.to_string(),
        },
    }
}

fn finish(
    plan: Plan,
    mut frequencies: Vec<FrequencyResult>,
    options: &DispersionOptions,
) -> DispersionStudy {
    let eq32 = fit_s(&frequencies, &options.eq32);
    let fitted = match &eq32 {
        Eq32Outcome::Fitted(f) => match (f.c0_km_s, f.l_mm) {
            (Some(c0), Some(l)) => CoupleStress::from_speeds(plan.c_p.max(c0 * 1.0001), c0, l).ok(),
            _ => None,
        },
        Eq32Outcome::NoFit { .. } => None,
    };
    for fr in &mut frequencies {
        fr.c_s_mcst_fit_km_s = fitted.map(|m| m.phase_velocity_at(fr.omega_rad_us));
    }
    let reference = CoupleStress::from_speeds(plan.c_p, plan.c_s_relaxed, options.mcst_l_mm).ok();
    let b = &plan.branches;
    let n = 200;
    let curves = (1..=n)
        .map(|i| {
            let k = b.k_edge * i as f64 / n as f64;
            CurvePoint {
                k_per_mm: k,
                omega_p_bloch: b.omega(Wave::P, k),
                omega_s_bloch: b.omega(Wave::S, k),
                omega_s_long_wave: plan.c_s_relaxed * k,
                omega_s_mcst_fit: fitted.map(|m| m.omega(k)),
                omega_s_mcst_reference: reference.map(|m| m.omega(k)),
            }
        })
        .collect();
    DispersionStudy {
        direction_deg: b.angle.to_degrees(),
        k_edge_per_mm: b.k_edge,
        cutoff_p_mhz: b.cutoff(Wave::P) / TWO_PI,
        cutoff_s_mhz: b.cutoff(Wave::S) / TWO_PI,
        c_p_long_wave: plan.c_p,
        c_s_relaxed: plan.c_s_relaxed,
        c_s_frozen: plan.c_s_frozen,
        spacing_mm: plan.setup.params.d,
        receivers: plan
            .receivers
            .iter()
            .map(|(_, id, r)| (id.clone(), *r))
            .collect(),
        frequencies,
        eq32_s: eq32,
        mcst_l_mm: options.mcst_l_mm,
        options: options.clone(),
        curves,
    }
}
