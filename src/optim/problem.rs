//! The problem abstraction: a residual vector `r(x)` (argmin style: the
//! problem knows nothing of the solver).

use rayon::prelude::*;
use thiserror::Error;

/// Why one evaluation of `r(x)` (or of its Jacobian) failed. For a Dakota
/// analysis driver this is e.g. a results file starting with `FAIL`.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("evaluation failed: {message}")]
pub struct EvalFailure {
    /// What went wrong, for the report.
    pub message: String,
}

impl EvalFailure {
    /// A failure with the given message.
    pub fn new(message: impl Into<String>) -> Self {
        Self {
            message: message.into(),
        }
    }
}

/// A nonlinear least-squares problem: minimise `½‖r(x)‖²` over the box
/// `lower ≤ x ≤ upper`.
///
/// The solver only ever calls [`eval`](Residuals::eval) and
/// [`eval_batch`](Residuals::eval_batch) with points inside the bounds,
/// finite-difference points included.
pub trait Residuals: Sync {
    /// Number of parameters `n` (length of `x`).
    fn n_params(&self) -> usize;

    /// Number of residuals `m` (length of `r`).
    fn n_residuals(&self) -> usize;

    /// Evaluate the residuals at `x` into `out` (length `m`).
    ///
    /// `x` is always inside the bounds. Return `Err` when the evaluation
    /// failed; non-finite values written to `out` are also treated as a
    /// failure by the solver.
    fn eval(&self, x: &[f64], out: &mut [f64]) -> Result<(), EvalFailure>;

    /// Evaluate several points. The result must have one entry per point, in
    /// input order.
    ///
    /// The default runs [`eval`](Residuals::eval) for every point in parallel
    /// with rayon; each point writes only its own slot, so results do not
    /// depend on the thread count. A CLI overrides this to run several driver
    /// processes concurrently.
    fn eval_batch(&self, xs: &[Vec<f64>]) -> Vec<Result<Vec<f64>, EvalFailure>> {
        let m = self.n_residuals();
        xs.par_iter()
            .map(|x| {
                let mut out = vec![0.0; m];
                self.eval(x, &mut out).map(|()| out)
            })
            .collect()
    }

    /// Whether [`jacobian`](Residuals::jacobian) is implemented. Only then may
    /// [`JacobianMethod::Analytic`](super::JacobianMethod::Analytic) be used.
    fn has_jacobian(&self) -> bool {
        false
    }

    /// Analytic Jacobian at `x`, row-major `m × n`:
    /// `jac[i * n + j] = ∂r_i/∂x_j`. Only called when
    /// [`has_jacobian`](Residuals::has_jacobian) is true.
    fn jacobian(&self, _x: &[f64], _jac: &mut [f64]) -> Result<(), EvalFailure> {
        Err(EvalFailure::new("no analytic Jacobian implemented"))
    }
}
