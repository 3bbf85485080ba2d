//! A run's traces → arrival picks, velocities, ratios and named responses.
//!
//! Shared by `mlsm run`, `mlsm analyze` and the Dakota driver, so all give the same numbers.
//! No I/O: traces in, an [`Analysis`] out.
//!
//! # Receivers and groups
//! Receivers closer to the source than `min_distance` are left out. The others are
//! **surface** receivers (on the free-surface row of the lattice) or **buried** receivers
//! (every other node: buried or angled lines, points). Which receivers feed which fit:
//!
//! | fit | receivers | pick |
//! |---|---|---|
//! | `p`, `s`, per-receiver P/S ratios (Eq. 78) | the *P/S group* (`ps_receivers`) | P first break, S onset (or peak) |
//! | `r` | surface receivers | R peak |
//! | `p_surface`, per-receiver P/R ratios | surface receivers | P first break |
//!
//! The P/S group is `buried`, `surface` or `all`; the default `auto` is `buried` when at least
//! two buried receivers are analysed and `surface` otherwise. It depends only on the receiver
//! layout, never on the picks, so the number of responses is fixed before a run. Buried
//! receivers are preferred because at the surface the transverse component is the vertical
//! one, which the Rayleigh pulse dominates (docs/physics.md: the big surface pulse is R, not S):
//! S onsets picked there measure the R/S complex. P and S are fitted over the same group, so
//! the intercepts removed in the ratios come from the same kind of pulse.
//!
//! # Picks (methods of [`crate::signal`])
//! Each receiver's (u_x, u_y) is rotated into radial and transverse components about the
//! source ([`rotate_to_ray`]).
//! - **P**: first break of the radial component (threshold or AIC, `p_pick`).
//! - **S**: on the transverse component, `s_pick.method` = `onset` (default: threshold first
//!   break at `fraction` = 0.25 of the window's peak) or `peak` (the largest |u| of the
//!   window, refined by a parabola). The search starts at max(window start,
//!   t_P + `min_delay_after_p_us`). The default fraction is 0.25, not 0.05, because between
//!   the P and S fronts the transverse component carries the 2-D near field of the P wave,
//!   measured at 6–10% of the S peak at 1.4–3 S wavelengths from the source (a 5%
//!   threshold fires on it; on the `quick` lattice the S residuals were ±0.3 µs).
//! - **R**: the largest pulse of the vertical component u_y (`r_pick`), surface receivers only.
//!
//! At the surface the radial component is the horizontal one, which also carries the
//! Rayleigh pulse; closer than about 2.5 S wavelengths (5 mm at 1 MHz) its onset falls inside
//! the P window and the surface P picks (hence `p_surface` and the P/R ratios) are biased.
//! Set `min_distance` accordingly; buried P picks are not affected (residuals from the fitted
//! line ≤ 0.002 µs from 1.4 S wavelengths on, on the `quick` lattice).
//!
//! # Windows
//! Fixed relative to the source, so that they move smoothly with the inputs: with t_c the
//! wavelet's centre (Ricker t0 + T/2, cosine t0 + T/4), f its frequency, w = `lead_periods`/f,
//! h = 0.5/f and r the source distance,
//! - P ∈ [t_c − w + r/(1.25 c_P), t_c + h + r/c_P] (onset and main lobe of P);
//! - S ∈ [t_c − w + r/c_S,max, t_c + w + r/(`s_min_fraction`·c_S)];
//! - R ∈ [t_c − w + r/c_S,max, t_c + w + r/(`r_min_fraction`·c_S)];
//!
//! where c_P, c_S (relaxed) and c_S,max = 1.02·max(relaxed, frozen c_S) are the lattice's
//! long-wave speeds from [`crate::bloch`]. The pickers interpolate below one sample with C¹
//! interpolants (threshold crossings) or parabolas (peaks), so picks are smooth functions of
//! the model inputs, which Dakota's finite differences need.
//!
//! A window that runs past the end of the trace is cut there, but a trace that ends before
//! the wave's main lobe can have passed, t_c + h + r/c (c = c_P, c_S or the continuum
//! Rayleigh speed c_R of the long-wave c_P, c_S), gives the status
//! [`PickStatus::TraceTooShort`] instead of a pick.
//!
//! # Fits and ratios
//! Velocities are least-squares fits of arrival time on distance (the intercept removes the
//! source's time origin and the constant lag of a pick behind the arrival). A fit needs the
//! receivers to span at least max(`fit.min_span_mm`, `min_span_wavelengths`·c_S/f);
//! otherwise it is a [`FitOutcome::NoFit`] naming the span. Per-receiver ratios are
//! (t_S − b_S)/(t_P − b_P) with each wave's fitted intercept b removed, so the distance
//! cancels (the N targets of Eq. 78). Poisson's ratio follows from Eq. 75.

