//! Dakota's own output, in one place: the final blocks of its standard output (the log) and its
//! tabular data file, written for the built-in solver ([`log::dakota_blocks`],
//! [`tabular::tabular`]) and read from a real Dakota run ([`log::parse_dakota_output`],
//! [`log::nl2sol_iterations`], [`log::log_excerpt`], [`tabular::read_tabular`]); and the
//! end-of-run [`Summary`] both solvers give (its JSON form is `mlsm calibrate --json`). Pure:
//! text in, text out.
//!
//! Layouts copied from Dakota 6.24 output (write precision p = `output_precision`, default 10):
//! ```text
//! <<<<< Best parameters          =
//!                       1.7500000000e+00 a          21 blanks, %.{p}e right-justified to p+7
//! <<<<< Best residual terms =
//!                       6.5000000000e-01
//! <<<<< Best residual norm =  1.0246950766e+00; 0.5 * norm^2 =  5.2500000000e-01
//! <<<<< Best evaluation ID: 8
//!
//! Confidence Intervals on Calibrated Parameters:
//!              a: [ -8.5834459734e-01, 4.3583445973e+00 ]     descriptor right-justified to 14
//! ```
//! With calibration data Dakota first prints `Original (as-posed) response:` /
//! `<<<<< Best model responses =`, and the residual terms are the as-posed `(y − d)/σ` (no
//! weights) while the norm is that of the weighted residuals the solver minimised.
//!
//! Tabular file (annotated): `%eval_id interface <vars> <responses>` with names left-justified
//! to 14 and a blank after each, rows `<counter, 8> <interface id or NO_ID, 10>` and values as
//! C++ streams print them with precision p (`%.{p}g`), left-justified to 14. Only the solver's
//! own evaluations are listed (finite-difference points are not), numbered 1, 2, … and the
//! response columns hold the residuals the solver saw (weights and variances applied), as
//! Dakota 6.24 wrote them.

use serde::Serialize;

pub mod log;
pub mod tabular;

/// A parameter's name and value.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Named {
    /// Descriptor.
    pub descriptor: String,
    /// Value.
    pub value: f64,
}

/// A 95% confidence interval.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Interval {
    /// Descriptor.
    pub descriptor: String,
    /// Lower end.
    pub lower: f64,
    /// Upper end.
    pub upper: f64,
}

/// Evaluation counts (`Function evaluation summary: T total (N new, D duplicate)`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct Counts {
    /// Evaluation ids handed out.
    pub total: usize,
    /// Evaluations that ran the driver.
    pub new: usize,
    /// Answered from the evaluation cache.
    pub duplicate: usize,
}

/// One iterate (the initial point and every accepted step), full precision.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Iterate {
    /// Accepted steps so far.
    pub iteration: usize,
    /// Variables.
    pub x: Vec<f64>,
    /// `½‖r‖²`.
    pub half_norm_squared: f64,
}

/// What a calibration ended with, whichever solver ran.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// `builtin` or `dakota`.
    pub solver: String,
    /// NL2SOL's termination banner (e.g. `***** RELATIVE FUNCTION CONVERGENCE *****`).
    pub termination: String,
    /// Whether that is one of the four convergence outcomes.
    pub converged: bool,
    /// Best parameters.
    pub best_parameters: Vec<Named>,
    /// Raw model responses at the best point (decks with calibration data only).
    pub best_model_responses: Option<Vec<f64>>,
    /// Residual terms as Dakota prints them (as-posed: `(y − d)/σ`, no weights).
    pub best_residual_terms: Vec<f64>,
    /// Norm of the residuals the solver minimised (weights applied).
    pub best_residual_norm: f64,
    /// `½·norm²`.
    pub half_norm_squared: f64,
    /// Dakota evaluation id of the best point.
    pub best_evaluation_id: Option<usize>,
    /// 95% confidence intervals (empty with a reason when unavailable).
    pub confidence_intervals: Vec<Interval>,
    /// Why there are no confidence intervals.
    pub confidence_intervals_unavailable: Option<String>,
    /// Standard errors of the parameters (built-in solver only).
    pub standard_errors: Option<Vec<f64>>,
    /// Covariance matrix `s²(JᵀJ)⁻¹` (built-in solver only).
    pub covariance: Option<Vec<Vec<f64>>>,
    /// Evaluation counts.
    pub evaluations: Counts,
    /// Iterations (accepted steps).
    pub iterations: Option<usize>,
    /// Iterates (built-in solver only).
    pub iterates: Vec<Iterate>,
}

/// C's `%.{prec}e`: mantissa with `prec` decimals, exponent with sign and at least two digits;
/// `inf`, `-inf`, `nan` for non-finite values.
pub fn c_sci(v: f64, prec: usize) -> String {
    if v.is_nan() {
        return "nan".into();
    }
    if v.is_infinite() {
        return if v > 0.0 { "inf".into() } else { "-inf".into() };
    }
    let s = format!("{v:.prec$e}");
    match s.split_once('e') {
        Some((m, e)) => {
            let exp: i32 = e.parse().unwrap_or(0);
            let sign = if exp < 0 { '-' } else { '+' };
            format!("{m}e{sign}{:02}", exp.abs())
        }
        None => s,
    }
}

