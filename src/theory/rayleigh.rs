//! Rayleigh-wave speed of a 2-D isotropic half-plane from c_P and c_S.
//!
//! With η = c_R/c_S and s = c_S²/c_P², the Rayleigh equation is
//! (2 − η²)² = 4 √(1 − s η²) √(1 − η²), with the physical root in (0, 1).
//!
//! Writing x = η² and q = (1 − s x)(1 − x), the Rayleigh function factors as
//! f(η) = (2 − x)² − 4√q = x·C(x)/((2 − x)² + 4√q) with the cubic
//! C(x) = x³ − 8x² + (24 − 16s)x − 16(1 − s). The denominator is positive on
//! (0, 1), so on that interval the roots of the unsquared equation are exactly
//! the roots of C (no spurious roots enter). C(0) = −16(1 − s) < 0 and C(1) = 1 > 0
//! bracket a root, and it is the only one: three roots in (0, 1) would sum to
//! less than 3, but the roots of C sum to 8. The root is found by bisection of
//! C on [0, 1] to machine precision (no initial guess, no failure mode).

use super::{positive, TheoryError};

/// c_R/c_S of the half-plane with P speed `cp` and S speed `cs` (km/s, cp > cs > 0).
pub fn rayleigh_speed_ratio(cp: f64, cs: f64) -> Result<f64, TheoryError> {
    let cs = positive("c_S (km/s)", cs)?;
    let cp = positive("c_P (km/s)", cp)?;
    if cp <= cs {
        return Err(TheoryError::InvalidParameter {
            name: "c_P (km/s)",
            value: cp,
            allowed: "greater than c_S (2-D bulk modulus > 0)",
        });
    }
    let s = (cs / cp).powi(2);
    let cubic = |x: f64| ((x - 8.0) * x + (24.0 - 16.0 * s)) * x - 16.0 * (1.0 - s);
    Ok(bisect(0.0, 1.0, cubic).sqrt())
}