pub mod dispersion;
pub mod responses;
pub mod spectra;

use serde::{Deserialize, Serialize};

use crate::bloch::LatticeParams;
use crate::lattice::Lattice;
use crate::signal::{
    fit_velocity, pick_first_break, pick_rayleigh_peak, pick_s_onset, poisson_from_velocities,
    rotate_to_ray, travel_time_ratios, FirstBreakMethod, Pick, PickStatus, Polarity,
    RayleighPeakParams, SOnsetParams, SignalError, TimeWindow, Trace, VelocityFit,
    VelocityFitOptions,
};
use crate::sim::run::{Receiver, Traces};
use crate::sim::{Source, Wavelet};
use crate::theory::{LatticeLongWave, RotationLimit};

/// What the analysis knows of a run: its lattice and parameters, the source, the receivers
/// and the time axis. The configuration layer builds it (`From<&config::Setup>`), so every
/// function here that takes `impl Into<AnalysisInput>` also takes a validated setup.
#[derive(Debug, Clone, Copy)]
pub struct AnalysisInput<'a> {
    pub params: LatticeParams,
    pub lattice: &'a Lattice,
    pub source: Option<Source>,
    /// The receivers as configured (traces carry their own copy).
    pub receivers: &'a [Receiver],
    /// Time step Δt (µs).
    pub dt: f64,
    /// Trace sampling interval (µs), a whole number of steps.
    pub sample_interval: f64,
    /// Simulated duration (µs) as configured.
    pub duration: f64,
}

/// Where a receiver sits.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ReceiverKind {
    /// On the free-surface row of the lattice.
    Surface,
    /// Anywhere else (buried or angled lines, points).
    Buried,
}

/// Which receivers feed the P and S fits and the P/S ratios.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum ReceiverGroup {
    /// `buried` when at least two buried receivers are analysed, else `surface`.
    #[default]
    Auto,
    /// Buried receivers only.
    Buried,
    /// Surface receivers only.
    Surface,
    /// Every analysed receiver.
    All,
}

impl ReceiverGroup {
    fn contains(self, kind: ReceiverKind) -> bool {
        match self {
            ReceiverGroup::All => true,
            ReceiverGroup::Buried => kind == ReceiverKind::Buried,
            ReceiverGroup::Surface => kind == ReceiverKind::Surface,
            // Resolved before use; `auto` alone contains nothing.
            ReceiverGroup::Auto => false,
        }
    }

    fn name(self) -> &'static str {
        match self {
            ReceiverGroup::Auto => "auto",
            ReceiverGroup::Buried => "buried",
            ReceiverGroup::Surface => "surface",
            ReceiverGroup::All => "all",
        }
    }
}

/// The S pick method on the transverse component.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum SPickMethod {
    /// Threshold first break at `fraction` of the window's peak.
    #[default]
    Onset,
    /// The largest |u| of the window, refined by a parabola.
    Peak,
}

