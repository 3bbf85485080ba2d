//! Regression statistics at the solution and the Student-t quantile (see
//! [`RegressionStatistics`] for the formulas Dakota uses).

use super::qr::QrFactor;

/// Why no statistics are reported.
#[derive(Debug, Clone, PartialEq)]
pub enum StatisticsUnavailable {
    /// `Settings::compute_statistics` was false.
    NotRequested,
    /// The solve ended without residuals (the initial evaluation failed).
    NoResiduals,
    /// `m ≤ n`: no degrees of freedom for `s²`.
    TooFewResiduals {
        /// Number of residuals.
        m: usize,
        /// Number of parameters.
        n: usize,
    },
    /// `JᵀJ` is numerically singular: some parameter combinations are not
    /// determined by the data.
    RankDeficient {
        /// Numerical rank of `J`.
        rank: usize,
        /// Number of parameters.
        n: usize,
    },
    /// The Jacobian at the solution could not be evaluated.
    JacobianFailed {
        /// The failure message.
        message: String,
    },
    /// The computation produced non-finite numbers (overflow).
    NotFinite,
}

/// Linearised regression statistics at the solution, computed the way Dakota's
/// `LeastSq::get_confidence_intervals` does (Dakota `DakotaLeastSq.cpp`):
///
/// * residual variance `s² = ‖r‖² / (m − n)`;
/// * covariance `C = s² (JᵀJ)⁻¹`, formed as `s² P R⁻¹ R⁻ᵀ Pᵀ` from the
///   pivoted QR `J P = Q R` (Dakota uses the unpivoted QR and `R⁻¹`; same
///   matrix);
/// * standard errors `se_j = √C_jj`;
/// * individual (not joint) intervals `x_j ± t_{(1+level)/2, m−n} · se_j`;
///   Dakota prints these for `level = 0.95` as
///   `Confidence Interval for <descriptor> is [ lo, hi ]`.
///
/// Differences from Dakota, by design: Dakota uses `max(m − n, 1)` degrees of
/// freedom and so prints intervals even for `m = n` (where `s²` is
/// meaningless); here `m ≤ n` gives [`StatisticsUnavailable::TooFewResiduals`].
/// A numerically rank-deficient `J` (a diagonal of `R` below
/// `max(m,n)·ε·|R₀₀|`) gives [`StatisticsUnavailable::RankDeficient`] instead
/// of huge or NaN numbers. As in Dakota, parameters sitting on a bound are
/// not treated specially: the intervals are those of the unconstrained
/// linearisation.
///
/// The Student-t quantile is computed here (no statistics crate): the upper
/// tail `Q(t) = ½ I_{ν/(ν+t²)}(ν/2, ½)` with the regularised incomplete beta
/// function `I` evaluated by its continued fraction (modified Lentz), inverted
/// by a bracketed Newton iteration.
#[derive(Debug, Clone, PartialEq)]
pub struct RegressionStatistics {
    /// Degrees of freedom `m − n`.
    pub dof: usize,
    /// `s² = ‖r‖²/(m − n)`, in residual units squared.
    pub residual_variance: f64,
    /// `s² (JᵀJ)⁻¹`, `n × n`, `covariance[i][j]`.
    pub covariance: Vec<Vec<f64>>,
    /// `√diag(covariance)`, in the units of each parameter.
    pub standard_errors: Vec<f64>,
    /// Two-sided level of the intervals (e.g. 0.95).
    pub confidence_level: f64,
    /// Student-t quantile `t_{(1+level)/2, dof}` used for the intervals.
    pub t_quantile: f64,
    /// `[x_j − t·se_j, x_j + t·se_j]` for each parameter.
    pub confidence_intervals: Vec<[f64; 2]>,
}

/// Statistics at the solution, or why they are unavailable.
#[derive(Debug, Clone, PartialEq)]
pub enum Statistics {
    /// Computed.
    Available(RegressionStatistics),
    /// Not computed, with the reason.
    Unavailable(StatisticsUnavailable),
}

impl Statistics {
    /// The statistics if available.
    pub fn available(&self) -> Option<&RegressionStatistics> {
        match self {
            Self::Available(s) => Some(s),
            Self::Unavailable(_) => None,
        }
    }
}