/// The root of `g` in [lo, hi] where `g < 0` below it and `≥ 0` above, by bisection to
/// machine precision (each halving gains one bit; stop when the bracket cannot shrink).
fn bisect(mut lo: f64, mut hi: f64, g: impl Fn(f64) -> f64) -> f64 {
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if g(mid) < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Rayleigh-wave speed c_R (km/s) of the half-plane with `cp`, `cs` (km/s).
pub fn rayleigh_speed(cp: f64, cs: f64) -> Result<f64, TheoryError> {
    Ok(cs * rayleigh_speed_ratio(cp, cs)?)
}

/// Surface-wave speed (km/s) of the lattice's *frozen-rotation* continuum (θ held at 0, the
/// I → ∞ LSM): energy ½λ(tr ε)² + µ ε:ε + ½η w² with Eqs. 66–67's λ, µ and w the rigid
/// rotation (see [`crate::fem::Continuum`]). Its bulk waves are those of plane elasticity with
/// c_P and c_S,frozen = √((µ + η)/ρ), but the two energies differ by the null Lagrangian
/// 2η det ∇u, which changes the free-surface traction. For a wave e^{ik(x − ct)} e^{kqy}
/// the traction-free determinant becomes
/// ```text
/// (2 − c²/c_S,relaxed²)² = 4 √(1 − c²/c_P²) √(1 − c²/c_S,frozen²)
/// ```
/// (with c_S,frozen = c_S,relaxed it is Rayleigh's equation). In y = c² the left side minus
/// the right is convex on [0, c_S,frozen²], zero at 0 with a negative slope, so a positive
/// value at c_S,frozen brackets exactly one root; it is found by bisection.
pub fn rayleigh_speed_frozen_rotation(
    cp: f64,
    cs_relaxed: f64,
    cs_frozen: f64,
) -> Result<f64, TheoryError> {
    let cp = positive("c_P (km/s)", cp)?;
    let csr = positive("c_S relaxed (km/s)", cs_relaxed)?;
    let csf = positive("c_S frozen (km/s)", cs_frozen)?;
    if csf < csr || cp <= csf {
        return Err(TheoryError::InvalidParameter {
            name: "c_S frozen (km/s)",
            value: csf,
            allowed: "at least c_S relaxed and below c_P",
        });
    }
    let (a, f, p) = (csr * csr, csf * csf, cp * cp);
    let g = |y: f64| (2.0 - y / a).powi(2) - 4.0 * ((1.0 - y / p) * (1.0 - y / f)).max(0.0).sqrt();
    if g(f) <= 0.0 {
        return Err(TheoryError::InvalidParameter {
            name: "c_S frozen (km/s)",
            value: csf,
            allowed: "small enough beside c_S relaxed for a surface wave to exist ((2 − c_Sf²/c_Sr²)² > 0)",
        });
    }
    Ok(bisect(0.0, f, g).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Residual of the unsquared Rayleigh equation, relative to its terms (~4).
    fn residual(eta: f64, s: f64) -> f64 {
        let x = eta * eta;
        ((2.0 - x).powi(2) - 4.0 * ((1.0 - s * x) * (1.0 - x)).sqrt()) / 4.0
    }

    #[test]
    fn poisson_solid_has_exact_root() {
        // c_P/c_S = √3 (λ = µ): the cubic factors as (x − 4)(3x² − 12x + 8),
        // so η² = 2 − 2/√3 exactly, η = 0.919 402 ….
        let eta = rayleigh_speed_ratio(3f64.sqrt(), 1.0).unwrap();
        let exact = (2.0 - 2.0 / 3f64.sqrt()).sqrt();
        assert!((eta - exact).abs() < 1e-14, "{eta} vs {exact}");
        assert!((eta - 0.9194).abs() < 0.5e-4);
    }

    #[test]
    fn incompressible_limit() {
        // s → 0: x³ − 8x² + 24x − 16 = 0, η = 0.955 313 (classical value 0.9553).
        let eta = rayleigh_speed_ratio(1e8, 1.0).unwrap();
        assert!((eta - 0.9553).abs() < 0.5e-4, "{eta}");
        assert!(residual(eta, 1e-16).abs() < 1e-14);
    }

    #[test]
    fn table2_relaxed_ratio() {
        // (c_P/c_S)² = 3.2/1.2 (ξ = 0.2, rotation relaxed). docs/physics.md quotes
        // c_R/c_S ≈ 0.911; the root of x³ − 8x² + 18x − 10 = 0 is
        // x = 0.829 9…, η = 0.911 0….
        let r = (3.2f64 / 1.2).sqrt();
        let eta = rayleigh_speed_ratio(r, 1.0).unwrap();
        assert!((eta - 0.911).abs() < 0.5e-3, "{eta}");
        assert!(residual(eta, 1.0 / (r * r)).abs() < 1e-14);
        let c_r = rayleigh_speed(3.469, 2.124).unwrap();
        assert!((c_r / 2.124 - rayleigh_speed_ratio(3.469, 2.124).unwrap()).abs() < 1e-15);
    }

    #[test]
    fn root_solves_unsquared_equation_over_the_range() {
        // From c_P/c_S just above 1 (auxetic 2-D, ν → −1) to 100.
        let mut prev = 0.0;
        for i in 0..=200 {
            let r = 1.0 + 1e-3 + i as f64 * 0.5;
            let eta = rayleigh_speed_ratio(r, 1.0).unwrap();
            assert!(eta > 0.0 && eta < 1.0);
            assert!(residual(eta, 1.0 / (r * r)).abs() < 1e-13, "r {r}");
            // c_R/c_S grows monotonically with c_P/c_S.
            assert!(eta > prev);
            prev = eta;
        }
    }

    #[test]
    fn frozen_rotation_surface_wave() {
        // No rotation modulus: Rayleigh's equation.
        for (cp, cs) in [(3.469, 2.124), (2.0, 1.0), (10.0, 1.0)] {
            let a = rayleigh_speed_frozen_rotation(cp, cs, cs).unwrap();
            let b = rayleigh_speed(cp, cs).unwrap();
            assert!((a - b).abs() < 1e-12 * b, "{a} vs {b}");
        }
        // Table 2 (ξ = 0.2): c_S,frozen/c_S,relaxed = √(1.6/1.2); the root solves the
        // unsquared determinant and lies just below c_S,frozen, far above the Navier
        // estimate rayleigh_speed(c_P, c_S,frozen).
        let (cp, csr) = (3.469, 2.124);
        let csf = csr * (1.6f64 / 1.2).sqrt();
        let c = rayleigh_speed_frozen_rotation(cp, csr, csf).unwrap();
        let y = c * c;
        let det = (2.0 - y / (csr * csr)).powi(2)
            - 4.0 * ((1.0 - y / (cp * cp)) * (1.0 - y / (csf * csf))).sqrt();
        assert!(det.abs() < 1e-12, "{det}");
        assert!(c < csf && c > 0.98 * csf, "{c} vs {csf}");
        assert!(c > 1.1 * rayleigh_speed(cp, csf).unwrap());
        assert!(rayleigh_speed_frozen_rotation(cp, csf, csr).is_err());
        assert!(rayleigh_speed_frozen_rotation(2.0, 1.0, 2.5).is_err());
    }

    #[test]
    fn rejects_cp_not_above_cs() {
        assert!(rayleigh_speed_ratio(1.0, 1.0).is_err());
        assert!(rayleigh_speed_ratio(0.5, 1.0).is_err());
        assert!(rayleigh_speed_ratio(f64::NAN, 1.0).is_err());
        assert!(rayleigh_speed_ratio(2.0, 0.0).is_err());
    }
}
