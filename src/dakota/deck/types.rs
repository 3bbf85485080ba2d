//! The validated, typed result of parsing a deck. Values are in the units of
//! the user's model (the deck carries no units); tolerances are
//! dimensionless unless stated otherwise.

use super::error::DeckWarning;
use crate::dakota::format::{ParamsFormat, ResultsFormat};

/// A validated Dakota deck for NL2SOL calibration.
#[derive(Debug, Clone, PartialEq)]
pub struct CalibrationDeck {
    /// `environment` block (defaults when absent).
    pub environment: Environment,
    /// `method` block: NL2SOL settings (Dakota's defaults when the method is a parameter
    /// study).
    pub method: Nl2solSettings,
    /// The parameter study, when the method is one (`None`: `nl2sol`).
    pub study: Option<ParameterStudy>,
    /// Optional `model single` block.
    pub model: Option<SingleModel>,
    /// `variables` block: continuous design variables.
    pub variables: ContinuousDesign,
    /// `interface` block: fork driver settings.
    pub interface: Interface,
    /// `responses` block: calibration terms and gradients.
    pub responses: CalibrationResponses,
    /// Ignored keywords and behaviour differences, in deck order.
    pub warnings: Vec<DeckWarning>,
}

/// Columns written to / expected in a tabular file
/// (Dakota: `annotated` = header + eval/exp id + interface id).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TabularFormat {
    /// First line is a header.
    pub header: bool,
    /// First column is the evaluation id.
    pub eval_id: bool,
    /// Column with the interface id.
    pub interface_id: bool,
}

impl TabularFormat {
    /// `annotated` (Dakota's default, DataEnvironment.cpp `TABULAR_ANNOTATED`).
    pub const ANNOTATED: TabularFormat = TabularFormat {
        header: true,
        eval_id: true,
        interface_id: true,
    };
    /// `freeform`: numbers only.
    pub const FREEFORM: TabularFormat = TabularFormat {
        header: false,
        eval_id: false,
        interface_id: false,
    };
}

/// `tabular_data` settings.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TabularData {
    /// File name; Dakota's default is `dakota_tabular.dat`.
    pub file: String,
    /// Format; default annotated.
    pub format: TabularFormat,
}

/// `environment` block.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Environment {
    /// `tabular_data` (alias `tabular_graphics_data`), if requested.
    pub tabular_data: Option<TabularData>,
    /// `output_precision` (significant digits); `None` = Dakota default.
    pub output_precision: Option<u32>,
    /// `top_method_pointer` (alias `method_pointer`).
    pub top_method_pointer: Option<String>,
    /// `output_file`.
    pub output_file: Option<String>,
    /// `error_file`.
    pub error_file: Option<String>,
    /// `write_restart`.
    pub write_restart: Option<String>,
    /// `check`: validate the deck only, do not run.
    pub check: bool,
}

/// Method output verbosity (`output` keyword).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum OutputLevel {
    /// `silent`.
    Silent,
    /// `quiet`.
    Quiet,
    /// `normal` (default).
    #[default]
    Normal,
    /// `verbose`.
    Verbose,
    /// `debug`.
    Debug,
}

/// Dakota's method-independent default for `max_iterations`
/// (reference manual, "max_iterations: Default value is 100").
pub const DEFAULT_MAX_ITERATIONS: usize = 100;
/// Dakota's method-independent default for `max_function_evaluations`
/// (reference manual, "max_function_evaluations: Default value is 1000").
pub const DEFAULT_MAX_FUNCTION_EVALUATIONS: usize = 1000;
/// NL2SOL's `rfctol` when `convergence_tolerance` is not given
/// (NL2SOLLeastSq.cpp: `convergenceTol < -1 ? 1.0e-4 : convergenceTol`).
pub const DEFAULT_CONVERGENCE_TOLERANCE: f64 = 1.0e-4;
/// Dakota's default `function_precision` (DataMethod.cpp `functionPrecision(1.e-10)`).
pub const DEFAULT_FUNCTION_PRECISION: f64 = 1.0e-10;

