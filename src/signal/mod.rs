//! Signal analysis of recorded traces: spectra, arrival picks, cross-correlation,
//! velocity regression, phase velocity and the Eq. 32 dispersion fit.
//!
//! Pure functions on slices: nothing here does I/O or prints. Units: time µs,
//! distance mm, velocity km/s (= mm/µs), frequency MHz, angular frequency rad/µs,
//! wave number 1/mm. Trace amplitudes are in whatever unit the caller records
//! (displacement mm); thresholds given as absolute amplitudes use that unit.
//!
//! A trace is a [`Trace`]: samples `x[n]` at times `t0_us + n·dt_us`. It is
//! validated once (dt > 0, finite t0, finite samples) and then trusted.
//!
//! - [`spectrum`]: planned FFT amplitude spectra and single-frequency Fourier coefficients.
//! - [`pick`]: P first break (threshold crossing, Maeda AIC), S onset on the
//!   transverse component after polarisation rotation, R (Rayleigh) peak.
//!   Outcomes ("no arrival", "out of window") are [`pick::PickStatus`] data, not errors.
//! - [`xcorr`]: cross-correlation delay with parabolic sub-sample refinement (of whole traces,
//!   or of one trace's window against another).
//! - [`compare`]: two traces at the same times: normalised L2 difference over a window, onset.
//! - [`regress`]: arrival time against offset → velocity, per-offset t_S/t_P ratios, Poisson's ratio.
//! - [`phase`]: phase velocity between two receivers at one frequency.
//! - [`dispersion`]: fit of ω² = k²c₀²(1 + l²k²) (paper Eq. 32).

pub mod compare;
pub mod dispersion;
pub mod phase;
pub mod pick;
pub mod regress;
pub mod spectrum;
pub(crate) mod stats;
#[cfg(test)]
pub(crate) mod testutil;
pub mod xcorr;

pub use dispersion::{fit_eq32, DispersionPoint, Eq32Fit, Eq32FitOptions};
pub use phase::{
    fourier_coefficient, phase_velocity, PhaseStatus, PhaseVelocity, PhaseVelocityParams,
};
pub use pick::{
    pick_first_break, pick_rayleigh_peak, pick_s_onset, rotate_to_ray, AicParams, FirstBreakMethod,
    Pick, PickStatus, Polarisation, Polarity, RayleighPeakParams, SOnsetParams, ThresholdParams,
};
pub use regress::{
    fit_velocity, linear_fit, poisson_from_velocities, travel_time_ratios, LinearFit, OffsetRatio,
    VelocityFit, VelocityFitOptions,
};
pub use spectrum::{AmplitudeSpectrum, Padding, Spectrum};
pub use xcorr::{cross_correlation_shift, neighbour_delays, XcorrParams, XcorrShift, XcorrStatus};

use crate::theory::TheoryError;

/// Errors of the signal functions: invalid input data or parameters.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SignalError {
    /// The sample interval is not a finite positive number.
    #[error("invalid sample interval dt = {dt_us} us: allowed finite and > 0")]
    InvalidSampleInterval {
        /// The value received (µs).
        dt_us: f64,
    },
    /// The start time of a trace is not finite.
    #[error("invalid trace start time t0 = {t0_us} us: allowed finite")]
    InvalidStartTime {
        /// The value received (µs).
        t0_us: f64,
    },
    /// Too few samples or points.
    #[error("{what} has {len} entries: at least {needed} needed")]
    TooShort {
        /// What was too short.
        what: &'static str,
        /// Its length.
        len: usize,
        /// The minimum length.
        needed: usize,
    },
    /// A sample or input value is NaN or infinite.
    #[error("{what}[{index}] = {value} is not finite")]
    NonFinite {
        /// Which input.
        what: &'static str,
        /// Index of the offending entry.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// A parameter is outside its allowed range.
    #[error("invalid {name} = {value}: allowed {allowed}")]
    InvalidParameter {
        /// Parameter name with unit.
        name: &'static str,
        /// The value received.
        value: f64,
        /// The allowed range, in words.
        allowed: &'static str,
    },
    /// A time window is not finite or is empty.
    #[error("invalid time window [{start_us}, {end_us}] us: allowed finite with start < end")]
    InvalidWindow {
        /// Window start (µs).
        start_us: f64,
        /// Window end (µs).
        end_us: f64,
    },
    /// Inputs that must have equal lengths do not.
    #[error("{what}: lengths differ ({left} vs {right})")]
    LengthMismatch {
        /// Which inputs.
        what: &'static str,
        /// Length of the first.
        left: usize,
        /// Length of the second.
        right: usize,
    },
    /// Two traces that must share a sample interval do not.
    #[error("sample intervals differ: {a_us} us vs {b_us} us (must agree to 1e-9 relative)")]
    SampleIntervalMismatch {
        /// First trace's dt (µs).
        a_us: f64,
        /// Second trace's dt (µs).
        b_us: f64,
    },
    /// Not enough usable points for a fit.
    #[error("{what}: {got} usable points, at least {needed} needed")]
    TooFewPoints {
        /// Which fit.
        what: &'static str,
        /// Usable points.
        got: usize,
        /// Minimum.
        needed: usize,
    },
    /// Fewer than two distinct abscissae, or their span is too small to resolve a slope.
    #[error("{what}: abscissae span {span} ({distinct} distinct values), too small to resolve a slope: need span >= {required} and >= 2 distinct values")]
    SpanTooSmall {
        /// Which fit.
        what: &'static str,
        /// max − min of the abscissae.
        span: f64,
        /// Number of distinct abscissae.
        distinct: usize,
        /// Required span.
        required: f64,
    },
    /// Arrival times do not increase with offset.
    #[error("fitted slowness {slowness_us_per_mm} us/mm is not positive: arrival times do not increase with offset, no velocity")]
    NonPositiveSlowness {
        /// The fitted slope (µs/mm).
        slowness_us_per_mm: f64,
    },
    /// A data point is invalid for the model.
    #[error("{what}[{index}] = {value}: {reason}")]
    InvalidPoint {
        /// Which input.
        what: &'static str,
        /// Index of the point.
        index: usize,
        /// The offending value.
        value: f64,
        /// Why it is invalid and what is allowed.
        reason: &'static str,
    },
    /// A theory relation refused its input.
    #[error(transparent)]
    Theory(#[from] TheoryError),
}

/// A validated trace: samples `x[n]` at times `t0_us + n·dt_us` (µs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Trace<'a> {
    samples: &'a [f64],
    dt_us: f64,
    t0_us: f64,
}

