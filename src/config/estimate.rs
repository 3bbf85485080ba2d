//! What a run will need, from the configuration alone: its memory and its node-steps.
//!
//! The validation calls [`Estimate::of`] before the lattice is built, so a model that cannot
//! fit is refused (exit 2, naming the keys that drive the size) instead of aborting in an
//! allocation. The counts come from the geometry: the padded grid has the row and column
//! counts of `Lattice::new` (the same floor formulas, in `f64` so that absurd inputs cannot
//! overflow), the node count is the domain's area over the cell area √3 d²/2, and the
//! recording follows `sim::run::execute`. Pure: no I/O.
//!
//! The limit itself is the process's [`MemoryBudget`], which only the command line sets (from
//! `--max-memory` and the available memory); without one nothing is refused.
//!
//! What is counted, in bytes (`P` padded grid points, `N` nodes):
//! - lattice: the validated lattice's mask and existence flags (2 P) and node list (8 N), the
//!   simulator's copy of it (2 P + 8 N), per-point masses and inertias (16 P), the twelve state
//!   and coefficient fields (12 × 8 (P + 512)) and the energy pass's three previous-velocity
//!   copies (24 P);
//! - traces: `samples × (8 + 24 × receivers)` (`Traces::bytes`), preallocated at the start;
//! - snapshots: 24 N each, all held until the run ends, plus writing one `.vtu`: a node
//!   numbering (8 P) and the triangle list (2 N triangles of 24 bytes);
//! - analysis (an `[analysis]` table): per-receiver copies and spectra, at most the traces'
//!   size again.
//!
//! Bytes are counted as used, not as reserved: a `Vec` grown by doubling reserves up to twice
//! its length, but the kernel makes only the written pages resident.
//!
//! Not counted: the program itself and its threads (a few MB, the same for every run), the
//! per-row run lists (a few words per row), the analysis's small tables and the FEM of the
//! reproduction's cross-check, which no configuration key selects.

use std::sync::RwLock;

use serde::Serialize;

use super::RawConfig;
use crate::error::ConfigError;
use crate::lattice::{Domain, SQRT3_2};

/// Memory and work of one run, before anything is allocated.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Estimate {
    /// Points of the padded grid, (nx + 2)(ny + 2).
    #[serde(serialize_with = "whole")]
    pub grid_points: f64,
    /// Nodes (from the domain's area; exact for a periodic box).
    #[serde(serialize_with = "whole")]
    pub nodes: f64,
    pub steps: u64,
    /// Recorded samples per receiver (the first at t = 0 included).
    #[serde(serialize_with = "whole")]
    pub samples: f64,
    #[serde(serialize_with = "whole")]
    pub receivers: f64,
    #[serde(serialize_with = "whole")]
    pub snapshots: f64,
    /// nodes × steps.
    pub node_steps: f64,
    /// Bytes of the lattice and simulator arrays.
    #[serde(serialize_with = "whole")]
    pub lattice_bytes: f64,
    /// Bytes of the recorded traces.
    #[serde(serialize_with = "whole")]
    pub trace_bytes: f64,
    /// Bytes of the snapshots (held fields plus writing one file).
    #[serde(serialize_with = "whole")]
    pub snapshot_bytes: f64,
    /// Bytes of the analysis, when the configuration has one.
    #[serde(serialize_with = "whole")]
    pub analysis_bytes: f64,
    /// The sum of the above.
    #[serde(serialize_with = "whole")]
    pub total_bytes: f64,
}

/// Counts and byte counts are whole numbers in `run.json` (saturating at u64::MAX; they
/// are `f64` here so that absurd inputs cannot overflow).
fn whole<S: serde::Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_u64(v.ceil() as u64)
}

/// Relative tolerance of `Lattice::new` when it decides row and column counts.
const INSIDE_TOL: f64 = 1e-9;
/// Spare values of each `sim::field::Field` in its arena (one 4 KiB page / 8, for the stagger).
const FIELD_PAD: f64 = 512.0;
/// State and coefficient fields of a `Simulation` (u, θ, v, ω, next u, θ; Δt/m, Δt/I, decay).
const FIELDS: f64 = 12.0;

