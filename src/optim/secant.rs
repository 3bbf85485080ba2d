//! The augmented model of NL2SOL (Dennis, Gay & Welsch 1981): the Hessian of
//! `½‖r‖²` is modelled as `JᵀJ + S`, with `S ≈ Σ rᵢ∇²rᵢ` kept by a structured
//! secant update, and its trust-region step is solved exactly on the small
//! `n × n` system.
//!
//! * [`secant_update`]: NL2SOL's `DS7LUP` update of `S` with the sizing
//!   factor of `DG7LIT` and Fletcher & Al-Baali's choice of the weighting
//!   vector (`JᵀJ s + y#`), so that `S⁺ s = y# = (J⁺ − J)ᵀ r⁺`;
//! * [`SymEigen`]: cyclic Jacobi eigendecomposition of a symmetric matrix
//!   (`n` is the number of free parameters, at most a few tens);
//! * [`SymEigen::trust_step`]: the exact (Moré–Sorensen 1983) solution of
//!   `min ĝᵀs + ½ sᵀĤs` subject to `‖s‖ ≤ Δ` from the eigendecomposition of
//!   `Ĥ`, including the indefinite and the "hard" case.
//!
//! Matrices are row-major `k × k` symmetric `Vec<f64>`. Sequential and
//! deterministic.
#![allow(clippy::needless_range_loop)]

/// `COSMIN` of NL2SOL (`DV7DFL`: `max(1e-6, 100 ε)`): below this cosine
/// between the step and the weighting vector the update is damped.
const COSMIN: f64 = 1e-6;

/// `S ← size·S + u wᵀ + w uᵀ` so that `S⁺ s = y#` (NL2SOL `DS7LUP`), where
/// `size = min(1, |sᵀy#| / |sᵀS s|)` (NL2SOL `DG7LIT`) and the weighting
/// vector is `wchmtd = JᵀJ s + y#` (`jtjs = JᵀJ s` passed in).
pub(crate) fn secant_update(
    smat: &mut [f64],
    n: usize,
    step: &[f64],
    ysharp: &[f64],
    jtjs: &[f64],
) {
    let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
    let norm = |a: &[f64]| dot(a, a).sqrt();
    let ss: Vec<f64> = (0..n)
        .map(|i| (0..n).map(|j| smat[i * n + j] * step[j]).sum())
        .collect();
    let t1 = dot(step, &ss).abs();
    let t = dot(step, ysharp).abs();
    let size = if t < t1 { t / t1 } else { 1.0 };
    let wchmtd: Vec<f64> = jtjs.iter().zip(ysharp).map(|(a, b)| a + b).collect();
    let sdotwm = dot(step, &wchmtd);
    let denmin = COSMIN * norm(step) * norm(&wchmtd);
    let wscale = if denmin != 0.0 {
        (sdotwm / denmin).abs().min(1.0)
    } else {
        1.0
    };
    let tw = if sdotwm != 0.0 { wscale / sdotwm } else { 0.0 };
    let w: Vec<f64> = wchmtd.iter().map(|v| tw * v).collect();
    let tc = 0.5 * (size * dot(step, &ss) - dot(step, ysharp));
    let u: Vec<f64> = (0..n)
        .map(|i| tc * w[i] + ysharp[i] - size * ss[i])
        .collect();
    for i in 0..n {
        for j in 0..n {
            smat[i * n + j] = size * smat[i * n + j] + (u[i] * w[j] + w[i] * u[j]);
        }
    }
}

/// `A = V diag(μ) Vᵀ` for a symmetric `k × k` matrix.
#[derive(Debug, Clone)]
pub(crate) struct SymEigen {
    k: usize,
    /// Eigenvalues `μ_i`.
    pub values: Vec<f64>,
    /// Eigenvectors, row-major: `v[r*k + i]` is component `r` of vector `i`.
    pub vectors: Vec<f64>,
}

