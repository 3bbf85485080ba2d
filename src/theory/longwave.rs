//! Long-wave (k → 0) relations of the regular triangular lattice, paper
//! Eqs. 62–75, in both rotation limits (verified against the exact Bloch slopes in `crate::bloch`).
//!
//! Inputs: normal and shear spring stiffness Kn, Ks (kN/mm; 1 GPa·m = 1000 kN/mm),
//! node mass m (mg), lattice spacing d (mm), node rotational inertia I (mg·mm²).
//! ξ = Ks/Kn (Eq. 72).
//!
//! - Cell density ρ_cell = m/(√3 d²/2) (mg/mm², Eq. 64 with A_cell = √3 d²/2).
//! - Lamé constants (2-D, kN/mm), Eqs. 66–67: λ = √3(Kn − Ks)/4, µ = √3(Kn + Ks)/4.
//! - c_P² = (λ + 2µ)/ρ_cell = 3(3Kn + Ks)d²/(8m) in both limits (Eq. 62).
//! - c_S², rotation **relaxed** (I small or ω ≪ Ω_r; the paper's Eqs. 63, 69, 71):
//!   µ/ρ_cell = 3(Kn + Ks)d²/(8m), so (c_P/c_S)² = (3 + ξ)/(1 + ξ).
//! - c_S², rotation **frozen** (θ ≈ 0; Ω_r ≪ ω ≪ lattice cut-off):
//!   3(Kn + 3Ks)d²/(8m), so (c_P/c_S)² = (3 + ξ)/(1 + 3ξ).
//! - The paper's input-density form (Eqs. 65, 68–70): m = ¼ρ_input π d²,
//!   ρ_cell = π ρ_input/(2√3), c_P² = 3(3Kn + Ks)/(2π ρ_input),
//!   c_S² = 3(Kn + Ks)/(2π ρ_input) (relaxed).
//! - Poisson's ratio in 2-D (Eq. 75): (c_P/c_S)² = 2/(1 − ν), i.e. ν = 1 − 2/(c_P/c_S)².
//! - Frequency-dependent long-wave S speed of the micro-polar lattice, from
//!   eliminating θ in the long-wave equations:
//!   c_S²(ω) = c_f² − (c_f² − c_r²)/(1 − ω²/Ω_r²), with c_r, c_f the relaxed and
//!   frozen speeds and Ω_r² = 3 Ks d²/I the k = 0 optical (uniform rotation)
//!   frequency. In this long-wave model the lower branch ends where c_S² = 0, at
//!   ω_c = Ω_r √((1 + ξ)/(1 + 3ξ)); between ω_c and Ω_r c_S² < 0 (stop band). This is the
//!   continuum's estimate: on the lattice the S branch also softens with kd and ends lower
//!   (the exact Bloch cut-off, [`crate::bloch::Branches::cutoff`]);
//!   above Ω_r the upper branch comes down from infinite phase speed towards c_f.
//!
//! In both limits c_P/c_S ≤ √3 for ξ ≥ 0, so [`xi_for_ratio`] refuses larger
//! targets; copper's 1.9304 needs the finite-frequency effect above.

use super::{curve_range, lin_space, non_negative, positive, TheoryError};

const SQRT3: f64 = 1.732_050_807_568_877_2;

/// Which long-wave limit of the node rotation applies.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RotationLimit {
    /// Rotation follows the displacement field (I small, or ω ≪ Ω_r): the paper's Eqs. 63–71.
    Relaxed,
    /// Rotation cannot follow (I → ∞ or Ω_r ≪ ω): θ ≈ 0.
    Frozen,
}

impl RotationLimit {
    fn name(self) -> &'static str {
        match self {
            RotationLimit::Relaxed => "relaxed",
            RotationLimit::Frozen => "frozen",
        }
    }
}

