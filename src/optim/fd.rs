//! The Jacobian `J = ∂r/∂x`: finite differences that never leave the box, or
//! the problem's analytic Jacobian.
//!
//! Step: `h_j = fd_step · max(|x_j|, fd_min_magnitude · t_j)`, a relative
//! step with a floor for `x_j` near 0. `t_j` is the parameter's typical
//! magnitude (Dennis & Schnabel's `typx`, taken from the start: `|x₀_j|`, or
//! 1 where `x₀_j = 0`). Dakota floors at `0.01·fd_step_size` in absolute
//! terms, which is the case `t_j = 1`; for a parameter whose natural size is
//! far below 1 that floor is a huge *relative* step (Hahn1's `b₇ ≈ −1.2e-7`
//! got `h = 1e-9`, 1 % of itself, and the forward-difference truncation error
//! cost two digits in every parameter). The difference quotient divides by
//! the *representable* step `x_j' − x_j`, not by `h_j`.
//!
//! Rules at bounds (Dakota NL2SOL was observed to step backward at an upper
//! bound, docs/dakota-protocol.md §4):
//! * forward: `x + h` if `≤ upper`, else `x − h` if `≥ lower`, else the
//!   farther bound (the box is narrower than `h`);
//! * central: `x ± h` if both are inside, else the forward rule (one-sided);
//! * a parameter with `lower == upper` gets a zero column and no evaluation.
//!
//! All points of one Jacobian go to [`Residuals::eval_batch`] at once. A
//! failed one-sided point is retried once in the opposite direction (if that
//! is inside the box); a failed central point falls back to the one-sided
//! quotient with the base point. A column that still fails makes the whole
//! Jacobian fail.

use super::bounds::Bounds;
use super::problem::{EvalFailure, Residuals};
use super::report::EvaluationCounts;
use super::settings::{JacobianMethod, Settings};

/// Typical magnitudes `t_j` for the step floor: `|x₀_j|`, or 1 where the
/// start is 0 (no scale is known).
pub(crate) fn typical_magnitudes(x0: &[f64]) -> Vec<f64> {
    x0.iter()
        .map(|&v| if v != 0.0 { v.abs() } else { 1.0 })
        .collect()
}

/// Check an evaluation result: right length and all finite.
pub(crate) fn checked(
    res: Option<Result<Vec<f64>, EvalFailure>>,
    m: usize,
) -> Result<Vec<f64>, String> {
    match res {
        None => Err("eval_batch returned fewer results than points".to_string()),
        Some(Err(e)) => Err(e.message),
        Some(Ok(v)) if v.len() != m => {
            Err(format!("returned {} residuals, expected {}", v.len(), m))
        }
        Some(Ok(v)) => match v.iter().position(|r| !r.is_finite()) {
            Some(i) => Err(format!("residual {} is {}", i, v[i])),
            None => Ok(v),
        },
    }
}

/// One-sided perturbed coordinate for `x` with step `h` inside `[l, u]`, or
/// `None` if the parameter cannot move (`l == u`).
fn one_sided(x: f64, h: f64, l: f64, u: f64) -> Option<f64> {
    let xp = x + h;
    if xp <= u && xp != x {
        return Some(xp);
    }
    let xm = x - h;
    if xm >= l && xm != x {
        return Some(xm);
    }
    let (up, down) = (u - x, x - l);
    if up >= down && up > 0.0 {
        Some(u)
    } else if down > 0.0 {
        Some(l)
    } else {
        None
    }
}

enum Stencil {
    Fixed,
    One {
        xp: f64,
        idx: usize,
    },
    Two {
        xp: f64,
        xm: f64,
        ip: usize,
        im: usize,
    },
}

