//! Fit of the MCST dispersion relation ω² = k²c₀²(1 + l²k²) (paper Eq. 32).
//!
//! **Model.** In the linear form y = ω²/k² = A + B·x with x = k², the
//! parameters are A = c₀² and B = c₀²l². The fit is weighted least squares in
//! that form, then c₀ = √A and l² = B/A with first-order error propagation:
//! var c₀ = var A/(4A), var l² = (B/A²)² var A + var B/A² − 2(B/A³) cov(A, B),
//! se l = se l²/(2l) when l² > 0. l² is reported as fitted, negative values
//! included (data curving below the classical line, as the lattice's softening
//! S branch does); l and c₀ are `Some` only when l² > 0 and A > 0.
//!
//! **Weighting** (effective variance, Orear 1982). A point (k, ω) has
//! independent Gaussian errors σ_k, σ_ω. The residual r = ω²/k² − A − Bk²
//! then has, to first order, variance
//! σ_r² = (2ω̂/k²)² σ_ω² + (2A/k + 4Bk)² σ_k²,
//! with ω̂² = k²(A + Bk²) the model value. Weights w = 1/σ_r² use the model ω̂,
//! not the measured ω, so the noise does not enter the weights; since the
//! weights depend on (A, B) the fit is iterated (from ω̂ = ω) until A and B
//! change by < 1e-13 relative or `max_iterations` is reached (reported). This
//! is what makes the linear form equivalent, to first order, to the nonlinear
//! least-squares fit of ω itself. An unweighted fit of ω²/k² would not be: for
//! a constant σ_ω the error of y is 2ωσ_ω/k² ≈ 2c₀σ_ω/k, largest at small k, so
//! equal weights give the noisiest points the most leverage on A and the
//! homoscedastic standard errors would be wrong.
//! When every σ is zero, σ_ω = 1 is used for all points (equal, unknown noise
//! on ω); `absolute_sigma` must then be false.
//!
//! **Scale.** With `absolute_sigma = false` the covariance is scaled by
//! χ²/(n − 2) and the 95% intervals use Student's t with n − 2 degrees of
//! freedom; with `absolute_sigma = true` the σ are taken as true standard
//! deviations and the normal quantile 1.96 is used.

use serde::{Deserialize, Serialize};

use super::regress::weighted_line;
use super::stats::{student_t_quantile, Z_975};
use super::SignalError;

/// One (k, ω) measurement with its standard deviations.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DispersionPoint {
    /// Wave number k (1/mm, > 0).
    pub k_per_mm: f64,
    /// Angular frequency ω (rad/µs, > 0).
    pub omega_rad_us: f64,
    /// Standard deviation of k (1/mm, ≥ 0). Default 0.
    #[serde(default)]
    pub sigma_k: f64,
    /// Standard deviation of ω (rad/µs, ≥ 0). Default 0.
    #[serde(default)]
    pub sigma_omega: f64,
}

impl DispersionPoint {
    /// A point with no stated errors.
    pub fn new(k_per_mm: f64, omega_rad_us: f64) -> Self {
        Self {
            k_per_mm,
            omega_rad_us,
            sigma_k: 0.0,
            sigma_omega: 0.0,
        }
    }
}

/// Options of [`fit_eq32`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Eq32FitOptions {
    /// Treat the σ as absolute standard deviations (true) or as relative
    /// weights with the scale estimated from the residuals (false). Default false.
    pub absolute_sigma: bool,
    /// Maximum reweighting iterations (≥ 1). Default 50.
    pub max_iterations: usize,
}

impl Default for Eq32FitOptions {
    fn default() -> Self {
        Self {
            absolute_sigma: false,
            max_iterations: 50,
        }
    }
}