/// S pick settings, the `[analysis.s_pick]` table.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SPickSettings {
    /// `onset` (default) or `peak`.
    pub method: SPickMethod,
    /// Onset threshold as a fraction of the window's peak |u| (0 < fraction < 1). Default 0.25.
    pub fraction: f64,
    /// Absolute amplitude floor (mm, ≥ 0). Default 0.
    pub noise_floor: f64,
    /// The search starts no earlier than t_P + this delay (µs, ≥ 0). Default 0.
    pub min_delay_after_p_us: f64,
}

impl Default for SPickSettings {
    fn default() -> Self {
        SPickSettings {
            method: SPickMethod::Onset,
            fraction: 0.25,
            noise_floor: 0.0,
            min_delay_after_p_us: 0.0,
        }
    }
}

/// Analysis settings, the `[analysis]` table of a configuration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AnalysisSettings {
    /// Receivers closer to the source than this are not analysed (mm).
    pub min_distance: f64,
    /// Receivers of the P and S fits and the P/S ratios.
    pub ps_receivers: ReceiverGroup,
    /// P first-break method and parameters.
    pub p_pick: FirstBreakMethod,
    /// S pick method and parameters.
    pub s_pick: SPickSettings,
    /// R peak parameters.
    pub r_pick: RayleighPeakParams,
    /// Window margin before and after the wavelet centre, in periods 1/f.
    pub lead_periods: f64,
    /// Slowest S speed searched, as a fraction of the relaxed long-wave c_S.
    pub s_min_fraction: f64,
    /// Slowest R speed searched, as a fraction of the relaxed long-wave c_S.
    pub r_min_fraction: f64,
    /// Smallest span of receiver distances for a velocity fit, in S wavelengths c_S/f.
    pub min_span_wavelengths: f64,
    /// Velocity-fit options.
    pub fit: VelocityFitOptions,
    /// Phase velocities at the source frequency (the `*_phase*` Dakota responses,
    /// `phase.json` of `mlsm run`): flat half-width of the P window about each receiver's
    /// Bloch group arrival, in periods 1/f. Default 0.75 (P is hardly dispersive).
    pub phase_p_window_periods: f64,
    /// Cosine taper outside it, in periods 1/f. Default 0.25.
    pub phase_p_taper_periods: f64,
    /// The same for S. Default 2 and 1: P and S are told apart by polarisation, so the S
    /// window may be wide, and it must be to follow the S packet near the rotational
    /// resonance, which is spread over several periods.
    pub phase_s_window_periods: f64,
    pub phase_s_taper_periods: f64,
    /// Ricker centre frequencies (MHz) of the `*_band*` Dakota responses: one run per
    /// frequency, each measured like the `*_phase*` responses (module docs of
    /// [`responses`]). Empty by default; each > 0, no repeats.
    pub band_freqs_mhz: Vec<f64>,
}

impl Default for AnalysisSettings {
    fn default() -> Self {
        AnalysisSettings {
            min_distance: 1.0,
            ps_receivers: ReceiverGroup::Auto,
            p_pick: FirstBreakMethod::default(),
            s_pick: SPickSettings::default(),
            r_pick: RayleighPeakParams::default(),
            lead_periods: 1.0,
            s_min_fraction: 0.6,
            r_min_fraction: 0.6,
            min_span_wavelengths: 1.0,
            fit: VelocityFitOptions::default(),
            phase_p_window_periods: 0.75,
            phase_p_taper_periods: 0.25,
            phase_s_window_periods: 2.0,
            phase_s_taper_periods: 1.0,
            band_freqs_mhz: Vec::new(),
        }
    }
}

/// Errors that make an analysis impossible (bad settings or inputs), as opposed to a
/// "no pick" outcome, which is data.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AnalysisError {
    #[error("analysis settings: {0}")]
    Settings(String),
    #[error("the run has no source, so there is nothing to pick")]
    NoSource,
    #[error("the traces have {0} samples: at least 2 are needed")]
    TooFewSamples(usize),
    #[error(transparent)]
    Signal(#[from] SignalError),
}

