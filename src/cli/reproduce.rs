//! `mlsm reproduce [--quick] [--out results] [--threads N] [--only a,b] [calibration files]`:
//! runs the paper's studies ([`crate::reproduce`]), writes each table (`<name>.csv`), figure
//! (`<name>.png`, `<name>.svg`, `<name>.data.csv`), `report_table.csv` and `REPORT.md`, all
//! atomically, with a progress line per study on stderr.
//!
//! The calibration history reads the files of the calibration runs that `scripts/reproduce`
//! made (`--deck`, `--dakota-tabular`, `--builtin-tabular`, with optional `--*-json` and
//! `--*-log`); without any tabular file that study is skipped and the report says so. The
//! multi-frequency calibration's study ([`crate::reproduce::band_fit`]) reads the band deck's
//! runs the same way (`--band-deck`, `--band-dakota-tabular`, `--band-builtin-tabular`, …).

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};
use clap::Args;

use super::{InputError, ThreadArgs};
use crate::io::write_atomic;
use crate::plot::{render_png, render_svg};
use crate::reproduce::band_fit::{self, BandFitInput};
use crate::reproduce::history::{self, HistoryInput, Solver, SolverRun, TextFile};
use crate::reproduce::report::{self, ReportMeta, StudyResult};
use crate::reproduce::{calib_band, studies, ReproduceError, Scale, StudyOutput};

/// Name of the calibration-history study for `--only`.
const HISTORY: &str = "calibration";
/// Name of the calibrated-lattice band study for `--only` (reads the same runs' files).
const CALIB_BAND: &str = "calib_band";
/// Name of the multi-frequency calibration's study for `--only`.
const BAND_FIT: &str = "band_fit";

#[derive(Args, Debug)]
pub struct ReproduceArgs {
    /// Coarse, CI-sized models (minutes on 2 cores) instead of the paper's sizes.
    #[arg(long)]
    pub quick: bool,
    /// Output directory (created if missing).
    #[arg(long, default_value = "results")]
    pub out: PathBuf,
    /// Run only these studies (comma-separated names; see --list).
    #[arg(long, value_delimiter = ',')]
    pub only: Vec<String>,
    /// List the studies and exit.
    #[arg(long)]
    pub list: bool,
    /// The calibration deck whose runs the history shows (for its variable names and base model).
    #[arg(long, value_name = "DECK.in")]
    pub deck: Option<PathBuf>,
    /// Tabular data file of the Dakota run of the deck.
    #[arg(long, value_name = "FILE")]
    pub dakota_tabular: Option<PathBuf>,
    /// `mlsm calibrate --json` output of the Dakota run.
    #[arg(long, value_name = "FILE")]
    pub dakota_json: Option<PathBuf>,
    /// Stdout of the Dakota run (for the log excerpt and NL2SOL's iteration table).
    #[arg(long, value_name = "FILE")]
    pub dakota_log: Option<PathBuf>,
    /// Why Dakota did not run (stated in the report).
    #[arg(long, value_name = "TEXT")]
    pub dakota_absent: Option<String>,
    /// Tabular data file of the built-in run of the deck.
    #[arg(long, value_name = "FILE")]
    pub builtin_tabular: Option<PathBuf>,
    /// `mlsm calibrate --json` output of the built-in run.
    #[arg(long, value_name = "FILE")]
    pub builtin_json: Option<PathBuf>,
    /// Stdout of the built-in run.
    #[arg(long, value_name = "FILE")]
    pub builtin_log: Option<PathBuf>,
    /// The multi-frequency calibration deck whose runs the band-fit study shows.
    #[arg(long, value_name = "DECK.in")]
    pub band_deck: Option<PathBuf>,
    /// Tabular data file of the Dakota run of the band deck.
    #[arg(long, value_name = "FILE")]
    pub band_dakota_tabular: Option<PathBuf>,
    /// `mlsm calibrate --json` output of the Dakota run of the band deck.
    #[arg(long, value_name = "FILE")]
    pub band_dakota_json: Option<PathBuf>,
    /// Stdout of the Dakota run of the band deck.
    #[arg(long, value_name = "FILE")]
    pub band_dakota_log: Option<PathBuf>,
    /// Why Dakota did not run the band deck (stated in the report).
    #[arg(long, value_name = "TEXT")]
    pub band_dakota_absent: Option<String>,
    /// Tabular data file of the built-in run of the band deck.
    #[arg(long, value_name = "FILE")]
    pub band_builtin_tabular: Option<PathBuf>,
    /// `mlsm calibrate --json` output of the built-in run of the band deck.
    #[arg(long, value_name = "FILE")]
    pub band_builtin_json: Option<PathBuf>,
    /// Stdout of the built-in run of the band deck.
    #[arg(long, value_name = "FILE")]
    pub band_builtin_log: Option<PathBuf>,
    #[command(flatten)]
    pub threads: ThreadArgs,
}

