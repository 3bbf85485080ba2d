//! From the keyword tree to validated, typed settings. Every check names the
//! line and the keyword; defaults are Dakota's (sources cited in `types`).

use std::collections::BTreeMap;

use super::error::{DeckError, DeckErrorKind, DeckWarning};
use super::grammar::{Block, Node, Value};
use super::types::*;
use crate::dakota::format::{ParamsFormat, ResultsFormat};

/// Upper limit on `continuous_design` and `calibration_terms` counts, so
/// that a typo such as `continuous_design 1e12` fails cleanly instead of
/// exhausting memory when defaults are generated.
pub(crate) const MAX_COUNT: usize = 1_000_000;

type R<T> = Result<T, DeckError>;

fn err(kind: DeckErrorKind, n: &Node, message: impl Into<String>) -> DeckError {
    DeckError::new(kind, n.line, &n.spelled, message)
}

fn internal(n: &Node) -> DeckError {
    err(
        DeckErrorKind::BadValue,
        n,
        "internal error: value of unexpected type (please report)",
    )
}

struct Scope<'a> {
    nodes: &'a [Node],
}

impl<'a> Scope<'a> {
    fn of(nodes: &'a [Node]) -> Self {
        Scope { nodes }
    }
    fn get(&self, name: &str) -> Option<&'a Node> {
        self.nodes.iter().find(|n| n.spec.name == name)
    }
    fn has(&self, name: &str) -> bool {
        self.get(name).is_some()
    }
    /// At most one of `names`; error naming both if two are given.
    fn one_of(&self, names: &[&str]) -> R<Option<&'a Node>> {
        let mut present: Vec<&'a Node> = self
            .nodes
            .iter()
            .filter(|n| names.contains(&n.spec.name))
            .collect();
        present.sort_by_key(|n| n.line);
        match present.as_slice() {
            [] => Ok(None),
            [one] => Ok(Some(*one)),
            [a, b, ..] => Err(err(
                DeckErrorKind::Conflict,
                b,
                format!(
                    "conflicts with `{}` (line {}): give only one of {}",
                    a.spelled,
                    a.line,
                    names
                        .iter()
                        .map(|s| format!("`{s}`"))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            )),
        }
    }
}

fn int(n: &Node) -> R<i64> {
    match n.value {
        Value::Int(v) => Ok(v),
        _ => Err(internal(n)),
    }
}

fn real(n: &Node) -> R<f64> {
    match n.value {
        Value::Real(v) => Ok(v),
        _ => Err(internal(n)),
    }
}

fn finite(n: &Node) -> R<f64> {
    let v = real(n)?;
    if v.is_finite() {
        Ok(v)
    } else {
        Err(err(
            DeckErrorKind::BadValue,
            n,
            format!("must be a finite number, found {v}"),
        ))
    }
}

fn string(n: &Node) -> R<String> {
    match &n.value {
        Value::Str(s) => Ok(s.clone()),
        _ => Err(internal(n)),
    }
}

fn nonempty_string(n: &Node) -> R<String> {
    let s = string(n)?;
    if s.trim().is_empty() {
        return Err(err(
            DeckErrorKind::BadValue,
            n,
            "must not be an empty string",
        ));
    }
    Ok(s)
}

fn opt_string(n: Option<&Node>) -> R<Option<String>> {
    n.map(nonempty_string).transpose()
}

fn reals(n: &Node) -> R<&[f64]> {
    match &n.value {
        Value::Reals(v) => Ok(v),
        _ => Err(internal(n)),
    }
}

fn strs(n: &Node) -> R<&[String]> {
    match &n.value {
        Value::Strs(v) => Ok(v),
        _ => Err(internal(n)),
    }
}

/// An integer `>= min` (and `<= MAX_COUNT`) as a count.
fn count(n: &Node, min: i64) -> R<usize> {
    let v = int(n)?;
    if v < min {
        return Err(err(
            DeckErrorKind::BadValue,
            n,
            format!("must be an integer >= {min}, found {v}"),
        ));
    }
    usize::try_from(v)
        .ok()
        .filter(|c| *c <= MAX_COUNT)
        .ok_or_else(|| {
            err(
                DeckErrorKind::BadValue,
                n,
                format!("{v} is larger than the supported maximum {MAX_COUNT}"),
            )
        })
}

/// A non-negative integer (no upper limit beyond `usize`).
fn non_negative(n: &Node) -> R<usize> {
    let v = int(n)?;
    usize::try_from(v).map_err(|_| {
        err(
            DeckErrorKind::BadValue,
            n,
            format!("must be an integer >= 0, found {v}"),
        )
    })
}

/// Exactly `len` values.
fn exact_len<'a, T>(n: &Node, v: &'a [T], len: usize, what: &str) -> R<&'a [T]> {
    if v.len() != len {
        return Err(err(
            DeckErrorKind::CountMismatch,
            n,
            format!("{} value(s) given, but {what} declares {len}", v.len()),
        ));
    }
    Ok(v)
}

/// One value (applied to all) or exactly `len` values (Dakota's LEN1);
/// returned expanded to `len`.
fn len1<T: Clone>(n: &Node, v: &[T], len: usize, what: &str) -> R<Vec<T>> {
    match v {
        [one] => Ok(vec![one.clone(); len]),
        many if many.len() == len => Ok(many.to_vec()),
        many => Err(err(
            DeckErrorKind::CountMismatch,
            n,
            format!(
                "{} value(s) given; expected 1 (applied to all) or {len} (one per {what})",
                many.len()
            ),
        )),
    }
}

