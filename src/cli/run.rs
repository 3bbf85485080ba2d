//! `mlsm run`: one simulation → files in `--out`; with `--plot` also its figures (`mlsm plot`).
//! Without `--out` (or with `--out -`) the run is a pipeline stage: traces.csv goes to stdout,
//! byte for byte the file's contents, and everything else (progress, warnings, the summary
//! line) to stderr. run.json and config.toml are then not written (the summary line carries
//! the figures; the configuration is the one piped in), the `[analysis]` table is left to
//! `mlsm analyze --config CONFIG -` downstream, and snapshots, which have no place in a
//! stream, are refused before the run (exit 2).

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use serde_json::json;

use super::{progress_allowed, ConfigSource, InputError, ThreadArgs};
use crate::analysis::analyze;
use crate::analysis::dispersion::phase_at_source_frequency;
use crate::config::{estimate, RawConfig, Setup};
use crate::io::{self, write_atomic, write_atomic_with};
use crate::sim::run::RunOutput;

#[derive(Args, Debug)]
pub struct RunArgs {
    #[command(flatten)]
    pub source: ConfigSource,
    /// Output directory (created if missing). Without it (or with `-`), traces.csv goes to
    /// stdout and nothing else is written: no run.json, config.toml or analysis files, and
    /// output.snapshots is refused.
    #[arg(long, short)]
    pub out: Option<PathBuf>,
    #[command(flatten)]
    pub threads: ThreadArgs,
    /// No progress bar.
    #[arg(long, short)]
    pub quiet: bool,
    /// Also draw the run's figures (as `mlsm plot OUT_DIR` does) at the end (needs --out).
    #[arg(long, requires = "out")]
    pub plot: bool,
}

pub fn run(a: RunArgs) -> Result<()> {
    a.threads.install()?;
    let (raw, name) = a.source.load_raw("paper-table2")?;
    let setup = Setup::from_raw(&raw, &name).map_err(super::input)?;
    for w in &setup.warnings {
        eprintln!("warning: {w}");
    }
    let dir = match &a.out {
        Some(d) if !super::is_stdio(d) => d,
        _ => return run_to_stdout(&a, &setup, &raw),
    };
    if dir.exists() && !dir.is_dir() {
        return Err(InputError(format!(
            "--out {} exists and is not a directory",
            dir.display()
        ))
        .into());
    }
    // Analysis settings were checked with the configuration, so a typo costs nothing.
    let analysis_settings = setup.analysis.clone();
    let out = simulate(&setup, a.quiet)?;
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    write_outputs(dir, &setup, &raw.to_toml(), &out)?;
    if let Some(settings) = analysis_settings {
        let an = analyze(&setup, &out.traces, &settings)?;
        super::analyze::write_analysis_files(dir, &out.traces, &an, &settings, None)?;
        // Phase velocities at the source frequency, when the layout allows them (a Ricker
        // source and buried receivers on one ray): what the `*_phase*` Dakota responses use.
        match phase_at_source_frequency(&setup, &out.traces, &settings.phase_windows()) {
            Ok(ph) => {
                let body = serde_json::to_string_pretty(&ph)? + "\n";
                write_atomic(&dir.join("phase.json"), body.as_bytes())?;
            }
            Err(e) if !a.quiet => eprintln!("note: no phase.json: {e}"),
            Err(_) => {}
        }
    }
    if a.plot {
        let dirs = super::plot::PlotDirs {
            run: dir,
            analysis: dir,
            out: dir,
        };
        let written = super::plot::plot_run(&dirs, Default::default(), a.quiet)?;
        super::plot::report(&written, dir, a.quiet);
    }
    if !a.quiet {
        summary(&setup, &out, &dir.display().to_string());
    }
    Ok(())
}

/// The run as a pipeline stage: traces.csv to stdout (see the module documentation).
fn run_to_stdout(a: &RunArgs, setup: &Setup, raw: &RawConfig) -> Result<()> {
    if a.plot {
        return Err(
            InputError("--plot draws into the output directory: give --out DIR".into()).into(),
        );
    }
    if !setup.snapshots.is_empty() {
        return Err(InputError(format!(
            "{}: `output.snapshots` = {:?}: snapshots are files and need --out DIR (stdout \
             carries only traces.csv); give --out or set output.snapshots = []",
            a.source.display_name("paper-table2"),
            raw.output.snapshots
        ))
        .into());
    }
    if setup.analysis.is_some() && !a.quiet {
        eprintln!(
            "note: the [analysis] table is not run without --out; pipe the traces into \
             `mlsm analyze --config CONFIG -`"
        );
    }
    let out = simulate(setup, a.quiet)?;
    super::to_stdout(|w| io::write_traces_csv(w, &out.traces))?;
    if !a.quiet {
        summary(setup, &out, "stdout");
    }
    Ok(())
}

