//! # calibrate — `mlsm calibrate`: a drop-in for Dakota's NL2SOL and parameter studies
//!
//! Parameter-study decks (`list_`, `vector_`, `centered_`, `multidim_parameter_study`) run
//! their points in Dakota's order through the same evaluation machinery ([`run_study`],
//! docs/dakota-protocol.md §6); every completed evaluation can be journaled and served again
//! ([`restart`], §7).
//!
//! A deck ([`dakota::deck`](crate::dakota::deck)) becomes a bounded least-squares problem
//! ([`Calibration`]) that [`optim`](crate::optim)'s trust-region Levenberg–Marquardt solves,
//! each evaluation running the deck's analysis driver **exactly as Dakota 6.24's fork
//! interface does** ([`runner`], docs/dakota-protocol.md §1–§3): a standard-format parameters file (ASV 1
//! for every function, DVV = all continuous variables, eval ids from 1, the deck's
//! `analysis_components` split between the drivers, `0 metadata`), the driver exec'd without
//! a shell with the two file
//! names appended, the results read by Dakota's rules, and `failure_capture`
//! ([`problem`]). When the driver is this very `mlsm dakota`, it is evaluated in-process
//! through [`Driver`](crate::driver::Driver) with the same text pipeline, so the numbers are
//! those of a forked run.
//!
//! ## Residuals (Dakota's `LeastSq` transformations)
//! Without calibration data the driver returns the residuals. With a `calibration_data_file`
//! it returns the raw model responses `y`, and for experiment `e`, term `t`:
//! `r = √w_t (y_t − d_{e,t}) / σ_{e,t} / s_t`, with `σ² ` the experiment variance
//! (`experiment_variance_type 'scalar'`; 1 otherwise), `w` the `weights` (Dakota: "weights
//! multiply the squared residuals", i.e. `Σ w r²`) and `s` the `primary_scales` under method
//! `scaling`. Verified against Dakota 6.24 runs: two experiments with scalar variances and
//! weights 1 1 1 4 (tabular values reproduced to its 10 printed digits) and docs/dakota-protocol.md §4
//! (k03–k08). See [`ResidualTransform`].
//!
//! ## Settings
//! NL2SOL keywords map onto [`optim::Settings`](crate::optim::Settings) with the values Dakota
//! hands NL2SOL when a keyword is absent ([`solver_settings`]).
//!
//! ## Restart after false convergence
//! When the solver stops with false convergence (no acceptable step although no convergence
//! test holds: typically noise in the responses, e.g. arrival picks quantised by the time step)
//! after having made progress, [`solve`] restarts it from the best point with a fresh Jacobian
//! and trust region, within what is left of `max_iterations` and `max_function_evaluations`
//! (the evaluation cache makes the restart point free), provided the run removed more than
//! `convergence_tolerance` of its starting cost. On the CI copper deck this takes the residual norm from 0.0739 (one run) to
//! 0.0601, below Dakota NL2SOL's 0.0624; on smooth problems false convergence is rare and a
//! restart costs one Jacobian.
//!
//! ## Layers
//! * pure: [`setup`] (deck → problem), [`problem`] (evaluation ids, cache, failure capture,
//!   history), [`command`] (driver-string splitting); the summary, Dakota-style blocks and
//!   tabular file, written and read, are [`crate::dakota::output`]'s;
//! * I/O: [`runner`] (processes, files, work directories; the in-process driver). The CLI
//!   (`cli::calibrate`) reads the deck and data files, picks the solver and writes outputs.

pub mod command;
mod error;
pub mod problem;
pub mod restart;
pub mod runner;
pub mod setup;

pub use crate::dakota::output::log::{dakota_blocks, parse_dakota_output};
pub use crate::dakota::output::tabular::{tabular, TabularRow};
pub use crate::dakota::output::{Counts, Interval, Iterate, Named, Summary};
pub use command::{split_driver, CommandError};
pub use error::CalibrateError;
pub use problem::{
    build_evaluation, interpret_results, Abort, DriverOutcome, EvalEvent, Evaluator, HistoryEntry,
    Problem, ProblemLog, Request, Restart, RestartSink, RunCounts,
};
pub use runner::{in_process_config, ForkEvaluator, ForkSettings, InProcessEvaluator};
pub use setup::{keyword_line, solver_settings, Calibration, ResidualTransform};

use crate::dakota::deck::CalibrationDeck;
use crate::optim::{
    IterationRecord, Observer, Report, Settings, Solver, Statistics, StatisticsUnavailable,
    Termination,
};