/// Dakota's descriptor rules (docs/dakota-protocol.md §2.5).
fn check_descriptors(n: &Node, d: &[String], kind: &str) -> R<()> {
    for (i, s) in d.iter().enumerate() {
        if s.is_empty() {
            return Err(err(
                DeckErrorKind::BadValue,
                n,
                format!("Descriptor at index {i} cannot be empty"),
            ));
        }
        if s.chars().any(char::is_whitespace) {
            return Err(err(
                DeckErrorKind::BadValue,
                n,
                format!("Descriptor '{s}' contains whitespace"),
            ));
        }
        if s.parse::<f64>().is_ok() {
            return Err(err(
                DeckErrorKind::BadValue,
                n,
                format!("Descriptor '{s}' cannot be a number"),
            ));
        }
        if d.iter().take(i).any(|p| p == s) {
            return Err(err(
                DeckErrorKind::BadValue,
                n,
                format!("Duplicate {kind} descriptor '{s}'"),
            ));
        }
    }
    Ok(())
}

// ----------------------------------------------------------------------------

fn build_environment(b: Option<&Block>, warnings: &mut Vec<DeckWarning>) -> R<Environment> {
    let Some(b) = b else {
        return Ok(Environment::default());
    };
    let s = Scope::of(&b.nodes);
    let tabular_data = match s.get("tabular_data") {
        None => None,
        Some(t) => {
            let c = Scope::of(&t.children);
            let file = match c.get("tabular_data_file") {
                Some(f) => nonempty_string(f)?,
                None => "dakota_tabular.dat".to_string(),
            };
            let format = match c.one_of(&["custom_annotated", "annotated", "freeform"])? {
                None => TabularFormat::ANNOTATED,
                Some(f) => match f.spec.name {
                    "annotated" => TabularFormat::ANNOTATED,
                    "freeform" => TabularFormat::FREEFORM,
                    _ => {
                        let cc = Scope::of(&f.children);
                        TabularFormat {
                            header: cc.has("header"),
                            eval_id: cc.has("eval_id"),
                            interface_id: cc.has("interface_id"),
                        }
                    }
                },
            };
            Some(TabularData { file, format })
        }
    };
    let output_precision = match s.get("output_precision") {
        None => None,
        Some(n) => {
            let v = non_negative(n)?;
            Some(
                u32::try_from(v)
                    .map_err(|_| err(DeckErrorKind::BadValue, n, format!("{v} is too large")))?,
            )
        }
    };
    if let Some(g) = s.get("graphics") {
        warnings.push(DeckWarning {
            line: g.line,
            keyword: g.spelled.clone(),
            message: "graphics are not produced by the built-in fallback; ignored".into(),
        });
    }
    Ok(Environment {
        tabular_data,
        output_precision,
        top_method_pointer: opt_string(s.get("top_method_pointer"))?,
        output_file: opt_string(s.get("output_file"))?,
        error_file: opt_string(s.get("error_file"))?,
        write_restart: opt_string(s.get("write_restart"))?,
        check: s.has("check"),
    })
}

/// The method keywords the fallback runs.
const METHODS: [&str; 5] = [
    "nl2sol",
    "list_parameter_study",
    "vector_parameter_study",
    "centered_parameter_study",
    "multidim_parameter_study",
];

/// Integers `>= 0` given as a list of numbers (`partitions`, `steps_per_variable`).
fn counts(n: &Node, v: &[f64]) -> R<Vec<usize>> {
    v.iter()
        .map(|&x| {
            if x >= 0.0 && x.fract() == 0.0 && x <= MAX_COUNT as f64 {
                Ok(x as usize)
            } else {
                Err(err(
                    DeckErrorKind::BadValue,
                    n,
                    format!("must be whole numbers >= 0 (at most {MAX_COUNT}), found {x}"),
                ))
            }
        })
        .collect()
}

/// The parameter study of the method block, if it names one; `vars` fixes the lengths.
fn build_study(b: &Block, vars: &ContinuousDesign) -> R<Option<ParameterStudy>> {
    let s = Scope::of(&b.nodes);
    let Some(m) = s.one_of(&METHODS)? else {
        return Ok(None);
    };
    let n = vars.len();
    let c = Scope::of(&m.children);
    let what = format!("`continuous_design {n}`");
    let need = |name: &str| -> R<&Node> {
        c.get(name)
            .ok_or_else(|| err(DeckErrorKind::MissingKeyword, m, format!("needs `{name}`")))
    };
    let finite_list = |node: &Node, v: &[f64]| -> R<()> {
        match v.iter().find(|x| !x.is_finite()) {
            Some(bad) => Err(err(
                DeckErrorKind::BadValue,
                node,
                format!("values must be finite, found {bad}"),
            )),
            None => Ok(()),
        }
    };
    let study = match m.spec.name {
        "list_parameter_study" => {
            let l = need("list_of_points")?;
            let v = reals(l)?;
            finite_list(l, v)?;
            if v.is_empty() || v.len() % n != 0 {
                return Err(err(
                    DeckErrorKind::CountMismatch,
                    l,
                    format!(
                        "{} value(s) given: a whole number of points of {n} value(s) each ({what})",
                        v.len()
                    ),
                ));
            }
            ParameterStudy::List {
                points: v.chunks(n).map(<[f64]>::to_vec).collect(),
            }
        }
        "vector_parameter_study" => {
            let along = match c.one_of(&["final_point", "step_vector"])? {
                None => {
                    return Err(err(
                        DeckErrorKind::MissingKeyword,
                        m,
                        "needs `final_point` or `step_vector` (and `num_steps`)",
                    ))
                }
                Some(a) => {
                    let v = exact_len(a, reals(a)?, n, &what)?;
                    finite_list(a, v)?;
                    if a.spec.name == "final_point" {
                        VectorSpec::FinalPoint(v.to_vec())
                    } else {
                        VectorSpec::StepVector(v.to_vec())
                    }
                }
            };
            let steps = need("num_steps")?;
            let num_steps = count(steps, 0)?;
            if num_steps == 0 && matches!(along, VectorSpec::FinalPoint(_)) {
                return Err(err(
                    DeckErrorKind::BadValue,
                    steps,
                    "must be >= 1 with `final_point`",
                ));
            }
            ParameterStudy::Vector { along, num_steps }
        }
        "centered_parameter_study" => {
            let sv = need("step_vector")?;
            let step_vector = exact_len(sv, reals(sv)?, n, &what)?.to_vec();
            finite_list(sv, &step_vector)?;
            let sp = need("steps_per_variable")?;
            let steps_per_variable = counts(sp, &len1(sp, reals(sp)?, n, "variable")?)?;
            ParameterStudy::Centered {
                step_vector,
                steps_per_variable,
            }
        }
        "multidim_parameter_study" => {
            let p = need("partitions")?;
            let partitions = counts(p, &len1(p, reals(p)?, n, "variable")?)?;
            let unbounded = (0..n)
                .find(|&i| !(vars.lower_bounds[i].is_finite() && vars.upper_bounds[i].is_finite()));
            if let Some(i) = unbounded {
                return Err(err(
                    DeckErrorKind::Bounds,
                    m,
                    format!(
                        "needs finite lower_bounds and upper_bounds; variable {} (`{}`) has [{}, {}]",
                        i + 1,
                        vars.descriptors[i],
                        vars.lower_bounds[i],
                        vars.upper_bounds[i]
                    ),
                ));
            }
            ParameterStudy::Multidim { partitions }
        }
        _ => return Ok(None),
    };
    Ok(Some(study))
}

