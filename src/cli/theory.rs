//! `mlsm theory …`: closed-form curves of [`crate::theory`] as CSV (stdout or `--out`).
//!
//! - `mcst`: modified couple stress theory, Eqs. 26–38 (Fig. 1): the roots k₁², k₂² of
//!   Eqs. 33–34, the phase and group speeds (Eqs. 30, 35) and their dimensionless forms
//!   c₂*, c_g* (Eqs. 37–38), against ω.
//! - `ratio-vs-xi`: the lattice's long-wave c_P/c_S against ξ = Ks/Kn (Fig. 7) in both
//!   rotation limits, relaxed (Eq. 71) and frozen (docs/physics.md), with Poisson's ratio (Eq. 75).
//! - `poisson-vs-ratio`: Poisson's ratio against c_P/c_S, Eq. 75 (Fig. 10).
//! - `rayleigh`: the 2-D isotropic Rayleigh speed, c_R/c_S against c_P/c_S, or c_R for given
//!   c_P and c_S.

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::Result;
use clap::{Args, Subcommand};

use super::{write_data, InputError};
use crate::theory::{
    self, fig10_poisson_vs_ratio, fig7_ratio_vs_xi, poisson_from_ratio, rayleigh_speed_ratio,
    CoupleStress, TheoryError,
};

#[derive(Args, Debug)]
pub struct TheoryArgs {
    #[command(subcommand)]
    pub curve: Curve,
    /// Write the CSV to this file (atomically) instead of stdout; `-` is stdout.
    #[arg(long, short, global = true)]
    pub out: Option<PathBuf>,
}

#[derive(Subcommand, Debug)]
pub enum Curve {
    /// MCST (Eqs. 26–38, Fig. 1): k₁², k₂², c₂, c_g, c₂*, c_g* against ω.
    Mcst(McstArgs),
    /// Lattice long-wave c_P/c_S against ξ = Ks/Kn, relaxed (Eq. 71) and frozen (Fig. 7).
    RatioVsXi(RatioVsXiArgs),
    /// Poisson's ratio against c_P/c_S, Eq. 75 (Fig. 10).
    PoissonVsRatio(PoissonArgs),
    /// 2-D Rayleigh speed: c_R/c_S against c_P/c_S, or c_R for given --cp and --cs.
    Rayleigh(RayleighArgs),
}

#[derive(Args, Debug)]
pub struct McstArgs {
    /// Classical shear speed c₂⁰ = √(µ/ρ) (km/s); default copper's 2.572 (Table 1).
    #[arg(long = "c2-0", default_value_t = 2.572)]
    pub c2_0: f64,
    /// Dilatational speed c₁ (km/s), for the Eq. 36 column; default copper's 4.965.
    #[arg(long, default_value_t = 4.965)]
    pub c1: f64,
    /// Material length l (µm); default the paper's 71.32 (Sec. 5).
    #[arg(long = "l-um", default_value_t = 71.32)]
    pub l_um: f64,
    /// Largest angular frequency (rad/µs); the curve runs from ω_max/points to ω_max.
    #[arg(long, default_value_t = 100.0)]
    pub omega_max: f64,
    /// Number of points (2 … 1000000).
    #[arg(long, default_value_t = 200)]
    pub points: usize,
}

#[derive(Args, Debug)]
pub struct RatioVsXiArgs {
    /// Smallest ξ = Ks/Kn (≥ 0).
    #[arg(long, default_value_t = 0.0)]
    pub xi_min: f64,
    /// Largest ξ.
    #[arg(long, default_value_t = 1.0)]
    pub xi_max: f64,
    /// Number of points (2 … 1000000).
    #[arg(long, default_value_t = 101)]
    pub points: usize,
}

#[derive(Args, Debug)]
pub struct PoissonArgs {
    /// Smallest c_P/c_S (> 0).
    #[arg(long, default_value_t = 1.1)]
    pub ratio_min: f64,
    /// Largest c_P/c_S.
    #[arg(long, default_value_t = 2.2)]
    pub ratio_max: f64,
    /// Number of points (2 … 1000000).
    #[arg(long, default_value_t = 111)]
    pub points: usize,
}

#[derive(Args, Debug)]
pub struct RayleighArgs {
    /// P speed (km/s); with --cs, print the one Rayleigh speed instead of a curve.
    #[arg(long, requires = "cs")]
    pub cp: Option<f64>,
    /// S speed (km/s).
    #[arg(long, requires = "cp")]
    pub cs: Option<f64>,
    /// Smallest c_P/c_S of the curve (> 1).
    #[arg(long, default_value_t = 1.05)]
    pub ratio_min: f64,
    /// Largest c_P/c_S of the curve.
    #[arg(long, default_value_t = 3.0)]
    pub ratio_max: f64,
    /// Number of points (2 … 1000000).
    #[arg(long, default_value_t = 196)]
    pub points: usize,
}

