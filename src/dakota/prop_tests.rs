//! Property tests: writer → parser round trips for all three parameters
//! formats and all three results formats, and fuzzing of both parsers with
//! arbitrary and structured input (they must never panic).

use proptest::collection::vec;
use proptest::prelude::*;

use super::params::*;
use super::results::*;

/// A Dakota-legal descriptor (§2.5): non-empty, no white space, not a
/// number, may contain `:=,{}#"[]` and non-ASCII.
fn descriptor() -> impl Strategy<Value = String> {
    "[a-zA-Z0-9_:=,{}#\"\\[\\]()./\\\\+\\-üñï]{1,10}".prop_filter("not a number", |s| {
        s.parse::<f64>().is_err() && s.parse::<i64>().is_err()
    })
}

/// A string variable value: may contain spaces inside, but no leading or
/// trailing white space and not number-like (the standard format has no
/// types, see the params module docs).
fn string_value() -> impl Strategy<Value = String> {
    "[a-zA-Z#{\\[ü][a-zA-Z0-9 _=:{}#\"ü,.\\-]{0,10}[a-zA-Z}\\]]"
        .prop_filter("not a number", |s| s.parse::<f64>().is_err())
}

fn finite() -> impl Strategy<Value = f64> {
    any::<f64>().prop_filter("finite", |x| x.is_finite())
}

fn var_value() -> impl Strategy<Value = VarValue> {
    prop_oneof![
        finite().prop_map(VarValue::Real),
        any::<i64>().prop_map(VarValue::Integer),
        string_value().prop_map(VarValue::Str),
    ]
}

fn unique_labels(n: std::ops::Range<usize>) -> impl Strategy<Value = Vec<String>> {
    vec(descriptor(), n).prop_map(|mut v| {
        let mut seen = std::collections::BTreeSet::new();
        v.retain(|s| seen.insert(s.clone()));
        v
    })
}

prop_compose! {
    fn evaluation()(
        vars in vec((descriptor(), var_value()), 1..6),
        fns in vec((descriptor(), 0u8..=7), 1..4),
        dvv_mask in vec(any::<bool>(), 6),
        acs in vec((string_value(), "[a-zA-Z0-9_.\\-/]{1,8}"), 0..3),
        eval_id in "[1-9][0-9]{0,3}(:[1-9][0-9]{0,3}){0,2}",
        metadata in vec(descriptor(), 0..3),
    ) -> Evaluation {
        let variables: Vec<Variable> = vars
            .into_iter()
            .map(|(label, value)| Variable { label, value })
            .collect();
        let derivative_variables = variables
            .iter()
            .enumerate()
            .filter(|(i, _)| dvv_mask.get(*i).copied().unwrap_or(false))
            .map(|(i, v)| DerivativeVariable { id: i + 1, descriptor: Some(v.label.clone()) })
            .collect();
        Evaluation {
            format: ParamsFormat::Standard,
            eval_id,
            variables,
            functions: fns.into_iter().map(|(label, asv)| FunctionRequest { label, asv }).collect(),
            derivative_variables,
            analysis_components: acs
                .into_iter()
                .map(|(component, driver)| AnalysisComponent { component, driver })
                .collect(),
            metadata,
        }
    }
}