/// Previous-velocity copies of the energy pass (only runs that sample energy have them).
const PREVIOUS_VELOCITIES: f64 = 3.0;

impl Estimate {
    /// The estimate of a run on `domain` with spacing `d` (mm), `steps` steps recorded every
    /// `sample_every` steps; receivers, snapshots, energy sampling and analysis from `raw`.
    pub fn of(raw: &RawConfig, domain: &Domain, d: f64, steps: u64, sample_every: u64) -> Self {
        let h = d * SQRT3_2;
        let cell = SQRT3_2 * d * d;
        let (nx, ny, nodes) = match *domain {
            Domain::HalfDisc { radius } => {
                let top = (radius / h + INSIDE_TOL).floor();
                let half = (radius / d + INSIDE_TOL).floor();
                let area = 0.5 * std::f64::consts::PI * radius * radius;
                (2.0 * half + 1.0, top + 1.0, (area / cell).round())
            }
            Domain::Rectangle { width, height } => {
                let top = (height / h + INSIDE_TOL).floor();
                let half = (0.5 * width / d + INSIDE_TOL).floor();
                let (nx, ny) = (2.0 * half + 1.0, top + 1.0);
                (nx, ny, nx * ny)
            }
            Domain::Periodic { nx, ny } => (nx as f64, ny as f64, nx as f64 * ny as f64),
        };
        let grid_points = (nx + 2.0) * (ny + 2.0);
        // One lattice (mask, exists, node list), shared by the set-up and the run; the
        // uniform masses and inertias are scalars, not per-node arrays.
        let energy = if raw.output.energy_samples > 0 {
            PREVIOUS_VELOCITIES * 8.0 * grid_points
        } else {
            0.0
        };
        let lattice_bytes =
            (2.0 * grid_points + 8.0 * nodes) + FIELDS * 8.0 * (grid_points + FIELD_PAD) + energy;

        let receivers = surface_receivers(raw) + raw.receivers.points.len() as f64;
        let samples = (steps / sample_every.max(1)) as f64 + 1.0;
        let trace_bytes = samples * (8.0 + 24.0 * receivers);
        let snapshots = raw.output.snapshots.len() as f64;
        let snapshot_bytes = if snapshots > 0.0 {
            snapshots * 24.0 * nodes + 8.0 * grid_points + 24.0 * 2.0 * nodes
        } else {
            0.0
        };
        let analysis_bytes = if raw.analysis.is_some() {
            trace_bytes
        } else {
            0.0
        };
        Estimate {
            grid_points,
            nodes,
            steps,
            samples,
            receivers,
            snapshots,
            node_steps: nodes * steps as f64,
            lattice_bytes,
            trace_bytes,
            snapshot_bytes,
            analysis_bytes,
            total_bytes: lattice_bytes + trace_bytes + snapshot_bytes + analysis_bytes,
        }
    }

    /// The estimate, refused when it does not fit in the process's [`MemoryBudget`]: the one
    /// call of the validation, made before the lattice is built.
    pub fn within_budget(
        raw: &RawConfig,
        domain: &Domain,
        d: f64,
        steps: u64,
        sample_every: u64,
        source_name: &str,
    ) -> Result<Estimate, ConfigError> {
        let e = Estimate::of(raw, domain, d, steps, sample_every);
        e.check(
            raw,
            domain,
            d,
            MemoryBudget::current().as_ref(),
            source_name,
        )?;
        Ok(e)
    }

