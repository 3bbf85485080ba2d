//! `mlsm analyze OUT_DIR`: the analysis of an earlier run, from its `config.toml` and
//! `traces.csv`, written as `picks.csv`, `velocities.csv`, `ratios.csv`, `analysis.json` and
//! `spectra.csv` (the same files `mlsm run` writes when the config has an `[analysis]` table);
//! with `--plot` also the run's figures (`mlsm plot`) drawn with these results.
//!
//! In a pipeline, `mlsm analyze --config CONFIG -` reads the traces from stdin (the stdout of
//! `mlsm run CONFIG`) and, without `--out DIR`, writes analysis.json to stdout; `--out -`
//! does the same for an OUT_DIR.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use clap::Args;

use super::{emit, is_stdio, read_input, InputError, STDIN_NAME};
use crate::analysis::spectra::{receiver_spectra, Component};
use crate::analysis::{analyze, Analysis, AnalysisSettings};
use crate::config;
use crate::io::{self, read, tables, write_atomic};
use crate::sim::run::Traces;

#[derive(Args, Debug)]
pub struct AnalyzeArgs {
    /// Output directory of an earlier `mlsm run`, holding its config.toml and traces.csv; `-`
    /// reads traces.csv from stdin (then --config is needed).
    #[arg(value_name = "OUT_DIR")]
    pub dir: PathBuf,
    /// The run's configuration, instead of OUT_DIR/config.toml; `-` reads it from stdin.
    #[arg(long, value_name = "CONFIG")]
    pub config: Option<PathBuf>,
    /// Write the results here instead of OUT_DIR (created if missing); `-` writes
    /// analysis.json to stdout, which is the default when the traces come from stdin.
    #[arg(long, short)]
    pub out: Option<PathBuf>,
    /// Change an analysis setting, e.g. `--set analysis.s_pick.fraction=0.3` (repeatable).
    /// Only `analysis.*` keys: the rest of the configuration made the traces.
    #[arg(long = "set", value_name = "analysis.KEY=VALUE")]
    pub overrides: Vec<String>,
    /// Highest frequency written to spectra.csv (MHz); default: every bin up to Nyquist.
    #[arg(long, value_name = "MHZ")]
    pub spectra_fmax_mhz: Option<f64>,
    /// No summary line on stderr.
    #[arg(long, short)]
    pub quiet: bool,
    /// Also draw the run's figures with these results (as `mlsm plot` does), into the
    /// results' directory.
    #[arg(long)]
    pub plot: bool,
}

