//! `mlsm run`: one simulation → files in `--out`; with `--plot` also its figures (`mlsm plot`).

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use serde_json::json;

use super::{progress_allowed, ConfigSource, InputError, ThreadArgs};
use crate::analysis::analyze;
use crate::analysis::dispersion::phase_at_source_frequency;
use crate::config::Setup;
use crate::io::{self, write_atomic};
use crate::sim::run::RunOutput;

#[derive(Args, Debug)]
pub struct RunArgs {
    #[command(flatten)]
    pub source: ConfigSource,
    /// Output directory (created if missing).
    #[arg(long, short)]
    pub out: PathBuf,
    #[command(flatten)]
    pub threads: ThreadArgs,
    /// No progress bar.
    #[arg(long, short)]
    pub quiet: bool,
    /// Also draw the run's figures (as `mlsm plot OUT_DIR` does) at the end.
    #[arg(long)]
    pub plot: bool,
}

pub fn run(a: RunArgs) -> Result<()> {
    a.threads.install()?;
    let (raw, name) = a.source.load_raw("paper-table2")?;
    let setup = Setup::from_raw(&raw, &name).map_err(super::input)?;
    for w in &setup.warnings {
        eprintln!("warning: {w}");
    }
    if a.out.exists() && !a.out.is_dir() {
        return Err(InputError(format!(
            "--out {} exists and is not a directory",
            a.out.display()
        ))
        .into());
    }
    // Analysis settings were checked with the configuration, so a typo costs nothing.
    let analysis_settings = setup.analysis.clone();
    let out = simulate(&setup, a.quiet)?;
    std::fs::create_dir_all(&a.out)
        .with_context(|| format!("cannot create {}", a.out.display()))?;
    write_outputs(&a.out, &setup, &raw.to_toml(), &out)?;
    if let Some(settings) = analysis_settings {
        let an = analyze(&setup, &out.traces, &settings)?;
        super::analyze::write_analysis_files(&a.out, &out.traces, &an, &settings, None)?;
        // Phase velocities at the source frequency, when the layout allows them (a Ricker
        // source and buried receivers on one ray): what the `*_phase*` Dakota responses use.
        match phase_at_source_frequency(&setup, &out.traces, &settings.phase_windows()) {
            Ok(ph) => {
                let body = serde_json::to_string_pretty(&ph)? + "\n";
                write_atomic(&a.out.join("phase.json"), body.as_bytes())?;
            }
            Err(e) if !a.quiet => eprintln!("note: no phase.json: {e}"),
            Err(_) => {}
        }
    }
    if a.plot {
        let dirs = super::plot::PlotDirs {
            run: &a.out,
            analysis: &a.out,
            out: &a.out,
        };
        let written = super::plot::plot_run(&dirs, Default::default(), a.quiet)?;
        super::plot::report(&written, &a.out, a.quiet);
    }
    if !a.quiet {
        eprintln!(
            "{} nodes, {} steps of {} µs in {:.2} s ({:.1} M node-steps/s) → {}",
            out.stats.nodes,
            out.stats.steps,
            setup.dt,
            out.stats.wall_s,
            out.stats.node_steps_per_s / 1e6,
            a.out.display()
        );
    }
    Ok(())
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
    write_atomic(
        &dir.join("traces.csv"),
        io::traces_csv(&out.traces).as_bytes(),
    )?;
    for (k, snap) in out.snapshots.iter().enumerate() {
        let name = format!("snapshot_{k:02}_t{:.3}us.vtu", snap.t);
        write_atomic(
            &dir.join(name),
            io::vtk::snapshot_vtu(&setup.lattice, snap).as_bytes(),
        )?;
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
        "trace_bytes": out.traces.bytes(),
        "energy": energy,
        "receivers": receivers,
        "warnings": setup.warnings,
    });
    serde_json::to_string_pretty(&v).unwrap_or_default() + "\n"
}
