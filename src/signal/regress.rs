//! Straight-line regressions of arrival time on offset.
//!
//! [`linear_fit`]: ordinary least squares y = a + b x, computed with centred
//! sums (two passes: means, then Σ(x − x̄)², Σ(x − x̄)(y − ȳ)), which keeps full
//! accuracy when |x̄| ≫ spread. With n − 2 degrees of freedom, s² = SSR/(n − 2),
//! se(b) = s/√Sxx, se(a) = s √(1/n + x̄²/Sxx), cov(a, b) = −x̄ s²/Sxx,
//! r² = 1 − SSR/SST (1 for a perfect fit). Standard errors are `None` when n = 2.
//! Checked against the NIST StRD certified values (Norris).
//!
//! [`fit_velocity`]: t = t₀ + x·s over the picked offsets (x = source–receiver
//! distance, mm; t in µs), velocity v = 1/s (km/s), se(v) = se(s)/s² (delta
//! method), and the 95% interval of v as the image of the Student-t interval of
//! s under v = 1/s. It is an error when fewer than two picks are usable, when
//! the used offsets have fewer than two distinct values or span less than
//! max(`min_span_mm`, 1e-9·max|x|) (below that the slope is not resolved), or
//! when the slowness is not positive.
//!
//! [`travel_time_ratios`]: per offset r_i = (t_S,i − t₀,S)/(t_P,i − t₀,P), the
//! travel-time ratio with each fit's intercept removed. The intercept absorbs
//! the source delay and the constant lag of a pick behind the true onset
//! (threshold picks lag by a fixed fraction of the pulse rise), so for straight
//! moveout r_i = v_P/v_S at every offset; without removing it r_i would drift
//! with offset as t₀/t. A ratio is `None` where a pick is missing or a reduced
//! time is not positive.

use serde::{Deserialize, Serialize};

use super::stats::student_t_quantile;
use super::{check_range, SignalError};
use crate::theory::poisson_from_ratio;

/// Ordinary least-squares line y = intercept + slope·x.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LinearFit {
    /// Intercept a.
    pub intercept: f64,
    /// Slope b.
    pub slope: f64,
    /// Standard error of a (`None` when n = 2).
    pub se_intercept: Option<f64>,
    /// Standard error of b (`None` when n = 2).
    pub se_slope: Option<f64>,
    /// cov(a, b) (`None` when n = 2).
    pub cov_intercept_slope: Option<f64>,
    /// Residual standard deviation s = √(SSR/(n − 2)) (`None` when n = 2).
    pub residual_sd: Option<f64>,
    /// Coefficient of determination 1 − SSR/SST (1 for a perfect fit).
    pub r_squared: f64,
    /// Number of points.
    pub n: usize,
}

/// Weighted straight line with unscaled covariance (XᵀWX)⁻¹.
#[derive(Debug, Clone, Copy)]
pub(crate) struct WeightedLine {
    pub a: f64,
    pub b: f64,
    pub var_a: f64,
    pub var_b: f64,
    pub cov_ab: f64,
    pub chi2: f64,
    pub sst: f64,
}

/// Weighted least squares of y = a + b x with weights w > 0 (validated by the
/// caller), centred sums. `None` when Σw(x − x̄)² = 0.
pub(crate) fn weighted_line(x: &[f64], y: &[f64], w: &[f64]) -> Option<WeightedLine> {
    let sw: f64 = w.iter().sum();
    let xm = x.iter().zip(w).map(|(x, w)| w * x).sum::<f64>() / sw;
    let ym = y.iter().zip(w).map(|(y, w)| w * y).sum::<f64>() / sw;
    let (mut sxx, mut sxy, mut sst) = (0.0, 0.0, 0.0);
    for ((x, y), w) in x.iter().zip(y).zip(w) {
        let (dx, dy) = (x - xm, y - ym);
        sxx += w * dx * dx;
        sxy += w * dx * dy;
        sst += w * dy * dy;
    }
    if !(sxx.is_finite() && sxx > 0.0) {
        return None;
    }
    let b = sxy / sxx;
    let a = ym - b * xm;
    let chi2 = x
        .iter()
        .zip(y)
        .zip(w)
        .map(|((x, y), w)| w * (y - a - b * x).powi(2))
        .sum();
    Some(WeightedLine {
        a,
        b,
        var_a: 1.0 / sw + xm * xm / sxx,
        var_b: 1.0 / sxx,
        cov_ab: -xm / sxx,
        chi2,
        sst,
    })
}

