//! Behaviour: termination reasons, evaluation failures, the observer,
//! thread-count independence, input validation, and the statistics of a
//! linear model against OLS.

use std::sync::atomic::{AtomicUsize, Ordering};

use super::mgh::problems;
use super::nist::{load, tight};
use super::support::{lre, FnProblem};
use crate::optim::{
    minimize, Bounds, EvalFailure, IterationRecord, JacobianMethod, Observer, OptimError,
    Residuals, Settings, Solver, Statistics, StatisticsUnavailable, Termination,
};

fn rosenbrock(x: &[f64], f: &mut [f64]) -> Result<(), EvalFailure> {
    f[0] = 10.0 * (x[1] - x[0] * x[0]);
    f[1] = 1.0 - x[0];
    Ok(())
}

type ResidualFn = fn(&[f64], &mut [f64]) -> Result<(), EvalFailure>;

fn rosen() -> FnProblem<ResidualFn> {
    FnProblem {
        n: 2,
        m: 2,
        f: rosenbrock,
    }
}

#[test]
fn max_iterations_stops_after_that_many_accepted_steps() {
    let s = Settings {
        max_iterations: 1,
        ..Settings::default()
    };
    let rep = minimize(&rosen(), &[-1.2, 1.0], &Bounds::unbounded(2), &s).unwrap();
    assert_eq!(rep.termination, Termination::MaxIterations);
    assert_eq!(rep.iterations, 1);
    assert_eq!(
        rep.termination.nl2sol_message(),
        "***** ITERATION LIMIT *****"
    );
    // Rosenbrock at x0 has f = 24.2 (MGH); one accepted step decreased it.
    assert!(2.0 * rep.cost.unwrap() < 24.2);
}

/// `max_function_evaluations` counts the solver's own evaluations only;
/// forward differences add n = 2 per Jacobian on top (as Dakota's driver
/// count does, docs/dakota-protocol.md §4 k10).
#[test]
fn max_function_evaluations_counts_own_evaluations_only() {
    let s = Settings {
        max_function_evaluations: 4,
        ..Settings::default()
    };
    let rep = minimize(&rosen(), &[-1.2, 1.0], &Bounds::unbounded(2), &s).unwrap();
    assert_eq!(rep.termination, Termination::MaxFunctionEvaluations);
    assert_eq!(rep.evaluations.function, 4);
    assert_eq!(
        rep.evaluations.finite_difference,
        2 * rep.jacobian_evaluations
    );
    assert_eq!(
        rep.evaluations.total(),
        rep.evaluations.function + rep.evaluations.finite_difference
    );
}

#[test]
fn failure_at_the_initial_point_is_reported() {
    let p = FnProblem {
        n: 2,
        m: 2,
        f: |_: &[f64], _: &mut [f64]| Err(EvalFailure::new("driver wrote FAIL")),
    };
    let rep = minimize(&p, &[1.0, 2.0], &Bounds::unbounded(2), &Settings::default()).unwrap();
    assert_eq!(
        rep.termination,
        Termination::InitialEvaluationFailed {
            message: "driver wrote FAIL".into()
        }
    );
    assert_eq!(rep.x, vec![1.0, 2.0]);
    assert_eq!(rep.residuals, None);
    assert_eq!(rep.cost, None);
    assert_eq!(rep.evaluations.function, 1);
    assert_eq!(rep.evaluations.failed, 1);
    assert_eq!(rep.evaluations.finite_difference, 0);
    assert_eq!(
        rep.statistics,
        Statistics::Unavailable(StatisticsUnavailable::NoResiduals)
    );

    // A NaN residual counts as a failure too.
    let p = FnProblem {
        n: 1,
        m: 1,
        f: |_: &[f64], f: &mut [f64]| {
            f[0] = f64::NAN;
            Ok(())
        },
    };
    let rep = minimize(&p, &[0.0], &Bounds::unbounded(1), &Settings::default()).unwrap();
    assert!(matches!(
        rep.termination,
        Termination::InitialEvaluationFailed { .. }
    ));
}

