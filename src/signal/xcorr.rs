//! Time shift between two traces by cross-correlation.
//!
//! R(τ) = Σ_n a\[n\]·b\[n + τ\] for integer lags |τ| ≤ L (L = max_lag/dt), over the
//! overlapping samples. If b(t) = a(t − D), R peaks at τ ≈ (D − (t0_b − t0_a))/dt.
//! The largest R (positive correlation: polarity matters) is refined by the
//! vertex of the parabola through R(τ−1), R(τ), R(τ+1):
//! δ = (R₋ − R₊)/(2(R₋ − 2R₀ + R₊)), D = (τ + δ)·dt + t0_b − t0_a.
//!
//! For a symmetric correlation peak R ≈ R₀ − A u² + C u⁴ (u in samples) the
//! vertex is biased by p(4p² − 1)·C/A samples at fractional shift p, at most
//! 0.19·C/A; for a Gaussian pulse of σ samples C/A = 1/(8σ²), so pulses wider
//! than ~5 samples are located to 1e-3 samples. A maximum at ±L is reported as
//! [`XcorrStatus::AtLagLimit`] without a shift.
//!
//! Cost O(N·L); the traces are windowed by the caller (see [`Trace::window`]).

use serde::{Deserialize, Serialize};

use super::{check_range, SignalError, Trace};

/// Cross-correlation parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct XcorrParams {
    /// Largest |lag| searched (µs, > 0). Default 1 µs.
    pub max_lag_us: f64,
}

impl Default for XcorrParams {
    fn default() -> Self {
        Self { max_lag_us: 1.0 }
    }
}

/// Outcome of a cross-correlation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum XcorrStatus {
    /// An interior maximum was found and refined.
    Found,
    /// The maximum is at the largest lag searched: the true shift may be larger.
    AtLagLimit,
    /// One of the traces is identically zero.
    NoSignal,
}

/// Delay of the second trace relative to the first.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct XcorrShift {
    /// Outcome.
    pub status: XcorrStatus,
    /// Delay D (µs) such that other(t) ≈ reference(t − D); `Some` only when `Found`.
    pub shift_us: Option<f64>,
    /// R at the best integer lag divided by √(Σa² Σb²) (in [−1, 1]); 0 with no signal.
    pub coefficient: f64,
}

/// Delay of `other` relative to `reference` (both with the same dt, to 1e-9 relative).
pub fn cross_correlation_shift(
    reference: Trace<'_>,
    other: Trace<'_>,
    params: &XcorrParams,
) -> Result<XcorrShift, SignalError> {
    let dt = reference.dt_us();
    if ((other.dt_us() - dt) / dt).abs() > 1e-9 {
        return Err(SignalError::SampleIntervalMismatch {
            a_us: dt,
            b_us: other.dt_us(),
        });
    }
    check_range(
        "max_lag_us",
        params.max_lag_us,
        params.max_lag_us > 0.0,
        "finite and > 0",
    )?;
    let (a, b) = (reference.samples(), other.samples());
    let ea: f64 = a.iter().map(|v| v * v).sum();
    let eb: f64 = b.iter().map(|v| v * v).sum();
    if ea == 0.0 || eb == 0.0 {
        return Ok(XcorrShift {
            status: XcorrStatus::NoSignal,
            shift_us: None,
            coefficient: 0.0,
        });
    }
    let (na, nb) = (a.len() as i64, b.len() as i64);
    // Lags beyond the total overlap carry no samples.
    let max_lag = ((params.max_lag_us / dt).floor() as i64)
        .min(na + nb - 2)
        .max(1);
    let peak = best_lag(a, b, -max_lag, max_lag);
    let coefficient = peak.value / (ea * eb).sqrt();
    let Some(delta) = peak.delta else {
        return Ok(XcorrShift {
            status: XcorrStatus::AtLagLimit,
            shift_us: None,
            coefficient,
        });
    };
    let best_tau = peak.lag;
    let shift = (best_tau as f64 + delta) * dt + (other.t0_us() - reference.t0_us());
    Ok(XcorrShift {
        status: XcorrStatus::Found,
        shift_us: Some(shift),
        coefficient,
    })
}

/// The best integer lag of a correlation scan.
struct Peak {
    /// τ of the largest R(τ) (the first of equal maxima).
    lag: i64,
    /// R at that lag.
    value: f64,
    /// Vertex offset δ of the parabola through R(τ−1), R(τ), R(τ+1), in [−½, ½]; `None` when
    /// τ is an end of the range searched.
    delta: Option<f64>,
}

