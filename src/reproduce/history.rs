//! The calibration history (the analogue of the paper's Fig. 12): the objective and the
//! parameters (ζ, ξ, I) of the copper calibration against the evaluation number, for the Dakota
//! NL2SOL run and the built-in run of the same deck; the identified inputs against Table 2's.
//!
//! Pure: the CLI reads the files and passes their text. Inputs per solver:
//! - the deck's `tabular_data_file` (Dakota's annotated format: `%eval_id interface <vars>
//!   <responses>`, one row per evaluation the solver asked for; the built-in solver writes the
//!   same layout; both are read and written by [`crate::dakota::output`]);
//! - optionally the `mlsm calibrate --json` summary (best point, residual norm, termination);
//! - optionally the run log (stdout), from which the final `<<<<< Best …` blocks and, for
//!   Dakota, NL2SOL's own iteration table (`IT NF F …`) are read.
//!
//! The objective plotted is NL2SOL's ½‖r‖² of each evaluation's residual columns (as the
//! solver saw them: weights and variances already applied, per Dakota's tabular data).

use std::fmt::Write as _;

use serde_json::Value;

use super::{NamedFigure, ReportRow, ReproduceError, StudyOutput, Table};
use crate::dakota::deck::parse_deck;
use crate::dakota::output::log::{log_excerpt, nl2sol_iterations};
use crate::dakota::output::tabular::{read_tabular, Tabular};
use crate::plot::{Axis, Figure, LegendPosition, LinePlot, Marker, Series, PALETTE};

/// Which solver produced a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Solver {
    /// The real Dakota (NL2SOL).
    Dakota,
    /// `mlsm calibrate --solver builtin` (bounded Levenberg–Marquardt).
    Builtin,
}

impl Solver {
    /// `dakota` or `builtin`.
    pub fn id(self) -> &'static str {
        match self {
            Solver::Dakota => "dakota",
            Solver::Builtin => "builtin",
        }
    }

    fn label(self) -> &'static str {
        match self {
            Solver::Dakota => "Dakota NL2SOL",
            Solver::Builtin => "built-in LM",
        }
    }
}

/// A named text input (file name for messages, contents).
#[derive(Debug, Clone, PartialEq)]
pub struct TextFile {
    pub name: String,
    pub text: String,
}

/// One solver's run of the deck.
#[derive(Debug, Clone, PartialEq)]
pub struct SolverRun {
    pub solver: Solver,
    /// The tabular data file.
    pub tabular: TextFile,
    /// `mlsm calibrate --json` output.
    pub summary: Option<TextFile>,
    /// The run's stdout.
    pub log: Option<TextFile>,
}

/// Everything the history study reads.
#[derive(Debug, Clone, PartialEq)]
pub struct HistoryInput {
    /// The deck.
    pub deck: TextFile,
    /// I⁰ = m d²/8 (mg·mm²) of the deck's base model, to express I as I/I⁰.
    pub reference_inertia: Option<f64>,
    /// The runs, Dakota first when present.
    pub runs: Vec<SolverRun>,
    /// Why Dakota did not run, when it did not.
    pub dakota_absent: Option<String>,
    /// The deck's base configuration (its driver's `--config` file), when found: the
    /// calibrated-lattice study ([`super::calib_band`]) applies the best points to it.
    pub base_config: Option<TextFile>,
}

/// A bad input file's error (also the band-fit study's).
pub(super) fn bad(file: &str, line: usize, message: impl Into<String>) -> ReproduceError {
    ReproduceError::Input {
        file: file.to_string(),
        line,
        message: message.into(),
    }
}

/// Parse Dakota's annotated tabular format ([`read_tabular`]); errors name the file `name`.
pub fn parse_tabular(name: &str, text: &str, n_vars: usize) -> Result<Tabular, ReproduceError> {
    read_tabular(text, n_vars).map_err(|e| bad(name, e.line, e.message))
}

/// A run's tabular file, parsed, with its variable columns checked against the deck's
/// descriptors (also the band-fit study's).
pub(super) fn run_tabular(run: &SolverRun, descs: &[String]) -> Result<Tabular, ReproduceError> {
    let tab = parse_tabular(&run.tabular.name, &run.tabular.text, descs.len())?;
    if tab.variables != descs {
        return Err(bad(
            &run.tabular.name,
            1,
            format!(
                "variable columns {:?} differ from the deck's {:?}",
                tab.variables, descs
            ),
        ));
    }
    Ok(tab)
}

