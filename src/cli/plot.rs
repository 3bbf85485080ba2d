//! `mlsm plot OUT_DIR`: the pictures of an earlier run, drawn from its files with no re-run
//! (`mlsm run --plot` and `mlsm analyze --plot` call the same code at their end):
//! - `record_section.png`/`.svg` from `traces.csv`, with the picks of `picks.csv` and the
//!   moveout lines of `velocities.csv` when the run was analysed;
//! - `spectra.png` from `spectra.csv` (analysed runs);
//! - `snapshot_NN_tT.png` from each `snapshot_NN_tT.vtu` that `config.toml` asks for;
//! - `energy.png` from the energy series of `run.json`, when the run sampled it.
//!
//! `config.toml` (the run's effective configuration) gives the inputs of the titles, the
//! source position and the receivers; it and `traces.csv` are required. A missing optional
//! file leaves its figure out with a note on stderr.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use clap::{Args, ValueEnum};

use super::InputError;
use crate::analysis::window_speeds;
use crate::config::{self, Setup};
use crate::io::{read, write_atomic};
use crate::plot::run::read::{
    parse_picks_csv, parse_run_json_energy, parse_spectra_csv, parse_velocities_csv, parse_vtu,
    RunFileError,
};
use crate::plot::run::{
    energy_figure, record_section, snapshot_figure, snapshot_size, spectra_figure, Normalisation,
    Quantity, RunInputs, SectionTrace, LINE_SIZE,
};
use crate::plot::{render_png, render_svg, Figure};

#[derive(Args, Debug)]
pub struct PlotArgs {
    /// Output directory of an earlier `mlsm run` (config.toml and traces.csv; picks.csv,
    /// velocities.csv, spectra.csv, snapshot_*.vtu and run.json when present).
    #[arg(value_name = "OUT_DIR")]
    pub dir: PathBuf,
    /// Write the figures here instead of OUT_DIR (created if missing).
    #[arg(long, short)]
    pub out: Option<PathBuf>,
    #[command(flatten)]
    pub style: PlotStyle,
    /// No list of the written files on stderr.
    #[arg(long, short)]
    pub quiet: bool,
}

/// What the record section and the snapshots show.
#[derive(Args, Debug, Clone, Copy)]
pub struct PlotStyle {
    /// Component of the record section and the snapshots.
    #[arg(long, value_enum, default_value_t = ComponentArg::Uy)]
    pub component: ComponentArg,
    /// Scale each trace to its own peak (`trace`) or all traces by one factor (`common`).
    #[arg(long, value_enum, default_value_t = NormArg::Trace)]
    pub normalise: NormArg,
}

impl Default for PlotStyle {
    fn default() -> Self {
        Self {
            component: ComponentArg::Uy,
            normalise: NormArg::Trace,
        }
    }
}

#[derive(ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum ComponentArg {
    /// Horizontal displacement u_x (mm).
    Ux,
    /// Vertical displacement u_y (mm).
    Uy,
    /// Rotation θ (rad).
    Theta,
}

#[derive(ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum NormArg {
    /// Each trace scaled to its own peak.
    Trace,
    /// One factor for all traces.
    Common,
}

/// Where `plot_run` reads and writes: the run's files, the analysis files (the run directory
/// or `mlsm analyze --out`) and the figures.
pub struct PlotDirs<'a> {
    pub run: &'a Path,
    pub analysis: &'a Path,
    pub out: &'a Path,
}

pub fn run(a: PlotArgs) -> Result<()> {
    let out = a.out.clone().unwrap_or_else(|| a.dir.clone());
    let written = plot_run(
        &PlotDirs {
            run: &a.dir,
            analysis: &a.dir,
            out: &out,
        },
        a.style,
        a.quiet,
    )?;
    report(&written, &out, a.quiet);
    Ok(())
}

/// The summary line of the written figures on stderr.
pub fn report(written: &[PathBuf], out: &Path, quiet: bool) {
    if quiet {
        return;
    }
    let names: Vec<String> = written
        .iter()
        .filter_map(|p| p.file_name().map(|n| n.to_string_lossy().into_owned()))
        .collect();
    eprintln!("figures: {} → {}", names.join(", "), out.display());
}

/// Read a file the figures need; a missing or unreadable one is bad input naming it.
fn read_text(path: &Path, why: &str) -> Result<String> {
    std::fs::read_to_string(path)
        .map_err(|e| InputError(format!("cannot read {}{why}: {e}", path.display())).into())
}

/// Read an optional file: `None` when it does not exist.
fn read_optional(path: &Path) -> Result<Option<String>> {
    match std::fs::read_to_string(path) {
        Ok(t) => Ok(Some(t)),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(InputError(format!("cannot read {}: {e}", path.display())).into()),
    }
}

