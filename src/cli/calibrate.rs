//! `mlsm calibrate [DECK.in] [--solver auto|builtin|dakota] [--json FILE] [--write-restart
//! FILE] [--read-restart FILE]` (alias `mlsm study`).
//!
//! Parameter-study decks run the same way; the built-in fallback journals every completed
//! evaluation (default `mlsm.rst.jsonl` in the deck's directory) and `--read-restart` serves
//! journaled evaluations (docs/dakota-protocol.md §7). The real Dakota is `$DAKOTA` when set.
//!
//! Runs a Dakota NL2SOL calibration deck in the deck's directory (decks are run from their
//! directory, so relative file names in them resolve there), with the real Dakota when one is
//! found (`dakota` on `PATH`, else `.venv/bin/dakota` at the repository root) or with the
//! built-in solver (`crate::calibrate`). With no deck it runs
//! `dakota/calibrate_copper_nl2sol.in`, looked up from the current directory and then from the
//! repository the executable belongs to. Either way the directory of this executable is put on
//! `PATH`, so a deck's `mlsm dakota` is this `mlsm`.
//!
//! Stderr says which solver runs and why, then one line per iteration (built-in). Stdout gets
//! Dakota's final blocks (Dakota prints its own). `--json FILE` holds the same data
//! (`calibrate::Summary`), written atomically; the deck's `tabular_data` file is written like
//! Dakota's.

use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use anyhow::{bail, Context, Result};
use clap::{Args, ValueEnum};

use super::{emit, InputError, ThreadArgs};
use crate::calibrate::restart::{header_line, parse_journal, Header, Served};
use crate::calibrate::runner::RestartWriter;
use crate::calibrate::{
    abort_error, dakota_blocks, in_process_config, parse_dakota_output, run_study, solve,
    summarize, tabular, tabular_response_names, tabular_rows, CalibrateError, Calibration,
    EvalEvent, Evaluator, ForkEvaluator, ForkSettings, InProcessEvaluator, ProblemLog, Restart,
    RestartSink,
};
use crate::dakota::deck::{parse_deck, CalibrationDeck};
use crate::dakota::output::c_sci;
use crate::driver::Driver;
use crate::io::write_atomic;

/// The deck run when none is given.
pub const DEFAULT_DECK: &str = "dakota/calibrate_copper_nl2sol.in";

/// Which solver runs the deck.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum SolverChoice {
    /// The real Dakota when found, else the built-in solver.
    Auto,
    /// The built-in bounded Levenberg–Marquardt.
    Builtin,
    /// The real Dakota (an error when it is not found).
    Dakota,
}

#[derive(Args, Debug)]
pub struct CalibrateArgs {
    /// Dakota input deck (NL2SOL calibration). Default: dakota/calibrate_copper_nl2sol.in,
    /// looked up from the current directory, then from the executable's repository.
    #[arg(value_name = "DECK.in")]
    pub deck: Option<PathBuf>,
    /// Solver: `auto` runs the real Dakota when found (PATH, then .venv/bin at the repository
    /// root) and the built-in solver otherwise.
    #[arg(long, value_enum, default_value = "auto")]
    pub solver: SolverChoice,
    /// Also write the final results (best parameters, residuals, confidence intervals,
    /// evaluation counts) as JSON to FILE (atomic write).
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// Built-in solver: always fork the analysis driver, even when it is `mlsm dakota` (which
    /// is otherwise evaluated in-process, with the same numbers).
    #[arg(long)]
    pub fork: bool,
    /// No per-iteration progress on stderr.
    #[arg(long, short)]
    pub quiet: bool,
    /// Built-in fallback: journal every completed evaluation to FILE (Dakota's
    /// -write_restart; default mlsm.rst.jsonl in the deck's directory, none with the deck's
    /// `deactivate restart_file`). An existing file is replaced, unless it is the
    /// --read-restart file, which is continued.
    #[arg(long, value_name = "FILE")]
    pub write_restart: Option<PathBuf>,
    /// Built-in fallback: serve every evaluation journaled in FILE (by an earlier run,
    /// possibly killed) instead of running the driver (Dakota's -read_restart).
    #[arg(long, value_name = "FILE")]
    pub read_restart: Option<PathBuf>,
    #[command(flatten)]
    pub threads: ThreadArgs,
}

