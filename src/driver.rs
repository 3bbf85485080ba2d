//! The Dakota analysis driver's logic: a parsed parameters file → responses, with no I/O.
//!
//! The base configuration's `[dakota]` table maps Dakota descriptors onto config keys and lists
//! the responses by position (Dakota's response labels change with `calibration_data_file`,
//! docs/dakota-protocol.md §2.1, so labels are never used to identify responses):
//! ```toml
//! [dakota]
//! variables = { zeta = "damping.zeta", xi = "lattice.stiffness_ratio", inertia = "lattice.inertia" }
//! responses = ["ps_ratio_residuals"]      # see analysis::responses for the vocabulary
//! results_format = "standard"             # "standard" | "labeled" | "json", as the deck says
//! fd_step = 1e-3                          # relative step of driver-side gradients
//! fd_central = false
//! targets = { ratio = 1.9304 }            # copper, Table 1 (c_p, c_s in km/s too)
//! ```
//! The base configuration is parsed once per process; each Dakota variable becomes a typed
//! [`Override`] of it (a number on a parsed key, no text in between); derived
//! inputs follow from the config rules (ξ = `lattice.stiffness_ratio` gives Ks = ξ·Kn; setting
//! one of a pair of alternative keys such as `inertia`/`inertia_ratio` removes the other).
//!
//! Outcomes: a **setup** error (bad base config, unmapped descriptor, wrong response count,
//! Hessians requested, a variable outside its physical range) is an `Err`: no results file.
//! A **physical** failure (Δt above Δt_cr for these inputs, a non-finite state, a missing pick)
//! is `Outcome::Fail`, which the CLI writes as `FAIL` so Dakota's `failure_capture` applies.
//!
//! Gradients requested by the ASV are computed here by finite differences: forward
//! `(f(x + h e_j) − f(x))/h` or central, with `h_j = fd_step · max(|x_j|, 1e-8)`, all perturbed
//! runs in parallel (rayon; each writes its own slot, so the result is deterministic).
//!
//! The `*_band*` responses (analysis::responses) need one run per `[analysis] band_freqs_mhz`
//! frequency: the evaluation's configuration with the Sec. 5 study's Ricker run at that
//! frequency ([`StudyPlan::runs`], [`crate::analysis::dispersion::RickerRun::overrides`]),
//! measured by `phase_at_source_frequency` like the `*_phase*` responses. They run in parallel
//! (rayon, one slot each); the base run is made only when another response needs it.

use std::collections::BTreeMap;

use rayon::prelude::*;

use crate::analysis::dispersion::{
    phase_at_source_frequency, DispersionError, DispersionOptions, FrequencyResult, StudyPlan,
};
use crate::analysis::responses::{self, ResponseName};
use crate::analysis::{analyze, AnalysisSettings};
pub use crate::config::DriverSettings;
use crate::config::{parse_raw, Key, Override, RawConfig, Setup};
use crate::dakota::params::{Evaluation, VarValue};
use crate::dakota::results::Responses;
use crate::error::ConfigError;
use crate::sim::run::Traces;

/// A setup error: no results file is written.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SetupError {
    #[error(transparent)]
    Config(#[from] ConfigError),
    #[error("{source_name}: [dakota]: {message}")]
    Dakota {
        source_name: String,
        message: String,
    },
    #[error("parameters file: {0}")]
    Request(String),
    #[error("analysis: {0}")]
    Analysis(String),
}

/// What one evaluation gives.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    Responses(Responses),
    /// A physical failure, with the reason (for stderr).
    Fail(String),
}

/// A driver bound to a base configuration, parsed once: each evaluation applies its numbers
/// to the typed configuration ([`Override`]), with no text in between.
#[derive(Debug, Clone)]
pub struct Driver {
    base: RawConfig,
    base_name: String,
    pub settings: DriverSettings,
    /// Dakota descriptor → parsed configuration key.
    keys: BTreeMap<String, Key>,
    names: Vec<ResponseName>,
    analysis: AnalysisSettings,
}

