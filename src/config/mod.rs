//! Configuration: raw TOML (serde, `deny_unknown_fields`) → validated [`Setup`].
//!
//! Units follow docs/physics.md: mm, µs, mg; stiffness kN/mm (1 GPa·m = 1000 kN/mm); inertia
//! mg·mm²; density kg/m³ of the 2D cell at 1 m thickness. Every physical field's unit is stated
//! on the field. Validation happens once, here; everything downstream trusts a `Setup`.
//!
//! The `[analysis]` and `[dakota]` tables are typed ([`AnalysisSettings`], [`DriverSettings`])
//! and checked here too. Changes to a configuration are typed [`Override`]s (`--set` text is
//! parsed into one at the command-line edge), applied with [`RawConfig::apply`]. A `Setup`
//! builds the inputs of the core, which knows nothing of configurations: [`Setup::model`] and
//! [`Setup::record_plan`] for a run ([`Setup::run`], [`Setup::run_fem`]) and
//! [`Setup::analysis_input`] for the analysis.

mod dakota;
pub mod estimate;
mod overrides;
mod raw;

pub use dakota::DriverSettings;

pub use overrides::{Key, Override, Value, ALTERNATIVE_KEYS, SECTIONS};
pub use raw::*;

use std::sync::Arc;

use crate::analysis::{AnalysisInput, AnalysisSettings};
use crate::bloch::LatticeParams;
use crate::error::{ConfigError, PhysicalFailure};
use crate::fem::{execute_fem, Continuum, FemError};
use crate::lattice::{Domain, EdgeCondition, Lattice, SQRT3_2};
use crate::sim::record::RecordPlan;
use crate::sim::run::{execute, RunOutput};
use crate::sim::{ModelSpec, PerNode, Source, SourceMode, Wavelet};

/// Embedded presets: (name, commented TOML).
pub const PRESETS: &[(&str, &str)] = &[
    ("paper-table2", include_str!("presets/paper-table2.toml")),
    ("quick", include_str!("presets/quick.toml")),
];

/// The text of a preset.
pub fn preset_text(name: &str) -> Result<&'static str, ConfigError> {
    PRESETS
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, t)| *t)
        .ok_or_else(|| ConfigError::UnknownPreset {
            name: name.to_string(),
            available: PRESETS
                .iter()
                .map(|(n, _)| *n)
                .collect::<Vec<_>>()
                .join(", "),
        })
}

/// Parse TOML text into a typed configuration and apply `overrides`. `source_name` names
/// the file or preset in messages.
pub fn parse_raw(
    text: &str,
    source_name: &str,
    overrides: &[Override],
) -> Result<RawConfig, ConfigError> {
    let parse_err = |e: toml::de::Error| ConfigError::Parse {
        source_name: source_name.into(),
        message: clean(&e),
    };
    if overrides.is_empty() {
        // Straight from the text, so schema errors carry the line and column.
        return toml::from_str(text).map_err(parse_err);
    }
    // Through the value tree, so that an override may supply what the text lacks.
    let mut tree: toml::Value = toml::from_str(text).map_err(parse_err)?;
    for o in overrides {
        o.set_in(&mut tree)?;
    }
    from_tree(tree, source_name)
}

/// Parse TOML text and apply `--set` texts (each parsed once by [`Override::parse`]).
pub fn parse_config(
    text: &str,
    source_name: &str,
    overrides: &[String],
) -> Result<RawConfig, ConfigError> {
    parse_raw(text, source_name, &Override::parse_all(overrides)?)
}

/// Deserialise a value tree.
fn from_tree(tree: toml::Value, source_name: &str) -> Result<RawConfig, ConfigError> {
    tree.try_into()
        .map_err(|e: toml::de::Error| ConfigError::Parse {
            source_name: source_name.into(),
            message: clean(&e),
        })
}

fn clean(e: &toml::de::Error) -> String {
    e.to_string().trim_end().to_string()
}

pub use crate::sim::run::Receiver;

