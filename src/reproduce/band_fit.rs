//! The multi-frequency copper calibration (`dakota/calibrate_copper_band_nl2sol.in`): the best
//! fit of c_P(f)/c_S(f) to copper's non-dispersive 1.9304 at several frequencies across the
//! source band, for the Dakota NL2SOL run and the built-in run of the same deck; the residual
//! at each frequency at both optima, the 95% confidence intervals, the correlation of the
//! inputs and what the data identify.
//!
//! Pure, like [`super::history`]: the CLI reads the files and passes their text. Per solver the
//! deck's tabular data file and, optionally, the `mlsm calibrate --json` summary (best point,
//! best residual terms, the intervals; the built-in's also has the covariance, from which the
//! correlation and the standard error of ln(ξ/I) follow) and the run log. Dakota 6.24 prints
//! the intervals but not the covariance with the decks' default parser (docs/band-calibration.md),
//! so its correlation is not available; the summary says so.
//!
//! The residual terms are, in order, (c_P(f)/c_S(f) − target)/target at the band frequencies
//! of the deck's base configuration (`[analysis] band_freqs_mhz`), which the CLI passes.

use std::fmt::Write as _;

use serde_json::Value;

use super::history::{bad, run_tabular, Solver, SolverRun, TextFile};
use super::report::fmt_sig;
use super::{NamedFigure, ReportRow, ReproduceError, StudyOutput, Table};
use crate::dakota::deck::parse_deck;
use crate::plot::{Axis, Figure, LegendPosition, LinePlot, Marker, RefLine, Series, PALETTE};

/// Everything the band-fit study reads.
#[derive(Debug, Clone, PartialEq)]
pub struct BandFitInput {
    /// The band deck.
    pub deck: TextFile,
    /// The band frequencies (MHz), in the order of the residual terms.
    pub freqs_mhz: Vec<f64>,
    /// The target ratio (copper's 1.9304).
    pub target_ratio: f64,
    /// I⁰ = m d²/8 (mg·mm²) of the deck's base model, to express I as I/I⁰.
    pub reference_inertia: Option<f64>,
    /// The runs, Dakota first when present.
    pub runs: Vec<SolverRun>,
    /// Why Dakota did not run, when it did not.
    pub dakota_absent: Option<String>,
}

/// One solver's optimum, as read from its files.
#[derive(Debug, Clone, PartialEq)]
pub struct BandOptimum {
    pub solver: Solver,
    /// (descriptor, value) of the best point.
    pub best: Vec<(String, f64)>,
    /// The residual terms at the best point, one per band frequency.
    pub residuals: Vec<f64>,
    /// Evaluations in the tabular file.
    pub tabular_rows: usize,
    pub termination: String,
    /// 95% intervals (descriptor, lower, upper), when the solver gave them.
    pub intervals: Vec<(String, f64, f64)>,
    /// Correlation of the first two inputs, from the covariance, when given.
    pub correlation: Option<f64>,
    /// Standard error of ln(x₀/x₁) from the covariance (delta method), when given.
    pub se_log_ratio: Option<f64>,
}

