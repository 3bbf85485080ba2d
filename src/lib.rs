//! # mlsm — a modified lattice spring model for size-dependent elastic waves
//!
//! Liu, Fu, Tang, Kong & Xu (Acta Mechanica, 2020): a 2D regular triangular lattice of mass
//! nodes joined by normal and shear springs, with a rotational degree of freedom per node and an
//! independent rotational inertia I (Eqs. 45–54), stepped by central differences.
//!
//! Units throughout: **mm, µs, mg**. Force kN, stiffness kN/mm (1 GPa·m = 1000 kN/mm), stress
//! GPa, velocity km/s (= mm/µs), angular frequency rad/µs, frequency MHz, inertia mg·mm².
//!
//! Module map. The numerical core does no I/O; only [`cli`] and [`io`] touch files, the
//! environment and exit codes.
//! - [`lattice`]: geometry and topology of the lattice, built once.
//! - [`sim`]: the force/leapfrog kernel, damping, sources, whole runs.
//! - [`bloch`]: exact dispersion of the infinite lattice, the verification oracle.
//! - [`config`]: raw TOML → validated [`config::Setup`]; presets; `--set` overrides.
//! - [`optim`]: bounded Levenberg–Marquardt (pure numerics).
//! - [`dakota`]: Dakota parameters/results file protocol and the deck subset (text in, text out).
//! - [`calibrate`]: `mlsm calibrate`, the built-in NL2SOL fallback running a deck's driver as Dakota does.
//! - [`signal`]: spectra, arrival picking, regressions.
//! - [`theory`]: modified couple stress theory, lattice long-wave relations, Rayleigh speed.
//! - [`analysis`]: traces → picks, velocities, ratios, responses; the dispersion measurement.
//! - [`study`]: the dispersion study's runs (configuration → one run per frequency → analysis).
//! - [`driver`]: the Dakota analysis driver's logic; [`calibrate`]: the built-in fallback.
//! - [`fem`]: the P1-triangle FEM cross-check; [`plot`]: figures (PNG/SVG, embedded font).
//! - [`reproduce`]: the paper reproduction studies (data, figures, report rows; no I/O).
//! - [`io`]: atomic writes, CSV, JSON, VTK.
//! - [`cli`]: the `mlsm` command line.

// Index loops over small fixed arrays read like the equations they implement.
#![allow(clippy::needless_range_loop)]

pub mod analysis;
pub mod bloch;
pub mod calibrate;
pub mod cli;
pub mod config;
pub mod dakota;
pub mod driver;
pub mod error;
pub mod fem;
pub mod io;
pub mod lattice;
pub mod optim;
pub mod plot;
pub mod reproduce;
pub mod signal;
pub mod sim;
pub mod study;
pub mod theory;
