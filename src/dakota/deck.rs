//! # Dakota input-deck subset for the built-in NL2SOL fallback
//!
//! `mlsm calibrate DECK.in` reads the same decks that Dakota 6.24 runs. This
//! module turns deck text into a validated [`CalibrationDeck`]; it does no
//! I/O (the CLI reads the deck and the calibration data file and passes
//! text in).
//!
//! ## Syntax (Dakota reference manual, "Input File Formatting")
//! - six blocks: `environment`, `method`, `model`, `variables`,
//!   `interface`, `responses`, each starting at its keyword and ending at
//!   the next block keyword; `method`, `variables`, `interface` and
//!   `responses` are required, each at most once (the fallback runs one
//!   method on one model);
//! - `#` comments, optional `=`, commas as separators, `'...'`/`"..."`
//!   strings, trailing `\` continuations, case-insensitive keywords;
//! - list abbreviations `N*value` and `L:S:U` / `L:U`;
//! - keyword aliases from `dakota.input.nspec` (`cdv_initial_point`,
//!   `least_squares_terms`, `tabular_graphics_data`, `method_pointer`,
//!   `dir_tag`, `fd_gradient_step_size`, ...); abbreviations are rejected
//!   (Dakota 6.24), except `analysis_driver`, used by Dakota's own examples.
//!
//! ## The subset
//! - `environment`: `tabular_data` [`tabular_data_file`,
//!   `annotated|freeform|custom_annotated`], `output_precision`,
//!   `top_method_pointer`, `output_file`, `error_file`, `write_restart`,
//!   `check`; `graphics` is ignored with a warning.
//! - `method`: `list_parameter_study list_of_points`, `vector_parameter_study`
//!   (`final_point` or `step_vector`, `num_steps`), `centered_parameter_study`
//!   (`step_vector`, `steps_per_variable`), `multidim_parameter_study partitions`
//!   ([`ParameterStudy`], with `response_functions`/`objective_functions` or
//!   `calibration_terms` and `no_gradients`); or `nl2sol` with `function_precision`, `absolute_conv_tol`,
//!   `x_conv_tol`, `singular_conv_tol`, `singular_radius`, `false_conv_tol`,
//!   `initial_trust_radius`, `covariance`, `regression_diagnostics`,
//!   `convergence_tolerance`, `max_iterations`, `max_function_evaluations`,
//!   `speculative`, `scaling`, `model_pointer`, plus `id_method`, `output`,
//!   `final_solutions` (the nspec list for nl2sol). Other method names are
//!   errors; any other word is a [`DeckWarning`] (Dakota 6.24 silently
//!   switches methods on some of them, docs/dakota-protocol.md §4).
//! - `model single` with pointers (optional block).
//! - `variables`: `continuous_design N` with `initial_point`,
//!   `lower_bounds`, `upper_bounds`, `descriptors`, `scale_types`, `scales`;
//!   `id_variables`.
//! - `interface`: `analysis_drivers`, `analysis_components`, `fork` (assumed with a warning when
//!   absent; `system`, `direct` etc. are errors), `parameters_file`,
//!   `results_file`, `file_tag`, `file_save`, `parameters_format
//!   standard|aprepro|json`, `results_format standard [labeled]|json`,
//!   legacy `aprepro`/`labeled`, `work_directory` [`named`,
//!   `directory_tag`, `directory_save`, `link_files`, `copy_files`,
//!   `replace`], `allow_existing_results`, `failure_capture
//!   abort|retry N|recover ..|continuation`, `deactivate ..`,
//!   `asynchronous [evaluation_concurrency N]` or `batch [size N]`.
//! - `responses`: `calibration_terms N`, `descriptors`, `weights`,
//!   `primary_scales`, `calibration_data_file` (or a `calibration_data`
//!   block with `scalar_data_file`) with `num_experiments`,
//!   `experiment_variance_type`; `analytic_gradients` or
//!   `numerical_gradients` [`method_source dakota|vendor`, `interval_type
//!   forward|central`, `fd_step_size`]; `no_hessians` is required.
//!
//! ## Defaults (Dakota's; source in each field's documentation)
//! Initial point 0 repaired into the bounds, bounds ±inf, descriptors
//! `cdv_i` and `least_sq_term_i`, FD `dakota`/`forward`/relative step 0.001,
//! calibration data annotated with 1 experiment, tabular file
//! `dakota_tabular.dat` annotated, NL2SOL convergence tolerance 1e-4,
//! `max_iterations` 100, `max_function_evaluations` 1000.
//!
//! The parsed deck records what Dakota would use. The built-in solver departs
//! from two of these defaults when the deck leaves the keyword out: it takes
//! NL2SOL's own relative function tolerance 1e-10 instead of 1e-4 and the FD
//! step 1e-7 instead of 0.001, and prints a note for each
//! ([`solver_settings`](crate::calibrate::setup::solver_settings)).

mod build;
mod data;
mod error;
mod grammar;
mod token;
mod types;

#[cfg(test)]
mod tests;

pub use super::format::{ParamsFormat, ResultsFormat};
pub use data::parse_calibration_data;
pub use error::{DeckError, DeckErrorKind, DeckWarning};
pub use token::{tokenize, Token, TokenKind};
pub use types::{
    CalibrationDataSpec, CalibrationDeck, CalibrationResponses, Concurrency, ContinuousDesign,
    DataFileFormat, Deactivate, Environment, ExperimentData, FailureCapture, FdStepType,
    GradientSource, Gradients, Interface, IntervalType, Nl2solSettings, NumericalGradients,
    OutputLevel, ParameterStudy, ResponseKind, ScaleType, SingleModel, TabularData, TabularFormat,
    VarianceType, VectorSpec, WorkDirectory, DEFAULT_CONVERGENCE_TOLERANCE,
    DEFAULT_FUNCTION_PRECISION, DEFAULT_MAX_FUNCTION_EVALUATIONS, DEFAULT_MAX_ITERATIONS,
};

/// Parse and validate a Dakota deck for NL2SOL calibration.
///
/// Errors name the line and keyword; warnings (ignored keywords, Dakota
/// behaviour that the fallback mirrors) are returned in
/// [`CalibrationDeck::warnings`].
pub fn parse_deck(text: &str) -> Result<CalibrationDeck, DeckError> {
    let tokens = tokenize(text)?;
    let mut warnings = Vec::new();
    let blocks = grammar::parse_blocks(&tokens, &mut warnings)?;
    build::build_deck(&blocks, warnings)
}
