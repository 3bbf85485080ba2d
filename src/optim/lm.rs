//! The bounded Levenberg–Marquardt iteration (see the module docs of
//! [`optim`](super) for the method and its references).

use super::bounds::Bounds;
use super::error::OptimError;
use super::fd;
use super::problem::Residuals;
use super::qr::{enorm, lmpar, QrFactor};
use super::report::{
    BoundState, EvaluationCounts, IterationRecord, NoObserver, Observer, Report, Termination,
};
use super::settings::{JacobianMethod, Settings};
use super::stats::{statistics_colmajor, Statistics, StatisticsUnavailable};

/// Acceptance threshold on `ρ = actual / predicted reduction` (MINPACK 1e-4).
const ACCEPT_RATIO: f64 = 1e-4;
/// Trust-region shrink factor after a failed trial evaluation.
const FAILURE_SHRINK: f64 = 0.25;
/// `Δ₀ = factor·‖D x₀‖` (MINPACK's `factor`, documented range 0.1–100). 1
/// lets the first step at most double `x` in the scaled norm, the cautious
/// start NL2SOL also makes (`LMAX0 = 1`); MINPACK's usual 100 let BoxBOD's
/// first step throw `b₂` to ~110, where `exp(−b₂x)` underflows and the
/// problem is lost (see [`Settings::initial_trust_radius`]).
const INITIAL_RADIUS_FACTOR: f64 = 1.0;

/// The bounded Levenberg–Marquardt solver: holds validated settings; the
/// problem and the iteration state are separate.
#[derive(Debug, Clone, PartialEq)]
pub struct Solver {
    settings: Settings,
}

impl Solver {
    /// A solver with the given settings (checked by [`Settings::validate`]).
    pub fn new(settings: Settings) -> Result<Self, OptimError> {
        settings.validate()?;
        Ok(Self { settings })
    }

    /// The settings in use.
    pub fn settings(&self) -> &Settings {
        &self.settings
    }

    /// Minimise `½‖r(x)‖²` over `bounds`, starting at `x0` (which must lie
    /// inside the bounds), reporting progress to `observer`.
    ///
    /// Errors only for invalid input; the outcome of the iteration, including
    /// failed evaluations, is in the returned [`Report`].
    pub fn minimize<P, O>(
        &self,
        problem: &P,
        x0: &[f64],
        bounds: &Bounds,
        observer: &mut O,
    ) -> Result<Report, OptimError>
    where
        P: Residuals + ?Sized,
        O: Observer + ?Sized,
    {
        validate_input(problem, x0, bounds, &self.settings)?;
        Ok(Run::new(problem, bounds, &self.settings, x0.len()).solve(x0, observer))
    }
}

/// Convenience: [`Solver::minimize`] without an observer.
pub fn minimize<P: Residuals + ?Sized>(
    problem: &P,
    x0: &[f64],
    bounds: &Bounds,
    settings: &Settings,
) -> Result<Report, OptimError> {
    Solver::new(settings.clone())?.minimize(problem, x0, bounds, &mut NoObserver)
}

fn validate_input<P: Residuals + ?Sized>(
    problem: &P,
    x0: &[f64],
    bounds: &Bounds,
    settings: &Settings,
) -> Result<(), OptimError> {
    let n = problem.n_params();
    let m = problem.n_residuals();
    if n == 0 || m == 0 {
        return Err(OptimError::EmptyProblem {
            n_params: n,
            n_residuals: m,
        });
    }
    if x0.len() != n {
        return Err(OptimError::DimensionMismatch {
            what: "initial point",
            expected: n,
            found: x0.len(),
        });
    }
    if bounds.len() != n {
        return Err(OptimError::DimensionMismatch {
            what: "lower bounds",
            expected: n,
            found: bounds.len(),
        });
    }
    for (index, &value) in x0.iter().enumerate() {
        if !value.is_finite() {
            return Err(OptimError::StartNotFinite { index, value });
        }
        let (lower, upper) = (bounds.lower()[index], bounds.upper()[index]);
        if value < lower || value > upper {
            return Err(OptimError::StartOutsideBounds {
                index,
                value,
                lower,
                upper,
            });
        }
    }
    if settings.jacobian == JacobianMethod::Analytic && !problem.has_jacobian() {
        return Err(OptimError::NoAnalyticJacobian);
    }
    Ok(())
}

