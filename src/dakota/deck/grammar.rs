//! Keyword tables for the supported subset of Dakota's input specification
//! (`dakota.input.nspec`, keyword names and aliases copied from it) and a
//! NIDR-style scoped parser that turns tokens into a keyword tree.
//!
//! Scoping: after a keyword with sub-keywords, the next word is looked up
//! among its sub-keywords first, then among its parent's, and so on up to the
//! block. If it is found nowhere in scope but exists deeper in the block's
//! tree under parents that were already given, it is attached there (Dakota
//! input is largely order independent). Keywords are matched case
//! insensitively; abbreviations are not accepted (Dakota 6.24's default
//! parser), with the single exception that `analysis_driver` is accepted for
//! `analysis_drivers` because Dakota's own reference examples use it.

use super::error::{DeckError, DeckErrorKind, DeckWarning};
use super::token::{Token, TokenKind};

/// The argument a keyword takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Arg {
    Flag,
    Int,
    Real,
    Str,
    RealList,
    StrList,
}

/// One keyword of the grammar.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Kw {
    pub name: &'static str,
    pub aliases: &'static [&'static str],
    pub arg: Arg,
    pub children: &'static [Kw],
    /// `Some(reason)`: a real Dakota keyword the fallback rejects.
    pub reject: Option<&'static str>,
}

const fn kw(name: &'static str, arg: Arg) -> Kw {
    Kw {
        name,
        aliases: &[],
        arg,
        children: &[],
        reject: None,
    }
}
const fn flag(name: &'static str) -> Kw {
    kw(name, Arg::Flag)
}
const fn no(name: &'static str, why: &'static str) -> Kw {
    Kw {
        reject: Some(why),
        ..flag(name)
    }
}

impl Kw {
    const fn alias(self, aliases: &'static [&'static str]) -> Kw {
        Kw { aliases, ..self }
    }
    const fn kids(self, children: &'static [Kw]) -> Kw {
        Kw { children, ..self }
    }
    fn matches(&self, lower: &str) -> bool {
        self.name == lower || self.aliases.contains(&lower)
    }
}

/// A block (`method`, `variables`, ...) and its top-level keywords.
#[derive(Debug)]
pub(crate) struct BlockSpec {
    pub name: &'static str,
    pub children: &'static [Kw],
}

// ----------------------------------------------------------------------------
// environment
// ----------------------------------------------------------------------------
const TAB_CUSTOM: &[Kw] = &[flag("header"), flag("eval_id"), flag("interface_id")];
const TABULAR: &[Kw] = &[
    kw("tabular_data_file", Arg::Str).alias(&["tabular_graphics_file"]),
    flag("custom_annotated").kids(TAB_CUSTOM),
    flag("annotated"),
    flag("freeform"),
];
const NO_RUN_PHASES: &str =
    "pre_run/run/post_run phases are not supported by the built-in fallback; remove it";
const ENVIRONMENT: &[Kw] = &[
    flag("tabular_data")
        .alias(&["tabular_graphics_data"])
        .kids(TABULAR),
    kw("output_file", Arg::Str),
    kw("error_file", Arg::Str),
    kw("write_restart", Arg::Str),
    no(
        "read_restart",
        "restarting from a Dakota restart file is not supported by the built-in fallback",
    ),
    kw("output_precision", Arg::Int),
    kw("top_method_pointer", Arg::Str).alias(&["method_pointer"]),
    flag("check"),
    flag("graphics"),
    no(
        "results_output",
        "results_output (text/HDF5 results database) is not supported by the built-in fallback",
    ),
    no("pre_run", NO_RUN_PHASES),
    no("run", NO_RUN_PHASES),
    no("post_run", NO_RUN_PHASES),
];

// ----------------------------------------------------------------------------
// method
// ----------------------------------------------------------------------------
const OUTPUT_LEVELS: &[Kw] = &[
    flag("debug"),
    flag("verbose"),
    flag("normal"),
    flag("quiet"),
    flag("silent"),
];
const LIST: &[Kw] = &[
    kw("list_of_points", Arg::RealList),
    no(
        "import_points_file",
        "import_points_file is not read by the built-in fallback; give `list_of_points`",
    ),
];
const VECTOR: &[Kw] = &[
    kw("final_point", Arg::RealList),
    kw("step_vector", Arg::RealList),
    kw("num_steps", Arg::Int),
];
const CENTERED: &[Kw] = &[
    kw("step_vector", Arg::RealList),
    kw("steps_per_variable", Arg::RealList).alias(&["deltas_per_variable"]),
];
const MULTIDIM: &[Kw] = &[kw("partitions", Arg::RealList)];
const OTHER_METHOD: &str =
    "the built-in fallback runs `nl2sol` and the list, vector, centered and multidim parameter \
     studies; run Dakota itself for other methods";