/// What a summary JSON says.
#[derive(Debug, Clone, PartialEq, Default)]
pub(super) struct SummaryInfo {
    termination: String,
    /// The best point as (descriptor, value).
    pub(super) best: Vec<(String, f64)>,
    norm: Option<f64>,
    evaluations: Option<usize>,
}

pub(super) fn parse_summary(f: &TextFile) -> Result<SummaryInfo, ReproduceError> {
    let v: Value = serde_json::from_str(&f.text)
        .map_err(|e| bad(&f.name, e.line(), format!("not valid JSON: {e}")))?;
    let best = v["best_parameters"]
        .as_array()
        .ok_or_else(|| bad(&f.name, 0, "no `best_parameters` array"))?
        .iter()
        .filter_map(|p| Some((p["descriptor"].as_str()?.to_string(), p["value"].as_f64()?)))
        .collect();
    Ok(SummaryInfo {
        termination: v["termination"].as_str().unwrap_or("").to_string(),
        best,
        norm: v["best_residual_norm"].as_f64(),
        evaluations: v["evaluations"]["total"].as_u64().map(|n| n as usize),
    })
}

/// The paper's identified value of a deck descriptor (Table 2), as (text, value, unit).
fn paper_value(desc: &str, i0: Option<f64>) -> Option<(&'static str, f64)> {
    match desc {
        "zeta" => Some(("0.12", 0.12)),
        "xi" => Some(("0.2", 0.2)),
        // Table 2's I = 0.04 mg·mm² is 1.006·I⁰ at d = 0.08 mm (m = 49.72 mg).
        "inertia" if i0.is_some() => {
            Some(("0.04 mg·mm² = 1.006·I⁰", 0.04 / (49.72 * 0.0064 / 8.0)))
        }
        _ => None,
    }
}