/// NL2SOL settings from the `method` block. The NL2SOL tolerances are stored
/// as written; Dakota passes a value to NL2SOL only when it is `> 0`
/// (NL2SOLLeastSq.cpp), so a value `<= 0` (customarily `-1`) or `None`
/// means "NL2SOL's internal default"; see the `effective_*` methods.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Nl2solSettings {
    /// `id_method`.
    pub id: Option<String>,
    /// `output` level.
    pub output: OutputLevel,
    /// `final_solutions`.
    pub final_solutions: Option<usize>,
    /// `function_precision` (relative precision of the responses).
    pub function_precision: Option<f64>,
    /// `absolute_conv_tol` (NL2SOL AFCTOL).
    pub absolute_conv_tol: Option<f64>,
    /// `x_conv_tol` (NL2SOL XCTOL).
    pub x_conv_tol: Option<f64>,
    /// `singular_conv_tol` (NL2SOL SCTOL).
    pub singular_conv_tol: Option<f64>,
    /// `singular_radius` (NL2SOL LMAXS).
    pub singular_radius: Option<f64>,
    /// `false_conv_tol` (NL2SOL XFTOL).
    pub false_conv_tol: Option<f64>,
    /// `initial_trust_radius` (NL2SOL LMAX0).
    pub initial_trust_radius: Option<f64>,
    /// `covariance` (NL2SOL COVREQ, -3..=3; 0 = none).
    pub covariance: i32,
    /// `regression_diagnostics`.
    pub regression_diagnostics: bool,
    /// `convergence_tolerance` (NL2SOL RFCTOL).
    pub convergence_tolerance: Option<f64>,
    /// `max_iterations`.
    pub max_iterations: Option<usize>,
    /// `max_function_evaluations`.
    pub max_function_evaluations: Option<usize>,
    /// `speculative` gradients.
    pub speculative: bool,
    /// `scaling`: apply variable `scales` and response `primary_scales`.
    pub scaling: bool,
    /// `model_pointer`.
    pub model_pointer: Option<String>,
}

fn positive(v: Option<f64>) -> Option<f64> {
    v.filter(|t| *t > 0.0)
}

impl Nl2solSettings {
    /// RFCTOL handed to NL2SOL: 1e-4 when unset, `None` (NL2SOL internal
    /// default) when set `<= 0`.
    pub fn effective_convergence_tolerance(&self) -> Option<f64> {
        match self.convergence_tolerance {
            None => Some(DEFAULT_CONVERGENCE_TOLERANCE),
            Some(t) => positive(Some(t)),
        }
    }
    /// Iteration limit (default 100).
    pub fn effective_max_iterations(&self) -> usize {
        self.max_iterations.unwrap_or(DEFAULT_MAX_ITERATIONS)
    }
    /// Function-evaluation limit (default 1000).
    pub fn effective_max_function_evaluations(&self) -> usize {
        self.max_function_evaluations
            .unwrap_or(DEFAULT_MAX_FUNCTION_EVALUATIONS)
    }
    /// Function precision (default 1e-10).
    pub fn effective_function_precision(&self) -> f64 {
        self.function_precision
            .unwrap_or(DEFAULT_FUNCTION_PRECISION)
    }
    /// AFCTOL if set `> 0`, else `None` (NL2SOL internal default).
    pub fn effective_absolute_conv_tol(&self) -> Option<f64> {
        positive(self.absolute_conv_tol)
    }
    /// XCTOL if set `> 0`, else `None`.
    pub fn effective_x_conv_tol(&self) -> Option<f64> {
        positive(self.x_conv_tol)
    }
    /// SCTOL if set `> 0`, else `None`.
    pub fn effective_singular_conv_tol(&self) -> Option<f64> {
        positive(self.singular_conv_tol)
    }
    /// LMAXS if set `> 0`, else `None`.
    pub fn effective_singular_radius(&self) -> Option<f64> {
        positive(self.singular_radius)
    }
    /// XFTOL if set `> 0`, else `None`.
    pub fn effective_false_conv_tol(&self) -> Option<f64> {
        positive(self.false_conv_tol)
    }
    /// LMAX0 if set `> 0`, else `None`.
    pub fn effective_initial_trust_radius(&self) -> Option<f64> {
        positive(self.initial_trust_radius)
    }
}

