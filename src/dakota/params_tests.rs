//! Parameters-file tests against the verbatim files Dakota 6.24 wrote
//! (`tests/data/dakota-params/`, INDEX.md) and the rules of docs/dakota-protocol.md §2.

use super::cnum::pad_left_bytes;
use super::params::*;

fn fixture_dir() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/dakota-params")
}

fn read_fixture(name: &str) -> String {
    let path = fixture_dir().join(name);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn parse_one(name: &str) -> Evaluation {
    let evals = parse_parameters(&read_fixture(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
    assert_eq!(evals.len(), 1, "{name}");
    evals.into_iter().next().unwrap()
}

fn labels(e: &Evaluation) -> Vec<&str> {
    e.variables.iter().map(|v| v.label.as_str()).collect()
}

fn asvs(e: &Evaluation) -> Vec<u8> {
    e.functions.iter().map(|f| f.asv).collect()
}

fn fn_labels(e: &Evaluation) -> Vec<&str> {
    e.functions.iter().map(|f| f.label.as_str()).collect()
}

fn dvv_ids(e: &Evaluation) -> Vec<usize> {
    e.derivative_variables.iter().map(|d| d.id).collect()
}

fn reals(e: &Evaluation) -> Vec<f64> {
    e.variables
        .iter()
        .filter_map(|v| v.value.as_f64())
        .collect()
}

fn fixture_names() -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(fixture_dir())
        .expect("fixture directory")
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n != "INDEX.md")
        .collect();
    names.sort();
    names
}

#[test]
fn every_fixture_parses_in_its_detected_format() {
    let names = fixture_names();
    // INDEX.md lists 36 files; guard against an empty or partial directory.
    assert_eq!(names.len(), 36);
    for name in &names {
        let text = read_fixture(name);
        let evals = parse_parameters(&text).unwrap_or_else(|e| panic!("{name}: {e}"));
        let want = if name.starts_with("json_") {
            ParamsFormat::Json
        } else if name.starts_with("aprepro_") {
            ParamsFormat::Aprepro
        } else {
            ParamsFormat::Standard
        };
        let n = if name.contains("batch_size3") { 3 } else { 1 };
        assert_eq!(evals.len(), n, "{name}");
        for e in &evals {
            assert_eq!(e.format, want, "{name}");
            assert!(!e.variables.is_empty(), "{name}");
            assert!(!e.functions.is_empty(), "{name}");
        }
    }
}

#[test]
fn nl2sol_eval1_standard() {
    let e = parse_one("standard_nl2sol_eval1_asv1.in");
    assert_eq!(labels(&e), ["x1", "x2"]);
    assert_eq!(e.variable("x1"), Some(&VarValue::Real(-1.2)));
    assert_eq!(e.real("x2"), Some(1.0));
    assert_eq!(fn_labels(&e), ["least_sq_term_1", "least_sq_term_2"]);
    assert_eq!(asvs(&e), [1, 1]);
    assert_eq!(dvv_ids(&e), [1, 2]);
    assert_eq!(e.dvv_descriptor(1), Some("x2"));
    assert!(e.analysis_components.is_empty());
    assert_eq!(e.eval_id, "1");
    assert!(e.metadata.is_empty());
    assert!(e.any_value() && !e.any_gradient() && !e.any_hessian());
}

#[test]
fn fd_and_vendor_points_keep_16_digits() {
    // -1.2012 and -1.1988 are written with 16 significant digits.
    assert_eq!(
        parse_one("standard_nl2sol_fd_eval2_asv1.in").real("x1"),
        Some(-1.2012)
    );
    assert_eq!(
        parse_one("standard_nl2sol_vendor_fd_asv1.in").real("x1"),
        Some(-1.1988)
    );
    let e = parse_one("standard_newton_fdgrad_asv4.in");
    assert_eq!(e.real("x1"), Some(1.000599934416676));
    assert_eq!(e.real("x2"), Some(9.995000000148313e-01));
    assert_eq!(e.eval_id, "7");
}

#[test]
fn asv_codes_as_sent() {
    // docs/dakota-protocol.md §2.6: p05 → 3, p06 → 7 / 1 / 2, p06b → 5 / 4, p07 → 1 2 / 1 0, p08 → 3 3.
    let cases: [(&str, &[u8]); 9] = [
        ("standard_nl2sol_analytic_grad_asv3.in", &[3, 3]),
        ("standard_newton_eval1_asv7.in", &[7]),
        ("standard_newton_eval2_asv1.in", &[1]),
        ("standard_newton_eval3_asv2.in", &[2]),
        ("standard_newton_fdgrad_eval1_asv5.in", &[5]),
        ("standard_newton_fdgrad_asv4.in", &[4]),
        ("standard_mixed_grad_asv_1_2.in", &[1, 2]),
        ("standard_mixed_grad_asv_1_0.in", &[1, 0]),
        ("standard_deactivate_asv_asv3.in", &[3, 3]),
    ];
    for (name, want) in cases {
        assert_eq!(asvs(&parse_one(name)), want, "{name}");
    }
    let e = parse_one("standard_newton_eval3_asv2.in");
    assert_eq!(fn_labels(&e), ["obj_fn_1"]);
    assert!(e.any_gradient() && !e.any_value());
    assert_eq!(e.real("x1"), Some(9.999999344348931e-01));
    let e = parse_one("standard_newton_fdgrad_asv4.in");
    assert!(e.any_hessian() && !e.any_gradient() && !e.any_value());
    assert_eq!(parse_one("standard_mixed_grad_asv_1_0.in").asv(1), Some(0));
    assert_eq!(
        parse_one("json_nl2sol_analytic_eval1_asv3.json").asv(0),
        Some(3)
    );
}

#[test]
fn discrete_mixed_types_and_dvv() {
    let e = parse_one("standard_discrete_mixed.in");
    let want = [
        ("x1", VarValue::Real(0.5)),
        ("x2", VarValue::Real(1.5)),
        ("n_cells", VarValue::Integer(3)),
        ("order", VarValue::Integer(4)),
        ("scheme", VarValue::Str("rk4".into())),
        ("dt", VarValue::Real(0.25)),
        ("T0", VarValue::Real(300.0)),
        ("config", VarValue::Str("cfg1".into())),
    ];
    assert_eq!(e.variables.len(), want.len());
    for (v, (label, value)) in e.variables.iter().zip(want) {
        assert_eq!(v.label, label);
        assert_eq!(v.value, value);
    }
    // DVV lists only continuous variables, by 1-based position (§2.4).
    assert_eq!(dvv_ids(&e), [1, 2, 7]);
    assert_eq!(e.dvv_descriptor(2), Some("T0"));
    let stepped = parse_one("standard_discrete_mixed_stepped_string.in");
    assert_eq!(
        stepped.variable("scheme"),
        Some(&VarValue::Str("euler".into()))
    );
    assert_eq!(stepped.eval_id, "12");
}

#[test]
fn default_descriptors_and_label_churn() {
    let e = parse_one("standard_12_vars_default_descriptors.in");
    assert_eq!(e.variables.len(), 12);
    assert_eq!(e.variables[11].label, "cdv_12");
    assert_eq!(e.real("cdv_12"), Some(12.0));
    assert_eq!(
        e.derivative_variables[11].descriptor.as_deref(),
        Some("cdv_12")
    );
    assert_eq!(dvv_ids(&e), (1..=12).collect::<Vec<_>>());
    assert_eq!(fn_labels(&e).len(), 3);
    // §2.1: one experiment suffixes the labels, two experiments do not.
    let one = parse_one("standard_calibration_data_1exp_labels_suffixed.in");
    assert_eq!(fn_labels(&one)[0], "least_sq_term_1_1");
    assert_eq!(fn_labels(&one).len(), 4);
    let two = parse_one("standard_calibration_data_2exp.in");
    assert_eq!(fn_labels(&two)[0], "least_sq_term_1");
    assert_eq!(fn_labels(&two).len(), 4);
}

#[test]
fn analysis_components_in_three_formats() {
    let want = vec![
        AnalysisComponent {
            component: "mesh=fine".into(),
            driver: "capture.py".into(),
        },
        AnalysisComponent {
            component: "solverA".into(),
            driver: "capture.py".into(),
        },
    ];
    for name in [
        "standard_analysis_components.in",
        "aprepro_analysis_components.in",
        "json_analysis_components.json",
    ] {
        let e = parse_one(name);
        assert_eq!(e.analysis_components, want, "{name}");
        assert_eq!(reals(&e), [0.5, 1.5], "{name}");
    }
    // Two drivers: each gets its own component, numbered from 1 (p04b).
    let d1 = parse_one("standard_two_drivers_analysis1.in.1");
    let d2 = parse_one("standard_two_drivers_analysis2.in.2");
    assert_eq!(d1.analysis_components[0].component, "compA");
    assert_eq!(d2.analysis_components[0].component, "compB");
    assert_eq!(d2.analysis_components[0].driver, "capture.py");
}

#[test]
fn metadata_in_three_formats() {
    for name in [
        "standard_metadata.in",
        "aprepro_metadata.in",
        "json_metadata.json",
    ] {
        let e = parse_one(name);
        assert_eq!(e.metadata, ["cost", "walltime"], "{name}");
        assert_eq!(fn_labels(&e), ["response_fn_1"], "{name}");
    }
}

#[test]
fn batch_eval_ids_in_three_formats() {
    for name in [
        "standard_batch_size3.in",
        "aprepro_batch_size3.in",
        "json_batch_size3.json",
    ] {
        let evals = parse_parameters(&read_fixture(name)).unwrap();
        let ids: Vec<&str> = evals.iter().map(|e| e.eval_id.as_str()).collect();
        assert_eq!(ids, ["1:1", "1:2", "1:3"], "{name}");
        for (k, e) in evals.iter().enumerate() {
            let x = (k + 1) as f64;
            assert_eq!(reals(e), [x, x], "{name}");
            assert_eq!(asvs(e), [1, 1], "{name}");
        }
    }
}

#[test]
fn file_naming_variants_have_plain_contents() {
    for (name, id) in [
        ("standard_file_tag.in.2", "2"),
        ("standard_async2_file_tag_auto.in.3", "3"),
        ("standard_tmpfile_name.in", "2"),
        ("standard_work_directory_tag.in", "1"),
        ("standard_driver_with_args.in", "1"),
    ] {
        assert_eq!(parse_one(name).eval_id, id, "{name}");
    }
}

/// Relative agreement of a `%.15e` value with the exact double: 16
/// significant digits leave at most half a unit in the 16th digit,
/// i.e. a relative error below 5e-16 (plus one ulp of rounding); 1e-15 bounds it.
fn close16(a: f64, b: f64) -> bool {
    a == b || (a - b).abs() <= 1e-15 * b.abs()
}

fn assert_same_evaluation(a: &Evaluation, b: &Evaluation, what: &str) {
    assert_eq!(a.eval_id, b.eval_id, "{what}");
    assert_eq!(labels(a), labels(b), "{what}");
    for (x, y) in a.variables.iter().zip(&b.variables) {
        match (&x.value, &y.value) {
            (VarValue::Real(p), VarValue::Real(q)) => assert!(close16(*p, *q), "{what}: {p} {q}"),
            (p, q) => assert_eq!(p, q, "{what}"),
        }
    }
    assert_eq!(a.functions, b.functions, "{what}");
    assert_eq!(dvv_ids(a), dvv_ids(b), "{what}");
    assert_eq!(a.analysis_components, b.analysis_components, "{what}");
    assert_eq!(a.metadata, b.metadata, "{what}");
}

#[test]
fn standard_aprepro_json_triples_agree() {
    let triples = [
        (
            "standard_nl2sol_eval1_asv1.in",
            "aprepro_nl2sol_eval1_asv1.in",
            "json_nl2sol_eval1_asv1.json",
        ),
        (
            "standard_analysis_components.in",
            "aprepro_analysis_components.in",
            "json_analysis_components.json",
        ),
        (
            "standard_metadata.in",
            "aprepro_metadata.in",
            "json_metadata.json",
        ),
        (
            "standard_batch_size3.in",
            "aprepro_batch_size3.in",
            "json_batch_size3.json",
        ),
    ];
    for (s, a, j) in triples {
        let s_evals = parse_parameters(&read_fixture(s)).unwrap();
        let a_evals = parse_parameters(&read_fixture(a)).unwrap();
        let j_evals = parse_parameters(&read_fixture(j)).unwrap();
        assert_eq!(s_evals.len(), j_evals.len());
        assert_eq!(a_evals.len(), j_evals.len());
        for ((se, ae), je) in s_evals.iter().zip(&a_evals).zip(&j_evals) {
            assert_same_evaluation(se, je, s);
            assert_same_evaluation(ae, je, a);
        }
    }
    // The JSON values are the exact doubles the standard file rounds.
    let j = parse_one("json_nl2sol_eval1_asv1.json");
    assert_eq!(j.variable("x1"), Some(&VarValue::Real(-1.2)));
    assert_eq!(j.derivative_variables[0].descriptor, None);
    assert_eq!(j.dvv_descriptor(0), Some("x1"));
}

#[test]
fn standard_writer_reproduces_every_standard_fixture() {
    let mut checked = 0;
    for name in fixture_names() {
        if !name.starts_with("standard_") {
            continue;
        }
        let text = read_fixture(&name);
        let evals = parse_parameters(&text).unwrap();
        let written: String = evals.iter().map(write_standard).collect();
        assert_eq!(written, text, "{name}");
        checked += 1;
    }
    assert_eq!(checked, 27);
}

#[test]
fn aprepro_and_json_writers_reproduce_their_fixtures() {
    for name in fixture_names() {
        let text = read_fixture(&name);
        let evals = parse_parameters(&text).unwrap();
        if name.starts_with("aprepro_") {
            assert_eq!(
                write_parameters(&evals, ParamsFormat::Aprepro),
                text,
                "{name}"
            );
        } else if name.starts_with("json_") {
            // Dakota writes no trailing newline (§2.3).
            assert_eq!(write_parameters(&evals, ParamsFormat::Json), text, "{name}");
        }
    }
}

#[test]
fn json_eval_id_is_a_string_and_types_are_kept() {
    let text = r#"{"analysis_components": [], "derivative_variables": [1],
        "eval_id": "2:3", "metadata": [],
        "responses": [{"active_set": 7, "label": "f"}],
        "variables": [{"label": "x1", "value": 0.5}, {"label": "n_cells", "value": 3},
                      {"label": "s", "value": "a b"}, {"label": "nu", "value": 10.0},
                      {"label": "x\"q", "value": "a/b\\c"}]}"#;
    let e = &parse_parameters(text).unwrap()[0];
    assert_eq!(e.eval_id, "2:3");
    assert_eq!(e.variable("x1"), Some(&VarValue::Real(0.5)));
    assert_eq!(e.variable("n_cells"), Some(&VarValue::Integer(3)));
    assert_eq!(e.variable("s"), Some(&VarValue::Str("a b".into())));
    assert_eq!(e.variable("nu"), Some(&VarValue::Real(10.0)));
    assert_eq!(e.variable("x\"q"), Some(&VarValue::Str("a/b\\c".into())));
    assert_eq!(e.asv(0), Some(7));
}