fn read(path: &Path, what: &str) -> Result<TextFile> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| InputError(format!("cannot read the {what} {}: {e}", path.display())))?;
    Ok(TextFile {
        name: path.display().to_string(),
        text,
    })
}

fn read_opt(path: &Option<PathBuf>, what: &str) -> Result<Option<TextFile>> {
    path.as_ref().map(|p| read(p, what)).transpose()
}

/// The deck's base configuration: the `--config FILE` of its analysis driver, next to the deck.
fn base_config(deck_path: &Path, deck_text: &str) -> Option<TextFile> {
    let deck = crate::dakota::deck::parse_deck(deck_text).ok()?;
    let words = crate::calibrate::split_driver(deck.interface.analysis_drivers.first()?).ok()?;
    let i = words.iter().position(|w| w == "--config")?;
    let base = deck_path.parent()?.join(words.get(i + 1)?);
    let text = std::fs::read_to_string(&base).ok()?;
    Some(TextFile {
        name: base.display().to_string(),
        text,
    })
}

/// I⁰ of the deck's base model.
fn reference_inertia(base: &TextFile) -> Option<f64> {
    let setup = crate::config::load(&base.text, &base.name, &[]).ok()?;
    Some(setup.params.reference_inertia())
}

/// The runs given for one deck (Dakota first): per solver its tabular file, summary JSON and
/// log, each optional (a run needs its tabular file).
fn solver_runs(
    dakota: [&Option<PathBuf>; 3],
    builtin: [&Option<PathBuf>; 3],
) -> Result<Vec<SolverRun>> {
    let mut runs = Vec::new();
    for (solver, [tab, json, log]) in [(Solver::Dakota, dakota), (Solver::Builtin, builtin)] {
        let who = if solver == Solver::Dakota {
            "Dakota"
        } else {
            "built-in"
        };
        if let Some(t) = read_opt(tab, &format!("{who} tabular file"))? {
            runs.push(SolverRun {
                solver,
                tabular: t,
                summary: read_opt(json, &format!("{who} summary JSON"))?,
                log: read_opt(log, &format!("{who} log"))?,
            });
        }
    }
    Ok(runs)
}

/// The band deck's inputs: its runs, and from its base configuration the band frequencies,
/// the target ratio and I⁰.
fn band_input(a: &ReproduceArgs) -> Result<Option<BandFitInput>> {
    let runs = solver_runs(
        [
            &a.band_dakota_tabular,
            &a.band_dakota_json,
            &a.band_dakota_log,
        ],
        [
            &a.band_builtin_tabular,
            &a.band_builtin_json,
            &a.band_builtin_log,
        ],
    )?;
    if runs.is_empty() {
        return Ok(None);
    }
    let deck_path = a.band_deck.clone().ok_or_else(|| {
        InputError(
            "--band-deck is required with --band-dakota-tabular / --band-builtin-tabular".into(),
        )
    })?;
    let deck = read(&deck_path, "band calibration deck")?;
    let base = base_config(&deck_path, &deck.text).ok_or_else(|| {
        InputError(format!(
            "{}: cannot read the base configuration named by its analysis driver's --config",
            deck_path.display()
        ))
    })?;
    let raw = crate::config::parse_raw(&base.text, &base.name, &[]).map_err(super::input)?;
    let freqs_mhz = raw
        .analysis
        .as_ref()
        .map(|s| s.band_freqs_mhz.clone())
        .unwrap_or_default();
    if freqs_mhz.is_empty() {
        return Err(InputError(format!(
            "{}: [analysis] band_freqs_mhz is empty: the band deck's base configuration lists its frequencies there",
            base.name
        ))
        .into());
    }
    let target_ratio = raw
        .dakota
        .as_ref()
        .map(|d| d.targets.ratio)
        .unwrap_or(1.9304);
    let name = deck_path
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_else(|| deck.name.clone());
    Ok(Some(BandFitInput {
        reference_inertia: reference_inertia(&base),
        deck: TextFile {
            name,
            text: deck.text,
        },
        freqs_mhz,
        target_ratio,
        runs,
        dakota_absent: a.band_dakota_absent.clone(),
    }))
}

