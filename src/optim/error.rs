//! Typed errors for invalid solver input.
//!
//! Only malformed *input* is an error. Everything that happens while solving
//! (convergence, limits, failed evaluations) is reported as data in
//! [`Report::termination`](super::Report::termination).

use thiserror::Error;

/// An input the solver refuses to start with. Each variant names the offending
/// item and what is allowed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum OptimError {
    /// The problem declares zero parameters or zero residuals.
    #[error("the problem has {n_params} parameters and {n_residuals} residuals; both must be at least 1")]
    EmptyProblem {
        /// Declared number of parameters.
        n_params: usize,
        /// Declared number of residuals.
        n_residuals: usize,
    },

    /// A vector does not have the length the problem declares.
    #[error("{what} has length {found}, but the problem has {expected} parameters")]
    DimensionMismatch {
        /// Which input (`"initial point"`, `"lower bounds"`, `"upper bounds"`).
        what: &'static str,
        /// Length required by [`Residuals::n_params`](super::Residuals::n_params).
        expected: usize,
        /// Length given.
        found: usize,
    },

    /// A bound pair is NaN or has `lower > upper`.
    #[error("bounds of parameter {index} are [{lower}, {upper}]; need lower <= upper, no NaN (use +-inf for no bound)")]
    InvalidBound {
        /// 0-based parameter index.
        index: usize,
        /// Lower bound given.
        lower: f64,
        /// Upper bound given.
        upper: f64,
    },

    /// A component of the initial point is NaN or infinite.
    #[error("initial value of parameter {index} is {value}; it must be finite")]
    StartNotFinite {
        /// 0-based parameter index.
        index: usize,
        /// Value given.
        value: f64,
    },

    /// A component of the initial point lies outside its bounds.
    #[error(
        "initial value of parameter {index} is {value}, outside its bounds [{lower}, {upper}]"
    )]
    StartOutsideBounds {
        /// 0-based parameter index.
        index: usize,
        /// Value given.
        value: f64,
        /// Lower bound.
        lower: f64,
        /// Upper bound.
        upper: f64,
    },

    /// A solver setting is out of its allowed range.
    #[error("setting `{name}` = {value} is invalid; allowed: {allowed}")]
    InvalidSetting {
        /// Setting name (the field of [`Settings`](super::Settings)).
        name: &'static str,
        /// Value given.
        value: f64,
        /// Human-readable allowed range.
        allowed: &'static str,
    },

    /// [`JacobianMethod::Analytic`](super::JacobianMethod::Analytic) was
    /// requested but the problem does not provide a Jacobian.
    #[error("analytic Jacobian requested, but the problem's `has_jacobian()` is false")]
    NoAnalyticJacobian,
}
