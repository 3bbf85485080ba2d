//! Exact dispersion of the infinite lattice (Bloch analysis): the verification oracle.
//!
//! For a wave vector k and the three bond pairs p = 0°, 60°, 120° with φ_p = k·a_p (a_p = d n_p):
//! ```text
//! H_uu = Σ_p 2(1 − cos φ_p)(Kn n nᵀ + Ks s sᵀ)
//! H_uθ = Σ_p i Ks d sin φ_p s,      H_θu = H_uθ*
//! H_θθ = Σ_p Ks (d²/2)(1 + cos φ_p)
//! H(k) v = Ω² diag(m, m, I) v
//! ```
//! (docs/physics.md, derived from the bond law of Eqs. 45–50 with u_j = U e^{ik·x_j}). The eigenvalue
//! problem is reduced to standard Hermitian form with D^{-1/2} H D^{-1/2} and solved with nalgebra.
//! `2(1 − cos φ)` is evaluated as `4 sin²(φ/2)` so small-k results keep full relative accuracy.
//!
//! Units: k in 1/mm, Ω in rad/µs, speeds in km/s.

mod branches;
mod top;

pub use branches::{Branches, Wave};

use nalgebra::{Complex, Matrix2, Matrix3, SymmetricEigen, Vector3};
use rayon::prelude::*;

use crate::lattice::DIRECTIONS;

type C64 = Complex<f64>;

/// The inputs of the uniform lattice.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LatticeParams {
    /// Spacing d (mm).
    pub d: f64,
    /// Node mass m (mg).
    pub mass: f64,
    /// Rotational inertia I (mg·mm²).
    pub inertia: f64,
    /// Normal stiffness Kn (kN/mm).
    pub kn: f64,
    /// Shear stiffness Ks (kN/mm).
    pub ks: f64,
}

/// Eigenfrequencies (ascending, rad/µs) and D-orthonormal eigenvectors (columns: u_x, u_y, θ).
#[derive(Debug, Clone)]
pub struct Modes {
    pub omega: [f64; 3],
    pub vectors: Matrix3<C64>,
}

/// The maximum eigenfrequency over the Brillouin zone and where it occurs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OmegaMax {
    /// Ω_max (rad/µs).
    pub omega: f64,
    /// Wave vector at the maximum (1/mm).
    pub k: (f64, f64),
}

/// Long-wave phase speeds along one direction (km/s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LongWave {
    /// P speed (both limits agree).
    pub c_p: f64,
    /// S speed with the rotation relaxed (k → 0 at any finite I; θ condensed statically).
    pub c_s_relaxed: f64,
    /// S speed with the rotation frozen (θ = 0; Ω_r ≪ ω ≪ cut-off).
    pub c_s_frozen: f64,
    /// P speed with the rotation frozen (equal to `c_p` for this lattice; kept as a check).
    pub c_p_frozen: f64,
}

impl LatticeParams {
    /// The disc inertia I⁰ = m d²/8 (Eq. 76), the reference value (mg·mm²).
    pub fn reference_inertia(&self) -> f64 {
        self.mass * self.d * self.d / 8.0
    }

    /// Stiffness ratio ξ = Ks/Kn (Eq. 72).
    pub fn xi(&self) -> f64 {
        self.ks / self.kn
    }

    /// The uniform-rotation (optical, k = 0) frequency Ω_r = √(3 Ks d² / I) (rad/µs).
    pub fn omega_r(&self) -> f64 {
        (3.0 * self.ks * self.d * self.d / self.inertia).sqrt()
    }

    /// The dynamical matrix H(k) (kN/mm, kN, kN·mm blocks).
    pub fn dynamical_matrix(&self, kx: f64, ky: f64) -> Matrix3<C64> {
        let (uu, ut, tt) = self.blocks(kx, ky);
        let mut h = Matrix3::<C64>::zeros();
        for r in 0..2 {
            for c in 0..2 {
                h[(r, c)] = C64::new(uu[(r, c)], 0.0);
            }
            h[(r, 2)] = C64::new(0.0, ut[r]);
            h[(2, r)] = C64::new(0.0, -ut[r]);
        }
        h[(2, 2)] = C64::new(tt, 0.0);
        h
    }

