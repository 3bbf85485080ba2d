//! Bound constraints: optima on a bound against analytic or independently
//! computed constrained optima, the Gay (1984) bounded MGH variants, and a
//! recording wrapper proving no evaluation is requested outside the box.

use std::sync::Mutex;

use super::mgh::problems;
use super::nist::load;
use super::support::{lre, FnProblem};
use crate::optim::{
    minimize, BoundState, Bounds, EvalFailure, JacobianMethod, Residuals, Settings, Termination,
};

const INF: f64 = f64::INFINITY;

fn rosenbrock(x: &[f64], f: &mut [f64]) -> Result<(), EvalFailure> {
    f[0] = 10.0 * (x[1] - x[0] * x[0]);
    f[1] = 1.0 - x[0];
    Ok(())
}

/// Rosenbrock with `x1 ≤ 0.5`. On the bound the residuals are
/// `10(x2 − 0.25)` and `0.5`, so the constrained optimum is exactly
/// `(0.5, 0.25)`, and there `∂f/∂x1 = −(1 − x1) < 0`: the bound is active
/// (KKT). With tight tolerances both coordinates reach LRE ≥ 6; with Dakota's
/// defaults (`convergence_tolerance` 1e-4) the bound is still hit exactly and
/// x2 is as accurate as that tolerance allows: a relative excess
/// `100(δx2)²/0.25 ≤ 1e-4` of `f` means `|δx2| ≤ 5e-4`.
#[test]
fn rosenbrock_with_upper_bound_on_x1() {
    let p = FnProblem {
        n: 2,
        m: 2,
        f: rosenbrock,
    };
    let b = Bounds::new(vec![-INF, -INF], vec![0.5, INF]).unwrap();
    let rep = minimize(&p, &[-1.2, 1.0], &b, &super::nist::tight()).unwrap();
    assert!(rep.termination.is_converged(), "{:?}", rep.termination);
    assert_eq!(rep.x[0], 0.5, "x1 sits exactly on its bound");
    assert!(lre(rep.x[1], 0.25) >= 6.0, "x2 = {}", rep.x[1]);
    assert_eq!(
        rep.bound_states,
        vec![BoundState::AtUpper, BoundState::Free]
    );

    let rep = minimize(&p, &[-1.2, 1.0], &b, &Settings::default()).unwrap();
    assert!(rep.termination.is_converged(), "{:?}", rep.termination);
    assert_eq!(rep.x[0], 0.5);
    assert!((rep.x[1] - 0.25).abs() <= 5e-4, "x2 = {}", rep.x[1]);
}

/// The Dakota NL2SOL fixture (docs/dakota-protocol.md §4, k02): y = a + b·t, t = 0..3,
/// y = 1.1 2.9 5.2 6.8, `upper_bounds 10 1.5`. With b fixed at 1.5 the best
/// a is mean(y − 1.5 t) = 1.75, and ∂f/∂b < 0 there, so the optimum is
/// exactly (1.75, 1.5) — which Dakota also printed. Dakota's finite
/// difference at the bound went backward to b = 1.4984999999999999
/// (= 1.5 − 0.001·1.5); the same point must be requested here, and no b > 1.5.
#[test]
fn dakota_linear_fixture_with_bound_on_b() {
    let p = Recording {
        inner: FnProblem {
            n: 2,
            m: 4,
            f: |x: &[f64], f: &mut [f64]| {
                for (i, (fi, y)) in f.iter_mut().zip([1.1, 2.9, 5.2, 6.8]).enumerate() {
                    *fi = x[0] + x[1] * i as f64 - y;
                }
                Ok(())
            },
        },
        seen: Mutex::new(Vec::new()),
    };
    let b = Bounds::new(vec![-INF, -INF], vec![10.0, 1.5]).unwrap();
    let rep = minimize(&p, &[0.0, 0.0], &b, &Settings::default()).unwrap();
    assert!(rep.termination.is_converged(), "{:?}", rep.termination);
    assert_eq!(rep.x[1], 1.5);
    assert!(lre(rep.x[0], 1.75) >= 6.0, "a = {}", rep.x[0]);
    let seen = p.seen.into_inner().unwrap();
    let dakota_fd_b: f64 = "1.4984999999999999".parse().unwrap();
    assert!(seen.iter().any(|x| x[1] == dakota_fd_b), "{seen:?}");
    assert!(seen.iter().all(|x| x[1] <= 1.5));
}