/// A C++ stream's default float output with precision `prec` (C's `%.{prec}g`): `prec`
/// significant digits, trailing zeros removed, scientific when the exponent is < −4 or
/// ≥ `prec`.
pub fn c_g(v: f64, prec: usize) -> String {
    if !v.is_finite() {
        return c_sci(v, 0);
    }
    if v == 0.0 {
        return if v.is_sign_negative() {
            "-0".into()
        } else {
            "0".into()
        };
    }
    let p = prec.max(1);
    let s = format!("{v:.*e}", p - 1);
    let (m, e) = s.split_once('e').unwrap_or((&s, "0"));
    let exp: i32 = e.parse().unwrap_or(0);
    let trim = |t: String| -> String {
        if t.contains('.') {
            t.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            t
        }
    };
    if exp < -4 || exp >= p as i32 {
        let sign = if exp < 0 { '-' } else { '+' };
        format!("{}e{sign}{:02}", trim(m.to_string()), exp.abs())
    } else {
        let decimals = (p as i32 - 1 - exp).max(0) as usize;
        trim(format!("{v:.decimals$}"))
    }
}

#[cfg(test)]
mod tests {
    use super::log::dakota_blocks;
    use super::tabular::{tabular, TabularRow};
    use super::*;
    use crate::dakota::deck::TabularFormat;

    /// Strings as Dakota 6.24 printed them (the `lin.in` run of the module docs).
    #[test]
    fn number_formats_match_dakota() {
        assert_eq!(c_sci(1.75, 10), "1.7500000000e+00");
        assert_eq!(c_sci(-0.45, 10), "-4.5000000000e-01");
        assert_eq!(c_sci(1e-300, 3), "1.000e-300");
        assert_eq!(c_sci(f64::NEG_INFINITY, 10), "-inf");
        assert_eq!(c_g(0.7388105554234304, 10), "0.7388105554");
        assert_eq!(c_g(-1.977691767633, 10), "-1.977691768");
        assert_eq!(c_g(1.75, 10), "1.75");
        assert_eq!(c_g(0.0, 10), "0");
        assert_eq!(c_g(-1.1, 10), "-1.1");
        assert_eq!(c_g(1.0e-5, 10), "1e-05");
        assert_eq!(c_g(123456789012.0, 10), "1.23456789e+11");
        assert_eq!(c_g(0.0001, 10), "0.0001");
    }

    #[test]
    fn blocks_and_tabular_match_dakotas_layout() {
        let s = Summary {
            solver: "builtin".into(),
            termination: "***** RELATIVE FUNCTION CONVERGENCE *****".into(),
            converged: true,
            best_parameters: vec![
                Named {
                    descriptor: "a".into(),
                    value: 1.75,
                },
                Named {
                    descriptor: "b".into(),
                    value: 1.5,
                },
            ],
            best_model_responses: None,
            best_residual_terms: vec![0.65, -0.45],
            best_residual_norm: 1.0246950766,
            half_norm_squared: 0.525,
            best_evaluation_id: Some(8),
            confidence_intervals: vec![Interval {
                descriptor: "a".into(),
                lower: -0.85834459734,
                upper: 4.3583445973,
            }],
            confidence_intervals_unavailable: None,
            standard_errors: None,
            covariance: None,
            evaluations: Counts {
                total: 13,
                new: 11,
                duplicate: 2,
            },
            iterations: Some(3),
            iterates: Vec::new(),
        };
        let text = dakota_blocks(&s, 10);
        let expect = "\
<<<<< Function evaluation summary: 13 total (11 new, 2 duplicate)
<<<<< Best parameters          =
                      1.7500000000e+00 a
                      1.5000000000e+00 b
<<<<< Best residual terms =
                      6.5000000000e-01
                     -4.5000000000e-01
<<<<< Best residual norm =  1.0246950766e+00; 0.5 * norm^2 =  5.2500000000e-01
<<<<< Best evaluation ID: 8

Confidence Intervals on Calibrated Parameters:
             a: [ -8.5834459734e-01, 4.3583445973e+00 ]
";
        assert_eq!(text, expect);
        let t = tabular(
            TabularFormat::ANNOTATED,
            None,
            &["a".into(), "b".into()],
            &["least_sq_term_1".into()],
            &[TabularRow {
                x: vec![0.0, 0.0],
                responses: vec![-1.1],
            }],
            10,
        );
        assert_eq!(
            t,
            "%eval_id interface a              b              least_sq_term_1 \n\
             1        NO_ID      0              0              -1.1           \n"
        );
    }
}