pub fn run(a: AnalyzeArgs) -> Result<()> {
    for o in &a.overrides {
        let key = o.split_once('=').map(|(k, _)| k.trim()).unwrap_or(o);
        if !key.starts_with("analysis.") {
            return Err(InputError(format!(
                "--set {o}: only analysis.* keys can be changed by mlsm analyze (the other keys made the traces; re-run mlsm run for those)"
            ))
            .into());
        }
    }
    if let Some(f) = a.spectra_fmax_mhz {
        if !(f.is_finite() && f > 0.0) {
            return Err(InputError(format!(
                "--spectra-fmax-mhz {f}: must be a finite frequency > 0 (MHz)"
            ))
            .into());
        }
    }
    let traces_in = is_stdio(&a.dir);
    let (text, name) = match &a.config {
        Some(c) if traces_in && is_stdio(c) => {
            return Err(InputError(
                "OUT_DIR `-` and --config `-` both read stdin: give the configuration as a file"
                    .into(),
            )
            .into())
        }
        Some(c) => read_input(c, "config")?,
        None if traces_in => {
            return Err(InputError(
                "traces from stdin (`-`) need the run's configuration: give --config CONFIG".into(),
            )
            .into())
        }
        None => {
            let cfg_path = a.dir.join("config.toml");
            let text = std::fs::read_to_string(&cfg_path).map_err(|e| {
                InputError(format!(
                    "cannot read {} (mlsm analyze needs the output directory of mlsm run): {e}",
                    cfg_path.display()
                ))
            })?;
            (text, cfg_path.display().to_string())
        }
    };
    if a.plot && traces_in {
        return Err(InputError(
            "--plot draws from the run's files: give its OUT_DIR, not `-`".into(),
        )
        .into());
    }
    let setup = config::load(&text, &name, &a.overrides).map_err(|e| InputError(e.to_string()))?;
    let settings = setup.analysis_settings();
    let (body, tr_name) = if traces_in {
        read_input(&a.dir, "traces")?
    } else {
        let tr_path = a.dir.join("traces.csv");
        let body = std::fs::read_to_string(&tr_path)
            .map_err(|e| InputError(format!("cannot read {}: {e}", tr_path.display())))?;
        (body, tr_path.display().to_string())
    };
    let table = read::parse_traces_csv(&body).map_err(|e| InputError(format!("{tr_name}: {e}")))?;
    drop(body);
    let traces = read::traces_for_setup(table, &setup).map_err(|e| {
        let what = if traces_in {
            STDIN_NAME.into()
        } else {
            a.dir.display().to_string()
        };
        InputError(format!("{what}: {e}"))
    })?;
    let an = analyze(&setup, &traces, &settings).map_err(|e| InputError(e.to_string()))?;
    let out = match &a.out {
        Some(o) if !is_stdio(o) => o.clone(),
        None if !traces_in => a.dir.clone(),
        _ => {
            emit(&analysis_json(&an, &settings)?)?;
            if !a.quiet {
                summary(&an, "stdout");
            }
            return Ok(());
        }
    };
    if out.exists() && !out.is_dir() {
        return Err(InputError(format!(
            "--out {} exists and is not a directory",
            out.display()
        ))
        .into());
    }
    std::fs::create_dir_all(&out).with_context(|| format!("cannot create {}", out.display()))?;
    write_analysis_files(&out, &traces, &an, &settings, a.spectra_fmax_mhz)?;
    if a.plot {
        let dirs = super::plot::PlotDirs {
            run: &a.dir,
            analysis: &out,
            out: &out,
        };
        let written = super::plot::plot_run(&dirs, Default::default(), a.quiet)?;
        super::plot::report(&written, &out, a.quiet);
    }
    if !a.quiet {
        summary(&an, &out.display().to_string());
    }
    Ok(())
}

/// The one-line summary on stderr.
fn summary(an: &Analysis, dest: &str) {
    let v = |f: &crate::analysis::FitOutcome| {
        f.velocity()
            .map(|v| format!("{v:.4}"))
            .unwrap_or_else(|| "none".into())
    };
    eprintln!(
        "c_P = {}, c_S = {} ({} receivers), c_R = {} km/s → {dest}",
        v(&an.p),
        v(&an.s),
        serde_json::to_value(an.ps_group)
            .ok()
            .and_then(|x| x.as_str().map(String::from))
            .unwrap_or_default(),
        v(&an.r),
    );
}

/// The analysis files: picks.csv, velocities.csv, ratios.csv, analysis.json and spectra.csv
/// (normalised amplitude spectra of every receiver's u_y, Figs. 4b and 5b).
pub fn write_analysis_files(
    dir: &Path,
    traces: &Traces,
    an: &Analysis,
    settings: &AnalysisSettings,
    spectra_fmax_mhz: Option<f64>,
) -> Result<()> {
    write_atomic(&dir.join("picks.csv"), io::picks_csv(an).as_bytes())?;
    write_atomic(
        &dir.join("velocities.csv"),
        tables::velocities_csv(an).as_bytes(),
    )?;
    write_atomic(&dir.join("ratios.csv"), tables::ratios_csv(an).as_bytes())?;
    let body = analysis_json(an, settings)?;
    write_atomic(&dir.join("analysis.json"), body.as_bytes())?;
    let sp = receiver_spectra(traces, Component::Uy)?;
    write_atomic(
        &dir.join("spectra.csv"),
        tables::spectra_csv(&sp, spectra_fmax_mhz).as_bytes(),
    )?;
    Ok(())
}

/// analysis.json: the analysis with its settings and units.
pub fn analysis_json(an: &Analysis, settings: &AnalysisSettings) -> Result<String> {
    let mut v = serde_json::to_value(an)?;
    if let Some(obj) = v.as_object_mut() {
        obj.insert("settings".into(), serde_json::to_value(settings)?);
        obj.insert(
            "units".into(),
            serde_json::json!({
                "time": "us", "distance": "mm", "velocity": "km/s",
                "amplitude": "mm (displacement)", "window_speeds": "km/s", "min_span": "mm",
                "ratios": "dimensionless"
            }),
        );
    }
    Ok(serde_json::to_string_pretty(&v)? + "\n")
}