/// `SSE(b1, b2)` of NIST Misra1a.
fn misra_sse(b1: f64, b2: f64) -> f64 {
    let p = load("Misra1a");
    let mut r = vec![0.0; p.rows.len()];
    p.eval(&[b1, b2], &mut r).unwrap();
    r.iter().map(|v| v * v).sum()
}

/// NIST Misra1a, `y = b1(1 − exp(−b2 x))`, with `b2 ≤ 4e-4` (certified
/// b2 = 5.4e-4). The model is linear in b1, so on the bound the optimum is
/// the closed form `b1 = Σ y φ / Σ φ²`, `φ = 1 − exp(−4e-4 x)`; the profile
/// `min_b1 SSE(b1, b2)` still decreases through b2 = 4e-4 (checked below),
/// so the bound is active.
#[test]
fn nist_misra1a_with_clamped_rate() {
    let p = load("Misra1a");
    let b2 = 4e-4;
    let (num, den) = p.rows.iter().fold((0.0, 0.0), |(a, d), row| {
        let phi = 1.0 - (-b2 * row[1]).exp();
        (a + row[0] * phi, d + phi * phi)
    });
    let b1_star = num / den;
    let profile = |b2: f64| {
        let (num, den) = p.rows.iter().fold((0.0, 0.0), |(a, d), row| {
            let phi = 1.0 - (-b2 * row[1]).exp();
            (a + row[0] * phi, d + phi * phi)
        });
        misra_sse(num / den, b2)
    };
    assert!(
        profile(b2 * (1.0 + 1e-6)) < profile(b2),
        "the bound must be active"
    );

    let b = Bounds::new(vec![-INF, -INF], vec![INF, b2]).unwrap();
    for start in [[500.0, 1e-4], [250.0, 5e-5]] {
        let rep = minimize(&p, &start, &b, &super::nist::tight()).unwrap();
        assert!(rep.termination.is_converged(), "{:?}", rep.termination);
        assert_eq!(rep.x[1], b2);
        assert!(
            lre(rep.x[0], b1_star) >= 6.0,
            "b1 {} vs {b1_star}",
            rep.x[0]
        );
    }
}

/// Golden-section minimisation of a unimodal function on `[lo, hi]` to a
/// relative bracket of 1e-15 (independent of the solver).
fn golden(f: impl Fn(f64) -> f64, mut lo: f64, mut hi: f64) -> f64 {
    let g = (5f64.sqrt() - 1.0) / 2.0;
    let mut c = hi - g * (hi - lo);
    let mut d = lo + g * (hi - lo);
    let (mut fc, mut fd) = (f(c), f(d));
    while hi - lo > 1e-15 * hi.abs() {
        if fc < fd {
            hi = d;
            d = c;
            fd = fc;
            c = hi - g * (hi - lo);
            fc = f(c);
        } else {
            lo = c;
            c = d;
            fc = fd;
            d = lo + g * (hi - lo);
            fd = f(d);
        }
    }
    0.5 * (lo + hi)
}

/// Misra1a in the box `b1 ∈ [0, 100]`, `b2 ∈ [0, 1]`: the unconstrained
/// optimum (b1 = 238.9) is far outside. With b1 on its upper bound the best
/// b2 comes from an independent golden-section search on `SSE(100, b2)`
/// (unimodal on the bracket, checked by sampling); ∂SSE/∂b1 < 0 there, so
/// b1 = 100 is active.
#[test]
fn optimum_far_outside_the_box() {
    let p = load("Misra1a");
    let f = |b2: f64| misra_sse(100.0, b2);
    // The bracket [1e-4, 1e-2] holds a single minimum: SSE decreases then
    // increases on a fine grid.
    let grid: Vec<f64> = (0..=200)
        .map(|k| f(1e-4 * 100f64.powf(k as f64 / 200.0)))
        .collect();
    let kmin = (0..grid.len())
        .min_by(|&a, &b| grid[a].total_cmp(&grid[b]))
        .unwrap();
    assert!(grid[..kmin].windows(2).all(|w| w[1] < w[0]));
    assert!(grid[kmin..].windows(2).all(|w| w[1] > w[0]));
    let b2_star = golden(f, 1e-4, 1e-2);
    assert!(misra_sse(100.0 * (1.0 - 1e-6), b2_star) > misra_sse(100.0, b2_star));

    let b = Bounds::new(vec![0.0, 0.0], vec![100.0, 1.0]).unwrap();
    for jacobian in [
        JacobianMethod::ForwardDifference,
        JacobianMethod::CentralDifference,
    ] {
        let s = Settings {
            jacobian,
            ..super::nist::tight()
        };
        let rep = minimize(&p, &[10.0, 1e-4], &b, &s).unwrap();
        assert!(rep.termination.is_converged(), "{:?}", rep.termination);
        assert_eq!(rep.x[0], 100.0);
        assert_eq!(rep.bound_states[0], BoundState::AtUpper);
        assert!(
            lre(rep.x[1], b2_star) >= 6.0,
            "b2 {} vs {b2_star}",
            rep.x[1]
        );
    }
}