fn bad_file(path: &Path, e: RunFileError) -> anyhow::Error {
    InputError(format!("{}: {e}", path.display())).into()
}

/// The run's key inputs for the titles.
pub fn run_inputs(setup: &Setup) -> RunInputs {
    let p = &setup.params;
    RunInputs {
        spacing_mm: p.d,
        stiffness_ratio: p.ks / p.kn,
        inertia_ratio: p.inertia / (p.mass * p.d * p.d / 8.0),
        zeta: setup.zeta,
        frequency_mhz: setup.source.map_or(f64::NAN, |s| s.wavelet.frequency()),
    }
}

/// Draw every figure the files in `dirs.run` / `dirs.analysis` allow into `dirs.out`; returns
/// the written paths.
pub fn plot_run(dirs: &PlotDirs, style: PlotStyle, quiet: bool) -> Result<Vec<PathBuf>> {
    let note = |m: String| {
        if !quiet {
            eprintln!("note: {m}");
        }
    };
    if !dirs.run.is_dir() {
        return Err(InputError(format!(
            "{} is not a directory (mlsm plot needs the output directory of mlsm run)",
            dirs.run.display()
        ))
        .into());
    }
    let cfg_path = dirs.run.join("config.toml");
    let text = read_text(
        &cfg_path,
        " (mlsm plot needs the output directory of mlsm run, which holds config.toml and traces.csv)",
    )?;
    let setup = config::load(&text, &cfg_path.display().to_string(), &[])
        .map_err(|e| InputError(e.to_string()))?;
    let tr_path = dirs.run.join("traces.csv");
    let body = read_text(&tr_path, "")?;
    let table = read::parse_traces_csv(&body)
        .map_err(|e| InputError(format!("{}: {e}", tr_path.display())))?;
    let traces = read::traces_for_setup(table, &setup)
        .map_err(|e| InputError(format!("{}: {e}", tr_path.display())))?;
    let q = match style.component {
        ComponentArg::Ux => Quantity::Ux,
        ComponentArg::Uy => Quantity::Uy,
        ComponentArg::Theta => Quantity::Theta,
    };
    let norm = match style.normalise {
        NormArg::Trace => Normalisation::PerTrace,
        NormArg::Common => Normalisation::Common,
    };
    let inputs = run_inputs(&setup);
    let lat = &setup.lattice;
    let source = setup.source.map_or((0.0, 0.0), |s| lat.position(s.node));
    let on_surface = |node: usize| {
        lat.surface_row
            .is_some_and(|row| node < lat.exists.len() && lat.coords(node).1 == row as isize)
    };
    let section: Vec<SectionTrace> = traces
        .receivers
        .iter()
        .enumerate()
        .map(|(k, r)| SectionTrace {
            id: r.id.clone(),
            distance_mm: (r.position.0 - source.0).hypot(r.position.1 - source.1),
            surface: on_surface(r.node),
            values: traces.component(k, q.column()),
        })
        .collect();

    // The analysis files, when present.
    let picks_path = dirs.analysis.join("picks.csv");
    let picks = match read_optional(&picks_path)? {
        Some(t) => Some(parse_picks_csv(&t).map_err(|e| bad_file(&picks_path, e))?),
        None => None,
    };
    let vel_path = dirs.analysis.join("velocities.csv");
    let fits = match read_optional(&vel_path)? {
        Some(t) => parse_velocities_csv(&t).map_err(|e| bad_file(&vel_path, e))?,
        None => Vec::new(),
    };
    let spectra = {
        let p = dirs.analysis.join("spectra.csv");
        match read_optional(&p)? {
            Some(t) => Some(parse_spectra_csv(&t).map_err(|e| bad_file(&p, e))?),
            None => None,
        }
    };
    let run_json = dirs.run.join("run.json");
    let energy = match read_optional(&run_json)? {
        Some(t) => Some(parse_run_json_energy(&t).map_err(|e| bad_file(&run_json, e))?),
        None => None,
    };
    // Every snapshot config.toml asks for, before anything is written.
    let snapshot_files = snapshot_files(dirs.run, setup.snapshots.len())?;
    let mut snapshots = Vec::with_capacity(snapshot_files.len());
    for path in &snapshot_files {
        let text = read_text(path, "")?;
        let v = parse_vtu(&text).map_err(|e| bad_file(path, e))?;
        if v.x.len() != lat.node_count() {
            return Err(InputError(format!(
                "{}: {} points, but the lattice of config.toml has {} nodes",
                path.display(),
                v.x.len(),
                lat.node_count()
            ))
            .into());
        }
        if !v.point_data.contains_key(q.vtu_array()) {
            return Err(InputError(format!(
                "{}: no point-data array {} (mlsm run writes ux_mm, uy_mm and theta_rad)",
                path.display(),
                q.vtu_array()
            ))
            .into());
        }
        snapshots.push(v);
    }

    if dirs.out.exists() && !dirs.out.is_dir() {
        return Err(InputError(format!(
            "--out {} exists and is not a directory",
            dirs.out.display()
        ))
        .into());
    }
    std::fs::create_dir_all(dirs.out)
        .with_context(|| format!("cannot create {}", dirs.out.display()))?;
    let mut written = Vec::new();
    let fig = record_section(
        &inputs,
        &traces.times,
        &section,
        q,
        norm,
        picks.as_deref(),
        &fits,
    );
    write_figure(
        dirs.out,
        "record_section",
        &fig,
        LINE_SIZE,
        true,
        &mut written,
    )?;
    match &spectra {
        Some(sp) => {
            let distance_of = |id: &str| section.iter().find(|t| t.id == id).map(|t| t.distance_mm);
            let fig = spectra_figure(&inputs, sp, &distance_of);
            write_figure(dirs.out, "spectra", &fig, LINE_SIZE, false, &mut written)?;
        }
        None => note(format!(
            "no spectra.png: {} does not exist (mlsm analyze writes it)",
            dirs.analysis.join("spectra.csv").display()
        )),
    }
    // Colour limits leave out one S wavelength around the source (see snapshot_figure).
    let exclude_mm = window_speeds(&setup)
        .map(|s| s.c_s_relaxed / inputs.frequency_mhz)
        .ok()
        .filter(|r| r.is_finite() && *r > 0.0)
        .unwrap_or(1.5);
    for (path, v) in snapshot_files.iter().zip(snapshots) {
        let stem = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "snapshot".into());
        let size = snapshot_size(&v.x, &v.y);
        let values = v.point_data.get(q.vtu_array()).cloned().unwrap_or_default();
        let fig = snapshot_figure(&inputs, v.time_us, v.x, v.y, values, q, source, exclude_mm);
        write_figure(dirs.out, &stem, &fig, size, false, &mut written)?;
    }
    match energy {
        Some(e) if !e.is_empty() => {
            let fig = energy_figure(&inputs, &e);
            write_figure(dirs.out, "energy", &fig, LINE_SIZE, false, &mut written)?;
        }
        Some(_) => {
            note("no energy.png: the run sampled no energy (output.energy_samples = 0)".into())
        }
        None => note(format!(
            "no energy.png: {} does not exist",
            run_json.display()
        )),
    }
    Ok(written)
}

