//! Student-t distribution for the confidence intervals of the fits: the one implementation in
//! [`crate::optim`] (ln Γ, the regularised incomplete beta function), with ν capped for the
//! normal limit.

/// Two-sided 95% quantile of the standard normal distribution, z₀.₉₇₅.
pub(crate) const Z_975: f64 = 1.959_963_984_540_054;

/// Degrees of freedom above which the t distribution is evaluated at this
/// value (quantiles then differ from ν = ∞ by < 1e-7 relative).
const NU_CAP: f64 = 1e7;

/// P(T ≤ t) for Student's t with `nu` > 0 degrees of freedom.
#[cfg_attr(not(test), allow(dead_code))]
pub(crate) fn student_t_cdf(t: f64, nu: f64) -> f64 {
    crate::optim::student_t_cdf(t, nu.min(NU_CAP))
}

/// The p-quantile (0 < p < 1) of Student's t with `nu` > 0 degrees of freedom; NaN outside
/// that domain.
pub(crate) fn student_t_quantile(p: f64, nu: f64) -> f64 {
    crate::optim::student_t_quantile(p, nu.min(NU_CAP)).unwrap_or(f64::NAN)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn t_cdf_exact_small_nu() {
        // ν = 1 (Cauchy): F(t) = ½ + atan(t)/π. ν = 2: F(t) = ½ + t/(2√(2 + t²)).
        for &t in &[-3.0, -0.5, 0.0, 0.7, 1.0, 4.0, 30.0] {
            let c1 = 0.5 + f64::atan(t) / std::f64::consts::PI;
            let c2 = 0.5 + t / (2.0 * (2.0 + t * t).sqrt());
            assert!((student_t_cdf(t, 1.0) - c1).abs() < 1e-13, "t {t}");
            assert!((student_t_cdf(t, 2.0) - c2).abs() < 1e-13, "t {t}");
        }
    }

    #[test]
    fn t_quantiles_match_tables() {
        // Standard table values of t_{0.975, ν}.
        let table = [
            (1.0, 12.706_204_736_174_707),
            (2.0, 4.302_652_729_749_464),
            (10.0, 2.228_138_851_986_273_5),
            (30.0, 2.042_272_456_301_238),
        ];
        for (nu, q) in table {
            let got = student_t_quantile(0.975, nu);
            assert!(((got - q) / q).abs() < 1e-12, "nu {nu}: {got} vs {q}");
        }
        // ν → ∞ tends to the normal quantile.
        let big = student_t_quantile(0.975, 1e9);
        assert!((big - Z_975).abs() < 1e-6, "{big}");
    }
}