/// Dakota experiment n01/n04 (docs/dakota-protocol.md §3): Rosenbrock residuals that fail
/// for x1 > 0. The minimum over the evaluable region x1 ≤ 0 is at (0, 0)
/// with f = 1 (r = (0, 1)). The solver must shrink its steps around the
/// failures, never report a failed point, and stop near (0, 0).
#[test]
fn failed_trial_points_shrink_the_trust_region() {
    let p = FnProblem {
        n: 2,
        m: 2,
        f: |x: &[f64], f: &mut [f64]| {
            if x[0] > 0.0 {
                return Err(EvalFailure::new("x1 > 0"));
            }
            rosenbrock(x, f)
        },
    };
    let rep = minimize(&p, &[-1.2, 1.0], &Bounds::unbounded(2), &tight()).unwrap();
    println!(
        "failing region x1 > 0: x = {:?}, f = {:e}, {:?}, {:?}",
        rep.x,
        2.0 * rep.cost.unwrap(),
        rep.termination,
        rep.evaluations
    );
    assert!(rep.evaluations.failed > 0);
    assert!(rep.x[0] <= 0.0);
    assert!(rep.x[0] > -1e-3 && rep.x[1].abs() < 2e-3, "x = {:?}", rep.x);
    assert!((2.0 * rep.cost.unwrap() - 1.0).abs() < 1e-2);
    assert!(
        matches!(
            rep.termination,
            Termination::TrialEvaluationsFailed { .. }
                | Termination::FalseConvergence
                | Termination::JacobianEvaluationFailed { .. }
        ),
        "{:?}",
        rep.termination
    );
}

/// A small hole of failing points on the path does not stop the solve: the
/// step is shrunk, the hole avoided, and the true optimum reached. The hole
/// is placed on the solver's own unobstructed path (around its first
/// accepted iterate, radius a tenth of that first step), so the first trial
/// fails, and the step cut to `¼·‖D s‖` ends well short of the hole.
/// (Regression: a fixed hole at (0.5, 0.25) sits on Rosenbrock's valley
/// floor, which a descent method cannot leave; the old test passed only
/// while the first step was long enough to jump over it.)
#[test]
fn solver_steps_around_a_failing_region() {
    let solver = Solver::new(tight()).unwrap();
    let x0 = [-1.2, 1.0];
    let clear = FnProblem {
        n: 2,
        m: 2,
        f: |x: &[f64], f: &mut [f64]| rosenbrock(x, f),
    };
    let mut path: Vec<Vec<f64>> = Vec::new();
    let mut obs = |r: &IterationRecord<'_>| path.push(r.x.to_vec());
    solver
        .minimize(
            &clear,
            &x0,
            &Bounds::unbounded(2),
            &mut obs as &mut dyn Observer,
        )
        .unwrap();
    let (a, b) = (&path[0], &path[1]);
    let centre = [b[0], b[1]];
    let radius = 0.1 * ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
    let p = FnProblem {
        n: 2,
        m: 2,
        f: move |x: &[f64], f: &mut [f64]| {
            if (x[0] - centre[0]).powi(2) + (x[1] - centre[1]).powi(2) < radius * radius {
                return Err(EvalFailure::new("hole"));
            }
            rosenbrock(x, f)
        },
    };
    let rep = minimize(&p, &x0, &Bounds::unbounded(2), &tight()).unwrap();
    assert!(rep.evaluations.failed > 0, "the hole was not hit");
    assert!(rep.termination.is_converged(), "{:?}", rep.termination);
    assert!(
        lre(rep.x[0], 1.0) >= 6.0 && lre(rep.x[1], 1.0) >= 6.0,
        "{:?}",
        rep.x
    );
}