    /// Refuse the run when it needs more than `budget`. The message names the keys that
    /// drive the estimate, their values, the estimate by part and the limit.
    pub fn check(
        &self,
        raw: &RawConfig,
        domain: &Domain,
        d: f64,
        budget: Option<&MemoryBudget>,
        source_name: &str,
    ) -> Result<(), ConfigError> {
        let budget = match budget {
            Some(b) if self.total_bytes > b.bytes as f64 => b,
            _ => return Ok(()),
        };
        let (geo_keys, geo_values) = match *domain {
            Domain::HalfDisc { radius } => ("lattice.radius", format!("R = {radius} mm")),
            Domain::Rectangle { width, height } => (
                "lattice.width, lattice.height",
                format!("{width} × {height} mm"),
            ),
            Domain::Periodic { nx, ny } => ("lattice.nx, lattice.ny", format!("{nx} × {ny}")),
        };
        let t = &raw.time;
        let mut keys =
            format!("lattice.spacing, {geo_keys}, time.duration, time.sample_interval, receivers");
        if self.snapshots > 0.0 {
            keys.push_str(", output.snapshots");
        }
        Err(ConfigError::Invalid {
            source_name: source_name.into(),
            key: keys,
            value: format!(
                "d = {d} mm, {geo_values}, {} µs sampled every {} µs ({} steps), {} receivers, {} snapshots",
                t.duration, t.sample_interval, self.steps, self.receivers, self.snapshots
            ),
            allowed: format!(
                "the run needs about {} of memory (lattice {}: {} nodes on a {}-point grid; \
                 traces {}: {} samples × {} receivers; snapshots {}; analysis {}; \
                 {} node-steps), more than {}; use a coarser spacing, a smaller domain, a \
                 shorter duration, a longer sample interval or fewer receivers",
                bytes(self.total_bytes),
                bytes(self.lattice_bytes),
                count(self.nodes),
                count(self.grid_points),
                bytes(self.trace_bytes),
                count(self.samples),
                self.receivers,
                bytes(self.snapshot_bytes),
                bytes(self.analysis_bytes),
                count(self.node_steps),
                budget.what,
            ),
        })
    }
}

/// Receivers of the surface line, counted as the validation will (0 when the line is absent
/// or invalid; the validation then names the key).
fn surface_receivers(raw: &RawConfig) -> f64 {
    match &raw.receivers.surface {
        Some(line) if line.step.is_finite() && line.step > 0.0 && line.stop >= line.start => {
            ((line.stop - line.start) / line.step + 1e-9).floor() + 1.0
        }
        _ => 0.0,
    }
}

/// A count for messages: whole below a million, else three significant digits (`4.01e10`).
fn count(n: f64) -> String {
    if n < 1e6 {
        format!("{n:.0}")
    } else {
        format!("{n:.2e}")
    }
}

/// A byte count for messages: `23.09 GB (21.51 GiB)`.
pub fn bytes(b: f64) -> String {
    const GIB: f64 = 1024.0 * 1024.0 * 1024.0;
    const MIB: f64 = 1024.0 * 1024.0;
    if b >= GIB {
        format!("{:.2} GiB", b / GIB)
    } else if b >= MIB {
        format!("{:.1} MiB", b / MIB)
    } else {
        format!("{:.0} KiB", b / 1024.0)
    }
}

/// The most memory one run may take, and where the limit comes from (for the message).
#[derive(Debug, Clone, PartialEq)]
pub struct MemoryBudget {
    pub bytes: u64,
    /// E.g. `--max-memory 2GiB` or `the available memory (MemAvailable, 21.83 GiB)`.
    pub what: String,
}

static BUDGET: RwLock<Option<MemoryBudget>> = RwLock::new(None);

impl MemoryBudget {
    /// Set the limit for every later validation in this process (`None`: no limit). The
    /// command line calls it once, before any configuration is read.
    pub fn install(budget: Option<MemoryBudget>) {
        if let Ok(mut b) = BUDGET.write() {
            *b = budget;
        }
    }

