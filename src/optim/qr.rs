//! Dense linear algebra of the Levenberg–Marquardt step, following MINPACK
//! (Moré, Garbow, Hillstrom 1980; Moré 1978):
//!
//! * [`QrFactor`]: Householder QR with column pivoting, `J P = Q R`
//!   (MINPACK `qrfac`), with `Qᵀ b` applied from the stored reflectors;
//! * [`lmpar`]: the Levenberg–Marquardt parameter `λ` such that the solution
//!   `p(λ)` of `min ‖J p + r‖² + λ‖D p‖²` has `‖D p‖ ≈ Δ` (within 10 %), by
//!   Moré's safeguarded Newton iteration on `φ(λ) = ‖D p(λ)‖ − Δ`
//!   (Moré 1978, §5; MINPACK `lmpar`);
//! * [`qrsolv`]: given `R`, solve the damped system
//!   `[R; √λ D Pᵀ] z ≅ [Qᵀr; 0]` by Givens rotations (MINPACK `qrsolv`).
//!
//! Matrices are column-major `Vec<f64>`: element `(i, j)` of an `m × n`
//! matrix is at `i + j*m`. All loops are sequential and deterministic.
//!
//! The loops keep MINPACK's index form on purpose, so that each line can be
//! checked against the published Fortran.
#![allow(clippy::needless_range_loop)]

/// Euclidean norm with scaling against overflow and underflow.
pub(crate) fn enorm(v: &[f64]) -> f64 {
    let scale = v.iter().fold(0.0_f64, |a, &x| a.max(x.abs()));
    if scale == 0.0 || !scale.is_finite() {
        return scale;
    }
    let sum: f64 = v.iter().map(|&x| (x / scale) * (x / scale)).sum();
    scale * sum.sqrt()
}

/// `J P = Q R` for an `m × n` matrix with `m ≥ n`.
#[derive(Debug, Clone)]
pub(crate) struct QrFactor {
    pub m: usize,
    n: usize,
    /// Householder vectors, column `j` in rows `j..m` (column-major `m × n`).
    v: Vec<f64>,
    /// `R`, `n × n` column-major, upper triangle (lower triangle zero).
    pub r: Vec<f64>,
    /// Column permutation: column `j` of `J P` is column `ipvt[j]` of `J`.
    pub ipvt: Vec<usize>,
}

impl QrFactor {
    /// Factorise `a` (`m × n`, column-major, `m ≥ n`) with column pivoting.
    pub fn new(m: usize, n: usize, mut a: Vec<f64>) -> Self {
        debug_assert!(m >= n && a.len() == m * n);
        let eps = f64::EPSILON;
        let mut rdiag: Vec<f64> = (0..n).map(|j| enorm(&a[j * m..(j + 1) * m])).collect();
        let mut wa = rdiag.clone();
        let mut ipvt: Vec<usize> = (0..n).collect();
        for j in 0..n {
            // Bring the column of largest remaining norm into the pivot position.
            let mut kmax = j;
            for k in j..n {
                if rdiag[k] > rdiag[kmax] {
                    kmax = k;
                }
            }
            if kmax != j {
                for i in 0..m {
                    a.swap(i + j * m, i + kmax * m);
                }
                rdiag[kmax] = rdiag[j];
                wa[kmax] = wa[j];
                ipvt.swap(j, kmax);
            }
            // Householder reflector reducing column j below the diagonal.
            let mut ajnorm = enorm(&a[j + j * m..(j + 1) * m]);
            if ajnorm != 0.0 {
                if a[j + j * m] < 0.0 {
                    ajnorm = -ajnorm;
                }
                for i in j..m {
                    a[i + j * m] /= ajnorm;
                }
                a[j + j * m] += 1.0;
                let ajj = a[j + j * m];
                for k in j + 1..n {
                    let mut sum = 0.0;
                    for i in j..m {
                        sum += a[i + j * m] * a[i + k * m];
                    }
                    let temp = sum / ajj;
                    for i in j..m {
                        a[i + k * m] -= temp * a[i + j * m];
                    }
                    // Downdate the remaining column norm; recompute when
                    // cancellation has eaten its accuracy (MINPACK).
                    if rdiag[k] != 0.0 {
                        let t = a[j + k * m] / rdiag[k];
                        rdiag[k] *= (1.0 - t * t).max(0.0).sqrt();
                        let q = rdiag[k] / wa[k];
                        if 0.05 * q * q <= eps {
                            rdiag[k] = enorm(&a[j + 1 + k * m..(k + 1) * m]);
                            wa[k] = rdiag[k];
                        }
                    }
                }
            }
            rdiag[j] = -ajnorm;
        }
        // Split into R (upper triangle) and the reflectors.
        let mut r = vec![0.0; n * n];
        for j in 0..n {
            for i in 0..j {
                r[i + j * n] = a[i + j * m];
            }
            r[j + j * n] = rdiag[j];
        }
        Self {
            m,
            n,
            v: a,
            r,
            ipvt,
        }
    }

