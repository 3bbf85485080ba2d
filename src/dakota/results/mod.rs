//! Dakota results files (docs/dakota-protocol.md §3): [`write`] writes them so Dakota 6.24
//! accepts them, [`read`] reads any driver's results file exactly the way Dakota 6.24 would
//! (§3.5). The two share only the types of this module: what one evaluation's responses are.

use serde::Serialize;

pub use super::format::ResultsFormat;
use super::params::{Evaluation, FunctionRequest};

pub mod read;
pub mod write;

pub use read::{
    read_results, read_results_for, AbortCause, ReadProblem, ResultsOutcome, ResultsReadError,
};
pub use write::{write_fail, write_results, write_results_batch, BatchEntry, Part, ResultsError};

/// One response function's results.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FunctionResponse {
    /// Response label (the JSON key; written after values in labeled mode).
    pub label: String,
    /// ASV code from the parameters file (bit 1 value, 2 gradient, 4 Hessian).
    pub asv: u8,
    /// Function value (required when `asv & 1`).
    pub value: Option<f64>,
    /// Gradient, one entry per derivative variable (required when `asv & 2`).
    pub gradient: Option<Vec<f64>>,
    /// Hessian, `n_dvv` rows of `n_dvv` entries (required when `asv & 4`).
    pub hessian: Option<Vec<Vec<f64>>>,
}

/// One metadata value (docs/dakota-protocol.md §2.1 `MD_i`, m01).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MetadataValue {
    /// Metadata label (e.g. `cost`).
    pub label: String,
    /// Its value; every declared metadata value must be written (m02).
    pub value: Option<f64>,
}

/// The responses of one evaluation, in response order.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Responses {
    /// Per-function results, in the parameters file's response order.
    pub functions: Vec<FunctionResponse>,
    /// Metadata values, in the parameters file's metadata order.
    pub metadata: Vec<MetadataValue>,
    /// Number of derivative variables (gradient length, Hessian dimension).
    pub n_dvv: usize,
}

impl Responses {
    /// Empty responses shaped after a request: labels, ASV, metadata labels, DVV count.
    pub fn new(functions: &[FunctionRequest], metadata: &[String], n_dvv: usize) -> Self {
        Self {
            functions: functions
                .iter()
                .map(|f| FunctionResponse {
                    label: f.label.clone(),
                    asv: f.asv,
                    value: None,
                    gradient: None,
                    hessian: None,
                })
                .collect(),
            metadata: metadata
                .iter()
                .map(|label| MetadataValue {
                    label: label.clone(),
                    value: None,
                })
                .collect(),
            n_dvv,
        }
    }

    /// Empty responses shaped after a parsed evaluation.
    pub fn for_evaluation(eval: &Evaluation) -> Self {
        Self::new(&eval.functions, &eval.metadata, eval.n_dvv())
    }

    fn any_derivative(&self) -> bool {
        self.functions.iter().any(|f| f.asv & 6 != 0)
    }
}