/// Fill `jac` (column-major `m × n`) at `x` with residuals `r`. Returns the
/// failure message if the Jacobian cannot be formed.
// The arguments are the solver state the stencil needs; bundling them into a
// struct for this one internal call would only rename them.
#[allow(clippy::too_many_arguments)]
pub(crate) fn jacobian<P: Residuals + ?Sized>(
    problem: &P,
    x: &[f64],
    r: &[f64],
    bounds: &Bounds,
    settings: &Settings,
    typical: &[f64],
    counts: &mut EvaluationCounts,
    jac: &mut [f64],
) -> Result<(), String> {
    let n = x.len();
    let m = r.len();
    if settings.jacobian == JacobianMethod::Analytic {
        let mut rowmajor = vec![0.0; m * n];
        problem
            .jacobian(x, &mut rowmajor)
            .map_err(|e| format!("analytic Jacobian failed: {}", e.message))?;
        if let Some(k) = rowmajor.iter().position(|v| !v.is_finite()) {
            return Err(format!(
                "analytic Jacobian entry ({}, {}) is {}",
                k / n,
                k % n,
                rowmajor[k]
            ));
        }
        for i in 0..m {
            for j in 0..n {
                jac[i + j * m] = rowmajor[i * n + j];
            }
        }
        return Ok(());
    }

    let central = settings.jacobian == JacobianMethod::CentralDifference;
    let (lower, upper) = (bounds.lower(), bounds.upper());
    let mut points: Vec<Vec<f64>> = Vec::with_capacity(if central { 2 * n } else { n });
    let mut stencils = Vec::with_capacity(n);
    for j in 0..n {
        let (l, u) = (lower[j], upper[j]);
        let t = typical.get(j).copied().unwrap_or(1.0);
        let mut h = settings.fd_step * x[j].abs().max(settings.fd_min_magnitude * t);
        if x[j] + h == x[j] {
            h = 4.0 * f64::EPSILON * x[j].abs();
        }
        let mut push = |v: f64| {
            let mut p = x.to_vec();
            p[j] = v;
            points.push(p);
            points.len() - 1
        };
        let stencil = if l == u {
            Stencil::Fixed
        } else if central && x[j] + h <= u && x[j] - h >= l {
            let (xp, xm) = (x[j] + h, x[j] - h);
            let ip = push(xp);
            let im = push(xm);
            Stencil::Two { xp, xm, ip, im }
        } else {
            match one_sided(x[j], h, l, u) {
                Some(xp) => {
                    let idx = push(xp);
                    Stencil::One { xp, idx }
                }
                None => Stencil::Fixed,
            }
        };
        stencils.push(stencil);
    }

    let mut results: Vec<Option<Result<Vec<f64>, EvalFailure>>> =
        problem.eval_batch(&points).into_iter().map(Some).collect();
    results.resize_with(points.len(), || None);
    counts.finite_difference += points.len();
    let mut values: Vec<Result<Vec<f64>, String>> = Vec::with_capacity(points.len());
    for res in results {
        let v = checked(res, m);
        if v.is_err() {
            counts.failed += 1;
        }
        values.push(v);
    }

    // Columns whose one-sided point failed: retry in the opposite direction.
    let mut retry_points = Vec::new();
    let mut retry_cols = Vec::new();
    for (j, s) in stencils.iter().enumerate() {
        let col = &mut jac[j * m..(j + 1) * m];
        match *s {
            Stencil::Fixed => col.iter_mut().for_each(|c| *c = 0.0),
            Stencil::One { xp, idx } => match &values[idx] {
                Ok(rp) => quotient(col, rp, r, xp - x[j]),
                Err(msg) => {
                    let xo = x[j] - (xp - x[j]);
                    if xo >= lower[j] && xo <= upper[j] && xo != x[j] {
                        let mut p = x.to_vec();
                        p[j] = xo;
                        retry_points.push(p);
                        retry_cols.push((j, xo, msg.clone()));
                    } else {
                        return Err(format!(
                            "finite-difference evaluation for parameter {j} failed: {msg}"
                        ));
                    }
                }
            },
            Stencil::Two { xp, xm, ip, im } => match (&values[ip], &values[im]) {
                (Ok(rp), Ok(rm)) => quotient(col, rp, rm, xp - xm),
                (Ok(rp), Err(_)) => quotient(col, rp, r, xp - x[j]),
                (Err(_), Ok(rm)) => quotient(col, rm, r, xm - x[j]),
                (Err(msg), Err(_)) => {
                    return Err(format!(
                        "finite-difference evaluations for parameter {j} failed: {msg}"
                    ))
                }
            },
        }
    }
    if !retry_points.is_empty() {
        let mut results: Vec<Option<Result<Vec<f64>, EvalFailure>>> = problem
            .eval_batch(&retry_points)
            .into_iter()
            .map(Some)
            .collect();
        results.resize_with(retry_points.len(), || None);
        counts.finite_difference += retry_points.len();
        for (res, (j, xo, first_msg)) in results.into_iter().zip(retry_cols) {
            match checked(res, m) {
                Ok(ro) => quotient(&mut jac[j * m..(j + 1) * m], &ro, r, xo - x[j]),
                Err(msg) => {
                    counts.failed += 1;
                    return Err(format!(
                        "finite-difference evaluations for parameter {j} failed in both \
                         directions: {first_msg}; {msg}"
                    ));
                }
            }
        }
    }
    Ok(())
}