/// A forward FD point that fails is retried backward: r = (x1 − 1, x2 − 2)
/// fails for x1 > 1, and the solution x1 = 1 sits at the edge. The model is
/// linear, so one Gauss–Newton step lands on x2 = 2 up to the FD rounding
/// error `ε|r|/h ≈ 2e-16·2/1e-5 ≈ 4e-11` (relative) of the Jacobian: 1e-9.
#[test]
fn failed_fd_point_is_retried_in_the_other_direction() {
    let p = FnProblem {
        n: 2,
        m: 3,
        f: |x: &[f64], f: &mut [f64]| {
            if x[0] > 1.0 {
                return Err(EvalFailure::new("x1 > 1"));
            }
            f[0] = x[0] - 1.0;
            f[1] = x[1] - 2.0;
            f[2] = 0.5;
            Ok(())
        },
    };
    let rep = minimize(&p, &[1.0, 0.0], &Bounds::unbounded(2), &Settings::default()).unwrap();
    assert!(rep.termination.is_converged(), "{:?}", rep.termination);
    assert_eq!(rep.x[0], 1.0);
    assert!((rep.x[1] - 2.0).abs() < 1e-9, "x2 = {}", rep.x[1]);
    assert!(rep.evaluations.failed >= 1);
}

#[test]
fn observer_sees_every_accepted_step_with_decreasing_cost() {
    let solver = Solver::new(tight()).unwrap();
    let mut seen: Vec<(usize, f64, f64)> = Vec::new();
    let mut obs = |r: &IterationRecord<'_>| seen.push((r.iteration, r.cost, r.lm_parameter));
    let rep = solver
        .minimize(&rosen(), &[-1.2, 1.0], &Bounds::unbounded(2), &mut obs)
        .unwrap();
    assert_eq!(seen.len(), rep.iterations + 1);
    assert!(seen.iter().enumerate().all(|(k, s)| s.0 == k));
    assert!(
        seen.windows(2).all(|w| w[1].1 < w[0].1),
        "costs must decrease"
    );
    assert_eq!(seen.last().unwrap().1, rep.cost.unwrap());
    assert!((seen[0].1 - 12.1).abs() < 1e-12, "½·24.2 at x0");
}

/// Results do not depend on the rayon thread count: the FD batch is
/// evaluated in parallel, each point into its own slot. Compared through the
/// `Debug` text, which prints every float in shortest round-trip form (so
/// equal text ⇔ identical bits).
#[test]
fn report_is_identical_for_one_and_two_threads() {
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let nist = load("Thurber");
            let x0: Vec<f64> = nist.params.iter().map(|v| v[0]).collect();
            let s = Settings {
                jacobian: JacobianMethod::CentralDifference,
                ..tight()
            };
            let a = minimize(&nist, &x0, &Bounds::unbounded(x0.len()), &s).unwrap();
            let all = problems();
            let p = &all[18]; // Osborne 2, 11 parameters
            let b = minimize(p, &p.x0, &Bounds::unbounded(p.n), &tight()).unwrap();
            format!("{a:?}\n{b:?}")
        })
    };
    let one = run(1);
    let two = run(2);
    assert_eq!(one, two);
}

/// Counts evaluations across threads, to check `eval_batch` is used for the
/// FD points and `eval` for trial points.
struct Counting {
    batch_points: AtomicUsize,
    evals: AtomicUsize,
}

impl Residuals for Counting {
    fn n_params(&self) -> usize {
        2
    }
    fn n_residuals(&self) -> usize {
        2
    }
    fn eval(&self, x: &[f64], out: &mut [f64]) -> Result<(), EvalFailure> {
        self.evals.fetch_add(1, Ordering::SeqCst);
        rosenbrock(x, out)
    }
    fn eval_batch(&self, xs: &[Vec<f64>]) -> Vec<Result<Vec<f64>, EvalFailure>> {
        self.batch_points.fetch_add(xs.len(), Ordering::SeqCst);
        xs.iter()
            .map(|x| {
                let mut out = vec![0.0; 2];
                rosenbrock(x, &mut out).map(|()| out)
            })
            .collect()
    }
}