/// Picks at one receiver.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReceiverPicks {
    pub id: String,
    pub kind: ReceiverKind,
    /// Distance from the source (mm).
    pub distance_mm: f64,
    /// Offset along the surface (mm), for receivers of a surface line.
    pub offset_mm: Option<f64>,
    /// Whether the P and S picks feed the P and S fits and the P/S ratios.
    pub in_ps_fit: bool,
    pub p: Pick,
    pub s: Pick,
    /// R pick, for surface receivers.
    pub r: Option<Pick>,
}

/// A fit that may have failed; the failure is data.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "status", rename_all = "snake_case")]
pub enum FitOutcome {
    Fitted(VelocityFit),
    NoFit { reason: String },
}

impl FitOutcome {
    pub fn fit(&self) -> Option<&VelocityFit> {
        match self {
            FitOutcome::Fitted(f) => Some(f),
            FitOutcome::NoFit { .. } => None,
        }
    }

    /// The fitted velocity (km/s).
    pub fn velocity(&self) -> Option<f64> {
        self.fit().map(|f| f.velocity_km_s)
    }
}

/// A per-receiver travel-time ratio.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReceiverRatio {
    pub id: String,
    /// Distance from the source (mm).
    pub distance_mm: f64,
    /// (t₂ − b₂)/(t_P − b_P), `None` where a pick or fit is missing.
    pub ratio: Option<f64>,
}

/// Everything the analysis gives.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Analysis {
    /// The P/S group after resolving `auto`.
    pub ps_group: ReceiverGroup,
    pub receivers: Vec<ReceiverPicks>,
    /// P and S velocities over the P/S group.
    pub p: FitOutcome,
    pub s: FitOutcome,
    /// R velocity over the surface receivers.
    pub r: FitOutcome,
    /// P velocity over the surface receivers (the reference of the P/R ratios).
    pub p_surface: FitOutcome,
    /// Per receiver of the P/S group, (t_S − b_S)/(t_P − b_P).
    pub ratios_ps: Vec<ReceiverRatio>,
    /// Per surface receiver, (t_R − b_R)/(t_P − b_P) with the surface P fit.
    pub ratios_pr: Vec<ReceiverRatio>,
    /// c_P/c_S over the P/S group.
    pub ratio_ps: Option<f64>,
    /// c_P/c_R over the surface receivers (what a "largest surface pulse = S" pick reports).
    pub ratio_pr: Option<f64>,
    /// Poisson's ratio from c_P/c_S and from c_P/c_R (Eq. 75).
    pub poisson_ps: Option<f64>,
    pub poisson_pr: Option<f64>,
    /// The long-wave speeds the windows were built from (km/s).
    pub window_speeds: WindowSpeeds,
    /// Smallest receiver span a velocity fit accepted (mm).
    pub min_span_mm: f64,
}

/// Long-wave speeds of the lattice (km/s) used for the windows and coverage checks.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct WindowSpeeds {
    pub c_p: f64,
    pub c_s_relaxed: f64,
    /// 1.02·max(relaxed, frozen c_S).
    pub c_s_max: f64,
    /// Rayleigh speed of the continuum with the long-wave c_P and relaxed c_S.
    pub c_r: f64,
}

/// The lattice's long-wave speeds (closed forms of [`crate::theory::longwave`], which equal
/// the Bloch limits and stay finite for Ks = 0) and the continuum Rayleigh speed.
pub fn window_speeds<'a>(
    input: impl Into<AnalysisInput<'a>>,
) -> Result<WindowSpeeds, AnalysisError> {
    let p = &input.into().params;
    let lw = LatticeLongWave::new(p.kn, p.ks, p.mass, p.d, p.inertia).map_err(SignalError::from)?;
    let (c_p, c_s) = (lw.cp(), lw.cs(RotationLimit::Relaxed));
    Ok(WindowSpeeds {
        c_p,
        c_s_relaxed: c_s,
        c_s_max: c_s.max(lw.cs(RotationLimit::Frozen)) * 1.02,
        c_r: crate::theory::rayleigh_speed(c_p, c_s).map_err(SignalError::from)?,
    })
}