/// R(τ) = Σ_n a\[n\]·b\[n + τ\] over the overlapping samples, scanned for τ in `lo..=hi`.
fn best_lag(a: &[f64], b: &[f64], lo: i64, hi: i64) -> Peak {
    let (na, nb) = (a.len() as i64, b.len() as i64);
    let corr = |tau: i64| -> f64 {
        let start = 0.max(-tau);
        let end = na.min(nb - tau);
        let mut s = 0.0;
        for n in start..end {
            s += a[n as usize] * b[(n + tau) as usize];
        }
        s
    };
    let mut lag = lo;
    let mut value = corr(lo);
    for tau in lo + 1..=hi {
        let r = corr(tau);
        if r > value {
            value = r;
            lag = tau;
        }
    }
    let delta = (lag != lo && lag != hi).then(|| {
        let (r0, r2) = (corr(lag - 1), corr(lag + 1));
        let den = r0 - 2.0 * value + r2;
        if den < 0.0 {
            (0.5 * (r0 - r2) / den).clamp(-0.5, 0.5)
        } else {
            0.0
        }
    });
    Peak { lag, value, delta }
}

/// Delay D (µs) that maximises Σ a(t)·b(t + D) over the samples of `a` with t in [t0, t1]
/// (`b` is not windowed), |D| ≤ `max_lag` rounded to whole samples, refined by the parabola's
/// vertex: b(t) ≈ a(t − D). Both traces are sampled at `times` (uniform, first interval used);
/// `None` when the best lag is ±`max_lag` or there are fewer than two samples.
pub fn windowed_delay(
    times: &[f64],
    a: &[f64],
    b: &[f64],
    t0: f64,
    t1: f64,
    max_lag: f64,
) -> Option<f64> {
    let dt = times.get(1)? - times.first()?;
    let lags = (max_lag / dt).round() as i64;
    let first = times.iter().position(|&t| t >= t0 && t <= t1).unwrap_or(0);
    let count = times.iter().filter(|&&t| t >= t0 && t <= t1).count();
    let window = a.get(first..first + count).unwrap_or(&[]);
    // R is scanned at the lags of `window` against the whole of `b`: τ = first + lag.
    let offset = first as i64;
    let peak = best_lag(window, b, offset - lags, offset + lags);
    Some(((peak.lag - offset) as f64 + peak.delta?) * dt)
}