/// The one-line summary on stderr.
fn summary(setup: &Setup, out: &RunOutput, dest: &str) {
    eprintln!(
        "{} nodes, {} steps of {} µs in {:.2} s ({:.1} M node-steps/s), peak memory {} \
         (estimated {}) → {dest}",
        out.stats.nodes,
        out.stats.steps,
        setup.dt,
        out.stats.wall_s,
        out.stats.node_steps_per_s / 1e6,
        io::peak_rss_bytes()
            .map(|b| estimate::bytes(b as f64))
            .unwrap_or_else(|| "unknown".into()),
        estimate::bytes(setup.estimate.total_bytes),
    );
}

/// Run with a progress bar on a terminal when the run is long enough to want one.
pub fn simulate(setup: &Setup, quiet: bool) -> Result<RunOutput> {
    let work = setup.lattice.node_count() as f64 * setup.steps as f64;
    // About a second of work at ~50 M node-steps/s.
    let bar = if progress_allowed(quiet) && work > 5e7 {
        let b = ProgressBar::new(setup.steps);
        b.set_style(
            ProgressStyle::with_template(
                "{spinner} [{elapsed_precise}] {bar:40} {pos}/{len} steps ({eta} left)",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        Some(b)
    } else {
        None
    };
    let result = setup.run(|done, _| {
        if let Some(b) = &bar {
            b.set_position(done);
        }
    });
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    Ok(result?)
}

/// Write a run's files; `config_toml` is the effective configuration.
pub fn write_outputs(dir: &Path, setup: &Setup, config_toml: &str, out: &RunOutput) -> Result<()> {
    write_atomic_with(&dir.join("traces.csv"), |w| {
        io::write_traces_csv(w, &out.traces)
    })?;
    for (k, snap) in out.snapshots.iter().enumerate() {
        let name = format!("snapshot_{k:02}_t{:.3}us.vtu", snap.t);
        write_atomic_with(&dir.join(name), |w| {
            io::vtk::write_snapshot_vtu(w, &setup.lattice, snap)
        })?;
    }
    write_atomic(&dir.join("config.toml"), config_toml.as_bytes())?;
    write_atomic(&dir.join("run.json"), run_json(setup, out).as_bytes())?;
    Ok(())
}

fn run_json(setup: &Setup, out: &RunOutput) -> String {
    let s = &out.stats;
    let e = &s.energy;
    let energy = json!({
        "unit": "kN·mm",
        "samples": e.len(),
        "first_total": e.first().map(|x| x.total),
        "last_total": e.last().map(|x| x.total),
        "max_total": e.iter().map(|x| x.total).fold(None, |m: Option<f64>, v| Some(m.map_or(v, |m| m.max(v)))),
        "last_kinetic_translation": e.last().map(|x| x.kinetic_translation),
        "last_kinetic_rotation": e.last().map(|x| x.kinetic_rotation),
        "last_potential": e.last().map(|x| x.potential),
        "series": e.iter().map(|x| json!({"t_us": x.t, "total": x.total, "kinetic_translation": x.kinetic_translation, "kinetic_rotation": x.kinetic_rotation, "potential": x.potential})).collect::<Vec<_>>(),
    });
    let receivers: Vec<_> = out
        .traces
        .receivers
        .iter()
        .map(|r| json!({"id": r.id, "requested_mm": [r.requested.0, r.requested.1], "snapped_mm": [r.position.0, r.position.1], "offset_mm": r.offset}))
        .collect();
    let v = json!({
        "mlsm_version": env!("CARGO_PKG_VERSION"),
        "dt_us": s.dt,
        "dt_crit_us": s.dt_crit,
        "omega_max_rad_per_us": s.omega_max,
        "steps": s.steps,
        "sample_interval_us": setup.dt * setup.sample_every as f64,
        "nodes": s.nodes,
        "bonds": s.bonds,
        "wall_time_s": s.wall_s,
        "stepping_time_s": s.stepping_s,
        "node_steps_per_s": s.node_steps_per_s,
        "simd": s.simd,
        "threads": rayon::current_num_threads(),
        "peak_rss_bytes": io::peak_rss_bytes(),
        "estimate": setup.estimate,
        "trace_bytes": out.traces.bytes(),
        "energy": energy,
        "receivers": receivers,
        "warnings": setup.warnings,
    });
    serde_json::to_string_pretty(&v).unwrap_or_default() + "\n"
}
