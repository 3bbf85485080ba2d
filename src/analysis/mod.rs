//! A run's traces → arrival picks, velocities, ratios and named responses.
//!
//! Shared by `mlsm run`/`mlsm analyze` and the Dakota driver, so both give the same numbers.
//!
//! Picking (methods of [`crate::signal`]):
//! - Each receiver's (u_x, u_y) is rotated into radial and transverse components about the
//!   source ([`rotate_to_ray`]). **P** is the first break of the radial component; **S** the
//!   onset of the transverse component after the P pick; **R** the largest pulse of the vertical
//!   component, for surface receivers only. At the surface the transverse component is the
//!   vertical one, which the Rayleigh pulse dominates, so S onsets are meant for buried or
//!   angled receivers (physics.md: the big surface pulse is R, not S).
//! - Windows are fixed relative to the source: with t_c the wavelet's centre (Ricker
//!   t0 + T/2, cosine t0 + T/4), w = `lead_periods`/f and r the source distance,
//!   P ∈ [t_c − w + r/(1.25 c_P), t_c + 0.5/f + r/c_P] (onset and main lobe of P),
//!   S ∈ [t_c − w + r/c_S,max,
//!   t_c + w + r/(s_min_fraction·c_S)], R ∈ [t_c − w + r/c_S,max, t_c + w + r/(r_min_fraction·c_S)],
//!   where c_P, c_S (relaxed) and c_S,max = max(relaxed, frozen) c_S are the lattice's long-wave
//!   speeds from [`crate::bloch`]. They move smoothly with the inputs, and the pickers
//!   interpolate below one sample, so picks are smooth functions of the model inputs (what
//!   Dakota's finite differences need).
//! - Velocities are least-squares fits of arrival time on distance (which removes the source's
//!   time origin); per-receiver ratios are (t_S − b_S)/(t_P − b_P) with each wave's fitted
//!   intercept b removed, so the distance cancels (the N targets of Eq. 78).

pub mod responses;

use serde::{Deserialize, Serialize};

use crate::config::Setup;
use crate::signal::{
    fit_velocity, pick_first_break, pick_rayleigh_peak, pick_s_onset, poisson_from_velocities,
    rotate_to_ray, travel_time_ratios, FirstBreakMethod, OffsetRatio, Pick, PickStatus,
    RayleighPeakParams, SOnsetParams, SignalError, TimeWindow, Trace, VelocityFit,
    VelocityFitOptions,
};
use crate::sim::run::Traces;
use crate::sim::Wavelet;

/// Analysis settings, the `[analysis]` table of a configuration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AnalysisSettings {
    /// Receivers closer to the source than this are not analysed (mm).
    pub min_distance: f64,
    /// P first-break method and parameters.
    pub p_pick: FirstBreakMethod,
    /// S onset parameters.
    pub s_pick: SOnsetParams,
    /// R peak parameters.
    pub r_pick: RayleighPeakParams,
    /// Window margin before and after the wavelet centre, in periods 1/f.
    pub lead_periods: f64,
    /// Slowest S speed searched, as a fraction of the relaxed long-wave c_S.
    pub s_min_fraction: f64,
    /// Slowest R speed searched, as a fraction of the relaxed long-wave c_S.
    pub r_min_fraction: f64,
    /// Velocity-fit options.
    pub fit: VelocityFitOptions,
}