    /// H's blocks: the real symmetric H_uu, the real vector g with H_uθ = i g, and H_θθ.
    fn blocks(&self, kx: f64, ky: f64) -> (Matrix2<f64>, [f64; 2], f64) {
        let d = self.d;
        let mut uu = Matrix2::zeros();
        let mut ut = [0.0; 2];
        let mut tt = 0.0;
        for &(nx, ny) in DIRECTIONS.iter().take(3) {
            let phi = d * (kx * nx + ky * ny);
            let s_half = (0.5 * phi).sin();
            let one_minus_cos2 = 4.0 * s_half * s_half; // 2(1 − cos φ)
            let (sx, sy) = (-ny, nx);
            uu[(0, 0)] += one_minus_cos2 * (self.kn * nx * nx + self.ks * sx * sx);
            uu[(0, 1)] += one_minus_cos2 * (self.kn * nx * ny + self.ks * sx * sy);
            uu[(1, 1)] += one_minus_cos2 * (self.kn * ny * ny + self.ks * sy * sy);
            let sphi = phi.sin();
            ut[0] += self.ks * d * sphi * sx;
            ut[1] += self.ks * d * sphi * sy;
            // 1 + cos φ = 2 − 2 sin²(φ/2)
            tt += self.ks * 0.5 * d * d * (2.0 - 2.0 * s_half * s_half);
        }
        uu[(1, 0)] = uu[(0, 1)];
        (uu, ut, tt)
    }

    /// Eigenfrequencies Ω (rad/µs, ascending) and eigenvectors v with H v = Ω² D v,
    /// normalised so that v* D v = 1.
    pub fn modes(&self, kx: f64, ky: f64) -> Modes {
        let h = self.dynamical_matrix(kx, ky);
        let dm = [self.mass, self.mass, self.inertia];
        let mut a = h;
        for r in 0..3 {
            for c in 0..3 {
                a[(r, c)] /= (dm[r] * dm[c]).sqrt();
            }
        }
        let eig = SymmetricEigen::new(a);
        let mut order = [0usize, 1, 2];
        order.sort_by(|&x, &y| eig.eigenvalues[x].total_cmp(&eig.eigenvalues[y]));
        let (uu, ut, tt) = self.blocks(kx, ky);
        let mut omega = [0.0; 3];
        let mut vectors = Matrix3::<C64>::zeros();
        for (col, &o) in order.iter().enumerate() {
            let lambda = self.polish(&uu, &ut, tt, eig.eigenvalues[o]);
            omega[col] = lambda.max(0.0).sqrt();
            let w: Vector3<C64> = eig.eigenvectors.column(o).into_owned();
            for r in 0..3 {
                vectors[(r, col)] = w[r] / dm[r].sqrt();
            }
        }
        Modes { omega, vectors }
    }

    /// Newton polish of an eigenvalue λ = Ω² of the pencil on the characteristic function
    /// f(λ) = det(H_uu − λm)(H_θθ − λI) − gᵀ adj(H_uu − λm) g, with H_uθ = i g.
    ///
    /// The QR eigen-solver's error is ε‖D^{-1/2} H D^{-1/2}‖, which swamps the acoustic
    /// eigenvalues when H_θθ/I ≫ H_uu/m (small k, small I). Evaluated in this factored form f
    /// has full relative accuracy near each simple root, so a few Newton steps restore it.
    /// The polished value is kept only if the iteration converges close to the start.
    fn polish(&self, uu: &Matrix2<f64>, g: &[f64; 2], t: f64, lambda0: f64) -> f64 {
        let i = self.inertia;
        let mut lam = lambda0;
        for _ in 0..8 {
            let (f, df) = self.characteristic(uu, g, t, lam);
            if df == 0.0 || !df.is_finite() {
                break;
            }
            let step = f / df;
            lam -= step;
            if step.abs() <= 1e-15 * lam.abs() {
                break;
            }
        }
        let scale = lambda0.abs().max(1e-300);
        if lam.is_finite() && (lam - lambda0).abs() <= 1e-6 * scale + 1e-12 * (t / i) {
            lam
        } else {
            lambda0
        }
    }

    /// The three eigenfrequencies (rad/µs), ascending.
    pub fn frequencies(&self, kx: f64, ky: f64) -> [f64; 3] {
        self.modes(kx, ky).omega
    }