/// Equality up to the writer's precision: `%.15e` keeps 16 significant
/// digits, a relative error below 5e-16 before the final rounding to binary;
/// 1e-15 bounds it.  `exact` for JSON (shortest round-trip doubles).
fn same(a: &Evaluation, b: &Evaluation, exact: bool) -> Result<(), TestCaseError> {
    prop_assert_eq!(&a.eval_id, &b.eval_id);
    prop_assert_eq!(a.variables.len(), b.variables.len());
    for (x, y) in a.variables.iter().zip(&b.variables) {
        prop_assert_eq!(&x.label, &y.label);
        match (&x.value, &y.value) {
            (VarValue::Real(p), VarValue::Real(q)) => {
                if exact {
                    prop_assert_eq!(p, q);
                } else {
                    prop_assert!(p == q || (p - q).abs() <= 1e-15 * q.abs(), "{} vs {}", p, q);
                }
            }
            (p, q) => prop_assert_eq!(p, q),
        }
    }
    prop_assert_eq!(&a.functions, &b.functions);
    let ids = |e: &Evaluation| {
        e.derivative_variables
            .iter()
            .map(|d| d.id)
            .collect::<Vec<_>>()
    };
    prop_assert_eq!(ids(a), ids(b));
    for k in 0..a.derivative_variables.len() {
        prop_assert_eq!(a.dvv_descriptor(k), b.dvv_descriptor(k));
    }
    prop_assert_eq!(&a.analysis_components, &b.analysis_components);
    prop_assert_eq!(&a.metadata, &b.metadata);
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn standard_round_trip(e in evaluation()) {
        let text = write_standard(&e);
        let back = parse_parameters(&text).map_err(|err| TestCaseError::fail(format!("{err}\n{text}")))?;
        prop_assert_eq!(back.len(), 1);
        prop_assert_eq!(back[0].format, ParamsFormat::Standard);
        same(&back[0], &e, false)?;
        // Writing again is a fixed point.
        prop_assert_eq!(write_standard(&back[0]), text);
    }

    #[test]
    fn aprepro_round_trip(e in evaluation()) {
        let text = write_aprepro(&e);
        let back = parse_parameters(&text).map_err(|err| TestCaseError::fail(format!("{err}\n{text}")))?;
        prop_assert_eq!(back.len(), 1);
        prop_assert_eq!(back[0].format, ParamsFormat::Aprepro);
        same(&back[0], &e, false)?;
    }

    #[test]
    fn json_round_trip(e in evaluation()) {
        let text = write_json(&e);
        let back = parse_parameters(&text).map_err(|err| TestCaseError::fail(format!("{err}\n{text}")))?;
        prop_assert_eq!(back.len(), 1);
        same(&back[0], &e, true)?;
    }

    #[test]
    fn batch_round_trip(evals in vec(evaluation(), 1..4)) {
        for format in [ParamsFormat::Standard, ParamsFormat::Aprepro, ParamsFormat::Json] {
            let text = write_parameters(&evals, format);
            let back = parse_parameters(&text).map_err(|err| TestCaseError::fail(format!("{err}\n{text}")))?;
            prop_assert_eq!(back.len(), evals.len());
            for (b, e) in back.iter().zip(&evals) {
                same(b, e, format == ParamsFormat::Json)?;
            }
        }
    }
}

/// Normal doubles and zero; subnormals and non-finite values (which the
/// writer flushes or rejects) become DBL_MIN, the boundary Dakota accepts (s20h).
fn normal_or_zero() -> impl Strategy<Value = f64> {
    any::<f64>().prop_map(|x| {
        if x.is_normal() || x == 0.0 {
            x
        } else {
            f64::MIN_POSITIVE
        }
    })
}

prop_compose! {
    fn responses()(
        labels in unique_labels(1..5),
        n_dvv in 0usize..4,
        seed in vec((0u8..=7, normal_or_zero(), vec(normal_or_zero(), 16)), 5),
        md_labels in unique_labels(0..3),
        md_values in vec(normal_or_zero(), 3),
    ) -> Responses {
        let labels: Vec<String> = labels.into_iter().filter(|l| !l.starts_with('[')).collect();
        let md_labels: Vec<String> = md_labels
            .into_iter()
            .filter(|l| !l.starts_with('[') && !labels.contains(l))
            .collect();
        let reqs: Vec<FunctionRequest> = labels
            .iter()
            .zip(&seed)
            .map(|(l, (asv, _, _))| FunctionRequest { label: l.clone(), asv: *asv })
            .collect();
        let mut r = Responses::new(&reqs, &md_labels, n_dvv);
        for (f, (_, value, pool)) in r.functions.iter_mut().zip(&seed) {
            f.value = Some(*value);
            f.gradient = Some(pool[..n_dvv].to_vec());
            // Symmetric, as Dakota stores Hessians (g04).
            let mut h = vec![vec![0.0; n_dvv]; n_dvv];
            for i in 0..n_dvv {
                for j in 0..=i {
                    h[i][j] = pool[4 + i * 3 + j];
                    h[j][i] = h[i][j];
                }
            }
            f.hessian = Some(h);
        }
        for (m, v) in r.metadata.iter_mut().zip(md_values) {
            m.value = Some(v);
        }
        r
    }
}