fn exe() -> Option<PathBuf> {
    std::env::current_exe()
        .ok()
        .and_then(|p| std::fs::canonicalize(p).ok())
}

fn exe_dir() -> Option<PathBuf> {
    exe().and_then(|p| p.parent().map(Path::to_path_buf))
}

/// Directories whose ancestors may be the repository root: the current directory and the
/// executable's directory.
fn roots() -> Vec<PathBuf> {
    let mut out = Vec::new();
    for start in [std::env::current_dir().ok(), exe_dir()]
        .into_iter()
        .flatten()
    {
        for a in start.ancestors() {
            out.push(a.to_path_buf());
        }
    }
    out
}

fn locate_deck(given: Option<&PathBuf>) -> Result<PathBuf> {
    if let Some(d) = given {
        return std::fs::canonicalize(d)
            .map_err(|e| InputError(format!("cannot open the deck {}: {e}", d.display())).into());
    }
    let cwd = std::env::current_dir().unwrap_or_default();
    let mut tried = vec![cwd.join(DEFAULT_DECK)];
    if let Some(d) = exe_dir() {
        tried.extend(d.ancestors().map(|a| a.join(DEFAULT_DECK)));
    }
    for t in &tried {
        if t.is_file() {
            return std::fs::canonicalize(t).map_err(Into::into);
        }
    }
    Err(InputError(format!(
        "no deck given and {DEFAULT_DECK} was not found (looked in {} and above the \
         executable); give the deck: mlsm calibrate DECK.in",
        cwd.display()
    ))
    .into())
}

/// The real Dakota: `$DAKOTA` when set (as the scripts take it), else `dakota` on PATH, else
/// `<root>/.venv/bin/dakota`; with where it was found. A `$DAKOTA` that is not an executable
/// file is an error, not a silent fall-through to another Dakota.
fn find_dakota() -> Result<Option<(PathBuf, String)>> {
    if let Some(d) = std::env::var_os("DAKOTA").filter(|d| !d.is_empty()) {
        let p = PathBuf::from(&d);
        if is_executable(&p) {
            return Ok(Some((p, "$DAKOTA".into())));
        }
        return Err(InputError(format!(
            "$DAKOTA is {}, which is not an executable file (unset it to look for `dakota` on \
             PATH and in .venv/bin)",
            p.display()
        ))
        .into());
    }
    Ok(find_dakota_on_path())
}

fn find_dakota_on_path() -> Option<(PathBuf, String)> {
    if let Some(p) = std::env::var_os("PATH") {
        for d in std::env::split_paths(&p) {
            let c = d.join("dakota");
            if is_executable(&c) {
                return Some((c, "found on PATH".into()));
            }
        }
    }
    for r in roots() {
        let c = r.join(".venv/bin/dakota");
        if is_executable(&c) {
            return Some((c, format!("found in {}", r.join(".venv/bin").display())));
        }
    }
    None
}

fn is_executable(p: &Path) -> bool {
    use std::os::unix::fs::PermissionsExt;
    std::fs::metadata(p).is_ok_and(|m| m.is_file() && m.permissions().mode() & 0o111 != 0)
}

fn path_with_exe_dir() -> std::ffi::OsString {
    let mut dirs: Vec<PathBuf> = exe_dir().into_iter().collect();
    if let Some(p) = std::env::var_os("PATH") {
        dirs.extend(std::env::split_paths(&p));
    }
    std::env::join_paths(dirs).unwrap_or_default()
}

/// The default name of the restart journal, in the deck's directory (Dakota's is
/// `dakota.rst`, a binary file; the journal is JSON Lines, docs/dakota-protocol.md §7).
pub const DEFAULT_RESTART: &str = "mlsm.rst.jsonl";

