//! The command line: the only module that touches argv, the environment, files and exit codes.
//!
//! Exit codes: 0 success; 1 an operational error (I/O, a failed external program);
//! 2 bad input (usage, configuration, a parameters file); 3 a physical failure of the model
//! (instability, non-finite state).

mod analyze;
mod bench;
mod bloch;
mod calibrate;
mod dakota;
mod dispersion;
mod plot;
mod reproduce;
mod run;
mod theory;

use std::io::IsTerminal;
use std::path::PathBuf;

use anyhow::Result;
use clap::{Args, Parser, Subcommand};

use crate::config::{self, Setup};
use crate::error::{ConfigError, PhysicalFailure};

/// Exit code for bad input.
pub const EXIT_INPUT: i32 = 2;
/// Exit code for a physical failure.
pub const EXIT_PHYSICAL: i32 = 3;

#[derive(Parser, Debug)]
#[command(name = "mlsm", version, about = "Modified lattice spring model for size-dependent elastic waves", long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Run a simulation and write traces.csv, run.json, the effective config and snapshots.
    Run(run::RunArgs),
    /// Exact lattice dispersion (Bloch analysis): frequencies, summary or ω(k) curves.
    Bloch(bloch::BlochArgs),
    /// Print a preset as a commented TOML file to edit.
    Config(ConfigArgs),
    /// Benchmark the time-stepping kernel on the paper-size model.
    Bench(bench::BenchArgs),
    /// Dakota analysis driver: `mlsm dakota --config BASE.toml PARAMS RESULTS`.
    Dakota(dakota::DakotaArgs),
    /// Run a Dakota deck (NL2SOL calibration or list/vector/centered/multidim parameter
    /// study) with the real Dakota or the built-in fallback (alias: `study`).
    #[command(alias = "study")]
    Calibrate(calibrate::CalibrateArgs),
    /// Re-run the analysis of an earlier run (OUT_DIR/config.toml + traces.csv): picks,
    /// velocities, ratios, analysis.json and spectra.csv.
    Analyze(analyze::AnalyzeArgs),
    /// Pictures of an earlier run (OUT_DIR): record section, spectra, snapshots, energy (PNG).
    Plot(plot::PlotArgs),
    /// Closed-form theory curves as CSV: mcst, ratio-vs-xi, poisson-vs-ratio, rayleigh.
    Theory(theory::TheoryArgs),
    /// The Sec. 5 dispersion study: one run per Ricker frequency, P and S phase velocities,
    /// ω(k), the Eq. 32 fit, Bloch and MCST curves.
    Dispersion(dispersion::DispersionArgs),
    /// Reproduce the paper: every study's tables, figures (PNG, SVG, data) and REPORT.md.
    Reproduce(reproduce::ReproduceArgs),
}

#[derive(Args, Debug)]
struct ConfigArgs {
    /// Preset to print (paper-table2, quick).
    #[arg(long, default_value = "paper-table2")]
    preset: String,
    /// List the presets instead.
    #[arg(long)]
    list: bool,
}

/// Where a configuration comes from: a file, a preset, plus overrides.
#[derive(Args, Debug, Clone)]
pub struct ConfigSource {
    /// Configuration file (TOML).
    #[arg(value_name = "CONFIG", conflicts_with = "preset")]
    pub config: Option<PathBuf>,
    /// Use an embedded preset instead of a file (see `mlsm config --list`).
    #[arg(long)]
    pub preset: Option<String>,
    /// Override a key, e.g. `--set damping.zeta=0.2` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub overrides: Vec<String>,
}

impl ConfigSource {
    /// The name messages use for this source: the file, or `preset NAME`.
    pub fn display_name(&self, default_preset: &str) -> String {
        match (&self.config, &self.preset) {
            (Some(path), _) => path.display().to_string(),
            (None, Some(p)) => format!("preset {p}"),
            (None, None) => format!("preset {default_preset}"),
        }
    }

    /// Read, override and validate. Defaults to the paper preset when neither is given.
    pub fn load(&self, default_preset: &str) -> Result<Setup> {
        let (raw, name) = self.load_raw(default_preset)?;
        Setup::from_raw(&raw, &name).map_err(input)
    }

    /// Read and override (not validated), with the name for messages.
    pub fn load_raw(&self, default_preset: &str) -> Result<(config::RawConfig, String)> {
        let text = match (&self.config, &self.preset) {
            (Some(path), _) => std::fs::read_to_string(path)
                .map_err(|e| InputError(format!("cannot read config {}: {e}", path.display())))?,
            (None, p) => config::preset_text(p.as_deref().unwrap_or(default_preset))
                .map_err(input)?
                .to_string(),
        };
        let name = self.display_name(default_preset);
        let raw = config::parse_config(&text, &name, &self.overrides).map_err(input)?;
        Ok((raw, name))
    }
}

/// Thread-count options shared by the commands that compute.
#[derive(Args, Debug, Clone)]
pub struct ThreadArgs {
    /// Worker threads (default: SLURM_CPUS_PER_TASK inside a Slurm job that sets it, else all
    /// cores). Results do not depend on it.
    #[arg(long, env = "MLSM_THREADS")]
    pub threads: Option<usize>,
}