impl Default for AnalysisSettings {
    fn default() -> Self {
        AnalysisSettings {
            min_distance: 1.0,
            p_pick: FirstBreakMethod::default(),
            s_pick: SOnsetParams::default(),
            r_pick: RayleighPeakParams::default(),
            lead_periods: 1.0,
            s_min_fraction: 0.3,
            r_min_fraction: 0.5,
            fit: VelocityFitOptions::default(),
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
    #[error(transparent)]
    Signal(#[from] SignalError),
}

/// Picks at one receiver.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReceiverPicks {
    pub id: String,
    /// Distance from the source (mm).
    pub distance_mm: f64,
    /// Offset along the surface (mm), for surface receivers.
    pub offset_mm: Option<f64>,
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
}

/// Everything the analysis gives.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Analysis {
    pub receivers: Vec<ReceiverPicks>,
    pub p: FitOutcome,
    pub s: FitOutcome,
    pub r: FitOutcome,
    /// Per-receiver (t_S − b_S)/(t_P − b_P), one entry per analysed receiver.
    pub ratios_ps: Vec<OffsetRatio>,
    /// Per surface receiver (t_R − b_R)/(t_P − b_P).
    pub ratios_pr: Vec<OffsetRatio>,
    /// c_P/c_S and c_P/c_R from the fitted velocities.
    pub ratio_ps: Option<f64>,
    pub ratio_pr: Option<f64>,
    /// Poisson's ratio from c_P/c_S and from c_P/c_R (Eq. 75).
    pub poisson_ps: Option<f64>,
    pub poisson_pr: Option<f64>,
    /// The long-wave speeds the windows were built from (km/s).
    pub window_speeds: WindowSpeeds,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct WindowSpeeds {
    pub c_p: f64,
    pub c_s_relaxed: f64,
    pub c_s_max: f64,
}

/// Centre time (µs) of a wavelet's main energy.
pub fn wavelet_centre(w: &Wavelet) -> f64 {
    match *w {
        Wavelet::Ricker { period, delay, .. } => delay + 0.5 * period,
        Wavelet::Cosine { period, delay, .. } => delay + 0.25 * period,
    }
}

impl AnalysisSettings {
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
        Ok(())
    }

    /// The settings of a configuration's `[analysis]` table (defaults when absent).
    pub fn from_setup(setup: &Setup) -> Result<AnalysisSettings, AnalysisError> {
        Self::from_raw(&setup.raw)
    }

    /// The same from the raw configuration.
    pub fn from_raw(raw: &crate::config::RawConfig) -> Result<AnalysisSettings, AnalysisError> {
        let s: AnalysisSettings = match &raw.analysis {
            None => AnalysisSettings::default(),
            Some(t) => toml::Value::Table(t.clone())
                .try_into()
                .map_err(|e: toml::de::Error| {
                    AnalysisError::Settings(e.to_string().trim().to_string())
                })?,
        };
        s.validate()?;
        Ok(s)
    }
}

/// Pick and fit. Receivers closer than `min_distance` are left out.
pub fn analyze(
    setup: &Setup,
    traces: &Traces,
    settings: &AnalysisSettings,
) -> Result<Analysis, AnalysisError> {
    settings.validate()?;
    let src = setup.source.ok_or(AnalysisError::NoSource)?;
    let (sx, sy) = setup.lattice.position(src.node);
    let lw = setup.params.long_wave(0.0);
    let c_s_max = lw.c_s_relaxed.max(lw.c_s_frozen) * 1.02;
    let speeds = WindowSpeeds {
        c_p: lw.c_p,
        c_s_relaxed: lw.c_s_relaxed,
        c_s_max,
    };
    let tc = wavelet_centre(&src.wavelet);
    let f = src.wavelet.frequency();
    let w = settings.lead_periods / f;
    let dt = traces.dt();
    let t0 = traces.times.first().copied().unwrap_or(0.0);
    let mut receivers = Vec::new();
    for (k, rec) in traces.receivers.iter().enumerate() {
        let (rx, ry) = rec.position;
        let r = ((rx - sx).powi(2) + (ry - sy).powi(2)).sqrt();
        if r < settings.min_distance.max(1e-9) {
            continue;
        }
        let ux = traces.component(k, 0);
        let uy = traces.component(k, 1);
        let pol = rotate_to_ray(&ux, &uy, [sx, sy], [rx, ry])?;
        let radial = Trace::new(&pol.radial, dt, t0)?;
        let transverse = Trace::new(&pol.transverse, dt, t0)?;
        let window = |a: f64, b: f64| -> Option<TimeWindow> { TimeWindow::new(a, b).ok() };
        let p_win = window(tc - w + r / (1.25 * lw.c_p), tc + 0.5 / f + r / lw.c_p);
        let p = match p_win {
            Some(win) => pick_first_break(radial, win, &settings.p_pick)?,
            None => no_pick(),
        };
        let s_win = window(
            tc - w + r / c_s_max,
            tc + w + r / (settings.s_min_fraction * lw.c_s_relaxed),
        );
        let s = match s_win {
            Some(win) => pick_s_onset(transverse, win, &p, &settings.s_pick)?,
            None => no_pick(),
        };
        let surface =
            setup.lattice.surface_row.is_some() && (ry - sy).abs() < 1e-9 && rec.offset.is_some();
        let r_pick = if surface {
            let vertical = Trace::new(&uy, dt, t0)?;
            Some(
                match window(
                    tc - w + r / c_s_max,
                    tc + w + r / (settings.r_min_fraction * lw.c_s_relaxed),
                ) {
                    Some(win) => pick_rayleigh_peak(vertical, win, &settings.r_pick)?,
                    None => no_pick(),
                },
            )
        } else {
            None
        };
        receivers.push(ReceiverPicks {
            id: rec.id.clone(),
            distance_mm: r,
            offset_mm: rec.offset,
            p,
            s,
            r: r_pick,
        });
    }
    let dist: Vec<f64> = receivers.iter().map(|r| r.distance_mm).collect();
    let tp: Vec<Option<f64>> = receivers.iter().map(|r| r.p.time_us).collect();
    let ts: Vec<Option<f64>> = receivers.iter().map(|r| r.s.time_us).collect();
    let surf: Vec<&ReceiverPicks> = receivers.iter().filter(|r| r.r.is_some()).collect();
    let dist_r: Vec<f64> = surf.iter().map(|r| r.distance_mm).collect();
    let tp_r: Vec<Option<f64>> = surf.iter().map(|r| r.p.time_us).collect();
    let tr: Vec<Option<f64>> = surf.iter().map(|r| r.r.and_then(|p| p.time_us)).collect();
    let fit = |d: &[f64], t: &[Option<f64>]| match fit_velocity(d, t, &settings.fit) {
        Ok(f) => FitOutcome::Fitted(f),
        Err(e) => FitOutcome::NoFit {
            reason: e.to_string(),
        },
    };
    let p_fit = fit(&dist, &tp);
    let s_fit = fit(&dist, &ts);
    let r_fit = fit(&dist_r, &tr);
    let p_fit_r = fit(&dist_r, &tp_r);
    let none_ratios = |d: &[f64]| {
        d.iter()
            .map(|&x| OffsetRatio {
                offset_mm: x,
                ratio: None,
            })
            .collect::<Vec<_>>()
    };
    let ratios_ps = match (p_fit.fit(), s_fit.fit()) {
        (Some(fp), Some(fs)) => travel_time_ratios(&dist, &tp, &ts, fp, fs)?,
        _ => none_ratios(&dist),
    };
    let ratios_pr = match (p_fit_r.fit(), r_fit.fit()) {
        (Some(fp), Some(fr)) => travel_time_ratios(&dist_r, &tp_r, &tr, fp, fr)?,
        _ => none_ratios(&dist_r),
    };
    let vel = |f: &FitOutcome| f.fit().map(|f| f.velocity_km_s);
    let ratio_ps = vel(&p_fit).zip(vel(&s_fit)).map(|(a, b)| a / b);
    let ratio_pr = vel(&p_fit).zip(vel(&r_fit)).map(|(a, b)| a / b);
    let poisson = |a: Option<f64>, b: Option<f64>| {
        a.zip(b)
            .and_then(|(a, b)| poisson_from_velocities(a, b).ok())
    };
    Ok(Analysis {
        poisson_ps: poisson(vel(&p_fit), vel(&s_fit)),
        poisson_pr: poisson(vel(&p_fit), vel(&r_fit)),
        receivers,
        p: p_fit,
        s: s_fit,
        r: r_fit,
        ratios_ps,
        ratios_pr,
        ratio_ps,
        ratio_pr,
        window_speeds: speeds,
    })
}

fn no_pick() -> Pick {
    Pick {
        status: PickStatus::OutOfWindow,
        time_us: None,
        quality: 0.0,
        amplitude: 0.0,
    }
}