pub fn run(a: CalibrateArgs) -> Result<()> {
    a.threads.install()?;
    let deck_path = locate_deck(a.deck.as_ref())?;
    let deck_dir = deck_path
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."));
    let cwd = std::env::current_dir().unwrap_or_default();
    let json = a.json.as_ref().map(|j| cwd.join(j));
    let found = find_dakota()?;
    let use_dakota = match (a.solver, &found) {
        (SolverChoice::Builtin, _) => {
            eprintln!("mlsm calibrate: solver: built-in fallback (--solver builtin)");
            None
        }
        (SolverChoice::Dakota, None) => bail!(
            "--solver dakota: Dakota was not found (no $DAKOTA, no `dakota` on PATH, no \
             .venv/bin/dakota at the repository root; scripts/install-dakota installs it)"
        ),
        (_, Some((p, how))) => {
            eprintln!(
                "mlsm calibrate: solver: Dakota {} ({how}{})",
                p.display(),
                if a.solver == SolverChoice::Auto {
                    "; --solver builtin runs the built-in fallback"
                } else {
                    ", --solver dakota"
                }
            );
            Some(p.clone())
        }
        (SolverChoice::Auto, None) => {
            eprintln!(
                "mlsm calibrate: solver: built-in fallback (Dakota not found: no $DAKOTA, none \
                 on PATH nor in .venv/bin at the repository root)"
            );
            None
        }
    };
    let summary = match use_dakota {
        Some(dakota) => {
            if a.write_restart.is_some() || a.read_restart.is_some() {
                return Err(InputError(
                    "--write-restart/--read-restart are the built-in fallback's journal; with \
                     Dakota use its own restart file (dakota -read_restart dakota.rst), or run \
                     --solver builtin"
                        .into(),
                )
                .into());
            }
            // A parameter study has no best-parameters block to read back.
            let study = std::fs::read_to_string(&deck_path)
                .ok()
                .and_then(|t| parse_deck(&t).ok())
                .and_then(|d| d.study);
            if study.is_some() && json.is_some() {
                return Err(InputError(
                    "--json summarises a calibration; a parameter study's results are in the \
                     deck's tabular_data_file (or run --solver builtin, whose --json lists them)"
                        .into(),
                )
                .into());
            }
            run_dakota(&dakota, &deck_path, &deck_dir, study.is_none())?
        }
        None => match run_builtin(&a, &deck_path, &deck_dir, &cwd)? {
            Some(s) => Some(s),
            None => return Ok(()),
        },
    };
    if let (Some(j), Some(summary)) = (json, summary) {
        let text = serde_json::to_string_pretty(&summary)? + "\n";
        write_atomic(&j, text.as_bytes())?;
    }
    Ok(())
}

/// Run the real Dakota in the deck's directory, echoing its output, and (for a calibration)
/// read its final blocks.
fn run_dakota(
    dakota: &Path,
    deck: &Path,
    dir: &Path,
    calibration: bool,
) -> Result<Option<serde_json::Value>> {
    let name = deck.file_name().unwrap_or_default();
    let mut child = Command::new(dakota)
        .arg("-i")
        .arg(name)
        .current_dir(dir)
        .env("PATH", path_with_exe_dir())
        .stdout(Stdio::piped())
        .spawn()
        .with_context(|| format!("cannot start {}", dakota.display()))?;
    let mut text = String::new();
    if let Some(out) = child.stdout.take() {
        let mut stdout = std::io::stdout().lock();
        for line in BufReader::new(out).lines() {
            let line = line.context("reading Dakota's output")?;
            // A closed stdout must not stop the study: keep reading, stop echoing.
            let _ = writeln!(stdout, "{line}");
            text.push_str(&line);
            text.push('\n');
        }
    }
    let status = child.wait().context("waiting for Dakota")?;
    if !status.success() {
        bail!(
            "Dakota exited with {status} on {} (its messages are above)",
            deck.display()
        );
    }
    if !calibration {
        return Ok(None);
    }
    let summary = parse_dakota_output(&text).with_context(|| {
        format!(
            "Dakota finished but printed no `<<<<< Best parameters` block for {}",
            deck.display()
        )
    })?;
    Ok(Some(serde_json::to_value(summary)?))
}