fn build_method(b: &Block, warnings: &mut Vec<DeckWarning>) -> R<Nl2solSettings> {
    let s = Scope::of(&b.nodes);
    if s.one_of(&METHODS)?.is_none() {
        return Err(DeckError::new(
            DeckErrorKind::MissingKeyword,
            b.line,
            "method",
            "the method block names no method; the built-in fallback supports `nl2sol`, \
             `list_parameter_study`, `vector_parameter_study`, `centered_parameter_study` and \
             `multidim_parameter_study`",
        ));
    }
    let output = match s.get("output") {
        None => OutputLevel::Normal,
        Some(o) => {
            let c = Scope::of(&o.children);
            match c.one_of(&["debug", "verbose", "normal", "quiet", "silent"])? {
                None => {
                    return Err(err(
                        DeckErrorKind::MissingKeyword,
                        o,
                        "must be followed by debug, verbose, normal, quiet or silent",
                    ))
                }
                Some(l) => match l.spec.name {
                    "debug" => OutputLevel::Debug,
                    "verbose" => OutputLevel::Verbose,
                    "quiet" => OutputLevel::Quiet,
                    "silent" => OutputLevel::Silent,
                    _ => OutputLevel::Normal,
                },
            }
        }
    };
    let opt_real = |name: &str| -> R<Option<f64>> { s.get(name).map(finite).transpose() };
    let covariance = match s.get("covariance") {
        None => 0,
        Some(c) => {
            let v = int(c)?;
            if !(-3..=3).contains(&v) {
                return Err(err(
                    DeckErrorKind::BadValue,
                    c,
                    format!("must be an integer in -3..=3 (NL2SOL COVREQ), found {v}"),
                ));
            }
            warnings.push(DeckWarning {
                line: c.line,
                keyword: c.spelled.clone(),
                message: "Dakota 6.24's default parser rejects `covariance` (schema error in Nl2solConfig); \
                          real Dakota needs `dakota -parser nidr` for this deck"
                    .into(),
            });
            v as i32
        }
    };
    Ok(Nl2solSettings {
        id: opt_string(s.get("id_method"))?,
        output,
        final_solutions: s.get("final_solutions").map(non_negative).transpose()?,
        function_precision: opt_real("function_precision")?,
        absolute_conv_tol: opt_real("absolute_conv_tol")?,
        x_conv_tol: opt_real("x_conv_tol")?,
        singular_conv_tol: opt_real("singular_conv_tol")?,
        singular_radius: opt_real("singular_radius")?,
        false_conv_tol: opt_real("false_conv_tol")?,
        initial_trust_radius: opt_real("initial_trust_radius")?,
        covariance,
        regression_diagnostics: s.has("regression_diagnostics"),
        convergence_tolerance: opt_real("convergence_tolerance")?,
        max_iterations: s.get("max_iterations").map(non_negative).transpose()?,
        max_function_evaluations: s
            .get("max_function_evaluations")
            .map(non_negative)
            .transpose()?,
        speculative: s.has("speculative"),
        scaling: s.has("scaling"),
        model_pointer: opt_string(s.get("model_pointer"))?,
    })
}

fn build_model(b: Option<&Block>) -> R<Option<SingleModel>> {
    let Some(b) = b else { return Ok(None) };
    let s = Scope::of(&b.nodes);
    let single = s.get("single").ok_or_else(|| {
        DeckError::new(
            DeckErrorKind::MissingKeyword,
            b.line,
            "model",
            "the model block must say `single` (the only model type the built-in fallback supports)",
        )
    })?;
    let c = Scope::of(&single.children);
    Ok(Some(SingleModel {
        id: opt_string(s.get("id_model"))?,
        interface_pointer: opt_string(c.get("interface_pointer"))?,
        variables_pointer: opt_string(s.get("variables_pointer"))?,
        responses_pointer: opt_string(s.get("responses_pointer"))?,
        hierarchical_tagging: s.has("hierarchical_tagging"),
    }))
}