/// A parameter study (Dakota 6.24 reference manual, each method's page; point order as
/// Dakota evaluates them, docs/dakota-protocol.md §6).
#[derive(Debug, Clone, PartialEq)]
pub enum ParameterStudy {
    /// `list_parameter_study list_of_points …`: the points as given, one per row.
    List {
        /// The points, each with one value per variable.
        points: Vec<Vec<f64>>,
    },
    /// `vector_parameter_study`: `num_steps + 1` points from the initial point, along
    /// `final_point − initial_point` in equal steps, or by `step_vector` per step.
    Vector {
        /// `final_point` or `step_vector`.
        along: VectorSpec,
        /// `num_steps`.
        num_steps: usize,
    },
    /// `centered_parameter_study`: the initial point, then for each variable in turn the
    /// points `x_i + k·step_i` for k = −s_i … −1, 1 … s_i.
    Centered {
        /// `step_vector`, one per variable.
        step_vector: Vec<f64>,
        /// `steps_per_variable` (alias `deltas_per_variable`), one per variable.
        steps_per_variable: Vec<usize>,
    },
    /// `multidim_parameter_study partitions …`: the full grid over the bounds, `p_i + 1`
    /// equally spaced values of variable i, the first variable varying fastest.
    Multidim {
        /// `partitions`, one per variable.
        partitions: Vec<usize>,
    },
}

/// How a vector parameter study moves.
#[derive(Debug, Clone, PartialEq)]
pub enum VectorSpec {
    /// `final_point`: the last point.
    FinalPoint(Vec<f64>),
    /// `step_vector`: the step between points.
    StepVector(Vec<f64>),
}

impl ParameterStudy {
    /// The method keyword.
    pub fn name(&self) -> &'static str {
        match self {
            ParameterStudy::List { .. } => "list_parameter_study",
            ParameterStudy::Vector { .. } => "vector_parameter_study",
            ParameterStudy::Centered { .. } => "centered_parameter_study",
            ParameterStudy::Multidim { .. } => "multidim_parameter_study",
        }
    }

    /// The points to evaluate, in Dakota's order, for variables `v` (initial point and
    /// bounds from the deck; multidim needs finite bounds, which the parser checked).
    pub fn points(&self, v: &ContinuousDesign) -> Vec<Vec<f64>> {
        let x0 = &v.initial_point;
        match self {
            ParameterStudy::List { points } => points.clone(),
            ParameterStudy::Vector { along, num_steps } => {
                let step: Vec<f64> = match along {
                    VectorSpec::FinalPoint(f) => f
                        .iter()
                        .zip(x0)
                        .map(|(f, x)| (f - x) / *num_steps.max(&1) as f64)
                        .collect(),
                    VectorSpec::StepVector(s) => s.clone(),
                };
                (0..=*num_steps)
                    .map(|k| {
                        x0.iter()
                            .zip(&step)
                            .map(|(x, h)| x + k as f64 * h)
                            .collect()
                    })
                    .collect()
            }
            ParameterStudy::Centered {
                step_vector,
                steps_per_variable,
            } => {
                let mut out = vec![x0.clone()];
                for (i, (&h, &s)) in step_vector.iter().zip(steps_per_variable).enumerate() {
                    let offsets = (1..=s)
                        .rev()
                        .map(|k| -(k as f64))
                        .chain((1..=s).map(|k| k as f64));
                    for k in offsets {
                        let mut p = x0.clone();
                        if let Some(xi) = p.get_mut(i) {
                            *xi += k * h;
                        }
                        out.push(p);
                    }
                }
                out
            }
            ParameterStudy::Multidim { partitions } => {
                let axes: Vec<Vec<f64>> = partitions
                    .iter()
                    .enumerate()
                    .map(|(i, &p)| {
                        let (l, u) = (v.lower_bounds[i], v.upper_bounds[i]);
                        if p == 0 {
                            return vec![l];
                        }
                        (0..=p).map(|k| l + k as f64 * (u - l) / p as f64).collect()
                    })
                    .collect();
                let total: usize = axes.iter().map(Vec::len).product();
                (0..total)
                    .map(|mut flat| {
                        axes.iter()
                            .map(|a| {
                                let v = a[flat % a.len()];
                                flat /= a.len();
                                v
                            })
                            .collect()
                    })
                    .collect()
            }
        }
    }
}