/// A validated run.
#[derive(Debug, Clone)]
pub struct Setup {
    pub params: LatticeParams,
    pub lattice: Arc<Lattice>,
    pub edge: EdgeCondition,
    pub zeta: f64,
    /// Δt (µs).
    pub dt: f64,
    /// Ω_max of the infinite lattice (rad/µs) and Δt_cr = 2/Ω_max (µs).
    pub omega_max: f64,
    pub dt_crit: f64,
    pub steps: u64,
    /// Record every this many steps.
    pub sample_every: u64,
    pub source: Option<Source>,
    pub receivers: Vec<Receiver>,
    /// Snapshot steps with their requested times (µs).
    pub snapshots: Vec<(u64, f64)>,
    pub energy_samples: u32,
    /// Simulated duration (µs) as configured (`steps · dt` is it rounded to whole steps).
    pub duration: f64,
    /// The `[analysis]` table, validated; `None` when the configuration has none.
    pub analysis: Option<AnalysisSettings>,
    /// The `[dakota]` table, validated; `None` when the configuration has none.
    pub dakota: Option<DriverSettings>,
    /// Non-fatal remarks (for stderr).
    pub warnings: Vec<String>,
    /// Memory and node-steps of the run, estimated before anything was allocated.
    pub estimate: estimate::Estimate,
}

/// Smallest half-disc radius or rectangle side, in lattice spacings.
pub const MIN_SIZE_IN_SPACINGS: f64 = 5.0;

struct V<'a> {
    src: &'a str,
}

impl V<'_> {
    fn err(&self, key: &str, value: impl std::fmt::Display, allowed: &str) -> ConfigError {
        ConfigError::Invalid {
            source_name: self.src.into(),
            key: key.into(),
            value: value.to_string(),
            allowed: allowed.into(),
        }
    }
    fn positive(&self, key: &str, v: f64) -> Result<f64, ConfigError> {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(self.err(key, v, "must be a finite number > 0"))
        }
    }
    fn non_negative(&self, key: &str, v: f64) -> Result<f64, ConfigError> {
        if v.is_finite() && v >= 0.0 {
            Ok(v)
        } else {
            Err(self.err(key, v, "must be a finite number ≥ 0"))
        }
    }
    fn finite(&self, key: &str, v: f64) -> Result<f64, ConfigError> {
        if v.is_finite() {
            Ok(v)
        } else {
            Err(self.err(key, v, "must be a finite number"))
        }
    }
    /// Exactly one of two alternative keys.
    fn one_of(
        &self,
        a: (&str, Option<f64>),
        b: (&str, Option<f64>),
    ) -> Result<(bool, f64), ConfigError> {
        match (a.1, b.1) {
            (Some(x), None) => Ok((true, x)),
            (None, Some(y)) => Ok((false, y)),
            (Some(x), Some(_)) => Err(self.err(
                a.0,
                x,
                &format!("give either `{}` or `{}`, not both", a.0, b.0),
            )),
            (None, None) => {
                Err(self.err(a.0, "(missing)", &format!("give `{}` or `{}`", a.0, b.0)))
            }
        }
    }
}