const METHOD: &[Kw] = &[
    kw("id_method", Arg::Str),
    flag("output").kids(OUTPUT_LEVELS),
    kw("final_solutions", Arg::Int),
    flag("nl2sol"),
    kw("function_precision", Arg::Real),
    kw("absolute_conv_tol", Arg::Real),
    kw("x_conv_tol", Arg::Real),
    kw("singular_conv_tol", Arg::Real),
    kw("singular_radius", Arg::Real),
    kw("false_conv_tol", Arg::Real),
    kw("initial_trust_radius", Arg::Real),
    kw("covariance", Arg::Int),
    flag("regression_diagnostics"),
    kw("convergence_tolerance", Arg::Real),
    kw("max_iterations", Arg::Int),
    flag("speculative"),
    kw("max_function_evaluations", Arg::Int),
    flag("scaling"),
    kw("model_pointer", Arg::Str),
    no("optpp_g_newton", OTHER_METHOD),
    no("optpp_q_newton", OTHER_METHOD),
    no("optpp_fd_newton", OTHER_METHOD),
    no("optpp_newton", OTHER_METHOD),
    no("optpp_cg", OTHER_METHOD),
    no("optpp_pds", OTHER_METHOD),
    no("nlssol_sqp", OTHER_METHOD),
    no("npsol_sqp", OTHER_METHOD),
    no("nlpql_sqp", OTHER_METHOD),
    no("dot_frcg", OTHER_METHOD),
    no("dot_mmfd", OTHER_METHOD),
    no("dot_bfgs", OTHER_METHOD),
    no("dot_slp", OTHER_METHOD),
    no("dot_sqp", OTHER_METHOD),
    no("conmin_frcg", OTHER_METHOD),
    no("conmin_mfd", OTHER_METHOD),
    no("asynch_pattern_search", OTHER_METHOD),
    no("coliny_pattern_search", OTHER_METHOD),
    no("coliny_solis_wets", OTHER_METHOD),
    no("coliny_cobyla", OTHER_METHOD),
    no("coliny_direct", OTHER_METHOD),
    no("coliny_ea", OTHER_METHOD),
    no("coliny_beta", OTHER_METHOD),
    no("mesh_adaptive_search", OTHER_METHOD),
    no("soga", OTHER_METHOD),
    no("moga", OTHER_METHOD),
    no("efficient_global", OTHER_METHOD),
    no("ncsu_direct", OTHER_METHOD),
    no("nonlinear_cg", OTHER_METHOD),
    no("rol", OTHER_METHOD),
    no("demo_tpl", OTHER_METHOD),
    no("nowpac", OTHER_METHOD),
    no("snowpac", OTHER_METHOD),
    no("hybrid", OTHER_METHOD),
    no("multi_start", OTHER_METHOD),
    no("pareto_set", OTHER_METHOD),
    no("branch_and_bound", OTHER_METHOD),
    no("surrogate_based_local", OTHER_METHOD),
    no("surrogate_based_global", OTHER_METHOD),
    no("sampling", OTHER_METHOD),
    flag("multidim_parameter_study").kids(MULTIDIM),
    flag("vector_parameter_study").kids(VECTOR),
    flag("list_parameter_study").kids(LIST),
    flag("centered_parameter_study").kids(CENTERED),
    no("bayes_calibration", OTHER_METHOD),
    no("local_reliability", OTHER_METHOD),
    no("global_reliability", OTHER_METHOD),
    no("polynomial_chaos", OTHER_METHOD),
    no("stoch_collocation", OTHER_METHOD),
    no("dace", OTHER_METHOD),
    no("fsu_quasi_mc", OTHER_METHOD),
    no("fsu_cvt", OTHER_METHOD),
    no("psuade_moat", OTHER_METHOD),
    no("genie_opt_darts", OTHER_METHOD),
    no("genie_direct", OTHER_METHOD),
    no("richardson_extrap", OTHER_METHOD),
];

// ----------------------------------------------------------------------------
// model
// ----------------------------------------------------------------------------
const SINGLE: &[Kw] = &[kw("interface_pointer", Arg::Str)];
const OTHER_MODEL: &str = "the built-in fallback supports only `single` models";
const MODEL: &[Kw] = &[
    kw("id_model", Arg::Str),
    flag("single").kids(SINGLE),
    kw("variables_pointer", Arg::Str),
    kw("responses_pointer", Arg::Str),
    flag("hierarchical_tagging"),
    no("surrogate", OTHER_MODEL),
    no("nested", OTHER_MODEL),
    no("active_subspace", OTHER_MODEL),
    no("subspace", OTHER_MODEL),
    no("adapted_basis", OTHER_MODEL),
    no("random_field", OTHER_MODEL),
];

