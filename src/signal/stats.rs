//! Student-t distribution for confidence intervals of the fits.
//!
//! ln Γ by the Lanczos approximation (g = 7, 9 terms, ~1e-15 relative), the
//! regularised incomplete beta function I_x(a, b) by its continued fraction
//! (modified Lentz), and P(T ≤ t) = 1 − ½ I_{ν/(ν+t²)}(ν/2, ½) for t ≥ 0.

/// Two-sided 95% quantile of the standard normal distribution, z₀.₉₇₅.
pub(crate) const Z_975: f64 = 1.959_963_984_540_054;

/// Degrees of freedom above which the t distribution is evaluated at this
/// value (quantiles then differ from ν = ∞ by < 1e-7 relative).
const NU_CAP: f64 = 1e7;

fn ln_gamma(x: f64) -> f64 {
    const G: f64 = 7.0;
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        // Reflection: Γ(x)Γ(1 − x) = π / sin(πx).
        let pi = std::f64::consts::PI;
        return (pi / (pi * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut a = C[0];
    for (i, c) in C.iter().enumerate().skip(1) {
        a += c / (x + i as f64);
    }
    let t = x + G + 0.5;
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
}

/// Continued fraction of the incomplete beta function (modified Lentz).
fn beta_cf(a: f64, b: f64, x: f64) -> f64 {
    const FPMIN: f64 = 1e-300;
    let (qab, qap, qam) = (a + b, a + 1.0, a - 1.0);
    let mut c = 1.0;
    let mut d = 1.0 - qab * x / qap;
    if d.abs() < FPMIN {
        d = FPMIN;
    }
    d = 1.0 / d;
    let mut h = d;
    for m in 1..100_000 {
        let m = m as f64;
        let m2 = 2.0 * m;
        let aa = m * (b - m) * x / ((qam + m2) * (a + m2));
        d = 1.0 + aa * d;
        if d.abs() < FPMIN {
            d = FPMIN;
        }
        c = 1.0 + aa / c;
        if c.abs() < FPMIN {
            c = FPMIN;
        }
        d = 1.0 / d;
        h *= d * c;
        let aa = -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2));
        d = 1.0 + aa * d;
        if d.abs() < FPMIN {
            d = FPMIN;
        }
        c = 1.0 + aa / c;
        if c.abs() < FPMIN {
            c = FPMIN;
        }
        d = 1.0 / d;
        let del = d * c;
        h *= del;
        if (del - 1.0).abs() < 1e-16 {
            break;
        }
    }
    h
}

/// Regularised incomplete beta function I_x(a, b), a, b > 0, x ∈ [0, 1].
fn beta_inc(a: f64, b: f64, x: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    if x >= 1.0 {
        return 1.0;
    }
    let ln_bt = ln_gamma(a + b) - ln_gamma(a) - ln_gamma(b) + a * x.ln() + b * (1.0 - x).ln();
    let bt = ln_bt.exp();
    if x < (a + 1.0) / (a + b + 2.0) {
        bt * beta_cf(a, b, x) / a
    } else {
        1.0 - bt * beta_cf(b, a, 1.0 - x) / b
    }
}

/// P(T ≤ t) for Student's t with `nu` > 0 degrees of freedom.
pub(crate) fn student_t_cdf(t: f64, nu: f64) -> f64 {
    let nu = nu.min(NU_CAP);
    let tail = 0.5 * beta_inc(0.5 * nu, 0.5, nu / (nu + t * t));
    if t >= 0.0 {
        1.0 - tail
    } else {
        tail
    }
}

/// The p-quantile (0.5 ≤ p < 1) of Student's t with `nu` > 0 degrees of
/// freedom, by bisection of the CDF to ~1e-15 relative.
pub(crate) fn student_t_quantile(p: f64, nu: f64) -> f64 {
    let (mut lo, mut hi) = (0.0f64, 2.0f64);
    while student_t_cdf(hi, nu) < p && hi < 1e300 {
        lo = hi;
        hi *= 2.0;
    }
    for _ in 0..2000 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if student_t_cdf(mid, nu) < p {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ln_gamma_known_values() {
        // Γ(1/2) = √π, Γ(10) = 9! = 362880, Γ(0.1) = 9.513507698668732.
        assert!((ln_gamma(0.5) - std::f64::consts::PI.sqrt().ln()).abs() < 1e-14);
        assert!((ln_gamma(10.0) - 362_880f64.ln()).abs() < 1e-13);
        assert!((ln_gamma(0.1) - 9.513_507_698_668_732f64.ln()).abs() < 1e-13);
    }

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