/// A standard line as docs/dakota-protocol.md §2.1 describes it.
fn std_line(value: &str, tag: &str) -> String {
    format!("{} {tag}\n", pad_left_bytes(value, 43))
}

/// The odd descriptors of docs/dakota-protocol.md §2.5 (standard_odd_descriptors.in is not
/// in the corpus, so the file is assembled by the documented line rule).
const ODD: [&str; 10] = [
    "a:b", "x=1", "{x}", "x\"q", "x#1", "T[K]", "ünï", "x,y", "-x", "a/b\\c",
];
const ODD_RESPONSES: [&str; 4] = ["r:1", "T(K)", "f=2", "#r"];

#[test]
fn odd_descriptors_standard() {
    let mut t = std_line("11", "variables");
    for (i, d) in ODD.iter().enumerate() {
        t += &std_line(&super::cnum::c_sci15((i + 1) as f64), d);
    }
    t += &std_line("a b", "str_with_space");
    t += &std_line("4", "functions");
    for (i, r) in ODD_RESPONSES.iter().enumerate() {
        t += &std_line("1", &format!("ASV_{}:{r}", i + 1));
    }
    t += &std_line("2", "derivative_variables");
    t += &std_line("1", "DVV_1:a:b");
    t += &std_line("2", "DVV_2:x=1");
    t += &std_line("1", "analysis_components");
    t += &std_line("mesh=fine", "AC_1:capture.py");
    t += &std_line("2:3", "eval_id");
    t += &std_line("0", "metadata");
    let e = &parse_parameters(&t).unwrap()[0];
    let got: Vec<&str> = labels(e);
    assert_eq!(&got[..10], ODD);
    assert_eq!(e.real("ünï"), Some(7.0));
    assert_eq!(
        e.variable("str_with_space"),
        Some(&VarValue::Str("a b".into()))
    );
    assert_eq!(fn_labels(e), ODD_RESPONSES);
    assert_eq!(e.derivative_variables[1].descriptor.as_deref(), Some("x=1"));
    assert_eq!(e.eval_id, "2:3");
    // And the writer gives the same bytes back.
    assert_eq!(write_standard(e), t);
}