/// Centre time (µs) of a wavelet's main energy.
pub fn wavelet_centre(w: &Wavelet) -> f64 {
    match *w {
        Wavelet::Ricker { period, delay, .. } => delay + 0.5 * period,
        Wavelet::Cosine { period, delay, .. } => delay + 0.25 * period,
    }
}

impl AnalysisSettings {
    /// The windows of the phase measurement at the source frequency.
    pub fn phase_windows(&self) -> dispersion::PhaseWindows {
        dispersion::PhaseWindows {
            p_window_periods: self.phase_p_window_periods,
            p_taper_periods: self.phase_p_taper_periods,
            s_window_periods: self.phase_s_window_periods,
            s_taper_periods: self.phase_s_taper_periods,
        }
    }

    /// Check the ranges of the settings.
    pub fn validate(&self) -> Result<(), AnalysisError> {
        let bad = |k: &str, v: f64, allowed: &str| {
            Err(AnalysisError::Settings(format!(
                "`analysis.{k}` = {v}: {allowed}"
            )))
        };
        if !(self.min_distance.is_finite() && self.min_distance >= 0.0) {
            return bad(
                "min_distance",
                self.min_distance,
                "must be finite and ≥ 0 (mm)",
            );
        }
        if !(self.lead_periods.is_finite() && self.lead_periods >= 0.0) {
            return bad("lead_periods", self.lead_periods, "must be finite and ≥ 0");
        }
        for (k, v) in [
            ("s_min_fraction", self.s_min_fraction),
            ("r_min_fraction", self.r_min_fraction),
        ] {
            if !(v.is_finite() && v > 0.0 && v < 1.0) {
                return bad(k, v, "must be in (0, 1)");
            }
        }
        if !(self.min_span_wavelengths.is_finite() && self.min_span_wavelengths >= 0.0) {
            return bad(
                "min_span_wavelengths",
                self.min_span_wavelengths,
                "must be finite and ≥ 0",
            );
        }
        let s = &self.s_pick;
        if !(s.fraction.is_finite() && s.fraction > 0.0 && s.fraction < 1.0) {
            return bad("s_pick.fraction", s.fraction, "must be in (0, 1)");
        }
        if !(s.noise_floor.is_finite() && s.noise_floor >= 0.0) {
            return bad(
                "s_pick.noise_floor",
                s.noise_floor,
                "must be finite and ≥ 0 (mm)",
            );
        }
        if !(s.min_delay_after_p_us.is_finite() && s.min_delay_after_p_us >= 0.0) {
            return bad(
                "s_pick.min_delay_after_p_us",
                s.min_delay_after_p_us,
                "must be finite and ≥ 0 (µs)",
            );
        }
        for (k, v, zero_ok) in [
            ("phase_p_window_periods", self.phase_p_window_periods, false),
            ("phase_p_taper_periods", self.phase_p_taper_periods, true),
            ("phase_s_window_periods", self.phase_s_window_periods, false),
            ("phase_s_taper_periods", self.phase_s_taper_periods, true),
        ] {
            if !(v.is_finite() && (v > 0.0 || (zero_ok && v == 0.0))) {
                let allowed = if zero_ok { "≥ 0" } else { "> 0" };
                return bad(
                    k,
                    v,
                    &format!("must be finite and {allowed} (periods of the source frequency)"),
                );
            }
        }
        for (i, &f) in self.band_freqs_mhz.iter().enumerate() {
            if !(f.is_finite() && f > 0.0) {
                return bad(
                    &format!("band_freqs_mhz[{i}]"),
                    f,
                    "must be a finite frequency > 0 (MHz)",
                );
            }
            if self.band_freqs_mhz[..i].contains(&f) {
                return bad(
                    &format!("band_freqs_mhz[{i}]"),
                    f,
                    "is listed twice: each frequency once",
                );
            }
        }
        let prefix =
            |e: SignalError, k: &str| AnalysisError::Settings(format!("`analysis.{k}`: {e}"));
        match &self.p_pick {
            FirstBreakMethod::Threshold(p) => p.validate().map_err(|e| prefix(e, "p_pick"))?,
            FirstBreakMethod::Aic(p) => p.validate().map_err(|e| prefix(e, "p_pick"))?,
        }
        if !(self.r_pick.noise_floor.is_finite() && self.r_pick.noise_floor >= 0.0) {
            return bad(
                "r_pick.noise_floor",
                self.r_pick.noise_floor,
                "must be finite and ≥ 0 (mm)",
            );
        }
        if !(self.fit.min_span_mm.is_finite() && self.fit.min_span_mm >= 0.0) {
            return bad(
                "fit.min_span_mm",
                self.fit.min_span_mm,
                "must be finite and ≥ 0 (mm)",
            );
        }
        Ok(())
    }
}