/// (c_P/c_S)² as a function of ξ = Ks/Kn ≥ 0: (3 + ξ)/(1 + ξ) relaxed (Eq. 71),
/// (3 + ξ)/(1 + 3ξ) frozen.
pub fn ratio_sq(xi: f64, limit: RotationLimit) -> Result<f64, TheoryError> {
    let xi = non_negative("xi = Ks/Kn", xi)?;
    Ok(match limit {
        RotationLimit::Relaxed => (3.0 + xi) / (1.0 + xi),
        RotationLimit::Frozen => (3.0 + xi) / (1.0 + 3.0 * xi),
    })
}

/// The lattice's static (long-wave, k → 0) 2-D Poisson ratio from ξ: Eq. 75 of [`ratio_sq`],
/// ν = 1 − 2/(c_P/c_S)², i.e. (1 − ξ)/(3 + ξ) with the rotation relaxed (the k → 0 limit at
/// any finite I) and (1 − 5ξ)/(3 + ξ) with it frozen (I → ∞). A material constant only in
/// this limit: near the rotational resonance the finite-frequency ratio, and Eq. 75 of it, is
/// not.
pub fn static_poisson(xi: f64, limit: RotationLimit) -> Result<f64, TheoryError> {
    let xi = non_negative("xi = Ks/Kn", xi)?;
    Ok(match limit {
        RotationLimit::Relaxed => (1.0 - xi) / (3.0 + xi),
        RotationLimit::Frozen => (1.0 - 5.0 * xi) / (3.0 + xi),
    })
}

/// The stiffness ratio ξ ≥ 0 giving the velocity ratio `ratio` = c_P/c_S in
/// the given limit (inverse of [`ratio_sq`]): relaxed ξ = (3 − r²)/(r² − 1),
/// reachable for 1 < r ≤ √3; frozen ξ = (3 − r²)/(3r² − 1), reachable for
/// 1/√3 < r ≤ √3.
pub fn xi_for_ratio(ratio: f64, limit: RotationLimit) -> Result<f64, TheoryError> {
    let r2 = positive("velocity ratio c_P/c_S", ratio)?.powi(2);
    let (xi, allowed) = match limit {
        RotationLimit::Relaxed => ((3.0 - r2) / (r2 - 1.0), "1 < c_P/c_S <= sqrt(3)"),
        RotationLimit::Frozen => (
            (3.0 - r2) / (3.0 * r2 - 1.0),
            "1/sqrt(3) < c_P/c_S <= sqrt(3)",
        ),
    };
    let reachable = match limit {
        RotationLimit::Relaxed => r2 > 1.0 && r2 <= 3.0,
        RotationLimit::Frozen => r2 > 1.0 / 3.0 && r2 <= 3.0,
    };
    if reachable && xi.is_finite() {
        // Rounding can give −1e-16 at r = √3 exactly; ξ = 0 is meant.
        Ok(xi.max(0.0))
    } else {
        Err(TheoryError::UnreachableRatio {
            ratio,
            limit: limit.name(),
            allowed,
        })
    }
}

/// Poisson's ratio ν = 1 − 2/(c_P/c_S)² of a 2-D isotropic medium, Eq. 75.
///
/// Any positive finite ratio is accepted and mapped as is: ν ≤ −1 (ratio ≤ 1)
/// is non-physical (2-D bulk modulus λ + µ ≤ 0) but returned unclamped so a
/// bad measurement stays visible.
pub fn poisson_from_ratio(ratio: f64) -> Result<f64, TheoryError> {
    let r = positive("velocity ratio c_P/c_S", ratio)?;
    Ok(1.0 - 2.0 / (r * r))
}

/// Velocity ratio c_P/c_S = √(2/(1 − ν)) for a 2-D Poisson's ratio ν < 1 (Eq. 75 inverted).
pub fn ratio_from_poisson(nu: f64) -> Result<f64, TheoryError> {
    if !(nu.is_finite() && nu < 1.0) {
        return Err(TheoryError::InvalidParameter {
            name: "Poisson's ratio nu",
            value: nu,
            allowed: "finite and < 1",
        });
    }
    Ok((2.0 / (1.0 - nu)).sqrt())
}