fn quotient(col: &mut [f64], a: &[f64], b: &[f64], step: f64) {
    for ((c, &ai), &bi) in col.iter_mut().zip(a).zip(b) {
        *c = (ai - bi) / step;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn step_floor_follows_the_typical_magnitude() {
        // Jacobian of r(x) = x² at x = 1e-7 from a start of -1e-6: the floor
        // is 0.01·1e-6, below |x|, so h = fd_step·|x| (relative); with
        // Dakota's absolute floor 0.01 the step would be 1e-9 = 1 % of x.
        struct Sq;
        impl Residuals for Sq {
            fn n_params(&self) -> usize {
                1
            }
            fn n_residuals(&self) -> usize {
                1
            }
            fn eval(&self, x: &[f64], out: &mut [f64]) -> Result<(), EvalFailure> {
                out[0] = x[0] * x[0];
                Ok(())
            }
        }
        let settings = Settings {
            fd_step: 1e-7,
            ..Settings::default()
        };
        let x = [1e-7];
        let r = [1e-14];
        let mut jac = [0.0];
        let mut counts = EvaluationCounts::default();
        let bounds = Bounds::unbounded(1);
        let typical = typical_magnitudes(&[-1e-6]);
        assert_eq!(typical, vec![1e-6]);
        jacobian(
            &Sq,
            &x,
            &r,
            &bounds,
            &settings,
            &typical,
            &mut counts,
            &mut jac,
        )
        .unwrap();
        // Forward difference of x²: 2x + h, relative error h/(2x) = 5e-8.
        assert!((jac[0] / 2e-7 - 1.0).abs() < 1e-7, "{}", jac[0]);
        // The absolute floor (t = 1): h = 1e-9, relative error 5e-3.
        jacobian(
            &Sq,
            &x,
            &r,
            &bounds,
            &settings,
            &[1.0],
            &mut counts,
            &mut jac,
        )
        .unwrap();
        assert!((jac[0] / 2e-7 - 1.0).abs() > 1e-3, "{}", jac[0]);
        // A zero start has no scale: t = 1, Dakota's floor.
        assert_eq!(typical_magnitudes(&[0.0, 3.0]), vec![1.0, 3.0]);
    }

    #[test]
    fn one_sided_respects_bounds() {
        assert_eq!(one_sided(1.0, 0.5, 0.0, 2.0), Some(1.5));
        assert_eq!(one_sided(2.0, 0.5, 0.0, 2.0), Some(1.5)); // backward at upper
        assert_eq!(one_sided(0.1, 0.5, 0.0, 0.3), Some(0.3)); // box narrower than h
        assert_eq!(one_sided(0.2, 0.5, 0.0, 0.3), Some(0.0));
        assert_eq!(one_sided(1.0, 0.5, 1.0, 1.0), None);
        assert_eq!(
            one_sided(1.0, 0.5, f64::NEG_INFINITY, f64::INFINITY),
            Some(1.5)
        );
    }
}