// ----------------------------------------------------------------------------
// variables
// ----------------------------------------------------------------------------
const CDV: &[Kw] = &[
    kw("initial_point", Arg::RealList).alias(&["cdv_initial_point"]),
    kw("lower_bounds", Arg::RealList).alias(&["cdv_lower_bounds"]),
    kw("upper_bounds", Arg::RealList).alias(&["cdv_upper_bounds"]),
    kw("scale_types", Arg::StrList).alias(&["cdv_scale_types"]),
    kw("scales", Arg::RealList).alias(&["cdv_scales"]),
    kw("descriptors", Arg::StrList).alias(&["cdv_descriptors"]),
];
const ONLY_CDV: &str = "the built-in NL2SOL fallback calibrates `continuous_design` variables only";
const NO_LINEAR: &str = "NL2SOL handles bound constraints only (no linear constraints)";
const VARIABLES: &[Kw] = &[
    kw("id_variables", Arg::Str),
    kw("continuous_design", Arg::Int).kids(CDV),
    no("active", ONLY_CDV),
    no("mixed", ONLY_CDV),
    no("relaxed", ONLY_CDV),
    no("discrete_design_range", ONLY_CDV),
    no("discrete_design_set", ONLY_CDV),
    no("normal_uncertain", ONLY_CDV),
    no("lognormal_uncertain", ONLY_CDV),
    no("uniform_uncertain", ONLY_CDV),
    no("loguniform_uncertain", ONLY_CDV),
    no("triangular_uncertain", ONLY_CDV),
    no("exponential_uncertain", ONLY_CDV),
    no("beta_uncertain", ONLY_CDV),
    no("gamma_uncertain", ONLY_CDV),
    no("gumbel_uncertain", ONLY_CDV),
    no("frechet_uncertain", ONLY_CDV),
    no("weibull_uncertain", ONLY_CDV),
    no("histogram_bin_uncertain", ONLY_CDV),
    no("poisson_uncertain", ONLY_CDV),
    no("binomial_uncertain", ONLY_CDV),
    no("negative_binomial_uncertain", ONLY_CDV),
    no("geometric_uncertain", ONLY_CDV),
    no("hypergeometric_uncertain", ONLY_CDV),
    no("histogram_point_uncertain", ONLY_CDV),
    no("uncertain_correlation_matrix", ONLY_CDV),
    no("continuous_interval_uncertain", ONLY_CDV),
    no("interval_uncertain", ONLY_CDV),
    no("discrete_interval_uncertain", ONLY_CDV),
    no("discrete_uncertain_set", ONLY_CDV),
    no("continuous_state", ONLY_CDV),
    no("discrete_state_range", ONLY_CDV),
    no("discrete_state_set", ONLY_CDV),
    no("linear_inequality_constraint_matrix", NO_LINEAR),
    no("linear_inequality_lower_bounds", NO_LINEAR),
    no("linear_inequality_upper_bounds", NO_LINEAR),
    no("linear_inequality_scale_types", NO_LINEAR),
    no("linear_inequality_scales", NO_LINEAR),
    no("linear_equality_constraint_matrix", NO_LINEAR),
    no("linear_equality_targets", NO_LINEAR),
    no("linear_equality_scale_types", NO_LINEAR),
    no("linear_equality_scales", NO_LINEAR),
];

// ----------------------------------------------------------------------------
// interface (flattened: Dakota decks write `fork` before or after
// `analysis_drivers`, and the file options in any order)
// ----------------------------------------------------------------------------
const PARAM_FORMATS: &[Kw] = &[flag("standard"), flag("aprepro"), flag("json")];
const STANDARD_RESULTS: &[Kw] = &[flag("labeled")];
const RESULT_FORMATS: &[Kw] = &[flag("standard").kids(STANDARD_RESULTS), flag("json")];
const WORKDIR: &[Kw] = &[
    kw("named", Arg::Str),
    flag("directory_tag").alias(&["dir_tag"]),
    flag("directory_save").alias(&["dir_save"]),
    kw("link_files", Arg::StrList),
    kw("copy_files", Arg::StrList),
    flag("replace"),
];
const FAILURE: &[Kw] = &[
    flag("abort"),
    kw("retry", Arg::Int),
    kw("recover", Arg::RealList),
    flag("continuation"),
];
const STRICT_CACHE: &[Kw] = &[kw("cache_tolerance", Arg::Real)];
const DEACTIVATE: &[Kw] = &[
    flag("active_set_vector"),
    flag("evaluation_cache"),
    flag("strict_cache_equality").kids(STRICT_CACHE),
    flag("restart_file"),
];
const BATCH: &[Kw] = &[kw("size", Arg::Int)];
const NO_PARALLEL: &str =
    "MPI-parallel scheduling is not supported by the built-in fallback (only local fork)";
const ASYNC: &[Kw] = &[
    kw("evaluation_concurrency", Arg::Int),
    no("local_evaluation_scheduling", NO_PARALLEL),
    no("analysis_concurrency", NO_PARALLEL),
];
const ONLY_FORK: &str = "the built-in fallback launches drivers with `fork` only";
const INTERFACE: &[Kw] = &[
    kw("id_interface", Arg::Str),
    kw("analysis_drivers", Arg::StrList).alias(&["analysis_driver"]),
    flag("fork"),
    no(
        "system",
        "the `system` interface runs drivers through a shell; the built-in fallback supports `fork` only",
    ),
    no(
        "direct",
        "`direct` calls drivers linked into the Dakota executable; the built-in fallback can only `fork` external drivers",
    ),
    no("matlab", ONLY_FORK),
    no("python", ONLY_FORK),
    no("scilab", ONLY_FORK),
    no("grid", ONLY_FORK),
    no("input_filter", "input/output filters are not supported by the built-in fallback"),
    no("output_filter", "input/output filters are not supported by the built-in fallback"),
    kw("analysis_components", Arg::StrList),
    no("algebraic_mappings", "algebraic mappings are not supported"),
    no("verbatim", "`verbatim` driver commands are not supported by the built-in fallback"),
    kw("parameters_file", Arg::Str),
    kw("results_file", Arg::Str),
    flag("file_tag"),
    flag("file_save"),
    flag("labeled"),
    flag("aprepro").alias(&["dprepro"]),
    flag("parameters_format").kids(PARAM_FORMATS),
    flag("results_format").kids(RESULT_FORMATS),
    flag("work_directory").kids(WORKDIR),
    flag("allow_existing_results"),
    flag("failure_capture").kids(FAILURE),
    flag("deactivate").kids(DEACTIVATE),
    flag("batch").kids(BATCH),
    flag("asynchronous").kids(ASYNC),
    no("evaluation_servers", NO_PARALLEL),
    no("evaluation_scheduling", NO_PARALLEL),
    no("processors_per_evaluation", NO_PARALLEL),
    no("analysis_servers", NO_PARALLEL),
    no("analysis_scheduling", NO_PARALLEL),
];