/// Node mass m = ¼ ρ_input π d² (mg) from the paper's input areal density
/// `rho_input` (mg/mm²) and spacing `d` (mm), Eq. 65.
pub fn node_mass_from_rho_input(rho_input: f64, d: f64) -> Result<f64, TheoryError> {
    let rho = positive("rho_input (mg/mm^2)", rho_input)?;
    let d = positive("lattice spacing d (mm)", d)?;
    Ok(0.25 * rho * std::f64::consts::PI * d * d)
}

/// Cell density ρ_cell = π ρ_input/(2√3) (mg/mm²), Eq. 70.
pub fn rho_cell_from_rho_input(rho_input: f64) -> Result<f64, TheoryError> {
    Ok(std::f64::consts::PI / (2.0 * SQRT3) * positive("rho_input (mg/mm^2)", rho_input)?)
}

/// c_P = √(3(3Kn + Ks)/(2π ρ_input)) (km/s), Eq. 68; Kn, Ks in kN/mm, ρ_input in mg/mm².
pub fn cp_from_rho_input(kn: f64, ks: f64, rho_input: f64) -> Result<f64, TheoryError> {
    let (kn, ks) = (positive("Kn (kN/mm)", kn)?, non_negative("Ks (kN/mm)", ks)?);
    let rho = positive("rho_input (mg/mm^2)", rho_input)?;
    Ok((3.0 * (3.0 * kn + ks) / (2.0 * std::f64::consts::PI * rho)).sqrt())
}

/// Relaxed c_S = √(3(Kn + Ks)/(2π ρ_input)) (km/s), Eq. 69.
pub fn cs_from_rho_input(kn: f64, ks: f64, rho_input: f64) -> Result<f64, TheoryError> {
    let (kn, ks) = (positive("Kn (kN/mm)", kn)?, non_negative("Ks (kN/mm)", ks)?);
    let rho = positive("rho_input (mg/mm^2)", rho_input)?;
    Ok((3.0 * (kn + ks) / (2.0 * std::f64::consts::PI * rho)).sqrt())
}

/// A validated lattice for the long-wave relations.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LatticeLongWave {
    kn: f64,
    ks: f64,
    mass: f64,
    spacing: f64,
    inertia: f64,
}

impl LatticeLongWave {
    /// `kn`, `ks`: spring stiffness (kN/mm, Kn > 0, Ks ≥ 0); `mass`: node mass
    /// (mg, > 0); `spacing`: d (mm, > 0); `inertia`: node rotational inertia
    /// (mg·mm², > 0; the disc value m d²/8 is Eq. 76).
    pub fn new(
        kn: f64,
        ks: f64,
        mass: f64,
        spacing: f64,
        inertia: f64,
    ) -> Result<Self, TheoryError> {
        Ok(Self {
            kn: positive("Kn (kN/mm)", kn)?,
            ks: non_negative("Ks (kN/mm)", ks)?,
            mass: positive("node mass m (mg)", mass)?,
            spacing: positive("lattice spacing d (mm)", spacing)?,
            inertia: positive("node inertia I (mg mm^2)", inertia)?,
        })
    }

    /// Stiffness ratio ξ = Ks/Kn, Eq. 72.
    pub fn xi(&self) -> f64 {
        self.ks / self.kn
    }

    /// Disc inertia I⁰ = m d²/8 (mg·mm²), Eq. 76.
    pub fn disc_inertia(&self) -> f64 {
        self.mass * self.spacing * self.spacing / 8.0
    }

    /// Cell area √3 d²/2 (mm²).
    pub fn cell_area(&self) -> f64 {
        SQRT3 * self.spacing * self.spacing / 2.0
    }

    /// ρ_cell = m/(√3 d²/2) (mg/mm²), Eq. 64.
    pub fn rho_cell(&self) -> f64 {
        self.mass / self.cell_area()
    }

    /// λ = √3(Kn − Ks)/4 (2-D modulus, kN/mm), Eq. 66.
    pub fn lame_lambda(&self) -> f64 {
        SQRT3 * (self.kn - self.ks) / 4.0
    }

    /// µ = √3(Kn + Ks)/4 (2-D modulus, kN/mm), Eq. 67.
    pub fn lame_mu(&self) -> f64 {
        SQRT3 * (self.kn + self.ks) / 4.0
    }

