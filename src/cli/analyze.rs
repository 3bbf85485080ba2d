//! `mlsm analyze OUT_DIR`: the analysis of an earlier run, from its `config.toml` and
//! `traces.csv`, written as `picks.csv`, `velocities.csv`, `ratios.csv`, `analysis.json` and
//! `spectra.csv` (the same files `mlsm run` writes when the config has an `[analysis]` table);
//! with `--plot` also the run's figures (`mlsm plot`) drawn with these results.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use clap::Args;

use super::InputError;
use crate::analysis::spectra::{receiver_spectra, Component};
use crate::analysis::{analyze, Analysis, AnalysisSettings};
use crate::config;
use crate::io::{self, read, tables, write_atomic};
use crate::sim::run::Traces;

#[derive(Args, Debug)]
pub struct AnalyzeArgs {
    /// Output directory of an earlier `mlsm run`, holding its config.toml and traces.csv.
    #[arg(value_name = "OUT_DIR")]
    pub dir: PathBuf,
    /// Write the results here instead of OUT_DIR (created if missing).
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
    let cfg_path = a.dir.join("config.toml");
    let text = std::fs::read_to_string(&cfg_path).map_err(|e| {
        InputError(format!(
            "cannot read {} (mlsm analyze needs the output directory of mlsm run): {e}",
            cfg_path.display()
        ))
    })?;
    let name = cfg_path.display().to_string();
    let setup = config::load(&text, &name, &a.overrides).map_err(|e| InputError(e.to_string()))?;
    let settings = setup.analysis_settings();
    let tr_path = a.dir.join("traces.csv");
    let body = std::fs::read_to_string(&tr_path)
        .map_err(|e| InputError(format!("cannot read {}: {e}", tr_path.display())))?;
    let table = read::parse_traces_csv(&body)
        .map_err(|e| InputError(format!("{}: {e}", tr_path.display())))?;
    let traces = read::traces_for_setup(table, &setup)
        .map_err(|e| InputError(format!("{}: {e}", a.dir.display())))?;
    let an = analyze(&setup, &traces, &settings).map_err(|e| InputError(e.to_string()))?;
    let out = a.out.clone().unwrap_or_else(|| a.dir.clone());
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
        let v = |f: &crate::analysis::FitOutcome| {
            f.velocity()
                .map(|v| format!("{v:.4}"))
                .unwrap_or_else(|| "none".into())
        };
        eprintln!(
            "c_P = {}, c_S = {} ({} receivers), c_R = {} km/s → {}",
            v(&an.p),
            v(&an.s),
            serde_json::to_value(an.ps_group)
                .ok()
                .and_then(|x| x.as_str().map(String::from))
                .unwrap_or_default(),
            v(&an.r),
            out.display()
        );
    }
    Ok(())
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
    let body = serde_json::to_string_pretty(&v)? + "\n";
    write_atomic(&dir.join("analysis.json"), body.as_bytes())?;
    let sp = receiver_spectra(traces, Component::Uy)?;
    write_atomic(
        &dir.join("spectra.csv"),
        tables::spectra_csv(&sp, spectra_fmax_mhz).as_bytes(),
    )?;
    Ok(())
}