    /// Ω_max over the Brillouin zone: a grid search over one reciprocal cell followed by a
    /// compass-search refinement of the best candidates, plus the high-symmetry points Γ, M, K.
    pub fn omega_max(&self) -> OmegaMax {
        let d = self.d;
        let two_pi = 2.0 * std::f64::consts::PI;
        // Reciprocal basis of a1 = d(1, 0), a2 = d(1/2, √3/2).
        let b1 = (two_pi / d, -two_pi / (d * 3f64.sqrt()));
        let b2 = (0.0, 2.0 * two_pi / (d * 3f64.sqrt()));
        // The top root alone (bloch::top), not the full eigenproblem: the same value to rounding.
        let top = |kx: f64, ky: f64| self.top_omega_sq(kx, ky).sqrt();
        let n = 48;
        // The grid's rows in parallel, collected in order: the same numbers for any thread count.
        let mut cands: Vec<(f64, f64, f64)> = (0..n)
            .into_par_iter()
            .flat_map_iter(|a| {
                (0..n).map(move |b| {
                    let (s, t) = (a as f64 / n as f64, b as f64 / n as f64);
                    let (kx, ky) = (s * b1.0 + t * b2.0, s * b1.1 + t * b2.1);
                    (top(kx, ky), kx, ky)
                })
            })
            .collect();
        // M and K points.
        let m = (0.5 * b2.0, 0.5 * b2.1);
        let k = (two_pi / d * (2.0 / 3.0), 0.0);
        cands.push((top(m.0, m.1), m.0, m.1));
        cands.push((top(k.0, k.1), k.0, k.1));
        cands.sort_by(|x, y| y.0.total_cmp(&x.0));
        let mut best = (cands[0].0, cands[0].1, cands[0].2);
        // Pattern search from the six best candidates, in parallel; the best is then taken in
        // candidate order, as a serial loop would, so the result is the same.
        let refined: Vec<(f64, f64, f64)> = cands
            .iter()
            .take(6)
            .copied()
            .collect::<Vec<_>>()
            .into_par_iter()
            .map(|(w0, kx0, ky0)| {
                let (mut w, mut kx, mut ky) = (w0, kx0, ky0);
                let mut step = two_pi / d / n as f64;
                while step > 1e-13 / d {
                    let mut improved = false;
                    for (dx, dy) in [(1.0, 0.0), (-1.0, 0.0), (0.0, 1.0), (0.0, -1.0)] {
                        let (tx, ty) = (kx + step * dx, ky + step * dy);
                        let tw = top(tx, ty);
                        if tw > w {
                            (w, kx, ky) = (tw, tx, ty);
                            improved = true;
                        }
                    }
                    if !improved {
                        step *= 0.5;
                    }
                }
                (w, kx, ky)
            })
            .collect();
        for &(w, kx, ky) in &refined {
            if w > best.0 {
                best = (w, kx, ky);
            }
        }
        OmegaMax {
            omega: best.0,
            k: (best.1, best.2),
        }
    }

    /// The leapfrog stability limit Δt_cr = 2/Ω_max (µs), Eq. 56.
    pub fn dt_critical(&self) -> f64 {
        2.0 / self.omega_max().omega
    }

    /// Long-wave speeds along the direction at `angle` radians from the x axis.
    ///
    /// Computed from H(εk̂)/ε² at ε d = 1e-6, where the truncation error of the expansion is
    /// O(ε²d²) ≈ 1e-12: frozen = eig(H_uu)/m; relaxed = eig(H_uu − H_uθ H_θθ⁻¹ H_θu)/m, the
    /// static condensation of θ, which is the exact k → 0 limit of the acoustic branches for
    /// any finite I (docs/physics.md: the two limits do not commute).
    pub fn long_wave(&self, angle: f64) -> LongWave {
        let eps = 1e-6 / self.d;
        let (kx, ky) = (eps * angle.cos(), eps * angle.sin());
        let (uu, ut, tt) = self.blocks(kx, ky);
        let g = nalgebra::Vector2::new(ut[0], ut[1]);
        // H_uθ H_θθ⁻¹ H_θu = (i g)(−i gᵀ)/tt = g gᵀ / tt.
        // With Ks = 0 the rotation decouples (g = 0, H_θθ = 0): both limits are H_uu.
        let relaxed = if tt > 0.0 {
            uu - g * g.transpose() / tt
        } else {
            uu
        };
        let speeds = |mat: Matrix2<f64>| {
            let e = SymmetricEigen::new(mat / (eps * eps * self.mass));
            let (lo, hi) = if e.eigenvalues[0] <= e.eigenvalues[1] {
                (e.eigenvalues[0], e.eigenvalues[1])
            } else {
                (e.eigenvalues[1], e.eigenvalues[0])
            };
            (hi.max(0.0).sqrt(), lo.max(0.0).sqrt())
        };
        let (c_p, c_s_relaxed) = speeds(relaxed);
        let (c_p_frozen, c_s_frozen) = speeds(uu);
        LongWave {
            c_p,
            c_s_relaxed,
            c_s_frozen,
            c_p_frozen,
        }
    }