/// One evaluation's variables: the keys they set and their values.
pub type Assignments = Vec<(Key, f64)>;

impl Driver {
    /// Parse and check the base configuration and its `[dakota]` table.
    pub fn new(base_text: &str, base_name: &str) -> Result<Driver, SetupError> {
        let raw = parse_raw(base_text, base_name, &[])?;
        let derr = |m: String| SetupError::Dakota {
            source_name: base_name.into(),
            message: m,
        };
        let settings = raw.dakota.clone().ok_or_else(|| {
            derr(
                "the base configuration has no [dakota] table mapping variables and responses"
                    .into(),
            )
        })?;
        if settings.responses.is_empty() {
            return Err(derr(
                "`responses` is empty: list the responses by position".into(),
            ));
        }
        let names = settings.validate().map_err(derr)?;
        let keys = settings.keys().map_err(derr)?;
        // The full validation (lattice, Ω_max) happens per evaluation, with its variables set.
        let analysis = raw.analysis.clone().unwrap_or_default();
        analysis
            .validate()
            .map_err(|e| SetupError::Analysis(e.to_string()))?;
        if let Some(n) = names.iter().find(|n| n.needs_band()) {
            if analysis.band_freqs_mhz.is_empty() {
                let i = names.iter().position(|m| m == n).unwrap_or(0);
                return Err(derr(format!(
                    "`responses[{i}]` = {:?} needs the band frequencies: set `[analysis] band_freqs_mhz` (MHz, e.g. [1.0, 1.5, 2.0])",
                    settings.responses[i]
                )));
            }
        }
        Ok(Driver {
            base: raw,
            base_name: base_name.into(),
            settings,
            keys,
            names,
            analysis,
        })
    }

    /// The keys and values that set one evaluation's variables.
    fn assignments(&self, eval: &Evaluation) -> Result<Assignments, SetupError> {
        let mut out = Vec::new();
        for v in &eval.variables {
            let key = self.keys.get(&v.label).ok_or_else(|| {
                SetupError::Request(format!(
                    "variable `{}` is not mapped in [dakota] variables of {} (mapped: {})",
                    v.label,
                    self.base_name,
                    self.keys.keys().cloned().collect::<Vec<_>>().join(", ")
                ))
            })?;
            let value = match &v.value {
                VarValue::Real(x) => *x,
                VarValue::Integer(i) => *i as f64,
                VarValue::Str(s) => {
                    return Err(SetupError::Request(format!(
                        "variable `{}` = {s:?}: only numeric variables can be mapped",
                        v.label
                    )))
                }
            };
            if !value.is_finite() {
                return Err(SetupError::Request(format!(
                    "variable `{}` = {value}: must be a finite number (it sets `{key}`)",
                    v.label
                )));
            }
            out.push((key.clone(), value));
        }
        Ok(out)
    }

    /// The base configuration with the given key values.
    fn raw_with(&self, assignments: &[(Key, f64)]) -> Result<RawConfig, SetupError> {
        let overrides: Vec<Override> = assignments
            .iter()
            .map(|(k, v)| Override::number(k, *v))
            .collect();
        Ok(self.base.with(&overrides, &self.base_name)?)
    }

    /// The validated setup of a configuration: `Ok(Err(reason))` is a physical failure (Δt
    /// above Δt_cr for these inputs).
    fn setup_of(&self, raw: &RawConfig) -> Result<Result<Setup, String>, SetupError> {
        match Setup::from_raw(raw, &self.base_name) {
            // No response reads the energy, and sampling it changes no trace: skip it.
            Ok(s) => Ok(Ok(Setup {
                energy_samples: 0,
                ..s
            })),
            Err(e @ ConfigError::Unstable { .. }) => Ok(Err(e.to_string())),
            Err(e) => Err(e.into()),
        }
    }