fn deck_error(deck: &Path, e: impl std::fmt::Display) -> anyhow::Error {
    InputError(format!("{}: {e}", deck.display())).into()
}

/// The restart journal of a built-in run: what `--read-restart` serves and where records go.
struct RestartFiles {
    served: Option<Served>,
    writer: Option<RestartWriter>,
    same_file: bool,
}

fn open_restart(
    a: &CalibrateArgs,
    deck: &CalibrationDeck,
    deck_path: &Path,
    dir: &Path,
    cwd: &Path,
    header: &Header,
) -> Result<RestartFiles> {
    let read = a.read_restart.as_ref().map(|r| cwd.join(r));
    let write = match &a.write_restart {
        Some(w) => Some(cwd.join(w)),
        None if deck.interface.deactivate.restart_file => None,
        None => Some(dir.join(DEFAULT_RESTART)),
    };
    if let Some(w) = &deck.environment.write_restart {
        eprintln!(
            "mlsm calibrate: note: {}: `write_restart '{w}'` names Dakota's binary restart file; \
             the built-in fallback journals to {} (--write-restart FILE)",
            deck_path.display(),
            write
                .as_ref()
                .map_or("nothing".into(), |p| p.display().to_string())
        );
    }
    let mut journal = None;
    if let Some(r) = &read {
        let text = std::fs::read_to_string(r).map_err(|e| {
            InputError(format!(
                "--read-restart {}: cannot read it: {e}",
                r.display()
            ))
        })?;
        let j = parse_journal(&text)
            .map_err(|e| InputError(format!("--read-restart {}: {e}", r.display())))?;
        if j.header.variables != header.variables || j.header.responses != header.responses {
            return Err(InputError(format!(
                "--read-restart {}: journaled for variables {:?} and responses {:?}, but the \
                 deck has {:?} and {:?}",
                r.display(),
                j.header.variables,
                j.header.responses,
                header.variables,
                header.responses
            ))
            .into());
        }
        if let Some((line, why)) = &j.torn {
            eprintln!(
                "mlsm calibrate: warning: --read-restart {}: line {line}, the last record, is \
                 torn ({why}); dropped: that evaluation runs again",
                r.display()
            );
        }
        eprintln!(
            "mlsm calibrate: --read-restart {}: {} journaled evaluations",
            r.display(),
            j.records.len()
        );
        journal = Some(j);
    }
    let same = |w: &Path, r: &Path| {
        std::fs::canonicalize(w)
            .ok()
            .is_some_and(|w| std::fs::canonicalize(r).ok() == Some(w))
    };
    let same_file = matches!((&write, &read), (Some(w), Some(r)) if same(w, r));
    let writer = match &write {
        None => None,
        Some(w) => {
            let opened = if same_file {
                RestartWriter::resume(w, journal.as_ref().map(|j| j.valid_len as u64))
            } else {
                RestartWriter::create(w, &header_line(header))
            };
            Some(opened.map_err(|e| {
                InputError(format!(
                    "cannot write the restart journal {}: {e}",
                    w.display()
                ))
            })?)
        }
    };
    Ok(RestartFiles {
        served: journal.map(|j| Served::new(&j.records)),
        writer,
        same_file,
    })
}