    /// The limit in force.
    pub fn current() -> Option<MemoryBudget> {
        BUDGET.read().ok().and_then(|b| b.clone())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lattice::Lattice;

    fn quick() -> RawConfig {
        super::super::parse_config(super::super::preset_text("quick").unwrap(), "quick", &[])
            .unwrap()
    }

    #[test]
    fn grid_points_equal_the_lattice_and_nodes_its_area() {
        for (d, domain) in [
            (0.2, Domain::HalfDisc { radius: 10.0 }),
            (0.08, Domain::HalfDisc { radius: 20.0 }),
            (0.05, Domain::HalfDisc { radius: 3.0 }),
            (
                0.1,
                Domain::Rectangle {
                    width: 7.0,
                    height: 3.0,
                },
            ),
            (1.0, Domain::Periodic { nx: 12, ny: 8 }),
        ] {
            let e = Estimate::of(&quick(), &domain, d, 100, 2);
            let lat = Lattice::new(d, domain.clone());
            assert_eq!(e.grid_points, lat.exists.len() as f64, "{domain:?}");
            // The area count misses or adds part of the boundary row: O(perimeter/d) nodes.
            let n = lat.node_count() as f64;
            let size = match domain {
                Domain::HalfDisc { radius } => radius,
                Domain::Rectangle { width, height } => width.min(height),
                Domain::Periodic { .. } => f64::INFINITY,
            };
            let tol = 4.0 * d / size;
            assert!(
                (e.nodes - n).abs() <= tol * n,
                "{domain:?}: {} vs {n} (tolerance {tol})",
                e.nodes
            );
            assert_eq!(e.node_steps, e.nodes * 100.0);
        }
    }

    #[test]
    fn traces_match_what_the_recording_allocates() {
        let raw = quick();
        // quick: 7 surface receivers, no points.
        let e = Estimate::of(&raw, &Domain::HalfDisc { radius: 10.0 }, 0.2, 600, 2);
        assert_eq!(e.receivers, 7.0);
        assert_eq!(e.samples, 301.0);
        assert_eq!(e.trace_bytes, 301.0 * (8.0 + 24.0 * 7.0));
    }

    #[test]
    fn absurd_inputs_give_finite_huge_estimates_not_overflows() {
        let raw = quick();
        let e = Estimate::of(&raw, &Domain::HalfDisc { radius: 10.0 }, 1e-9, u64::MAX, 1);
        assert!(e.total_bytes.is_finite() && e.total_bytes > 1e20, "{e:?}");
        assert!(e.node_steps > 1e30);
    }

    #[test]
    fn a_run_over_the_budget_is_refused_naming_the_keys() {
        let raw = quick();
        let domain = Domain::HalfDisc { radius: 10.0 };
        let e = Estimate::of(&raw, &domain, 0.2, 600, 2);
        let fits = MemoryBudget {
            bytes: e.total_bytes.ceil() as u64,
            what: "--max-memory".into(),
        };
        assert_eq!(e.check(&raw, &domain, 0.2, Some(&fits), "quick"), Ok(()));
        assert_eq!(e.check(&raw, &domain, 0.2, None, "quick"), Ok(()));
        let tight = MemoryBudget {
            bytes: fits.bytes - 1,
            what: "--max-memory 1KiB".into(),
        };
        let msg = e
            .check(&raw, &domain, 0.2, Some(&tight), "quick")
            .unwrap_err()
            .to_string();
        for frag in [
            "quick: `lattice.spacing, lattice.radius, time.duration, time.sample_interval, receivers`",
            "d = 0.2 mm, R = 10 mm",
            "7 receivers",
            "more than --max-memory 1KiB",
            "node-steps",
        ] {
            assert!(msg.contains(frag), "{frag:?} not in {msg}");
        }
    }

    #[test]
    fn byte_counts_read_in_binary_units() {
        assert_eq!(bytes(23_094_946_419.0), "21.51 GiB");
        assert_eq!(bytes(25.0 * 1024.0 * 1024.0), "25.0 MiB");
        assert_eq!(bytes(2048.0), "2 KiB");
    }
}