/// `model single` block.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct SingleModel {
    /// `id_model`.
    pub id: Option<String>,
    /// `interface_pointer`.
    pub interface_pointer: Option<String>,
    /// `variables_pointer`.
    pub variables_pointer: Option<String>,
    /// `responses_pointer`.
    pub responses_pointer: Option<String>,
    /// `hierarchical_tagging`.
    pub hierarchical_tagging: bool,
}

/// Variable scale type (`scale_types`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ScaleType {
    /// `'none'`.
    None,
    /// `'value'`: divide by the given scale.
    Value,
    /// `'auto'`: scale by the bounds.
    Auto,
    /// `'log'`: log10 scaling.
    Log,
}

/// `continuous_design N` variables, all vectors of length N.
#[derive(Debug, Clone, PartialEq)]
pub struct ContinuousDesign {
    /// `id_variables`.
    pub id: Option<String>,
    /// Initial point; default 0 repaired into the bounds
    /// (NIDRProblemDescDB.cpp `Vgen_ContinuousDes`).
    pub initial_point: Vec<f64>,
    /// Lower bounds; default -inf.
    pub lower_bounds: Vec<f64>,
    /// Upper bounds; default +inf.
    pub upper_bounds: Vec<f64>,
    /// Descriptors; default `cdv_1`, `cdv_2`, ...
    pub descriptors: Vec<String>,
    /// Scale types: empty (none given), or N entries (a single given entry
    /// is expanded to all variables).
    pub scale_types: Vec<ScaleType>,
    /// Scales: empty or N entries (a single given entry is expanded).
    pub scales: Vec<f64>,
}

impl ContinuousDesign {
    /// Number of variables.
    pub fn len(&self) -> usize {
        self.initial_point.len()
    }
    /// True if there are no variables (never for a validated deck).
    pub fn is_empty(&self) -> bool {
        self.initial_point.is_empty()
    }
}

/// `work_directory` settings.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct WorkDirectory {
    /// `named 'dir'`; `None` = a temporary directory.
    pub named: Option<String>,
    /// `directory_tag` (`dir_tag`).
    pub directory_tag: bool,
    /// `directory_save` (`dir_save`).
    pub directory_save: bool,
    /// `link_files`.
    pub link_files: Vec<String>,
    /// `copy_files`.
    pub copy_files: Vec<String>,
    /// `replace`.
    pub replace: bool,
}

/// `failure_capture` mode (default `abort`).
#[derive(Debug, Clone, PartialEq, Default)]
pub enum FailureCapture {
    /// Abort the study (default).
    #[default]
    Abort,
    /// Retry the evaluation up to N times.
    Retry(u32),
    /// Substitute these function values (one per calibration term).
    Recover(Vec<f64>),
    /// Step back toward the last good point (interval halving).
    Continuation,
}

/// `deactivate` flags.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Deactivate {
    /// `active_set_vector`: always request everything.
    pub active_set_vector: bool,
    /// `evaluation_cache`.
    pub evaluation_cache: bool,
    /// `strict_cache_equality`.
    pub strict_cache_equality: bool,
    /// `cache_tolerance` under `strict_cache_equality`.
    pub cache_tolerance: Option<f64>,
    /// `restart_file`.
    pub restart_file: bool,
}