fn build_variables(b: &Block) -> R<ContinuousDesign> {
    let s = Scope::of(&b.nodes);
    let cdv = s.get("continuous_design").ok_or_else(|| {
        DeckError::new(
            DeckErrorKind::MissingKeyword,
            b.line,
            "variables",
            "the variables block needs `continuous_design N`",
        )
    })?;
    let n = count(cdv, 1)?;
    let what = format!("`{} {n}` (line {})", cdv.spelled, cdv.line);
    let c = Scope::of(&cdv.children);
    // Length checks first, in deck order, so the first wrong list is named.
    let mut lists: Vec<&Node> = [
        "initial_point",
        "lower_bounds",
        "upper_bounds",
        "descriptors",
    ]
    .iter()
    .filter_map(|k| c.get(k))
    .collect();
    lists.sort_by_key(|n| n.line);
    for l in lists {
        let len = match &l.value {
            Value::Reals(v) => v.len(),
            Value::Strs(v) => v.len(),
            _ => return Err(internal(l)),
        };
        exact_len(l, &vec![(); len], n, &what)?;
    }

    let lower = match c.get("lower_bounds") {
        None => vec![f64::NEG_INFINITY; n],
        Some(l) => {
            let v = exact_len(l, reals(l)?, n, &what)?;
            if let Some(i) = v.iter().position(|x| *x == f64::INFINITY) {
                return Err(err(
                    DeckErrorKind::Bounds,
                    l,
                    format!("lower bound of variable {} is +inf", i + 1),
                ));
            }
            v.to_vec()
        }
    };
    let upper = match c.get("upper_bounds") {
        None => vec![f64::INFINITY; n],
        Some(u) => {
            let v = exact_len(u, reals(u)?, n, &what)?;
            if let Some(i) = v.iter().position(|x| *x == f64::NEG_INFINITY) {
                return Err(err(
                    DeckErrorKind::Bounds,
                    u,
                    format!("upper bound of variable {} is -inf", i + 1),
                ));
            }
            v.to_vec()
        }
    };
    let descriptors = match c.get("descriptors") {
        None => (1..=n).map(|i| format!("cdv_{i}")).collect(),
        Some(d) => {
            let v = exact_len(d, strs(d)?, n, &what)?;
            check_descriptors(d, v, "variable")?;
            v.to_vec()
        }
    };
    let label = |i: usize| descriptors.get(i).cloned().unwrap_or_default();
    for i in 0..n {
        let (l, u) = (lower.get(i).copied(), upper.get(i).copied());
        if let (Some(l), Some(u)) = (l, u) {
            if l > u {
                let at = c
                    .get("upper_bounds")
                    .or(c.get("lower_bounds"))
                    .unwrap_or(cdv);
                return Err(err(
                    DeckErrorKind::Bounds,
                    at,
                    format!(
                        "lower bound {l} exceeds upper bound {u} for variable {} (`{}`)",
                        i + 1,
                        label(i)
                    ),
                ));
            }
        }
    }
    let initial_point = match c.get("initial_point") {
        None => lower
            .iter()
            .zip(&upper)
            // Vgen_ContinuousDes: start at 0, repaired into the bounds.
            .map(|(&l, &u)| {
                if l > 0.0 {
                    l
                } else if u < 0.0 {
                    u
                } else {
                    0.0
                }
            })
            .collect(),
        Some(p) => {
            let v = exact_len(p, reals(p)?, n, &what)?;
            for (i, x) in v.iter().enumerate() {
                if !x.is_finite() {
                    return Err(err(
                        DeckErrorKind::BadValue,
                        p,
                        format!(
                            "initial point of variable {} (`{}`) must be finite",
                            i + 1,
                            label(i)
                        ),
                    ));
                }
                let (l, u) = (
                    lower.get(i).copied().unwrap_or(f64::NEG_INFINITY),
                    upper.get(i).copied().unwrap_or(f64::INFINITY),
                );
                if *x < l || *x > u {
                    return Err(err(
                        DeckErrorKind::Bounds,
                        p,
                        format!(
                            "initial point {x} of variable {} (`{}`) is outside its bounds [{l}, {u}]",
                            i + 1,
                            label(i)
                        ),
                    ));
                }
            }
            v.to_vec()
        }
    };
    let scale_types = match c.get("scale_types") {
        None => Vec::new(),
        Some(t) => {
            let v = len1(t, strs(t)?, n, "variable")?;
            v.iter()
                .map(|s| match s.to_ascii_lowercase().as_str() {
                    "none" => Ok(ScaleType::None),
                    "value" => Ok(ScaleType::Value),
                    "auto" => Ok(ScaleType::Auto),
                    "log" => Ok(ScaleType::Log),
                    other => Err(err(
                        DeckErrorKind::BadValue,
                        t,
                        format!("'{other}' is not a scale type; allowed: 'none', 'value', 'auto', 'log'"),
                    )),
                })
                .collect::<R<Vec<_>>>()?
        }
    };
    let scales = match c.get("scales") {
        None => Vec::new(),
        Some(sc) => {
            let v = len1(sc, reals(sc)?, n, "variable")?;
            if let Some(bad) = v.iter().find(|x| !x.is_finite() || **x == 0.0) {
                return Err(err(
                    DeckErrorKind::BadValue,
                    sc,
                    format!("scales must be finite and nonzero, found {bad}"),
                ));
            }
            v
        }
    };
    Ok(ContinuousDesign {
        id: opt_string(s.get("id_variables"))?,
        initial_point,
        lower_bounds: lower,
        upper_bounds: upper,
        descriptors,
        scale_types,
        scales,
    })
}

fn data_format(file: &Node) -> R<DataFileFormat> {
    let c = Scope::of(&file.children);
    Ok(
        match c.one_of(&["custom_annotated", "annotated", "freeform"])? {
            None => DataFileFormat::ANNOTATED,
            Some(f) => match f.spec.name {
                "annotated" => DataFileFormat::ANNOTATED,
                "freeform" => DataFileFormat::FREEFORM,
                _ => {
                    let cc = Scope::of(&f.children);
                    DataFileFormat {
                        header: cc.has("header"),
                        exp_id: cc.has("exp_id"),
                    }
                }
            },
        },
    )
}