    /// First `n` components of `Qᵀ b` (`b` has length `m`).
    pub fn qt_mul(&self, b: &[f64]) -> Vec<f64> {
        let (m, n) = (self.m, self.n);
        let mut w = b.to_vec();
        for j in 0..n {
            let vjj = self.v[j + j * m];
            if vjj != 0.0 {
                let mut sum = 0.0;
                for i in j..m {
                    sum += self.v[i + j * m] * w[i];
                }
                let temp = -sum / vjj;
                for i in j..m {
                    w[i] += self.v[i + j * m] * temp;
                }
            }
        }
        w.truncate(n);
        w
    }
}

/// Solve `[R; diag(d) Pᵀ] z ≅ [qtb; 0]` in the least-squares sense (MINPACK
/// `qrsolv`). `r` is `n × n` column-major holding `R` in its upper triangle;
/// on return the upper triangle is unchanged and the strict lower triangle
/// holds the strict upper triangle of `S` (transposed), where
/// `Pᵀ(JᵀJ + DDᵀ)P = SᵀS`; `sdiag` receives the diagonal of `S`.
pub(crate) fn qrsolv(
    n: usize,
    r: &mut [f64],
    ipvt: &[usize],
    diag: &[f64],
    qtb: &[f64],
    x: &mut [f64],
    sdiag: &mut [f64],
) {
    let mut wa = vec![0.0; n];
    for j in 0..n {
        for i in j..n {
            r[i + j * n] = r[j + i * n];
        }
        x[j] = r[j + j * n];
        wa[j] = qtb[j];
    }
    for j in 0..n {
        let l = ipvt[j];
        if diag[l] != 0.0 {
            for s in sdiag.iter_mut().take(n).skip(j) {
                *s = 0.0;
            }
            sdiag[j] = diag[l];
            let mut qtbpj = 0.0;
            for k in j..n {
                if sdiag[k] == 0.0 {
                    continue;
                }
                let rkk = r[k + k * n];
                let (sin, cos) = if rkk.abs() < sdiag[k].abs() {
                    let cotan = rkk / sdiag[k];
                    let sin = 0.5 / (0.25 + 0.25 * cotan * cotan).sqrt();
                    (sin, sin * cotan)
                } else {
                    let tan = sdiag[k] / rkk;
                    let cos = 0.5 / (0.25 + 0.25 * tan * tan).sqrt();
                    (cos * tan, cos)
                };
                r[k + k * n] = cos * rkk + sin * sdiag[k];
                let temp = cos * wa[k] + sin * qtbpj;
                qtbpj = -sin * wa[k] + cos * qtbpj;
                wa[k] = temp;
                for i in k + 1..n {
                    let temp = cos * r[i + k * n] + sin * sdiag[i];
                    sdiag[i] = -sin * r[i + k * n] + cos * sdiag[i];
                    r[i + k * n] = temp;
                }
            }
        }
        sdiag[j] = r[j + j * n];
        r[j + j * n] = x[j];
    }
    // Back substitution; least-squares solution if S is singular.
    let mut nsing = n;
    for j in 0..n {
        if sdiag[j] == 0.0 && nsing == n {
            nsing = j;
        }
        if nsing < n {
            wa[j] = 0.0;
        }
    }
    for j in (0..nsing).rev() {
        let mut sum = 0.0;
        for i in j + 1..nsing {
            sum += r[i + j * n] * wa[i];
        }
        wa[j] = (wa[j] - sum) / sdiag[j];
    }
    for j in 0..n {
        x[ipvt[j]] = wa[j];
    }
}