/// The linearised model on the current free set: pivoted QR of the free
/// columns of `J` and `Qᵀ r`.
struct Model {
    free: Vec<usize>,
    qr: QrFactor,
    qtf: Vec<f64>,
    diag: Vec<f64>,
}

impl Model {
    fn new(jac: &[f64], m: usize, free: Vec<usize>, r: &[f64], diag: &[f64]) -> Self {
        let k = free.len();
        // Pad with zero rows when m < k (an under-determined problem); zero
        // rows change neither the least-squares problem nor its solution.
        let rows = m.max(k);
        let mut a = vec![0.0; rows * k];
        for (c, &j) in free.iter().enumerate() {
            a[c * rows..c * rows + m].copy_from_slice(&jac[j * m..(j + 1) * m]);
        }
        let qr = QrFactor::new(rows, k, a);
        let mut rp = r.to_vec();
        rp.resize(rows, 0.0);
        let qtf = qr.qt_mul(&rp);
        let diag = free.iter().map(|&j| diag[j]).collect();
        Self {
            free,
            qr,
            qtf,
            diag,
        }
    }

    /// Fraction of `‖r‖²` the full Gauss–Newton step would remove:
    /// `‖Q₁ᵀ r‖² / ‖r‖²` (NL2SOL's `NREDUC / F`).
    fn gauss_newton_fraction(&self, fnorm: f64) -> f64 {
        let q = enorm(&self.qtf) / fnorm;
        q * q
    }

    /// The LM step (in free-set order) for radius `delta`; `par` is the
    /// initial estimate on input and the parameter used on output.
    fn step(&self, delta: f64, par: &mut f64) -> Vec<f64> {
        let k = self.free.len();
        let mut r = self.qr.r.clone();
        let mut x = vec![0.0; k];
        lmpar(
            k,
            &mut r,
            &self.qr.ipvt,
            &self.diag,
            &self.qtf,
            delta,
            par,
            &mut x,
        );
        x.iter().map(|v| -v).collect()
    }

    /// Fraction of `‖r‖²` the model predicts step `p` (free-set order) removes:
    /// `(‖r‖² − ‖r + J p‖²)/‖r‖²`, from `R` and `Qᵀr` without cancellation.
    fn predicted_fraction(&self, p: &[f64], fnorm: f64) -> f64 {
        let k = self.free.len();
        let r = &self.qr.r;
        let mut rp = vec![0.0; k];
        for c in 0..k {
            let pc = p[self.qr.ipvt[c]];
            for (i, v) in rp.iter_mut().enumerate().take(c + 1) {
                *v += r[i + c * k] * pc;
            }
        }
        let s: f64 = rp
            .iter()
            .zip(&self.qtf)
            .map(|(&a, &q)| a * (2.0 * q + a))
            .sum();
        -s / (fnorm * fnorm)
    }
}

/// Relative step `max_j |x⁺_j − x_j| / (|x⁺_j| + |x_j|)`, over the
/// components not both zero.
///
/// NL2SOL's `RELDX` divides the largest *scaled* change `d_j|Δx_j|` by the
/// largest scaled magnitude `max_j d_j(|x_j| + |x⁺_j|)`: a parameter that is
/// small beside another (ENSO's phase coefficients beside its mean, MGH09's
/// `b₂`) can then still be changing in its third digit when the test passes.
/// The component-wise ratio asks every parameter to have settled to
/// `x_conv_tol` relative to itself, which is what "relative change in x" means
/// for each identified input; it is invariant to the units of each
/// parameter, as `RELDX` is.
fn reldx(x: &[f64], x1: &[f64]) -> f64 {
    let mut worst = 0.0_f64;
    for (&a, &b) in x.iter().zip(x1) {
        let den = a.abs() + b.abs();
        if den > 0.0 {
            worst = worst.max((b - a).abs() / den);
        }
    }
    worst
}

struct Run<'a, P: ?Sized> {
    problem: &'a P,
    bounds: &'a Bounds,
    s: &'a Settings,
    n: usize,
    m: usize,
    counts: EvaluationCounts,
    jacobian_evaluations: usize,
    iterations: usize,
    /// Typical magnitude of each parameter for the FD step floor: `|x₀_j|`,
    /// or 1 where the start is 0 (see [`fd`]).
    typical: Vec<f64>,
}