fn calibration_data(s: &Scope<'_>, b: &Block, n_terms: usize) -> R<Option<CalibrationDataSpec>> {
    const SUBS: [&str; 3] = [
        "num_experiments",
        "num_config_variables",
        "experiment_variance_type",
    ];
    let Some(src) = s.one_of(&["calibration_data_file", "calibration_data"])? else {
        if let Some(stray) = SUBS.iter().find_map(|k| s.get(k)) {
            return Err(err(
                DeckErrorKind::Misplaced,
                stray,
                "given without `calibration_data_file` (or a `calibration_data` block)",
            ));
        }
        return Ok(None);
    };
    let (file_node, sub) = if src.spec.name == "calibration_data" {
        if let Some(stray) = SUBS.iter().find_map(|k| s.get(k)) {
            return Err(err(
                DeckErrorKind::Misplaced,
                stray,
                format!(
                    "belongs inside the `calibration_data` block (line {}), before `scalar_data_file`",
                    src.line
                ),
            ));
        }
        let c = Scope::of(&src.children);
        let f = c.get("scalar_data_file").ok_or_else(|| {
            err(
                DeckErrorKind::MissingKeyword,
                src,
                "needs `scalar_data_file 'name'` (field data is not supported)",
            )
        })?;
        (f, Scope::of(&src.children))
    } else {
        (src, Scope::of(&b.nodes))
    };
    let num_experiments = match sub.get("num_experiments") {
        None => 1,
        Some(e) => count(e, 1)?,
    };
    if let Some(cv) = sub.get("num_config_variables") {
        if int(cv)? != 0 {
            return Err(err(
                DeckErrorKind::Unsupported,
                cv,
                "configuration variables need state variables, which the built-in fallback does not support",
            ));
        }
    }
    let variance_types = match sub.get("experiment_variance_type") {
        None => Vec::new(),
        Some(v) => len1(v, strs(v)?, n_terms, "calibration term")?
            .iter()
            .map(|t| match t.as_str() {
                "none" => Ok(VarianceType::None),
                "scalar" => Ok(VarianceType::Scalar),
                "diagonal" | "matrix" => Err(err(
                    DeckErrorKind::Unsupported,
                    v,
                    format!("'{t}' applies to field responses only; scalar terms allow 'none' or 'scalar'"),
                )),
                other => Err(err(
                    DeckErrorKind::BadValue,
                    v,
                    format!("'{other}' is not a variance type; allowed: 'none', 'scalar'"),
                )),
            })
            .collect::<R<Vec<_>>>()?,
    };
    Ok(Some(CalibrationDataSpec {
        line: file_node.line,
        file: nonempty_string(file_node)?,
        format: data_format(file_node)?,
        num_experiments,
        variance_types,
    }))
}

fn build_responses(b: &Block, n_vars: usize) -> R<CalibrationResponses> {
    let s = Scope::of(&b.nodes);
    let ct = s
        .one_of(&[
            "calibration_terms",
            "response_functions",
            "objective_functions",
        ])?
        .ok_or_else(|| {
            DeckError::new(
                DeckErrorKind::MissingKeyword,
                b.line,
                "responses",
                "the responses block needs `calibration_terms N` (NL2SOL fits least-squares \
                 terms), or `response_functions N` for a parameter study",
            )
        })?;
    let kind = match ct.spec.name {
        "response_functions" => ResponseKind::ResponseFunctions,
        "objective_functions" => ResponseKind::ObjectiveFunctions,
        _ => ResponseKind::CalibrationTerms,
    };
    if kind != ResponseKind::CalibrationTerms {
        let calibration_only = [
            "weights",
            "primary_scales",
            "calibration_data",
            "calibration_data_file",
            "scalar_calibration_terms",
        ];
        if let Some(k) = calibration_only.iter().find_map(|k| s.get(k)) {
            return Err(err(
                DeckErrorKind::Conflict,
                k,
                format!(
                    "belongs to `calibration_terms`, not `{}` (line {})",
                    ct.spelled, ct.line
                ),
            ));
        }
    }
    let n = count(ct, 1)?;
    let what = format!("`{} {n}` (line {})", ct.spelled, ct.line);
    if let Some(sc) = s.get("scalar_calibration_terms") {
        let v = int(sc)?;
        if v != n as i64 {
            return Err(err(
                DeckErrorKind::CountMismatch,
                sc,
                format!("is {v}, but all {n} calibration terms must be scalar (field terms are not supported)"),
            ));
        }
    }
    let descriptors = match s.get("descriptors") {
        None => {
            let stem = match kind {
                ResponseKind::CalibrationTerms => "least_sq_term",
                ResponseKind::ResponseFunctions => "response_fn",
                ResponseKind::ObjectiveFunctions => "obj_fn",
            };
            (1..=n).map(|i| format!("{stem}_{i}")).collect()
        }
        Some(d) => {
            let v = exact_len(d, strs(d)?, n, &what)?;
            check_descriptors(d, v, "response")?;
            v.to_vec()
        }
    };
    let weights = match s.get("weights") {
        None => None,
        Some(w) => {
            let v = exact_len(w, reals(w)?, n, &what)?;
            if let Some(bad) = v.iter().find(|x| !x.is_finite() || **x < 0.0) {
                return Err(err(
                    DeckErrorKind::BadValue,
                    w,
                    format!("weights must be finite and >= 0, found {bad}"),
                ));
            }
            Some(v.to_vec())
        }
    };
    let primary_scales = match s.get("primary_scales") {
        None => None,
        Some(p) => {
            let v = len1(p, reals(p)?, n, "calibration term")?;
            if let Some(bad) = v.iter().find(|x| !x.is_finite() || **x == 0.0) {
                return Err(err(
                    DeckErrorKind::BadValue,
                    p,
                    format!("primary_scales must be finite and nonzero, found {bad}"),
                ));
            }
            Some(v)
        }
    };
    let calibration_data = calibration_data(&s, b, n)?;

    let gradients = match s.one_of(&[
        "analytic_gradients",
        "numerical_gradients",
        "no_gradients",
    ])? {
        None => {
            return Err(DeckError::new(
                DeckErrorKind::MissingKeyword,
                b.line,
                "responses",
                "needs a gradient specification: `numerical_gradients` or `analytic_gradients` \
                 (`no_gradients` for a parameter study)",
            ))
        }
        Some(g) if g.spec.name == "no_gradients" => Gradients::None,
        Some(g) if g.spec.name == "analytic_gradients" => Gradients::Analytic,
        Some(g) => {
            let c = Scope::of(&g.children);
            let src = c.one_of(&["dakota", "vendor"])?;
            if let (Some(ms), None) = (c.get("method_source"), src) {
                return Err(err(
                    DeckErrorKind::MissingKeyword,
                    ms,
                    "must be followed by `dakota` or `vendor`",
                ));
            }
            let interval = c.one_of(&["forward", "central"])?;
            if let (Some(it), None) = (c.get("interval_type"), interval) {
                return Err(err(
                    DeckErrorKind::MissingKeyword,
                    it,
                    "must be followed by `forward` or `central`",
                ));
            }
            let (source, step_type) = match src {
                Some(v) if v.spec.name == "vendor" => {
                    (GradientSource::Vendor, FdStepType::Relative)
                }
                other => {
                    let (ignore_bounds, step_type) = match other {
                        None => (false, FdStepType::Relative),
                        Some(d) => {
                            let dc = Scope::of(&d.children);
                            let st = match dc.one_of(&["relative", "absolute", "bounds"])? {
                                Some(t) if t.spec.name == "absolute" => FdStepType::Absolute,
                                Some(t) if t.spec.name == "bounds" => FdStepType::Bounds,
                                _ => FdStepType::Relative,
                            };
                            (dc.has("ignore_bounds"), st)
                        }
                    };
                    (GradientSource::Dakota { ignore_bounds }, step_type)
                }
            };
            let step_size = match c.get("fd_step_size") {
                None => vec![0.001],
                Some(f) => {
                    let v = reals(f)?;
                    if v.len() != 1 && v.len() != n_vars {
                        return Err(err(
                            DeckErrorKind::CountMismatch,
                            f,
                            format!(
                                "{} value(s) given; expected 1 (applied to all) or {n_vars} (one per variable)",
                                v.len()
                            ),
                        ));
                    }
                    if v.len() > 1 && source == GradientSource::Vendor {
                        return Err(err(
                            DeckErrorKind::Conflict,
                            f,
                            "a list of step sizes is only valid with `method_source dakota`",
                        ));
                    }
                    if let Some(bad) = v.iter().find(|x| !x.is_finite() || **x <= 0.0) {
                        return Err(err(
                            DeckErrorKind::BadValue,
                            f,
                            format!("step sizes must be finite and > 0, found {bad}"),
                        ));
                    }
                    v.to_vec()
                }
            };
            Gradients::Numerical(NumericalGradients {
                source,
                interval: match interval {
                    Some(i) if i.spec.name == "central" => IntervalType::Central,
                    _ => IntervalType::Forward,
                },
                step_type,
                step_size,
            })
        }
    };
    if !s.has("no_hessians") {
        return Err(DeckError::new(
            DeckErrorKind::MissingKeyword,
            b.line,
            "responses",
            "needs `no_hessians` (NL2SOL builds its own Hessian approximation)",
        ));
    }
    Ok(CalibrationResponses {
        id: opt_string(s.get("id_responses"))?,
        calibration_terms: n,
        kind,
        descriptors,
        weights,
        primary_scales,
        calibration_data,
        gradients,
    })
}