    /// c_P = √(3(3Kn + Ks)d²/(8m)) (km/s), both limits, Eq. 62.
    pub fn cp(&self) -> f64 {
        (3.0 * (3.0 * self.kn + self.ks) * self.spacing * self.spacing / (8.0 * self.mass)).sqrt()
    }

    /// c_S (km/s) in the given rotation limit: √(3(Kn + Ks)d²/(8m)) relaxed
    /// (Eq. 63), √(3(Kn + 3Ks)d²/(8m)) frozen.
    pub fn cs(&self, limit: RotationLimit) -> f64 {
        let s = match limit {
            RotationLimit::Relaxed => self.kn + self.ks,
            RotationLimit::Frozen => self.kn + 3.0 * self.ks,
        };
        (3.0 * s * self.spacing * self.spacing / (8.0 * self.mass)).sqrt()
    }

    /// c_P/c_S in the given limit.
    pub fn ratio(&self, limit: RotationLimit) -> f64 {
        self.cp() / self.cs(limit)
    }

    /// Rotational resonance Ω_r = √(3 Ks d²/I) (rad/µs), the k = 0 optical frequency.
    pub fn omega_r(&self) -> f64 {
        (3.0 * self.ks * self.spacing * self.spacing / self.inertia).sqrt()
    }

    /// The long-wave (continuum) estimate of the end of the lower S branch,
    /// ω_c = Ω_r √((1 + ξ)/(1 + 3ξ)) (rad/µs). The lattice's own branch ends lower, because
    /// its S branch also softens with kd: the exact end is the Bloch cut-off
    /// ([`crate::bloch::Branches::cutoff`]), e.g. 2.27 against 2.48 MHz at ξ = 0.108,
    /// I = 14·I⁰, d = 0.08 mm.
    pub fn omega_c(&self) -> f64 {
        let xi = self.xi();
        self.omega_r() * ((1.0 + xi) / (1.0 + 3.0 * xi)).sqrt()
    }

    /// Long-wave c_S²(ω) = c_f² − (c_f² − c_r²)/(1 − ω²/Ω_r²) (km²/s²) at
    /// angular frequency `omega` (rad/µs). Negative in the stop band
    /// ω_c < ω < Ω_r (returned as is). Errors at ω = Ω_r, where it is singular,
    /// and for Ks = 0 (no rotational coupling: Ω_r = 0, c_S = c_r at every ω).
    pub fn cs_sq_at(&self, omega: f64) -> Result<f64, TheoryError> {
        let omega = non_negative("angular frequency omega (rad/us)", omega)?;
        let cr2 = self.cs(RotationLimit::Relaxed).powi(2);
        if self.ks == 0.0 {
            return Ok(cr2);
        }
        let cf2 = self.cs(RotationLimit::Frozen).powi(2);
        let denom = 1.0 - (omega / self.omega_r()).powi(2);
        if denom == 0.0 {
            return Err(TheoryError::AtResonance { omega });
        }
        Ok(cf2 - (cf2 - cr2) / denom)
    }

    /// Long-wave S phase speed c_S(ω) (km/s), `None` where c_S² ≤ 0 (the stop
    /// band ω_c ≤ ω < Ω_r) or at ω = Ω_r.
    pub fn cs_at(&self, omega: f64) -> Result<Option<f64>, TheoryError> {
        match self.cs_sq_at(omega) {
            Ok(c2) => Ok((c2 > 0.0).then(|| c2.sqrt())),
            Err(TheoryError::AtResonance { .. }) => Ok(None),
            Err(e) => Err(e),
        }
    }
}

/// One point of the Fig. 7 curves.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct RatioPoint {
    /// ξ = Ks/Kn.
    pub xi: f64,
    /// c_P/c_S, rotation relaxed (Eq. 71).
    pub relaxed: f64,
    /// c_P/c_S, rotation frozen.
    pub frozen: f64,
}

