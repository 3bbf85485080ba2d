//! Convergence on refinement against an exact continuum solution.
//!
//! A standing plane wave u(x, t) = A ê cos(k·x) cos(ωt), ω = c|k|, solves the continuum
//! equations in a periodic box for ê = k̂ (c = c_P) and ê = ẑ × k̂ (c = c_S). The box is fixed
//! in physical size, L × (√3/2)L, and meshed with n columns and n rows (d = L/n); the wave has
//! one wavelength across each side, k = 2π (1/L, 2/(√3 L)), 49.1° from the bonds, so neither
//! the direction nor the polarisation is a symmetry of the mesh. The run lasts
//! T = 2¼ periods, where sin(ωT) = 1 and the field error is first order in the phase error
//! (ω̃ − ω)T. Δt is proportional to h at every level (the same Courant number), so the
//! leapfrog error O(Δt²) and the lumped-mass P1 error O(h²) together give error ∝ h².
//! The material (Kn, Ks, ρ_cell) stays fixed: m = ρ_cell √3 d²/2 at every level.

use std::f64::consts::PI;

use super::{Continuum, FemError, FemModel, FemSimulation};
use crate::bloch::LatticeParams;
use crate::lattice::{Domain, EdgeCondition, Lattice, SQRT3_2};

/// Which continuum wave the study follows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WaveMode {
    /// Longitudinal, c_P = √((λ + 2µ)/ρ).
    P,
    /// Transverse, c_S = √((µ + η)/ρ) (η = 0 for the relaxed continuum).
    S,
}

/// One refinement level of [`standing_wave_convergence`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConvergenceRow {
    /// Columns (= rows) of the periodic mesh.
    pub columns: usize,
    /// Spacing h = d (mm).
    pub h: f64,
    /// Time step (µs) and number of steps.
    pub dt: f64,
    pub steps: u64,
    /// max over nodes of |u_FEM(T) − u_exact(T)| / A (dimensionless).
    pub error: f64,
    /// Observed order log(e_prev/e)/log(h_prev/h) against the previous row.
    pub rate: Option<f64>,
}

/// Δt as a fraction of the FEM's Δt_cr at every level.
const COURANT: f64 = 0.5;
/// Amplitude A (mm); the problem is linear, so it only sets the scale of rounding.
const AMPLITUDE: f64 = 1e-3;
/// Largest mesh accepted (columns), to keep a mistaken call from exhausting memory.
const MAX_COLUMNS: usize = 2048;

/// Refinement study of the standing `mode` wave on meshes of `columns[i]` columns (even,
/// ascending, ≥ 4). The box side is L = `columns[0]`·d with d = `params.d`; Kn, Ks and the cell density
/// ρ = params.mass/(√3 d²/2) are kept at every level, with the material of `continuum`.
/// Returns the (h, error, rate) table.
pub fn standing_wave_convergence(
    params: &LatticeParams,
    continuum: Continuum,
    mode: WaveMode,
    columns: &[usize],
) -> Result<Vec<ConvergenceRow>, FemError> {
    let bad = |m: String| Err(FemError::InvalidStudy { message: m });
    let Some(&n0) = columns.first() else {
        return bad("`columns` is empty; give at least one mesh size".into());
    };
    for (i, &n) in columns.iter().enumerate() {
        if n < 4 || n % 2 != 0 || n > MAX_COLUMNS {
            return bad(format!(
                "columns[{i}] = {n}: must be an even number in 4..={MAX_COLUMNS}"
            ));
        }
        if i > 0 && n <= columns[i - 1] {
            return bad(format!(
                "columns[{i}] = {n}: must be larger than columns[{}]",
                i - 1
            ));
        }
    }
    let length = n0 as f64 * params.d;
    let rho = params.mass / (3f64.sqrt() * 0.5 * params.d * params.d);
    let (kx, ky) = (2.0 * PI / length, 2.0 * PI / (SQRT3_2 * length));
    let kk = kx.hypot(ky);
    let (ex, ey) = match mode {
        WaveMode::P => (kx / kk, ky / kk),
        WaveMode::S => (-ky / kk, kx / kk),
    };
    let mut rows: Vec<ConvergenceRow> = Vec::with_capacity(columns.len());
    let mut steps0 = 0u64;
    for &n in columns {
        let d = length / n as f64;
        let level = LatticeParams {
            d,
            mass: rho * 3f64.sqrt() * 0.5 * d * d,
            ..*params
        };
        let model = FemModel::new(
            Lattice::new(d, Domain::Periodic { nx: n, ny: n }),
            &level,
            continuum,
        )?;
        let (cp, cs) = model.continuum_speeds();
        let omega = kk
            * match mode {
                WaveMode::P => cp,
                WaveMode::S => cs,
            };
        let t_end = 2.25 * 2.0 * PI / omega;
        if steps0 == 0 {
            steps0 = (t_end / (COURANT * model.dt_critical())).ceil() as u64;
        }
        // Δt ∝ h exactly when n/n0 is an integer.
        let steps = ((steps0 as f64 * n as f64 / n0 as f64).round() as u64).max(1);
        let dt = t_end / steps as f64;
        let mut sim = FemSimulation::new(model, EdgeCondition::Free, 0.0, dt, None)?;
        let vel = AMPLITUDE * omega * (0.5 * omega * dt).sin();
        sim.set_state(|x, y| {
            let c = (kx * x + ky * y).cos();
            (
                [AMPLITUDE * ex * c, AMPLITUDE * ey * c],
                [vel * ex * c, vel * ey * c],
            )
        });
        for _ in 0..steps {
            sim.step();
        }
        let ct = (omega * steps as f64 * dt).cos();
        let lat = sim.lattice();
        let mut error = 0.0f64;
        for &p in &lat.nodes {
            let (x, y) = lat.position(p);
            let u = AMPLITUDE * (kx * x + ky * y).cos() * ct;
            let e = (sim.ux[p] - u * ex).hypot(sim.uy[p] - u * ey) / AMPLITUDE;
            error = error.max(e);
        }
        let rate = rows.last().map(|r| (r.error / error).ln() / (r.h / d).ln());
        rows.push(ConvergenceRow {
            columns: n,
            h: d,
            dt,
            steps,
            error,
            rate,
        });
    }
    Ok(rows)
}
