//! Modified couple stress theory (MCST), paper Sec. 2, Eqs. 26–38.
//!
//! With Lamé constants λ, µ, density ρ and the characteristic material length
//! l (η = l²µ, Eq. 11), plane waves give
//!
//! - dilatational speed, non-dispersive (Eq. 26): c₁² = (λ + 2µ)/ρ;
//! - rotational (shear) phase speed (Eqs. 29–31):
//!   c₂² = (µ/ρ)(1 + l²k²), c₂ = c₂⁰ √(1 + l²k²), c₂⁰ = √(µ/ρ);
//! - dispersion relation (Eq. 32): ω² = k² (c₂⁰)² (1 + l²k²);
//! - its two roots in k² (Eqs. 33–34):
//!   k₁² = (√(1 + 4l²ω²/(c₂⁰)²) − 1)/(2l²) (propagating) and
//!   k₂² = −(√(1 + 4l²ω²/(c₂⁰)²) + 1)/(2l²) (evanescent);
//! - group velocity of the real wave (Eq. 35):
//!   c_g = dω/dk₁ = c₂⁰ (1 + 2l²k₁²)/√(1 + l²k₁²);
//! - c₂ reaches c₁ at (Eq. 36) l k₁ = √((λ + µ)/µ) = √(c₁²/(c₂⁰)² − 1);
//! - dimensionless speeds against l k₁ (Eqs. 37–38):
//!   c₂* = √(1 + l²k₁²), c_g* = (1 + 2l²k₁²)/√(1 + l²k₁²).
//!
//! k₁² is evaluated in the algebraically equal form
//! k₁² = 2ω²/((c₂⁰)² (√(1 + 4l²ω²/(c₂⁰)²) + 1)), which has no cancellation for
//! small l and reduces to the classical ω²/(c₂⁰)² at l = 0.
//!
//! Units: speeds km/s, k in 1/mm, ω in rad/µs, l in mm. Moduli and density
//! may be 3-D (GPa and mg/mm³) or 2-D (kN/mm and mg/mm²): both ratios are km²/s².

use super::{curve_range, log_space, non_negative, positive, TheoryError};

/// The MCST medium: c₁, c₂⁰ (km/s) and the material length l (mm).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CoupleStress {
    c1: f64,
    c2_0: f64,
    l: f64,
}

/// One point of the Fig. 1 curves (Eqs. 37–38).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Fig1Point {
    /// l·k₁ (dimensionless).
    pub lk1: f64,
    /// c₂* = c₂/c₂⁰ (Eq. 37).
    pub c2_star: f64,
    /// c_g* = c_g/c₂⁰ (Eq. 38).
    pub cg_star: f64,
}

impl CoupleStress {
    /// From the speeds: `c1_km_s` = c₁ (Eq. 26), `c2_0_km_s` = c₂⁰ (Eq. 31), `l_mm` = l ≥ 0.
    pub fn from_speeds(c1_km_s: f64, c2_0_km_s: f64, l_mm: f64) -> Result<Self, TheoryError> {
        Ok(Self {
            c1: positive("c1 (km/s)", c1_km_s)?,
            c2_0: positive("c2_0 (km/s)", c2_0_km_s)?,
            l: non_negative("l (mm)", l_mm)?,
        })
    }

    /// From Lamé constants λ, µ (GPa, or kN/mm in 2-D), density ρ (mg/mm³,
    /// or mg/mm² in 2-D) and l (mm). Requires µ > 0, λ + 2µ > 0, ρ > 0.
    pub fn from_lame(lambda: f64, mu: f64, rho: f64, l_mm: f64) -> Result<Self, TheoryError> {
        let mu = positive("mu (GPa)", mu)?;
        let rho = positive("rho (mg/mm^3)", rho)?;
        if !lambda.is_finite() || lambda + 2.0 * mu <= 0.0 {
            return Err(TheoryError::InvalidParameter {
                name: "lambda (GPa)",
                value: lambda,
                allowed: "finite with lambda + 2 mu > 0",
            });
        }
        Self::from_speeds(((lambda + 2.0 * mu) / rho).sqrt(), (mu / rho).sqrt(), l_mm)
    }

    /// Dilatational speed c₁ (km/s), Eq. 26.
    pub fn c1(&self) -> f64 {
        self.c1
    }

    /// Classical shear speed c₂⁰ = √(µ/ρ) (km/s), Eq. 31.
    pub fn c2_0(&self) -> f64 {
        self.c2_0
    }

    /// Characteristic material length l (mm).
    pub fn l(&self) -> f64 {
        self.l
    }

    /// Shear phase speed c₂(k) = c₂⁰ √(1 + l²k²) (km/s) at wave number `k` (1/mm), Eqs. 29–30.
    pub fn c2(&self, k: f64) -> f64 {
        self.c2_0 * (1.0 + self.l * self.l * k * k).sqrt()
    }

    /// Angular frequency ω(k) = |k| c₂⁰ √(1 + l²k²) (rad/µs), Eq. 32.
    pub fn omega(&self, k: f64) -> f64 {
        k.abs() * self.c2(k)
    }