    /// The validated setup at the given key values: `Ok(Err(reason))` is a physical failure
    /// (Δt above Δt_cr for these inputs).
    pub fn setup_with(
        &self,
        assignments: &[(Key, f64)],
    ) -> Result<Result<Setup, String>, SetupError> {
        self.setup_of(&self.raw_with(assignments)?)
    }

    /// [`Driver::setup_with`] for keys given as text (parsed here).
    pub fn setup_at(
        &self,
        assignments: &[(String, f64)],
    ) -> Result<Result<Setup, String>, SetupError> {
        let parsed = assignments
            .iter()
            .map(|(k, v)| {
                Key::parse(k)
                    .map(|k| (k, *v))
                    .map_err(|message| ConfigError::Override {
                        assignment: format!("{k}={v:?}"),
                        message,
                    })
            })
            .collect::<Result<Vec<_>, _>>()?;
        self.setup_with(&parsed)
    }

    /// Response values of a validated setup (`raw` its configuration, for the band runs):
    /// `Err(reason)` is a physical failure.
    pub fn values_of(
        &self,
        raw: &RawConfig,
        setup: &Setup,
    ) -> Result<Result<Vec<f64>, String>, SetupError> {
        let band = if self.names.iter().any(|n| n.needs_band()) {
            match self.band(raw, setup)? {
                Ok(b) => b,
                Err(reason) => return Ok(Err(reason)),
            }
        } else {
            Vec::new()
        };
        if self.names.iter().all(|n| n.needs_band()) {
            return Ok(responses::evaluate_with_band(
                &self.names,
                None,
                None,
                &band,
                &self.settings.targets,
            ));
        }
        let out = match setup.run(|_, _| {}) {
            Ok(o) => o,
            Err(e) => return Ok(Err(e.to_string())),
        };
        self.values_from(setup, &out.traces, &band)
    }

    /// The band runs' measurements, one per band frequency in order: `Ok(Err(reason))` is a
    /// physical failure (a frequency at or above a cut-off, a failed run, Δt too large).
    pub fn band(
        &self,
        raw: &RawConfig,
        setup: &Setup,
    ) -> Result<Result<Vec<FrequencyResult>, String>, SetupError> {
        let windows = self.analysis.phase_windows();
        // The plan's durations cover the S window (the wider one) of the farthest receiver.
        let options = DispersionOptions {
            freqs_mhz: self.analysis.band_freqs_mhz.clone(),
            window_periods: windows.s_window_periods,
            taper_periods: windows.s_taper_periods,
            ..DispersionOptions::default()
        };
        let plan = match StudyPlan::new(setup, &options) {
            Ok(p) => p,
            Err(e @ DispersionError::AboveCutoff { .. }) => return Ok(Err(e.to_string())),
            Err(e) => return Err(SetupError::Analysis(format!("band runs: {e}"))),
        };
        let results: Vec<Result<Result<FrequencyResult, String>, SetupError>> = plan
            .runs()
            .par_iter()
            .map(|run| {
                let overrides = run.overrides()?;
                let s = match self.setup_of(&raw.with(&overrides, &self.base_name)?)? {
                    Ok(s) => s,
                    Err(reason) => return Ok(Err(reason)),
                };
                let out = match s.run(|_, _| {}) {
                    Ok(o) => o,
                    Err(e) => return Ok(Err(format!("the band run at {} MHz: {e}", run.f_mhz))),
                };
                self.phase(&s, &out.traces)
            })
            .collect();
        let mut band = Vec::with_capacity(results.len());
        for r in results {
            match r? {
                Ok(fr) => band.push(fr),
                Err(reason) => return Ok(Err(reason)),
            }
        }
        Ok(Ok(band))
    }