impl Setup {
    /// Validate a raw configuration. `source_name` names the file or preset in messages.
    pub fn from_raw(raw: &RawConfig, source_name: &str) -> Result<Setup, ConfigError> {
        let v = V { src: source_name };
        if raw.version != 1 {
            return Err(v.err("version", raw.version, "only version 1 is supported"));
        }
        let l = &raw.lattice;
        let d = v.positive("lattice.spacing", l.spacing)?;
        let domain = match l.domain {
            DomainKind::HalfDisc => {
                let r = l.radius.ok_or_else(|| {
                    v.err(
                        "lattice.radius",
                        "(missing)",
                        "required for domain = \"half-disc\" (mm)",
                    )
                })?;
                let r = v.positive("lattice.radius", r)?;
                if r < MIN_SIZE_IN_SPACINGS * d {
                    return Err(v.err(
                        "lattice.radius",
                        r,
                        &format!(
                            "must be at least {MIN_SIZE_IN_SPACINGS}·spacing = {} mm",
                            MIN_SIZE_IN_SPACINGS * d
                        ),
                    ));
                }
                Domain::HalfDisc { radius: r }
            }
            DomainKind::Rectangle => {
                let w = v.positive(
                    "lattice.width",
                    l.width.ok_or_else(|| {
                        v.err(
                            "lattice.width",
                            "(missing)",
                            "required for domain = \"rectangle\" (mm)",
                        )
                    })?,
                )?;
                let h = v.positive(
                    "lattice.height",
                    l.height.ok_or_else(|| {
                        v.err(
                            "lattice.height",
                            "(missing)",
                            "required for domain = \"rectangle\" (mm)",
                        )
                    })?,
                )?;
                for (k, x) in [("lattice.width", w), ("lattice.height", h)] {
                    if x < MIN_SIZE_IN_SPACINGS * d {
                        return Err(v.err(
                            k,
                            x,
                            &format!(
                                "must be at least {MIN_SIZE_IN_SPACINGS}·spacing = {} mm",
                                MIN_SIZE_IN_SPACINGS * d
                            ),
                        ));
                    }
                }
                Domain::Rectangle {
                    width: w,
                    height: h,
                }
            }
            DomainKind::Periodic => {
                let nx = l.nx.ok_or_else(|| {
                    v.err(
                        "lattice.nx",
                        "(missing)",
                        "required for domain = \"periodic\"",
                    )
                })?;
                let ny = l.ny.ok_or_else(|| {
                    v.err(
                        "lattice.ny",
                        "(missing)",
                        "required for domain = \"periodic\"",
                    )
                })?;
                if nx < 3 {
                    return Err(v.err("lattice.nx", nx, "must be an integer ≥ 3"));
                }
                if ny < 4 || ny % 2 != 0 {
                    return Err(v.err("lattice.ny", ny, "must be an even integer ≥ 4"));
                }
                Domain::Periodic { nx, ny }
            }
        };
        let (by_mass, mv) = v.one_of(("lattice.mass", l.mass), ("lattice.density", l.density))?;
        let mass = if by_mass {
            v.positive("lattice.mass", mv)?
        } else {
            // kg/m³ → mg/mm³ is ×1e-3; ×1000 mm thickness; × cell area √3 d²/2.
            v.positive("lattice.density", mv)? * SQRT3_2 * d * d
        };
        let i0 = mass * d * d / 8.0;
        let (by_i, iv) = v.one_of(
            ("lattice.inertia", l.inertia),
            ("lattice.inertia_ratio", l.inertia_ratio),
        )?;
        let inertia = if by_i {
            v.positive("lattice.inertia", iv)?
        } else {
            v.positive("lattice.inertia_ratio", iv)? * i0
        };
        let kn = v.positive("lattice.normal_stiffness", l.normal_stiffness)?;
        let (by_ratio, sv) = v.one_of(
            ("lattice.stiffness_ratio", l.stiffness_ratio),
            ("lattice.shear_stiffness", l.shear_stiffness),
        )?;
        let ks = if by_ratio {
            v.non_negative("lattice.stiffness_ratio", sv)? * kn
        } else {
            v.non_negative("lattice.shear_stiffness", sv)?
        };
        if ks == 0.0 {
            // With Ks = 0 the rotation decouples and has no restoring force (Ω_r = 0): allowed,
            // but θ then never moves.
        }
        let params = LatticeParams {
            d,
            mass,
            inertia,
            kn,
            ks,
        };

        let b = &raw.boundary;
        let edge = match b.edge {
            EdgeKind::Free => EdgeCondition::Free,
            EdgeKind::Fixed => EdgeCondition::Fixed,
            EdgeKind::Absorbing => {
                let width = v.positive("boundary.sponge_width", b.sponge_width)?;
                let strength = v.positive("boundary.sponge_strength", b.sponge_strength)?;
                EdgeCondition::Absorbing { width, strength }
            }
        };

        let zeta = raw.damping.zeta;
        if !(zeta.is_finite() && (0.0..=1.0).contains(&zeta)) {
            return Err(v.err("damping.zeta", zeta, "must be in [0, 1]"));
        }

        let t = &raw.time;
        let omega_max = params.omega_max().omega;
        let dt_crit = 2.0 / omega_max;
        let mut warnings = Vec::new();
        let dt = match t.dt {
            Some(dt) => {
                let dt = v.positive("time.dt", dt)?;
                if dt > dt_crit {
                    if t.allow_unstable {
                        warnings.push(format!(
                            "time.dt = {dt} µs exceeds Δt_cr = {dt_crit:.6} µs (2/Ω_max, Ω_max = {omega_max:.4} rad/µs); allowed by time.allow_unstable"
                        ));
                    } else {
                        return Err(ConfigError::Unstable {
                            source_name: source_name.into(),
                            dt,
                            dt_crit,
                            omega_max,
                        });
                    }
                }
                dt
            }
            None => {
                let s = t.safety;
                if !(s.is_finite() && s > 0.0 && s <= 1.0) {
                    return Err(v.err("time.safety", s, "must be in (0, 1]"));
                }
                s * dt_crit
            }
        };
        let duration = v.positive("time.duration", t.duration)?;
        let steps = (duration / dt).round().max(1.0) as u64;
        let si = v.positive("time.sample_interval", t.sample_interval)?;
        let sample_every = (si / dt).round().max(1.0) as u64;

        let estimate =
            estimate::Estimate::within_budget(raw, &domain, d, steps, sample_every, source_name)?;
        let lattice = Lattice::new(d, domain.clone());
        let surface_y = 0.0;
        let in_domain = |x: f64, y: f64| -> bool {
            match domain {
                Domain::HalfDisc { radius } => {
                    y <= 1e-9 && x * x + y * y <= radius * radius * (1.0 + 1e-9)
                }
                Domain::Rectangle { width, height } => {
                    y <= 1e-9
                        && y >= -height * (1.0 + 1e-9)
                        && x.abs() <= 0.5 * width * (1.0 + 1e-9)
                }
                Domain::Periodic { .. } => true,
            }
        };
        let domain_text = match domain {
            Domain::HalfDisc { radius } => format!("the half-disc x² + y² ≤ {radius}², y ≤ 0 (mm)"),
            Domain::Rectangle { width, height } => format!(
                "the rectangle |x| ≤ {}, −{height} ≤ y ≤ 0 (mm)",
                0.5 * width
            ),
            Domain::Periodic { .. } => "the periodic box".into(),
        };

        let s = &raw.source;
        let source = if s.enabled {
            let amp = v.finite("source.amplitude", s.amplitude)?;
            let f = v.positive("source.frequency", s.frequency)?;
            let period = v.positive("source.period", s.period)?;
            let delay = v.non_negative("source.delay", s.delay)?;
            let wavelet = match s.wavelet {
                WaveletKind::Ricker => Wavelet::Ricker {
                    amplitude: amp,
                    frequency: f,
                    period,
                    delay,
                },
                WaveletKind::Cosine => Wavelet::Cosine {
                    amplitude: amp,
                    frequency: f,
                    period,
                    delay,
                },
            };
            let (sx, sy) = (v.finite("source.x", s.x)?, v.finite("source.y", s.y)?);
            let node = lattice
                .nearest_node(sx, sy)
                .filter(|_| in_domain(sx, sy))
                .ok_or_else(|| {
                    v.err(
                        "source.x, source.y",
                        format!("({sx}, {sy})"),
                        &format!("must lie inside {domain_text}"),
                    )
                })?;
            let mode = match s.mode {
                SourceModeKind::Displacement => SourceMode::Displacement,
                SourceModeKind::Force => SourceMode::Force,
            };
            if mode == SourceMode::Displacement && wavelet.initial_jump() > 1e-3 {
                warnings.push(format!(
                    "the prescribed source displacement starts at u(0) = {:.3}·A0, not near zero (a jump at t = 0); set source.delay ≈ {:.3} µs for a clean onset",
                    wavelet.initial_jump(),
                    (1.5 / f - 0.5 * period).max(0.0)
                ));
            }
            Some(Source {
                node,
                wavelet,
                mode,
            })
        } else {
            None
        };
        let (src_x, src_y) = source
            .map(|s| lattice.position(s.node))
            .unwrap_or((0.0, surface_y));

        let mut receivers = Vec::new();
        let r = &raw.receivers;
        if let Some(line) = &r.surface {
            if lattice.surface_row.is_none() {
                return Err(v.err(
                    "receivers.surface",
                    "(set)",
                    "a surface line needs a domain with a free surface (half-disc or rectangle)",
                ));
            }
            let step = v.positive("receivers.surface.step", line.step)?;
            let start = v.finite("receivers.surface.start", line.start)?;
            let stop = v.finite("receivers.surface.stop", line.stop)?;
            if stop < start {
                return Err(v.err(
                    "receivers.surface.stop",
                    stop,
                    "must be ≥ receivers.surface.start",
                ));
            }
            let n = ((stop - start) / step + 1e-9).floor() as usize + 1;
            if n > 100_000 {
                return Err(v.err(
                    "receivers.surface.step",
                    step,
                    "gives more than 100000 receivers",
                ));
            }
            for k in 0..n {
                let off = start + k as f64 * step;
                let (x, y) = (src_x + off, src_y);
                let node = lattice
                    .nearest_node(x, y)
                    .filter(|_| in_domain(x, y))
                    .ok_or_else(|| {
                        v.err(
                            "receivers.surface",
                            format!("offset {off} mm → ({x}, {y})"),
                            &format!("every receiver must lie inside {domain_text}"),
                        )
                    })?;
                receivers.push(Receiver {
                    id: format!("s{k:02}"),
                    requested: (x, y),
                    node,
                    position: lattice.position(node),
                    offset: Some(off),
                });
            }
        }
        for (k, pt) in r.points.iter().enumerate() {
            let key = format!("receivers.points[{k}]");
            let (x, y) = (v.finite(&key, pt[0])?, v.finite(&key, pt[1])?);
            let node = lattice
                .nearest_node(x, y)
                .filter(|_| in_domain(x, y))
                .ok_or_else(|| {
                    v.err(
                        &key,
                        format!("[{x}, {y}]"),
                        &format!("must lie inside {domain_text}"),
                    )
                })?;
            receivers.push(Receiver {
                id: format!("p{k:02}"),
                requested: (x, y),
                node,
                position: lattice.position(node),
                offset: None,
            });
        }

        let mut snapshots = Vec::new();
        for (k, &ts) in raw.output.snapshots.iter().enumerate() {
            let key = format!("output.snapshots[{k}]");
            let ts = v.non_negative(&key, ts)?;
            if ts > duration * (1.0 + 1e-12) {
                return Err(v.err(
                    &key,
                    ts,
                    &format!("must be within the run, 0 ≤ t ≤ time.duration = {duration} µs"),
                ));
            }
            snapshots.push(((ts / dt).round() as u64, ts));
        }
        let energy_samples = raw.output.energy_samples;
        if energy_samples > 100_000 {
            return Err(v.err("output.energy_samples", energy_samples, "must be ≤ 100000"));
        }
        check_sections(raw, source_name)?;
        Ok(Setup {
            params,
            lattice: Arc::new(lattice),
            edge,
            zeta,
            dt,
            omega_max,
            dt_crit,
            steps,
            sample_every,
            source,
            receivers,
            snapshots,
            energy_samples,
            warnings,
            estimate,
            duration,
            analysis: raw.analysis.clone(),
            dakota: raw.dakota.clone(),
        })
    }