fn write_study(out: &Path, s: &StudyOutput) -> Result<()> {
    for t in &s.tables {
        write_atomic(&out.join(format!("{}.csv", t.name)), t.csv.as_bytes())?;
    }
    for f in &s.figures {
        let png = render_png(&f.figure, f.width, f.height)
            .with_context(|| format!("rendering {}.png", f.name))?;
        if png.len() > 300_000 {
            eprintln!(
                "mlsm reproduce: warning: {}.png is {} KB (> 300 KB)",
                f.name,
                png.len() / 1000
            );
        }
        write_atomic(&out.join(format!("{}.png", f.name)), &png)?;
        let svg = render_svg(&f.figure, f.width, f.height)
            .with_context(|| format!("rendering {}.svg", f.name))?;
        write_atomic(&out.join(format!("{}.svg", f.name)), svg.as_bytes())?;
        let data = f
            .figure
            .data_csv()
            .with_context(|| format!("data of {}", f.name))?;
        write_atomic(&out.join(format!("{}.data.csv", f.name)), data.as_bytes())?;
    }
    Ok(())
}

pub fn run(a: ReproduceArgs) -> Result<()> {
    a.threads.install()?;
    let all = studies();
    if a.list {
        for s in &all {
            println!("{:<10} {}", s.name, s.title);
        }
        println!("{HISTORY:<10} Calibration history (Fig. 12 analogue; needs the calibration runs' files)");
        println!("{CALIB_BAND:<10} The calibrated lattices across the band, stop band, static constants (needs the runs' files)");
        println!("{BAND_FIT:<10} Multi-frequency calibration: the band fit (needs the band deck's runs' files)");
        return Ok(());
    }
    for o in &a.only {
        if o != HISTORY && o != CALIB_BAND && o != BAND_FIT && !all.iter().any(|s| s.name == o) {
            let names: Vec<&str> = all
                .iter()
                .map(|s| s.name)
                .chain([HISTORY, CALIB_BAND, BAND_FIT])
                .collect();
            return Err(InputError(format!(
                "--only {o}: no such study; available: {}",
                names.join(", ")
            ))
            .into());
        }
    }
    let selected = |name: &str| a.only.is_empty() || a.only.iter().any(|o| o == name);
    let scale = if a.quick { Scale::Quick } else { Scale::Full };
    std::fs::create_dir_all(&a.out)
        .with_context(|| format!("cannot create the output directory {}", a.out.display()))?;
    // Read every input before the long runs, so a missing file fails at once.
    let history_input = if selected(HISTORY) || selected(CALIB_BAND) {
        if a.dakota_tabular.is_none() && a.builtin_tabular.is_none() {
            None
        } else {
            let deck_path = a.deck.clone().ok_or_else(|| {
                InputError("--deck is required with --dakota-tabular / --builtin-tabular".into())
            })?;
            let deck = read(&deck_path, "calibration deck")?;
            let base = base_config(&deck_path, &deck.text);
            let i0 = base.as_ref().and_then(reference_inertia);
            let runs = solver_runs(
                [&a.dakota_tabular, &a.dakota_json, &a.dakota_log],
                [&a.builtin_tabular, &a.builtin_json, &a.builtin_log],
            )?;
            let deck_name = deck_path
                .file_name()
                .map(|n| n.to_string_lossy().to_string())
                .unwrap_or_else(|| deck.name.clone());
            Some(HistoryInput {
                deck: TextFile {
                    name: deck_name,
                    text: deck.text,
                },
                reference_inertia: i0,
                runs,
                dakota_absent: a.dakota_absent.clone(),
                base_config: base,
            })
        }
    } else {
        None
    };
    let band = if selected(BAND_FIT) {
        band_input(&a)?
    } else {
        None
    };
    let t_all = Instant::now();
    let chosen: Vec<_> = all.iter().filter(|s| selected(s.name)).collect();
    let n = chosen.len()
        + if history_input.is_some() {
            [HISTORY, CALIB_BAND].iter().filter(|s| selected(s)).count()
        } else {
            0
        }
        + usize::from(band.is_some());
    let mut results = Vec::new();
    let mut skipped = Vec::new();
    for (k, s) in chosen.iter().enumerate() {
        let t0 = Instant::now();
        let output = (s.run)(scale).with_context(|| format!("study {}", s.name))?;
        let secs = t0.elapsed().as_secs_f64();
        write_study(&a.out, &output)?;
        eprintln!(
            "mlsm reproduce: [{}/{n}] {:<10} {:>7.1} s  ({} figures, {} tables, {} report rows)",
            k + 1,
            s.name,
            secs,
            output.figures.len(),
            output.tables.len(),
            output.rows.len()
        );
        results.push(StudyResult {
            name: s.name.to_string(),
            title: s.title.to_string(),
            output,
            seconds: secs,
        });
    }
    let solver_note = match &history_input {
        Some(h) => {
            let version = h
                .runs
                .iter()
                .filter(|r| r.solver == Solver::Dakota)
                .filter_map(|r| r.log.as_ref())
                .find_map(|l| {
                    l.text
                        .lines()
                        .find(|x| x.starts_with("Dakota version"))
                        .map(|x| x.trim_end_matches('.').to_string())
                });
            if h.runs.iter().any(|r| r.solver == Solver::Dakota) {
                format!(
                    "the real Dakota ({}) ran the deck `{}`; the built-in Levenberg–Marquardt \
                     solver ran the same deck for comparison{}",
                    version.unwrap_or_else(|| "version not in the log".into()),
                    h.deck.name,
                    if h.runs.iter().any(|r| r.solver == Solver::Builtin) {
                        ""
                    } else {
                        " (not given here)"
                    }
                )
            } else {
                format!(
                    "the built-in Levenberg–Marquardt solver ran the deck `{}`; Dakota was not used ({})",
                    h.deck.name,
                    h.dakota_absent.as_deref().unwrap_or("no Dakota tabular file given")
                )
            }
        }
        None => "no calibration was run (no tabular file given to `mlsm reproduce`)".to_string(),
    };
    // A malformed input file is bad input (exit code 2), named by the error.
    let input_error = |study: &str, e: ReproduceError| match e {
        ReproduceError::Input { .. } => anyhow::Error::from(InputError(e.to_string())),
        e => anyhow::Error::from(e).context(format!("study {study}")),
    };
    let history_studies: [(&str, &str); 2] = [
        (HISTORY, "Calibration history (the analogue of Fig. 12)"),
        (
            CALIB_BAND,
            "The calibrated lattice across the band: c_P/c_S(f), stop band, static constants",
        ),
    ];
    let mut done = chosen.len();
    for (name, title) in history_studies {
        if !selected(name) {
            continue;
        }
        let Some(h) = &history_input else {
            skipped.push((
                name.to_string(),
                "no calibration tabular file given (scripts/reproduce runs the decks)".to_string(),
            ));
            continue;
        };
        let t0 = Instant::now();
        let output = if name == HISTORY {
            history::study(h)
        } else {
            calib_band::study(h, scale)
        }
        .map_err(|e| input_error(name, e))?;
        let secs = t0.elapsed().as_secs_f64();
        write_study(&a.out, &output)?;
        done += 1;
        eprintln!("mlsm reproduce: [{done}/{n}] {name:<10} {secs:>7.1} s  (from the runs' files)");
        results.push(StudyResult {
            name: name.into(),
            title: title.into(),
            output,
            seconds: secs,
        });
    }
    if let Some(b) = &band {
        let t0 = Instant::now();
        let output = band_fit::study(b).map_err(|e| match e {
            ReproduceError::Input { .. } => anyhow::Error::from(InputError(e.to_string())),
            e => anyhow::Error::from(e).context("study band_fit"),
        })?;
        let secs = t0.elapsed().as_secs_f64();
        write_study(&a.out, &output)?;
        eprintln!("mlsm reproduce: [{n}/{n}] {BAND_FIT:<10} {secs:>7.1} s  (from the runs' files)");
        results.push(StudyResult {
            name: BAND_FIT.into(),
            title: "Multi-frequency calibration: c_P/c_S against copper across the source band"
                .into(),
            output,
            seconds: secs,
        });
    } else if selected(BAND_FIT) {
        skipped.push((
            BAND_FIT.to_string(),
            "no band calibration tabular file given (scripts/reproduce runs the band deck)"
                .to_string(),
        ));
    }
    let rows: Vec<_> = results.iter().flat_map(|r| r.output.rows.iter()).collect();
    let mut ids = std::collections::BTreeSet::new();
    for r in &rows {
        if !ids.insert(r.id.as_str()) {
            anyhow::bail!("two report rows share the id `{}`", r.id);
        }
    }
    let table = report::table_csv(&rows);
    let mut cmd: Vec<String> = std::env::args().collect();
    if let Some(first) = cmd.first_mut() {
        *first = "mlsm".into();
    }
    let meta = ReportMeta {
        scale,
        solver_note,
        threads: rayon::current_num_threads(),
        total_seconds: t_all.elapsed().as_secs_f64(),
        skipped,
        command: cmd.join(" "),
    };
    let md = report::report_markdown(&results, &meta);
    write_atomic(&a.out.join("report_table.csv"), table.as_bytes())?;
    write_atomic(&a.out.join("REPORT.md"), md.as_bytes())?;
    eprintln!(
        "mlsm reproduce: wrote {} ({} studies, {} report rows) in {:.1} s",
        a.out.join("REPORT.md").display(),
        results.len(),
        rows.len(),
        meta.total_seconds
    );
    Ok(())
}