impl<'a> Trace<'a> {
    /// Validates `samples` (non-empty, all finite), `dt_us` (finite, > 0) and `t0_us` (finite).
    pub fn new(samples: &'a [f64], dt_us: f64, t0_us: f64) -> Result<Self, SignalError> {
        if !(dt_us.is_finite() && dt_us > 0.0) {
            return Err(SignalError::InvalidSampleInterval { dt_us });
        }
        if !t0_us.is_finite() {
            return Err(SignalError::InvalidStartTime { t0_us });
        }
        if samples.is_empty() {
            return Err(SignalError::TooShort {
                what: "trace",
                len: 0,
                needed: 1,
            });
        }
        check_finite("trace", samples)?;
        Ok(Self {
            samples,
            dt_us,
            t0_us,
        })
    }

    /// The samples.
    pub fn samples(&self) -> &'a [f64] {
        self.samples
    }

    /// Sample interval (µs).
    pub fn dt_us(&self) -> f64 {
        self.dt_us
    }

    /// Time of sample 0 (µs).
    pub fn t0_us(&self) -> f64 {
        self.t0_us
    }

    /// Number of samples (≥ 1).
    pub fn len(&self) -> usize {
        self.samples.len()
    }

    /// Always false: a validated trace has at least one sample.
    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }

    /// Time (µs) of the fractional sample index `index`.
    pub fn time_us(&self, index: f64) -> f64 {
        self.t0_us + index * self.dt_us
    }

    /// Time of the last sample (µs).
    pub fn end_us(&self) -> f64 {
        self.time_us((self.samples.len() - 1) as f64)
    }

    /// Inclusive index range of the samples with times in `window`, or `None`
    /// if no sample lies inside or the window is invalid. Sample times within
    /// 1e-9·dt of an edge count as inside.
    pub fn index_range(&self, window: TimeWindow) -> Option<(usize, usize)> {
        window.validate().ok()?;
        let last = (self.samples.len() - 1) as f64;
        let lo = ((window.start_us - self.t0_us) / self.dt_us - 1e-9)
            .ceil()
            .max(0.0);
        let hi = ((window.end_us - self.t0_us) / self.dt_us + 1e-9)
            .floor()
            .min(last);
        // Both are finite here (validated window and trace), and lo ≥ 0.
        if lo.is_finite() && hi.is_finite() && lo <= hi {
            Some((lo as usize, hi as usize))
        } else {
            None
        }
    }

    /// The part of the trace inside `window` (with its own t0), or `None` if empty.
    pub fn window(&self, window: TimeWindow) -> Option<Trace<'a>> {
        let (lo, hi) = self.index_range(window)?;
        Some(Trace {
            samples: self.samples.get(lo..=hi)?,
            dt_us: self.dt_us,
            t0_us: self.time_us(lo as f64),
        })
    }
}

/// A time window [`start_us`, `end_us`] (µs, absolute times on the trace's clock,
/// i.e. relative to the source time origin).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimeWindow {
    /// Start (µs).
    pub start_us: f64,
    /// End (µs), > start.
    pub end_us: f64,
}