    /// Propagating root k₁² (1/mm²) at angular frequency `omega` (rad/µs), Eq. 33.
    pub fn k1_sq(&self, omega: f64) -> f64 {
        let w2 = omega * omega / (self.c2_0 * self.c2_0);
        let root = (1.0 + 4.0 * self.l * self.l * w2).sqrt();
        2.0 * w2 / (root + 1.0)
    }

    /// Propagating wave number k₁ ≥ 0 (1/mm) at `omega` (rad/µs), Eq. 33.
    pub fn k1(&self, omega: f64) -> f64 {
        self.k1_sq(omega).sqrt()
    }

    /// Evanescent root k₂² < 0 (1/mm²) at `omega` (rad/µs), Eq. 34; `None`
    /// when l = 0, where the root does not exist (it tends to −∞).
    pub fn k2_sq(&self, omega: f64) -> Option<f64> {
        if self.l == 0.0 {
            return None;
        }
        let l2 = self.l * self.l;
        let root = (1.0 + 4.0 * l2 * omega * omega / (self.c2_0 * self.c2_0)).sqrt();
        Some(-(root + 1.0) / (2.0 * l2))
    }

    /// Phase speed c₂ (km/s) of the propagating wave at angular frequency `omega` (rad/µs).
    pub fn phase_velocity_at(&self, omega: f64) -> f64 {
        self.c2(self.k1(omega))
    }

    /// Group velocity c_g = dω/dk₁ (km/s) at wave number `k1` (1/mm), Eq. 35.
    pub fn group_velocity(&self, k1: f64) -> f64 {
        let lk2 = self.l * self.l * k1 * k1;
        self.c2_0 * (1.0 + 2.0 * lk2) / (1.0 + lk2).sqrt()
    }

    /// l k₁ at which the shear phase speed reaches c₁, Eq. 36:
    /// √(c₁²/(c₂⁰)² − 1) = √((λ + µ)/µ). `None` if c₁ ≤ c₂⁰ (λ + µ ≤ 0).
    pub fn lk1_at_c1(&self) -> Option<f64> {
        let r2 = (self.c1 / self.c2_0).powi(2);
        (r2 > 1.0).then(|| (r2 - 1.0).sqrt())
    }

    /// Wave number k₁ (1/mm) at which c₂ = c₁ (Eq. 36 divided by l); `None`
    /// when l = 0 or c₁ ≤ c₂⁰.
    pub fn k1_at_c1(&self) -> Option<f64> {
        if self.l == 0.0 {
            return None;
        }
        self.lk1_at_c1().map(|lk| lk / self.l)
    }
}

/// Dimensionless phase speed c₂* = √(1 + (l k₁)²), Eq. 37.
pub fn c2_star(lk1: f64) -> f64 {
    (1.0 + lk1 * lk1).sqrt()
}

/// Dimensionless group speed c_g* = (1 + 2(l k₁)²)/√(1 + (l k₁)²), Eq. 38.
pub fn cg_star(lk1: f64) -> f64 {
    let x = lk1 * lk1;
    (1.0 + 2.0 * x) / (1.0 + x).sqrt()
}