fn build_interface(b: &Block, n_terms: usize, warnings: &mut Vec<DeckWarning>) -> R<Interface> {
    let s = Scope::of(&b.nodes);
    let drivers_node = s.get("analysis_drivers").ok_or_else(|| {
        DeckError::new(
            DeckErrorKind::MissingKeyword,
            b.line,
            "interface",
            "the interface block needs `analysis_drivers 'command'`",
        )
    })?;
    let analysis_drivers = strs(drivers_node)?.to_vec();
    if analysis_drivers.iter().any(|d| d.trim().is_empty()) {
        return Err(err(
            DeckErrorKind::BadValue,
            drivers_node,
            "an analysis driver must not be an empty string",
        ));
    }
    let analysis_components = match s.get("analysis_components") {
        None => Vec::new(),
        Some(ac) => {
            let v = strs(ac)?.to_vec();
            // Dakota 6.24's message (docs/dakota-protocol.md §5).
            if v.len() % analysis_drivers.len().max(1) != 0 {
                return Err(err(
                    DeckErrorKind::CountMismatch,
                    ac,
                    format!(
                        "number of analysis_components must be evenly divisible by number of \
                         analysis_drivers: {} components for {} drivers",
                        v.len(),
                        analysis_drivers.len()
                    ),
                ));
            }
            v
        }
    };
    if !s.has("fork") {
        warnings.push(DeckWarning {
            line: b.line,
            keyword: "interface".into(),
            message: "no interface type given; assuming `fork`".into(),
        });
    }

    let legacy_aprepro = s.get("aprepro");
    let parameters_format = match s.get("parameters_format") {
        None => {
            if legacy_aprepro.is_some() {
                ParamsFormat::Aprepro
            } else {
                ParamsFormat::Standard
            }
        }
        Some(pf) => {
            let c = Scope::of(&pf.children);
            let f = c.one_of(&["standard", "aprepro", "json"])?.ok_or_else(|| {
                err(
                    DeckErrorKind::MissingKeyword,
                    pf,
                    "must be followed by `standard`, `aprepro` or `json`",
                )
            })?;
            let fmt = match f.spec.name {
                "aprepro" => ParamsFormat::Aprepro,
                "json" => ParamsFormat::Json,
                _ => ParamsFormat::Standard,
            };
            if let Some(l) = legacy_aprepro {
                if fmt != ParamsFormat::Aprepro {
                    return Err(err(
                        DeckErrorKind::Conflict,
                        l,
                        format!(
                            "conflicts with `parameters_format {}` (line {})",
                            f.spelled, f.line
                        ),
                    ));
                }
            }
            fmt
        }
    };
    let legacy_labeled = s.get("labeled");
    let results_format = match s.get("results_format") {
        None if legacy_labeled.is_some() => ResultsFormat::StandardLabeled,
        None => ResultsFormat::Standard,
        Some(rf) => {
            let c = Scope::of(&rf.children);
            let f = c.one_of(&["standard", "json"])?.ok_or_else(|| {
                err(
                    DeckErrorKind::MissingKeyword,
                    rf,
                    "must be followed by `standard [labeled]` or `json`",
                )
            })?;
            if f.spec.name == "json" {
                if let Some(l) = legacy_labeled {
                    return Err(err(
                        DeckErrorKind::Conflict,
                        l,
                        format!("conflicts with `results_format json` (line {})", f.line),
                    ));
                }
                ResultsFormat::Json
            } else if Scope::of(&f.children).has("labeled") || legacy_labeled.is_some() {
                ResultsFormat::StandardLabeled
            } else {
                ResultsFormat::Standard
            }
        }
    };
    let work_directory = match s.get("work_directory") {
        None => None,
        Some(w) => {
            let c = Scope::of(&w.children);
            let list = |name: &str| -> R<Vec<String>> {
                c.get(name)
                    .map(|n| strs(n).map(|v| v.to_vec()))
                    .transpose()
                    .map(Option::unwrap_or_default)
            };
            Some(WorkDirectory {
                named: opt_string(c.get("named"))?,
                directory_tag: c.has("directory_tag"),
                directory_save: c.has("directory_save"),
                link_files: list("link_files")?,
                copy_files: list("copy_files")?,
                replace: c.has("replace"),
            })
        }
    };
    let failure_capture = match s.get("failure_capture") {
        None => FailureCapture::Abort,
        Some(fc) => {
            let c = Scope::of(&fc.children);
            let m = c
                .one_of(&["abort", "retry", "recover", "continuation"])?
                .ok_or_else(|| {
                    err(
                        DeckErrorKind::MissingKeyword,
                        fc,
                        "must be followed by `abort`, `retry N`, `recover v1 v2 ...` or `continuation`",
                    )
                })?;
            match m.spec.name {
                "retry" => {
                    let v = non_negative(m)?;
                    FailureCapture::Retry(u32::try_from(v).map_err(|_| {
                        err(
                            DeckErrorKind::BadValue,
                            m,
                            format!("{v} retries is too many"),
                        )
                    })?)
                }
                "recover" => {
                    let v = reals(m)?;
                    if v.len() != n_terms {
                        return Err(err(
                            DeckErrorKind::CountMismatch,
                            m,
                            format!(
                                "length of recovery function values specification must equal the total number of functions: {} given, {n_terms} calibration terms",
                                v.len()
                            ),
                        ));
                    }
                    if let Some(bad) = v.iter().find(|x| !x.is_finite()) {
                        return Err(err(
                            DeckErrorKind::BadValue,
                            m,
                            format!("recovery values must be finite, found {bad}"),
                        ));
                    }
                    FailureCapture::Recover(v.to_vec())
                }
                "continuation" => FailureCapture::Continuation,
                _ => FailureCapture::Abort,
            }
        }
    };
    let deactivate = match s.get("deactivate") {
        None => Deactivate::default(),
        Some(d) => {
            if d.children.is_empty() {
                return Err(err(
                    DeckErrorKind::MissingKeyword,
                    d,
                    "must be followed by active_set_vector, evaluation_cache, strict_cache_equality or restart_file",
                ));
            }
            let c = Scope::of(&d.children);
            let strict = c.get("strict_cache_equality");
            let cache_tolerance =
                match strict.and_then(|n| Scope::of(&n.children).get("cache_tolerance")) {
                    None => None,
                    Some(t) => {
                        let v = finite(t)?;
                        if v < 0.0 {
                            return Err(err(DeckErrorKind::BadValue, t, "must be >= 0"));
                        }
                        Some(v)
                    }
                };
            Deactivate {
                active_set_vector: c.has("active_set_vector"),
                evaluation_cache: c.has("evaluation_cache"),
                strict_cache_equality: strict.is_some(),
                cache_tolerance,
                restart_file: c.has("restart_file"),
            }
        }
    };
    let concurrency = match s.one_of(&["batch", "asynchronous"])? {
        None => Concurrency::Synchronous,
        Some(c) if c.spec.name == "batch" => Concurrency::Batch {
            size: Scope::of(&c.children)
                .get("size")
                .map(|n| count(n, 1))
                .transpose()?,
        },
        Some(c) => Concurrency::Asynchronous {
            evaluation_concurrency: Scope::of(&c.children)
                .get("evaluation_concurrency")
                .map(|n| count(n, 1))
                .transpose()?,
        },
    };
    if let (Concurrency::Batch { .. }, FailureCapture::Retry(_)) = (&concurrency, &failure_capture)
    {
        let at = s.get("failure_capture").unwrap_or(drivers_node);
        return Err(err(
            DeckErrorKind::Conflict,
            at,
            "failure_capture mode 'retry' disallowed in 'batch' mode (Dakota 6.24)",
        ));
    }
    let iface = Interface {
        id: opt_string(s.get("id_interface"))?,
        analysis_drivers,
        analysis_components,
        parameters_file: opt_string(s.get("parameters_file"))?,
        results_file: opt_string(s.get("results_file"))?,
        file_tag: s.has("file_tag"),
        file_save: s.has("file_save"),
        parameters_format,
        results_format,
        work_directory,
        allow_existing_results: s.has("allow_existing_results"),
        failure_capture,
        deactivate,
        concurrency,
    };
    if iface.auto_file_tag() {
        let at = s.get("asynchronous").unwrap_or(drivers_node);
        warnings.push(DeckWarning {
            line: at.line,
            keyword: at.spelled.clone(),
            message: "Concurrent local evaluations with named parameters_file or results_file require file_tag; enabling file_tag (as Dakota does)".into(),
        });
    }
    Ok(iface)
}

