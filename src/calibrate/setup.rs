//! From a validated deck (and its experiment data) to the least-squares problem the built-in
//! solver minimises: parameters, bounds, NL2SOL settings, and the map from the driver's
//! responses to residuals. Pure: text and data in, data out.

use crate::dakota::deck::{
    tokenize, CalibrationDeck, DeckWarning, ExperimentData, FdStepType, GradientSource, Gradients,
    IntervalType, TokenKind,
};
use crate::optim::{Bounds, JacobianMethod, Settings};

use super::error::CalibrateError;

/// NL2SOL's internal `AFCTOL` default (`DV7DFL`: max(1e-20, ε²)).
const NL2SOL_AFCTOL: f64 = 1e-20;
/// NL2SOL's internal `SCTOL` and floor of `RFCTOL` (`DV7DFL`: max(1e-10, ε^(2/3))).
const NL2SOL_SCTOL: f64 = 1e-10;
/// The built-in solver's relative finite-difference step when the deck sets no
/// `fd_step_size` (see [`solver_settings`]).
pub const BUILTIN_FD_STEP: f64 = 1e-7;
/// The built-in solver's iteration limit when the deck sets no
/// `max_iterations` (Dakota's default is 100; see [`solver_settings`]).
pub const BUILTIN_MAX_ITERATIONS: usize = 1000;
/// NL2SOL's `LMAXS` default.
const NL2SOL_LMAXS: f64 = 1.0;

/// The 1-based line of the first occurrence of any of `names` as a word in the deck
/// (case-insensitive, comments and quoted strings skipped); 0 if absent. Used to name the line in
/// errors that arise after parsing (the parsed deck carries values, not lines).
pub fn keyword_line(deck_text: &str, names: &[&str]) -> usize {
    tokenize(deck_text)
        .ok()
        .and_then(|toks| {
            toks.into_iter().find(|t| {
                t.kind == TokenKind::Word && names.iter().any(|n| t.text.eq_ignore_ascii_case(n))
            })
        })
        .map_or(0, |t| t.line)
}

/// How the driver's responses become the residuals the solver minimises (Dakota's
/// `LeastSq` data transformation, checked against Dakota 6.24 output; see the module docs of
/// [`calibrate`](super)):
///
/// `r[e·N + t] = √w_t · (y_t − d_{e,t}) / σ_{e,t} / s_t`
///
/// for experiment `e`, term `t` of `N`, model response `y_t`, observation `d`, standard
/// deviation `σ = √variance` (1 without `experiment_variance_type scalar`), weight `w_t`
/// (`weights`, default 1) and primary scale `s_t` (`primary_scales`, only with method
/// `scaling`; default 1). Without calibration data `d = 0`, `σ = 1` and there is one
/// "experiment": the driver returns the residuals itself.
#[derive(Debug, Clone, PartialEq)]
pub struct ResidualTransform {
    n_terms: usize,
    /// `observations[e][t]`; one row of zeros when there is no data.
    observations: Vec<Vec<f64>>,
    /// `1/σ_{e,t}`.
    inv_sigma: Vec<Vec<f64>>,
    /// `√w_t / s_t`.
    factor: Vec<f64>,
    has_data: bool,
}

impl ResidualTransform {
    /// Number of residuals: terms × experiments.
    pub fn n_residuals(&self) -> usize {
        self.n_terms * self.observations.len()
    }

    /// Number of experiments (1 without data).
    pub fn n_experiments(&self) -> usize {
        self.observations.len()
    }

    /// Whether the driver returns raw model responses compared with data.
    pub fn has_data(&self) -> bool {
        self.has_data
    }