// ----------------------------------------------------------------------------
// responses (flattened like the interface)
// ----------------------------------------------------------------------------
const DATA_CUSTOM: &[Kw] = &[flag("header"), flag("exp_id")];
const DATA_FORMATS: &[Kw] = &[
    flag("custom_annotated").kids(DATA_CUSTOM),
    flag("annotated"),
    flag("freeform"),
];
const NO_FIELD: &str =
    "field data is not supported by the built-in fallback (scalar calibration terms only)";
const CALIBRATION_DATA: &[Kw] = &[
    kw("num_experiments", Arg::Int),
    kw("num_config_variables", Arg::Int),
    kw("experiment_variance_type", Arg::StrList).alias(&["variance_type"]),
    kw("scalar_data_file", Arg::Str).kids(DATA_FORMATS),
    no("interpolate", NO_FIELD),
    no("data_directory", NO_FIELD),
];
const DAKOTA_FD: &[Kw] = &[
    flag("ignore_bounds"),
    flag("relative"),
    flag("absolute"),
    flag("bounds"),
];
const NUMERICAL_GRADIENTS: &[Kw] = &[
    flag("method_source"),
    flag("dakota").kids(DAKOTA_FD),
    flag("vendor"),
    flag("interval_type"),
    flag("forward"),
    flag("central"),
    kw("fd_step_size", Arg::RealList).alias(&["fd_gradient_step_size"]),
];
const NO_HESSIANS: &str =
    "NL2SOL builds its own Hessian approximation: the responses block must say `no_hessians`";
const NO_CONSTRAINTS: &str = "NL2SOL handles bound constraints only (no nonlinear constraints)";
const RESPONSES: &[Kw] = &[
    kw("id_responses", Arg::Str),
    kw("descriptors", Arg::StrList).alias(&["response_descriptors"]),
    kw("calibration_terms", Arg::Int).alias(&["least_squares_terms", "num_least_squares_terms"]),
    kw("scalar_calibration_terms", Arg::Int),
    no("field_calibration_terms", NO_FIELD),
    kw("objective_functions", Arg::Int).alias(&["num_objective_functions"]),
    kw("response_functions", Arg::Int).alias(&["num_response_functions"]),
    no(
        "primary_scale_types",
        "Dakota 6.24 rejects primary_scale_types for calibration_terms \
         (\"target field 'count' not found\"); use `primary_scales` with method `scaling`",
    )
    .alias(&[
        "calibration_term_scale_types",
        "least_squares_term_scale_types",
    ]),
    kw("primary_scales", Arg::RealList)
        .alias(&["calibration_term_scales", "least_squares_term_scales"]),
    kw("weights", Arg::RealList).alias(&["calibration_weights", "least_squares_weights"]),
    flag("calibration_data").kids(CALIBRATION_DATA),
    kw("calibration_data_file", Arg::Str)
        .alias(&["least_squares_data_file"])
        .kids(DATA_FORMATS),
    kw("num_experiments", Arg::Int),
    kw("num_config_variables", Arg::Int),
    kw("experiment_variance_type", Arg::StrList).alias(&["variance_type"]),
    no(
        "simulation_variance",
        "simulation_variance is not supported by the built-in fallback",
    ),
    no("nonlinear_inequality_constraints", NO_CONSTRAINTS)
        .alias(&["num_nonlinear_inequality_constraints"]),
    no("nonlinear_equality_constraints", NO_CONSTRAINTS)
        .alias(&["num_nonlinear_equality_constraints"]),
    no(
        "metadata",
        "response metadata is not supported by the built-in fallback",
    ),
    flag("no_gradients"),
    flag("analytic_gradients"),
    no(
        "mixed_gradients",
        "mixed gradients are not supported: use `numerical_gradients` or `analytic_gradients`",
    ),
    flag("numerical_gradients").kids(NUMERICAL_GRADIENTS),
    flag("no_hessians"),
    no("numerical_hessians", NO_HESSIANS),
    no("quasi_hessians", NO_HESSIANS),
    no("analytic_hessians", NO_HESSIANS),
    no("mixed_hessians", NO_HESSIANS),
];

pub(crate) static BLOCKS: &[BlockSpec] = &[
    BlockSpec {
        name: "environment",
        children: ENVIRONMENT,
    },
    BlockSpec {
        name: "method",
        children: METHOD,
    },
    BlockSpec {
        name: "model",
        children: MODEL,
    },
    BlockSpec {
        name: "variables",
        children: VARIABLES,
    },
    BlockSpec {
        name: "interface",
        children: INTERFACE,
    },
    BlockSpec {
        name: "responses",
        children: RESPONSES,
    },
];