impl SymEigen {
    /// Cyclic Jacobi rotations until the off-diagonal part is negligible.
    pub fn new(a: &[f64], k: usize) -> Self {
        let mut a = a.to_vec();
        let mut v = vec![0.0; k * k];
        for i in 0..k {
            v[i * k + i] = 1.0;
        }
        for _sweep in 0..100 {
            let mut off = 0.0;
            let mut diag = 0.0;
            for i in 0..k {
                diag += a[i * k + i] * a[i * k + i];
                for j in i + 1..k {
                    off += a[i * k + j] * a[i * k + j];
                }
            }
            if off == 0.0 || off <= 1e-32 * diag {
                break;
            }
            for p in 0..k {
                for q in p + 1..k {
                    let apq = a[p * k + q];
                    if apq == 0.0 {
                        continue;
                    }
                    let theta = (a[q * k + q] - a[p * k + p]) / (2.0 * apq);
                    let t = if theta.abs() > 1e150 {
                        0.5 / theta
                    } else {
                        theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt())
                    };
                    let c = 1.0 / (t * t + 1.0).sqrt();
                    let s = t * c;
                    for r in 0..k {
                        let (arp, arq) = (a[r * k + p], a[r * k + q]);
                        a[r * k + p] = c * arp - s * arq;
                        a[r * k + q] = s * arp + c * arq;
                    }
                    for r in 0..k {
                        let (apr, aqr) = (a[p * k + r], a[q * k + r]);
                        a[p * k + r] = c * apr - s * aqr;
                        a[q * k + r] = s * apr + c * aqr;
                    }
                    for r in 0..k {
                        let (vrp, vrq) = (v[r * k + p], v[r * k + q]);
                        v[r * k + p] = c * vrp - s * vrq;
                        v[r * k + q] = s * vrp + c * vrq;
                    }
                }
            }
        }
        Self {
            k,
            values: (0..k).map(|i| a[i * k + i]).collect(),
            vectors: v,
        }
    }

    /// `Vᵀ g`.
    fn project(&self, g: &[f64]) -> Vec<f64> {
        let k = self.k;
        (0..k)
            .map(|i| (0..k).map(|r| self.vectors[r * k + i] * g[r]).sum())
            .collect()
    }

    /// Whether every eigenvalue is positive, relative to the largest.
    pub fn positive_definite(&self) -> bool {
        let big = self.values.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
        big > 0.0 && self.values.iter().all(|&v| v > 1e-14 * big)
    }

    /// `Vᵀ g` when `A` is positive definite (the Newton step is then
    /// `−Σ cᵢ/μᵢ vᵢ`).
    fn newton_coefficients(&self, g: &[f64]) -> Option<Vec<f64>> {
        self.positive_definite().then(|| self.project(g))
    }

    /// `gᵀA⁻¹g` when `A` is positive definite.
    pub fn inverse_quadratic(&self, g: &[f64]) -> Option<f64> {
        let c = self.newton_coefficients(g)?;
        Some(c.iter().zip(&self.values).map(|(c, m)| c * c / m).sum())
    }

    /// `‖A⁻¹g‖` when `A` is positive definite.
    pub fn newton_norm(&self, g: &[f64]) -> Option<f64> {
        let c = self.newton_coefficients(g)?;
        Some(
            c.iter()
                .zip(&self.values)
                .map(|(c, m)| (c / m) * (c / m))
                .sum::<f64>()
                .sqrt(),
        )
    }

    /// The minimiser of `gᵀs + ½ sᵀA s` over `‖s‖ ≤ Δ` and its
    /// multiplier `λ ≥ 0` (`(A + λI) s = −g`, `A + λI` positive
    /// semidefinite): the Newton step when `A` is positive definite and the
    /// step fits (`λ = 0`), else `λ` from Moré & Sorensen's Newton
    /// iteration on `1/‖s(λ)‖ − 1/Δ`, safeguarded by bisection, with the
    /// hard case (`g` orthogonal to the lowest eigenvector) completed along
    /// that eigenvector.
    pub fn trust_step(&self, g: &[f64], delta: f64) -> (Vec<f64>, f64) {
        let k = self.k;
        let c = self.project(g);
        let mu = &self.values;
        let build = |lam: f64| -> Vec<f64> {
            let mut s = vec![0.0; k];
            for i in 0..k {
                let coef = -c[i] / (mu[i] + lam);
                if coef != 0.0 {
                    for r in 0..k {
                        s[r] += coef * self.vectors[r * k + i];
                    }
                }
            }
            s
        };
        let phi = |lam: f64| -> f64 {
            c.iter()
                .zip(mu)
                .map(|(&ci, &m)| {
                    if ci == 0.0 {
                        0.0
                    } else {
                        (ci / (m + lam)).powi(2)
                    }
                })
                .sum::<f64>()
                .sqrt()
        };
        let (imin, &mumin) =
            mu.iter()
                .enumerate()
                .fold((0, &f64::INFINITY), |a, b| if b.1 < a.1 { b } else { a });
        if self.positive_definite() && phi(0.0) <= delta {
            return (build(0.0), 0.0);
        }
        let cnorm = c.iter().map(|v| v * v).sum::<f64>().sqrt();
        let lo = (-mumin).max(0.0);
        let mut lam;
        if cnorm == 0.0 {
            lam = lo;
        } else {
            let (mut a, mut b) = (lo, lo + cnorm / delta);
            lam = b;
            for _ in 0..200 {
                let ph = phi(lam);
                if (ph - delta).abs() <= 1e-6 * delta {
                    break;
                }
                if ph > delta {
                    a = lam;
                } else {
                    b = lam;
                }
                let q: f64 = c
                    .iter()
                    .zip(mu)
                    .map(|(&ci, &m)| ci * ci / (m + lam).powi(3))
                    .sum();
                let newton = lam + ph * ph / q * (ph - delta) / delta;
                if b - a <= 4.0 * f64::EPSILON * (a.abs() + b.abs()) {
                    break;
                }
                lam = if newton > a && newton < b && newton.is_finite() {
                    newton
                } else {
                    0.5 * (a + b)
                };
            }
        }
        let mut s = build(lam);
        let sn = s.iter().map(|v| v * v).sum::<f64>().sqrt();
        if sn < delta * (1.0 - 1e-6) && mumin <= 0.0 {
            // Hard case: move along the lowest eigenvector to the boundary,
            // in the direction of descent.
            let tau = (delta * delta - sn * sn).max(0.0).sqrt();
            let sign = if c[imin] > 0.0 { -1.0 } else { 1.0 };
            for r in 0..k {
                s[r] += sign * tau * self.vectors[r * k + imin];
            }
        }
        (s, lam)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn matvec(a: &[f64], x: &[f64], k: usize) -> Vec<f64> {
        (0..k)
            .map(|i| (0..k).map(|j| a[i * k + j] * x[j]).sum())
            .collect()
    }

    #[test]
    fn jacobi_diagonalises() {
        let a = [4.0, 1.0, -2.0, 1.0, 2.0, 0.5, -2.0, 0.5, -3.0];
        let e = SymEigen::new(&a, 3);
        for i in 0..3 {
            let v: Vec<f64> = (0..3).map(|r| e.vectors[r * 3 + i]).collect();
            let av = matvec(&a, &v, 3);
            for r in 0..3 {
                assert!((av[r] - e.values[i] * v[r]).abs() < 1e-13, "{i} {r}");
            }
        }
        let trace: f64 = e.values.iter().sum();
        assert!((trace - 3.0).abs() < 1e-13);
        assert!(!e.positive_definite());
    }

    #[test]
    fn trust_step_newton_boundary_and_indefinite() {
        // Positive definite, step fits: the Newton step.
        let a = [2.0, 0.0, 0.0, 4.0];
        let e = SymEigen::new(&a, 2);
        let (s, lam) = e.trust_step(&[-2.0, -4.0], 10.0);
        assert_eq!(lam, 0.0);
        assert!((s[0] - 1.0).abs() < 1e-14 && (s[1] - 1.0).abs() < 1e-14);
        // Boundary: (A + λ) s = −g with ‖s‖ = Δ.
        let (s, lam) = e.trust_step(&[-2.0, -4.0], 0.5);
        let n = (s[0] * s[0] + s[1] * s[1]).sqrt();
        assert!((n - 0.5).abs() < 1e-6 && lam > 0.0);
        assert!(((2.0 + lam) * s[0] - 2.0).abs() < 1e-12);
        assert!(((4.0 + lam) * s[1] - 4.0).abs() < 1e-12);
        // Indefinite: λ > 1 and on the boundary.
        let a = [-1.0, 0.0, 0.0, 1.0];
        let e = SymEigen::new(&a, 2);
        let (s, lam) = e.trust_step(&[0.1, -1.0], 2.0);
        let n = (s[0] * s[0] + s[1] * s[1]).sqrt();
        assert!((n - 2.0).abs() < 1e-5 && lam > 1.0, "{n} {lam}");
        // Hard case: g orthogonal to the negative-curvature direction.
        let (s, lam) = e.trust_step(&[0.0, -1.0], 2.0);
        let n = (s[0] * s[0] + s[1] * s[1]).sqrt();
        assert!(
            (n - 2.0).abs() < 1e-6 && (lam - 1.0).abs() < 1e-6,
            "{n} {lam}"
        );
    }

    #[test]
    fn secant_update_satisfies_the_secant_condition() {
        let n = 3;
        let mut smat = vec![1.0, 0.2, 0.0, 0.2, 0.5, 0.1, 0.0, 0.1, 0.3];
        let step = [0.3, -0.2, 0.5];
        let ysharp = [0.1, 0.05, -0.2];
        let jtjs = [1.0, -0.4, 0.9];
        secant_update(&mut smat, n, &step, &ysharp, &jtjs);
        let ss = matvec(&smat, &step, n);
        for i in 0..n {
            assert!((ss[i] - ysharp[i]).abs() < 1e-14, "{ss:?}");
            for j in 0..n {
                assert_eq!(smat[i * n + j], smat[j * n + i]);
            }
        }
    }
}