/// Regression statistics from a row-major `m × n` Jacobian
/// (`jacobian[i*n + j] = ∂r_i/∂x_j`), the residuals `r` (length `m`) and the
/// estimate `x` (length `n`). `level` is the two-sided confidence level in
/// `(0, 1)`. Returns `None` for inconsistent lengths or `level` out of range.
pub fn regression_statistics(
    jacobian: &[f64],
    residuals: &[f64],
    x: &[f64],
    level: f64,
) -> Option<Statistics> {
    let m = residuals.len();
    let n = x.len();
    if jacobian.len() != m * n || !(level > 0.0 && level < 1.0) {
        return None;
    }
    let mut colmajor = vec![0.0; m * n];
    for i in 0..m {
        for j in 0..n {
            colmajor[i + j * m] = jacobian[i * n + j];
        }
    }
    Some(statistics_colmajor(&colmajor, m, n, residuals, x, level))
}

/// As [`regression_statistics`], with a column-major Jacobian and checked sizes.
pub(crate) fn statistics_colmajor(
    jac: &[f64],
    m: usize,
    n: usize,
    r: &[f64],
    x: &[f64],
    level: f64,
) -> Statistics {
    use Statistics::Unavailable as U;
    if m <= n {
        return U(StatisticsUnavailable::TooFewResiduals { m, n });
    }
    if jac.iter().chain(r).any(|v| !v.is_finite()) {
        return U(StatisticsUnavailable::NotFinite);
    }
    let dof = m - n;
    let sse: f64 = r.iter().map(|v| v * v).sum();
    let s2 = sse / dof as f64;

    let qr = QrFactor::new(m, n, jac.to_vec());
    let rr = &qr.r;
    let r00 = rr[0].abs();
    let tol = (m.max(n) as f64) * f64::EPSILON * r00;
    let rank = (0..n).take_while(|&j| rr[j + j * n].abs() > tol).count();
    if r00 == 0.0 || rank < n {
        return U(StatisticsUnavailable::RankDeficient { rank, n });
    }
    // R⁻¹ (upper triangular), column by column.
    let mut rinv = vec![0.0; n * n];
    for k in 0..n {
        for i in (0..=k).rev() {
            let mut s = if i == k { 1.0 } else { 0.0 };
            for l in i + 1..=k {
                s -= rr[i + l * n] * rinv[l + k * n];
            }
            rinv[i + k * n] = s / rr[i + i * n];
        }
    }
    // (JᵀJ)⁻¹ = P R⁻¹ R⁻ᵀ Pᵀ.
    let mut cov = vec![vec![0.0; n]; n];
    for a in 0..n {
        for b in 0..n {
            let mut s = 0.0;
            for k in a.max(b)..n {
                s += rinv[a + k * n] * rinv[b + k * n];
            }
            cov[qr.ipvt[a]][qr.ipvt[b]] = s2 * s;
        }
    }
    let se: Vec<f64> = (0..n).map(|j| cov[j][j].sqrt()).collect();
    let Some(t) = student_t_quantile(0.5 + 0.5 * level, dof as f64) else {
        return U(StatisticsUnavailable::NotFinite);
    };
    if se
        .iter()
        .chain(cov.iter().flatten())
        .any(|v| !v.is_finite())
    {
        return U(StatisticsUnavailable::NotFinite);
    }
    let confidence_intervals = x
        .iter()
        .zip(&se)
        .map(|(&xj, &sj)| [xj - t * sj, xj + t * sj])
        .collect();
    Statistics::Available(RegressionStatistics {
        dof,
        residual_variance: s2,
        covariance: cov,
        standard_errors: se,
        confidence_level: level,
        t_quantile: t,
        confidence_intervals,
    })
}