    /// Dakota's "as-posed" residuals `(y − d)/σ`, before weights and scales (what Dakota prints
    /// under `<<<<< Best residual terms =`). `model` has one value per term; a shorter slice
    /// gives NaN for the missing terms (never for a checked driver outcome).
    pub fn as_posed(&self, model: &[f64]) -> Vec<f64> {
        let mut out = Vec::with_capacity(self.n_residuals());
        for (obs, inv) in self.observations.iter().zip(&self.inv_sigma) {
            for t in 0..self.n_terms {
                let y = model.get(t).copied().unwrap_or(f64::NAN);
                let d = obs.get(t).copied().unwrap_or(0.0);
                let i = inv.get(t).copied().unwrap_or(1.0);
                out.push((y - d) * i);
            }
        }
        out
    }

    /// The residuals the solver minimises: [`as_posed`](Self::as_posed) times `√w_t / s_t`.
    pub fn residuals(&self, model: &[f64]) -> Vec<f64> {
        let mut r = self.as_posed(model);
        for (k, v) in r.iter_mut().enumerate() {
            *v *= self
                .factor
                .get(k % self.n_terms.max(1))
                .copied()
                .unwrap_or(1.0);
        }
        r
    }
}

/// Everything the built-in solver needs from a deck.
#[derive(Debug, Clone, PartialEq)]
pub struct Calibration {
    /// Variable descriptors, in deck order.
    pub descriptors: Vec<String>,
    /// Initial point (inside the bounds; the parser checks).
    pub initial_point: Vec<f64>,
    /// Bounds (±inf where the deck gives none).
    pub bounds: Bounds,
    /// Solver settings mapped from the NL2SOL keywords (see [`solver_settings`]).
    pub settings: Settings,
    /// Response labels as Dakota sends them to the driver (docs/dakota-protocol.md §2.1: with a
    /// one-experiment data file each label gets a `_1` suffix).
    pub function_labels: Vec<String>,
    /// Calibration-term descriptors as written in the deck (for output).
    pub term_descriptors: Vec<String>,
    /// Responses → residuals.
    pub transform: ResidualTransform,
    /// Deck keywords the fallback accepts but does not act on, with the reason.
    pub notes: Vec<DeckWarning>,
}