impl<'a, P: Residuals + ?Sized> Run<'a, P> {
    fn new(problem: &'a P, bounds: &'a Bounds, s: &'a Settings, n: usize) -> Self {
        Self {
            problem,
            bounds,
            s,
            n,
            m: problem.n_residuals(),
            counts: EvaluationCounts::default(),
            jacobian_evaluations: 0,
            iterations: 0,
            typical: Vec::new(),
        }
    }

    /// One residual evaluation at a point inside the bounds.
    fn eval(&mut self, x: &[f64]) -> Result<Vec<f64>, String> {
        self.counts.function += 1;
        let mut out = vec![0.0; self.m];
        let res = self.problem.eval(x, &mut out).map(|()| out);
        let checked = fd::checked(Some(res), self.m);
        if checked.is_err() {
            self.counts.failed += 1;
        }
        checked
    }

    fn jacobian(&mut self, x: &[f64], r: &[f64], jac: &mut [f64]) -> Result<(), String> {
        self.jacobian_evaluations += 1;
        fd::jacobian(
            self.problem,
            x,
            r,
            self.bounds,
            self.s,
            &self.typical,
            &mut self.counts,
            jac,
        )
    }

    fn is_free(&self, j: usize, xj: f64, gj: f64) -> bool {
        let (l, u) = (self.bounds.lower()[j], self.bounds.upper()[j]);
        !(l == u || (xj <= l && gj > 0.0) || (xj >= u && gj < 0.0))
    }

    fn bound_states(&self, x: &[f64]) -> Vec<BoundState> {
        x.iter()
            .enumerate()
            .map(|(j, &v)| {
                let (l, u) = (self.bounds.lower()[j], self.bounds.upper()[j]);
                if l == u {
                    BoundState::Fixed
                } else if v <= l {
                    BoundState::AtLower
                } else if v >= u {
                    BoundState::AtUpper
                } else {
                    BoundState::Free
                }
            })
            .collect()
    }

