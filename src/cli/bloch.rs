//! `mlsm bloch`: the exact dispersion of the configured lattice.

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::Result;
use clap::Args;
use serde_json::json;

use super::{emit, write_data, ConfigSource, InputError};

#[derive(Args, Debug)]
pub struct BlochArgs {
    #[command(flatten)]
    pub source: ConfigSource,
    /// Wave vector `KX,KY` (1/mm): print the three eigenfrequencies (rad/µs), ascending.
    #[arg(long, value_name = "KX,KY", allow_hyphen_values = true)]
    pub k: Option<String>,
    /// Print a JSON summary: long-wave speeds (km/s), Ω_r, Ω_max (rad/µs), Δt_cr (µs).
    #[arg(long)]
    pub summary: bool,
    /// Direction of ω(k) curves (degrees from the x axis, 0° = along a bond).
    #[arg(long, value_name = "DEG", allow_hyphen_values = true)]
    pub direction: Option<f64>,
    /// Largest |k| of the curves (1/mm); default the zone edge along a bond, π/d·(2/√3)… see docs.
    #[arg(long)]
    pub kmax: Option<f64>,
    /// Number of points of the curves.
    #[arg(long, default_value_t = 200)]
    pub points: usize,
    /// Write the curves to this file (atomically) instead of stdout; `-` is stdout.
    #[arg(long, short)]
    pub out: Option<PathBuf>,
}

fn parse_k(s: &str) -> Result<(f64, f64)> {
    let bad = || {
        InputError(format!(
            "--k {s}: expected KX,KY as two finite numbers in 1/mm, e.g. --k 3.5,0"
        ))
    };
    let (a, b) = s.split_once(',').ok_or_else(bad)?;
    let kx: f64 = a.trim().parse().map_err(|_| bad())?;
    let ky: f64 = b.trim().parse().map_err(|_| bad())?;
    if !(kx.is_finite() && ky.is_finite()) {
        return Err(bad().into());
    }
    Ok((kx, ky))
}

pub fn run(a: BlochArgs) -> Result<()> {
    let modes = [a.k.is_some(), a.summary, a.direction.is_some()]
        .iter()
        .filter(|&&x| x)
        .count();
    if modes != 1 {
        return Err(InputError(
            "give exactly one of --k KX,KY, --summary or --direction DEG".into(),
        )
        .into());
    }
    let setup = a.source.load("paper-table2")?;
    let p = setup.params;
    if let Some(k) = &a.k {
        let (kx, ky) = parse_k(k)?;
        let w = p.frequencies(kx, ky);
        emit(&format!("{} {} {}\n", w[0], w[1], w[2]))?;
        return Ok(());
    }
    if a.summary {
        let lw = p.long_wave(0.0);
        let om = p.omega_max();
        let v = json!({
            "c_p": lw.c_p,
            "c_s_relaxed": lw.c_s_relaxed,
            "c_s_frozen": lw.c_s_frozen,
            "ratio_relaxed": lw.c_p / lw.c_s_relaxed,
            "ratio_frozen": lw.c_p / lw.c_s_frozen,
            "omega_r": p.omega_r(),
            "omega_max": om.omega,
            "k_at_omega_max": [om.k.0, om.k.1],
            "dt_crit_us": 2.0 / om.omega,
            "xi": p.xi(),
            "inertia_over_reference": p.inertia / p.reference_inertia(),
            "units": {"speed": "km/s", "omega": "rad/us", "k": "1/mm", "dt": "us"},
        });
        emit(&(serde_json::to_string_pretty(&v)? + "\n"))?;
        return Ok(());
    }
    let deg = a.direction.unwrap_or(0.0);
    if !deg.is_finite() {
        return Err(InputError("--direction must be a finite angle in degrees".into()).into());
    }
    // Default: the Brillouin-zone edge along a bond (K point, 4π/(3d)).
    let kmax = a.kmax.unwrap_or(4.0 * std::f64::consts::PI / (3.0 * p.d));
    if !(kmax.is_finite() && kmax > 0.0) {
        return Err(
            InputError(format!("--kmax {kmax}: must be a finite number > 0 (1/mm)")).into(),
        );
    }
    if a.points == 0 || a.points > 10_000_000 {
        return Err(InputError("--points must be between 1 and 10000000".into()).into());
    }
    let mut s = String::from("k_per_mm,omega_1_rad_per_us,omega_2_rad_per_us,omega_3_rad_per_us\n");
    for (k, w) in p.curve(deg.to_radians(), kmax, a.points) {
        let _ = writeln!(s, "{k},{},{},{}", w[0], w[1], w[2]);
    }
    write_data(a.out.as_deref(), s.as_bytes())
}