/// The snapshot files of the first `n` snapshots: `snapshot_NN_t….vtu` for NN = 00, 01, ….
fn snapshot_files(dir: &Path, n: usize) -> Result<Vec<PathBuf>> {
    if n == 0 {
        return Ok(Vec::new());
    }
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .with_context(|| format!("cannot list {}", dir.display()))?
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with("snapshot_") && n.ends_with(".vtu"))
        .collect();
    names.sort();
    let mut out = Vec::with_capacity(n);
    for k in 0..n {
        let prefix = format!("snapshot_{k:02}_t");
        let found: Vec<&String> = names.iter().filter(|n| n.starts_with(&prefix)).collect();
        match found.as_slice() {
            [one] => out.push(dir.join(one)),
            [] => {
                return Err(InputError(format!(
                    "{}: config.toml asks for {n} snapshot(s), but {prefix}….vtu is missing",
                    dir.display()
                ))
                .into())
            }
            many => {
                return Err(InputError(format!(
                    "{}: {} files for snapshot {k} ({}); remove the stale ones",
                    dir.display(),
                    many.len(),
                    many.iter()
                        .map(|s| s.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                ))
                .into())
            }
        }
    }
    Ok(out)
}

/// Render `fig` to `NAME.png` (and `NAME.svg`) in `dir`, atomically.
fn write_figure(
    dir: &Path,
    name: &str,
    fig: &Figure,
    (w, h): (u32, u32),
    svg: bool,
    written: &mut Vec<PathBuf>,
) -> Result<()> {
    let png = render_png(fig, w, h).with_context(|| format!("cannot draw {name}.png"))?;
    let path = dir.join(format!("{name}.png"));
    write_atomic(&path, &png)?;
    written.push(path);
    if svg {
        let text = render_svg(fig, w, h).with_context(|| format!("cannot draw {name}.svg"))?;
        let path = dir.join(format!("{name}.svg"));
        write_atomic(&path, text.as_bytes())?;
        written.push(path);
    }
    Ok(())
}