/// Brown badly scaled (MGH 4) in Gay's box `[0, 1e6] × [3e-5, 100]`: x2 sits
/// on its lower bound (∂f/∂x2 > 0 there since x1·x2 − 2 ≈ 28), and then
/// `min (x1 − 1e6)² + (a x1 − 2)²` with `a = 3e-5` gives
/// `x1 = (1e6 + 2a)/(1 + a²)` exactly.
#[test]
fn brown_badly_scaled_in_gays_box() {
    let all = problems();
    let p = &all[3];
    let b = Bounds::new(vec![0.0, 3e-5], vec![1e6, 100.0]).unwrap();
    let a = 3e-5;
    let x1 = (1e6 + 2.0 * a) / (1.0 + a * a);
    let rep = minimize(p, &p.x0, &b, &super::nist::tight()).unwrap();
    assert_eq!(rep.x[1], 3e-5);
    assert!(lre(rep.x[0], x1) >= 6.0, "x1 {} vs {x1}", rep.x[0]);
    let f = 2.0 * rep.cost.unwrap();
    let f_star = (x1 - 1e6).powi(2) + (a - 2e-6).powi(2) + (a * x1 - 2.0).powi(2);
    assert!(lre(f, f_star) >= 8.0);
}

/// Gay's (1984) bounded variants of MGH problems, with the constrained
/// minima `f* = Σ f_i²` tabulated by Neumaier (via Ceres Solver's
/// `more_garbow_hillstrom.cc`). Tolerance: one unit in the last significant
/// digit of the table (8 digits; the two entries ending in "00" are the
/// six-digit MGH values padded, so 6 digits there), 1e-10 absolute for
/// f* = 0.
#[test]
fn gay_bounded_mgh_variants() {
    let all = problems();
    // (MGH id, lower, upper, f*, significant digits of f*)
    type Case = (usize, Vec<f64>, Vec<f64>, f64, i32);
    let cases: [Case; 7] = [
        (3, vec![0.0, 1.0], vec![1.0, 9.0], 0.15125900e-9, 6),
        (5, vec![0.6, 0.5], vec![10.0, 100.0], 0.0, 0),
        (
            7,
            vec![-100.0, -1.0, -1.0],
            vec![0.8, 1.0, 1.0],
            0.99042212,
            8,
        ),
        (
            9,
            vec![0.398, 1.0, -0.5],
            vec![4.2, 2.0, 0.1],
            0.11279300e-7,
            6,
        ),
        (
            14,
            vec![-100.0; 4],
            vec![0.0, 10.0, 100.0, 100.0],
            0.15567008e1,
            8,
        ),
        (
            16,
            vec![-10.0, 0.0, -100.0, -20.0],
            vec![100.0, 15.0, 0.0, 0.2],
            0.88860479e5,
            8,
        ),
        (
            18,
            vec![0.0, 0.0, 0.0, 1.0, 0.0, 0.0],
            vec![2.0, 8.0, 1.0, 7.0, 5.0, 5.0],
            0.53209865e-3,
            8,
        ),
    ];
    let s = super::nist::tight();
    let mut report = Vec::new();
    for (id, lo, hi, f_star, digits) in cases {
        let p = &all[id - 1];
        let b = Bounds::new(lo, hi).unwrap();
        let rep = minimize(p, &p.x0, &b, &s).unwrap();
        let f = 2.0 * rep.cost.unwrap();
        let ok = if f_star == 0.0 {
            f <= 1e-10
        } else {
            let unit = 10f64.powi(f_star.log10().floor() as i32 - digits + 1);
            (f - f_star).abs() <= unit
        };
        println!(
            "MGH {id:>2} bounded: f = {f:.9e}, f* = {f_star:.8e}, {:?} {}",
            rep.termination,
            if ok { "ok" } else { "MISMATCH" }
        );
        report.push((id, ok));
        assert!(b.contains(&rep.x));
    }
    let bad: Vec<usize> = report.iter().filter(|r| !r.1).map(|r| r.0).collect();
    assert!(
        bad.is_empty(),
        "constrained minimum not reached for {bad:?}"
    );
}