/// Read one run: the summary's best point and residuals when given, else the tabular row with
/// the smallest ½‖r‖².
pub fn optimum(
    run: &SolverRun,
    descs: &[String],
    n_terms: usize,
) -> Result<BandOptimum, ReproduceError> {
    let tab = run_tabular(run, descs)?;
    if tab.responses.len() != n_terms {
        return Err(bad(
            &run.tabular.name,
            1,
            format!(
                "{} response columns, but the base configuration has {n_terms} band frequencies",
                tab.responses.len()
            ),
        ));
    }
    let best_row = (0..tab.rows.len())
        .min_by(|&a, &b| tab.half_norm_sq(a).total_cmp(&tab.half_norm_sq(b)))
        .ok_or_else(|| bad(&run.tabular.name, 1, "no evaluations"))?;
    let mut o = BandOptimum {
        solver: run.solver,
        best: descs
            .iter()
            .cloned()
            .zip(tab.rows[best_row].1.iter().copied())
            .collect(),
        residuals: tab.rows[best_row].2.clone(),
        tabular_rows: tab.rows.len(),
        termination: String::new(),
        intervals: Vec::new(),
        correlation: None,
        se_log_ratio: None,
    };
    let Some(f) = &run.summary else {
        return Ok(o);
    };
    let v: Value = serde_json::from_str(&f.text)
        .map_err(|e| bad(&f.name, e.line(), format!("not valid JSON: {e}")))?;
    o.termination = v["termination"].as_str().unwrap_or("").to_string();
    let best: Vec<(String, f64)> = v["best_parameters"]
        .as_array()
        .ok_or_else(|| bad(&f.name, 0, "no `best_parameters` array"))?
        .iter()
        .filter_map(|p| Some((p["descriptor"].as_str()?.to_string(), p["value"].as_f64()?)))
        .collect();
    if best.len() == descs.len() {
        o.best = best;
    }
    let terms: Vec<f64> = v["best_residual_terms"]
        .as_array()
        .map(|a| a.iter().filter_map(Value::as_f64).collect())
        .unwrap_or_default();
    if terms.len() == n_terms {
        o.residuals = terms;
    }
    o.intervals = v["confidence_intervals"]
        .as_array()
        .map(|a| {
            a.iter()
                .filter_map(|c| {
                    Some((
                        c["descriptor"].as_str()?.to_string(),
                        c["lower"].as_f64()?,
                        c["upper"].as_f64()?,
                    ))
                })
                .collect()
        })
        .unwrap_or_default();
    if let Some(c) = v["covariance"].as_array() {
        let at = |i: usize, j: usize| c.get(i)?.get(j)?.as_f64();
        if let (Some(a), Some(b), Some(d)) = (at(0, 0), at(0, 1), at(1, 1)) {
            if a > 0.0 && d > 0.0 && o.best.len() >= 2 {
                o.correlation = Some(b / (a * d).sqrt());
                let (x0, x1) = (o.best[0].1, o.best[1].1);
                let var = a / (x0 * x0) + d / (x1 * x1) - 2.0 * b / (x0 * x1);
                o.se_log_ratio = (var >= 0.0).then(|| var.sqrt());
            }
        }
    }
    Ok(o)
}

/// A frequency as an id fragment: 1.5 → `1p5mhz`.
fn f_id(f: f64) -> String {
    format!("{f}mhz").replace('.', "p")
}