impl TimeWindow {
    /// A validated window: both finite, `start_us < end_us`.
    pub fn new(start_us: f64, end_us: f64) -> Result<Self, SignalError> {
        let w = Self { start_us, end_us };
        w.validate()?;
        Ok(w)
    }

    /// The window of arrivals at `offset_mm` travelling between `v_fast` and
    /// `v_slow` (km/s, v_fast > v_slow > 0), widened by `lead_us` before and
    /// `lag_us` after (µs, ≥ 0): [x/v_fast − lead, x/v_slow + lag].
    pub fn from_velocities(
        offset_mm: f64,
        v_fast: f64,
        v_slow: f64,
        lead_us: f64,
        lag_us: f64,
    ) -> Result<Self, SignalError> {
        let bad = |name, value, allowed| SignalError::InvalidParameter {
            name,
            value,
            allowed,
        };
        if !(v_slow.is_finite() && v_slow > 0.0) {
            return Err(bad("v_slow (km/s)", v_slow, "finite and > 0"));
        }
        if !(v_fast.is_finite() && v_fast > v_slow) {
            return Err(bad("v_fast (km/s)", v_fast, "finite and > v_slow"));
        }
        for (name, v) in [("lead (us)", lead_us), ("lag (us)", lag_us)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(bad(name, v, "finite and >= 0"));
            }
        }
        if !offset_mm.is_finite() {
            return Err(bad("offset (mm)", offset_mm, "finite"));
        }
        let x = offset_mm.abs();
        Self::new(x / v_fast - lead_us, x / v_slow + lag_us)
    }

    /// Checks the window: both ends finite and start < end.
    pub fn validate(&self) -> Result<(), SignalError> {
        if self.start_us.is_finite() && self.end_us.is_finite() && self.start_us < self.end_us {
            Ok(())
        } else {
            Err(SignalError::InvalidWindow {
                start_us: self.start_us,
                end_us: self.end_us,
            })
        }
    }
}

/// Errors on the first non-finite entry of `values`.
pub(crate) fn check_finite(what: &'static str, values: &[f64]) -> Result<(), SignalError> {
    match values.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(SignalError::NonFinite {
            what,
            index,
            value: values[index],
        }),
        None => Ok(()),
    }
}

/// Checks that a parameter is finite and within [lo, hi] (inclusive flags as given).
pub(crate) fn check_range(
    name: &'static str,
    value: f64,
    ok: bool,
    allowed: &'static str,
) -> Result<(), SignalError> {
    if value.is_finite() && ok {
        Ok(())
    } else {
        Err(SignalError::InvalidParameter {
            name,
            value,
            allowed,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trace_validation_names_the_problem() {
        let x = [0.0, 1.0, f64::NAN];
        let e = Trace::new(&x, 0.01, 0.0).unwrap_err();
        assert!(matches!(
            e,
            SignalError::NonFinite {
                what: "trace",
                index: 2,
                ..
            }
        ));
        assert!(e.to_string().contains("trace[2]"), "{e}");
        assert!(Trace::new(&[1.0], 0.0, 0.0).is_err());
        assert!(Trace::new(&[1.0], 0.01, f64::INFINITY).is_err());
        assert!(Trace::new(&[], 0.01, 0.0).is_err());
    }

    #[test]
    fn index_range_is_inclusive_and_clamped() {
        let x = [0.0; 11];
        let t = Trace::new(&x, 0.1, 1.0).unwrap();
        assert_eq!(
            t.index_range(TimeWindow::new(1.2, 1.5).unwrap()),
            Some((2, 5))
        );
        assert_eq!(
            t.index_range(TimeWindow::new(1.25, 1.55).unwrap()),
            Some((3, 5))
        );
        assert_eq!(
            t.index_range(TimeWindow::new(0.0, 5.0).unwrap()),
            Some((0, 10))
        );
        assert_eq!(t.index_range(TimeWindow::new(2.01, 5.0).unwrap()), None);
        assert_eq!(t.index_range(TimeWindow::new(0.0, 0.99).unwrap()), None);
        let nan = TimeWindow {
            start_us: f64::NAN,
            end_us: 2.0,
        };
        assert_eq!(t.index_range(nan), None);
        let w = t.window(TimeWindow::new(1.2, 1.5).unwrap()).unwrap();
        assert_eq!(w.len(), 4);
        assert!((w.t0_us() - 1.2).abs() < 1e-12);
    }

    #[test]
    fn window_from_velocities() {
        let w = TimeWindow::from_velocities(10.0, 4.0, 2.0, 0.5, 1.0).unwrap();
        assert!((w.start_us - 2.0).abs() < 1e-15 && (w.end_us - 6.0).abs() < 1e-15);
        assert!(TimeWindow::from_velocities(10.0, 2.0, 4.0, 0.0, 0.0).is_err());
        assert!(TimeWindow::new(1.0, 1.0).is_err());
        assert!(TimeWindow::new(f64::NAN, 1.0).is_err());
    }
}