/// How evaluations are scheduled.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Concurrency {
    /// Blocking, one at a time (default).
    #[default]
    Synchronous,
    /// `asynchronous [evaluation_concurrency N]`; `None` = Dakota's default.
    Asynchronous {
        /// `evaluation_concurrency`.
        evaluation_concurrency: Option<usize>,
    },
    /// `batch [size N]`; `None` = all pending evaluations in one batch.
    Batch {
        /// `size`.
        size: Option<usize>,
    },
}

/// `interface` block (fork only).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Interface {
    /// `id_interface`.
    pub id: Option<String>,
    /// `analysis_drivers`, each a command line (split into words by quotes,
    /// never by a shell; see docs/dakota-protocol.md §1).
    pub analysis_drivers: Vec<String>,
    /// `analysis_components`, in deck order; their number is a multiple of the number of
    /// drivers, and driver k gets the k-th equal share (docs/dakota-protocol.md §5).
    pub analysis_components: Vec<String>,
    /// `parameters_file`; `None` = temporary file.
    pub parameters_file: Option<String>,
    /// `results_file`; `None` = temporary file.
    pub results_file: Option<String>,
    /// `file_tag` as written.
    pub file_tag: bool,
    /// `file_save`.
    pub file_save: bool,
    /// Parameters file format.
    pub parameters_format: ParamsFormat,
    /// Results file format.
    pub results_format: ResultsFormat,
    /// `work_directory`.
    pub work_directory: Option<WorkDirectory>,
    /// `allow_existing_results`.
    pub allow_existing_results: bool,
    /// `failure_capture`.
    pub failure_capture: FailureCapture,
    /// `deactivate`.
    pub deactivate: Deactivate,
    /// Scheduling.
    pub concurrency: Concurrency,
}

impl Interface {
    /// The analysis components of driver `k` (0-based): the k-th of equal consecutive shares
    /// (docs/dakota-protocol.md §5).
    pub fn components_of(&self, k: usize) -> &[String] {
        let n = self.analysis_drivers.len().max(1);
        let share = self.analysis_components.len() / n;
        self.analysis_components
            .get(k * share..(k + 1) * share)
            .unwrap_or(&[])
    }

    /// Whether file names are tagged with the evaluation number. Dakota
    /// enables tagging itself for concurrent evaluations with a named
    /// parameters or results file (docs/dakota-protocol.md §1, p16).
    pub fn effective_file_tag(&self) -> bool {
        self.file_tag || self.auto_file_tag()
    }

    pub(crate) fn auto_file_tag(&self) -> bool {
        let named = self.parameters_file.is_some() || self.results_file.is_some();
        let concurrent = matches!(
            self.concurrency,
            Concurrency::Asynchronous { evaluation_concurrency } if evaluation_concurrency != Some(1)
        );
        named && concurrent && !self.file_tag
    }
}

/// Layout of a calibration data file (`freeform`, `annotated`,
/// `custom_annotated [header] [exp_id]`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DataFileFormat {
    /// First non-blank line is a header (skipped).
    pub header: bool,
    /// First column of every row is the experiment id.
    pub exp_id: bool,
}

impl DataFileFormat {
    /// `annotated`: header line and `exp_id` column (Dakota's default,
    /// DataResponses.cpp `scalarDataFormat(TABULAR_EXPER_ANNOT)`).
    pub const ANNOTATED: DataFileFormat = DataFileFormat {
        header: true,
        exp_id: true,
    };
    /// `freeform`: numbers only.
    pub const FREEFORM: DataFileFormat = DataFileFormat {
        header: false,
        exp_id: false,
    };
}

/// Experiment variance type per calibration term.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VarianceType {
    /// `'none'`: no variance column.
    None,
    /// `'scalar'`: one variance (σ², in squared response units) column.
    Scalar,
}

