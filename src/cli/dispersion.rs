//! `mlsm dispersion CONFIG --freqs-mhz 0.5,1,…`: the Sec. 5 dispersion study
//! ([`crate::analysis::dispersion`]): one run per Ricker centre frequency, in parallel, the
//! P and S phase velocities on the configuration's buried receiver ray, ω against k, the
//! Eq. 32 fit, the Bloch branches and the MCST curves. Writes `dispersion.csv`,
//! `dispersion_curves.csv` and `dispersion.json` into `--out` (default: the current
//! directory); a line per finished frequency on stderr.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;
use serde_json::json;

use super::{ConfigSource, InputError, ThreadArgs};
use crate::analysis::dispersion::{DispersionError, DispersionOptions, Eq32Outcome};
use crate::config;
use crate::error::PhysicalFailure;
use crate::io::{tables, write_atomic};
use crate::study::run_study;

#[derive(Args, Debug)]
pub struct DispersionArgs {
    #[command(flatten)]
    pub source: ConfigSource,
    /// Ricker centre frequencies (MHz), comma-separated, e.g. `0.5,1,2,3,4`.
    #[arg(
        long = "freqs-mhz",
        value_name = "F1,F2,…",
        required = true,
        allow_hyphen_values = true
    )]
    pub freqs_mhz: String,
    /// Output directory (created if missing).
    #[arg(long, short, default_value = ".")]
    pub out: PathBuf,
    /// Material length of the MCST reference curve (µm); default the paper's 71.32.
    #[arg(long = "mcst-l-um", default_value_t = 71.32)]
    pub mcst_l_um: f64,
    /// Flat half-width of the measurement window (periods 1/f).
    #[arg(long, default_value_t = 0.75)]
    pub window_periods: f64,
    /// Cosine taper of the measurement window (periods 1/f).
    #[arg(long, default_value_t = 0.25)]
    pub taper_periods: f64,
    #[command(flatten)]
    pub threads: ThreadArgs,
    /// No progress lines.
    #[arg(long, short)]
    pub quiet: bool,
}

/// Parse `0.5,1,2` (MHz); an empty list is refused by the study with its own message.
fn parse_freqs(s: &str) -> Result<Vec<f64>> {
    let mut out = Vec::new();
    for (i, part) in s.split(',').enumerate() {
        let p = part.trim();
        if p.is_empty() {
            if s.trim().is_empty() {
                break;
            }
            return Err(InputError(format!(
                "--freqs-mhz {s}: entry #{} is empty: give comma-separated frequencies in MHz, e.g. 0.5,1,2",
                i + 1
            ))
            .into());
        }
        let v: f64 = p.parse().map_err(|_| {
            InputError(format!(
                "--freqs-mhz {s}: entry #{} `{p}` is not a number (MHz)",
                i + 1
            ))
        })?;
        out.push(v);
    }
    Ok(out)
}

pub fn run(a: DispersionArgs) -> Result<()> {
    a.threads.install()?;
    let freqs = parse_freqs(&a.freqs_mhz)?;
    if !(a.mcst_l_um.is_finite() && a.mcst_l_um >= 0.0) {
        return Err(InputError(format!(
            "--mcst-l-um {}: must be finite and ≥ 0 (µm)",
            a.mcst_l_um
        ))
        .into());
    }
    let (text, name) = match (&a.source.config, &a.source.preset) {
        (Some(path), _) => (
            std::fs::read_to_string(path)
                .map_err(|e| InputError(format!("cannot read config {}: {e}", path.display())))?,
            path.display().to_string(),
        ),
        (None, Some(p)) => (
            config::preset_text(p)
                .map_err(|e| InputError(e.to_string()))?
                .to_string(),
            format!("preset {p}"),
        ),
        (None, None) => {
            return Err(InputError(
                "give a configuration file (CONFIG) or --preset with buried receivers on one ray"
                    .into(),
            )
            .into())
        }
    };
    let options = DispersionOptions {
        freqs_mhz: freqs,
        window_periods: a.window_periods,
        taper_periods: a.taper_periods,
        mcst_l_mm: a.mcst_l_um * 1e-3,
        ..DispersionOptions::default()
    };
    if a.out.exists() && !a.out.is_dir() {
        return Err(InputError(format!(
            "--out {} exists and is not a directory",
            a.out.display()
        ))
        .into());
    }
    let quiet = a.quiet;
    let progress = move |line: &str| {
        if !quiet {
            eprintln!("{line}");
        }
    };
    let study = match run_study(&text, &name, &a.source.overrides, &options, &progress) {
        Ok(s) => s,
        Err(DispersionError::Run { f_mhz, failure }) => {
            return Err(anyhow::Error::new::<PhysicalFailure>(failure)
                .context(format!("the run at {f_mhz} MHz failed")));
        }
        Err(e) if e.is_input() => return Err(InputError(e.to_string()).into()),
        Err(e) => return Err(e.into()),
    };
    std::fs::create_dir_all(&a.out)
        .with_context(|| format!("cannot create {}", a.out.display()))?;
    write_atomic(
        &a.out.join("dispersion.csv"),
        tables::dispersion_csv(&study).as_bytes(),
    )?;
    write_atomic(
        &a.out.join("dispersion_curves.csv"),
        tables::dispersion_curves_csv(&study).as_bytes(),
    )?;
    let mut v = serde_json::to_value(&study)?;
    if let Some(obj) = v.as_object_mut() {
        obj.insert("mlsm_version".into(), json!(env!("CARGO_PKG_VERSION")));
        obj.insert("config".into(), json!(name));
        obj.insert(
            "units".into(),
            json!({"frequency": "MHz", "omega": "rad/us", "k": "1/mm", "speed": "km/s",
                   "length": "mm", "time": "us", "angle": "deg"}),
        );
    }
    write_atomic(
        &a.out.join("dispersion.json"),
        (serde_json::to_string_pretty(&v)? + "\n").as_bytes(),
    )?;
    if !a.quiet {
        match &study.eq32_s {
            Eq32Outcome::Fitted(f) => eprintln!(
                "Eq. 32 fit of S: c0 = {} km/s, l² = {} mm² ± {}{} → {}",
                f.c0_km_s
                    .map(|c| format!("{c:.5}"))
                    .unwrap_or_else(|| "none".into()),
                f.l_sq_mm2,
                f.se_l_sq_mm2
                    .map(|s| format!("{s:.3e}"))
                    .unwrap_or_else(|| "n/a".into()),
                if f.l_sq_mm2 < 0.0 {
                    " (negative: the S branch softens, no real l)"
                } else {
                    ""
                },
                a.out.display()
            ),
            Eq32Outcome::NoFit { reason } => {
                eprintln!("Eq. 32 fit of S: none ({reason}) → {}", a.out.display())
            }
        }
    }
    Ok(())
}
