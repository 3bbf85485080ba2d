//! Closed-form theory the simulations are compared against (pure functions, no I/O).
//!
//! Units: mm, µs, mg. Velocity km/s (= mm/µs), wave number 1/mm, angular
//! frequency rad/µs, stiffness kN/mm, 2-D moduli kN/mm (= GPa·mm of thickness),
//! 2-D (areal) density mg/mm², inertia mg·mm².
//!
//! - [`mcst`]: the modified couple stress theory of the paper's Sec. 2,
//!   Eqs. 26–38 (shear-wave dispersion ω² = k²c₀²(1 + l²k²)).
//! - [`longwave`]: long-wave (k → 0) relations of the triangular lattice,
//!   Eqs. 62–75, in both rotation limits (relaxed and frozen), the
//!   frequency-dependent S speed of the micro-polar lattice, Poisson's ratio
//!   (Eq. 75), and the curves of Figs. 7 and 10.
//! - [`rayleigh`]: the 2-D isotropic Rayleigh-wave speed from c_P and c_S.
//!
//! Every function validates its inputs and returns [`TheoryError`] naming the
//! offending quantity and the allowed range; nothing here panics on input.

pub mod longwave;
pub mod mcst;
pub mod rayleigh;

pub use longwave::{
    cp_from_rho_input, cs_from_rho_input, fig10_poisson_vs_ratio, fig7_ratio_vs_xi,
    node_mass_from_rho_input, poisson_from_ratio, ratio_from_poisson, ratio_sq,
    rho_cell_from_rho_input, static_poisson, xi_for_ratio, LatticeLongWave, PoissonPoint,
    RatioPoint, RotationLimit,
};
pub use mcst::{c2_star, cg_star, fig1_curve, CoupleStress, Fig1Point};
pub use rayleigh::{rayleigh_speed, rayleigh_speed_frozen_rotation, rayleigh_speed_ratio};

/// Errors of the theory functions: an input outside its physical range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TheoryError {
    /// A parameter is non-finite or outside its allowed range.
    #[error("invalid {name} = {value}: allowed {allowed}")]
    InvalidParameter {
        /// Name of the parameter, with its unit.
        name: &'static str,
        /// The value received.
        value: f64,
        /// The allowed range, in words.
        allowed: &'static str,
    },
    /// A target velocity ratio cannot be produced by any stiffness ratio ξ ≥ 0.
    #[error(
        "velocity ratio c_P/c_S = {ratio} is unreachable in the {limit} long-wave limit: \
         allowed {allowed} (xi = Ks/Kn >= 0)"
    )]
    UnreachableRatio {
        /// The requested c_P/c_S.
        ratio: f64,
        /// The rotation limit, "relaxed" or "frozen".
        limit: &'static str,
        /// The reachable range, in words.
        allowed: &'static str,
    },
    /// The frequency equals the rotational resonance Ω_r, where c_S²(ω) is singular.
    #[error("angular frequency {omega} rad/us is the rotational resonance Omega_r: c_S^2 is singular there")]
    AtResonance {
        /// The angular frequency, rad/µs.
        omega: f64,
    },
}

/// Checks that `value` is finite and strictly positive.
pub(crate) fn positive(name: &'static str, value: f64) -> Result<f64, TheoryError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(TheoryError::InvalidParameter {
            name,
            value,
            allowed: "finite and > 0",
        })
    }
}

/// Checks that `value` is finite and non-negative.
pub(crate) fn non_negative(name: &'static str, value: f64) -> Result<f64, TheoryError> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(TheoryError::InvalidParameter {
            name,
            value,
            allowed: "finite and >= 0",
        })
    }
}

/// `n` points from `lo` to `hi` inclusive, logarithmically spaced (`lo`, `hi` > 0, `n` ≥ 2).
pub(crate) fn log_space(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    let (a, b) = (lo.ln(), hi.ln());
    let last = (n - 1) as f64;
    (0..n)
        .map(|i| (a + (b - a) * i as f64 / last).exp())
        .collect()
}

/// `n` points from `lo` to `hi` inclusive, linearly spaced (`n` ≥ 2).
pub(crate) fn lin_space(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    let last = (n - 1) as f64;
    (0..n).map(|i| lo + (hi - lo) * i as f64 / last).collect()
}

/// Validates a curve request: finite `lo < hi` and at least two points.
pub(crate) fn curve_range(
    lo_name: &'static str,
    lo: f64,
    hi_name: &'static str,
    hi: f64,
    n: usize,
) -> Result<(), TheoryError> {
    if !lo.is_finite() {
        return Err(TheoryError::InvalidParameter {
            name: lo_name,
            value: lo,
            allowed: "finite",
        });
    }
    if !(hi.is_finite() && hi > lo) {
        return Err(TheoryError::InvalidParameter {
            name: hi_name,
            value: hi,
            allowed: "finite and greater than the lower end",
        });
    }
    if n < 2 {
        return Err(TheoryError::InvalidParameter {
            name: "number of curve points",
            value: n as f64,
            allowed: ">= 2",
        });
    }
    Ok(())
}
