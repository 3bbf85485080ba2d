//! What the solver returns (termination is data) and what it tells an
//! observer on every iteration.

use super::stats::Statistics;

/// Why the solver stopped. The first four are convergence in NL2SOL's sense;
/// Dakota prints the string of [`Termination::nl2sol_message`].
#[derive(Debug, Clone, PartialEq)]
pub enum Termination {
    /// `½‖r‖² ≤ absolute_conv_tol` (NL2SOL `AFCTOL`).
    AbsoluteFunctionConvergence,
    /// The model predicts at most `convergence_tolerance·½‖r‖²` further
    /// decrease (NL2SOL `RFCTOL`). Also reported when every parameter is held
    /// at a bound with the gradient pointing outward (a KKT vertex).
    RelativeFunctionConvergence,
    /// An accepted full Gauss–Newton step was at most `x_conv_tol` in scaled
    /// relative size (NL2SOL `XCTOL`).
    XConvergence,
    /// Steps of scaled length `singular_radius·‖r‖` are predicted to remove
    /// at most `singular_conv_tol·½‖r‖²` while the Gauss–Newton step is
    /// longer: the parameters are not determined by the data (NL2SOL
    /// `SCTOL`).
    SingularConvergence,
    /// No acceptable step could be found although no convergence test holds:
    /// the rejected step shrank below `false_conv_tol` (NL2SOL `XFTOL`).
    /// Typical causes are noise in `r` or an inaccurate Jacobian.
    FalseConvergence,
    /// `max_iterations` reached.
    MaxIterations,
    /// `max_function_evaluations` reached (finite-difference evaluations are
    /// not counted, as in NL2SOL).
    MaxFunctionEvaluations,
    /// The residuals could not be evaluated at the initial point.
    InitialEvaluationFailed {
        /// The failure message of that evaluation.
        message: String,
    },
    /// A Jacobian could not be formed (a finite-difference column failed in
    /// both directions, or the analytic Jacobian failed).
    JacobianEvaluationFailed {
        /// The failure message.
        message: String,
    },
    /// Trial points kept failing; the trust region shrank (by 4× per failure)
    /// below `false_conv_tol` without finding an evaluable point.
    TrialEvaluationsFailed {
        /// Message of the last failure.
        message: String,
    },
}

impl Termination {
    /// True for the four convergence outcomes.
    pub fn is_converged(&self) -> bool {
        matches!(
            self,
            Self::AbsoluteFunctionConvergence
                | Self::RelativeFunctionConvergence
                | Self::XConvergence
                | Self::SingularConvergence
        )
    }

    /// The corresponding NL2SOL banner (NL2SOL `DITSUM`), as Dakota prints it.
    pub fn nl2sol_message(&self) -> &'static str {
        match self {
            Self::AbsoluteFunctionConvergence => "***** ABSOLUTE FUNCTION CONVERGENCE *****",
            Self::RelativeFunctionConvergence => "***** RELATIVE FUNCTION CONVERGENCE *****",
            Self::XConvergence => "***** X-CONVERGENCE *****",
            Self::SingularConvergence => "***** SINGULAR CONVERGENCE *****",
            Self::FalseConvergence => "***** FALSE CONVERGENCE *****",
            Self::MaxIterations => "***** ITERATION LIMIT *****",
            Self::MaxFunctionEvaluations => "***** FUNCTION EVALUATION LIMIT *****",
            Self::InitialEvaluationFailed { .. } => "***** INITIAL F(X) CANNOT BE COMPUTED *****",
            Self::JacobianEvaluationFailed { .. } => "***** GRADIENT COULD NOT BE COMPUTED *****",
            Self::TrialEvaluationsFailed { .. } => "***** FALSE CONVERGENCE *****",
        }
    }
}

/// Counts of residual-vector evaluations requested from the problem.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct EvaluationCounts {
    /// The solver's own evaluations: the initial point and every trial point
    /// (NL2SOL's "FUNC. EVALS"; limited by `max_function_evaluations`).
    pub function: usize,
    /// Finite-difference evaluations, including the final Jacobian for the
    /// statistics and any retries in the opposite direction.
    pub finite_difference: usize,
    /// How many of all the above failed (error or non-finite values).
    pub failed: usize,
}

impl EvaluationCounts {
    /// Every residual-vector evaluation requested (what a Dakota driver would
    /// be run for).
    pub fn total(&self) -> usize {
        self.function + self.finite_difference
    }
}

/// Where a parameter ended relative to its bounds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BoundState {
    /// Strictly inside the box.
    Free,
    /// Equal to its lower bound.
    AtLower,
    /// Equal to its upper bound.
    AtUpper,
    /// Lower and upper bound coincide.
    Fixed,
}

/// The outcome of a solve.
#[derive(Debug, Clone, PartialEq)]
pub struct Report {
    /// Best parameters found (the last accepted point; inside the bounds).
    pub x: Vec<f64>,
    /// Residuals at `x`; `None` only if the initial evaluation failed.
    pub residuals: Option<Vec<f64>>,
    /// `½‖r(x)‖²`; `None` only if the initial evaluation failed.
    pub cost: Option<f64>,
    /// `‖r(x)‖`; `None` only if the initial evaluation failed.
    pub residual_norm: Option<f64>,
    /// Why the solver stopped.
    pub termination: Termination,
    /// Number of accepted steps.
    pub iterations: usize,
    /// Number of Jacobians formed (including the one for the statistics).
    pub jacobian_evaluations: usize,
    /// Residual-vector evaluation counts.
    pub evaluations: EvaluationCounts,
    /// Bound state of each parameter at `x`.
    pub bound_states: Vec<BoundState>,
    /// Covariance and confidence intervals at `x`, or why they are unavailable.
    pub statistics: Statistics,
}

/// What the observer sees after the initial evaluation (iteration 0) and after
/// every accepted step.
#[derive(Debug, Clone, PartialEq)]
pub struct IterationRecord<'a> {
    /// Accepted steps so far.
    pub iteration: usize,
    /// Current point.
    pub x: &'a [f64],
    /// `½‖r‖²` at `x`.
    pub cost: f64,
    /// `‖r‖` at `x`.
    pub residual_norm: f64,
    /// Levenberg–Marquardt parameter `λ` of the accepted step (0 for a full
    /// Gauss–Newton step and at iteration 0).
    pub lm_parameter: f64,
    /// Trust-region radius `Δ` after the step, in the scaled norm `‖D s‖`
    /// (0 at iteration 0).
    pub trust_radius: f64,
    /// Ratio of actual to predicted reduction of the accepted step (0 at
    /// iteration 0).
    pub ratio: f64,
    /// Evaluations so far.
    pub evaluations: EvaluationCounts,
}

/// Receives progress; never called with printing inside the solver.
pub trait Observer {
    /// Called after the initial evaluation and after every accepted step.
    fn observe(&mut self, record: &IterationRecord<'_>);
}

impl<F: FnMut(&IterationRecord<'_>)> Observer for F {
    fn observe(&mut self, record: &IterationRecord<'_>) {
        self(record)
    }
}

/// An observer that ignores everything.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoObserver;

impl Observer for NoObserver {
    fn observe(&mut self, _record: &IterationRecord<'_>) {}
}