impl Calibration {
    /// Build the problem from a parsed deck, the experiment data (required exactly when the
    /// deck has a `calibration_data_file`) and the deck text (for line numbers in errors).
    pub fn new(
        deck: &CalibrationDeck,
        data: Option<&ExperimentData>,
        deck_text: &str,
    ) -> Result<Self, CalibrateError> {
        let line = |names: &[&str]| keyword_line(deck_text, names);
        let mut notes = Vec::new();
        let note = |notes: &mut Vec<DeckWarning>, names: &[&str], message: &str| {
            notes.push(DeckWarning {
                line: line(names),
                keyword: names.first().copied().unwrap_or_default().to_string(),
                message: message.to_string(),
            })
        };
        let v = &deck.variables;
        let bounds = Bounds::new(v.lower_bounds.clone(), v.upper_bounds.clone()).map_err(|e| {
            CalibrateError::BadValue {
                line: line(&["lower_bounds", "upper_bounds"]),
                keyword: "lower_bounds".into(),
                message: e.to_string(),
            }
        })?;

        let r = &deck.responses;
        let n_terms = r.calibration_terms;
        let settings = solver_settings(deck, deck_text, &mut notes)?;

        if deck.method.scaling && !v.scale_types.is_empty() {
            note(
                &mut notes,
                &["scale_types", "scales"],
                "variable scaling is ignored: the solver scales by the Jacobian column norms \
                 (Moré), which makes its steps independent of the variables' units",
            );
        }
        let scales: Vec<f64> = match (&r.primary_scales, deck.method.scaling) {
            (Some(s), true) => expand(s, n_terms),
            (Some(_), false) => {
                note(
                    &mut notes,
                    &["primary_scales"],
                    "ignored without `scaling` in the method block (as in Dakota)",
                );
                vec![1.0; n_terms]
            }
            (None, _) => vec![1.0; n_terms],
        };
        let weights: Vec<f64> = match &r.weights {
            Some(w) => expand(w, n_terms),
            None => vec![1.0; n_terms],
        };
        let factor: Vec<f64> = weights
            .iter()
            .zip(&scales)
            .map(|(w, s)| w.sqrt() / s)
            .collect();

        let (observations, inv_sigma, has_data) = match (&r.calibration_data, data) {
            (None, None) => (vec![vec![0.0; n_terms]], vec![vec![1.0; n_terms]], false),
            (None, Some(_)) => {
                return Err(CalibrateError::BadValue {
                    line: line(&["responses"]),
                    keyword: "responses".into(),
                    message: "experiment data given, but the deck has no calibration_data_file"
                        .into(),
                })
            }
            (Some(spec), None) => {
                return Err(CalibrateError::BadValue {
                    line: spec.line,
                    keyword: "calibration_data_file".into(),
                    message: format!("the data file '{}' was not read", spec.file),
                })
            }
            (Some(spec), Some(d)) => {
                let bad = d.observations.len() != spec.num_experiments
                    || d.observations.iter().any(|o| o.len() != n_terms)
                    || d.variances.len() != d.observations.len();
                if bad {
                    return Err(CalibrateError::BadValue {
                        line: spec.line,
                        keyword: "calibration_data_file".into(),
                        message: format!(
                            "expected {} experiment(s) of {n_terms} value(s) each",
                            spec.num_experiments
                        ),
                    });
                }
                let inv: Vec<Vec<f64>> = d
                    .variances
                    .iter()
                    .map(|row| {
                        (0..n_terms)
                            .map(|t| match row.get(t).copied().flatten() {
                                Some(var) => 1.0 / var.sqrt(),
                                None => 1.0,
                            })
                            .collect()
                    })
                    .collect();
                (d.observations.clone(), inv, true)
            }
        };

        let suffix = matches!(&r.calibration_data, Some(s) if s.num_experiments == 1);
        let function_labels = r
            .descriptors
            .iter()
            .map(|d| if suffix { format!("{d}_1") } else { d.clone() })
            .collect();

        Ok(Calibration {
            descriptors: v.descriptors.clone(),
            initial_point: v.initial_point.clone(),
            bounds,
            settings,
            function_labels,
            term_descriptors: r.descriptors.clone(),
            transform: ResidualTransform {
                n_terms,
                observations,
                inv_sigma,
                factor,
                has_data,
            },
            notes,
        })
    }

    /// The evaluation set-up of a parameter-study deck: the variables and response labels,
    /// responses taken as they come (no data, weights or scales), Dakota's default settings
    /// (no solver runs).
    pub fn for_study(deck: &CalibrationDeck) -> Result<Self, CalibrateError> {
        let v = &deck.variables;
        let bounds = Bounds::new(v.lower_bounds.clone(), v.upper_bounds.clone()).map_err(|e| {
            CalibrateError::BadValue {
                line: 0,
                keyword: "lower_bounds".into(),
                message: e.to_string(),
            }
        })?;
        let n_terms = deck.responses.calibration_terms;
        Ok(Calibration {
            descriptors: v.descriptors.clone(),
            initial_point: v.initial_point.clone(),
            bounds,
            settings: Settings::default(),
            function_labels: deck.responses.descriptors.clone(),
            term_descriptors: deck.responses.descriptors.clone(),
            transform: ResidualTransform {
                n_terms,
                observations: vec![vec![0.0; n_terms]],
                inv_sigma: vec![vec![1.0; n_terms]],
                factor: vec![1.0; n_terms],
                has_data: false,
            },
            notes: Vec::new(),
        })
    }

    /// Number of continuous design variables.
    pub fn n_params(&self) -> usize {
        self.descriptors.len()
    }

    /// Number of values each driver run returns (`calibration_terms`).
    pub fn n_functions(&self) -> usize {
        self.function_labels.len()
    }

    /// Number of residuals (terms × experiments).
    pub fn n_residuals(&self) -> usize {
        self.transform.n_residuals()
    }
}

/// One value for all or one per entry (lengths were checked by the parser).
fn expand(v: &[f64], n: usize) -> Vec<f64> {
    match v {
        [one] => vec![*one; n],
        many => (0..n)
            .map(|i| many.get(i).copied().unwrap_or(1.0))
            .collect(),
    }
}