    /// ω(k) curves along a direction: `n` points from k = kmax/n to kmax (1/mm).
    pub fn curve(&self, angle: f64, kmax: f64, n: usize) -> Vec<(f64, [f64; 3])> {
        (1..=n)
            .map(|i| {
                let k = kmax * i as f64 / n as f64;
                (k, self.frequencies(k * angle.cos(), k * angle.sin()))
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Table 2 of the paper in the units of docs/physics.md.
    pub(crate) fn table2() -> LatticeParams {
        LatticeParams {
            d: 0.08,
            mass: 49.72,
            inertia: 0.04,
            kn: 77_890.0,
            ks: 15_580.0,
        }
    }

    fn rel(a: f64, b: f64) -> f64 {
        (a - b).abs() / b.abs()
    }

    #[test]
    fn long_wave_limits_match_closed_forms() {
        let base = table2();
        let i0 = base.reference_inertia();
        let (kn, ks, d, m) = (base.kn, base.ks, base.d, base.mass);
        let cp = (3.0 * (3.0 * kn + ks) * d * d / (8.0 * m)).sqrt();
        let cs_r = (3.0 * (kn + ks) * d * d / (8.0 * m)).sqrt();
        let cs_f = (3.0 * (kn + 3.0 * ks) * d * d / (8.0 * m)).sqrt();
        for inertia in [1e-6 * i0, 1e9 * i0] {
            let p = LatticeParams { inertia, ..base };
            for deg in [0.0f64, 15.0, 30.0] {
                let lw = p.long_wave(deg.to_radians());
                assert!(rel(lw.c_p, cp) < 1e-8, "cP {deg}: {} vs {cp}", lw.c_p);
                assert!(rel(lw.c_p_frozen, cp) < 1e-8);
                assert!(rel(lw.c_s_relaxed, cs_r) < 1e-8, "cS relaxed {deg}");
                assert!(rel(lw.c_s_frozen, cs_f) < 1e-8, "cS frozen {deg}");
            }
        }
    }

    /// The full 3×3 generalised eigenproblem, not the condensed form: its acoustic slopes at
    /// small k reach the relaxed limit when ω ≪ Ω_r (I = 1e-6 I⁰) and the frozen limit when
    /// ω ≫ Ω_r. The frozen check needs Ω_r/ω ≲ 1e-4.5 at k d = 1e-3, hence I = 1e16 I⁰: with
    /// I = 1e9 I⁰ the acoustic S branch at any k d ≪ 1 is still within (Ω_r/ω)² ~ 1e-2 of the
    /// relaxed-frozen crossover, because the two limits do not commute.
    #[test]
    fn pencil_slopes_reach_both_limits() {
        let base = table2();
        let i0 = base.reference_inertia();
        let lw = base.long_wave(0.0);
        for deg in [0.0f64, 15.0, 30.0] {
            let a = deg.to_radians();
            // Richardson extrapolation removes the O(k²d²) lattice dispersion.
            let slope = |p: &LatticeParams, kd: f64, branch: usize| {
                let k = kd / p.d;
                let w1 = p.frequencies(k * a.cos(), k * a.sin())[branch] / k;
                let w2 = p.frequencies(2.0 * k * a.cos(), 2.0 * k * a.sin())[branch] / (2.0 * k);
                (4.0 * w1 - w2) / 3.0
            };
            let relaxed = LatticeParams {
                inertia: 1e-6 * i0,
                ..base
            };
            let (sp, ss) = (slope(&relaxed, 1e-4, 1), slope(&relaxed, 1e-4, 0));
            assert!(
                rel(sp, lw.c_p) < 1e-8,
                "{deg}: relaxed cP {sp} vs {}",
                lw.c_p
            );
            assert!(
                rel(ss, lw.c_s_relaxed) < 1e-8,
                "{deg}: relaxed cS {ss} vs {}",
                lw.c_s_relaxed
            );
            let frozen = LatticeParams {
                inertia: 1e16 * i0,
                ..base
            };
            // Branch 0 is now the optical mode (Ω_r ≈ 1e-6 rad/µs); the acoustic ones are 1 and 2.
            let (fp, fs) = (slope(&frozen, 1e-3, 2), slope(&frozen, 1e-3, 1));
            assert!(
                rel(fp, lw.c_p) < 1e-8,
                "{deg}: frozen cP {fp} vs {}",
                lw.c_p
            );
            assert!(
                rel(fs, lw.c_s_frozen) < 1e-8,
                "{deg}: frozen cS {fs} vs {}",
                lw.c_s_frozen
            );
        }
    }

    #[test]
    fn central_springs_only_have_finite_long_wave_speeds() {
        // Ks = 0: c_P² = 9Kn d²/(8m), c_S² = 3Kn d²/(8m) in both limits.
        let p = LatticeParams {
            ks: 0.0,
            ..table2()
        };
        let lw = p.long_wave(0.3);
        let cp = (9.0 * p.kn * p.d * p.d / (8.0 * p.mass)).sqrt();
        let cs = (3.0 * p.kn * p.d * p.d / (8.0 * p.mass)).sqrt();
        assert!(
            rel(lw.c_p, cp) < 1e-8
                && rel(lw.c_s_relaxed, cs) < 1e-8
                && rel(lw.c_s_frozen, cs) < 1e-8,
            "{lw:?}"
        );
    }

    #[test]
    fn optical_frequency_at_gamma() {
        for inertia in [0.04, 0.4, 1e-3] {
            let p = LatticeParams {
                inertia,
                ..table2()
            };
            let w = p.frequencies(0.0, 0.0);
            let expect = 3.0 * p.ks * p.d * p.d / inertia;
            assert!(
                rel(w[2] * w[2], expect) < 1e-12,
                "{} vs {expect}",
                w[2] * w[2]
            );
            assert!(w[0].abs() < 1e-12 && w[1].abs() < 1e-12);
        }
    }

    #[test]
    fn table2_omega_max_and_dt_crit() {
        let p = table2();
        let om = p.omega_max();
        assert!((om.omega - 100.13).abs() <= 0.01, "Ω_max = {}", om.omega);
        let dt_ns = 2.0 / om.omega * 1000.0;
        assert!((dt_ns - 19.97).abs() <= 0.01, "Δt_cr = {dt_ns} ns");
        // docs/physics.md: the maximum sits at the M point, |k| = 2π/(√3 d).
        let kmag = (om.k.0.powi(2) + om.k.1.powi(2)).sqrt();
        let m_point = 2.0 * std::f64::consts::PI / (3f64.sqrt() * p.d);
        let near_m = (0..6).any(|r| {
            let a = std::f64::consts::FRAC_PI_6 + r as f64 * std::f64::consts::FRAC_PI_3;
            ((om.k.0 - m_point * a.cos()).powi(2) + (om.k.1 - m_point * a.sin()).powi(2)).sqrt()
                < 1e-6 * m_point
        });
        assert!(
            near_m || (kmag - m_point).abs() < 1e-6 * m_point,
            "k = {:?}",
            om.k
        );
    }

    #[test]
    fn eigenvectors_are_d_orthonormal() {
        let p = table2();
        let md = p.modes(3.0, 7.0);
        let dm = [p.mass, p.mass, p.inertia];
        for a in 0..3 {
            for b in 0..3 {
                let mut s = C64::new(0.0, 0.0);
                for r in 0..3 {
                    s += md.vectors[(r, a)].conj() * md.vectors[(r, b)] * dm[r];
                }
                let expect = if a == b { 1.0 } else { 0.0 };
                assert!((s - C64::new(expect, 0.0)).norm() < 1e-12);
            }
        }
    }

    /// The static (long-wave) Poisson ratio (1 − ξ)/(3 + ξ) relaxed and (1 − 5ξ)/(3 + ξ)
    /// frozen (`theory::static_poisson`) is Eq. 75 of the exact k → 0 slopes, for several ξ
    /// and directions, including the calibrated lattice's ξ ≈ 0.108 at I ≈ 14·I⁰.
    #[test]
    fn static_poisson_is_eq75_of_the_bloch_slopes() {
        use crate::theory::{static_poisson, RotationLimit};
        for (xi, i_ratio) in [
            (0.0, 1.0),
            (0.10807433018, 14.02),
            (0.2, 1.0056),
            (0.45, 3.0),
        ] {
            let mut p = table2();
            p.ks = xi * p.kn;
            p.inertia = i_ratio * p.reference_inertia();
            for deg in [0.0f64, 15.0, 30.0] {
                let lw = p.long_wave(deg.to_radians());
                let nu = |cs: f64| 1.0 - 2.0 * (cs / lw.c_p).powi(2);
                let (r, f) = (
                    static_poisson(xi, RotationLimit::Relaxed).unwrap(),
                    static_poisson(xi, RotationLimit::Frozen).unwrap(),
                );
                assert!((nu(lw.c_s_relaxed) - r).abs() < 1e-9, "ξ {xi} {deg}°: {r}");
                assert!((nu(lw.c_s_frozen) - f).abs() < 1e-9, "ξ {xi} {deg}°: {f}");
            }
        }
        // The calibrated (Dakota) point: 0.287 relaxed, below 1/3 and far from Eq. 75 of 1.93.
        let nu = static_poisson(0.10807433018, RotationLimit::Relaxed).unwrap();
        assert!((nu - 0.287).abs() < 5e-4, "{nu}");
    }
}