/// NL2SOL needs calibration terms and gradients; the built-in parameter studies ask for
/// values only.
fn check_method_responses(
    study: Option<&ParameterStudy>,
    responses_b: &Block,
    r: &CalibrationResponses,
) -> R<()> {
    let node = |names: &[&str]| -> Option<&Node> {
        responses_b
            .nodes
            .iter()
            .find(|n| names.contains(&n.spec.name))
    };
    let at = |names: &[&str], message: String| -> DeckError {
        match node(names) {
            Some(n) => err(DeckErrorKind::Unsupported, n, message),
            None => DeckError::new(
                DeckErrorKind::Unsupported,
                responses_b.line,
                "responses",
                message,
            ),
        }
    };
    match study {
        None => {
            if r.kind != ResponseKind::CalibrationTerms {
                return Err(at(
                    &["response_functions", "objective_functions"],
                    "NL2SOL minimises a sum of squares: declare `calibration_terms` instead".into(),
                ));
            }
            if r.gradients == Gradients::None {
                return Err(at(
                    &["no_gradients"],
                    "NL2SOL needs gradients: use `numerical_gradients` or `analytic_gradients`"
                        .into(),
                ));
            }
        }
        Some(p) => {
            if r.gradients != Gradients::None {
                return Err(at(
                    &["analytic_gradients", "numerical_gradients"],
                    format!(
                        "the built-in `{}` asks the driver for values only: use `no_gradients`",
                        p.name()
                    ),
                ));
            }
            if r.calibration_data.is_some() {
                return Err(at(
                    &["calibration_data_file", "calibration_data"],
                    format!(
                        "calibration data is used by `nl2sol`, not by the built-in `{}`",
                        p.name()
                    ),
                ));
            }
        }
    }
    Ok(())
}