#[test]
fn odd_descriptors_aprepro_split_on_last_equals_and_byte_padding() {
    // Key padding counts bytes (§2.2): "ünï" is 5 bytes, padded with 10 spaces.
    let mut t = String::new();
    let line = |key: &str, value: &str| {
        format!(
            "                    {{ {} = {} }}\n",
            super::cnum::pad_right_bytes(key, 15),
            value
        )
    };
    let num = |s: &str| pad_left_bytes(s, 22);
    t += &line("DAKOTA_VARS", &num("11"));
    for (i, d) in ODD.iter().enumerate() {
        t += &line(d, &num(&super::cnum::c_sci15((i + 1) as f64)));
    }
    t += &line("str_with_space", &format!("{}a b\"", num("\"")));
    t += &line("DAKOTA_FNS", &num("4"));
    for (i, r) in ODD_RESPONSES.iter().enumerate() {
        t += &line(&format!("ASV_{}:{r}", i + 1), &num("1"));
    }
    t += &line("DAKOTA_DER_VARS", &num("1"));
    t += &line("DVV_1:x=1", &num("2"));
    t += &line("DAKOTA_AN_COMPS", &num("1"));
    t += &line("AC_1:capture.py", &format!("{}mesh=fine\"", num("\"")));
    t += &line("DAKOTA_EVAL_ID", &num("1"));
    t += &line("DAKOTA_METADATA", &num("0"));
    assert!(t.contains(&format!("{{ ünï{} = ", " ".repeat(10))));
    let e = &parse_parameters(&t).unwrap()[0];
    assert_eq!(e.format, ParamsFormat::Aprepro);
    assert_eq!(&labels(e)[..10], ODD);
    assert_eq!(e.real("x=1"), Some(2.0));
    assert_eq!(e.real("{x}"), Some(3.0));
    assert_eq!(
        e.variable("str_with_space"),
        Some(&VarValue::Str("a b".into()))
    );
    assert_eq!(fn_labels(e), ODD_RESPONSES);
    assert_eq!(e.analysis_components[0].component, "mesh=fine");
    assert_eq!(write_aprepro(e), t);
}