/// Fig. 7: c_P/c_S against ξ for `n` ξ linearly spaced in [`xi_min`, `xi_max`] (ξ ≥ 0), both limits.
pub fn fig7_ratio_vs_xi(
    xi_min: f64,
    xi_max: f64,
    n: usize,
) -> Result<Vec<RatioPoint>, TheoryError> {
    non_negative("xi_min", xi_min)?;
    curve_range("xi_min", xi_min, "xi_max", xi_max, n)?;
    lin_space(xi_min, xi_max, n)
        .into_iter()
        .map(|xi| {
            Ok(RatioPoint {
                xi,
                relaxed: ratio_sq(xi, RotationLimit::Relaxed)?.sqrt(),
                frozen: ratio_sq(xi, RotationLimit::Frozen)?.sqrt(),
            })
        })
        .collect()
}

/// One point of the Fig. 10 curve.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct PoissonPoint {
    /// c_P/c_S.
    pub ratio: f64,
    /// Poisson's ratio ν (Eq. 75).
    pub poisson: f64,
}

/// Fig. 10: ν against c_P/c_S for `n` ratios linearly spaced in [`ratio_min`, `ratio_max`] (> 0).
pub fn fig10_poisson_vs_ratio(
    ratio_min: f64,
    ratio_max: f64,
    n: usize,
) -> Result<Vec<PoissonPoint>, TheoryError> {
    positive("ratio_min", ratio_min)?;
    curve_range("ratio_min", ratio_min, "ratio_max", ratio_max, n)?;
    lin_space(ratio_min, ratio_max, n)
        .into_iter()
        .map(|ratio| {
            Ok(PoissonPoint {
                ratio,
                poisson: poisson_from_ratio(ratio)?,
            })
        })
        .collect()
}

/// Test oracle: the exact Bloch S branches along a bond (docs/physics.md, "Exact dispersion").
#[cfg(test)]
pub(crate) mod oracle {
    use super::LatticeLongWave;

    /// S-like and optical Bloch frequencies (rad/µs) at wave number `k` (1/mm)
    /// along a bond, from docs/physics.md's H(k) (an independent route: the 2×2
    /// (u_y, θ) block of H(k) v = Ω² diag(m, m, I) v, solved in closed form).
    pub(crate) fn bloch_s_branches(l: &LatticeLongWave, k: f64) -> (f64, f64) {
        let (kn, ks, d, m, i) = (l.kn, l.ks, l.spacing, l.mass, l.inertia);
        let (mut h_yy, mut h_xy, mut h_yt, mut h_xt, mut h_tt) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for p in 0..3 {
            let a = p as f64 * std::f64::consts::PI / 3.0;
            let (n, s) = ([a.cos(), a.sin()], [-a.sin(), a.cos()]);
            let phi = k * d * n[0];
            let w = 2.0 * (1.0 - phi.cos());
            h_yy += w * (kn * n[1] * n[1] + ks * s[1] * s[1]);
            h_xy += w * (kn * n[0] * n[1] + ks * s[0] * s[1]);
            // H_uθ = i Ks d sin φ s: keep the imaginary amplitude.
            h_yt += ks * d * phi.sin() * s[1];
            h_xt += ks * d * phi.sin() * s[0];
            h_tt += ks * d * d / 2.0 * (1.0 + phi.cos());
        }
        // Along a bond the x (P) motion decouples from (u_y, θ).
        assert!(h_xy.abs() < 1e-9 * h_yy.max(1.0) && h_xt.abs() < 1e-9 * h_tt);
        // m I Ω⁴ − (H_yy I + H_θθ m) Ω² + (H_yy H_θθ − |H_yθ|²) = 0.
        let (a, b, c) = (m * i, -(h_yy * i + h_tt * m), h_yy * h_tt - h_yt * h_yt);
        let disc = (b * b - 4.0 * a * c).sqrt();
        let lo = 2.0 * c / (-b + disc); // stable small root
        let hi = (-b + disc) / (2.0 * a);
        (lo.sqrt(), hi.sqrt())
    }