/// The built-in fallback; `None` when the deck only asks for a check (`environment check`).
fn run_builtin(
    a: &CalibrateArgs,
    deck_path: &Path,
    dir: &Path,
    cwd: &Path,
) -> Result<Option<serde_json::Value>> {
    let text = std::fs::read_to_string(deck_path)
        .map_err(|e| InputError(format!("cannot read {}: {e}", deck_path.display())))?;
    let deck = parse_deck(&text).map_err(|e| {
        if e.line == 0 {
            // A missing block has no line of its own: name the end of the deck, where it
            // would have to be added.
            let n = text.lines().count();
            deck_error(
                deck_path,
                format!("line {n} (end of the deck): `{}`: {}", e.keyword, e.message),
            )
        } else {
            deck_error(deck_path, e)
        }
    })?;
    for w in &deck.warnings {
        eprintln!("mlsm calibrate: warning: {}: {w}", deck_path.display());
    }
    let cal = match &deck.study {
        Some(_) => Calibration::for_study(&deck).map_err(|e| deck_error(deck_path, e))?,
        None => calibration_of(&deck, &text, deck_path, dir)?,
    };
    for n in &cal.notes {
        eprintln!("mlsm calibrate: note: {}: {n}", deck_path.display());
    }
    let extra: Vec<PathBuf> = exe_dir().into_iter().collect();
    let fork = ForkSettings::from_deck(&deck, &text, dir, extra.clone())
        .map_err(|e| deck_error(deck_path, e))?;
    if deck.environment.check {
        eprintln!(
            "mlsm calibrate: {}: deck checked (environment `check`): {} variables, {} \
             {}; not run",
            deck_path.display(),
            cal.n_params(),
            cal.n_residuals(),
            if deck.study.is_some() {
                "responses"
            } else {
                "residuals"
            }
        );
        return Ok(None);
    }

    let in_process = match (&fork.drivers[..], a.fork, &fork.work_directory, exe()) {
        ([words], false, None, Some(me)) if fork.batch.is_none() => {
            in_process_config(words, dir, &extra, &me)
        }
        _ => None,
    };
    let chunk = fork.concurrency;
    let evaluator: Box<dyn Evaluator> = match in_process {
        Some(base) => {
            let base_text = std::fs::read_to_string(&base).map_err(|e| {
                deck_error(
                    deck_path,
                    format!(
                        "line {}: `analysis_drivers`: cannot read the base configuration {}: {e}",
                        fork.driver_line,
                        base.display()
                    ),
                )
            })?;
            let driver = Driver::new(&base_text, &base.display().to_string()).map_err(|e| {
                deck_error(
                    deck_path,
                    format!("line {}: `analysis_drivers`: {e}", fork.driver_line),
                )
            })?;
            eprintln!(
                "mlsm calibrate: the driver is this mlsm: evaluating `mlsm dakota` in-process \
                 (--fork forks it instead; same numbers)"
            );
            Box::new(InProcessEvaluator::new(
                driver,
                deck.interface.parameters_format,
                deck.interface.results_format,
                fork.components.first().cloned().unwrap_or_default(),
            ))
        }
        None => Box::new(ForkEvaluator::new(fork).map_err(|e| deck_error(deck_path, e))?),
    };

    let header = Header {
        mlsm_restart: 1,
        variables: cal.descriptors.clone(),
        responses: cal.function_labels.clone(),
    };
    let files = open_restart(a, &deck, deck_path, dir, cwd, &header)?;
    let restart = Restart {
        served: files.served.as_ref(),
        sink: files.writer.as_ref().map(|w| w as &dyn RestartSink),
        rejournal_served: !files.same_file,
    };

    let quiet = a.quiet;
    let study = deck.study.is_some();
    let on_event = |e: &EvalEvent| match e {
        EvalEvent::FailureCaptured { message, .. } => eprintln!("mlsm calibrate: {message}"),
        EvalEvent::Evaluated {
            eval_id,
            duplicate,
            failed,
        } if study && !quiet => eprintln!(
            "mlsm calibrate: evaluation {eval_id}{}{}",
            if *duplicate {
                " (duplicate: not run)"
            } else {
                ""
            },
            if *failed { ": failed" } else { "" }
        ),
        _ => {}
    };
    let prec = match deck.environment.output_precision {
        Some(p) if p > 0 => (p as usize).min(16),
        _ => 10,
    };
    let write_tabular = |log: &ProblemLog| -> Result<()> {
        if let Some(t) = &deck.environment.tabular_data {
            let body = tabular(
                t.format,
                deck.interface.id.as_deref(),
                &cal.descriptors,
                &tabular_response_names(&cal),
                &tabular_rows(log),
                prec,
            );
            write_atomic(&dir.join(&t.file), body.as_bytes())?;
        }
        Ok(())
    };
    let aborted = |log: &ProblemLog| -> Result<()> {
        match &log.abort {
            None => Ok(()),
            Some(ab) => Err(anyhow::anyhow!(
                "{}: {}{}",
                deck_path.display(),
                abort_error(ab, &text),
                if deck.environment.tabular_data.is_some() {
                    " (the tabular file holds the evaluations before it)"
                } else {
                    ""
                }
            )),
        }
    };

    if let Some(s) = &deck.study {
        let log = run_study(
            &cal,
            &deck,
            s,
            chunk,
            evaluator.as_ref(),
            &on_event,
            restart,
        );
        write_tabular(&log)?;
        aborted(&log)?;
        let c = &log.counts;
        emit(&format!(
            "<<<<< Function evaluation summary: {} total ({} new, {} duplicate)\n",
            c.total, c.new, c.duplicate
        ))?;
        eprintln!(
            "mlsm calibrate: {} completed: {} evaluations ({} driver runs, {} from the restart \
             journal, {} failed)",
            s.name(),
            c.total,
            c.driver_runs,
            c.restarted,
            c.failed
        );
        let points: Vec<serde_json::Value> = log
            .history
            .iter()
            .map(|h| {
                serde_json::json!({
                    "eval_id": h.eval_id,
                    "x": h.x,
                    "responses": h.responses,
                })
            })
            .collect();
        return Ok(Some(serde_json::json!({
            "solver": "builtin",
            "method": s.name(),
            "variables": cal.descriptors,
            "responses": cal.term_descriptors,
            "evaluations": c,
            "points": points,
        })));
    }

    let mut progress = |r: &crate::optim::IterationRecord<'_>| {
        if !quiet {
            eprintln!(
                "mlsm calibrate: iteration {:>3}: 0.5*norm^2 = {}, evaluations {} (+{} \
                 finite-difference), trust radius {}",
                r.iteration,
                c_sci(r.cost, 6),
                r.evaluations.function,
                r.evaluations.finite_difference,
                c_sci(r.trust_radius, 3)
            );
        }
    };
    let solved = solve(
        &cal,
        &deck,
        &text,
        evaluator.as_ref(),
        &mut progress,
        &on_event,
        restart,
    )
    .map_err(|e| anyhow::anyhow!("{}: {e}", deck_path.display()))?;
    write_tabular(&solved.log)?;
    aborted(&solved.log)?;
    let summary = summarize(&cal, &solved);
    eprintln!(
        "mlsm calibrate: {} after {} iterations",
        summary.termination, solved.report.iterations
    );
    if solved.log.counts.restarted > 0 {
        eprintln!(
            "mlsm calibrate: {} of {} evaluations served from the restart journal",
            solved.log.counts.restarted, solved.log.counts.new
        );
    }
    emit(&format!("\n{}", dakota_blocks(&summary, prec)))?;
    Ok(Some(serde_json::to_value(summary)?))
}

/// The calibration problem of an NL2SOL deck, with its experiment data read from the deck's
/// directory.
fn calibration_of(
    deck: &CalibrationDeck,
    text: &str,
    deck_path: &Path,
    dir: &Path,
) -> Result<Calibration> {
    let data = match &deck.responses.calibration_data {
        None => None,
        Some(spec) => {
            let file = dir.join(&spec.file);
            let body = std::fs::read_to_string(&file).map_err(|e| {
                deck_error(
                    deck_path,
                    format!(
                        "line {}: `calibration_data_file`: cannot read {}: {e}",
                        spec.line,
                        file.display()
                    ),
                )
            })?;
            let d = deck.responses.parse_data(&body).map_err(|source| {
                deck_error(
                    deck_path,
                    CalibrateError::Data {
                        line: spec.line,
                        file: spec.file.clone(),
                        source,
                    },
                )
            })?;
            Some(d)
        }
    };
    Calibration::new(deck, data.as_ref(), text).map_err(|e| deck_error(deck_path, e))
}
