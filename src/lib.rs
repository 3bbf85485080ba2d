//! # mlsm — a modified lattice spring model for size-dependent elastic waves
//!
//! Units throughout: **mm, µs, mg**. Force kN, stiffness kN/mm, stress GPa,
//! velocity km/s (= mm/µs), angular frequency rad/µs, frequency MHz,
//! inertia mg·mm².
//!
//! Module map (the numerical core does no I/O; only `cli` and `io` touch
//! files, the environment and exit codes):
//! - [`optim`]: bounded Levenberg–Marquardt (pure numerics).
//! - [`dakota`]: Dakota parameters/results file protocol and the deck subset (pure text in, text out).
//! - [`signal`]: spectra, arrival picking, regressions.
//! - [`theory`]: modified couple stress theory, lattice long-wave relations, Rayleigh speed.

pub mod dakota;
pub mod optim;
pub mod signal;
pub mod theory;
pub mod bloch;
pub mod lattice;
pub mod sim;
