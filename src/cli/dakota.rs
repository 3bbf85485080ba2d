//! `mlsm dakota`: the Dakota analysis driver, and `mlsm dakota inspect`.
//!
//! Dakota runs the driver string with the parameters and results file names appended
//! (docs/dakota-protocol.md §1), so the two paths are the last two arguments; `DAKOTA_PARAMETERS_FILE` and
//! `DAKOTA_RESULTS_FILE` are the fallback. Dakota ignores the exit code, so the contract is the
//! results file: written atomically on success (and `FAIL` on a physical failure); not written
//! at all on a setup error, which exits 1 with the reason on stderr.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::{Args, Subcommand};

use super::{emit, read_input, ThreadArgs};
use crate::dakota::params::parse_parameters;
use crate::dakota::results::{write_fail, write_results, write_results_batch, BatchEntry};
use crate::driver::{Driver, Outcome};
use crate::io::write_atomic;

#[derive(Args, Debug)]
#[command(args_conflicts_with_subcommands = true)]
pub struct DakotaArgs {
    #[command(subcommand)]
    pub command: Option<DakotaCommand>,
    /// Base configuration with the [dakota] variable and response mapping (`-`: stdin, for a
    /// one-off evaluation by hand; Dakota itself gives a file).
    #[arg(long, short)]
    pub config: Option<PathBuf>,
    #[command(flatten)]
    pub threads: ThreadArgs,
    /// Parameters and results files (Dakota appends them; default from
    /// DAKOTA_PARAMETERS_FILE and DAKOTA_RESULTS_FILE).
    #[arg(value_name = "PARAMS RESULTS", num_args = 0..=2)]
    pub files: Vec<PathBuf>,
}

#[derive(Subcommand, Debug)]
pub enum DakotaCommand {
    /// Print a parameters file's evaluations as JSON.
    Inspect {
        /// Parameters file (standard, aprepro or JSON; batch files too).
        params: PathBuf,
    },
}

/// A setup error of the driver: exit code 1, no results file.
#[derive(Debug)]
pub struct SetupFailure(pub String);
impl std::fmt::Display for SetupFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}
impl std::error::Error for SetupFailure {}

fn setup(msg: impl Into<String>) -> anyhow::Error {
    SetupFailure(msg.into()).into()
}

pub fn run(a: DakotaArgs) -> Result<()> {
    if let Some(DakotaCommand::Inspect { params }) = &a.command {
        let text = std::fs::read_to_string(params)
            .with_context(|| format!("cannot read {}", params.display()))?;
        let evals = parse_parameters(&text)
            .map_err(|e| super::InputError(format!("{}: {e}", params.display())))?;
        return emit(&(serde_json::to_string_pretty(&evals)? + "\n"));
    }
    a.threads.install()?;
    let (params, results) = match a.files.as_slice() {
        [p, r] => (p.clone(), r.clone()),
        [] => match (std::env::var_os("DAKOTA_PARAMETERS_FILE"), std::env::var_os("DAKOTA_RESULTS_FILE")) {
            (Some(p), Some(r)) => (PathBuf::from(p), PathBuf::from(r)),
            _ => return Err(setup("give PARAMS RESULTS (Dakota appends them) or set DAKOTA_PARAMETERS_FILE and DAKOTA_RESULTS_FILE")),
        },
        _ => return Err(setup("expected two files, PARAMS RESULTS")),
    };
    let base = a.config.as_ref().ok_or_else(|| {
        setup("no base configuration: give --config BASE.toml with a [dakota] table")
    })?;
    let (base_text, base_name) =
        read_input(base, "the base configuration").map_err(|e| setup(e.to_string()))?;
    let driver = Driver::new(&base_text, &base_name).map_err(|e| setup(e.to_string()))?;
    let text = std::fs::read_to_string(&params).map_err(|e| {
        setup(format!(
            "cannot read the parameters file {}: {e}",
            params.display()
        ))
    })?;
    let evals = parse_parameters(&text).map_err(|e| setup(format!("{}: {e}", params.display())))?;
    let format = driver.settings.results_format;
    let mut outcomes = Vec::with_capacity(evals.len());
    for ev in &evals {
        let o = driver.evaluate(ev).map_err(|e| {
            setup(format!(
                "{} (eval_id {}): {e}",
                params.display(),
                ev.eval_id
            ))
        })?;
        if let Outcome::Fail(reason) = &o {
            eprintln!(
                "mlsm dakota: evaluation {} failed physically: {reason}",
                ev.eval_id
            );
        }
        outcomes.push(o);
    }
    let body = if outcomes.len() == 1 {
        match &outcomes[0] {
            Outcome::Responses(r) => write_results(r, format).map_err(|e| setup(e.to_string()))?,
            Outcome::Fail(_) => write_fail(format),
        }
    } else {
        let entries: Vec<BatchEntry> = outcomes
            .iter()
            .map(|o| match o {
                Outcome::Responses(r) => BatchEntry::Responses(r),
                Outcome::Fail(_) => BatchEntry::Fail,
            })
            .collect();
        write_results_batch(&entries, format).map_err(|e| setup(e.to_string()))?
    };
    write_atomic(&results, body.as_bytes())?;
    Ok(())
}