#[test]
fn json_without_trailing_newline_and_crlf_standard() {
    let json = read_fixture("json_metadata.json");
    assert!(!json.ends_with('\n'));
    assert_eq!(parse_parameters(&json).unwrap()[0].metadata.len(), 2);
    let crlf = read_fixture("standard_metadata.in").replace('\n', "\r\n");
    assert_eq!(
        parse_parameters(&crlf).unwrap()[0],
        parse_one("standard_metadata.in")
    );
}

#[test]
fn missing_metadata_section_of_older_dakota_is_accepted() {
    let text = read_fixture("standard_nl2sol_eval1_asv1.in");
    let old = text.replace(&std_line("0", "metadata"), "");
    assert_eq!(parse_parameters(&old).unwrap()[0].metadata.len(), 0);
    let batch = format!("{old}{old}");
    assert_eq!(parse_parameters(&batch).unwrap().len(), 2);
}

fn syntax_line(err: ParamsError) -> (usize, String) {
    match err {
        ParamsError::Syntax { line, expected, .. } => (line, expected),
        other => panic!("expected a syntax error, got {other:?}"),
    }
}

#[test]
fn errors_name_the_line_and_what_was_expected() {
    let text = read_fixture("standard_nl2sol_eval1_asv1.in");
    // Truncated after the first function: line 6 (function 2 of 2) is missing.
    let cut: String = text.lines().take(5).map(|l| format!("{l}\n")).collect();
    let (line, expected) = syntax_line(parse_parameters(&cut).unwrap_err());
    assert_eq!(line, 6);
    assert!(expected.contains("function 2 of 2"), "{expected}");
    // Without the final newline the missing line is still line 6.
    let (line, _) = syntax_line(parse_parameters(cut.trim_end()).unwrap_err());
    assert_eq!(line, 6);
    // ASV 9 is not an ASV code.
    let bad = text.replace("1 ASV_2", "9 ASV_2");
    let (line, expected) = syntax_line(parse_parameters(&bad).unwrap_err());
    assert_eq!(line, 6);
    assert!(expected.contains("0..7"), "{expected}");
    // DVV id beyond the variable count.
    let bad = text.replace("2 DVV_2", "3 DVV_2");
    assert_eq!(syntax_line(parse_parameters(&bad).unwrap_err()).0, 9);
    // Wrong tag numbering.
    let bad = text.replace("ASV_2:", "ASV_3:");
    assert_eq!(syntax_line(parse_parameters(&bad).unwrap_err()).0, 6);
    let msg = parse_parameters(&bad).unwrap_err().to_string();
    assert!(
        msg.starts_with("standard parameters file, line 6: expected"),
        "{msg}"
    );
    // Garbage after a complete evaluation.
    let bad = format!("{text}hello\n");
    assert_eq!(syntax_line(parse_parameters(&bad).unwrap_err()).0, 13);
    assert_eq!(parse_parameters("  \n\t\n"), Err(ParamsError::Empty));
}