/// The outcome of [`solve`]: the solver's report, the evaluation log and the iterates.
#[derive(Debug, Clone, PartialEq)]
pub struct Solved {
    /// The solver's report.
    pub report: Report,
    /// Evaluation counts and history.
    pub log: ProblemLog,
    /// The initial point and every accepted step.
    pub iterates: Vec<Iterate>,
}

/// The error for a study that was aborted, naming the deck line of `failure_capture` (a
/// captured failure) or of `analysis_drivers` (a driver that could not be run or read).
pub fn abort_error(a: &Abort, deck_text: &str) -> CalibrateError {
    let line = match a.keyword {
        "failure_capture" => {
            let l = keyword_line(deck_text, &["failure_capture"]);
            if l == 0 {
                keyword_line(deck_text, &["analysis_drivers", "analysis_driver"])
            } else {
                l
            }
        }
        _ => keyword_line(deck_text, &["analysis_drivers", "analysis_driver"]),
    };
    CalibrateError::Aborted {
        line,
        keyword: if a.keyword == "restart" {
            "analysis_drivers".to_string()
        } else {
            a.keyword.to_string()
        },
        eval_id: a.eval_id,
        message: a.message.clone(),
    }
}

/// Run a parameter study: every point of `study` in Dakota's order through `evaluator`, with
/// the deck's `failure_capture`, evaluation cache and restart journal, `chunk` points at a
/// time (1 when synchronous, `evaluation_concurrency` when asynchronous). Stops at an abort;
/// the log then holds the evaluations before it and [`ProblemLog::abort`] the reason.
pub fn run_study<E: Evaluator + ?Sized>(
    cal: &Calibration,
    deck: &CalibrationDeck,
    study: &crate::dakota::deck::ParameterStudy,
    chunk: usize,
    evaluator: &E,
    on_event: &(dyn Fn(&EvalEvent) + Sync),
    restart: Restart<'_>,
) -> ProblemLog {
    let problem = Problem::for_deck(cal, deck, evaluator, on_event, restart);
    for group in study.points(&deck.variables).chunks(chunk.max(1)) {
        problem.evaluate_points(group);
        if problem.aborted().is_some() {
            break;
        }
    }
    problem.finish()
}

/// Solve the calibration, running `evaluator` for every evaluation with the deck's
/// `failure_capture`, evaluation cache and restart journal; `progress` sees every iterate,
/// `on_event` every evaluation. An abort (driver failure, captured failure under `abort`, …)
/// stops the solve early and is left in the log ([`ProblemLog::abort`], see [`abort_error`]),
/// so that the caller can still write what was evaluated.
pub fn solve<E: Evaluator + ?Sized>(
    cal: &Calibration,
    deck: &CalibrationDeck,
    deck_text: &str,
    evaluator: &E,
    progress: &mut dyn FnMut(&IterationRecord<'_>),
    on_event: &(dyn Fn(&EvalEvent) + Sync),
    restart: Restart<'_>,
) -> Result<Solved, CalibrateError> {
    let bad_settings = |e: crate::optim::OptimError| CalibrateError::BadValue {
        line: 0,
        keyword: "method".into(),
        message: e.to_string(),
    };
    Solver::new(cal.settings.clone()).map_err(bad_settings)?;
    let problem = Problem::for_deck(cal, deck, evaluator, on_event, restart);
    let mut iterates: Vec<Iterate> = Vec::new();
    let mut start = cal.initial_point.clone();
    let (mut used_iterations, mut used_evaluations) = (0usize, 0usize);
    // Restarts after false convergence (module docs): each restart begins at the best point
    // with a fresh Jacobian and trust region, within what is left of the limits.
    let report = loop {
        let settings = Settings {
            max_iterations: cal.settings.max_iterations.saturating_sub(used_iterations),
            max_function_evaluations: cal
                .settings
                .max_function_evaluations
                .saturating_sub(used_evaluations)
                .max(1),
            ..cal.settings.clone()
        };
        let solver = Solver::new(settings).map_err(bad_settings)?;
        let offset = used_iterations;
        let mut run_start_cost = None;
        let mut obs = |r: &IterationRecord<'_>| {
            if r.iteration == 0 {
                run_start_cost = Some(r.cost);
            }
            if offset > 0 && r.iteration == 0 {
                return; // the restart point is the previous run's last iterate
            }
            let shifted = IterationRecord {
                iteration: r.iteration + offset,
                ..r.clone()
            };
            iterates.push(Iterate {
                iteration: shifted.iteration,
                x: r.x.to_vec(),
                half_norm_squared: r.cost,
            });
            progress(&shifted);
        };
        let report = solver
            .minimize(&problem, &start, &cal.bounds, &mut obs as &mut dyn Observer)
            .map_err(|e| CalibrateError::BadValue {
                line: keyword_line(deck_text, &["initial_point", "variables"]),
                keyword: "variables".into(),
                message: e.to_string(),
            })?;
        used_iterations += report.iterations;
        used_evaluations += report.evaluations.function;
        // Progress of this run, relative to its starting cost: a restart is worth it only when
        // the run removed more than the requested relative-function tolerance.
        let progressed = match (run_start_cost, report.cost) {
            (Some(c0), Some(c1)) if c0 > 0.0 => (c0 - c1) / c0 > cal.settings.convergence_tolerance,
            _ => false,
        };
        let restart = report.termination == Termination::FalseConvergence
            && report.iterations > 0
            && progressed
            && used_iterations < cal.settings.max_iterations
            && used_evaluations < cal.settings.max_function_evaluations
            && problem.aborted().is_none();
        if !restart {
            break Report {
                iterations: used_iterations,
                ..report
            };
        }
        start = report.x.clone();
    };
    let log = problem.finish();
    Ok(Solved {
        report,
        log,
        iterates,
    })
}