/// Result of the Eq. 32 fit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Eq32Fit {
    /// A = c₀² (km²/s²).
    pub c0_sq: f64,
    /// c₀ = √A (km/s), `None` if A ≤ 0.
    pub c0_km_s: Option<f64>,
    /// Standard error of c₀ (km/s).
    pub se_c0_km_s: Option<f64>,
    /// 95% interval of c₀ (km/s).
    pub ci95_c0_km_s: Option<(f64, f64)>,
    /// l² = B/A (mm²), possibly negative, never clamped.
    pub l_sq_mm2: f64,
    /// Standard error of l² (mm²).
    pub se_l_sq_mm2: Option<f64>,
    /// 95% interval of l² (mm²).
    pub ci95_l_sq_mm2: Option<(f64, f64)>,
    /// l = √(l²) (mm), only when l² > 0.
    pub l_mm: Option<f64>,
    /// Standard error of l (mm), only when l² > 0.
    pub se_l_mm: Option<f64>,
    /// B = c₀²l² (km²·mm²/s²).
    pub b: f64,
    /// Covariance of (A, B) as used for the errors: [var A, cov, var B]; `None` when n = 2 and the scale is estimated.
    pub cov_ab: Option<[f64; 3]>,
    /// Weighted residual sum of squares χ².
    pub chi2: f64,
    /// Degrees of freedom n − 2.
    pub dof: usize,
    /// Number of points.
    pub n: usize,
    /// Reweighting iterations done.
    pub iterations: usize,
    /// Whether the reweighting converged within `max_iterations`.
    pub converged: bool,
}