/// Delays between neighbouring traces: entry i is the delay of `traces[i + 1]`
/// relative to `traces[i]` (e.g. the R pulse moveout along a receiver line,
/// each trace already windowed around the pulse). Cumulative sums give arrival
/// times relative to `traces[0]`.
pub fn neighbour_delays(
    traces: &[Trace<'_>],
    params: &XcorrParams,
) -> Result<Vec<XcorrShift>, SignalError> {
    traces
        .windows(2)
        .map(|w| cross_correlation_shift(w[0], w[1], params))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::signal::testutil::{ricker, sample};

    /// One trace's window against the whole other: the whole-trace shift to the bit when the
    /// window is the whole trace; a larger pulse pair outside the window does not count.
    #[test]
    fn windowed_delay_correlates_the_window_only() {
        let dt = 0.01;
        let sigma = 8.0 * dt;
        let pulse = |t: f64, c: f64| (-0.5 * ((t - c) / sigma).powi(2)).exp();
        let times: Vec<f64> = (0..800).map(|n| n as f64 * dt).collect();
        let a: Vec<f64> = times.iter().map(|&t| pulse(t, 2.0)).collect();
        let b: Vec<f64> = times.iter().map(|&t| pulse(t, 2.3137)).collect();
        let params = XcorrParams { max_lag_us: 1.0 };
        let whole = cross_correlation_shift(
            Trace::new(&a, dt, 0.0).unwrap(),
            Trace::new(&b, dt, 0.0).unwrap(),
            &params,
        )
        .unwrap();
        let windowed = windowed_delay(&times, &a, &b, 0.0, 7.99, 1.0).unwrap();
        assert_eq!(whole.shift_us.map(f64::to_bits), Some(windowed.to_bits()));
        assert!((windowed - 0.3137).abs() < 1e-3, "{windowed}");

        let a2: Vec<f64> = times
            .iter()
            .map(|&t| pulse(t, 2.0) + 3.0 * pulse(t, 6.0))
            .collect();
        let b2: Vec<f64> = times
            .iter()
            .map(|&t| pulse(t, 2.3137) + 3.0 * pulse(t, 5.8))
            .collect();
        let whole = cross_correlation_shift(
            Trace::new(&a2, dt, 0.0).unwrap(),
            Trace::new(&b2, dt, 0.0).unwrap(),
            &params,
        )
        .unwrap();
        assert!((whole.shift_us.unwrap() + 0.2).abs() < 1e-2, "{whole:?}");
        let windowed = windowed_delay(&times, &a2, &b2, 0.0, 4.0, 1.0).unwrap();
        assert!((windowed - 0.3137).abs() < 1e-3, "{windowed}");
        // The best lag at the end of the range: no delay.
        assert_eq!(windowed_delay(&times, &a, &b, 0.0, 7.99, 0.2), None);
    }

    #[test]
    fn recovers_fractional_shifts_to_1e_3_samples() {
        // Gaussian pulse σ = 8 samples: correlation σ = 8√2, so the parabola
        // bias bound 0.19/(8·128) ≈ 1.9e-4 samples is inside 1e-3. Shifts
        // cover integer + fractional parts of both signs.
        let dt = 0.01;
        let sigma = 8.0 * dt;
        let pulse = |t: f64, c: f64| (-0.5 * ((t - c) / sigma).powi(2)).exp();
        let a = sample(600, dt, 0.0, |t| pulse(t, 3.0));
        let ta = Trace::new(&a, dt, 0.0).unwrap();
        for &shift_samples in &[0.0, 0.1, 0.25, 0.5, 0.77, 3.3, -2.6, 17.9] {
            let d = shift_samples * dt;
            let b = sample(600, dt, 0.0, |t| pulse(t, 3.0 + d));
            let tb = Trace::new(&b, dt, 0.0).unwrap();
            let s = cross_correlation_shift(ta, tb, &XcorrParams { max_lag_us: 0.5 }).unwrap();
            assert_eq!(s.status, XcorrStatus::Found);
            let err = (s.shift_us.unwrap() - d) / dt;
            assert!(
                err.abs() < 1e-3,
                "shift {shift_samples}: err {err:e} samples"
            );
            assert!(s.coefficient > 0.99);
        }
    }

    #[test]
    fn ricker_at_paper_sampling_and_different_start_times() {
        // Ricker 2 MHz at dt = 10 ns (the paper's step). Its power spectrum is
        // ∝ ω⁴e^{−2ω²/ω_c²} (ω_c = 2πf_c); the spectral moments give the
        // correlation peak C/A = 0.146(ω_c dt)² = 2.3e-3, so the bias is
        // ≤ 0.19·C/A = 4.4e-4 samples. The second trace starts 0.37 µs later:
        // the t0 difference is accounted for.
        let dt = 0.01;
        let a = sample(500, dt, 0.0, |t| ricker(t, 2.0, 2.0));
        let ta = Trace::new(&a, dt, 0.0).unwrap();
        let d = 0.4567;
        let b = sample(500, dt, 0.37, |t| ricker(t, 2.0, 2.0 + d));
        let tb = Trace::new(&b, dt, 0.37).unwrap();
        let s = cross_correlation_shift(ta, tb, &XcorrParams::default()).unwrap();
        assert!(((s.shift_us.unwrap() - d) / dt).abs() < 1e-3, "{:?}", s);
    }

    #[test]
    fn neighbour_delays_give_moveout() {
        // Ricker pulses at 2 MHz arriving at t = 1 + x/1.93 for x = 2, 4, 6, 8 mm:
        // each neighbour delay is 2/1.93 µs (bias < 1e-3 samples as above).
        let dt = 0.01;
        let data: Vec<Vec<f64>> = (1..=4)
            .map(|i| {
                sample(900, dt, 0.0, |t| {
                    ricker(t, 2.0, 1.0 + 2.0 * i as f64 / 1.93)
                })
            })
            .collect();
        let traces: Vec<Trace<'_>> = data
            .iter()
            .map(|d| Trace::new(d, dt, 0.0).unwrap())
            .collect();
        let d = neighbour_delays(&traces, &XcorrParams { max_lag_us: 2.0 }).unwrap();
        assert_eq!(d.len(), 3);
        for s in d {
            assert!(
                ((s.shift_us.unwrap() - 2.0 / 1.93) / dt).abs() < 1e-3,
                "{:?}",
                s
            );
        }
        assert!(neighbour_delays(&traces[..1], &XcorrParams::default())
            .unwrap()
            .is_empty());
    }

    #[test]
    fn limits_and_errors() {
        let dt = 0.01;
        let a = sample(300, dt, 0.0, |t| ricker(t, 2.0, 1.0));
        let b = sample(300, dt, 0.0, |t| ricker(t, 2.0, 2.0));
        let (ta, tb) = (
            Trace::new(&a, dt, 0.0).unwrap(),
            Trace::new(&b, dt, 0.0).unwrap(),
        );
        let s = cross_correlation_shift(ta, tb, &XcorrParams { max_lag_us: 0.3 }).unwrap();
        assert_eq!(s.status, XcorrStatus::AtLagLimit);
        assert_eq!(s.shift_us, None);
        let z = vec![0.0; 300];
        let tz = Trace::new(&z, dt, 0.0).unwrap();
        assert_eq!(
            cross_correlation_shift(ta, tz, &XcorrParams::default())
                .unwrap()
                .status,
            XcorrStatus::NoSignal
        );
        let tc = Trace::new(&b, 0.02, 0.0).unwrap();
        assert!(cross_correlation_shift(ta, tc, &XcorrParams::default()).is_err());
        assert!(cross_correlation_shift(ta, tb, &XcorrParams { max_lag_us: -1.0 }).is_err());
    }
}