/// The curves of Fig. 1: `n` log-spaced values of l k₁ in [`lk1_min`, `lk1_max`] (> 0).
pub fn fig1_curve(lk1_min: f64, lk1_max: f64, n: usize) -> Result<Vec<Fig1Point>, TheoryError> {
    positive("lk1_min", lk1_min)?;
    curve_range("lk1_min", lk1_min, "lk1_max", lk1_max, n)?;
    Ok(log_space(lk1_min, lk1_max, n)
        .into_iter()
        .map(|lk1| Fig1Point {
            lk1,
            c2_star: c2_star(lk1),
            cg_star: cg_star(lk1),
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Copper of Table 1 with the paper's l = 71.32 µm (Sec. 5).
    fn copper() -> CoupleStress {
        // C11 = λ + 2µ = 221.1 GPa, C44 = µ = 59.3 GPa, ρ = 8.97 mg/mm³.
        CoupleStress::from_lame(221.1 - 2.0 * 59.3, 59.3, 8.97, 0.07132).unwrap()
    }

    #[test]
    fn copper_speeds_match_table_1() {
        // Table 1: c_P = 4965 m/s, c_S = 2572 m/s. The inputs are quoted to
        // 0.05 GPa and 0.5 kg/m³, so √(C44/ρ) is only known to ±1.1 m/s
        // (√(59.3/8.97) = 2571.2 m/s); allow 1.2 m/s.
        let m = copper();
        assert!((m.c1() - 4.965).abs() < 1.2e-3, "c1 = {}", m.c1());
        assert!((m.c2_0() - 2.572).abs() < 1.2e-3, "c2_0 = {}", m.c2_0());
    }

    #[test]
    fn eq32_at_eq33_root_returns_omega() {
        // Round trip ω → k₁ (Eq. 33) → ω (Eq. 32); only rounding separates
        // them, so 1e-12 relative is ~1e4 ulps of margin.
        let m = copper();
        for &omega in &[1e-6, 0.1, 1.0, 12.566, 20.65, 100.0, 1e4] {
            let k1 = m.k1(omega);
            let back = m.omega(k1);
            assert!(
                ((back - omega) / omega).abs() < 1e-12,
                "omega {omega}: back {back}"
            );
            assert!(m.k2_sq(omega).unwrap() < 0.0);
        }
    }

    #[test]
    fn evanescent_root_satisfies_quadratic() {
        // Vieta for l²(k²)² + k² − ω²/c² = 0: k₁² + k₂² = −1/l², k₁²·k₂² = −ω²/(c² l²).
        let m = copper();
        let omega = 20.65;
        let (k1s, k2s) = (m.k1_sq(omega), m.k2_sq(omega).unwrap());
        let l2 = m.l() * m.l();
        assert!(((k1s + k2s) * l2 + 1.0).abs() < 1e-12);
        let prod = -omega * omega / (m.c2_0() * m.c2_0() * l2);
        assert!(((k1s * k2s - prod) / prod).abs() < 1e-12);
    }

    #[test]
    fn classical_limit_has_no_evanescent_root() {
        let m = CoupleStress::from_speeds(3.0, 2.0, 0.0).unwrap();
        assert_eq!(m.k2_sq(5.0), None);
        // k₁ = ω/c₂⁰ exactly in the classical limit.
        assert!((m.k1(5.0) - 2.5).abs() < 1e-15);
        assert!((m.group_velocity(7.0) - 2.0).abs() < 1e-15);
    }

    #[test]
    fn group_velocity_is_domega_dk() {
        // Central difference with step h: truncation error ~ h²ω'''/6; with
        // h = 1e-4·k the relative truncation is ~1e-9 and rounding ~ε/1e-4 ~ 1e-12,
        // well inside the 1e-6 requirement.
        let m = copper();
        for &k in &[0.5, 2.0, 14.0, 40.0, 200.0] {
            let h = 1e-4 * k;
            let fd = (m.omega(k + h) - m.omega(k - h)) / (2.0 * h);
            let cg = m.group_velocity(k);
            assert!(((fd - cg) / cg).abs() < 1e-6, "k {k}: fd {fd} vs cg {cg}");
        }
    }

    #[test]
    fn eq36_shear_speed_reaches_c1() {
        let m = copper();
        let lk = m.lk1_at_c1().unwrap();
        // √((λ + µ)/µ) from the Lamé constants directly.
        let (lambda, mu): (f64, f64) = (221.1 - 2.0 * 59.3, 59.3);
        assert!((lk - ((lambda + mu) / mu).sqrt()).abs() < 1e-12);
        let k = m.k1_at_c1().unwrap();
        assert!(((m.c2(k) - m.c1()) / m.c1()).abs() < 1e-12);
        // Eq. 37 at that l k₁ is c₁/c₂⁰.
        assert!((c2_star(lk) - m.c1() / m.c2_0()).abs() < 1e-12);
    }

    #[test]
    fn dimensionless_speeds_match_dimensional_ones() {
        let m = copper();
        let omega = 30.0;
        let k1 = m.k1(omega);
        let lk = m.l() * k1;
        assert!((c2_star(lk) * m.c2_0() - m.phase_velocity_at(omega)).abs() < 1e-12);
        assert!((cg_star(lk) * m.c2_0() - m.group_velocity(k1)).abs() < 1e-12);
        // Group speed exceeds phase speed for l > 0 (c_g* − c₂* = l²k²/√(1 + l²k²) > 0).
        assert!(cg_star(lk) > c2_star(lk));
    }

    #[test]
    fn fig1_curve_is_monotone_and_log_spaced() {
        let pts = fig1_curve(0.01, 10.0, 31).unwrap();
        assert_eq!(pts.len(), 31);
        assert!((pts[0].lk1 - 0.01).abs() < 1e-15 && (pts[30].lk1 - 10.0).abs() < 1e-12);
        assert!((pts[15].lk1 - (0.01f64 * 10.0).sqrt()).abs() < 1e-12);
        assert!(pts
            .windows(2)
            .all(|w| w[1].c2_star > w[0].c2_star && w[1].cg_star > w[0].cg_star));
        assert!(fig1_curve(0.0, 1.0, 10).is_err());
        assert!(fig1_curve(1.0, 0.5, 10).is_err());
        assert!(fig1_curve(0.1, 1.0, 1).is_err());
    }

    #[test]
    fn rejects_bad_parameters() {
        assert!(CoupleStress::from_speeds(0.0, 1.0, 0.1).is_err());
        assert!(CoupleStress::from_speeds(3.0, f64::NAN, 0.1).is_err());
        assert!(CoupleStress::from_speeds(3.0, 2.0, -0.1).is_err());
        assert!(CoupleStress::from_lame(-200.0, 50.0, 8.0, 0.0).is_err());
        let e = CoupleStress::from_lame(1.0, -1.0, 8.0, 0.0).unwrap_err();
        assert!(e.to_string().contains("mu"), "{e}");
    }
}
