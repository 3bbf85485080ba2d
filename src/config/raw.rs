//! The raw configuration as written in TOML. Units are stated per field.

use serde::{Deserialize, Serialize};

use super::DriverSettings;
use crate::analysis::AnalysisSettings;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawConfig {
    /// Schema version; 1.
    #[serde(default = "one")]
    pub version: u32,
    pub lattice: RawLattice,
    #[serde(default)]
    pub boundary: RawBoundary,
    #[serde(default)]
    pub damping: RawDamping,
    pub time: RawTime,
    #[serde(default)]
    pub source: RawSource,
    #[serde(default)]
    pub receivers: RawReceivers,
    #[serde(default)]
    pub output: RawOutput,
    /// Analysis settings (`mlsm run` analyses the traces when the table is present).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub analysis: Option<AnalysisSettings>,
    /// Dakota driver settings (variable and response mapping).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dakota: Option<DriverSettings>,
}

fn one() -> u32 {
    1
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DomainKind {
    HalfDisc,
    Rectangle,
    Periodic,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawLattice {
    pub domain: DomainKind,
    /// Lattice spacing d (mm).
    pub spacing: f64,
    /// Half-disc radius R (mm).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius: Option<f64>,
    /// Rectangle width (mm).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub width: Option<f64>,
    /// Rectangle height (mm).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub height: Option<f64>,
    /// Periodic box columns.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nx: Option<usize>,
    /// Periodic box rows (even).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ny: Option<usize>,
    /// Node mass m (mg). Alternative to `density`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass: Option<f64>,
    /// Cell density ρ (kg/m³ of the 2D cell at 1 m thickness): m = ρ·√3d²/2. Alternative to `mass`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub density: Option<f64>,
    /// Rotational inertia I (mg·mm²). Alternative to `inertia_ratio`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inertia: Option<f64>,
    /// I/I⁰ with I⁰ = m d²/8 (Eq. 76). Alternative to `inertia`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inertia_ratio: Option<f64>,
    /// Normal spring stiffness Kn (kN/mm; 1 GPa·m = 1000 kN/mm).
    pub normal_stiffness: f64,
    /// ξ = Ks/Kn (Eq. 72). Alternative to `shear_stiffness`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stiffness_ratio: Option<f64>,
    /// Shear spring stiffness Ks (kN/mm). Alternative to `stiffness_ratio`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shear_stiffness: Option<f64>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum EdgeKind {
    Free,
    Fixed,
    Absorbing,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawBoundary {
    /// Condition on the edges other than the free surface.
    #[serde(default = "default_edge")]
    pub edge: EdgeKind,
    /// Sponge layer width W (mm).
    #[serde(default = "default_sponge_width")]
    pub sponge_width: f64,
    /// Sponge peak damping rate γ_max (1/µs).
    #[serde(default = "default_sponge_strength")]
    pub sponge_strength: f64,
}

fn default_edge() -> EdgeKind {
    EdgeKind::Absorbing
}
fn default_sponge_width() -> f64 {
    4.0
}
fn default_sponge_strength() -> f64 {
    10.0
}

impl Default for RawBoundary {
    fn default() -> Self {
        RawBoundary {
            edge: default_edge(),
            sponge_width: default_sponge_width(),
            sponge_strength: default_sponge_strength(),
        }
    }
}

#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawDamping {
    /// Cundall non-viscous damping ζ ∈ [0, 1] (Eq. 57; dimensionless).
    #[serde(default)]
    pub zeta: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawTime {
    /// Simulated duration (µs).
    pub duration: f64,
    /// Time step Δt (µs); when absent, `safety · Δt_cr`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dt: Option<f64>,
    /// Fraction of Δt_cr = 2/Ω_max used when `dt` is absent.
    #[serde(default = "default_safety")]
    pub safety: f64,
    /// Trace sampling interval (µs), rounded to a multiple of Δt.
    #[serde(default = "default_sample_interval")]
    pub sample_interval: f64,
    /// Accept Δt > Δt_cr (for stability studies only).
    #[serde(default)]
    pub allow_unstable: bool,
}

/// Default fraction of the critical step: 0.5, which gives the paper's 10 ns for Table 2.
pub const DEFAULT_SAFETY: f64 = 0.5;

fn default_safety() -> f64 {
    DEFAULT_SAFETY
}
fn default_sample_interval() -> f64 {
    0.01
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum WaveletKind {
    Ricker,
    Cosine,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SourceModeKind {
    Displacement,
    Force,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSource {
    /// Whether there is a source.
    #[serde(default = "yes")]
    pub enabled: bool,
    #[serde(default = "default_wavelet")]
    pub wavelet: WaveletKind,
    #[serde(default = "default_mode")]
    pub mode: SourceModeKind,
    /// A0: mm for a displacement source, kN for a force source.
    #[serde(default = "default_amplitude")]
    pub amplitude: f64,
    /// Centre frequency f (MHz).
    #[serde(default = "default_frequency")]
    pub frequency: f64,
    /// Period T (µs) of Eqs. 60–61.
    #[serde(default = "default_period")]
    pub period: f64,
    /// Extra delay t0 (µs).
    #[serde(default)]
    pub delay: f64,
    /// Source position (mm), snapped to the nearest node.
    #[serde(default)]
    pub x: f64,
    #[serde(default)]
    pub y: f64,
}

fn yes() -> bool {
    true
}
fn default_wavelet() -> WaveletKind {
    WaveletKind::Ricker
}
fn default_mode() -> SourceModeKind {
    SourceModeKind::Displacement
}
fn default_amplitude() -> f64 {
    1e-3
}
fn default_frequency() -> f64 {
    2.0
}
fn default_period() -> f64 {
    0.5
}

impl Default for RawSource {
    fn default() -> Self {
        RawSource {
            enabled: true,
            wavelet: default_wavelet(),
            mode: default_mode(),
            amplitude: default_amplitude(),
            frequency: default_frequency(),
            period: default_period(),
            delay: 0.0,
            x: 0.0,
            y: 0.0,
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawLine {
    /// First offset (mm).
    pub start: f64,
    /// Last offset (mm), inclusive.
    pub stop: f64,
    /// Spacing (mm).
    pub step: f64,
}

#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawReceivers {
    /// Surface receivers at offsets from the source along +x (mm).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub surface: Option<RawLine>,
    /// Arbitrary receiver points [x, y] (mm).
    #[serde(default)]
    pub points: Vec<[f64; 2]>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawOutput {
    /// Times (µs) of displacement-field snapshots (VTK).
    #[serde(default)]
    pub snapshots: Vec<f64>,
    /// Number of energy evaluations over the run.
    #[serde(default = "default_energy_samples")]
    pub energy_samples: u32,
}

fn default_energy_samples() -> u32 {
    50
}

impl Default for RawOutput {
    fn default() -> Self {
        RawOutput {
            snapshots: Vec::new(),
            energy_samples: default_energy_samples(),
        }
    }
}