/// `ln Γ(x)` for `x > 0` (Lanczos, g = 7, 9 terms; relative error ≈ 1e-15).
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
        // Reflection: Γ(x)Γ(1−x) = π / sin(πx).
        let pi = std::f64::consts::PI;
        return (pi / (pi * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut a = C[0];
    let t = x + G + 0.5;
    for (i, &c) in C.iter().enumerate().skip(1) {
        a += c / (x + i as f64);
    }
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
}

/// Continued fraction of the incomplete beta function (modified Lentz).
fn beta_cf(a: f64, b: f64, x: f64) -> f64 {
    const TINY: f64 = 1e-300;
    let qab = a + b;
    let qap = a + 1.0;
    let qam = a - 1.0;
    let mut c = 1.0;
    let mut d = 1.0 - qab * x / qap;
    if d.abs() < TINY {
        d = TINY;
    }
    d = 1.0 / d;
    let mut h = d;
    for m in 1..=100_000 {
        let m = m as f64;
        let m2 = 2.0 * m;
        let aa = m * (b - m) * x / ((qam + m2) * (a + m2));
        d = 1.0 + aa * d;
        if d.abs() < TINY {
            d = TINY;
        }
        c = 1.0 + aa / c;
        if c.abs() < TINY {
            c = TINY;
        }
        d = 1.0 / d;
        h *= d * c;
        let aa = -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2));
        d = 1.0 + aa * d;
        if d.abs() < TINY {
            d = TINY;
        }
        c = 1.0 + aa / c;
        if c.abs() < TINY {
            c = TINY;
        }
        d = 1.0 / d;
        let del = d * c;
        h *= del;
        if (del - 1.0).abs() <= 1e-16 {
            break;
        }
    }
    h
}

/// Regularised incomplete beta `I_x(a, b)`, with `y = 1 − x` passed
/// separately so that neither tail loses accuracy to cancellation.
fn inc_beta(a: f64, b: f64, x: f64, y: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    if y <= 0.0 {
        return 1.0;
    }
    let ln_front = ln_gamma(a + b) - ln_gamma(a) - ln_gamma(b) + a * x.ln() + b * y.ln();
    let front = ln_front.exp();
    if x < (a + 1.0) / (a + b + 2.0) {
        front * beta_cf(a, b, x) / a
    } else {
        1.0 - front * beta_cf(b, a, y) / b
    }
}

/// Upper tail `P(T > t)` of Student's t with `nu` degrees of freedom, `t ≥ 0`.
fn t_upper_tail(t: f64, nu: f64) -> f64 {
    let t2 = t * t;
    let x = nu / (nu + t2);
    let y = t2 / (nu + t2);
    0.5 * inc_beta(0.5 * nu, 0.5, x, y)
}

/// P(T ≤ t) of Student's t with `nu` > 0 degrees of freedom.
pub fn student_t_cdf(t: f64, nu: f64) -> f64 {
    let tail = t_upper_tail(t.abs(), nu);
    if t >= 0.0 {
        1.0 - tail
    } else {
        tail
    }
}

/// Density of Student's t with `nu` degrees of freedom.
fn t_pdf(t: f64, nu: f64) -> f64 {
    let ln = ln_gamma(0.5 * (nu + 1.0))
        - ln_gamma(0.5 * nu)
        - 0.5 * (nu * std::f64::consts::PI).ln()
        - 0.5 * (nu + 1.0) * (t * t / nu).ln_1p();
    ln.exp()
}

