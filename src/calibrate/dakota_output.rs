//! Reading the final blocks of a real Dakota 6.24 run (its standard output) into a
//! [`Summary`], so that `--json` gives the same data whichever solver ran. The blocks are
//! those shown in [`output`](super::output); NL2SOL's banner (`***** … *****`) gives the
//! termination.

use super::output::{Counts, Interval, Named, Summary};

fn numbers_block<'a>(lines: &mut impl Iterator<Item = &'a str>) -> Vec<(f64, Option<String>)> {
    let mut out = Vec::new();
    for l in lines.by_ref() {
        let mut w = l.split_whitespace();
        let Some(v) = w.next().and_then(|t| t.parse::<f64>().ok()) else {
            break;
        };
        out.push((v, w.next().map(str::to_string)));
    }
    out
}

/// Parse Dakota's standard output. Returns `None` when it holds no `Best parameters` block
/// (Dakota did not finish).
pub fn parse_dakota_output(text: &str) -> Option<Summary> {
    let lines: Vec<&str> = text.lines().collect();
    let after = |k: usize| lines.iter().skip(k + 1).copied();
    let mut best_parameters = None;
    let mut model = None;
    let mut terms = None;
    let mut norm = (f64::NAN, f64::NAN);
    let mut best_id = None;
    let mut intervals = Vec::new();
    let mut termination = String::new();
    let mut counts = Counts::default();
    for (k, l) in lines.iter().enumerate() {
        let t = l.trim();
        if t.starts_with("*****") && t.ends_with("*****") && t.len() > 10 {
            termination = t.to_string();
        } else if let Some(rest) = t.strip_prefix("<<<<< Function evaluation summary:") {
            // "13 total (11 new, 2 duplicate)"
            let nums: Vec<usize> = rest
                .split(|c: char| !c.is_ascii_digit())
                .filter_map(|s| s.parse().ok())
                .collect();
            if let [total, new, duplicate, ..] = nums[..] {
                counts = Counts {
                    total,
                    new,
                    duplicate,
                };
            }
        } else if t.starts_with("<<<<< Best parameters") {
            best_parameters = Some(
                numbers_block(&mut after(k))
                    .into_iter()
                    .map(|(value, d)| Named {
                        descriptor: d.unwrap_or_default(),
                        value,
                    })
                    .collect::<Vec<_>>(),
            );
        } else if t.starts_with("<<<<< Best model response") {
            model = Some(
                numbers_block(&mut after(k))
                    .into_iter()
                    .map(|(v, _)| v)
                    .collect(),
            );
        } else if t.starts_with("<<<<< Best residual term") && terms.is_none() {
            // "terms =" with several, "term  =" with one (Dakota 6.24).
            terms = Some(
                numbers_block(&mut after(k))
                    .into_iter()
                    .map(|(v, _)| v)
                    .collect::<Vec<_>>(),
            );
        } else if let Some(rest) = t.strip_prefix("<<<<< Best residual norm =") {
            // " 1.02e+00; 0.5 * norm^2 =  5.25e-01" (the last such line has the weights)
            let mut parts = rest.split(';');
            let a = parts.next().and_then(|s| s.trim().parse().ok());
            let b = parts
                .next()
                .and_then(|s| s.split('=').nth(1))
                .and_then(|s| s.trim().parse().ok());
            if let (Some(a), Some(b)) = (a, b) {
                norm = (a, b);
            }
        } else if let Some(rest) = t.strip_prefix("<<<<< Best evaluation ID") {
            best_id = rest
                .rsplit(':')
                .next()
                .and_then(|s| s.trim().parse::<usize>().ok())
                .or(best_id);
        } else if t.starts_with("Confidence Intervals on Calibrated Parameters") {
            for l in after(k) {
                let Some((name, rest)) = l.split_once(": [") else {
                    break;
                };
                let vals: Vec<f64> = rest
                    .trim_end()
                    .trim_end_matches(']')
                    .split(',')
                    .filter_map(|s| s.trim().parse().ok())
                    .collect();
                if let [lower, upper] = vals[..] {
                    intervals.push(Interval {
                        descriptor: name.trim().to_string(),
                        lower,
                        upper,
                    });
                } else {
                    break;
                }
            }
        }
    }
    let best_parameters = best_parameters?;
    let converged = termination.contains("CONVERGENCE") && !termination.contains("FALSE");
    Some(Summary {
        solver: "dakota".into(),
        termination,
        converged,
        best_parameters,
        best_model_responses: model,
        best_residual_terms: terms.unwrap_or_default(),
        best_residual_norm: norm.0,
        half_norm_squared: norm.1,
        best_evaluation_id: best_id,
        confidence_intervals_unavailable: if intervals.is_empty() {
            Some("Dakota printed none".into())
        } else {
            None
        },
        confidence_intervals: intervals,
        standard_errors: None,
        covariance: None,
        evaluations: counts,
        iterations: None,
        iterates: Vec::new(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The end of a real Dakota 6.24 run (the `lin.in` deck: y = a + b t with `upper_bounds
    /// 10 1.5`).
    const TAIL: &str = "\
***** X- AND RELATIVE FUNCTION CONVERGENCE *****

FUNCTION     0.525000       RELDX        4.37e-15
<<<<< Function evaluation summary: 13 total (11 new, 2 duplicate)
<<<<< Best parameters          =
                      1.7500000000e+00 a
                      1.5000000000e+00 b
<<<<< Best residual terms =
                      6.5000000000e-01
                      3.5000000000e-01
                     -4.5000000000e-01
                     -5.5000000000e-01
<<<<< Best residual norm =  1.0246950766e+00; 0.5 * norm^2 =  5.2500000000e-01
<<<<< Best evaluation ID: 8

Confidence Intervals on Calibrated Parameters:
             a: [ -8.5834459734e-01, 4.3583445973e+00 ]
             b: [ 1.0578116716e-01, 2.8942188328e+00 ]

<<<<< Iterator nl2sol completed.
";

    /// A one-term calibration (the CI copper deck, Dakota 6.24): "term" in the singular.
    #[test]
    fn reads_a_single_residual_term() {
        let tail = "\
***** ABSOLUTE FUNCTION CONVERGENCE *****
<<<<< Function evaluation summary: 29 total (26 new, 3 duplicate)
<<<<< Best parameters          =
                      6.0000000000e-02 zeta
                      1.4682117059e-01 xi
                      2.3328004526e+00 inertia
<<<<< Best residual term  =
                      2.9125507181e-04
<<<<< Best residual norm =  2.9125507181e-04; 0.5 * norm^2 =  4.2414758428e-08
<<<<< Best evaluation ID: 23
";
        let s = parse_dakota_output(tail).unwrap();
        assert_eq!(s.best_parameters.len(), 3);
        assert_eq!(s.best_residual_terms, vec![2.9125507181e-04]);
        assert!(s.converged);
    }

    #[test]
    fn reads_the_final_blocks() {
        let s = parse_dakota_output(TAIL).unwrap();
        assert_eq!(s.best_parameters.len(), 2);
        assert_eq!(s.best_parameters[0].descriptor, "a");
        assert_eq!(s.best_parameters[1].value, 1.5);
        assert_eq!(s.best_residual_terms, vec![0.65, 0.35, -0.45, -0.55]);
        assert_eq!(s.best_residual_norm, 1.0246950766);
        assert_eq!(s.half_norm_squared, 0.525);
        assert_eq!(s.best_evaluation_id, Some(8));
        assert_eq!(s.confidence_intervals[1].upper, 2.8942188328);
        assert_eq!(
            s.evaluations,
            Counts {
                total: 13,
                new: 11,
                duplicate: 2
            }
        );
        assert!(s.converged);
        assert!(parse_dakota_output("no blocks").is_none());
    }
}