    /// The model for the simulator (uniform masses and inertias).
    pub fn model(&self) -> ModelSpec {
        ModelSpec {
            lattice: Arc::clone(&self.lattice),
            kn: self.params.kn,
            ks: self.params.ks,
            mass: PerNode::Uniform(self.params.mass),
            inertia: PerNode::Uniform(self.params.inertia),
            edge: self.edge,
            zeta: self.zeta,
            dt: self.dt,
            source: self.source,
            omega_max: self.omega_max,
        }
    }

    /// What the run records.
    pub fn record_plan(&self) -> RecordPlan {
        RecordPlan {
            steps: self.steps,
            sample_every: self.sample_every,
            receivers: self.receivers.clone(),
            snapshots: self.snapshots.clone(),
            energy_samples: self.energy_samples,
        }
    }

    /// Run the lattice model ([`crate::sim::run::execute`]).
    pub fn run(&self, progress: impl FnMut(u64, u64) + Send) -> Result<RunOutput, PhysicalFailure> {
        execute(self.model(), &self.record_plan(), progress)
    }

    /// Run the FEM cross-check on the same nodes and plan ([`crate::fem::execute_fem`]).
    pub fn run_fem(
        &self,
        continuum: Continuum,
        progress: impl FnMut(u64, u64) + Send,
    ) -> Result<RunOutput, FemError> {
        execute_fem(
            self.model(),
            &self.params,
            continuum,
            &self.record_plan(),
            progress,
        )
    }

