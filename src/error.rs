//! Typed errors of the library. Each names the input it refers to and what is allowed.

use thiserror::Error;

/// A configuration problem: the source (file name or preset), the key and what is wrong.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ConfigError {
    /// The text is not valid TOML or does not fit the schema (unknown key, wrong type).
    #[error("{source_name}: {message}")]
    Parse {
        source_name: String,
        message: String,
    },
    /// A value is outside its allowed range.
    #[error("{source_name}: `{key}` = {value}: {allowed}")]
    Invalid {
        source_name: String,
        key: String,
        value: String,
        allowed: String,
    },
    /// A `--set key=value` override that cannot be applied.
    #[error("--set {assignment}: {message}")]
    Override { assignment: String, message: String },
    /// An explicit Δt above the stability limit (a physical failure for the Dakota driver).
    #[error("{source_name}: `time.dt` = {dt}: must not exceed the critical step Δt_cr = 2/Ω_max = {dt_crit:.6} µs (Ω_max = {omega_max:.4} rad/µs); set time.allow_unstable = true to override")]
    Unstable {
        source_name: String,
        dt: f64,
        dt_crit: f64,
        omega_max: f64,
    },
    /// An unknown preset.
    #[error("unknown preset `{name}`; available: {available}")]
    UnknownPreset { name: String, available: String },
}

/// A run that failed for physical reasons (not bad input).
#[derive(Debug, Error, Clone, PartialEq)]
pub enum PhysicalFailure {
    #[error("the state became non-finite at t = {t_us} µs (step {step}): the run is unstable")]
    NonFinite { t_us: f64, step: u64 },
}
