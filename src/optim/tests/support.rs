//! Helpers shared by the reference tests.

use crate::optim::{EvalFailure, Residuals, Settings};

/// A problem given by a closure `f(x, out)`.
pub struct FnProblem<F> {
    pub n: usize,
    pub m: usize,
    pub f: F,
}

impl<F> Residuals for FnProblem<F>
where
    F: Fn(&[f64], &mut [f64]) -> Result<(), EvalFailure> + Sync,
{
    fn n_params(&self) -> usize {
        self.n
    }
    fn n_residuals(&self) -> usize {
        self.m
    }
    fn eval(&self, x: &[f64], out: &mut [f64]) -> Result<(), EvalFailure> {
        (self.f)(x, out)
    }
}

/// Log relative error `−log10(|x − c| / |c|)`, capped at 15 (and at
/// `−log10|x|` digits when `c = 0`).
pub fn lre(x: f64, c: f64) -> f64 {
    if !x.is_finite() {
        return 0.0;
    }
    let err = if c == 0.0 {
        x.abs()
    } else {
        ((x - c) / c).abs()
    };
    if err == 0.0 {
        15.0
    } else {
        (-err.log10()).clamp(0.0, 15.0)
    }
}

/// Median of a non-empty list of counts.
pub fn median(v: &mut [usize]) -> f64 {
    v.sort_unstable();
    let k = v.len();
    if k % 2 == 1 {
        v[k / 2] as f64
    } else {
        0.5 * (v[k / 2 - 1] + v[k / 2]) as f64
    }
}

/// The solver settings `mlsm calibrate` derives from the `tight` decks of
/// `scripts/nist-decks`: `convergence_tolerance 1e-10`, `fd_step_size 1e-7`
/// (forward), `max_iterations 1000`, `max_function_evaluations 5000`, the
/// other keywords at Dakota's defaults (`x_conv_tol` 1e-5, …).
pub fn deck_tight() -> Settings {
    Settings {
        convergence_tolerance: 1e-10,
        fd_step: 1e-7,
        max_iterations: 1000,
        max_function_evaluations: 5000,
        ..Settings::default()
    }
}