#[test]
fn finite_differences_go_through_eval_batch() {
    let p = Counting {
        batch_points: AtomicUsize::new(0),
        evals: AtomicUsize::new(0),
    };
    let rep = minimize(
        &p,
        &[-1.2, 1.0],
        &Bounds::unbounded(2),
        &Settings::default(),
    )
    .unwrap();
    assert_eq!(
        p.batch_points.load(Ordering::SeqCst),
        rep.evaluations.finite_difference
    );
    assert_eq!(p.evals.load(Ordering::SeqCst), rep.evaluations.function);
}

#[test]
fn invalid_input_is_a_typed_error() {
    let p = rosen();
    let s = Settings::default();
    let ub = Bounds::unbounded(2);
    assert_eq!(
        minimize(&p, &[1.0], &ub, &s),
        Err(OptimError::DimensionMismatch {
            what: "initial point",
            expected: 2,
            found: 1
        })
    );
    let b = Bounds::new(vec![0.0, 0.0], vec![1.0, 1.0]).unwrap();
    assert_eq!(
        minimize(&p, &[2.0, 0.5], &b, &s),
        Err(OptimError::StartOutsideBounds {
            index: 0,
            value: 2.0,
            lower: 0.0,
            upper: 1.0
        })
    );
    assert!(matches!(
        minimize(&p, &[f64::NAN, 0.5], &ub, &s),
        Err(OptimError::StartNotFinite { index: 0, .. })
    ));
    assert!(matches!(
        Bounds::new(vec![1.0, f64::NAN], vec![0.0, 1.0]),
        Err(OptimError::InvalidBound { index: 0, .. })
    ));
    assert!(matches!(
        Bounds::new(vec![0.0, f64::NAN], vec![1.0, 1.0]),
        Err(OptimError::InvalidBound { index: 1, .. })
    ));
    let bad = Settings {
        fd_step: 0.0,
        ..Settings::default()
    };
    assert!(matches!(
        Solver::new(bad),
        Err(OptimError::InvalidSetting {
            name: "fd_step",
            ..
        })
    ));
    let analytic = Settings {
        jacobian: JacobianMethod::Analytic,
        ..Settings::default()
    };
    assert_eq!(
        minimize(&p, &[0.0, 0.0], &ub, &analytic),
        Err(OptimError::NoAnalyticJacobian)
    );
    let empty = FnProblem {
        n: 0,
        m: 1,
        f: |_: &[f64], _: &mut [f64]| Ok(()),
    };
    assert!(matches!(
        minimize(&empty, &[], &Bounds::unbounded(0), &s),
        Err(OptimError::EmptyProblem { .. })
    ));
    // Messages name the item and what is allowed.
    let msg = OptimError::InvalidSetting {
        name: "fd_step",
        value: 0.0,
        allowed: "a number in (0, 1)",
    }
    .to_string();
    assert!(msg.contains("fd_step") && msg.contains("(0, 1)"));
}

/// Straight line with analytic Jacobian: the data of docs/dakota-protocol.md §4 give OLS
/// (1.09, 1.94) and `C = s²(XᵀX)⁻¹ = [[0.0287, −0.0123], [−0.0123, 0.0082]]`
/// exactly. With the analytic Jacobian the LM statistics must equal OLS to
/// rounding (1e-12 relative); with forward differences of step
/// `1e-3·max(|x|, 0.01)` the Jacobian of a linear model is exact up to
/// rounding `ε‖r‖/h ≈ 1e-12`, so 1e-9 relative there.
struct Line {
    analytic: bool,
}