    /// Wave number (1/mm) of the lower S branch at angular frequency `omega`
    /// (rad/µs, below the branch top), by bisection of the monotone branch on
    /// (0, 2π/(√3 d)] (Γ to M along a bond).
    pub(crate) fn k_of_lower_s(l: &LatticeLongWave, omega: f64) -> f64 {
        let (mut lo, mut hi) = (
            0.0f64,
            2.0 * std::f64::consts::PI / (3f64.sqrt() * l.spacing),
        );
        assert!(
            bloch_s_branches(l, hi).0 > omega,
            "omega above the lower S branch"
        );
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if bloch_s_branches(l, mid).0 < omega {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Table 2 as read in docs/physics.md: d = 0.08 mm, m = 49.72 mg, I = 0.04 mg·mm²,
    /// Kn = 77.89 GPa·m = 77 890 kN/mm, Ks = 15.58 GPa·m = 15 580 kN/mm.
    fn table2(inertia: f64) -> LatticeLongWave {
        LatticeLongWave::new(77_890.0, 15_580.0, 49.72, 0.08, inertia).unwrap()
    }

    #[test]
    fn table2_speeds_match_physics_notes() {
        // docs/physics.md: c_P ≈ 3.469 km/s, c_S ≈ 2.124 km/s (relaxed),
        // Ω_r ≈ 86.5 rad/µs, ρ_cell = copper's 8970 kg/m³ at 1 m thickness
        // (8970 mg/mm², quoted to 4 digits).
        let l = table2(0.04);
        assert!((l.cp() - 3.469).abs() < 0.5e-3, "cp {}", l.cp());
        assert!((l.cs(RotationLimit::Relaxed) - 2.124).abs() < 0.5e-3);
        assert!((l.omega_r() - 86.5).abs() < 0.05, "omega_r {}", l.omega_r());
        assert!(
            (l.rho_cell() - 8970.0).abs() < 1.0,
            "rho_cell {}",
            l.rho_cell()
        );
        assert!((l.xi() - 0.2).abs() < 1e-3);
        // The relaxed ratio the paper quotes as 1.63 "without rotation" (Sec. 3.5).
        assert!((l.ratio(RotationLimit::Relaxed) - 1.63).abs() < 0.005);
    }

    #[test]
    fn speeds_equal_lame_over_cell_density() {
        // Eqs. 62–63 with Eqs. 64, 66–67 against the closed forms: pure algebra,
        // so agreement to rounding (1e-13 relative).
        let l = table2(0.04);
        let cp = ((l.lame_lambda() + 2.0 * l.lame_mu()) / l.rho_cell()).sqrt();
        let cs = (l.lame_mu() / l.rho_cell()).sqrt();
        assert!(((cp - l.cp()) / cp).abs() < 1e-13);
        assert!(((cs - l.cs(RotationLimit::Relaxed)) / cs).abs() < 1e-13);
    }

    #[test]
    fn ratios_follow_eq71_and_frozen_limit() {
        let l = table2(0.04);
        for limit in [RotationLimit::Relaxed, RotationLimit::Frozen] {
            let r2 = ratio_sq(l.xi(), limit).unwrap();
            assert!((l.ratio(limit).powi(2) - r2).abs() < 1e-13);
        }
        // Exact values at ξ = 0.2: 3.2/1.2 and 3.2/1.6 = 2.
        assert!((ratio_sq(0.2, RotationLimit::Relaxed).unwrap() - 8.0 / 3.0).abs() < 1e-15);
        assert!((ratio_sq(0.2, RotationLimit::Frozen).unwrap() - 2.0).abs() < 1e-15);
        // ξ = 0: c_P/c_S = √3 in both limits (Sec. 3.4).
        for limit in [RotationLimit::Relaxed, RotationLimit::Frozen] {
            assert!((ratio_sq(0.0, limit).unwrap() - 3.0).abs() < 1e-15);
        }
        assert!(ratio_sq(-0.1, RotationLimit::Relaxed).is_err());
    }

    #[test]
    fn xi_inverse_round_trips_and_refuses_above_sqrt3() {
        for limit in [RotationLimit::Relaxed, RotationLimit::Frozen] {
            for &xi in &[0.0, 0.05, 0.2, 0.5, 1.0, 3.0] {
                let r = ratio_sq(xi, limit).unwrap().sqrt();
                let back = xi_for_ratio(r, limit).unwrap();
                assert!((back - xi).abs() < 1e-13, "{limit:?} xi {xi}: {back}");
            }
            // Copper's Table 1 ratio 1.9304 is above √3: unreachable in either limit.
            let e = xi_for_ratio(1.9304, limit).unwrap_err();
            assert!(e.to_string().contains("sqrt(3)"), "{e}");
        }
        assert!(xi_for_ratio(1.0, RotationLimit::Relaxed).is_err());
        // The frozen limit reaches below 1: ξ = 1 gives c_P/c_S = 1.
        assert!((xi_for_ratio(1.0, RotationLimit::Frozen).unwrap() - 1.0).abs() < 1e-15);
    }

    #[test]
    fn poisson_matches_paper_numbers() {
        // Sec. 3.5: ratio 1.63 → ν ≈ 0.247, ratio 1.93 → ν ≈ 0.463 (3 digits quoted).
        assert!((poisson_from_ratio(1.63).unwrap() - 0.247).abs() < 0.5e-3);
        assert!((poisson_from_ratio(1.93).unwrap() - 0.463).abs() < 0.5e-3);
        // The 2-D classical-LSM bound 1/3 sits at ratio √3 (Eq. 75).
        assert!((poisson_from_ratio(3f64.sqrt()).unwrap() - 1.0 / 3.0).abs() < 1e-15);
        for &nu in &[-0.9, 0.0, 0.25, 1.0 / 3.0, 0.463, 0.99] {
            let back = poisson_from_ratio(ratio_from_poisson(nu).unwrap()).unwrap();
            assert!((back - nu).abs() < 1e-14);
        }
        assert!(ratio_from_poisson(1.0).is_err());
        assert!(poisson_from_ratio(0.0).is_err());
        assert!(poisson_from_ratio(f64::INFINITY).is_err());
    }

    #[test]
    fn input_density_form_agrees_with_mass_form() {
        // Eqs. 65, 68–70 against the mass form: m = ¼ρπd², so both are the same
        // expression; agreement to rounding.
        let (kn, ks, d, rho_in) = (77_890.0, 15_580.0, 0.08, 9891.0);
        let m = node_mass_from_rho_input(rho_in, d).unwrap();
        let l = LatticeLongWave::new(kn, ks, m, d, m * d * d / 8.0).unwrap();
        let cp = cp_from_rho_input(kn, ks, rho_in).unwrap();
        let cs = cs_from_rho_input(kn, ks, rho_in).unwrap();
        assert!(((cp - l.cp()) / cp).abs() < 1e-14);
        assert!(((cs - l.cs(RotationLimit::Relaxed)) / cs).abs() < 1e-14);
        let rc = rho_cell_from_rho_input(rho_in).unwrap();
        assert!(((rc - l.rho_cell()) / rc).abs() < 1e-14);
    }

    #[test]
    fn omega_c_is_where_cs_sq_vanishes() {
        // ω_c = Ω_r √((1 + ξ)/(1 + 3ξ)) makes c_S²(ω) = 0: check to rounding.
        for &xi in &[0.05, 0.2, 1.0] {
            let l = LatticeLongWave::new(1000.0, 1000.0 * xi, 50.0, 0.1, 0.3).unwrap();
            let cs2 = l.cs_sq_at(l.omega_c()).unwrap();
            let scale = l.cs(RotationLimit::Frozen).powi(2);
            assert!((cs2 / scale).abs() < 1e-13, "xi {xi}: {cs2}");
            assert!(l.omega_c() < l.omega_r());
            // Limits: relaxed at ω = 0, tending to frozen at ω ≫ Ω_r, negative in the stop band.
            let cr = l.cs(RotationLimit::Relaxed);
            assert!((l.cs_at(0.0).unwrap().unwrap() - cr).abs() < 1e-14);
            let far = l.cs_at(1e6 * l.omega_r()).unwrap().unwrap();
            assert!(((far - l.cs(RotationLimit::Frozen)) / far).abs() < 1e-10);
            let mid = 0.5 * (l.omega_c() + l.omega_r());
            assert!(l.cs_sq_at(mid).unwrap() < 0.0);
            assert_eq!(l.cs_at(mid).unwrap(), None);
        }
    }

    #[test]
    fn frequency_dependent_cs_matches_bloch_in_long_wave_band() {
        // Large inertia (10⁴ I⁰) puts Ω_r ≈ 0.87 rad/µs so both S branches near
        // the resonance are reached at kd ≤ 0.04. The long-wave formula drops
        // O((kd)²) lattice terms (β_lattice = −d²/72 along a bond, and
        // H_θθ = 3Ks d²(1 − (kd)²/8) shifts the resonance by O((kd)²)); near Ω_r
        // that shift is amplified by 1/|1 − ω²/Ω_r²|. So the relative difference
        // in c² must stay below (kd)²(1 + 1/|1 − ω²/Ω_r²|) (observed: 5–20×
        // inside). A wrong formula (relaxed c_S alone) misses by up to 400×.
        let l0 = table2(0.04);
        let l =
            LatticeLongWave::new(77_890.0, 15_580.0, 49.72, 0.08, 1e4 * l0.disc_inertia()).unwrap();
        for &k in &[0.02, 0.1, 0.2, 0.3, 0.4, 0.5] {
            let kd2 = (k * l.spacing).powi(2);
            let (lo, hi) = oracle::bloch_s_branches(&l, k);
            assert!(lo < l.omega_c() && hi > l.omega_r());
            for omega in [lo, hi] {
                let c2_bloch = (omega / k).powi(2);
                let c2_formula = l.cs_sq_at(omega).unwrap();
                let rel = ((c2_formula - c2_bloch) / c2_bloch).abs();
                let near = 1.0 / (1.0 - (omega / l.omega_r()).powi(2)).abs();
                assert!(
                    rel < kd2 * (1.0 + near),
                    "k {k} omega {omega}: {c2_formula} vs {c2_bloch} ({rel:e})"
                );
            }
        }
    }

    #[test]
    fn curves_have_expected_shape() {
        let f7 = fig7_ratio_vs_xi(0.0, 1.0, 11).unwrap();
        assert_eq!(f7.len(), 11);
        assert!((f7[0].relaxed - 3f64.sqrt()).abs() < 1e-15);
        assert!((f7[10].relaxed - 2f64.sqrt()).abs() < 1e-15); // (3+1)/(1+1) = 2
        assert!((f7[10].frozen - 1.0).abs() < 1e-15); // (3+1)/(1+3) = 1
        assert!(f7.iter().all(|p| p.frozen <= p.relaxed));
        let f10 = fig10_poisson_vs_ratio(1.2, 2.0, 9).unwrap();
        assert!((f10[8].poisson - 0.5).abs() < 1e-15); // 1 − 2/4
        assert!(f10.windows(2).all(|w| w[1].poisson > w[0].poisson));
        assert!(fig10_poisson_vs_ratio(0.0, 2.0, 9).is_err());
        assert!(fig7_ratio_vs_xi(0.5, 0.5, 9).is_err());
    }

    #[test]
    fn rejects_bad_lattice() {
        assert!(LatticeLongWave::new(0.0, 1.0, 1.0, 1.0, 1.0).is_err());
        assert!(LatticeLongWave::new(1.0, -1.0, 1.0, 1.0, 1.0).is_err());
        assert!(LatticeLongWave::new(1.0, 1.0, 1.0, 1.0, 0.0).is_err());
        let l = LatticeLongWave::new(1.0, 1.0, 1.0, 1.0, 1.0).unwrap();
        assert!(matches!(
            l.cs_sq_at(l.omega_r()),
            Err(TheoryError::AtResonance { .. })
        ));
        assert!(l.cs_sq_at(-1.0).is_err());
        // Ks = 0: no rotational coupling, c_S = c_r at any frequency.
        let l = LatticeLongWave::new(1.0, 0.0, 1.0, 1.0, 1.0).unwrap();
        assert_eq!(
            l.cs_sq_at(5.0).unwrap(),
            l.cs(RotationLimit::Relaxed).powi(2)
        );
    }
}