/// Number of distinct values and the span max − min of `x` (non-empty, finite).
fn distinct_and_span(x: &[f64]) -> (usize, f64) {
    let mut v = x.to_vec();
    v.sort_by(f64::total_cmp);
    let distinct = 1 + v.windows(2).filter(|w| w[1] != w[0]).count();
    let span = v.last().copied().unwrap_or(0.0) - v.first().copied().unwrap_or(0.0);
    (distinct, span)
}

/// OLS line through (`x`, `y`) (equal lengths, finite, ≥ 2 distinct x).
pub fn linear_fit(x: &[f64], y: &[f64]) -> Result<LinearFit, SignalError> {
    if x.len() != y.len() {
        return Err(SignalError::LengthMismatch {
            what: "x and y",
            left: x.len(),
            right: y.len(),
        });
    }
    super::check_finite("x", x)?;
    super::check_finite("y", y)?;
    if x.len() < 2 {
        return Err(SignalError::TooFewPoints {
            what: "linear fit",
            got: x.len(),
            needed: 2,
        });
    }
    let (distinct, span) = distinct_and_span(x);
    let w = vec![1.0; x.len()];
    let line = match weighted_line(x, y, &w) {
        Some(l) if distinct >= 2 => l,
        _ => {
            return Err(SignalError::SpanTooSmall {
                what: "linear fit",
                span,
                distinct,
                required: f64::MIN_POSITIVE,
            })
        }
    };
    let n = x.len();
    let dof = n - 2;
    let r_squared = if line.chi2 == 0.0 || line.sst == 0.0 {
        1.0
    } else {
        1.0 - line.chi2 / line.sst
    };
    let s2 = (dof > 0).then(|| line.chi2 / dof as f64);
    Ok(LinearFit {
        intercept: line.a,
        slope: line.b,
        se_intercept: s2.map(|s2| (s2 * line.var_a).sqrt()),
        se_slope: s2.map(|s2| (s2 * line.var_b).sqrt()),
        cov_intercept_slope: s2.map(|s2| s2 * line.cov_ab),
        residual_sd: s2.map(f64::sqrt),
        r_squared,
        n,
    })
}

/// Options of [`fit_velocity`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct VelocityFitOptions {
    /// Smallest acceptable span of the used offsets (mm, ≥ 0). Default 0
    /// (only the numerical criterion 1e-9·max|x| applies).
    pub min_span_mm: f64,
}

impl Default for VelocityFitOptions {
    fn default() -> Self {
        Self { min_span_mm: 0.0 }
    }
}

/// Apparent velocity from arrival time against offset.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct VelocityFit {
    /// Velocity 1/slowness (km/s).
    pub velocity_km_s: f64,
    /// Standard error of the velocity (km/s, delta method); `None` when n = 2.
    pub se_velocity_km_s: Option<f64>,
    /// 95% interval of the velocity (km/s); `None` when n = 2 or the slowness
    /// interval reaches zero.
    pub ci95_velocity_km_s: Option<(f64, f64)>,
    /// Slope of t on x (µs/mm).
    pub slowness_us_per_mm: f64,
    /// Standard error of the slowness (µs/mm); `None` when n = 2.
    pub se_slowness_us_per_mm: Option<f64>,
    /// Intercept t₀ (µs).
    pub intercept_us: f64,
    /// Standard error of the intercept (µs); `None` when n = 2.
    pub se_intercept_us: Option<f64>,
    /// r² of the line.
    pub r_squared: f64,
    /// Number of (offset, time) pairs used.
    pub n_used: usize,
}