/// Upper limit on the number of values one list may expand to; protects
/// against `1000000000*0.5` exhausting memory.
pub(crate) const MAX_LIST_LEN: usize = 10_000_000;

// ----------------------------------------------------------------------------
// parsed tree
// ----------------------------------------------------------------------------

/// A keyword's value.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Value {
    None,
    Int(i64),
    Real(f64),
    Str(String),
    Reals(Vec<f64>),
    Strs(Vec<String>),
}

/// A parsed keyword with its sub-keywords.
#[derive(Debug, Clone)]
pub(crate) struct Node {
    pub spec: &'static Kw,
    pub line: usize,
    /// The keyword as spelled in the deck (may be an alias).
    pub spelled: String,
    pub value: Value,
    pub children: Vec<Node>,
}

/// A parsed block.
#[derive(Debug, Clone)]
pub(crate) struct Block {
    pub spec: &'static BlockSpec,
    pub line: usize,
    pub nodes: Vec<Node>,
}

struct Slot {
    spec: Option<&'static Kw>,
    line: usize,
    spelled: String,
    value: Value,
    children: Vec<usize>,
}

fn block_named(lower: &str) -> Option<&'static BlockSpec> {
    BLOCKS.iter().find(|b| b.name == lower)
}

/// Parse a number as Dakota's `strtod` would accept it; `None` if the word
/// is not a number.
pub(crate) fn number(word: &str) -> Option<f64> {
    let first = word.chars().next()?;
    if !(first.is_ascii_digit()
        || first == '.'
        || first == '+'
        || first == '-'
        || first == 'i'
        || first == 'I'
        || first == 'n'
        || first == 'N')
    {
        return None;
    }
    word.parse::<f64>().ok()
}

fn is_number_token(t: &Token) -> bool {
    t.kind == TokenKind::Word && number(&t.text).is_some()
}

/// Check a parsed number: NaN is never a value; an infinite result must be
/// spelled `inf`/`infinity` (overflow such as `1e999` is an error).
fn checked_number(t: &Token, keyword: &str) -> Result<f64, DeckError> {
    let v = number(&t.text).ok_or_else(|| {
        DeckError::new(
            DeckErrorKind::BadValue,
            t.line,
            keyword,
            format!("expected a number, found `{}`", t.text),
        )
    })?;
    if v.is_nan() {
        return Err(DeckError::new(
            DeckErrorKind::BadValue,
            t.line,
            keyword,
            format!("`{}` is not an allowed value", t.text),
        ));
    }
    if v.is_infinite() && !t.text.to_ascii_lowercase().contains("inf") {
        return Err(DeckError::new(
            DeckErrorKind::BadValue,
            t.line,
            keyword,
            format!("`{}` overflows a double", t.text),
        ));
    }
    Ok(v)
}

fn describe(t: Option<&Token>) -> String {
    match t {
        None => "the end of the deck".to_string(),
        Some(t) => match t.kind {
            TokenKind::Quoted => format!("the string '{}'", t.text),
            _ => format!("`{}`", t.text),
        },
    }
}

/// Parse one list item group: `[N*] a [: b [: c]]`, appending to `out`.
fn list_item(
    tokens: &[Token],
    i: &mut usize,
    keyword: &str,
    out: &mut Vec<f64>,
) -> Result<(), DeckError> {
    let Some(t0) = tokens.get(*i) else {
        return Ok(());
    };
    let mut first = checked_number(t0, keyword)?;
    *i += 1;
    let mut repeat = 1usize;
    if let Some(t) = tokens.get(*i) {
        if t.kind == TokenKind::Star {
            if first < 1.0 || first.fract() != 0.0 || first > MAX_LIST_LEN as f64 {
                return Err(DeckError::new(
                    DeckErrorKind::BadValue,
                    t.line,
                    keyword,
                    format!(
                        "the repeat count in `N*value` must be a positive integer (at most {MAX_LIST_LEN}), found {}",
                        t0.text
                    ),
                ));
            }
            repeat = first as usize;
            *i += 1;
            let tv = tokens
                .get(*i)
                .filter(|tv| is_number_token(tv))
                .ok_or_else(|| {
                    DeckError::new(
                        DeckErrorKind::BadValue,
                        t.line,
                        keyword,
                        "`*` must be followed by the value to repeat",
                    )
                })?;
            first = checked_number(tv, keyword)?;
            *i += 1;
        }
    }
    let mut seq = vec![first];
    if let Some(t) = tokens.get(*i) {
        if t.kind == TokenKind::Colon {
            *i += 1;
            let t1 = tokens
                .get(*i)
                .filter(|t1| is_number_token(t1))
                .ok_or_else(|| {
                    DeckError::new(
                        DeckErrorKind::BadValue,
                        t.line,
                        keyword,
                        "`:` must be followed by a number (L:U or L:S:U)",
                    )
                })?;
            let second = checked_number(t1, keyword)?;
            *i += 1;
            let (step, upper) = match tokens.get(*i) {
                Some(t2) if t2.kind == TokenKind::Colon => {
                    *i += 1;
                    let t3 = tokens
                        .get(*i)
                        .filter(|t3| is_number_token(t3))
                        .ok_or_else(|| {
                            DeckError::new(
                                DeckErrorKind::BadValue,
                                t2.line,
                                keyword,
                                "`L:S:` must be followed by the upper end U",
                            )
                        })?;
                    let u = checked_number(t3, keyword)?;
                    *i += 1;
                    (second, u)
                }
                _ => (1.0, second),
            };
            let span = (upper - first) / step;
            if !span.is_finite() || step == 0.0 || span < -1e-9 {
                return Err(DeckError::new(
                    DeckErrorKind::BadValue,
                    t.line,
                    keyword,
                    format!(
                        "sequence {first}:{step}:{upper} is empty or unbounded (the step must be nonzero and point from L to U)"
                    ),
                ));
            }
            // Relative slack so that 0:0.1:1 includes 1 despite rounding.
            let n = (span * (1.0 + 1e-12) + 1e-9).floor() + 1.0;
            if n > MAX_LIST_LEN as f64 {
                return Err(DeckError::new(
                    DeckErrorKind::BadValue,
                    t.line,
                    keyword,
                    format!("sequence expands to more than {MAX_LIST_LEN} values"),
                ));
            }
            seq = (0..n as usize).map(|k| first + k as f64 * step).collect();
        }
    }
    if out.len().saturating_add(seq.len().saturating_mul(repeat)) > MAX_LIST_LEN {
        return Err(DeckError::new(
            DeckErrorKind::BadValue,
            t0.line,
            keyword,
            format!("list expands to more than {MAX_LIST_LEN} values"),
        ));
    }
    for _ in 0..repeat {
        out.extend_from_slice(&seq);
    }
    Ok(())
}