/// An analysed receiver, known before the run.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Planned {
    /// Index into the receiver list.
    pub index: usize,
    pub kind: ReceiverKind,
    pub distance_mm: f64,
    pub in_ps: bool,
}

/// Which receivers are analysed, their kinds and the resolved P/S group.
pub(crate) fn plan(
    setup: &AnalysisInput,
    receivers: &[Receiver],
    settings: &AnalysisSettings,
) -> Option<(Vec<Planned>, ReceiverGroup)> {
    let src = setup.source?;
    let (sx, sy) = setup.lattice.position(src.node);
    let surface_row = setup.lattice.surface_row.map(|r| r as isize);
    let mut out = Vec::new();
    for (index, rec) in receivers.iter().enumerate() {
        let (rx, ry) = rec.position;
        let r = (rx - sx).hypot(ry - sy);
        if r.is_nan() || r < settings.min_distance.max(1e-9) {
            continue;
        }
        let on_surface = surface_row.is_some_and(|row| {
            rec.node < setup.lattice.exists.len() && setup.lattice.coords(rec.node).1 == row
        });
        out.push(Planned {
            index,
            kind: if on_surface {
                ReceiverKind::Surface
            } else {
                ReceiverKind::Buried
            },
            distance_mm: r,
            in_ps: false,
        });
    }
    let group = match settings.ps_receivers {
        ReceiverGroup::Auto => {
            let buried = out
                .iter()
                .filter(|p| p.kind == ReceiverKind::Buried)
                .count();
            if buried >= 2 {
                ReceiverGroup::Buried
            } else {
                ReceiverGroup::Surface
            }
        }
        g => g,
    };
    for p in &mut out {
        p.in_ps = group.contains(p.kind);
    }
    Some((out, group))
}

fn status_pick(status: PickStatus) -> Pick {
    Pick {
        status,
        time_us: None,
        quality: 0.0,
        amplitude: 0.0,
    }
}