    /// What the analysis needs to know of this run.
    pub fn analysis_input(&self) -> AnalysisInput<'_> {
        AnalysisInput {
            params: self.params,
            lattice: &self.lattice,
            source: self.source,
            receivers: &self.receivers,
            dt: self.dt,
            sample_interval: self.dt * self.sample_every as f64,
            duration: self.duration,
        }
    }

    /// The analysis settings: the `[analysis]` table, or the defaults when there is none.
    pub fn analysis_settings(&self) -> AnalysisSettings {
        self.analysis.clone().unwrap_or_default()
    }
}

impl<'a> From<&'a Setup> for AnalysisInput<'a> {
    fn from(s: &'a Setup) -> Self {
        s.analysis_input()
    }
}

/// Check the `[analysis]` and `[dakota]` tables (their types were checked when parsed).
pub fn check_sections(raw: &RawConfig, source_name: &str) -> Result<(), ConfigError> {
    let err = |message: String| ConfigError::Parse {
        source_name: source_name.into(),
        message,
    };
    if let Some(a) = &raw.analysis {
        a.validate().map_err(|e| err(e.to_string()))?;
    }
    if let Some(d) = &raw.dakota {
        d.validate().map_err(|m| err(format!("[dakota]: {m}")))?;
    }
    Ok(())
}

impl RawConfig {
    /// The configuration as TOML (what `mlsm run` writes as config.toml).
    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(self).unwrap_or_default()
    }
}

/// Parse and validate in one go.
pub fn load(text: &str, source_name: &str, overrides: &[String]) -> Result<Setup, ConfigError> {
    Setup::from_raw(&parse_config(text, source_name, overrides)?, source_name)
}

#[cfg(test)]
mod tests;