fn parse_value(
    arg: Arg,
    tokens: &[Token],
    i: &mut usize,
    line: usize,
    keyword: &str,
) -> Result<Value, DeckError> {
    match arg {
        Arg::Flag => Ok(Value::None),
        Arg::Int | Arg::Real => {
            let t = tokens
                .get(*i)
                .filter(|t| is_number_token(t))
                .ok_or_else(|| {
                    DeckError::new(
                        DeckErrorKind::BadValue,
                        line,
                        keyword,
                        format!(
                            "expected {} after `{keyword}`, found {}",
                            if arg == Arg::Int {
                                "an integer"
                            } else {
                                "a number"
                            },
                            describe(tokens.get(*i))
                        ),
                    )
                })?;
            let v = checked_number(t, keyword)?;
            *i += 1;
            if arg == Arg::Int {
                if v.fract() != 0.0 || v.abs() > 9.007_199_254_740_992e15 {
                    return Err(DeckError::new(
                        DeckErrorKind::BadValue,
                        t.line,
                        keyword,
                        format!("expected an integer, found `{}`", t.text),
                    ));
                }
                Ok(Value::Int(v as i64))
            } else {
                Ok(Value::Real(v))
            }
        }
        Arg::Str => {
            let t = tokens
                .get(*i)
                .filter(|t| t.kind == TokenKind::Quoted)
                .ok_or_else(|| {
                    DeckError::new(
                        DeckErrorKind::BadValue,
                        line,
                        keyword,
                        format!(
                            "expected a quoted string after `{keyword}`, found {}",
                            describe(tokens.get(*i))
                        ),
                    )
                })?;
            *i += 1;
            Ok(Value::Str(t.text.clone()))
        }
        Arg::StrList => {
            let mut v = Vec::new();
            while let Some(t) = tokens.get(*i) {
                if t.kind != TokenKind::Quoted {
                    break;
                }
                v.push(t.text.clone());
                *i += 1;
            }
            if v.is_empty() {
                return Err(DeckError::new(
                    DeckErrorKind::BadValue,
                    line,
                    keyword,
                    format!(
                        "expected one or more quoted strings after `{keyword}`, found {}",
                        describe(tokens.get(*i))
                    ),
                ));
            }
            Ok(Value::Strs(v))
        }
        Arg::RealList => {
            let mut v = Vec::new();
            loop {
                match tokens.get(*i) {
                    Some(t) if is_number_token(t) => list_item(tokens, i, keyword, &mut v)?,
                    Some(t) if t.kind == TokenKind::Star || t.kind == TokenKind::Colon => {
                        return Err(DeckError::new(
                            DeckErrorKind::Syntax,
                            t.line,
                            keyword,
                            format!("`{}` must follow a number (N*value or L:S:U)", t.text),
                        ));
                    }
                    _ => break,
                }
            }
            if v.is_empty() {
                return Err(DeckError::new(
                    DeckErrorKind::BadValue,
                    line,
                    keyword,
                    format!(
                        "expected one or more numbers after `{keyword}`, found {}",
                        describe(tokens.get(*i))
                    ),
                ));
            }
            Ok(Value::Reals(v))
        }
    }
}

/// All chains of keywords (outermost first) in `tree` that end at a keyword
/// matching `lower`.
fn find_paths(
    tree: &'static [Kw],
    lower: &str,
    prefix: &mut Vec<&'static Kw>,
    out: &mut Vec<Vec<&'static Kw>>,
) {
    for k in tree {
        prefix.push(k);
        if k.matches(lower) {
            out.push(prefix.clone());
        }
        if prefix.len() < 8 {
            find_paths(k.children, lower, prefix, out);
        }
        prefix.pop();
    }
}