/// Quantile `t` with `P(T ≤ t) = p` of Student's t distribution with `dof`
/// degrees of freedom (`dof > 0`, need not be an integer). `None` when
/// `p ∉ (0, 1)` or `dof` is not a positive finite number.
///
/// Accuracy: relative error ≲ 1e-13 for `dof ≤ 1000` (limited by `ln Γ`
/// differences for large `dof`).
pub fn student_t_quantile(p: f64, dof: f64) -> Option<f64> {
    if !(p > 0.0 && p < 1.0 && dof > 0.0 && dof.is_finite()) {
        return None;
    }
    if p == 0.5 {
        return Some(0.0);
    }
    // Upper-tail probability q < 1/2; 1 − p is exact for p ∈ [0.5, 1).
    let (q, sign) = if p > 0.5 { (1.0 - p, 1.0) } else { (p, -1.0) };
    let mut lo = 0.0_f64;
    let mut hi = 1.0_f64;
    while t_upper_tail(hi, dof) > q {
        lo = hi;
        hi *= 2.0;
        if hi > 1e300 {
            return None;
        }
    }
    let mut t = 0.5 * (lo + hi);
    for _ in 0..500 {
        let f = t_upper_tail(t, dof) - q;
        if f > 0.0 {
            lo = t;
        } else if f < 0.0 {
            hi = t;
        } else {
            break;
        }
        // Q is decreasing with Q' = −pdf, so Newton is t + f/pdf.
        let pdf = t_pdf(t, dof);
        let mut next = if pdf > 0.0 { t + f / pdf } else { f64::NAN };
        if !(next > lo && next < hi) {
            next = 0.5 * (lo + hi);
        }
        let done = (next - t).abs() <= 2.0 * f64::EPSILON * t;
        t = next;
        if done || hi - lo <= 2.0 * f64::EPSILON * hi {
            break;
        }
    }
    Some(sign * t)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rel(a: f64, b: f64) -> f64 {
        ((a - b) / b).abs()
    }

    /// Closed forms: ν = 1 is Cauchy, `t = tan(π(p − ½)) = 1/tan(π(1 − p))`
    /// (the second form is well conditioned for p → 1); ν = 2 gives
    /// `t = (2p − 1)/√(2p(1 − p))`; ν = 4 gives
    /// `t = 2√(cos(⅓ arccos √α)/√α − 1)`, `α = 4p(1 − p)` (for p > ½).
    /// Tolerance 1e-13: the closed forms are accurate to a few ulps and the
    /// quantile is iterated to machine precision.
    #[test]
    fn t_quantile_matches_closed_forms() {
        for &p in &[0.6, 0.75, 0.9, 0.95, 0.975, 0.995, 0.9995, 0.999_999] {
            let t1 = 1.0 / (std::f64::consts::PI * (1.0 - p)).tan();
            let t2 = (2.0 * p - 1.0) / (2.0 * p * (1.0 - p)).sqrt();
            let alpha: f64 = 4.0 * p * (1.0 - p);
            let t4 = 2.0 * (((alpha.sqrt()).acos() / 3.0).cos() / alpha.sqrt() - 1.0).sqrt();
            for (nu, exact) in [(1.0, t1), (2.0, t2), (4.0, t4)] {
                let t = student_t_quantile(p, nu).unwrap();
                assert!(rel(t, exact) < 1e-13, "nu={nu} p={p}: {t} vs {exact}");
                let tl = student_t_quantile(1.0 - p, nu).unwrap();
                assert!(rel(tl, -exact) < 1e-12, "lower tail nu={nu} p={p}");
            }
        }
    }

    /// Table values of t_{0.975,ν} (printed tables, e.g. Abramowitz & Stegun
    /// Table 26.10, give 12.706, 4.303, 3.182, 2.776, 2.571, 2.365, 2.228,
    /// 2.086, 2.042, 1.984); the 16-digit values were computed with mpmath
    /// 1.3.0 at 30 digits (`betainc` inverted by `findroot`). Tolerance 1e-12.
    #[test]
    fn t_quantile_matches_table() {
        let table = [
            (3.0, 0.975, 3.182_446_305_284_263),
            (5.0, 0.975, 2.570_581_835_636_314_8),
            (7.0, 0.975, 2.364_624_251_592_785),
            (10.0, 0.975, 2.228_138_851_986_274_2),
            (20.0, 0.975, 2.085_963_447_265_864_4),
            (30.0, 0.975, 2.042_272_456_301_238),
            (100.0, 0.975, 1.983_971_518_523_552),
            (1000.0, 0.975, 1.962_339_080_826_408),
            (3.0, 0.995, 5.840_909_309_733_355),
            (10.0, 0.995, 3.169_272_672_616_951),
            (30.0, 0.9, 1.310_415_025_391_395_7),
        ];
        for (nu, p, expected) in table {
            let t = student_t_quantile(p, nu).unwrap();
            assert!(rel(t, expected) < 1e-12, "nu={nu} p={p}: {t} vs {expected}");
        }
    }

    #[test]
    fn t_quantile_rejects_bad_input() {
        assert_eq!(student_t_quantile(0.0, 3.0), None);
        assert_eq!(student_t_quantile(1.0, 3.0), None);
        assert_eq!(student_t_quantile(f64::NAN, 3.0), None);
        assert_eq!(student_t_quantile(0.9, 0.0), None);
        assert_eq!(student_t_quantile(0.9, f64::INFINITY), None);
        assert_eq!(student_t_quantile(0.5, 3.0), Some(0.0));
    }

    /// `ln Γ` at known values: Γ(1/2) = √π, Γ(5) = 24, Γ(10.5) from
    /// Γ(n + ½) = (2n)! √π / (4ⁿ n!). Tolerance 1e-14 absolute.
    #[test]
    fn ln_gamma_known_values() {
        let pi = std::f64::consts::PI;
        assert!((ln_gamma(0.5) - 0.5 * pi.ln()).abs() < 1e-14);
        assert!((ln_gamma(5.0) - 24f64.ln()).abs() < 1e-14);
        // (20)! √π / (4^10 · 10!)
        let f20: f64 = (1..=20).map(|k| k as f64).product();
        let f10: f64 = (1..=10).map(|k| k as f64).product();
        let g105 = (f20 * pi.sqrt() / (4f64.powi(10) * f10)).ln();
        assert!((ln_gamma(10.5) - g105).abs() < 1e-13);
    }

    /// Straight line y = a + b t through t = 0..3, y = 1.1 2.9 5.2 6.8
    /// (the Dakota NL2SOL fixture in docs/dakota-protocol.md §4): OLS gives (1.09, 1.94),
    /// SSE = 0.082, s² = 0.041 and (XᵀX)⁻¹ = [[0.7, −0.3], [−0.3, 0.2]], so
    /// C = [[0.0287, −0.0123], [−0.0123, 0.0082]] exactly. Tolerance 1e-14
    /// relative (a 2 × 2 QR in double precision).
    #[test]
    fn covariance_of_straight_line_is_ols() {
        let t = [0.0, 1.0, 2.0, 3.0];
        let y = [1.1, 2.9, 5.2, 6.8];
        let (a, b) = (1.09, 1.94);
        let r: Vec<f64> = t.iter().zip(&y).map(|(&t, &y)| a + b * t - y).collect();
        let jac: Vec<f64> = t.iter().flat_map(|&t| [1.0, t]).collect();
        let s = regression_statistics(&jac, &r, &[a, b], 0.95).unwrap();
        let s = s.available().expect("available").clone();
        assert_eq!(s.dof, 2);
        assert!(rel(s.residual_variance, 0.041) < 1e-13);
        let expected = [[0.0287, -0.0123], [-0.0123, 0.0082]];
        for (row, erow) in s.covariance.iter().zip(&expected) {
            for (&c, &e) in row.iter().zip(erow) {
                assert!(rel(c, e) < 1e-13, "{c} vs {e}");
            }
        }
        let t975 = 4.302_652_729_749_464; // (2p−1)/√(2p(1−p)) at p = 0.975
        assert!(rel(s.t_quantile, t975) < 1e-14);
        let half = t975 * 0.0287f64.sqrt();
        assert!(rel(s.confidence_intervals[0][0], a - half) < 1e-13);
        assert!(rel(s.confidence_intervals[0][1], a + half) < 1e-13);
    }

    #[test]
    fn covariance_unavailable_cases() {
        // m = n.
        let s = regression_statistics(&[1.0, 0.0, 0.0, 1.0], &[0.1, 0.2], &[1.0, 2.0], 0.95);
        assert_eq!(
            s,
            Some(Statistics::Unavailable(
                StatisticsUnavailable::TooFewResiduals { m: 2, n: 2 }
            ))
        );
        // Two identical columns: rank 1.
        let jac = [1.0, 1.0, 2.0, 2.0, 3.0, 3.0];
        let s = regression_statistics(&jac, &[0.1, 0.2, 0.3], &[1.0, 2.0], 0.95);
        assert_eq!(
            s,
            Some(Statistics::Unavailable(
                StatisticsUnavailable::RankDeficient { rank: 1, n: 2 }
            ))
        );
        // Wrong sizes.
        assert_eq!(regression_statistics(&jac, &[0.1], &[1.0, 2.0], 0.95), None);
    }
}