fn input(e: TheoryError) -> anyhow::Error {
    InputError(e.to_string()).into()
}

fn check_points(n: usize) -> Result<()> {
    if (2..=1_000_000).contains(&n) {
        Ok(())
    } else {
        Err(InputError(format!("--points {n}: must be between 2 and 1000000")).into())
    }
}

pub fn run(a: TheoryArgs) -> Result<()> {
    let csv = match &a.curve {
        Curve::Mcst(m) => mcst(m)?,
        Curve::RatioVsXi(r) => ratio_vs_xi(r)?,
        Curve::PoissonVsRatio(p) => poisson_vs_ratio(p)?,
        Curve::Rayleigh(r) => rayleigh(r)?,
    };
    write_data(a.out.as_deref(), csv.as_bytes())
}

fn mcst(a: &McstArgs) -> Result<String> {
    check_points(a.points)?;
    if !(a.omega_max.is_finite() && a.omega_max > 0.0) {
        return Err(InputError(format!(
            "--omega-max {}: must be a finite angular frequency > 0 (rad/µs)",
            a.omega_max
        ))
        .into());
    }
    if !(a.l_um.is_finite() && a.l_um >= 0.0) {
        return Err(InputError(format!("--l-um {}: must be finite and ≥ 0 (µm)", a.l_um)).into());
    }
    let m = CoupleStress::from_speeds(a.c1, a.c2_0, a.l_um * 1e-3).map_err(input)?;
    let mut s = String::from(
        "omega_rad_per_us,k1_sq_per_mm2,k2_sq_per_mm2,k1_per_mm,lk1,c2_km_s,cg_km_s,c2_star,cg_star,c2_over_c1\n",
    );
    for i in 1..=a.points {
        let w = a.omega_max * i as f64 / a.points as f64;
        let k1 = m.k1(w);
        let lk = m.l() * k1;
        let k2 = m.k2_sq(w).map(|v| v.to_string()).unwrap_or_default();
        let _ = writeln!(
            s,
            "{w},{},{k2},{k1},{lk},{},{},{},{},{}",
            m.k1_sq(w),
            m.phase_velocity_at(w),
            m.group_velocity(k1),
            theory::c2_star(lk),
            theory::cg_star(lk),
            m.phase_velocity_at(w) / m.c1()
        );
    }
    Ok(s)
}

fn ratio_vs_xi(a: &RatioVsXiArgs) -> Result<String> {
    check_points(a.points)?;
    let pts = fig7_ratio_vs_xi(a.xi_min, a.xi_max, a.points).map_err(input)?;
    let mut s = String::from("xi,ratio_relaxed,ratio_frozen,poisson_relaxed,poisson_frozen\n");
    for p in pts {
        let _ = writeln!(
            s,
            "{},{},{},{},{}",
            p.xi,
            p.relaxed,
            p.frozen,
            poisson_from_ratio(p.relaxed).map_err(input)?,
            poisson_from_ratio(p.frozen).map_err(input)?
        );
    }
    Ok(s)
}

fn poisson_vs_ratio(a: &PoissonArgs) -> Result<String> {
    check_points(a.points)?;
    let pts = fig10_poisson_vs_ratio(a.ratio_min, a.ratio_max, a.points).map_err(input)?;
    let mut s = String::from("ratio_cp_over_cs,poisson\n");
    for p in pts {
        let _ = writeln!(s, "{},{}", p.ratio, p.poisson);
    }
    Ok(s)
}

fn rayleigh(a: &RayleighArgs) -> Result<String> {
    if let (Some(cp), Some(cs)) = (a.cp, a.cs) {
        let eta = rayleigh_speed_ratio(cp, cs).map_err(input)?;
        return Ok(format!(
            "c_p_km_s,c_s_km_s,c_r_km_s,c_r_over_c_s,poisson\n{cp},{cs},{},{eta},{}\n",
            eta * cs,
            poisson_from_ratio(cp / cs).map_err(input)?
        ));
    }
    check_points(a.points)?;
    if !(a.ratio_min.is_finite() && a.ratio_min > 1.0) {
        return Err(InputError(format!(
            "--ratio-min {}: must be > 1 (c_P > c_S)",
            a.ratio_min
        ))
        .into());
    }
    if !(a.ratio_max.is_finite() && a.ratio_max > a.ratio_min) {
        return Err(InputError(format!(
            "--ratio-max {}: must be finite and > --ratio-min {}",
            a.ratio_max, a.ratio_min
        ))
        .into());
    }
    let mut s = String::from("ratio_cp_over_cs,c_r_over_c_s,poisson\n");
    for i in 0..a.points {
        let r = a.ratio_min + (a.ratio_max - a.ratio_min) * i as f64 / (a.points - 1) as f64;
        let _ = writeln!(
            s,
            "{r},{},{}",
            rayleigh_speed_ratio(r, 1.0).map_err(input)?,
            poisson_from_ratio(r).map_err(input)?
        );
    }
    Ok(s)
}