#[test]
fn aprepro_and_json_errors() {
    let text = read_fixture("aprepro_nl2sol_eval1_asv1.in");
    let bad = text.replace("DAKOTA_FNS", "DAKOTA_FUNCS");
    let (line, expected) = syntax_line(parse_parameters(&bad).unwrap_err());
    assert_eq!(line, 4);
    assert!(expected.contains("DAKOTA_FNS"));
    let bad = text.replace(" 1.000000000000000e+00 }", " abc }");
    assert_eq!(syntax_line(parse_parameters(&bad).unwrap_err()).0, 3);

    let json = read_fixture("json_nl2sol_eval1_asv1.json");
    match parse_parameters(&json.replace("\"eval_id\": \"1\"", "\"eval_id\": [1]")) {
        Err(ParamsError::JsonField { path, .. }) => assert_eq!(path, "eval_id"),
        other => panic!("{other:?}"),
    }
    match parse_parameters(&json.replace("\"active_set\": 1", "\"active_set\": 8")) {
        Err(ParamsError::JsonField { path, .. }) => assert_eq!(path, "responses[0].active_set"),
        other => panic!("{other:?}"),
    }
    match parse_parameters(&json[..json.len() - 3]) {
        Err(ParamsError::JsonSyntax { line, .. }) => assert!(line >= 20),
        other => panic!("{other:?}"),
    }
    let batch = read_fixture("json_batch_size3.json").replace("\"value\": 3.0", "\"value\": true");
    match parse_parameters(&batch) {
        Err(ParamsError::JsonField {
            evaluation, path, ..
        }) => {
            assert_eq!(evaluation, 3);
            assert_eq!(path, "[2]variables[0].value");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn inspect_json_shape() {
    let e = parse_one("standard_discrete_mixed.in");
    let v: serde_json::Value = serde_json::to_value(&e).unwrap();
    assert_eq!(v["format"], "standard");
    assert_eq!(v["eval_id"], "1");
    assert_eq!(v["variables"][0]["label"], "x1");
    assert_eq!(v["variables"][0]["type"], "real");
    assert_eq!(v["variables"][0]["value"], 0.5);
    assert_eq!(v["variables"][2]["type"], "integer");
    assert_eq!(v["variables"][2]["value"], 3);
    assert_eq!(v["variables"][4]["type"], "string");
    assert_eq!(v["variables"][4]["value"], "rk4");
    assert_eq!(v["functions"][0]["asv"], 1);
    assert_eq!(v["derivative_variables"][2]["id"], 7);
    assert_eq!(v["derivative_variables"][2]["descriptor"], "T0");
}