impl Residuals for Line {
    fn n_params(&self) -> usize {
        2
    }
    fn n_residuals(&self) -> usize {
        4
    }
    fn eval(&self, x: &[f64], out: &mut [f64]) -> Result<(), EvalFailure> {
        for (i, (o, y)) in out.iter_mut().zip([1.1, 2.9, 5.2, 6.8]).enumerate() {
            *o = x[0] + x[1] * i as f64 - y;
        }
        Ok(())
    }
    fn has_jacobian(&self) -> bool {
        self.analytic
    }
    fn jacobian(&self, _x: &[f64], jac: &mut [f64]) -> Result<(), EvalFailure> {
        for i in 0..4 {
            jac[2 * i] = 1.0;
            jac[2 * i + 1] = i as f64;
        }
        Ok(())
    }
}

#[test]
fn linear_model_statistics_equal_ols() {
    let expected = [[0.0287, -0.0123], [-0.0123, 0.0082]];
    let t975 = 4.302_652_729_749_464; // t_{0.975, 2} = (2p−1)/√(2p(1−p))
    for (analytic, tol) in [(true, 1e-12), (false, 1e-9)] {
        let s = Settings {
            jacobian: if analytic {
                JacobianMethod::Analytic
            } else {
                JacobianMethod::ForwardDifference
            },
            ..Settings::default()
        };
        let rep = minimize(&Line { analytic }, &[0.0, 0.0], &Bounds::unbounded(2), &s).unwrap();
        assert!(rep.termination.is_converged(), "{:?}", rep.termination);
        assert!(
            lre(rep.x[0], 1.09) >= 10.0 && lre(rep.x[1], 1.94) >= 10.0,
            "{:?}",
            rep.x
        );
        let st = rep.statistics.available().expect("statistics");
        assert_eq!(st.dof, 2);
        for i in 0..2 {
            for j in 0..2 {
                let rel = ((st.covariance[i][j] - expected[i][j]) / expected[i][j]).abs();
                assert!(
                    rel < tol,
                    "analytic={analytic} C[{i}][{j}] = {}",
                    st.covariance[i][j]
                );
            }
        }
        let half_a = t975 * 0.0287f64.sqrt();
        let ci = st.confidence_intervals[0];
        assert!(((ci[0] - (1.09 - half_a)) / 1.09).abs() < tol.max(1e-12));
        assert!(((ci[1] - (1.09 + half_a)) / 1.09).abs() < tol.max(1e-12));
    }
}

/// Statistics that cannot be computed are reported with the reason, never
/// as NaN: m = n (Rosenbrock) has no degrees of freedom, and a residual that
/// depends on x1 + x2 only has a singular `JᵀJ`.
#[test]
fn statistics_unavailable_cases_are_reported() {
    let rep = minimize(
        &rosen(),
        &[-1.2, 1.0],
        &Bounds::unbounded(2),
        &Settings::default(),
    )
    .unwrap();
    assert_eq!(
        rep.statistics,
        Statistics::Unavailable(StatisticsUnavailable::TooFewResiduals { m: 2, n: 2 })
    );
    // r depends on x1 + x2 only: JᵀJ is singular.
    let p = FnProblem {
        n: 2,
        m: 3,
        f: |x: &[f64], f: &mut [f64]| {
            let s = x[0] + x[1];
            f[0] = s - 1.0;
            f[1] = 2.0 * s - 1.0;
            f[2] = 3.0 * s;
            Ok(())
        },
    };
    let s = Settings {
        jacobian: JacobianMethod::CentralDifference,
        ..Settings::default()
    };
    let rep = minimize(&p, &[0.3, 0.2], &Bounds::unbounded(2), &s).unwrap();
    assert!(rep.termination.is_converged(), "{:?}", rep.termination);
    // The FD columns of this exactly rank-deficient J agree only up to the
    // FD rounding error ε·|r|/h ≈ 1e-12 relative (steps 1e-3·|x_j| differ
    // between the columns), which may leave R₂₂ just above the rank test's
    // m·ε·|R₁₁|. Either outcome says "not identifiable": the reason, or
    // standard errors beyond 1e9 (against x ≈ 0.1).
    match &rep.statistics {
        Statistics::Unavailable(StatisticsUnavailable::RankDeficient { rank: 1, n: 2 }) => {}
        Statistics::Available(st) => assert!(
            st.standard_errors.iter().all(|&se| se > 1e9),
            "{:?}",
            rep.statistics
        ),
        other => panic!("{other:?}"),
    }
}