/// Pick and fit (module docs).
pub fn analyze<'a>(
    input: impl Into<AnalysisInput<'a>>,
    traces: &Traces,
    settings: &AnalysisSettings,
) -> Result<Analysis, AnalysisError> {
    let setup = &input.into();
    settings.validate()?;
    let src = setup.source.ok_or(AnalysisError::NoSource)?;
    let (planned, group) =
        plan(setup, &traces.receivers, settings).ok_or(AnalysisError::NoSource)?;
    if traces.times.len() < 2 {
        return Err(AnalysisError::TooFewSamples(traces.times.len()));
    }
    let (sx, sy) = setup.lattice.position(src.node);
    let speeds = window_speeds(*setup)?;
    let tc = wavelet_centre(&src.wavelet);
    let f = src.wavelet.frequency();
    let w = settings.lead_periods / f;
    let h = 0.5 / f;
    let dt = traces.dt();
    let t0 = traces.times.first().copied().unwrap_or(0.0);
    let t_end = traces.times.last().copied().unwrap_or(t0);
    let covers = |end: f64| t_end >= end - 1e-9 * dt.abs();
    // A window cut at the trace end; `None` when nothing of it is left.
    let window = |a: f64, b: f64| TimeWindow::new(a, b.min(t_end)).ok();
    let mut receivers = Vec::with_capacity(planned.len());
    for pl in &planned {
        let Some(rec) = traces.receivers.get(pl.index) else {
            continue;
        };
        let (rx, ry) = rec.position;
        let r = pl.distance_mm;
        let ux = traces.component(pl.index, 0);
        let uy = traces.component(pl.index, 1);
        let pol = rotate_to_ray(&ux, &uy, [sx, sy], [rx, ry])?;
        let radial = Trace::new(&pol.radial, dt, t0)?;
        let transverse = Trace::new(&pol.transverse, dt, t0)?;
        let p = if !covers(tc + h + r / speeds.c_p) {
            status_pick(PickStatus::TraceTooShort)
        } else {
            match window(tc - w + r / (1.25 * speeds.c_p), tc + h + r / speeds.c_p) {
                Some(win) => pick_first_break(radial, win, &settings.p_pick)?,
                None => status_pick(PickStatus::OutOfWindow),
            }
        };
        let s = if !covers(tc + h + r / speeds.c_s_relaxed) {
            status_pick(PickStatus::TraceTooShort)
        } else {
            match window(
                tc - w + r / speeds.c_s_max,
                tc + w + r / (settings.s_min_fraction * speeds.c_s_relaxed),
            ) {
                Some(win) => pick_s(transverse, win, &p, &settings.s_pick)?,
                None => status_pick(PickStatus::OutOfWindow),
            }
        };
        let r_pick = if pl.kind == ReceiverKind::Surface {
            let vertical = Trace::new(&uy, dt, t0)?;
            Some(if !covers(tc + h + r / speeds.c_r) {
                status_pick(PickStatus::TraceTooShort)
            } else {
                match window(
                    tc - w + r / speeds.c_s_max,
                    tc + w + r / (settings.r_min_fraction * speeds.c_s_relaxed),
                ) {
                    Some(win) => pick_rayleigh_peak(vertical, win, &settings.r_pick)?,
                    None => status_pick(PickStatus::OutOfWindow),
                }
            })
        } else {
            None
        };
        receivers.push(ReceiverPicks {
            id: rec.id.clone(),
            kind: pl.kind,
            distance_mm: r,
            offset_mm: rec.offset,
            in_ps_fit: pl.in_ps,
            p,
            s,
            r: r_pick,
        });
    }
    let min_span_mm = settings
        .fit
        .min_span_mm
        .max(settings.min_span_wavelengths * speeds.c_s_relaxed / f);
    let fit_options = VelocityFitOptions { min_span_mm };
    let fit = |what: &str, rs: &[&ReceiverPicks], pick: &dyn Fn(&ReceiverPicks) -> Option<f64>| {
        let d: Vec<f64> = rs.iter().map(|r| r.distance_mm).collect();
        let t: Vec<Option<f64>> = rs.iter().map(|r| pick(r)).collect();
        match fit_velocity(&d, &t, &fit_options) {
            Ok(f) => FitOutcome::Fitted(f),
            Err(e) => FitOutcome::NoFit {
                reason: format!("{what}: {e}"),
            },
        }
    };
    let ps: Vec<&ReceiverPicks> = receivers.iter().filter(|r| r.in_ps_fit).collect();
    let surf: Vec<&ReceiverPicks> = receivers.iter().filter(|r| r.r.is_some()).collect();
    let gname = group.name();
    let tp = |r: &ReceiverPicks| r.p.time_us;
    let ts = |r: &ReceiverPicks| r.s.time_us;
    let tr = |r: &ReceiverPicks| r.r.and_then(|p| p.time_us);
    let p_fit = fit(&format!("P over the {gname} receivers"), &ps, &tp);
    let s_fit = fit(&format!("S over the {gname} receivers"), &ps, &ts);
    let r_fit = fit("R over the surface receivers", &surf, &tr);
    let p_surface = fit("P over the surface receivers", &surf, &tp);
    let ratios = |rs: &[&ReceiverPicks],
                  fp: &FitOutcome,
                  f2: &FitOutcome,
                  t2: &dyn Fn(&ReceiverPicks) -> Option<f64>|
     -> Result<Vec<ReceiverRatio>, AnalysisError> {
        let d: Vec<f64> = rs.iter().map(|r| r.distance_mm).collect();
        let values: Vec<Option<f64>> = match (fp.fit(), f2.fit()) {
            (Some(a), Some(b)) => {
                let t_p: Vec<Option<f64>> = rs.iter().map(|r| r.p.time_us).collect();
                let t_2: Vec<Option<f64>> = rs.iter().map(|r| t2(r)).collect();
                travel_time_ratios(&d, &t_p, &t_2, a, b)?
                    .into_iter()
                    .map(|o| o.ratio)
                    .collect()
            }
            _ => vec![None; rs.len()],
        };
        Ok(rs
            .iter()
            .zip(values)
            .map(|(r, ratio)| ReceiverRatio {
                id: r.id.clone(),
                distance_mm: r.distance_mm,
                ratio,
            })
            .collect())
    };
    let ratios_ps = ratios(&ps, &p_fit, &s_fit, &ts)?;
    let ratios_pr = ratios(&surf, &p_surface, &r_fit, &tr)?;
    let ratio_ps = p_fit.velocity().zip(s_fit.velocity()).map(|(a, b)| a / b);
    let ratio_pr = p_surface
        .velocity()
        .zip(r_fit.velocity())
        .map(|(a, b)| a / b);
    let poisson = |a: Option<f64>, b: Option<f64>| {
        a.zip(b)
            .and_then(|(a, b)| poisson_from_velocities(a, b).ok())
    };
    Ok(Analysis {
        ps_group: group,
        poisson_ps: poisson(p_fit.velocity(), s_fit.velocity()),
        poisson_pr: poisson(p_surface.velocity(), r_fit.velocity()),
        receivers,
        p: p_fit,
        s: s_fit,
        r: r_fit,
        p_surface,
        ratios_ps,
        ratios_pr,
        ratio_ps,
        ratio_pr,
        window_speeds: speeds,
        min_span_mm,
    })
}

/// The S pick on the transverse component with the configured method.
fn pick_s(
    transverse: Trace<'_>,
    window: TimeWindow,
    p: &Pick,
    s: &SPickSettings,
) -> Result<Pick, SignalError> {
    match s.method {
        SPickMethod::Onset => pick_s_onset(
            transverse,
            window,
            p,
            &SOnsetParams {
                fraction: s.fraction,
                noise_floor: s.noise_floor,
                min_delay_after_p_us: s.min_delay_after_p_us,
            },
        ),
        SPickMethod::Peak => {
            let start = match p.time_us {
                Some(tp) if p.is_picked() => window.start_us.max(tp + s.min_delay_after_p_us),
                _ => window.start_us,
            };
            match TimeWindow::new(start, window.end_us) {
                Ok(gated) => pick_rayleigh_peak(
                    transverse,
                    gated,
                    &RayleighPeakParams {
                        polarity: Polarity::Absolute,
                        noise_floor: s.noise_floor,
                    },
                ),
                Err(_) => Ok(status_pick(PickStatus::OutOfWindow)),
            }
        }
    }
}