    /// The phase measurement at a run's source frequency: `Ok(Err(reason))` when there is no
    /// propagating S (or P) at that frequency for these inputs.
    fn phase(
        &self,
        setup: &Setup,
        traces: &Traces,
    ) -> Result<Result<FrequencyResult, String>, SetupError> {
        match phase_at_source_frequency(setup, traces, &self.analysis.phase_windows()) {
            Ok(p) => Ok(Ok(p)),
            Err(e @ DispersionError::AboveCutoff { .. }) => Ok(Err(e.to_string())),
            Err(e) => Err(SetupError::Analysis(e.to_string())),
        }
    }

    /// Response values from a finished run's traces: the analysis the responses need (arrival
    /// picks only when a first-arrival response is listed, the phase measurement only when a
    /// phase response is), then the values in order. `Err(reason)` is a physical failure.
    /// The `*_band*` responses need their own runs ([`Driver::values_of`]).
    pub fn values_from_traces(
        &self,
        setup: &Setup,
        traces: &Traces,
    ) -> Result<Result<Vec<f64>, String>, SetupError> {
        self.values_from(setup, traces, &[])
    }

    fn values_from(
        &self,
        setup: &Setup,
        traces: &Traces,
        band: &[FrequencyResult],
    ) -> Result<Result<Vec<f64>, String>, SetupError> {
        let an = if self
            .names
            .iter()
            .any(|n| !n.needs_phase() && !n.needs_band())
        {
            Some(
                analyze(setup, traces, &self.analysis)
                    .map_err(|e| SetupError::Analysis(e.to_string()))?,
            )
        } else {
            None
        };
        let phase = if self.names.iter().any(|n| n.needs_phase()) {
            match self.phase(setup, traces)? {
                Ok(p) => Some(p),
                Err(reason) => return Ok(Err(reason)),
            }
        } else {
            None
        };
        Ok(responses::evaluate_with_band(
            &self.names,
            an.as_ref(),
            phase.as_ref(),
            band,
            &self.settings.targets,
        ))
    }

    /// Response values at the given key values: `Ok(Err(reason))` is a physical failure.
    pub fn values_at(
        &self,
        assignments: &[(Key, f64)],
    ) -> Result<Result<Vec<f64>, String>, SetupError> {
        let raw = self.raw_with(assignments)?;
        match self.setup_of(&raw)? {
            Ok(setup) => self.values_of(&raw, &setup),
            Err(reason) => Ok(Err(reason)),
        }
    }

    /// How many values the responses give for a setup (its receivers decide).
    pub fn count_for(&self, setup: &Setup) -> usize {
        responses::count(
            &self.names,
            responses::receiver_counts(setup, &self.analysis),
            self.analysis.band_freqs_mhz.len(),
        )
    }