/// Where the experimental data is and how it is laid out.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CalibrationDataSpec {
    /// Deck line of `calibration_data_file` / `scalar_data_file`.
    pub line: usize,
    /// File name as written in the deck (relative to Dakota's cwd).
    pub file: String,
    /// File layout (default annotated).
    pub format: DataFileFormat,
    /// `num_experiments` (default 1).
    pub num_experiments: usize,
    /// One entry per calibration term, or empty when no variance type was
    /// given (equivalent to all `None`).
    pub variance_types: Vec<VarianceType>,
}

/// Source of finite-difference gradients.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GradientSource {
    /// `method_source dakota` (default).
    Dakota {
        /// `ignore_bounds`: do not reflect the FD step at a bound.
        ignore_bounds: bool,
    },
    /// `method_source vendor`: NL2SOL's own differences.
    Vendor,
}

/// Finite-difference interval.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum IntervalType {
    /// `forward` (default).
    Forward,
    /// `central`.
    Central,
}

/// How `fd_step_size` is interpreted.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FdStepType {
    /// Step = size × |x| (default).
    Relative,
    /// Step = size.
    Absolute,
    /// Step = size × (upper − lower).
    Bounds,
}

/// `numerical_gradients` settings.
#[derive(Debug, Clone, PartialEq)]
pub struct NumericalGradients {
    /// `method_source`.
    pub source: GradientSource,
    /// `interval_type`.
    pub interval: IntervalType,
    /// Step interpretation.
    pub step_type: FdStepType,
    /// `fd_step_size`: one value for all variables or one per variable;
    /// default `[0.001]` (Model.cpp).
    pub step_size: Vec<f64>,
}

impl NumericalGradients {
    /// Step size for variable `i` (0-based).
    pub fn step_for(&self, i: usize) -> f64 {
        match self.step_size.as_slice() {
            [one] => *one,
            many => many.get(i).copied().unwrap_or(0.001),
        }
    }
}

/// Gradient specification.
#[derive(Debug, Clone, PartialEq)]
pub enum Gradients {
    /// `no_gradients` (parameter studies).
    None,
    /// `analytic_gradients`: the driver returns gradients.
    Analytic,
    /// `numerical_gradients`.
    Numerical(NumericalGradients),
}

/// The kind of responses a deck declares.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ResponseKind {
    /// `calibration_terms` (default labels `least_sq_term_i`).
    CalibrationTerms,
    /// `response_functions` (default labels `response_fn_i`).
    ResponseFunctions,
    /// `objective_functions` (default labels `obj_fn_i`).
    ObjectiveFunctions,
}

/// `responses` block (`calibration_terms`, `no_hessians` required).
#[derive(Debug, Clone, PartialEq)]
pub struct CalibrationResponses {
    /// `id_responses`.
    pub id: Option<String>,
    /// `calibration_terms` (or `response_functions`, `objective_functions`): number of values
    /// the driver returns.
    pub calibration_terms: usize,
    /// Which of the three response kinds the deck declares.
    pub kind: ResponseKind,
    /// Descriptors; default `least_sq_term_1`, ... (docs/dakota-protocol.md §2.5).
    pub descriptors: Vec<String>,
    /// `weights`, one per term.
    pub weights: Option<Vec<f64>>,
    /// `primary_scales`: one for all terms or one per term.
    pub primary_scales: Option<Vec<f64>>,
    /// Experimental data, if the driver returns raw model outputs.
    pub calibration_data: Option<CalibrationDataSpec>,
    /// Gradients.
    pub gradients: Gradients,
}

/// Experimental data read from a calibration data file.
#[derive(Debug, Clone, PartialEq)]
pub struct ExperimentData {
    /// `observations[e][t]`: experiment e, calibration term t.
    pub observations: Vec<Vec<f64>>,
    /// `variances[e][t]`: σ² for term t of experiment e where the variance
    /// type is `scalar`, `None` otherwise.
    pub variances: Vec<Vec<Option<f64>>>,
}