/// Fits t = t₀ + x/v over the offsets whose time is `Some` (see the module docs).
/// `offsets_mm` are source–receiver distances (mm), `times_us` arrival times (µs).
pub fn fit_velocity(
    offsets_mm: &[f64],
    times_us: &[Option<f64>],
    options: &VelocityFitOptions,
) -> Result<VelocityFit, SignalError> {
    if offsets_mm.len() != times_us.len() {
        return Err(SignalError::LengthMismatch {
            what: "offsets and arrival times",
            left: offsets_mm.len(),
            right: times_us.len(),
        });
    }
    check_range(
        "min_span_mm",
        options.min_span_mm,
        options.min_span_mm >= 0.0,
        "finite and >= 0",
    )?;
    super::check_finite("offsets (mm)", offsets_mm)?;
    let mut x = Vec::with_capacity(offsets_mm.len());
    let mut t = Vec::with_capacity(offsets_mm.len());
    for (i, (xo, to)) in offsets_mm.iter().zip(times_us).enumerate() {
        if let Some(tv) = to {
            if !tv.is_finite() {
                return Err(SignalError::NonFinite {
                    what: "arrival times (us)",
                    index: i,
                    value: *tv,
                });
            }
            x.push(*xo);
            t.push(*tv);
        }
    }
    if x.len() < 2 {
        return Err(SignalError::TooFewPoints {
            what: "velocity fit",
            got: x.len(),
            needed: 2,
        });
    }
    let (distinct, span) = distinct_and_span(&x);
    let scale = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let required = options.min_span_mm.max(1e-9 * scale);
    if distinct < 2 || span < required || span == 0.0 {
        return Err(SignalError::SpanTooSmall {
            what: "velocity fit",
            span,
            distinct,
            required,
        });
    }
    let fit = linear_fit(&x, &t)?;
    let s = fit.slope;
    if !(s.is_finite() && s > 0.0) {
        return Err(SignalError::NonPositiveSlowness {
            slowness_us_per_mm: s,
        });
    }
    let ci = fit.se_slope.and_then(|se| {
        let q = student_t_quantile(0.975, (fit.n - 2) as f64);
        let (lo, hi) = (s - q * se, s + q * se);
        (lo > 0.0).then(|| (1.0 / hi, 1.0 / lo))
    });
    Ok(VelocityFit {
        velocity_km_s: 1.0 / s,
        se_velocity_km_s: fit.se_slope.map(|se| se / (s * s)),
        ci95_velocity_km_s: ci,
        slowness_us_per_mm: s,
        se_slowness_us_per_mm: fit.se_slope,
        intercept_us: fit.intercept,
        se_intercept_us: fit.se_intercept,
        r_squared: fit.r_squared,
        n_used: fit.n,
    })
}

/// Travel-time ratio at one offset.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct OffsetRatio {
    /// Offset (mm).
    pub offset_mm: f64,
    /// (t_S − t₀,S)/(t_P − t₀,P), `None` where undefined (see the module docs).
    pub ratio: Option<f64>,
}

/// Per-offset t_S/t_P with the fitted intercepts removed (module docs).
pub fn travel_time_ratios(
    offsets_mm: &[f64],
    t_p_us: &[Option<f64>],
    t_s_us: &[Option<f64>],
    fit_p: &VelocityFit,
    fit_s: &VelocityFit,
) -> Result<Vec<OffsetRatio>, SignalError> {
    for (what, len) in [
        ("P arrival times", t_p_us.len()),
        ("S arrival times", t_s_us.len()),
    ] {
        if len != offsets_mm.len() {
            return Err(SignalError::LengthMismatch {
                what,
                left: offsets_mm.len(),
                right: len,
            });
        }
    }
    super::check_finite("offsets (mm)", offsets_mm)?;
    Ok(offsets_mm
        .iter()
        .zip(t_p_us.iter().zip(t_s_us))
        .map(|(x, (tp, ts))| {
            let ratio = match (tp, ts) {
                (Some(tp), Some(ts)) => {
                    let (rp, rs) = (tp - fit_p.intercept_us, ts - fit_s.intercept_us);
                    (rp > 0.0 && rs > 0.0 && rp.is_finite() && rs.is_finite()).then(|| rs / rp)
                }
                _ => None,
            };
            OffsetRatio {
                offset_mm: *x,
                ratio,
            }
        })
        .collect())
}