/// The environment variable Slurm sets in a job or job step started with `--cpus-per-task`.
pub const SLURM_CPUS_PER_TASK: &str = "SLURM_CPUS_PER_TASK";

/// The worker thread count: `--threads`, else `MLSM_THREADS` (both arrive as `flag`, clap
/// reads the variable), else Slurm's `SLURM_CPUS_PER_TASK`, else `None` (all cores).
fn thread_count(flag: Option<usize>, slurm_cpus: Option<&str>) -> Result<Option<usize>> {
    match (flag, slurm_cpus) {
        (Some(0), _) => Err(InputError("--threads / MLSM_THREADS must be ≥ 1".into()).into()),
        (Some(n), _) => Ok(Some(n)),
        (None, None) => Ok(None),
        (None, Some(text)) => match text.trim().parse::<usize>() {
            Ok(n) if n >= 1 => Ok(Some(n)),
            _ => Err(InputError(format!(
                "{SLURM_CPUS_PER_TASK} = {text:?}: must be a whole number ≥ 1 (Slurm sets it from \
                 --cpus-per-task; --threads or MLSM_THREADS override it)"
            ))
            .into()),
        },
    }
}

impl ThreadArgs {
    pub fn install(&self) -> Result<()> {
        let slurm = std::env::var(SLURM_CPUS_PER_TASK).ok();
        if let Some(n) = thread_count(self.threads, slurm.as_deref())? {
            rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build_global()
                .ok();
        }
        Ok(())
    }
}

/// An error caused by the user's input (exit code 2).
#[derive(Debug)]
pub struct InputError(pub String);
impl std::fmt::Display for InputError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}
impl std::error::Error for InputError {}

pub(crate) fn input(e: ConfigError) -> anyhow::Error {
    InputError(e.to_string()).into()
}

/// Write to stdout; a closed pipe (`mlsm bloch … | head`) ends the output quietly.
pub fn emit(text: &str) -> Result<()> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|_| out.flush()) {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        r => Ok(r?),
    }
}

/// Whether progress bars may be shown.
pub fn progress_allowed(quiet: bool) -> bool {
    !quiet && std::io::stderr().is_terminal()
}

/// Parse argv, run, and map errors to exit codes with their cause chain on stderr.
pub fn main() -> i32 {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { EXIT_INPUT } else { 0 };
            let _ = e.print();
            return code;
        }
    };
    let result = match cli.command {
        Command::Run(a) => run::run(a),
        Command::Bloch(a) => bloch::run(a),
        Command::Config(a) => config_cmd(a),
        Command::Bench(a) => bench::run(a),
        Command::Dakota(a) => dakota::run(a),
        Command::Calibrate(a) => calibrate::run(a),
        Command::Analyze(a) => analyze::run(a),
        Command::Plot(a) => plot::run(a),
        Command::Theory(a) => theory::run(a),
        Command::Dispersion(a) => dispersion::run(a),
        Command::Reproduce(a) => reproduce::run(a),
    };
    match result {
        Ok(()) => 0,
        Err(e) => {
            eprint!("error: {e}");
            for cause in e.chain().skip(1) {
                eprint!(": {cause}");
            }
            eprintln!();
            if e.downcast_ref::<dakota::SetupFailure>().is_some() {
                1
            } else if e.downcast_ref::<InputError>().is_some() {
                EXIT_INPUT
            } else if e.downcast_ref::<PhysicalFailure>().is_some() {
                EXIT_PHYSICAL
            } else {
                1
            }
        }
    }
}

fn config_cmd(a: ConfigArgs) -> Result<()> {
    if a.list {
        for (name, text) in config::PRESETS {
            let first = text
                .lines()
                .next()
                .unwrap_or("")
                .trim_start_matches("# mlsm configuration: ");
            emit(&format!("{name}\t{first}\n"))?;
        }
        return Ok(());
    }
    emit(config::preset_text(&a.preset).map_err(input)?)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thread_count_precedence() {
        assert_eq!(thread_count(None, None).unwrap(), None);
        assert_eq!(thread_count(None, Some("3")).unwrap(), Some(3));
        assert_eq!(thread_count(None, Some(" 2\n")).unwrap(), Some(2));
        // --threads / MLSM_THREADS win over Slurm's value, even an unusable one.
        assert_eq!(thread_count(Some(1), Some("4")).unwrap(), Some(1));
        assert_eq!(thread_count(Some(2), Some("x")).unwrap(), Some(2));
    }

    #[test]
    fn thread_count_rejects_zero_and_garbage() {
        let e = thread_count(Some(0), None).unwrap_err().to_string();
        assert!(e.contains("must be ≥ 1"), "{e}");
        for bad in ["0", "", "two", "-1", "1.5"] {
            let e = thread_count(None, Some(bad)).unwrap_err();
            assert!(e.downcast_ref::<InputError>().is_some());
            let e = e.to_string();
            assert!(
                e.contains("SLURM_CPUS_PER_TASK") && e.contains("≥ 1"),
                "{e}"
            );
        }
    }
}
