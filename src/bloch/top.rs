//! The top eigenfrequency alone, for the Ω_max search of Eq. 56.
//!
//! [`LatticeParams::omega_max`] evaluates the highest branch at a few thousand wave vectors,
//! once per configuration, so on the Dakota driver's path it is worth not solving the full
//! Hermitian eigenproblem with eigenvectors at each. The three eigenvalues λ = Ω² of
//! H v = λ diag(m, m, I) v are the roots of the characteristic cubic (the factored form of
//! [`LatticeParams::polish`]):
//! ```text
//! f(λ) = p(λ) (H_θθ − λI) − q(λ),   p = (a − λm)(c − λm) − b²,
//! q = g₀²(c − λm) − 2b g₀g₁ + g₁²(a − λm),   H_uu = [[a, b], [b, c]],  H_uθ = i g
//! ```
//! All three roots are real (H is Hermitian and D positive), so Newton's method started above
//! the largest root decreases monotonically onto it. The start is Gershgorin's bound on
//! D^{-1/2} H D^{-1/2}.

use nalgebra::Matrix2;

use super::LatticeParams;

impl LatticeParams {
    /// The characteristic function f(λ) of the module docs and its derivative f'(λ), from the
    /// blocks H_uu, g (H_uθ = i g) and H_θθ = t.
    pub(super) fn characteristic(
        &self,
        uu: &Matrix2<f64>,
        g: &[f64; 2],
        t: f64,
        lam: f64,
    ) -> (f64, f64) {
        let (a, b, c) = (uu[(0, 0)], uu[(0, 1)], uu[(1, 1)]);
        let (m, i) = (self.mass, self.inertia);
        let (g0, g1) = (g[0], g[1]);
        let (am, cm) = (a - lam * m, c - lam * m);
        let p = am * cm - b * b;
        let q = g0 * g0 * cm - 2.0 * b * g0 * g1 + g1 * g1 * am;
        let dp = -m * (am + cm);
        let dq = -m * (g0 * g0 + g1 * g1);
        (p * (t - lam * i) - q, dp * (t - lam * i) - i * p - dq)
    }

    /// Ω² of the highest branch at wave vector (kx, ky) (rad²/µs²): the largest root of the
    /// characteristic cubic, to full relative accuracy where it is simple.
    pub(super) fn top_omega_sq(&self, kx: f64, ky: f64) -> f64 {
        let (uu, g, t) = self.blocks(kx, ky);
        let (a, b, c) = (uu[(0, 0)], uu[(0, 1)], uu[(1, 1)]);
        let (m, i) = (self.mass, self.inertia);
        let (g0, g1) = (g[0], g[1]);
        let sm = (m * i).sqrt();
        // Gershgorin: every eigenvalue of the scaled matrix lies below the largest row sum.
        let bound = [
            (a + b.abs()) / m + g0.abs() / sm,
            (b.abs() + c) / m + g1.abs() / sm,
            (g0.abs() + g1.abs()) / sm + t / i,
        ]
        .into_iter()
        .fold(0.0, f64::max);
        if bound == 0.0 {
            return 0.0; // k = 0 with Ks = 0: every branch at rest
        }
        let f_and_df = |lam: f64| self.characteristic(&uu, &g, t, lam);
        // A little above the bound, so that rounding cannot put the start below the root.
        let mut lam = bound * (1.0 + 1e-12);
        for _ in 0..200 {
            let (f, df) = f_and_df(lam);
            if df == 0.0 || !df.is_finite() {
                break;
            }
            let next = lam - f / df;
            // Monotone from above: once an iterate fails to decrease, rounding has the last word.
            if next.is_nan() || next >= lam {
                break;
            }
            let done = lam - next <= 1e-16 * lam;
            lam = next;
            if done {
                break;
            }
        }
        lam.max(0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The cubic's largest root equals the top eigenvalue of the full solver (with its Newton
    /// polish), over the Brillouin zone and over parameters from the Ks = 0 limit to large I.
    #[test]
    fn top_root_equals_the_eigen_solver() {
        let mut seed = 0x2545f4914f6cdd1du64;
        let mut rnd = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut worst: f64 = 0.0;
        for case in 0..400 {
            let d = 0.05 + 0.2 * rnd();
            let kn = 1e4 + 1e5 * rnd();
            let xi = if case % 10 == 0 { 0.0 } else { rnd() };
            let mass = 10.0 + 100.0 * rnd();
            let i0 = mass * d * d / 8.0;
            let inertia = i0 * 10f64.powf(-1.0 + 6.0 * rnd());
            let p = LatticeParams {
                d,
                mass,
                inertia,
                kn,
                ks: xi * kn,
            };
            let kmax = 4.0 * std::f64::consts::PI / (3.0 * d);
            let (kx, ky) = if case % 7 == 0 {
                (0.0, 0.0)
            } else {
                (kmax * (2.0 * rnd() - 1.0), kmax * (2.0 * rnd() - 1.0))
            };
            let want = p.frequencies(kx, ky)[2].powi(2);
            let got = p.top_omega_sq(kx, ky);
            let rel = (got - want).abs() / want.max(1e-300);
            worst = worst.max(rel);
        }
        // Both are accurate to a few ulps of λ_max (the solver's QR error is ε‖A‖ ≈ ε λ_max).
        assert!(worst < 1e-13, "largest relative difference {worst:e}");
    }
}