/// Poisson's ratio (Eq. 75) from P and S velocities (km/s, > 0).
pub fn poisson_from_velocities(vp_km_s: f64, vs_km_s: f64) -> Result<f64, SignalError> {
    check_range(
        "S velocity (km/s)",
        vs_km_s,
        vs_km_s > 0.0,
        "finite and > 0",
    )?;
    check_range(
        "P velocity (km/s)",
        vp_km_s,
        vp_km_s > 0.0,
        "finite and > 0",
    )?;
    Ok(poisson_from_ratio(vp_km_s / vs_km_s)?)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// NIST StRD "Norris" (lower difficulty linear regression), y then x.
    const NORRIS: [(f64, f64); 36] = [
        (0.1, 0.2),
        (338.8, 337.4),
        (118.1, 118.2),
        (888.0, 884.6),
        (9.2, 10.1),
        (228.1, 226.5),
        (668.5, 666.3),
        (998.5, 996.3),
        (449.1, 448.6),
        (778.9, 777.0),
        (559.2, 558.2),
        (0.3, 0.4),
        (0.1, 0.6),
        (778.1, 775.5),
        (668.8, 666.9),
        (339.3, 338.0),
        (448.9, 447.5),
        (10.8, 11.6),
        (557.7, 556.0),
        (228.3, 228.1),
        (998.0, 995.8),
        (888.8, 887.6),
        (119.6, 120.2),
        (0.3, 0.3),
        (0.6, 0.3),
        (557.6, 556.8),
        (339.3, 339.1),
        (888.0, 887.2),
        (998.5, 999.0),
        (778.9, 779.0),
        (10.2, 11.1),
        (117.6, 118.3),
        (228.9, 229.2),
        (668.4, 669.1),
        (449.2, 448.9),
        (0.2, 0.5),
    ];

    #[test]
    fn nist_norris_certified_values() {
        // Certified to 15 digits; a centred two-pass OLS in f64 reproduces
        // them to ~1e-13 relative on this well-conditioned problem. Allow 1e-11.
        let x: Vec<f64> = NORRIS.iter().map(|p| p.1).collect();
        let y: Vec<f64> = NORRIS.iter().map(|p| p.0).collect();
        let f = linear_fit(&x, &y).unwrap();
        let rel = |a: f64, b: f64| ((a - b) / b).abs();
        assert!(
            rel(f.intercept, -0.262_323_073_774_029) < 1e-11,
            "{}",
            f.intercept
        );
        assert!(rel(f.slope, 1.002_116_818_020_45) < 1e-11);
        assert!(rel(f.se_intercept.unwrap(), 0.232_818_234_301_152) < 1e-11);
        assert!(rel(f.se_slope.unwrap(), 0.429_796_848_199_937e-3) < 1e-11);
        assert!(rel(f.residual_sd.unwrap(), 0.884_796_396_144_373) < 1e-11);
        assert!(rel(f.r_squared, 0.999_993_745_883_712) < 1e-13);
        assert_eq!(f.n, 36);
    }

    #[test]
    fn exact_moveout_gives_exact_velocity() {
        // t = 0.2 + x/3.469 at 2, 4, …, 20 mm: exact line, so v to rounding and
        // se ≈ 0; the ratios of two exact lines are the velocity ratio.
        let x: Vec<f64> = (1..=10).map(|i| 2.0 * i as f64).collect();
        let (vp, vs) = (3.469, 2.124);
        let tp: Vec<Option<f64>> = x.iter().map(|x| Some(0.2 + x / vp)).collect();
        let ts: Vec<Option<f64>> = x.iter().map(|x| Some(0.35 + x / vs)).collect();
        let fp = fit_velocity(&x, &tp, &VelocityFitOptions::default()).unwrap();
        let fs = fit_velocity(&x, &ts, &VelocityFitOptions::default()).unwrap();
        assert!(((fp.velocity_km_s - vp) / vp).abs() < 1e-13);
        assert!((fp.intercept_us - 0.2).abs() < 1e-13);
        assert!(fp.se_velocity_km_s.unwrap() < 1e-12);
        assert!((fp.r_squared - 1.0).abs() < 1e-15);
        assert_eq!(fp.n_used, 10);
        let ratios = travel_time_ratios(&x, &tp, &ts, &fp, &fs).unwrap();
        for r in &ratios {
            assert!((r.ratio.unwrap() - vp / vs).abs() < 1e-11, "{:?}", r);
        }
        let nu = poisson_from_velocities(vp, vs).unwrap();
        assert!((nu - (1.0 - 2.0 / (vp / vs).powi(2))).abs() < 1e-15);
    }

    #[test]
    fn noisy_moveout_interval_and_se() {
        // Linear model, so the Student-t interval is exact: check that the
        // velocity's 95% interval is the inverse-slowness image and brackets v.
        let x = [2.0, 4.0, 6.0, 8.0, 10.0];
        let e = [0.002, -0.001, 0.0015, -0.002, 0.0005];
        let t: Vec<Option<f64>> = x
            .iter()
            .zip(e)
            .map(|(x, e)| Some(0.1 + x / 3.0 + e))
            .collect();
        let f = fit_velocity(&x, &t, &VelocityFitOptions::default()).unwrap();
        let (lo, hi) = f.ci95_velocity_km_s.unwrap();
        assert!(lo < f.velocity_km_s && f.velocity_km_s < hi);
        let q = student_t_quantile(0.975, 3.0);
        let se = f.se_slowness_us_per_mm.unwrap();
        assert!((1.0 / lo - (f.slowness_us_per_mm + q * se)).abs() < 1e-12);
        let se_v = f.se_velocity_km_s.unwrap();
        assert!((se_v - se / f.slowness_us_per_mm.powi(2)).abs() < 1e-15);
    }

    #[test]
    fn missing_picks_are_skipped_and_bad_inputs_rejected() {
        let x = [0.0, 2.0, 4.0, 6.0];
        let t = [None, Some(1.0), None, Some(2.0)];
        let f = fit_velocity(&x, &t, &VelocityFitOptions::default()).unwrap();
        assert_eq!(f.n_used, 2);
        assert!((f.velocity_km_s - 4.0).abs() < 1e-14);
        assert_eq!(f.se_velocity_km_s, None);
        assert_eq!(f.ci95_velocity_km_s, None);
        let e = fit_velocity(
            &x,
            &[None, Some(1.0), None, None],
            &VelocityFitOptions::default(),
        )
        .unwrap_err();
        assert!(matches!(e, SignalError::TooFewPoints { got: 1, .. }));
        let e = fit_velocity(
            &[3.0, 3.0, 3.0],
            &[Some(1.0), Some(1.1), Some(1.2)],
            &VelocityFitOptions::default(),
        )
        .unwrap_err();
        assert!(
            matches!(e, SignalError::SpanTooSmall { distinct: 1, .. }),
            "{e}"
        );
        let e = fit_velocity(
            &[2.0, 2.5],
            &[Some(1.0), Some(1.1)],
            &VelocityFitOptions { min_span_mm: 1.0 },
        )
        .unwrap_err();
        assert!(e.to_string().contains("span"), "{e}");
        let e = fit_velocity(
            &[2.0, 4.0],
            &[Some(2.0), Some(1.0)],
            &VelocityFitOptions::default(),
        )
        .unwrap_err();
        assert!(matches!(e, SignalError::NonPositiveSlowness { .. }));
        assert!(fit_velocity(
            &[2.0, f64::NAN],
            &[Some(2.0), Some(1.0)],
            &VelocityFitOptions::default()
        )
        .is_err());
        assert!(fit_velocity(
            &[2.0, 4.0],
            &[Some(2.0), Some(f64::NAN)],
            &VelocityFitOptions::default()
        )
        .is_err());
        assert!(fit_velocity(
            &[2.0],
            &[Some(2.0), Some(1.0)],
            &VelocityFitOptions::default()
        )
        .is_err());
        // At the source (offset 0) the reduced time is ≤ 0: no ratio.
        let tp = [Some(0.2), Some(1.0), Some(1.5), Some(2.0)];
        let ts = [Some(0.3), Some(1.5), None, Some(3.0)];
        let fp = fit_velocity(&x, &tp, &VelocityFitOptions::default()).unwrap();
        let fs = fit_velocity(&x, &ts, &VelocityFitOptions::default()).unwrap();
        let r = travel_time_ratios(&x, &tp, &ts, &fp, &fs).unwrap();
        assert_eq!(r[2].ratio, None);
        assert!(poisson_from_velocities(1.0, 0.0).is_err());
    }
}