/// Fits ω² = k²c₀²(1 + l²k²) to `points` (module docs).
pub fn fit_eq32(
    points: &[DispersionPoint],
    options: &Eq32FitOptions,
) -> Result<Eq32Fit, SignalError> {
    let n = points.len();
    if n < 2 {
        return Err(SignalError::TooFewPoints {
            what: "Eq. 32 fit",
            got: n,
            needed: 2,
        });
    }
    if options.max_iterations == 0 {
        return Err(SignalError::InvalidParameter {
            name: "max_iterations",
            value: 0.0,
            allowed: ">= 1",
        });
    }
    let bad = |index: usize, value: f64, reason: &'static str| SignalError::InvalidPoint {
        what: "dispersion points",
        index,
        value,
        reason,
    };
    for (i, p) in points.iter().enumerate() {
        if !(p.k_per_mm.is_finite() && p.k_per_mm > 0.0) {
            return Err(bad(
                i,
                p.k_per_mm,
                "wave number must be finite and > 0 (1/mm)",
            ));
        }
        if !(p.omega_rad_us.is_finite() && p.omega_rad_us > 0.0) {
            return Err(bad(
                i,
                p.omega_rad_us,
                "angular frequency must be finite and > 0 (rad/us)",
            ));
        }
        if !(p.sigma_k.is_finite() && p.sigma_k >= 0.0) {
            return Err(bad(i, p.sigma_k, "sigma_k must be finite and >= 0"));
        }
        if !(p.sigma_omega.is_finite() && p.sigma_omega >= 0.0) {
            return Err(bad(i, p.sigma_omega, "sigma_omega must be finite and >= 0"));
        }
    }
    let all_zero = points
        .iter()
        .all(|p| p.sigma_k == 0.0 && p.sigma_omega == 0.0);
    if all_zero && options.absolute_sigma {
        return Err(SignalError::InvalidParameter {
            name: "absolute_sigma",
            value: 1.0,
            allowed: "false when no point states sigma_k or sigma_omega",
        });
    }
    if !all_zero {
        if let Some(i) = points
            .iter()
            .position(|p| p.sigma_k == 0.0 && p.sigma_omega == 0.0)
        {
            return Err(bad(
                i,
                0.0,
                "sigma_k and sigma_omega are both 0 while other points state errors",
            ));
        }
    }
    let x: Vec<f64> = points.iter().map(|p| p.k_per_mm * p.k_per_mm).collect();
    let y: Vec<f64> = points
        .iter()
        .map(|p| (p.omega_rad_us / p.k_per_mm).powi(2))
        .collect();
    let distinct = {
        let mut v = x.clone();
        v.sort_by(f64::total_cmp);
        1 + v.windows(2).filter(|w| w[1] != w[0]).count()
    };
    let span_err = |span: f64| SignalError::SpanTooSmall {
        what: "Eq. 32 fit (k^2)",
        span,
        distinct,
        required: f64::MIN_POSITIVE,
    };
    if distinct < 2 {
        return Err(span_err(0.0));
    }
    let sig_w = |p: &DispersionPoint| if all_zero { 1.0 } else { p.sigma_omega };
    // Weights from model ω̂ (measured ω on the first pass) and current (A, B).
    let weights = |a: f64, b: f64, first: bool, w: &mut [f64]| {
        for ((wi, p), xi) in w.iter_mut().zip(points).zip(&x) {
            let k = p.k_per_mm;
            let w_hat = if first {
                p.omega_rad_us
            } else {
                let m = xi * (a + b * xi);
                if m > 0.0 {
                    m.sqrt()
                } else {
                    p.omega_rad_us
                }
            };
            let (da, dk) = if first {
                (2.0 * w_hat / (k * k), 2.0 * w_hat * w_hat / (k * k * k))
            } else {
                (2.0 * w_hat / (k * k), 2.0 * a / k + 4.0 * b * k)
            };
            let var = (da * sig_w(p)).powi(2) + (dk * p.sigma_k).powi(2);
            *wi = 1.0 / var;
        }
        // A zero effective variance (σ_ω = 0 where dr/dk vanishes) has no finite weight.
        match w.iter().position(|wi| !(wi.is_finite() && *wi > 0.0)) {
            Some(i) => Err(bad(
                i,
                0.0,
                "effective variance of the point is zero or not finite",
            )),
            None => Ok(()),
        }
    };
    let mut w = vec![0.0; n];
    weights(0.0, 0.0, true, &mut w)?;
    let x_max = x.iter().cloned().fold(f64::MIN, f64::max);
    let span = x_max - x.iter().cloned().fold(f64::MAX, f64::min);
    let mut line = weighted_line(&x, &y, &w).ok_or_else(|| span_err(span))?;
    let mut iterations = 1;
    let mut converged = false;
    while iterations < options.max_iterations {
        weights(line.a, line.b, false, &mut w)?;
        let next = weighted_line(&x, &y, &w).ok_or_else(|| span_err(span))?;
        iterations += 1;
        // Changes relative to A, B measured by its effect B·x_max on y.
        let scale = next.a.abs().max(f64::MIN_POSITIVE);
        let change = ((next.a - line.a).abs() / scale).max((next.b - line.b).abs() * x_max / scale);
        line = next;
        if change < 1e-13 {
            converged = true;
            break;
        }
    }
    let dof = n - 2;
    let s2 = if options.absolute_sigma {
        Some(1.0)
    } else if dof > 0 {
        Some(line.chi2 / dof as f64)
    } else {
        None
    };
    let q = if options.absolute_sigma {
        Z_975
    } else if dof > 0 {
        student_t_quantile(0.975, dof as f64)
    } else {
        f64::NAN
    };
    let (a, b) = (line.a, line.b);
    let cov = s2.map(|s2| [s2 * line.var_a, s2 * line.cov_ab, s2 * line.var_b]);
    let c0 = (a > 0.0).then(|| a.sqrt());
    let se_c0 = match (c0, cov) {
        (Some(c0), Some(cv)) => Some((cv[0]).sqrt() / (2.0 * c0)),
        _ => None,
    };
    let l_sq = b / a;
    let se_l_sq = cov.filter(|_| a != 0.0).map(|cv| {
        let (da, db) = (-b / (a * a), 1.0 / a);
        (da * da * cv[0] + db * db * cv[2] + 2.0 * da * db * cv[1])
            .max(0.0)
            .sqrt()
    });
    let l = (l_sq > 0.0 && l_sq.is_finite()).then(|| l_sq.sqrt());
    let se_l = match (l, se_l_sq) {
        (Some(l), Some(s)) => Some(s / (2.0 * l)),
        _ => None,
    };
    let interval =
        |v: f64, se: Option<f64>| se.filter(|_| q.is_finite()).map(|s| (v - q * s, v + q * s));
    Ok(Eq32Fit {
        c0_sq: a,
        c0_km_s: c0,
        se_c0_km_s: se_c0,
        ci95_c0_km_s: c0.and_then(|c| interval(c, se_c0)),
        l_sq_mm2: l_sq,
        se_l_sq_mm2: se_l_sq,
        ci95_l_sq_mm2: interval(l_sq, se_l_sq),
        l_mm: l,
        se_l_mm: se_l,
        b,
        cov_ab: cov,
        chi2: line.chi2,
        dof,
        n,
        iterations,
        converged,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::signal::stats::student_t_cdf;
    use crate::signal::testutil::SplitMix64;
    use crate::theory::CoupleStress;

    fn mcst_points(c0: f64, l: f64, ks: &[f64]) -> Vec<DispersionPoint> {
        let m = CoupleStress::from_speeds(2.0 * c0, c0, l).unwrap();
        ks.iter()
            .map(|k| DispersionPoint::new(*k, m.omega(*k)))
            .collect()
    }

    fn ks(n: usize, lo: f64, hi: f64) -> Vec<f64> {
        (0..n)
            .map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64)
            .collect()
    }

    #[test]
    fn recovers_noiseless_mcst_parameters() {
        // The paper's l = 71.32 µm with the lattice's c_S = 2.124 km/s, over
        // l·k ∈ [0.07, 1.07]: exact data, so only rounding (1e-6 required).
        let (c0, l) = (2.124, 0.07132);
        let f = fit_eq32(
            &mcst_points(c0, l, &ks(12, 1.0, 15.0)),
            &Eq32FitOptions::default(),
        )
        .unwrap();
        assert!(((f.c0_km_s.unwrap() - c0) / c0).abs() < 1e-6, "{:?}", f);
        assert!(((f.l_mm.unwrap() - l) / l).abs() < 1e-6);
        assert!(f.converged);
        assert!(f.se_l_mm.unwrap() < 1e-9);
    }

    #[test]
    fn downward_curvature_gives_negative_l_squared() {
        // ω² = k²c²(1 − βk²) (softening, like the lattice's S branch): l² = −β,
        // returned unclamped, with no l.
        let (c, beta) = (2.124, 3e-4);
        let pts: Vec<DispersionPoint> = ks(10, 1.0, 20.0)
            .iter()
            .map(|k| DispersionPoint::new(*k, k * c * (1.0 - beta * k * k).sqrt()))
            .collect();
        let f = fit_eq32(&pts, &Eq32FitOptions::default()).unwrap();
        assert!((f.l_sq_mm2 + beta).abs() < 1e-12 * beta.max(1.0), "{:?}", f);
        assert_eq!(f.l_mm, None);
        assert_eq!(f.se_l_mm, None);
        assert!(f.ci95_l_sq_mm2.unwrap().1 < 0.0);
    }

    /// Half-width multiplier q and the 1-σ / 95% coverage of intervals
    /// v ± m·se for the given truth, over `seeds` noisy data sets.
    fn coverage(
        seeds: u64,
        make: impl Fn(&mut SplitMix64) -> Vec<DispersionPoint>,
        opts: &Eq32FitOptions,
        truth: (f64, f64),
    ) -> [f64; 4] {
        let mut hits = [0usize; 4];
        for seed in 0..seeds {
            let mut rng = SplitMix64::new(seed);
            let f = fit_eq32(&make(&mut rng), opts).unwrap();
            assert!(f.converged, "seed {seed}");
            let (c, sc) = (f.c0_km_s.unwrap(), f.se_c0_km_s.unwrap());
            let (l2, sl2) = (f.l_sq_mm2, f.se_l_sq_mm2.unwrap());
            let (ci_c, ci_l) = (f.ci95_c0_km_s.unwrap(), f.ci95_l_sq_mm2.unwrap());
            hits[0] += ((c - truth.0).abs() <= sc) as usize;
            hits[1] += ((l2 - truth.1).abs() <= sl2) as usize;
            hits[2] += (ci_c.0 <= truth.0 && truth.0 <= ci_c.1) as usize;
            hits[3] += (ci_l.0 <= truth.1 && truth.1 <= ci_l.1) as usize;
        }
        hits.map(|h| h as f64 / seeds as f64)
    }

    /// Binomial acceptance: |observed − p| ≤ 3.29·√(p(1 − p)/N), the two-sided
    /// 99.9% normal band, so a correct estimator fails a check with
    /// probability ~1e-3 (and deterministically, given the seeds).
    fn assert_rate(observed: f64, p: f64, n: u64, what: &str) {
        let tol = 3.29 * (p * (1.0 - p) / n as f64).sqrt();
        assert!(
            (observed - p).abs() <= tol,
            "{what}: coverage {observed} vs {p} ± {tol}"
        );
    }

    #[test]
    fn intervals_cover_at_stated_rate_with_omega_noise() {
        // 15 points, k ∈ [2, 14] /mm, c₀ = 2.1 km/s, l = 0.05 mm (lk ≤ 0.7),
        // Gaussian noise σ_ω = 0.05 rad/µs (0.1–1% of ω), σ unknown (estimated
        // scale). For a linear model the ±1·se interval then covers with
        // probability P(|T₁₃| ≤ 1) and the t-based 95% interval with 0.95; the
        // linearisation of ω ↦ ω²/k² and of (A, B) ↦ (c₀, l²) adds only
        // O(σ/ω) ≲ 1% relative changes to the half-widths.
        let (c0, l) = (2.1, 0.05);
        let m = CoupleStress::from_speeds(4.0, c0, l).unwrap();
        let kk = ks(15, 2.0, 14.0);
        let sigma = 0.05;
        let make = |rng: &mut SplitMix64| -> Vec<DispersionPoint> {
            kk.iter()
                .map(|k| DispersionPoint::new(*k, m.omega(*k) + sigma * rng.normal()))
                .collect()
        };
        let n = 1000;
        let rates = coverage(n, make, &Eq32FitOptions::default(), (c0, l * l));
        let p1 = 2.0 * student_t_cdf(1.0, 13.0) - 1.0;
        assert_rate(rates[0], p1, n, "c0 1-sigma");
        assert_rate(rates[1], p1, n, "l^2 1-sigma");
        assert_rate(rates[2], 0.95, n, "c0 95%");
        assert_rate(rates[3], 0.95, n, "l^2 95%");
    }

    #[test]
    fn intervals_cover_at_stated_rate_with_k_noise_and_absolute_sigma() {
        // Noise on k only (as when k = ω/c comes from a measured phase
        // velocity at an exact ω), σ_k = 0.3% of k, given as absolute: the
        // effective-variance weights must carry it through the slope dω/dk.
        // Expected coverage: 0.6827 (±1σ) and 0.95 (±1.96σ).
        let (c0, l) = (2.1, 0.05);
        let m = CoupleStress::from_speeds(4.0, c0, l).unwrap();
        let kk = ks(15, 2.0, 14.0);
        let make = |rng: &mut SplitMix64| -> Vec<DispersionPoint> {
            kk.iter()
                .map(|k| {
                    let s = 3e-3 * k;
                    DispersionPoint {
                        k_per_mm: k + s * rng.normal(),
                        omega_rad_us: m.omega(*k),
                        sigma_k: s,
                        sigma_omega: 0.0,
                    }
                })
                .collect()
        };
        let n = 1000;
        let opts = Eq32FitOptions {
            absolute_sigma: true,
            ..Eq32FitOptions::default()
        };
        let rates = coverage(n, make, &opts, (c0, l * l));
        let p1 = 0.682_689_492_137_086;
        assert_rate(rates[0], p1, n, "c0 1-sigma");
        assert_rate(rates[1], p1, n, "l^2 1-sigma");
        assert_rate(rates[2], 0.95, n, "c0 95%");
        assert_rate(rates[3], 0.95, n, "l^2 95%");
    }

    #[test]
    fn lattice_s_branch_gives_negative_l_squared() {
        // The exact Bloch S branch of the Table 2 lattice (d = 0.08 mm,
        // m = 49.72 mg, I = 0.04 mg·mm², Kn = 77 890, Ks = 15 580 kN/mm) along a
        // bond at f = 0.5…4 MHz. docs/physics.md: v²/c_S² = 1 + βk² with
        // β = −d²/72 − I/(4m) ≈ −0.045 d² at small k, and a free fit over
        // 0.5–4 MHz gives l² ≈ −0.047 d² (quoted to two digits, so ±0.001 d²;
        // measured here −0.0471 d²). kd reaches 0.95 at 4 MHz, which is why the
        // fit differs from the small-k β. A positive l² would fail.
        use crate::theory::longwave::oracle::k_of_lower_s;
        use crate::theory::LatticeLongWave;
        let d = 0.08;
        let lat = LatticeLongWave::new(77_890.0, 15_580.0, 49.72, d, 0.04).unwrap();
        let pts: Vec<DispersionPoint> = (0..8)
            .map(|i| {
                let w = 2.0 * std::f64::consts::PI * (0.5 + 0.5 * i as f64);
                DispersionPoint::new(k_of_lower_s(&lat, w), w)
            })
            .collect();
        let f = fit_eq32(&pts, &Eq32FitOptions::default()).unwrap();
        let l2_d2 = f.l_sq_mm2 / (d * d);
        assert!(f.l_sq_mm2 < 0.0 && f.l_mm.is_none());
        assert!((l2_d2 + 0.047).abs() < 0.001, "l^2/d^2 = {l2_d2}");
        // c₀ tends to the relaxed long-wave c_S.
        let cs = lat.cs(crate::theory::RotationLimit::Relaxed);
        assert!(((f.c0_km_s.unwrap() - cs) / cs).abs() < 0.01, "{:?}", f);
    }

    #[test]
    fn rejects_bad_points() {
        let o = Eq32FitOptions::default();
        assert!(fit_eq32(&[DispersionPoint::new(1.0, 2.0)], &o).is_err());
        let e = fit_eq32(
            &[
                DispersionPoint::new(1.0, 2.0),
                DispersionPoint::new(0.0, 2.0),
            ],
            &o,
        )
        .unwrap_err();
        assert!(e.to_string().contains("dispersion points[1]"), "{e}");
        assert!(fit_eq32(
            &[
                DispersionPoint::new(1.0, 2.0),
                DispersionPoint::new(1.0, 2.1)
            ],
            &o
        )
        .is_err());
        let abs = Eq32FitOptions {
            absolute_sigma: true,
            ..o
        };
        assert!(fit_eq32(
            &[
                DispersionPoint::new(1.0, 2.0),
                DispersionPoint::new(2.0, 4.1)
            ],
            &abs
        )
        .is_err());
        let mixed = [
            DispersionPoint {
                sigma_omega: 0.1,
                ..DispersionPoint::new(1.0, 2.0)
            },
            DispersionPoint::new(2.0, 4.1),
        ];
        assert!(fit_eq32(&mixed, &o).is_err());
        // Two points: exact line, no standard errors with an estimated scale.
        let f = fit_eq32(
            &[
                DispersionPoint::new(1.0, 2.0),
                DispersionPoint::new(2.0, 4.1),
            ],
            &o,
        )
        .unwrap();
        assert_eq!(f.se_c0_km_s, None);
        assert_eq!(f.ci95_l_sq_mm2, None);
    }
}