/// The calibration history study.
pub fn study(input: &HistoryInput) -> Result<StudyOutput, ReproduceError> {
    let deck =
        parse_deck(&input.deck.text).map_err(|e| bad(&input.deck.name, e.line, e.to_string()))?;
    let descs = deck.variables.descriptors.clone();
    let nv = descs.len();
    let i0 = input.reference_inertia;
    let mut out = StudyOutput::default();
    let mut md = String::new();
    if input.runs.is_empty() {
        return Err(ReproduceError::Study {
            study: "calibration_history".into(),
            message: "no calibration run was given (pass a tabular file)".into(),
        });
    }
    // Panels: objective, then one per variable.
    let mut obj = LinePlot::new(
        "(a) objective ½‖r‖² per evaluation",
        Axis::linear("Evaluation"),
        Axis::log10("½‖r‖²"),
    )
    .legend(LegendPosition::UpperRight);
    let mut var_plots: Vec<LinePlot> = descs
        .iter()
        .enumerate()
        .map(|(k, d)| {
            let (label, unit) = match (d.as_str(), i0) {
                ("inertia", Some(_)) => ("I/I⁰".to_string(), ""),
                ("zeta", _) => ("ζ".to_string(), ""),
                ("xi", _) => ("ξ = Ks/Kn".to_string(), ""),
                _ => (d.clone(), ""),
            };
            LinePlot::new(
                format!(
                    "({}) {label} per evaluation",
                    ["b", "c", "d", "e", "f", "g"][k.min(5)]
                ),
                Axis::linear("Evaluation"),
                Axis::linear(format!("{label}{unit}")),
            )
            .legend(LegendPosition::Auto)
        })
        .collect();
    let mut table_rows = Vec::new();
    for (ri, run) in input.runs.iter().enumerate() {
        let tab = run_tabular(run, &descs)?;
        let color = PALETTE[ri % PALETTE.len()];
        let marker = [Marker::Circle, Marker::Square][ri % 2];
        let label = run.solver.label();
        let objective: Vec<(f64, f64)> = (0..tab.rows.len())
            .map(|i| (tab.rows[i].0 as f64, tab.half_norm_sq(i)))
            .filter(|p| p.1 > 0.0)
            .collect();
        obj = obj.series(Series::new(label, objective).marker(marker).color(color));
        if let Some(log) = &run.log {
            let its = nl2sol_iterations(&log.text);
            if !its.is_empty() {
                obj = obj.series(
                    Series::new(
                        format!("{label}: iterations (NF, F)"),
                        its.iter()
                            .filter(|p| p.2 > 0.0)
                            .map(|p| (p.1 as f64, p.2))
                            .collect(),
                    )
                    .line(crate::plot::LineStyle::Dashed)
                    .marker(Marker::Triangle)
                    .color(PALETTE[(ri + 2) % PALETTE.len()]),
                );
            }
        }
        for (k, d) in descs.iter().enumerate() {
            let scale = if d == "inertia" {
                i0.map(|x| 1.0 / x).unwrap_or(1.0)
            } else {
                1.0
            };
            let pts = tab
                .rows
                .iter()
                .map(|r| (r.0 as f64, r.1[k] * scale))
                .collect();
            let p = std::mem::replace(
                &mut var_plots[k],
                LinePlot::new("", Axis::linear(""), Axis::linear("")),
            );
            var_plots[k] = p.series(Series::new(label, pts).marker(marker).color(color));
        }
        for (i, r) in tab.rows.iter().enumerate() {
            let mut v = vec![ri as f64, r.0 as f64];
            v.extend(&r.1);
            v.push(tab.half_norm_sq(i));
            table_rows.push(v);
        }
        // Best point: the summary when given, else the tabular row with the smallest objective.
        let summary = run.summary.as_ref().map(parse_summary).transpose()?;
        let best_row = (0..tab.rows.len())
            .min_by(|&a, &b| tab.half_norm_sq(a).total_cmp(&tab.half_norm_sq(b)))
            .unwrap_or(0);
        let best: Vec<(String, f64)> = match &summary {
            Some(s) if s.best.len() == nv => s.best.clone(),
            _ => descs
                .iter()
                .cloned()
                .zip(tab.rows[best_row].1.iter().copied())
                .collect(),
        };
        let norm = summary
            .as_ref()
            .and_then(|s| s.norm)
            .unwrap_or_else(|| (2.0 * tab.half_norm_sq(best_row)).sqrt());
        let sid = run.solver.id();
        for (d, v) in &best {
            let (val, unit, qty) = match (d.as_str(), i0) {
                ("inertia", Some(x)) => (v / x, "I/I⁰", "micro-inertia I/I⁰".to_string()),
                ("zeta", _) => (*v, "", "damping ζ".to_string()),
                ("xi", _) => (*v, "", "stiffness ratio ξ".to_string()),
                _ => (*v, "", d.clone()),
            };
            let (ptxt, pval) = match paper_value(d, i0) {
                Some((t, v)) => (t.to_string(), Some(v)),
                None => ("—".to_string(), None),
            };
            out.rows.push(ReportRow {
                id: format!("calib_{sid}_{d}"),
                quantity: format!("Identified {qty} ({}, {})", label, input.deck.name),
                paper: ptxt,
                paper_value: pval,
                ours: val,
                unit: unit.to_string(),
                tolerance: 1e-9,
                cause: format!(
                    "The deck's model differs from Table 2's in size and source (see the deck and \
                     its base configuration); Table 2's I = 0.04 mg·mm² is the disc value I⁰, so the \
                     paper's identification did not move I. Inputs are identified for c_P/c_S = \
                     1.9304, which the lattice reaches only near its rotational resonance \
                     (Sec. 3.5 rows). Termination: {}.",
                    summary.as_ref().map(|s| s.termination.as_str()).filter(|t| !t.is_empty()).unwrap_or("see the log")
                ),
            });
        }
        out.rows.push(ReportRow::from_run(
            format!("calib_{sid}_residual_norm"),
            format!(
                "Final residual norm ‖r‖ of Eq. 78 ({label}, {})",
                input.deck.name
            ),
            "not stated",
            norm,
            "",
        ));
        let _ = writeln!(
            md,
            "- **{label}**: {} evaluations in the tabular file{}; best {}; ‖r‖ = {}; {}.",
            tab.rows.len(),
            summary
                .as_ref()
                .and_then(|s| s.evaluations)
                .map(|n| format!(" ({n} including finite differences and duplicates)"))
                .unwrap_or_default(),
            best.iter()
                .map(|(d, v)| format!("{d} = {}", super::report::fmt_sig(*v, 5)))
                .collect::<Vec<_>>()
                .join(", "),
            super::report::fmt_sig(norm, 4),
            summary
                .as_ref()
                .map(|s| s.termination.clone())
                .filter(|t| !t.is_empty())
                .unwrap_or_else(|| "termination in the log".into())
        );
        if let Some(log) = &run.log {
            if let Some(ex) = log_excerpt(&log.text) {
                let _ = writeln!(
                    md,
                    "\n  Run log excerpt ({}):\n\n```text\n{}```\n",
                    log.name, ex
                );
            }
        }
    }
    if let Some(why) = &input.dakota_absent {
        let _ = writeln!(
            md,
            "- Dakota did not run: {why}. Only the built-in solver's history is shown."
        );
    }
    let mut fig = Figure::new(format!(
        "Calibration history (analogue of Fig. 12): {} with Dakota NL2SOL and the built-in solver",
        input.deck.name
    ))
    .rows(2)
    .panel(obj);
    for p in var_plots {
        fig = fig.panel(p);
    }
    out.figures.push(NamedFigure {
        name: "fig12_calibration_history".into(),
        figure: fig,
        width: 1400,
        height: 1000,
    });
    let mut header = vec!["solver_index".to_string(), "eval_id".to_string()];
    header.extend(descs.iter().cloned());
    header.push("half_norm_sq".into());
    let mut csv_text = header.join(",") + "\n";
    for r in &table_rows {
        let cells: Vec<String> = r.iter().map(|v| format!("{v:?}")).collect();
        csv_text.push_str(&cells.join(","));
        csv_text.push('\n');
    }
    out.tables.push(Table {
        name: "fig12_calibration_history".into(),
        csv: csv_text,
    });
    let solvers: Vec<String> = input
        .runs
        .iter()
        .enumerate()
        .map(|(i, r)| format!("{} = {}", i, r.solver.id()))
        .collect();
    out.markdown = format!(
        "![fig12_calibration_history](fig12_calibration_history.png)\n\nDeck `{}`; solver_index in \
         the CSV: {}. I is shown as I/I⁰{}.\n\n{md}",
        input.deck.name,
        solvers.join(", "),
        i0.map(|x| format!(" with I⁰ = {} mg·mm²", super::report::fmt_sig(x, 4)))
            .unwrap_or_else(|| " (I⁰ unknown: absolute I)".into()),
    );
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    const TAB: &str = "%eval_id interface zeta           xi             inertia        least_sq_term_1 least_sq_term_2 \n\
1        NO_ID      0.12           0.2            0.3107         -0.03824081915 -0.03268835579 \n\
2        NO_ID      0.1125578413   0.1976609053   0.3844659922   -0.03815936796 -0.03016850012 \n";

    #[test]
    fn tabular_parses_dakota_layout() {
        let t = parse_tabular("x.dat", TAB, 3).unwrap();
        assert_eq!(t.variables, ["zeta", "xi", "inertia"]);
        assert_eq!(t.responses.len(), 2);
        assert_eq!(t.rows.len(), 2);
        assert_eq!(t.rows[1].0, 2);
        let h = 0.5 * (0.03824081915f64.powi(2) + 0.03268835579f64.powi(2));
        assert!((t.half_norm_sq(0) - h).abs() < 1e-15);
    }

    #[test]
    fn tabular_errors_name_file_and_line() {
        let e = parse_tabular("x.dat", "1 NO_ID 0.1\n", 3)
            .unwrap_err()
            .to_string();
        assert!(e.contains("x.dat") && e.contains("line 1"), "{e}");
        let broken = TAB.replace("0.1976609053", "abc");
        let e = parse_tabular("y.dat", &broken, 3).unwrap_err().to_string();
        assert!(
            e.contains("y.dat") && e.contains("line 3") && e.contains("abc"),
            "{e}"
        );
    }
}