/// Every convergence test except `absolute_conv_tol` is invariant to the
/// units of the residuals: Misra1a with residuals in units 1e-12 times
/// smaller (r × 1e12) or larger (r × 1e-6) must give the same estimate.
/// (Regression: with NL2SOL's absolute `singular_radius` a step of scaled
/// length 1 is negligible against ‖r‖ ≈ 1e12, and the solve stopped at the
/// start with a false singular convergence.)
#[test]
fn residual_units_do_not_change_the_solution() {
    struct Scaled {
        inner: super::nist::Nist,
        scale: f64,
    }
    impl Residuals for Scaled {
        fn n_params(&self) -> usize {
            self.inner.n_params()
        }
        fn n_residuals(&self) -> usize {
            self.inner.n_residuals()
        }
        fn eval(&self, x: &[f64], out: &mut [f64]) -> Result<(), EvalFailure> {
            self.inner.eval(x, out)?;
            out.iter_mut().for_each(|v| *v *= self.scale);
            Ok(())
        }
    }
    let nist = load("Misra1a");
    let cert: Vec<f64> = nist.params.iter().map(|v| v[2]).collect();
    for scale in [1.0, 1e12, 1e-6] {
        let p = Scaled {
            inner: load("Misra1a"),
            scale,
        };
        let rep = minimize(&p, &[500.0, 1e-4], &Bounds::unbounded(2), &tight()).unwrap();
        assert!(
            rep.termination.is_converged(),
            "scale {scale}: {:?}",
            rep.termination
        );
        assert!(
            rep.termination != Termination::SingularConvergence,
            "scale {scale}"
        );
        for (x, c) in rep.x.iter().zip(&cert) {
            assert!(lre(*x, *c) >= 6.0, "scale {scale}: {x} vs {c}");
        }
    }
}

/// Each convergence outcome on a problem whose nature forces it:
/// zero residual → absolute; rank-1 linear (MGH 33, f* = 90/42 exactly) →
/// singular (the Gauss–Newton step along the null space is unbounded but
/// removes nothing); a well-posed nonzero-residual fit (Misra1a) → relative
/// function convergence.
#[test]
fn convergence_outcomes_match_the_problem() {
    let rep = minimize(&rosen(), &[-1.2, 1.0], &Bounds::unbounded(2), &tight()).unwrap();
    assert_eq!(rep.termination, Termination::AbsoluteFunctionConvergence);

    let all = problems();
    let p = &all[32];
    let s = Settings {
        jacobian: JacobianMethod::CentralDifference,
        ..tight()
    };
    let rep = minimize(p, &p.x0, &Bounds::unbounded(p.n), &s).unwrap();
    assert_eq!(rep.termination, Termination::SingularConvergence);
    // The central-difference Jacobian of a linear function is exact up to
    // rounding ε|r|/h ≈ 2e-16·150/1e-7 ≈ 3e-7 relative at x0 (|r| ≈ 150);
    // the step it produces misses the least-squares point by ~3e-7·|r| in
    // model space, i.e. an excess of ~(3e-7·150)²/f* ≈ 1e-9 in f.
    let rel = ((2.0 * rep.cost.unwrap()) / (90.0 / 42.0) - 1.0).abs();
    assert!(rel < 1e-9, "relative error {rel:e}");

    let nist = load("Misra1a");
    let rep = minimize(&nist, &[500.0, 1e-4], &Bounds::unbounded(2), &tight()).unwrap();
    assert_eq!(rep.termination, Termination::RelativeFunctionConvergence);
    assert_eq!(
        rep.termination.nl2sol_message(),
        "***** RELATIVE FUNCTION CONVERGENCE *****"
    );
}