/// The band-fit study.
pub fn study(input: &BandFitInput) -> Result<StudyOutput, ReproduceError> {
    let deck =
        parse_deck(&input.deck.text).map_err(|e| bad(&input.deck.name, e.line, e.to_string()))?;
    let descs = deck.variables.descriptors.clone();
    let nf = input.freqs_mhz.len();
    if input.runs.is_empty() || nf == 0 {
        return Err(ReproduceError::Study {
            study: "band_fit".into(),
            message: "no band calibration run (tabular file) or no band frequencies given".into(),
        });
    }
    let t = input.target_ratio;
    let i0 = input.reference_inertia;
    let optima = input
        .runs
        .iter()
        .map(|r| optimum(r, &descs, nf))
        .collect::<Result<Vec<_>, _>>()?;
    let mut out = StudyOutput::default();
    let mut plot = LinePlot::new(
        format!("c_P/c_S at the band optima of {}", input.deck.name),
        Axis::linear("Frequency f (MHz)"),
        Axis::linear("c_P(f)/c_S(f)"),
    )
    .legend(LegendPosition::Auto)
    .ref_line(RefLine::horizontal(t).label(format!("copper {}", fmt_sig(t, 5))));
    let mut csv = String::from("solver,f_mhz,residual,ratio\n");
    let mut md = String::new();
    let _ = writeln!(
        md,
        "Residuals (c_P(f)/c_S(f) − {t})/{t} at f = {} MHz, each from its own Ricker run of centre \
         frequency f (phase velocities on the buried ray), ζ = 0. Deck `{}`.\n",
        input
            .freqs_mhz
            .iter()
            .map(|f| f.to_string())
            .collect::<Vec<_>>()
            .join(", "),
        input.deck.name
    );
    let mut head = String::from("| solver | stop | tabular rows |");
    let mut rule = String::from("|---|---|---|");
    for d in &descs {
        let _ = write!(head, " {} |", if d == "inertia" { "I (mg·mm²)" } else { d });
        rule.push_str("---|");
    }
    for f in &input.freqs_mhz {
        let _ = write!(head, " r({f} MHz) |");
        rule.push_str("---|");
    }
    head.push_str(" ‖r‖ | 95% intervals | correlation |");
    rule.push_str("---|---|---|");
    let _ = writeln!(md, "{head}\n{rule}");
    for (k, o) in optima.iter().enumerate() {
        let sid = o.solver.id();
        let label = match o.solver {
            Solver::Dakota => "Dakota NL2SOL",
            Solver::Builtin => "built-in LM",
        };
        let norm = o.residuals.iter().map(|r| r * r).sum::<f64>().sqrt();
        let pts: Vec<(f64, f64)> = input
            .freqs_mhz
            .iter()
            .zip(&o.residuals)
            .map(|(f, r)| (*f, t * (1.0 + r)))
            .collect();
        plot = plot.series(
            Series::new(label, pts.clone())
                .marker([Marker::Circle, Marker::Square][k % 2])
                .color(PALETTE[k % PALETTE.len()]),
        );
        for ((f, r), (_, ratio)) in input.freqs_mhz.iter().zip(&o.residuals).zip(&pts) {
            let _ = writeln!(csv, "{sid},{f:?},{r:?},{ratio:?}");
            out.rows.push(ReportRow {
                id: format!("calib_bandfit_{sid}_ratio_{}", f_id(*f)),
                quantity: format!(
                    "c_P/c_S at {} MHz at the band optimum ({label}, {})",
                    f, input.deck.name
                ),
                paper: format!("{t} (copper, non-dispersive)"),
                paper_value: Some(t),
                ours: *ratio,
                unit: String::new(),
                tolerance: 1e-9,
                cause: "The lattice's c_P/c_S rises with f towards the lower S branch's cut-off \
                        and stays below √3 = 1.732 well below it, so no (ξ, I) gives copper's \
                        constant ratio across the band; the fit trades the low-frequency misses \
                        against the steep rise near the cut-off."
                    .into(),
            });
        }
        for (d, v) in &o.best {
            let (val, unit, qty) = match (d.as_str(), i0) {
                ("inertia", Some(x)) => (v / x, "I/I⁰", "micro-inertia I/I⁰".to_string()),
                ("xi", _) => (*v, "", "stiffness ratio ξ".to_string()),
                _ => (*v, "", d.clone()),
            };
            out.rows.push(ReportRow {
                cause: format!(
                    "Least squares over the band, not the paper's single-frequency match. \
                     Termination: {}.",
                    if o.termination.is_empty() {
                        "see the log"
                    } else {
                        &o.termination
                    }
                ),
                ..ReportRow::from_run(
                    format!("calib_bandfit_{sid}_{d}"),
                    format!("Band-fit {qty} ({label}, {})", input.deck.name),
                    "—",
                    val,
                    unit,
                )
            });
        }
        out.rows.push(ReportRow::from_run(
            format!("calib_bandfit_{sid}_residual_norm"),
            format!("Band-fit residual norm ‖r‖ ({label}, {})", input.deck.name),
            "not stated",
            norm,
            "",
        ));
        if let Some(c) = o.correlation {
            out.rows.push(ReportRow {
                cause: "From the solver's covariance s²(JᵀJ)⁻¹: near ±1 means the data fix one \
                        combination of the two inputs, not each."
                    .into(),
                ..ReportRow::from_run(
                    format!("calib_bandfit_{sid}_correlation"),
                    format!(
                        "Correlation of {} and {} at the band optimum ({label})",
                        descs[0], descs[1]
                    ),
                    "not stated",
                    c,
                    "",
                )
            });
        }
        let cells: Vec<String> = o
            .best
            .iter()
            .map(|(d, v)| match (d.as_str(), i0) {
                ("inertia", Some(x)) => format!("{} ({} I⁰)", fmt_sig(*v, 4), fmt_sig(v / x, 3)),
                _ => fmt_sig(*v, 4),
            })
            .chain(o.residuals.iter().map(|r| format!("{r:+.3e}")))
            .collect();
        let intervals = if o.intervals.is_empty() {
            "not given".to_string()
        } else {
            o.intervals
                .iter()
                .map(|(d, lo, hi)| format!("{d} [{}, {}]", fmt_sig(*lo, 3), fmt_sig(*hi, 3)))
                .collect::<Vec<_>>()
                .join("; ")
        };
        let corr = o
            .correlation
            .map(|c| format!("{c:.6}"))
            .unwrap_or_else(|| "not given (no covariance)".into());
        let _ = writeln!(
            md,
            "| {label} | {} | {} | {} | {} | {intervals} | {corr} |",
            if o.termination.is_empty() {
                "see the log"
            } else {
                o.termination.trim_matches('*').trim()
            },
            o.tabular_rows,
            cells.join(" | "),
            fmt_sig(norm, 4),
        );
    }
    md.push('\n');
    for o in &optima {
        let label = o.solver.id();
        let (worst_i, worst) = o
            .residuals
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
            .map(|(i, r)| (i, *r))
            .unwrap_or((0, 0.0));
        let _ = writeln!(
            md,
            "- **{label}**: the best band fit misses copper by {:.1}% at {} MHz (largest miss); \
             the ratios are {}.",
            100.0 * worst.abs(),
            input.freqs_mhz[worst_i],
            input
                .freqs_mhz
                .iter()
                .zip(&o.residuals)
                .map(|(f, r)| format!("{} at {} MHz", fmt_sig(t * (1.0 + r), 5), f))
                .collect::<Vec<_>>()
                .join(", ")
        );
        if let (Some(c), Some(se)) = (o.correlation, o.se_log_ratio) {
            let _ = writeln!(
                md,
                "  Correlation of {} and {}: {c:.6}; the standard error of ln({}/{}) is {} \
                 (the combination the data identify, Ω_r² = 3ξKn d²/I), against the \
                 intervals of each input alone above.",
                descs[0],
                descs[1],
                descs[0],
                descs[1],
                fmt_sig(se, 3)
            );
        }
    }
    if let Some(why) = &input.dakota_absent {
        let _ = writeln!(
            md,
            "- Dakota did not run: {why}. Only the built-in fit is shown."
        );
    }
    out.tables.push(Table {
        name: "calib_band_fit".into(),
        csv,
    });
    out.figures.push(NamedFigure {
        name: "calib_band_fit".into(),
        figure: Figure::new(format!(
            "Multi-frequency calibration: c_P/c_S per frequency at the optima of {}",
            input.deck.name
        ))
        .panel(plot),
        width: 900,
        height: 600,
    });
    out.markdown = format!("![calib_band_fit](calib_band_fit.png)\n\n{md}");
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    const DECK: &str = "method\n  nl2sol\nvariables\n  continuous_design = 2\n    descriptors 'xi' 'inertia'\n    initial_point 0.1 0.5\ninterface\n  analysis_drivers = 'mlsm dakota --config band.toml'\n    fork\nresponses\n  calibration_terms = 3\n  numerical_gradients\n  no_hessians\n";
    const TAB: &str =
        "%eval_id interface xi inertia least_sq_term_1 least_sq_term_2 least_sq_term_3\n\
1 NO_ID 0.1 0.5 -0.12 -0.09 -0.001\n\
2 NO_ID 0.035 0.25 -0.105 -0.089 0.003\n\
3 NO_ID 0.01 0.9 1 1 1\n";
    const JSON: &str = r#"{"termination": "***** RELATIVE FUNCTION CONVERGENCE *****",
        "best_parameters": [{"descriptor": "xi", "value": 0.035}, {"descriptor": "inertia", "value": 0.25}],
        "best_residual_terms": [-0.105, -0.089, 0.003],
        "confidence_intervals": [{"descriptor": "xi", "lower": -1.0, "upper": 1.1}],
        "covariance": [[0.04, 0.3], [0.3, 4.0]]}"#;

    fn file(name: &str, text: &str) -> TextFile {
        TextFile {
            name: name.into(),
            text: text.into(),
        }
    }

    fn input(summary: Option<&str>) -> BandFitInput {
        BandFitInput {
            deck: file("band.in", DECK),
            freqs_mhz: vec![1.0, 1.5, 2.0],
            target_ratio: 1.9304,
            reference_inertia: Some(0.04),
            runs: vec![SolverRun {
                solver: Solver::Builtin,
                tabular: file("b.dat", TAB),
                summary: summary.map(|s| file("b.json", s)),
                log: None,
            }],
            dakota_absent: Some("not installed".into()),
        }
    }

    #[test]
    fn rows_ratios_and_correlation_come_from_the_files() {
        let out = study(&input(Some(JSON))).unwrap();
        let row = |id: &str| {
            out.rows
                .iter()
                .find(|r| r.id == id)
                .unwrap_or_else(|| panic!("{id}"))
        };
        let r = row("calib_bandfit_builtin_ratio_1p5mhz");
        assert!((r.ours - 1.9304 * (1.0 - 0.089)).abs() < 1e-12);
        assert!((row("calib_bandfit_builtin_inertia").ours - 0.25 / 0.04).abs() < 1e-12);
        let norm = (0.105f64.powi(2) + 0.089f64.powi(2) + 0.003f64.powi(2)).sqrt();
        assert!((row("calib_bandfit_builtin_residual_norm").ours - norm).abs() < 1e-12);
        assert!(
            (row("calib_bandfit_builtin_correlation").ours - 0.3 / (0.04f64 * 4.0).sqrt()).abs()
                < 1e-12
        );
        assert!(out.rows.iter().all(|r| r.id.starts_with("calib_bandfit_")));
        assert!(
            out.markdown.contains("misses copper by 10.5% at 1 MHz"),
            "{}",
            out.markdown
        );
        assert!(out.markdown.contains("Dakota did not run: not installed"));
        assert_eq!(out.tables[0].csv.lines().count(), 4);
        // ln(ξ/I): var = C00/ξ² + C11/I² − 2 C01/(ξ I).
        let o = optimum(
            &input(Some(JSON)).runs[0],
            &["xi".into(), "inertia".into()],
            3,
        )
        .unwrap();
        let var = 0.04 / 0.035f64.powi(2) + 4.0 / 0.0625 - 2.0 * 0.3 / (0.035 * 0.25);
        assert!((o.se_log_ratio.unwrap() - var.sqrt()).abs() < 1e-12);
        assert_eq!(o.intervals, vec![("xi".to_string(), -1.0, 1.1)]);
    }

    #[test]
    fn without_a_summary_the_best_tabular_row_is_the_optimum() {
        let o = optimum(&input(None).runs[0], &["xi".into(), "inertia".into()], 3).unwrap();
        assert_eq!(o.best, vec![("xi".into(), 0.035), ("inertia".into(), 0.25)]);
        assert_eq!(o.residuals, vec![-0.105, -0.089, 0.003]);
        assert_eq!(o.correlation, None);
    }

    #[test]
    fn a_wrong_number_of_terms_names_the_file() {
        let mut i = input(None);
        i.freqs_mhz = vec![1.0, 2.0];
        let e = study(&i).unwrap_err().to_string();
        assert!(
            e.contains("b.dat") && e.contains("2 band frequencies"),
            "{e}"
        );
    }
}