fn find_node<'a>(b: Option<&'a Block>, path: &[&str]) -> Option<&'a Node> {
    let mut nodes: &'a [Node] = &b?.nodes;
    let mut found = None;
    for name in path {
        let n = nodes.iter().find(|n| n.spec.name == *name)?;
        nodes = &n.children;
        found = Some(n);
    }
    found
}

fn check_pointer(
    pointer: Option<&str>,
    at: Option<&Node>,
    target: Option<&str>,
    target_block: &str,
    target_id_kw: &str,
) -> R<()> {
    let (Some(p), Some(at)) = (pointer, at) else {
        return Ok(());
    };
    if target == Some(p) {
        return Ok(());
    }
    let why = match target {
        Some(t) => format!("the `{target_block}` block's {target_id_kw} is '{t}'"),
        None => format!("no `{target_block}` block has `{target_id_kw}` '{p}'"),
    };
    Err(err(
        DeckErrorKind::Pointer,
        at,
        format!("'{p}' names no {target_block}: {why}"),
    ))
}

/// Assemble and validate the whole deck.
pub(crate) fn build_deck(blocks: &[Block], mut warnings: Vec<DeckWarning>) -> R<CalibrationDeck> {
    let mut by_name: BTreeMap<&'static str, &Block> = BTreeMap::new();
    for b in blocks {
        if let Some(first) = by_name.get(b.spec.name) {
            let what = if b.spec.name == "method" {
                "two methods: the built-in fallback runs exactly one `nl2sol` method".to_string()
            } else {
                format!(
                    "the built-in fallback supports a single `{}` block",
                    b.spec.name
                )
            };
            return Err(DeckError::new(
                DeckErrorKind::Duplicate,
                b.line,
                b.spec.name,
                format!(
                    "second `{}` block (first on line {}); {what}",
                    b.spec.name, first.line
                ),
            ));
        }
        by_name.insert(b.spec.name, b);
    }
    let required = |name: &'static str| -> R<&Block> {
        by_name.get(name).copied().ok_or_else(|| {
            DeckError::new(
                DeckErrorKind::MissingBlock,
                0,
                name,
                format!("no `{name}` block: a calibration deck needs method, variables, interface and responses blocks"),
            )
        })
    };
    let method_b = required("method")?;
    let variables_b = required("variables")?;
    let interface_b = required("interface")?;
    let responses_b = required("responses")?;
    let env_b = by_name.get("environment").copied();
    let model_b = by_name.get("model").copied();

    let environment = build_environment(env_b, &mut warnings)?;
    let method = build_method(method_b, &mut warnings)?;
    let model = build_model(model_b)?;
    let variables = build_variables(variables_b)?;
    let responses = build_responses(responses_b, variables.len())?;
    let interface = build_interface(interface_b, responses.calibration_terms, &mut warnings)?;
    let study = build_study(method_b, &variables)?;
    check_method_responses(study.as_ref(), responses_b, &responses)?;

    check_pointer(
        environment.top_method_pointer.as_deref(),
        find_node(env_b, &["top_method_pointer"]),
        method.id.as_deref(),
        "method",
        "id_method",
    )?;
    check_pointer(
        method.model_pointer.as_deref(),
        find_node(Some(method_b), &["model_pointer"]),
        model.as_ref().and_then(|m| m.id.as_deref()),
        "model",
        "id_model",
    )?;
    if let Some(m) = &model {
        check_pointer(
            m.interface_pointer.as_deref(),
            find_node(model_b, &["single", "interface_pointer"]),
            interface.id.as_deref(),
            "interface",
            "id_interface",
        )?;
        check_pointer(
            m.variables_pointer.as_deref(),
            find_node(model_b, &["variables_pointer"]),
            variables.id.as_deref(),
            "variables",
            "id_variables",
        )?;
        check_pointer(
            m.responses_pointer.as_deref(),
            find_node(model_b, &["responses_pointer"]),
            responses.id.as_deref(),
            "responses",
            "id_responses",
        )?;
    }
    warnings.sort_by_key(|w| w.line);
    Ok(CalibrationDeck {
        environment,
        method,
        study,
        model,
        variables,
        interface,
        responses,
        warnings,
    })
}