/// Map the deck's NL2SOL controls onto [`Settings`], with the values Dakota 6.24 hands NL2SOL
/// (`NL2SOLLeastSq::core_run`, NL2SOL's `DV7DFL`; fp = `function_precision`, default 1e-10):
///
/// | setting | deck keyword (> 0) | default when unset or ≤ 0 |
/// |---|---|---|
/// | `convergence_tolerance` | `convergence_tolerance` | unset: NL2SOL's `DV7DFL` default max(1e-10, ε^(2/3)) = 1e-10 (**Dakota passes 1e-4**); ≤ 0: fp^(2/3) if > 1e-10, else 1e-10, as Dakota |
/// | `x_conv_tol` | `x_conv_tol` | √fp (1e-5) |
/// | `false_conv_tol` | `false_conv_tol` | 100·fp if fp < 1e-4, else 1e-2 (1e-8) |
/// | `absolute_conv_tol` | `absolute_conv_tol` | 1e-20 |
/// | `singular_conv_tol` | `singular_conv_tol` | 1e-10 |
/// | `singular_radius` | `singular_radius` | 1 |
/// | `initial_trust_radius` | `initial_trust_radius` | `max(0.1‖D x₀‖, 0.3)`: MINPACK's relative rule with an absolute floor (see [`Settings`]) |
/// | `max_iterations` | same | 1000 ([`BUILTIN_MAX_ITERATIONS`]); **Dakota uses 100** |
/// | `max_function_evaluations` | same | 1000 (trial points; finite differences not counted, as in Dakota) |
/// | `jacobian` | `interval_type` | forward |
/// | `fd_step` | `fd_step_size` (relative) | 1e-7 ([`BUILTIN_FD_STEP`]); **Dakota uses 1e-3** |
///
/// Three deliberate departures from Dakota, for decks that leave the keyword out (each reported
/// as a note naming the keyword): Dakota hands NL2SOL its generic Minimizer default
/// `convergence_tolerance` 1e-4 and differences with its generic `fd_step_size` 1e-3. With those,
/// both solvers stop with about three correct digits on most NIST StRD problems (Dakota 24/54
/// solved on the `defaults` decks of `scripts/nist-decks`, docs/nist.md); a 1e-3 forward
/// difference alone moves the stationary point of a problem with non-zero residuals by
/// O(1e-3) relative. The built-in solver instead uses NL2SOL's own default RFCTOL (`DV7DFL`, what
/// NL2SOL itself takes when its caller sets none) and the step `√η` of Dennis & Schnabel (1983,
/// §5.4) for residuals accurate to about a hundred ulps (η ≈ 1e-14). Iterating to that
/// tolerance takes more iterations than stopping at 1e-4: with Dakota's limit of 100, 8 of the
/// 89 `defaults` decks stopped while still descending a curved valley (Lanczos1–3 start 1,
/// Bennett5, MGH09 start 1, Nelson start 1, Penalty II) and ended worse than Dakota; with 1000
/// none did (`src/optim/tests/survey.rs`). The limit is a guard against runaway runs, and the
/// function-evaluation limit 1000 still applies. A deck that sets any of these keywords gets
/// exactly that value.
///
/// When fp is outside (ε, 1) NL2SOL keeps its own defaults: √ε, 100ε and 1e-10.
pub fn solver_settings(
    deck: &CalibrationDeck,
    deck_text: &str,
    notes: &mut Vec<DeckWarning>,
) -> Result<Settings, CalibrateError> {
    let line = |names: &[&str]| keyword_line(deck_text, names);
    // A note on keyword `name`, placed on its line, or on the line of `at`
    // when the keyword is absent.
    let mut note_at = |at: &str, name: &str, message: &str| {
        let l = match line(&[name]) {
            0 => line(&[at]),
            l => l,
        };
        notes.push(DeckWarning {
            line: l,
            keyword: name.to_string(),
            message: message.to_string(),
        })
    };
    let m = &deck.method;
    let eps = f64::EPSILON;
    let fp = m.effective_function_precision();
    let fp_in_range = fp > eps && fp < 1.0;
    // Unset `convergence_tolerance`: NL2SOL's own default RFCTOL
    // max(1e-10, ε^(2/3)) = 1e-10, not Dakota's generic Minimizer default 1e-4
    // (see the table above).
    let nl2sol_rfctol = || {
        let t = fp.powf(2.0 / 3.0);
        if fp_in_range && t > NL2SOL_SCTOL {
            t
        } else {
            NL2SOL_SCTOL
        }
    };
    let rfctol = if m.convergence_tolerance.is_none() {
        // NL2SOL's DV7DFL default, from the machine precision.
        let t = eps.powf(2.0 / 3.0).max(NL2SOL_SCTOL);
        note_at(
            "nl2sol",
            "convergence_tolerance",
            &format!(
                "unset: the built-in solver uses NL2SOL's own relative function tolerance {t:e} \
                 (Dakota would pass its generic default 1e-4)"
            ),
        );
        t
    } else {
        m.effective_convergence_tolerance()
            .unwrap_or_else(nl2sol_rfctol)
    };
    if rfctol >= 1.0 {
        return Err(CalibrateError::BadValue {
            line: line(&["convergence_tolerance"]),
            keyword: "convergence_tolerance".into(),
            message: format!("{rfctol} must be below 1 (a relative function tolerance)"),
        });
    }
    let xctol =
        m.effective_x_conv_tol()
            .unwrap_or(if fp_in_range { fp.sqrt() } else { eps.sqrt() });
    let xftol = m.effective_false_conv_tol().unwrap_or(if fp_in_range {
        if fp < 1e-4 {
            100.0 * fp
        } else {
            1e-2
        }
    } else {
        100.0 * eps
    });
    let (jacobian, fd_step) = match &deck.responses.gradients {
        Gradients::None => {
            return Err(CalibrateError::Unsupported {
                line: line(&["no_gradients"]),
                keyword: "no_gradients".into(),
                message: "NL2SOL needs gradients: use `numerical_gradients`".into(),
            })
        }
        Gradients::Analytic => {
            return Err(CalibrateError::Unsupported {
                line: line(&["analytic_gradients"]),
                keyword: "analytic_gradients".into(),
                message: "the built-in solver asks the driver for values only (ASV 1) and forms \
                          the Jacobian by finite differences; use `numerical_gradients`"
                    .into(),
            })
        }
        Gradients::Numerical(g) => {
            if g.step_type != FdStepType::Relative {
                let kw = match g.step_type {
                    FdStepType::Absolute => "absolute",
                    _ => "bounds",
                };
                return Err(CalibrateError::Unsupported {
                    line: line(&[kw]),
                    keyword: kw.into(),
                    message: "the built-in solver uses relative finite-difference steps \
                              (h = fd_step_size·max(|x|, 0.01)); remove this keyword"
                        .into(),
                });
            }
            // Unset `fd_step_size`: a step for residuals computed to about a
            // hundred ulps, √(100 ε) ≈ 1.5e-7 rounded to 1e-7 (Dennis &
            // Schnabel's rule h = √η), not Dakota's 1e-3, whose
            // forward-difference error limits the solution to about three
            // digits.
            let fd_given = keyword_line(deck_text, &["fd_step_size", "fd_gradient_step_size"]) > 0;
            let first = if fd_given {
                g.step_for(0)
            } else {
                note_at(
                    "numerical_gradients",
                    "fd_step_size",
                    &format!(
                        "unset: the built-in solver uses the relative step {BUILTIN_FD_STEP:e} \
                         (Dakota would use 1e-3)"
                    ),
                );
                BUILTIN_FD_STEP
            };
            if fd_given && g.step_size.iter().any(|s| *s != first) {
                return Err(CalibrateError::Unsupported {
                    line: line(&["fd_step_size", "fd_gradient_step_size"]),
                    keyword: "fd_step_size".into(),
                    message: "the built-in solver uses one step for all variables; give a \
                              single fd_step_size"
                        .into(),
                });
            }
            if !(first > 0.0 && first < 1.0) {
                return Err(CalibrateError::BadValue {
                    line: line(&["fd_step_size", "fd_gradient_step_size"]),
                    keyword: "fd_step_size".into(),
                    message: format!("{first} must be in (0, 1) (a relative step)"),
                });
            }
            match g.source {
                GradientSource::Vendor => note_at(
                    "vendor",
                    "vendor",
                    "the built-in solver forms its own finite differences, with the same steps as \
                     `method_source dakota`",
                ),
                GradientSource::Dakota {
                    ignore_bounds: true,
                } => note_at(
                    "ignore_bounds",
                    "ignore_bounds",
                    "ignored: the built-in solver never evaluates outside the bounds",
                ),
                GradientSource::Dakota { .. } => {}
            }
            let j = match g.interval {
                IntervalType::Forward => JacobianMethod::ForwardDifference,
                IntervalType::Central => JacobianMethod::CentralDifference,
            };
            (j, first)
        }
    };
    if m.speculative {
        note_at(
            "speculative",
            "speculative",
            "ignored: finite differences are formed only when a step needs them",
        );
    }
    if m.covariance != 0 || m.regression_diagnostics {
        let kw = if m.covariance != 0 {
            "covariance"
        } else {
            "regression_diagnostics"
        };
        note_at(
            kw,
            kw,
            "ignored: the covariance and 95% confidence intervals are always reported",
        );
    }
    let max_iterations = match m.max_iterations {
        Some(v) => v,
        None => {
            note_at(
                "nl2sol",
                "max_iterations",
                &format!(
                    "unset: the built-in solver allows {BUILTIN_MAX_ITERATIONS} iterations \
                     (Dakota's default is 100)"
                ),
            );
            BUILTIN_MAX_ITERATIONS
        }
    };
    Ok(Settings {
        convergence_tolerance: rfctol,
        x_conv_tol: xctol,
        absolute_conv_tol: m.effective_absolute_conv_tol().unwrap_or(NL2SOL_AFCTOL),
        singular_conv_tol: m.effective_singular_conv_tol().unwrap_or(NL2SOL_SCTOL),
        singular_radius: m.effective_singular_radius().unwrap_or(NL2SOL_LMAXS),
        false_conv_tol: xftol,
        initial_trust_radius: m.effective_initial_trust_radius(),
        max_iterations,
        max_function_evaluations: m.effective_max_function_evaluations().max(1),
        jacobian,
        fd_step,
        ..Settings::default()
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dakota::deck::parse_deck;

    const LINE: &str = "\
method
  nl2sol
variables
  continuous_design = 2
    initial_point 0 0
    upper_bounds 10 1.5
    descriptors 'a' 'b'
interface
  analysis_drivers = 'python3 drv.py'
    fork
responses
  calibration_terms = 4
  numerical_gradients
  no_hessians
";

    /// Defaults are Dakota's (NL2SOLLeastSq.cpp with function_precision 1e-10): XCTOL
    /// √1e-10 = 1e-5, XFTOL 100·1e-10 = 1e-8 (the values NL2SOL echoes, docs/dakota-protocol.md §4), except the
    /// two documented departures, each reported as a note: RFCTOL is NL2SOL's own 1e-10 (Dakota:
    /// 1e-4) and the FD step 1e-7 (Dakota: 1e-3).
    #[test]
    fn default_settings_are_dakotas() {
        let deck = parse_deck(LINE).unwrap();
        let c = Calibration::new(&deck, None, LINE).unwrap();
        let s = &c.settings;
        assert_eq!(s.convergence_tolerance, 1e-10);
        let noted: Vec<&str> = c.notes.iter().map(|n| n.keyword.as_str()).collect();
        assert_eq!(
            noted,
            ["convergence_tolerance", "fd_step_size", "max_iterations"]
        );
        assert_eq!(c.notes[0].line, 2, "{}", c.notes[0]);
        assert_eq!(c.notes[1].line, 13, "{}", c.notes[1]);
        assert_eq!(c.notes[2].line, 2, "{}", c.notes[2]);
        assert!((s.x_conv_tol - 1e-5).abs() < 1e-20);
        assert!((s.false_conv_tol - 1e-8).abs() < 1e-22);
        assert_eq!(s.absolute_conv_tol, 1e-20);
        assert_eq!(s.fd_step, 1e-7);
        assert_eq!(s.jacobian, JacobianMethod::ForwardDifference);
        assert_eq!((s.max_iterations, s.max_function_evaluations), (1000, 1000));
        assert_eq!(c.bounds.upper(), &[10.0, 1.5]);
        assert_eq!(c.function_labels[3], "least_sq_term_4");
    }

    /// `convergence_tolerance -1` means NL2SOL's own RFCTOL: fp^(2/3) = 1e-10^(2/3) ≈ 2.154e-7
    /// (> 1e-10, so it is used), as `NL2SOLLeastSq::core_run` sets it.
    #[test]
    fn negative_tolerance_means_nl2sol_internal() {
        let text = LINE
            .replace(
                "  nl2sol\n",
                "  nl2sol\n    convergence_tolerance -1\n    x_conv_tol 1e-9\n",
            )
            .replace(
                "  numerical_gradients\n",
                "  numerical_gradients\n    fd_step_size 1e-7\n",
            );
        let deck = parse_deck(&text).unwrap();
        let c = Calibration::new(&deck, None, &text).unwrap();
        assert!((c.settings.convergence_tolerance - 1e-10_f64.powf(2.0 / 3.0)).abs() < 1e-20);
        assert_eq!(c.settings.x_conv_tol, 1e-9);
        assert_eq!(c.settings.fd_step, 1e-7);
    }

    /// The transformation Dakota 6.24 applied in a run with two experiments, scalar variances
    /// and weights 1 1 1 4 (checked against its tabular file: at y = 0 it recorded
    /// -0.3834824944 = (0 − 1)/√6.8, -2.2 = −1.1/√0.25, and −10.4 = −5.2·√4/√1).
    #[test]
    fn residuals_follow_dakotas_weights_and_variances() {
        let t = ResidualTransform {
            n_terms: 4,
            observations: vec![vec![1.0, 1.1, 2.9, 5.2], vec![1.0, 2.0, 1.0, 3.0]],
            inv_sigma: vec![
                [6.8, 0.25, 0.25, 1.0]
                    .iter()
                    .map(|v: &f64| 1.0 / v.sqrt())
                    .collect(),
                [5.0, 7.0, 4.0, 1.0]
                    .iter()
                    .map(|v: &f64| 1.0 / v.sqrt())
                    .collect(),
            ],
            factor: vec![1.0, 1.0, 1.0, 2.0],
            has_data: true,
        };
        let r = t.residuals(&[0.0; 4]);
        let dakota = [
            -0.3834824944,
            -2.2,
            -5.8,
            -10.4,
            -0.4472135955,
            -0.755928946,
            -0.5,
            -6.0,
        ];
        for (a, b) in r.iter().zip(dakota) {
            // Dakota's tabular file prints 10 significant digits.
            assert!((a - b).abs() <= 1e-9 * b.abs(), "{a} vs {b}");
        }
        // as-posed residuals carry no weight
        assert_eq!(t.as_posed(&[0.0; 4])[3], -5.2);
    }

    #[test]
    fn analytic_gradients_are_refused_with_their_line() {
        let text = LINE.replace("numerical_gradients", "analytic_gradients");
        let deck = parse_deck(&text).unwrap();
        let e = Calibration::new(&deck, None, &text).unwrap_err();
        assert_eq!(e.to_string().split(':').next().unwrap(), "line 13", "{e}");
    }
}
