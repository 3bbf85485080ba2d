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

use std::io::{IsTerminal, Read, Write};
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use clap::{Args, Parser, Subcommand};

use crate::config::estimate::{self, MemoryBudget};
use crate::config::{self, Setup};
use crate::error::{ConfigError, PhysicalFailure};
use crate::io::write_atomic;

/// Exit code for bad input.
pub const EXIT_INPUT: i32 = 2;
/// Exit code for a physical failure.
pub const EXIT_PHYSICAL: i32 = 3;

#[derive(Parser, Debug)]
#[command(
    name = "mlsm",
    version,
    about = "Modified lattice spring model for size-dependent elastic waves",
    long_about = None,
    after_help = "Pipelines: `-` as CONFIG (or as --config) reads the configuration from stdin; \
                  `mlsm run` without --out writes traces.csv to stdout; `mlsm analyze --config \
                  CONFIG -` reads traces from stdin; `-o -` writes data to stdout. Diagnostics \
                  always go to stderr. A closed stdout (`| head`) ends the command quietly with \
                  status 141.\n\nExample: mlsm config --preset quick > q.toml; mlsm run q.toml \
                  | mlsm analyze --config q.toml - > analysis.json"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
    /// Refuse, before anything is allocated, a run whose estimated memory exceeds SIZE (e.g.
    /// 2GiB, 500MB, 1.5G; K/M/G/T and KiB… are powers of 1024, kB/MB/GB/TB of 1000). The
    /// available memory (MemAvailable) is always a limit too.
    #[arg(long, global = true, value_name = "SIZE", env = "MLSM_MAX_MEMORY", value_parser = parse_size)]
    max_memory: Option<u64>,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Run a simulation and write traces.csv, run.json, the effective config and snapshots
    /// into --out DIR; without --out, traces.csv goes to stdout (a pipeline stage).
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
    /// velocities, ratios, analysis.json and spectra.csv; `--config CONFIG -` reads the
    /// traces from stdin and writes analysis.json to stdout.
    Analyze(analyze::AnalyzeArgs),
    /// Pictures of an earlier run (OUT_DIR): record section, spectra, snapshots, energy (PNG).
    Plot(plot::PlotArgs),
    /// Closed-form theory curves as CSV: mcst, ratio-vs-xi, poisson-vs-ratio, rayleigh.
    Theory(theory::TheoryArgs),
    /// The Sec. 5 dispersion study: one run per Ricker frequency, P and S phase velocities,
    /// ω(k), the Eq. 32 fit, Bloch and MCST curves.
    Dispersion(dispersion::DispersionArgs),
    /// Reproduce the paper: every study's tables, figures (PNG, SVG, data) and REPORT.md.
    Reproduce(Box<reproduce::ReproduceArgs>),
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
    /// Configuration file (TOML); `-` reads it from stdin.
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
    /// The name messages use for this source: the file, `stdin`, or `preset NAME`.
    pub fn display_name(&self, default_preset: &str) -> String {
        match (&self.config, &self.preset) {
            (Some(path), _) if is_stdio(path) => STDIN_NAME.into(),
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
            (Some(path), _) => read_input(path, "config")?.0,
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

/// The file name that stands for stdin (an input) or stdout (an output).
pub const STDIO: &str = "-";
/// How messages name stdin.
pub const STDIN_NAME: &str = "stdin";

/// Whether `path` is `-`, stdin or stdout.
pub fn is_stdio(path: &Path) -> bool {
    path.as_os_str() == STDIO
}

/// The text of an input file, or of stdin for `-`, with the name messages use for it
/// (`stdin` or the path). `what` names the input in messages ("config", "traces"). Stdin
/// that is a terminal, or empty, is refused (exit 2): nothing was piped in.
pub fn read_input(path: &Path, what: &str) -> Result<(String, String)> {
    if !is_stdio(path) {
        let text = std::fs::read_to_string(path)
            .map_err(|e| InputError(format!("cannot read {what} {}: {e}", path.display())))?;
        return Ok((text, path.display().to_string()));
    }
    let stdin = std::io::stdin();
    if stdin.is_terminal() {
        return Err(InputError(format!(
            "{what} `-` reads stdin, which is a terminal: pipe it in (e.g. `mlsm config \
             --preset quick | mlsm run -`) or give a file"
        ))
        .into());
    }
    let mut text = String::new();
    stdin
        .lock()
        .read_to_string(&mut text)
        .map_err(|e| InputError(format!("cannot read {what} from stdin: {e}")))?;
    if text.trim().is_empty() {
        return Err(InputError(format!(
            "{what} `-`: stdin is empty (did the command before the pipe fail?)"
        ))
        .into());
    }
    Ok((text, STDIN_NAME.into()))
}

/// Stdout was closed by its reader (`mlsm … | head`): the command ends quietly with
/// [`EXIT_BROKEN_PIPE`], the status a shell reports for a program that SIGPIPE ended.
#[derive(Debug)]
pub struct BrokenPipe;
impl std::fmt::Display for BrokenPipe {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("stdout closed")
    }
}
impl std::error::Error for BrokenPipe {}

/// 128 + SIGPIPE.
pub const EXIT_BROKEN_PIPE: i32 = 141;

/// Stream data to stdout through a buffer; a closed pipe becomes [`BrokenPipe`].
pub fn to_stdout(fill: impl FnOnce(&mut dyn Write) -> std::io::Result<()>) -> Result<()> {
    let stdout = std::io::stdout();
    let mut w = std::io::BufWriter::with_capacity(1 << 16, stdout.lock());
    match fill(&mut w).and_then(|_| w.flush()) {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Err(BrokenPipe.into()),
        r => Ok(r.context("cannot write to stdout")?),
    }
}

/// Write to stdout (see [`to_stdout`]).
pub fn emit(text: &str) -> Result<()> {
    to_stdout(|w| w.write_all(text.as_bytes()))
}

/// A data command's output: stdout when no path or `-` is given, else the file, atomically.
pub fn write_data(path: Option<&Path>, bytes: &[u8]) -> Result<()> {
    match path {
        Some(p) if !is_stdio(p) => write_atomic(p, bytes),
        _ => to_stdout(|w| w.write_all(bytes)),
    }
}

/// Parse a memory size: a number with an optional unit, `2GiB`, `1.5G`, `500MB`, `4096`.
/// K, M, G, T (with or without `iB`) are powers of 1024; kB, MB, GB, TB powers of 1000.
fn parse_size(text: &str) -> Result<u64, String> {
    let t = text.trim();
    let split = t
        .find(|c: char| !(c.is_ascii_digit() || c == '.'))
        .unwrap_or(t.len());
    let (num, unit) = t.split_at(split);
    let scale: f64 = match unit.trim() {
        "" | "B" => 1.0,
        "K" | "KiB" | "k" => 1024.0,
        "M" | "MiB" => 1024f64.powi(2),
        "G" | "GiB" => 1024f64.powi(3),
        "T" | "TiB" => 1024f64.powi(4),
        "kB" | "KB" => 1e3,
        "MB" => 1e6,
        "GB" => 1e9,
        "TB" => 1e12,
        u => {
            return Err(format!(
                "unknown unit `{u}`: use B, K/KiB, M/MiB, G/GiB, T/TiB (powers of 1024) or \
                 kB, MB, GB, TB (powers of 1000), e.g. 2GiB"
            ))
        }
    };
    match num.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 && v * scale < u64::MAX as f64 => Ok((v * scale) as u64),
        _ => Err(format!(
            "`{text}`: expected a size > 0 such as 2GiB, 1.5G or 500MB"
        )),
    }
}

