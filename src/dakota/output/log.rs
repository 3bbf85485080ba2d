//! The final blocks of Dakota 6.24's standard output: written by the built-in solver in Dakota's
//! layout (module docs of [`super`]) and read back from a real Dakota run: the final blocks
//! into a [`Summary`] (so that `--json` gives the same data whichever solver ran; NL2SOL's
//! banner `***** … *****` gives the termination), NL2SOL's iteration table and an excerpt.

use super::{c_sci, Counts, Interval, Named, Summary};

fn value_line(v: f64, prec: usize) -> String {
    format!("{}{:>w$}", " ".repeat(21), c_sci(v, prec), w = prec + 7)
}

/// The final blocks as Dakota prints them (module docs). `prec` is the write precision.
pub fn dakota_blocks(s: &Summary, prec: usize) -> String {
    let mut o = String::new();
    let w = prec + 7;
    o.push_str(&format!(
        "<<<<< Function evaluation summary: {} total ({} new, {} duplicate)\n",
        s.evaluations.total, s.evaluations.new, s.evaluations.duplicate
    ));
    o.push_str("<<<<< Best parameters          =\n");
    for p in &s.best_parameters {
        o.push_str(&format!("{} {}\n", value_line(p.value, prec), p.descriptor));
    }
    if let Some(m) = &s.best_model_responses {
        o.push_str(if m.len() == 1 {
            "Original (as-posed) response:\n<<<<< Best model response =\n"
        } else {
            "Original (as-posed) response:\n<<<<< Best model responses =\n"
        });
        for v in m {
            o.push_str(&value_line(*v, prec));
            o.push('\n');
        }
    }
    // Dakota's own spelling: singular (two spaces) for a single term.
    o.push_str(if s.best_residual_terms.len() == 1 {
        "<<<<< Best residual term  =\n"
    } else {
        "<<<<< Best residual terms =\n"
    });
    for v in &s.best_residual_terms {
        o.push_str(&value_line(*v, prec));
        o.push('\n');
    }
    o.push_str(&format!(
        "<<<<< Best residual norm = {:>w$}; 0.5 * norm^2 = {:>w$}\n",
        c_sci(s.best_residual_norm, prec),
        c_sci(s.half_norm_squared, prec)
    ));
    match s.best_evaluation_id {
        Some(id) => o.push_str(&format!("<<<<< Best evaluation ID: {id}\n")),
        None => o.push_str("<<<<< Best evaluation ID not available\n"),
    }
    o.push_str("\nConfidence Intervals on Calibrated Parameters:\n");
    for ci in &s.confidence_intervals {
        o.push_str(&format!(
            "{:>14}: [ {}, {} ]\n",
            ci.descriptor,
            c_sci(ci.lower, prec),
            c_sci(ci.upper, prec)
        ));
    }
    if let Some(why) = &s.confidence_intervals_unavailable {
        o.push_str(&format!("  (not available: {why})\n"));
    }
    o
}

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

/// NL2SOL's iteration table in a Dakota log: (IT, NF, F = ½‖r‖²) per line.
pub fn nl2sol_iterations(log: &str) -> Vec<(usize, usize, f64)> {
    let mut out = Vec::new();
    let mut in_table = false;
    for l in log.lines() {
        let t: Vec<&str> = l.split_whitespace().collect();
        if t.first() == Some(&"IT") && t.get(1) == Some(&"NF") {
            in_table = true;
            continue;
        }
        if !in_table || t.len() < 3 {
            continue;
        }
        if let (Ok(it), Ok(nf), Ok(f)) = (
            t[0].parse::<usize>(),
            t[1].parse::<usize>(),
            t[2].parse::<f64>(),
        ) {
            out.push((it, nf, f));
        }
    }
    out
}

/// The final blocks of a run log: the `*****` termination banner and the lines from
/// `<<<<< Function evaluation summary` (or the first `<<<<< Best parameters`) to the
/// confidence intervals.
pub fn log_excerpt(log: &str) -> Option<String> {
    let lines: Vec<&str> = log.lines().collect();
    let start = lines
        .iter()
        .rposition(|l| l.starts_with("<<<<< Function evaluation summary"))
        .or_else(|| {
            lines
                .iter()
                .position(|l| l.starts_with("<<<<< Best parameters"))
        })?;
    let mut out = String::new();
    if let Some(b) = lines[..start]
        .iter()
        .rev()
        .find(|l| l.trim_start().starts_with("*****"))
    {
        out.push_str(b.trim());
        out.push('\n');
    }
    for l in &lines[start..] {
        if l.starts_with("<<<<< Iterator") || l.starts_with("<<<<< Environment") {
            break;
        }
        out.push_str(l);
        out.push('\n');
    }
    Some(out.trim_end().to_string() + "\n")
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

    #[test]
    fn nl2sol_table_and_excerpt() {
        let log =
            "   IT   NF     F       RELDF    PRELDF   RELDX   MODEL  STPPAR  D*STEP  NPRELDF\n\
    0    1  0.00360\n\
    1    2  0.00300   1.7e-01  1.8e-01  1.e-01    G    0.0     1.e-01  1.8e-01\n\
blocking fork: x\n\
***** FALSE CONVERGENCE *****\n\
<<<<< Function evaluation summary: 55 total (52 new, 3 duplicate)\n\
<<<<< Best parameters          =\n\
                      1.1e-01 zeta\n\
<<<<< Best evaluation ID: 47\n\
<<<<< Iterator nl2sol completed.\n";
        let it = nl2sol_iterations(log);
        assert_eq!(it, vec![(0, 1, 0.0036), (1, 2, 0.003)]);
        let ex = log_excerpt(log).unwrap();
        assert!(ex.starts_with("***** FALSE CONVERGENCE *****\n<<<<< Function evaluation summary"));
        assert!(ex.contains("Best evaluation ID: 47") && !ex.contains("Iterator"));
    }
}