    fn solve<O: Observer + ?Sized>(mut self, x0: &[f64], observer: &mut O) -> Report {
        let (n, m, s) = (self.n, self.m, self.s);
        let mut x = x0.to_vec();
        self.typical = fd::typical_magnitudes(x0);
        let mut r = match self.eval(&x) {
            Ok(r) => r,
            Err(message) => {
                return Report {
                    bound_states: self.bound_states(&x),
                    x,
                    residuals: None,
                    cost: None,
                    residual_norm: None,
                    termination: Termination::InitialEvaluationFailed { message },
                    iterations: 0,
                    jacobian_evaluations: 0,
                    evaluations: self.counts,
                    statistics: Statistics::Unavailable(StatisticsUnavailable::NoResiduals),
                };
            }
        };
        let mut fnorm = enorm(&r);
        observer.observe(&IterationRecord {
            iteration: 0,
            x: &x,
            cost: 0.5 * fnorm * fnorm,
            residual_norm: fnorm,
            lm_parameter: 0.0,
            trust_radius: 0.0,
            ratio: 0.0,
            evaluations: self.counts,
        });

        let mut jac = vec![0.0; m * n];
        let mut jac_current = false;
        let mut diag = vec![0.0; n];
        let mut first = true;
        let mut delta = 0.0;
        let mut par = 0.0;

        let termination = 'outer: loop {
            if 0.5 * fnorm * fnorm <= s.absolute_conv_tol {
                break Termination::AbsoluteFunctionConvergence;
            }
            if !jac_current {
                if let Err(message) = self.jacobian(&x, &r, &mut jac) {
                    break Termination::JacobianEvaluationFailed { message };
                }
                jac_current = true;
            }
            // Scaling: column norms of J, never decreasing (MINPACK mode 1).
            for j in 0..n {
                let cn = enorm(&jac[j * m..(j + 1) * m]);
                diag[j] = if first {
                    if cn == 0.0 {
                        1.0
                    } else {
                        cn
                    }
                } else {
                    diag[j].max(cn)
                };
            }
            let dx: Vec<f64> = x.iter().zip(&diag).map(|(a, d)| a * d).collect();
            let xnorm = enorm(&dx);
            if first {
                delta = match s.initial_trust_radius {
                    Some(d) => d,
                    None if xnorm > 0.0 => INITIAL_RADIUS_FACTOR * xnorm,
                    None => INITIAL_RADIUS_FACTOR,
                };
            }
            // Active set: a parameter on a bound whose gradient component
            // g = Jᵀr points out of the box is held fixed this iteration.
            let g: Vec<f64> = (0..n)
                .map(|j| {
                    jac[j * m..(j + 1) * m]
                        .iter()
                        .zip(&r)
                        .map(|(a, b)| a * b)
                        .sum()
                })
                .collect();
            let free: Vec<usize> = (0..n).filter(|&j| self.is_free(j, x[j], g[j])).collect();
            if free.is_empty() {
                break Termination::RelativeFunctionConvergence;
            }
            let mut model = Model::new(&jac, m, free, &r, &diag);

            // Convergence tests at the current point (NL2SOL DA7SST).
            if model.gauss_newton_fraction(fnorm) <= s.convergence_tolerance {
                break Termination::RelativeFunctionConvergence;
            }
            // Singular convergence: only meaningful when the Gauss–Newton
            // step is longer than the test radius (λ > 0 for it); otherwise
            // the step of that radius *is* the Gauss–Newton step and the
            // relative-function test above has already judged it. The radius
            // is relative to ‖r‖ (scale invariance, see `Settings`).
            if s.singular_conv_tol > 0.0 {
                let mut lambda = 0.0;
                let p = model.step(s.singular_radius * fnorm, &mut lambda);
                if lambda > 0.0 && model.predicted_fraction(&p, fnorm) <= s.singular_conv_tol {
                    break Termination::SingularConvergence;
                }
            }
            if self.iterations >= s.max_iterations {
                break Termination::MaxIterations;
            }

            // Trial steps until one is accepted.
            loop {
                // Compute the step; drop from the free set any parameter on
                // a bound that the step would push outward, and recompute.
                let (p, par_used) = loop {
                    let mut par_try = par;
                    let p = model.step(delta, &mut par_try);
                    let blocked: Vec<usize> = model
                        .free
                        .iter()
                        .zip(&p)
                        .filter(|&(&j, &pj)| {
                            (x[j] <= self.bounds.lower()[j] && pj < 0.0)
                                || (x[j] >= self.bounds.upper()[j] && pj > 0.0)
                        })
                        .map(|(&j, _)| j)
                        .collect();
                    if blocked.is_empty() {
                        par = par_try;
                        break (p, par_try);
                    }
                    let free: Vec<usize> = model
                        .free
                        .iter()
                        .copied()
                        .filter(|j| !blocked.contains(j))
                        .collect();
                    if free.is_empty() {
                        break 'outer Termination::RelativeFunctionConvergence;
                    }
                    model = Model::new(&jac, m, free, &r, &diag);
                };
                if p.iter().any(|v| !v.is_finite()) {
                    // Overflow in the step (e.g. Δ underflowed): nothing
                    // sensible can be evaluated.
                    break 'outer Termination::FalseConvergence;
                }
                // Project the trial point onto the box.
                let mut trial = x.clone();
                let mut clamped = false;
                for (&j, &pj) in model.free.iter().zip(&p) {
                    let v = x[j] + pj;
                    let pv = self.bounds.project(j, v);
                    clamped |= pv != v;
                    trial[j] = pv;
                }
                let step: Vec<f64> = trial.iter().zip(&x).map(|(a, b)| a - b).collect();
                let ds: Vec<f64> = step.iter().zip(&diag).map(|(a, d)| a * d).collect();
                let pnorm = enorm(&ds);
                if !(pnorm > 0.0 && pnorm.is_finite()) {
                    break 'outer Termination::FalseConvergence;
                }
                if first {
                    delta = delta.min(pnorm);
                }
                if self.counts.function >= s.max_function_evaluations {
                    break 'outer Termination::MaxFunctionEvaluations;
                }
                let r1 = match self.eval(&trial) {
                    Ok(r1) => r1,
                    Err(message) => {
                        // Failed trial: shrink the trust region and retry.
                        delta = FAILURE_SHRINK * delta.min(pnorm);
                        par /= FAILURE_SHRINK;
                        if reldx(&x, &trial) <= s.false_conv_tol
                            || delta <= f64::EPSILON * xnorm
                            || delta < f64::MIN_POSITIVE
                        {
                            break 'outer Termination::TrialEvaluationsFailed { message };
                        }
                        continue;
                    }
                };
                let fnorm1 = enorm(&r1);
                let actred = if 0.1 * fnorm1 < fnorm {
                    1.0 - (fnorm1 / fnorm) * (fnorm1 / fnorm)
                } else {
                    -1.0
                };
                // Predicted reduction of the step actually taken (projected).
                let mut js = vec![0.0; m];
                for (j, &sj) in step.iter().enumerate() {
                    if sj != 0.0 {
                        for (v, &a) in js.iter_mut().zip(&jac[j * m..(j + 1) * m]) {
                            *v += a * sj;
                        }
                    }
                }
                let f2 = fnorm * fnorm;
                let prered = -js
                    .iter()
                    .zip(&r)
                    .map(|(&a, &ri)| a * (2.0 * ri + a))
                    .sum::<f64>()
                    / f2;
                let dirder = js.iter().zip(&r).map(|(&a, &ri)| a * ri).sum::<f64>() / f2;
                let ratio = if prered > 0.0 { actred / prered } else { 0.0 };

                // Trust-region update (MINPACK lmder).
                if ratio <= 0.25 {
                    let mut temp = if actred >= 0.0 {
                        0.5
                    } else {
                        0.5 * dirder / (dirder + 0.5 * actred)
                    };
                    if 0.1 * fnorm1 >= fnorm || temp.is_nan() || temp < 0.1 {
                        temp = 0.1;
                    }
                    delta = temp * delta.min(pnorm / 0.1);
                    par /= temp;
                } else if par == 0.0 || ratio >= 0.75 {
                    delta = pnorm / 0.5;
                    par *= 0.5;
                }

                let rel = reldx(&x, &trial);
                if ratio >= ACCEPT_RATIO {
                    x = trial;
                    r = r1;
                    fnorm = fnorm1;
                    jac_current = false;
                    self.iterations += 1;
                    observer.observe(&IterationRecord {
                        iteration: self.iterations,
                        x: &x,
                        cost: 0.5 * fnorm * fnorm,
                        residual_norm: fnorm,
                        lm_parameter: par_used,
                        trust_radius: delta,
                        ratio,
                        evaluations: self.counts,
                    });
                    if 0.5 * fnorm * fnorm <= s.absolute_conv_tol {
                        break 'outer Termination::AbsoluteFunctionConvergence;
                    }
                    // X convergence: a full Gauss–Newton step (λ = 0, not
                    // clamped) that the model predicted well (NL2SOL skips
                    // the tests when the decrease exceeds twice the
                    // prediction).
                    if par_used == 0.0 && !clamped && rel <= s.x_conv_tol && ratio <= 2.0 {
                        break 'outer Termination::XConvergence;
                    }
                    break;
                }
                if rel <= s.false_conv_tol
                    || delta <= f64::EPSILON * xnorm
                    || delta < f64::MIN_POSITIVE
                {
                    break 'outer Termination::FalseConvergence;
                }
            }
            first = false;
        };

        let statistics = if !s.compute_statistics {
            Statistics::Unavailable(StatisticsUnavailable::NotRequested)
        } else if let Termination::JacobianEvaluationFailed { message } = &termination {
            Statistics::Unavailable(StatisticsUnavailable::JacobianFailed {
                message: message.clone(),
            })
        } else {
            let ok = if jac_current {
                Ok(())
            } else {
                self.jacobian(&x, &r, &mut jac)
            };
            match ok {
                Ok(()) => statistics_colmajor(&jac, m, n, &r, &x, s.confidence_level),
                Err(message) => {
                    Statistics::Unavailable(StatisticsUnavailable::JacobianFailed { message })
                }
            }
        };

        Report {
            bound_states: self.bound_states(&x),
            cost: Some(0.5 * fnorm * fnorm),
            residual_norm: Some(fnorm),
            residuals: Some(r),
            x,
            termination,
            iterations: self.iterations,
            jacobian_evaluations: self.jacobian_evaluations,
            evaluations: self.counts,
            statistics,
        }
    }
}