fn unavailable_text(u: &StatisticsUnavailable) -> String {
    match u {
        StatisticsUnavailable::NotRequested => "not requested".into(),
        StatisticsUnavailable::NoResiduals => "no residuals at the solution".into(),
        StatisticsUnavailable::TooFewResiduals { m, n } => {
            format!("{m} residuals for {n} parameters: no degrees of freedom")
        }
        StatisticsUnavailable::RankDeficient { rank, n } => format!(
            "the Jacobian has numerical rank {rank} < {n}: some parameter combinations are not \
             determined by the data"
        ),
        StatisticsUnavailable::JacobianFailed { message } => {
            format!("the Jacobian at the solution could not be formed: {message}")
        }
        StatisticsUnavailable::NotFinite => "non-finite numbers".into(),
    }
}

/// The end-of-run [`Summary`] of a built-in solve.
pub fn summarize(cal: &Calibration, solved: &Solved) -> Summary {
    let Solved {
        report,
        log,
        iterates,
    } = solved;
    let found = log.lookup(&report.x);
    let (terms, model) = match found {
        Some((_, raw)) => (
            cal.transform.as_posed(raw),
            cal.transform.has_data().then(|| raw.to_vec()),
        ),
        None => (report.residuals.clone().unwrap_or_default(), None),
    };
    let (intervals, unavailable, se, cov) = match &report.statistics {
        Statistics::Available(st) => (
            cal.descriptors
                .iter()
                .zip(&st.confidence_intervals)
                .map(|(d, ci)| Interval {
                    descriptor: d.clone(),
                    lower: ci[0],
                    upper: ci[1],
                })
                .collect(),
            None,
            Some(st.standard_errors.clone()),
            Some(st.covariance.clone()),
        ),
        Statistics::Unavailable(u) => (Vec::new(), Some(unavailable_text(u)), None, None),
    };
    Summary {
        solver: "builtin".into(),
        termination: report.termination.nl2sol_message().to_string(),
        converged: report.termination.is_converged(),
        best_parameters: cal
            .descriptors
            .iter()
            .zip(&report.x)
            .map(|(d, v)| Named {
                descriptor: d.clone(),
                value: *v,
            })
            .collect(),
        best_model_responses: model,
        best_residual_terms: terms,
        best_residual_norm: report.residual_norm.unwrap_or(f64::NAN),
        half_norm_squared: report.cost.unwrap_or(f64::NAN),
        best_evaluation_id: found.map(|(id, _)| id),
        confidence_intervals: intervals,
        confidence_intervals_unavailable: unavailable,
        standard_errors: se,
        covariance: cov,
        evaluations: Counts {
            total: log.counts.total,
            new: log.counts.new,
            duplicate: log.counts.duplicate,
        },
        iterations: Some(report.iterations),
        iterates: iterates.clone(),
    }
}

/// Response column names of the tabular file: the term descriptors, with `_e` per experiment
/// when the deck has calibration data (as Dakota 6.24 labels them).
pub fn tabular_response_names(cal: &Calibration) -> Vec<String> {
    if !cal.transform.has_data() {
        return cal.term_descriptors.clone();
    }
    (1..=cal.transform.n_experiments())
        .flat_map(|e| cal.term_descriptors.iter().map(move |d| format!("{d}_{e}")))
        .collect()
}

/// The tabular rows of a built-in solve: the solver-level evaluations that gave residuals.
pub fn tabular_rows(log: &ProblemLog) -> Vec<TabularRow> {
    log.history
        .iter()
        .filter_map(|h| {
            h.residuals.as_ref().map(|r| TabularRow {
                x: h.x.clone(),
                responses: r.clone(),
            })
        })
        .collect()
}
