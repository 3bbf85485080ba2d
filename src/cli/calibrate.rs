//! `mlsm calibrate [DECK.in] [--solver auto|builtin|dakota] [--json FILE]`.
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
use crate::calibrate::output::c_sci;
use crate::calibrate::{
    dakota_blocks, in_process_config, params_format_of, parse_dakota_output, results_format_of,
    solve, summarize, tabular, tabular_response_names, tabular_rows, CalibrateError, Calibration,
    EvalEvent, Evaluator, ForkEvaluator, ForkSettings, InProcessEvaluator, Summary,
};
use crate::dakota::deck::parse_deck;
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

/// The real Dakota: `dakota` on PATH, else `<root>/.venv/bin/dakota`; with where it was found.
fn find_dakota() -> Option<(PathBuf, String)> {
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

pub fn run(a: CalibrateArgs) -> Result<()> {
    a.threads.install()?;
    let deck_path = locate_deck(a.deck.as_ref())?;
    let deck_dir = deck_path
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."));
    let json = a
        .json
        .as_ref()
        .map(|j| std::env::current_dir().unwrap_or_default().join(j));
    let found = find_dakota();
    let use_dakota = match (a.solver, &found) {
        (SolverChoice::Builtin, _) => {
            eprintln!("mlsm calibrate: solver: built-in Levenberg-Marquardt (--solver builtin)");
            None
        }
        (SolverChoice::Dakota, None) => bail!(
            "--solver dakota: Dakota was not found (no `dakota` on PATH, no .venv/bin/dakota \
             at the repository root; scripts/install-dakota installs it)"
        ),
        (_, Some((p, how))) => {
            eprintln!(
                "mlsm calibrate: solver: Dakota {} ({how}{})",
                p.display(),
                if a.solver == SolverChoice::Auto {
                    "; --solver builtin runs the built-in solver"
                } else {
                    ", --solver dakota"
                }
            );
            Some(p.clone())
        }
        (SolverChoice::Auto, None) => {
            eprintln!(
                "mlsm calibrate: solver: built-in Levenberg-Marquardt (Dakota not found on PATH \
                 nor in .venv/bin at the repository root)"
            );
            None
        }
    };
    let summary = match use_dakota {
        Some(dakota) => run_dakota(&dakota, &deck_path, &deck_dir)?,
        None => match run_builtin(&a, &deck_path, &deck_dir)? {
            Some(s) => s,
            None => return Ok(()),
        },
    };
    if let Some(j) = json {
        let text = serde_json::to_string_pretty(&summary)? + "\n";
        write_atomic(&j, text.as_bytes())?;
    }
    Ok(())
}

/// Run the real Dakota in the deck's directory, echoing its output, and read its final blocks.
fn run_dakota(dakota: &Path, deck: &Path, dir: &Path) -> Result<Summary> {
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
    parse_dakota_output(&text).with_context(|| {
        format!(
            "Dakota finished but printed no `<<<<< Best parameters` block for {}",
            deck.display()
        )
    })
}

fn deck_error(deck: &Path, e: impl std::fmt::Display) -> anyhow::Error {
    InputError(format!("{}: {e}", deck.display())).into()
}

/// The built-in solver; `None` when the deck only asks for a check (`environment check`).
fn run_builtin(a: &CalibrateArgs, deck_path: &Path, dir: &Path) -> Result<Option<Summary>> {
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
    let cal =
        Calibration::new(&deck, data.as_ref(), &text).map_err(|e| deck_error(deck_path, e))?;
    for n in &cal.notes {
        eprintln!("mlsm calibrate: note: {}: {n}", deck_path.display());
    }
    let extra: Vec<PathBuf> = exe_dir().into_iter().collect();
    let fork = ForkSettings::from_deck(&deck, &text, dir, extra.clone())
        .map_err(|e| deck_error(deck_path, e))?;
    if deck.environment.check {
        eprintln!(
            "mlsm calibrate: {}: deck checked (environment `check`): {} variables, {} \
             residuals; not run",
            deck_path.display(),
            cal.n_params(),
            cal.n_residuals()
        );
        return Ok(None);
    }

    let in_process = match (&fork.drivers[..], a.fork, &fork.work_directory, exe()) {
        ([words], false, None, Some(me)) => in_process_config(words, dir, &extra, &me),
        _ => None,
    };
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
                params_format_of(&deck),
                results_format_of(&deck),
            ))
        }
        None => Box::new(ForkEvaluator::new(fork).map_err(|e| deck_error(deck_path, e))?),
    };

    let quiet = a.quiet;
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
    let on_event = |e: &EvalEvent| {
        if let EvalEvent::FailureCaptured { message, .. } = e {
            eprintln!("mlsm calibrate: {message}");
        }
    };
    let solved = solve(
        &cal,
        &deck,
        &text,
        evaluator.as_ref(),
        &mut progress,
        &on_event,
    )
    .map_err(|e| anyhow::anyhow!("{}: {e}", deck_path.display()))?;
    let summary = summarize(&cal, &solved);
    let prec = match deck.environment.output_precision {
        Some(p) if p > 0 => (p as usize).min(16),
        _ => 10,
    };
    eprintln!(
        "mlsm calibrate: {} after {} iterations",
        summary.termination, solved.report.iterations
    );
    emit(&format!("\n{}", dakota_blocks(&summary, prec)))?;
    if let Some(t) = &deck.environment.tabular_data {
        let body = tabular(
            t.format,
            deck.interface.id.as_deref(),
            &cal.descriptors,
            &tabular_response_names(&cal),
            &tabular_rows(&solved.log),
            prec,
        );
        write_atomic(&dir.join(&t.file), body.as_bytes())?;
    }
    Ok(Some(summary))
}