    /// Evaluate one parameters-file evaluation, honouring its active set vector.
    pub fn evaluate(&self, eval: &Evaluation) -> Result<Outcome, SetupError> {
        if eval.any_hessian() {
            return Err(SetupError::Request("Hessians were requested (ASV bit 4): mlsm gives values and gradients only; use `no_hessians` in the deck".into()));
        }
        let base = self.assignments(eval)?;
        let mut resp = Responses::for_evaluation(eval);
        let raw = self.raw_with(&base)?;
        let setup = match self.setup_of(&raw)? {
            Ok(s) => s,
            Err(reason) => return Ok(Outcome::Fail(reason)),
        };
        // Mapped variables can move receivers (e.g. the spacing), so count for this setup.
        let n_values = self.count_for(&setup);
        if eval.functions.len() != n_values {
            return Err(SetupError::Request(format!(
                "Dakota asks for {} functions but the responses configured in {} ({}) give {}",
                eval.functions.len(),
                self.base_name,
                self.settings.responses.join(", "),
                n_values
            )));
        }
        if !(eval.any_value() || eval.any_gradient()) {
            return Ok(Outcome::Responses(resp));
        }
        let f0 = match self.values_of(&raw, &setup)? {
            Ok(v) => v,
            Err(reason) => return Ok(Outcome::Fail(reason)),
        };
        let mut grads: Vec<Vec<f64>> = vec![Vec::new(); f0.len()];
        if eval.any_gradient() {
            // DVV ids are 1-based positions in the variables list.
            let ids: Vec<usize> = eval.derivative_variables.iter().map(|d| d.id).collect();
            let mut points = Vec::new();
            for &id in &ids {
                let j = id
                    .checked_sub(1)
                    .filter(|&j| j < base.len())
                    .ok_or_else(|| {
                        SetupError::Request(format!(
                            "DVV id {id} does not name one of the {} variables",
                            base.len()
                        ))
                    })?;
                let h = self.settings.fd_step * base[j].1.abs().max(1e-8);
                let steps: &[f64] = if self.settings.fd_central {
                    &[1.0, -1.0]
                } else {
                    &[1.0]
                };
                for &s in steps {
                    let mut p = base.clone();
                    p[j].1 += s * h;
                    points.push((j, s * h, p));
                }
            }
            let results: Vec<Result<Result<Vec<f64>, String>, SetupError>> = points
                .par_iter()
                .map(|(_, _, p)| self.values_at(p))
                .collect();
            let mut vals = Vec::with_capacity(results.len());
            for r in results {
                match r? {
                    Ok(v) => vals.push(v),
                    Err(reason) => {
                        return Ok(Outcome::Fail(format!(
                            "finite-difference point failed: {reason}"
                        )))
                    }
                }
            }
            let per = if self.settings.fd_central { 2 } else { 1 };
            for (k, _) in ids.iter().enumerate() {
                let h = points[k * per].1;
                for (i, g) in grads.iter_mut().enumerate() {
                    let d = if self.settings.fd_central {
                        (vals[2 * k][i] - vals[2 * k + 1][i]) / (2.0 * h)
                    } else {
                        (vals[k][i] - f0[i]) / h
                    };
                    g.push(d);
                }
            }
        }
        for (i, f) in resp.functions.iter_mut().enumerate() {
            if f.asv & 1 != 0 {
                f.value = Some(f0[i]);
            }
            if f.asv & 2 != 0 {
                f.gradient = Some(grads[i].clone());
            }
        }
        Ok(Outcome::Responses(resp))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config;
    use crate::dakota::params::parse_parameters;

    const BASE: &str = include_str!("../dakota/copper.toml");

    fn params(zeta: &str) -> String {
        format!(
            "3 variables\n{zeta} zeta\n0.2 xi\n0.04 inertia\n1 functions\n1 ASV_1:least_sq_term_1\n\
             3 derivative_variables\n1 DVV_1:zeta\n2 DVV_2:xi\n3 DVV_3:inertia\n\
             0 analysis_components\n1 eval_id\n0 metadata\n"
        )
    }

    #[test]
    fn numbers_on_parsed_keys_give_the_setup_of_the_text_overrides() {
        let d = Driver::new(BASE, "copper.toml").unwrap();
        let eval = &parse_parameters(&params("6.5e-02")).unwrap()[0];
        let a = d.assignments(eval).unwrap();
        let typed = d.setup_with(&a).unwrap().unwrap();
        let text: Vec<String> = a.iter().map(|(k, v)| format!("{k}={v:?}")).collect();
        let parsed = config::load(BASE, "copper.toml", &text).unwrap();
        assert_eq!(typed.zeta, 0.065);
        assert_eq!(typed.params, parsed.params);
        assert_eq!((typed.dt, typed.steps), (parsed.dt, parsed.steps));
        assert_eq!(typed.receivers, parsed.receivers);
        assert_eq!(typed.energy_samples, 0);
    }

    #[test]
    fn a_nan_variable_is_refused_by_name() {
        let d = Driver::new(BASE, "copper.toml").unwrap();
        let eval = &parse_parameters(&params("NaN")).unwrap()[0];
        let e = d.evaluate(eval).unwrap_err().to_string();
        assert_eq!(
            e,
            "parameters file: variable `zeta` = NaN: must be a finite number (it sets `damping.zeta`)"
        );
    }
}
