//! The parameters-file and results-file formats (docs/dakota-protocol.md §2, §3): one type each,
//! shared by the deck (`parameters_format`, `results_format`), the parameters reader and writer,
//! the results writer and reader, the analysis driver's `[dakota] results_format` and the
//! built-in solver's fork interface.

use std::fmt;

use serde::{Deserialize, Serialize};

/// Which of Dakota's three parameters-file formats a text is in (the deck's
/// `parameters_format`, §2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ParamsFormat {
    /// `parameters_format standard` (the default).
    #[default]
    Standard,
    /// `parameters_format aprepro` (or the legacy keywords `aprepro`, `dprepro`).
    Aprepro,
    /// `parameters_format json`.
    Json,
}

impl fmt::Display for ParamsFormat {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Standard => "standard",
            Self::Aprepro => "aprepro",
            Self::Json => "json",
        })
    }
}

/// Which results-file format a driver writes and Dakota reads (the deck's `results_format`,
/// §3). In a configuration's `[dakota]` table the names are `standard`, `labeled` and `json`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ResultsFormat {
    /// `results_format standard` (default): labels optional and ignored.
    #[default]
    Standard,
    /// `results_format standard labeled` (or the legacy `labeled`): labels enforced, in order.
    #[serde(rename = "labeled")]
    StandardLabeled,
    /// `results_format json`.
    Json,
}