/// The memory limit of every run this process validates: `--max-memory` and the available
/// memory (MemAvailable), the smaller of the two.
fn memory_budget(max_memory: Option<u64>, available: Option<u64>) -> Option<MemoryBudget> {
    let flag = max_memory.map(|b| MemoryBudget {
        bytes: b,
        what: format!("--max-memory ({})", estimate::bytes(b as f64)),
    });
    let avail = available.map(|b| MemoryBudget {
        bytes: b,
        what: format!(
            "the available memory (MemAvailable, {})",
            estimate::bytes(b as f64)
        ),
    });
    match (flag, avail) {
        (Some(f), Some(a)) => Some(if f.bytes <= a.bytes { f } else { a }),
        (f, a) => f.or(a),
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
    // The kernel's instruction set (docs/performance.md): the environment is read here only.
    crate::sim::set_simd_limit(if std::env::var_os("MLSM_NO_SIMD").is_some() {
        crate::sim::SimdLimit::Baseline
    } else if std::env::var_os("MLSM_NO_AVX512").is_some() {
        crate::sim::SimdLimit::Avx2
    } else {
        crate::sim::SimdLimit::Widest
    });
    MemoryBudget::install(memory_budget(
        cli.max_memory,
        crate::io::mem_available_bytes(),
    ));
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
        Command::Reproduce(a) => reproduce::run(*a),
    };
    match result {
        Ok(()) => 0,
        Err(e) if e.downcast_ref::<BrokenPipe>().is_some() => EXIT_BROKEN_PIPE,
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
    fn sizes_parse_with_units() {
        assert_eq!(parse_size("4096"), Ok(4096));
        assert_eq!(parse_size("2GiB"), Ok(2 << 30));
        assert_eq!(parse_size("2G"), Ok(2 << 30));
        assert_eq!(parse_size("1.5M"), Ok(3 << 19));
        assert_eq!(parse_size("500MB"), Ok(500_000_000));
        assert_eq!(parse_size(" 3 KiB "), Ok(3072));
        for bad in ["", "0", "-1G", "2 parsecs", "G", "1e999"] {
            assert!(parse_size(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn the_smaller_limit_wins() {
        assert_eq!(memory_budget(None, None), None);
        let b = memory_budget(Some(1 << 30), Some(8 << 30)).unwrap();
        assert_eq!(
            (b.bytes, b.what.as_str()),
            (1 << 30, "--max-memory (1.00 GiB)")
        );
        let b = memory_budget(Some(16 << 30), Some(8 << 30)).unwrap();
        assert!(b.what.contains("MemAvailable, 8.00 GiB"), "{}", b.what);
        assert_eq!(memory_budget(None, Some(5)).unwrap().bytes, 5);
    }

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