fn children_of(arena: &[Slot], idx: usize, block: &'static BlockSpec) -> &'static [Kw] {
    match arena.get(idx).and_then(|s| s.spec) {
        Some(k) => k.children,
        None => block.children,
    }
}

/// Keywords that make Dakota 6.24 silently switch away from NL2SOL
/// (docs/dakota-protocol.md §4) get a stronger warning.
fn method_switch_note(lower: &str) -> &'static str {
    match lower {
        "gradient_tolerance" | "max_step" => {
            " (Dakota 6.24 silently switches to optpp_cg when it sees this keyword)"
        }
        "search_method" | "merit_function" => {
            " (Dakota 6.24 silently switches to optpp_fd_newton when it sees this keyword)"
        }
        "variable_tolerance" | "constraint_tolerance" | "solution_target" => {
            " (Dakota 6.24 accepts and ignores it as well)"
        }
        _ => "",
    }
}

fn unknown_keyword_error(
    tok: &Token,
    lower: &str,
    block: &'static BlockSpec,
    arena: &[Slot],
    stack: &[usize],
) -> DeckError {
    // A keyword of another block?
    for other in BLOCKS {
        if other.name == block.name {
            continue;
        }
        let mut paths = Vec::new();
        find_paths(other.children, lower, &mut Vec::new(), &mut paths);
        if !paths.is_empty() {
            return DeckError::new(
                DeckErrorKind::Misplaced,
                tok.line,
                &tok.text,
                format!(
                    "`{}` belongs to the `{}` block, not to `{}` (is a block keyword missing above it?)",
                    tok.text, other.name, block.name
                ),
            );
        }
    }
    // An abbreviation of a keyword in scope?
    let mut candidates: Vec<&'static str> = Vec::new();
    for &s in stack.iter().rev() {
        for k in children_of(arena, s, block) {
            for name in std::iter::once(&k.name).chain(k.aliases.iter()) {
                if name.starts_with(lower) && !candidates.contains(name) {
                    candidates.push(name);
                }
            }
        }
    }
    if candidates.len() == 1 {
        if let Some(c) = candidates.first() {
            return DeckError::new(
                DeckErrorKind::UnknownKeyword,
                tok.line,
                &tok.text,
                format!(
                    "unknown keyword; abbreviations are not accepted (Dakota 6.24) — did you mean `{c}`?"
                ),
            );
        }
    }
    let mut allowed: Vec<&'static str> = Vec::new();
    for &s in stack.iter().rev() {
        for k in children_of(arena, s, block) {
            if k.reject.is_none() && !allowed.contains(&k.name) {
                allowed.push(k.name);
            }
        }
    }
    DeckError::new(
        DeckErrorKind::UnknownKeyword,
        tok.line,
        &tok.text,
        format!(
            "unknown or unsupported keyword in the `{}` block; allowed here: {}",
            block.name,
            allowed.join(", ")
        ),
    )
}

fn to_node(arena: &[Slot], idx: usize, depth: usize) -> Option<Node> {
    let s = arena.get(idx)?;
    let spec = s.spec?;
    let children = if depth > 16 {
        Vec::new()
    } else {
        s.children
            .iter()
            .filter_map(|&c| to_node(arena, c, depth + 1))
            .collect()
    };
    Some(Node {
        spec,
        line: s.line,
        spelled: s.spelled.clone(),
        value: s.value.clone(),
        children,
    })
}