/// Wraps a problem and records every point it is asked to evaluate.
struct Recording<P> {
    inner: P,
    seen: Mutex<Vec<Vec<f64>>>,
}

impl<P: Residuals> Residuals for Recording<P> {
    fn n_params(&self) -> usize {
        self.inner.n_params()
    }
    fn n_residuals(&self) -> usize {
        self.inner.n_residuals()
    }
    fn eval(&self, x: &[f64], out: &mut [f64]) -> Result<(), EvalFailure> {
        self.seen.lock().unwrap().push(x.to_vec());
        self.inner.eval(x, out)
    }
}

/// No point outside the box is ever requested — trial points and
/// finite-difference points, forward and central, starting on a bound, and
/// in a box narrower than the FD step.
#[test]
fn no_evaluation_outside_the_bounds() {
    // (start, box, expected optimum if checked)
    let cases: Vec<(Vec<f64>, Bounds, Option<[f64; 2]>)> = vec![
        // Rosenbrock with x1 ≤ 0.5, start on the bound.
        (
            vec![0.5, 1.0],
            Bounds::new(vec![-2.0, -INF], vec![0.5, INF]).unwrap(),
            Some([0.5, 0.25]),
        ),
        // Box with the optimum (1, 1) on its corner.
        (
            vec![-1.2, 1.0],
            Bounds::new(vec![-1.5, -0.5], vec![1.0, 1.0]).unwrap(),
            Some([1.0, 1.0]),
        ),
        // A box narrower than the FD step in x2 (width 1e-9).
        (
            vec![0.0, 0.3],
            Bounds::new(vec![-1.0, 0.3], vec![1.0, 0.3 + 1e-9]).unwrap(),
            None,
        ),
    ];
    for jacobian in [
        JacobianMethod::ForwardDifference,
        JacobianMethod::CentralDifference,
    ] {
        for (x0, b, expect) in &cases {
            let p = Recording {
                inner: FnProblem {
                    n: 2,
                    m: 2,
                    f: rosenbrock,
                },
                seen: Mutex::new(Vec::new()),
            };
            let s = Settings {
                jacobian,
                ..Settings::default()
            };
            let rep = minimize(&p, x0, b, &s).unwrap();
            let seen = p.seen.into_inner().unwrap();
            assert_eq!(seen.len(), rep.evaluations.total());
            for x in &seen {
                assert!(b.contains(x), "{jacobian:?}: requested {x:?} outside {b:?}");
            }
            assert!(b.contains(&rep.x));
            if let Some(e) = expect {
                // Dakota-default tolerances: the free coordinate to 1e-3.
                assert!(rep.termination.is_converged(), "{:?}", rep.termination);
                assert!(
                    (rep.x[0] - e[0]).abs() < 1e-3 && (rep.x[1] - e[1]).abs() < 1e-3,
                    "{:?}",
                    rep.x
                );
            }
        }
    }
}

/// A parameter with `lower == upper` is held fixed, gets no FD evaluation,
/// and the rest is solved: Rosenbrock with x1 ≡ 0.8 has x2 = 0.64.
#[test]
fn fixed_parameter_is_not_moved() {
    let p = Recording {
        inner: FnProblem {
            n: 2,
            m: 2,
            f: rosenbrock,
        },
        seen: Mutex::new(Vec::new()),
    };
    let b = Bounds::new(vec![0.8, -INF], vec![0.8, INF]).unwrap();
    let rep = minimize(&p, &[0.8, 0.0], &b, &Settings::default()).unwrap();
    assert!(matches!(
        rep.termination,
        Termination::RelativeFunctionConvergence
    ));
    assert_eq!(rep.x[0], 0.8);
    assert!(lre(rep.x[1], 0.64) >= 6.0);
    assert_eq!(rep.bound_states[0], BoundState::Fixed);
    assert!(p.seen.into_inner().unwrap().iter().all(|x| x[0] == 0.8));
}