/// Moré's Levenberg–Marquardt parameter (MINPACK `lmpar`).
///
/// Given the pivoted QR of `J` (`r`, `ipvt`), the positive scaling `diag`,
/// `qtb = Qᵀ r` and the radius `delta`, find `par ≥ 0` and `x` solving
/// `J x ≅ r`, `√par D x ≅ 0` with either `par = 0` and `‖D x‖ ≤ 1.1 Δ`, or
/// `par > 0` and `|‖D x‖ − Δ| ≤ 0.1 Δ` (at most 10 Newton iterations).
/// The step of the solver is `−x`. `par` on input is the initial estimate.
/// `r` is used as workspace below the diagonal (see [`qrsolv`]).
#[allow(clippy::too_many_arguments)]
pub(crate) fn lmpar(
    n: usize,
    r: &mut [f64],
    ipvt: &[usize],
    diag: &[f64],
    qtb: &[f64],
    delta: f64,
    par: &mut f64,
    x: &mut [f64],
) {
    let dwarf = f64::MIN_POSITIVE;
    let mut wa1 = vec![0.0; n];
    let mut wa2 = vec![0.0; n];
    let mut sdiag = vec![0.0; n];

    // Gauss–Newton direction (least-squares solution if R is singular).
    let mut nsing = n;
    for j in 0..n {
        wa1[j] = qtb[j];
        if r[j + j * n] == 0.0 && nsing == n {
            nsing = j;
        }
        if nsing < n {
            wa1[j] = 0.0;
        }
    }
    for j in (0..nsing).rev() {
        wa1[j] /= r[j + j * n];
        let temp = wa1[j];
        for i in 0..j {
            wa1[i] -= r[i + j * n] * temp;
        }
    }
    for j in 0..n {
        x[ipvt[j]] = wa1[j];
    }

    // Accept the Gauss–Newton step if it lies inside 1.1 Δ.
    let mut iter = 0;
    for j in 0..n {
        wa2[j] = diag[j] * x[j];
    }
    let mut dxnorm = enorm(&wa2);
    let mut fp = dxnorm - delta;
    if fp <= 0.1 * delta {
        *par = 0.0;
        return;
    }

    // Lower bound parl from the Newton step (only for full rank).
    let mut parl = 0.0;
    if nsing >= n {
        for j in 0..n {
            let l = ipvt[j];
            wa1[j] = diag[l] * (wa2[l] / dxnorm);
        }
        for j in 0..n {
            let mut sum = 0.0;
            for i in 0..j {
                sum += r[i + j * n] * wa1[i];
            }
            wa1[j] = (wa1[j] - sum) / r[j + j * n];
        }
        let temp = enorm(&wa1);
        parl = ((fp / delta) / temp) / temp;
    }

    // Upper bound paru = ‖(J D⁻¹)ᵀ r‖ / Δ.
    for j in 0..n {
        let mut sum = 0.0;
        for i in 0..=j {
            sum += r[i + j * n] * qtb[i];
        }
        wa1[j] = sum / diag[ipvt[j]];
    }
    let gnorm = enorm(&wa1);
    let mut paru = gnorm / delta;
    if paru == 0.0 {
        paru = dwarf / delta.min(0.1);
    }

    *par = par.max(parl).min(paru);
    if *par == 0.0 {
        *par = gnorm / dxnorm;
    }

    loop {
        iter += 1;
        if *par == 0.0 {
            *par = dwarf.max(0.001 * paru);
        }
        let temp = par.sqrt();
        for j in 0..n {
            wa1[j] = temp * diag[j];
        }
        qrsolv(n, r, ipvt, &wa1, qtb, x, &mut sdiag);
        for j in 0..n {
            wa2[j] = diag[j] * x[j];
        }
        dxnorm = enorm(&wa2);
        let fp_old = fp;
        fp = dxnorm - delta;
        if fp.abs() <= 0.1 * delta || (parl == 0.0 && fp <= fp_old && fp_old < 0.0) || iter == 10 {
            break;
        }
        // Newton correction of par.
        for j in 0..n {
            let l = ipvt[j];
            wa1[j] = diag[l] * (wa2[l] / dxnorm);
        }
        for j in 0..n {
            wa1[j] /= sdiag[j];
            let temp = wa1[j];
            for i in j + 1..n {
                wa1[i] -= r[i + j * n] * temp;
            }
        }
        let temp = enorm(&wa1);
        let parc = ((fp / delta) / temp) / temp;
        if fp > 0.0 {
            parl = parl.max(*par);
        }
        if fp < 0.0 {
            paru = paru.min(*par);
        }
        *par = parl.max(*par + parc);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Dense `A x` for column-major `A` (`m × n`).
    fn matvec(m: usize, n: usize, a: &[f64], x: &[f64]) -> Vec<f64> {
        let mut y = vec![0.0; m];
        for j in 0..n {
            for i in 0..m {
                y[i] += a[i + j * m] * x[j];
            }
        }
        y
    }

    fn test_matrix() -> (usize, usize, Vec<f64>) {
        // 5 × 3, full rank, columns of very different norms.
        let m = 5;
        let n = 3;
        let a = vec![
            1.0, 2.0, 3.0, 4.0, 5.0, // col 0
            0.1, -0.3, 0.2, 0.0, 0.7, // col 1
            10.0, 0.0, -20.0, 5.0, 1.0, // col 2
        ];
        (m, n, a)
    }

    /// `Rᵀ R` must equal `(J P)ᵀ (J P)`: checks the factorisation against the
    /// normal matrix computed directly (tolerance: a few ulps of the entries,
    /// which are at most ~600 here).
    #[test]
    fn qr_reproduces_normal_matrix() {
        let (m, n, a) = test_matrix();
        let qr = QrFactor::new(m, n, a.clone());
        assert_eq!(qr.ipvt[0], 2, "largest column pivoted first");
        for p in 0..n {
            for q in 0..n {
                let (cp, cq) = (qr.ipvt[p], qr.ipvt[q]);
                let direct: f64 = (0..m).map(|i| a[i + cp * m] * a[i + cq * m]).sum();
                let from_r: f64 = (0..n).map(|k| qr.r[k + p * n] * qr.r[k + q * n]).sum();
                assert!((direct - from_r).abs() <= 1e-12 * 600.0, "{p},{q}");
            }
        }
    }

    /// The Gauss–Newton solution from `lmpar` (huge Δ → par = 0) must satisfy
    /// the normal equations `Jᵀ(J x − b) = 0` (relative residual 1e-13).
    #[test]
    fn lmpar_gauss_newton_solves_normal_equations() {
        let (m, n, a) = test_matrix();
        let b = vec![1.0, -1.0, 2.0, 0.5, 3.0];
        let qr = QrFactor::new(m, n, a.clone());
        let qtb = qr.qt_mul(&b);
        let mut r = qr.r.clone();
        let diag = vec![1.0; n];
        let mut par = 0.0;
        let mut x = vec![0.0; n];
        lmpar(n, &mut r, &qr.ipvt, &diag, &qtb, 1e10, &mut par, &mut x);
        assert_eq!(par, 0.0);
        let jx = matvec(m, n, &a, &x);
        for j in 0..n {
            let g: f64 = (0..m).map(|i| a[i + j * m] * (jx[i] - b[i])).sum();
            assert!(g.abs() < 1e-12, "normal equation {j}: {g}");
        }
    }

    /// With a small Δ, `lmpar` must return `par > 0`, `‖D x‖` within 10 % of
    /// Δ, and `x` must satisfy the damped normal equations
    /// `(JᵀJ + par DᵀD) x = Jᵀ b` (relative residual 1e-12).
    #[test]
    fn lmpar_constrained_step_satisfies_damped_equations() {
        let (m, n, a) = test_matrix();
        let b = vec![1.0, -1.0, 2.0, 0.5, 3.0];
        let qr = QrFactor::new(m, n, a.clone());
        let qtb = qr.qt_mul(&b);
        let mut r = qr.r.clone();
        let diag = vec![2.0, 0.5, 3.0];
        let delta = 0.05;
        let mut par = 0.0;
        let mut x = vec![0.0; n];
        lmpar(n, &mut r, &qr.ipvt, &diag, &qtb, delta, &mut par, &mut x);
        assert!(par > 0.0);
        let dx: Vec<f64> = (0..n).map(|j| diag[j] * x[j]).collect();
        let dxn = enorm(&dx);
        assert!((dxn - delta).abs() <= 0.1 * delta, "‖Dx‖ = {dxn}");
        let jx = matvec(m, n, &a, &x);
        for j in 0..n {
            let lhs: f64 =
                (0..m).map(|i| a[i + j * m] * jx[i]).sum::<f64>() + par * diag[j] * diag[j] * x[j];
            let rhs: f64 = (0..m).map(|i| a[i + j * m] * b[i]).sum();
            assert!(
                (lhs - rhs).abs() <= 1e-12 * rhs.abs().max(1.0),
                "{j}: {lhs} vs {rhs}"
            );
        }
    }

    #[test]
    fn enorm_handles_extremes() {
        assert_eq!(enorm(&[]), 0.0);
        assert!((enorm(&[3e200, 4e200]) / 5e200 - 1.0).abs() < 1e-15);
        assert!((enorm(&[3e-200, 4e-200]) / 5e-200 - 1.0).abs() < 1e-15);
    }
}
