//! The `[dakota]` table: how the Dakota analysis driver maps Dakota's variables onto
//! configuration keys and which responses it gives, by position (see [`crate::driver`]).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::Key;
use crate::analysis::responses::{self, ResponseName, Targets};
use crate::dakota::format::ResultsFormat;

/// The `[dakota]` table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DriverSettings {
    /// Dakota descriptor → configuration key.
    #[serde(default)]
    pub variables: BTreeMap<String, String>,
    /// Responses by position.
    #[serde(default)]
    pub responses: Vec<String>,
    #[serde(default)]
    /// How results are written: `standard`, `labeled` or `json`, as the deck says.
    pub results_format: ResultsFormat,
    /// Relative finite-difference step of driver-side gradients.
    #[serde(default = "default_fd_step")]
    pub fd_step: f64,
    #[serde(default)]
    pub fd_central: bool,
    #[serde(default)]
    pub targets: Targets,
}

fn default_fd_step() -> f64 {
    1e-3
}

impl DriverSettings {
    /// The responses, checked against the vocabulary, and the ranges of the numbers. The
    /// message names the key and what is allowed.
    pub fn validate(&self) -> Result<Vec<ResponseName>, String> {
        let mut names = Vec::new();
        for (k, n) in self.responses.iter().enumerate() {
            names.push(ResponseName::parse(n).ok_or_else(|| {
                format!(
                    "`responses[{k}]` = {n:?}: unknown response; allowed: {}",
                    responses::NAMES
                )
            })?);
        }
        if !(self.fd_step.is_finite() && self.fd_step > 0.0 && self.fd_step < 0.5) {
            return Err(format!("`fd_step` = {}: must be in (0, 0.5)", self.fd_step));
        }
        for (k, v) in [
            ("targets.ratio", self.targets.ratio),
            ("targets.c_p", self.targets.c_p),
            ("targets.c_s", self.targets.c_s),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("`{k}` = {v}: must be finite and > 0"));
            }
        }
        self.keys()?;
        Ok(names)
    }

    /// Dakota descriptor → parsed configuration key.
    pub fn keys(&self) -> Result<BTreeMap<String, Key>, String> {
        self.variables
            .iter()
            .map(|(label, key)| {
                Key::parse(key)
                    .map(|k| (label.clone(), k))
                    .map_err(|m| format!("`variables.{label}` = {key:?}: {m}"))
            })
            .collect()
    }
}