/// What a reader gives back: only the requested parts.
fn requested_only(r: &Responses) -> Responses {
    let mut out = r.clone();
    for f in &mut out.functions {
        if f.asv & 1 == 0 {
            f.value = None;
        }
        if f.asv & 2 == 0 {
            f.gradient = None;
        }
        if f.asv & 4 == 0 {
            f.hessian = None;
        }
    }
    out
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    /// Every format written is read back bit for bit by Dakota's rules
    /// (17 significant digits round-trip every double).
    #[test]
    fn results_round_trip(r in responses()) {
        let reqs: Vec<FunctionRequest> = r
            .functions
            .iter()
            .map(|f| FunctionRequest { label: f.label.clone(), asv: f.asv })
            .collect();
        let md: Vec<String> = r.metadata.iter().map(|m| m.label.clone()).collect();
        for format in [ResultsFormat::Standard, ResultsFormat::StandardLabeled, ResultsFormat::Json] {
            let text = write_results(&r, format).map_err(|e| TestCaseError::fail(e.to_string()))?;
            match read_results(&text, &reqs, &md, r.n_dvv, format) {
                Ok(ResultsOutcome::Values(back)) => prop_assert_eq!(back, requested_only(&r)),
                other => prop_assert!(false, "{:?}: {:?}\n{}", format, other, text),
            }
        }
    }
}

// ---- fuzzing: nothing may panic ----

fn requests() -> impl Strategy<Value = (Vec<FunctionRequest>, Vec<String>, usize)> {
    (
        vec((descriptor(), any::<u8>()), 0..4),
        vec(descriptor(), 0..3),
        0usize..4,
    )
        .prop_map(|(fns, md, n)| {
            (
                fns.into_iter()
                    .map(|(label, asv)| FunctionRequest { label, asv })
                    .collect(),
                md,
                n,
            )
        })
}

/// Token soup built from the pieces the readers care about.
fn token_soup() -> impl Strategy<Value = String> {
    let token = prop_oneof![
        Just("["),
        Just("]"),
        Just("[["),
        Just("]]"),
        Just("[0.1"),
        Just("0.2]"),
        Just("1.5"),
        Just("nan"),
        Just("-inf"),
        Just("1e999"),
        Just("1e-310"),
        Just("FAIL"),
        Just("fa"),
        Just("#"),
        Just(","),
        Just("response_fn_1"),
        Just("response_fn_2"),
        Just("cost"),
        Just("{"),
        Just("}"),
        Just("\"functions\":"),
        Just("="),
        Just("0x1p3"),
        Just("\u{0}"),
    ];
    let sep = prop_oneof![Just(" "), Just("\n"), Just(""), Just("\t"), Just("\r\n")];
    vec((token, sep), 0..40).prop_map(|v| v.into_iter().map(|(t, s)| format!("{t}{s}")).collect())
}

fn fixture_texts() -> Vec<String> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/dakota-params");
    let mut names: Vec<_> = std::fs::read_dir(dir)
        .map(|d| d.filter_map(|e| e.ok()).map(|e| e.path()).collect())
        .unwrap_or_default();
    names.sort();
    names
        .iter()
        .filter(|p| p.extension().is_none_or(|e| e != "md"))
        .filter_map(|p| std::fs::read_to_string(p).ok())
        .collect()
}

fn read_all_formats(text: &str, reqs: &(Vec<FunctionRequest>, Vec<String>, usize)) {
    for format in [
        ResultsFormat::Standard,
        ResultsFormat::StandardLabeled,
        ResultsFormat::Json,
    ] {
        let _ = read_results(text, &reqs.0, &reqs.1, reqs.2, format);
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, ..ProptestConfig::default() })]

    #[test]
    fn fuzz_arbitrary_text(s in any::<String>(), reqs in requests()) {
        let _ = parse_parameters(&s);
        read_all_formats(&s, &reqs);
    }

    #[test]
    fn fuzz_arbitrary_bytes(b in vec(any::<u8>(), 0..300), reqs in requests()) {
        let s = String::from_utf8_lossy(&b);
        let _ = parse_parameters(&s);
        read_all_formats(&s, &reqs);
    }

    #[test]
    fn fuzz_token_soup(s in token_soup(), reqs in requests()) {
        let _ = parse_parameters(&s);
        read_all_formats(&s, &reqs);
    }

    /// Fixtures with random edits reach deep into the parameter parsers.
    #[test]
    fn fuzz_mutated_fixtures(
        pick in any::<prop::sample::Index>(),
        edits in vec((any::<prop::sample::Index>(), 0usize..6, "[ -~\\n{}=:\"ü]{0,4}"), 1..4),
    ) {
        let texts = fixture_texts();
        prop_assume!(!texts.is_empty());
        let mut s: Vec<char> = texts[pick.index(texts.len())].chars().collect();
        for (at, del, ins) in edits {
            let at = at.index(s.len() + 1);
            let end = (at + del).min(s.len());
            s.splice(at..end, ins.chars());
        }
        let s: String = s.into_iter().collect();
        let _ = parse_parameters(&s);
    }
}