fn parse_block(
    tokens: &[Token],
    i: &mut usize,
    block: &'static BlockSpec,
    block_line: usize,
    warnings: &mut Vec<DeckWarning>,
) -> Result<Block, DeckError> {
    let mut arena = vec![Slot {
        spec: None,
        line: block_line,
        spelled: block.name.to_string(),
        value: Value::None,
        children: Vec::new(),
    }];
    let mut stack: Vec<usize> = vec![0];
    let mut last: Option<(String, usize)> = None;

    while let Some(tok) = tokens.get(*i) {
        let lower = tok.text.to_ascii_lowercase();
        if tok.kind == TokenKind::Word && block_named(&lower).is_some() {
            break;
        }
        if tok.kind != TokenKind::Word || number(&tok.text).is_some() {
            let after = match &last {
                Some((k, l)) => format!(" after `{k}` (line {l}), which takes no further values"),
                None => format!(" directly after `{}`", block.name),
            };
            return Err(DeckError::new(
                DeckErrorKind::BadValue,
                tok.line,
                &tok.text,
                format!("unexpected value {}{after}", describe(Some(tok))),
            ));
        }

        if tok
            .text
            .starts_with(|c: char| c.is_ascii_digit() || matches!(c, '.' | '+' | '-'))
        {
            return Err(DeckError::new(
                DeckErrorKind::BadValue,
                tok.line,
                &tok.text,
                "not a valid number (expected e.g. 12, -0.5, 1.5e-3, inf)",
            ));
        }

        // Scoped lookup, innermost scope first.
        let mut found: Option<(usize, &'static Kw)> = None;
        for d in (0..stack.len()).rev() {
            let Some(&slot) = stack.get(d) else { continue };
            if let Some(k) = children_of(&arena, slot, block)
                .iter()
                .find(|k| k.matches(&lower))
            {
                found = Some((d, k));
                break;
            }
        }
        if found.is_none() {
            // Re-open a deeper scope whose parents were already given.
            let mut paths = Vec::new();
            find_paths(block.children, &lower, &mut Vec::new(), &mut paths);
            let mut reopen: Vec<(Vec<usize>, &'static Kw)> = Vec::new();
            let mut missing_parent: Option<&'static Kw> = None;
            for path in &paths {
                let Some((&target, ancestors)) = path.split_last() else {
                    continue;
                };
                let mut chain = vec![0usize];
                let mut ok = true;
                for anc in ancestors {
                    let cur = chain.last().copied().unwrap_or(0);
                    let next = arena.get(cur).and_then(|s| {
                        s.children.iter().copied().find(|&c| {
                            arena.get(c).and_then(|cs| cs.spec).map(|k| k.name) == Some(anc.name)
                        })
                    });
                    match next {
                        Some(n) => chain.push(n),
                        None => {
                            ok = false;
                            missing_parent.get_or_insert(anc);
                            break;
                        }
                    }
                }
                if ok {
                    reopen.push((chain, target));
                }
            }
            if reopen.len() == 1 {
                if let Some((chain, target)) = reopen.pop() {
                    let d = chain.len() - 1;
                    stack = chain;
                    found = Some((d, target));
                }
            } else if reopen.len() > 1 {
                return Err(DeckError::new(
                    DeckErrorKind::Misplaced,
                    tok.line,
                    &tok.text,
                    "ambiguous here: it belongs to more than one keyword given earlier; move it directly after the keyword it belongs to",
                ));
            } else if let Some(parent) = missing_parent {
                return Err(DeckError::new(
                    DeckErrorKind::Misplaced,
                    tok.line,
                    &tok.text,
                    format!(
                        "`{}` belongs under `{}`, which must be given before it",
                        tok.text, parent.name
                    ),
                ));
            }
        }

        let Some((depth, spec)) = found else {
            if block.name == "method" {
                warnings.push(DeckWarning {
                    line: tok.line,
                    keyword: tok.text.clone(),
                    message: format!(
                        "not an nl2sol keyword; ignored by the built-in fallback{}",
                        method_switch_note(&lower)
                    ),
                });
                *i += 1;
                while let Some(t) = tokens.get(*i) {
                    if t.kind == TokenKind::Word && number(&t.text).is_none() {
                        break;
                    }
                    *i += 1;
                }
                continue;
            }
            return Err(unknown_keyword_error(tok, &lower, block, &arena, &stack));
        };

        if let Some(why) = spec.reject {
            return Err(DeckError::new(
                DeckErrorKind::Unsupported,
                tok.line,
                &tok.text,
                why,
            ));
        }
        stack.truncate(depth + 1);
        let parent = stack.last().copied().unwrap_or(0);
        if let Some(prev) = arena.get(parent).and_then(|p| {
            p.children
                .iter()
                .filter_map(|&c| arena.get(c))
                .find(|c| c.spec.map(|k| k.name) == Some(spec.name))
        }) {
            return Err(DeckError::new(
                DeckErrorKind::Duplicate,
                tok.line,
                &tok.text,
                format!(
                    "given twice (first as `{}` on line {})",
                    prev.spelled, prev.line
                ),
            ));
        }
        *i += 1;
        let value = parse_value(spec.arg, tokens, i, tok.line, &tok.text)?;
        let idx = arena.len();
        arena.push(Slot {
            spec: Some(spec),
            line: tok.line,
            spelled: tok.text.clone(),
            value,
            children: Vec::new(),
        });
        if let Some(p) = arena.get_mut(parent) {
            p.children.push(idx);
        }
        if !spec.children.is_empty() {
            stack.push(idx);
        }
        last = Some((tok.text.clone(), tok.line));
    }

    let nodes = arena
        .first()
        .map(|root| {
            root.children
                .iter()
                .filter_map(|&c| to_node(&arena, c, 0))
                .collect()
        })
        .unwrap_or_default();
    Ok(Block {
        spec: block,
        line: block_line,
        nodes,
    })
}

/// Parse the token stream into blocks. Unknown keywords inside `method`
/// become warnings; everywhere else they are errors.
pub(crate) fn parse_blocks(
    tokens: &[Token],
    warnings: &mut Vec<DeckWarning>,
) -> Result<Vec<Block>, DeckError> {
    let mut blocks = Vec::new();
    let mut i = 0usize;
    while let Some(tok) = tokens.get(i) {
        let lower = tok.text.to_ascii_lowercase();
        match block_named(&lower) {
            Some(spec) if tok.kind == TokenKind::Word => {
                i += 1;
                blocks.push(parse_block(tokens, &mut i, spec, tok.line, warnings)?);
            }
            _ => {
                if tok.kind == TokenKind::Word && lower == "strategy" {
                    return Err(DeckError::new(
                        DeckErrorKind::Unsupported,
                        tok.line,
                        &tok.text,
                        "the `strategy` block was removed in Dakota 6; use `environment` (top_method_pointer) instead",
                    ));
                }
                return Err(DeckError::new(
                    DeckErrorKind::Syntax,
                    tok.line,
                    &tok.text,
                    format!(
                        "expected a block keyword (environment, method, model, variables, interface, responses), found {}",
                        describe(Some(tok))
                    ),
                ));
            }
        }
    }
    Ok(blocks)
}
