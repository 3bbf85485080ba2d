//! Results-file tests.  Reading: one test per row of
//! `docs/dakota-protocol.md §3.5 that concerns file contents, named
//! after the row; each asserts Dakota 6.24's recorded reaction (accepted
//! values, or the exact message Dakota printed after "Error(s) encountered
//! reading results file results.out for Evaluation N:").  The canned file of
//! each row is reconstructed from the row's purpose column.  Writing: golden
//! strings per ASV code and format, and round trips through the reader.

use super::params::FunctionRequest;
use super::results::*;

/// The two-function decks of the behaviour table: response_fn_1/2, 2 DVV.
fn req(asv: [u8; 2]) -> Vec<FunctionRequest> {
    ["response_fn_1", "response_fn_2"]
        .iter()
        .zip(asv)
        .map(|(l, asv)| FunctionRequest {
            label: l.to_string(),
            asv,
        })
        .collect()
}

fn read_with(
    text: &str,
    asv: [u8; 2],
    md: &[&str],
    format: ResultsFormat,
) -> Result<ResultsOutcome, ResultsReadError> {
    let md: Vec<String> = md.iter().map(|s| s.to_string()).collect();
    read_results(text, &req(asv), &md, 2, format)
}

fn accepted(text: &str, asv: [u8; 2], format: ResultsFormat) -> Responses {
    match read_with(text, asv, &[], format) {
        Ok(ResultsOutcome::Values(r)) => r,
        other => panic!("expected acceptance of {text:?}, got {other:?}"),
    }
}

fn std_ok(text: &str) -> Responses {
    accepted(text, [1, 1], ResultsFormat::Standard)
}

fn values(r: &Responses) -> Vec<Option<f64>> {
    r.functions.iter().map(|f| f.value).collect()
}

/// Dakota's message for a rejected file (all accumulated messages, `\n`-joined).
fn rejected(text: &str, asv: [u8; 2], md: &[&str], format: ResultsFormat) -> String {
    match read_with(text, asv, md, format) {
        Err(ResultsReadError::Rejected(p)) => p
            .iter()
            .map(ToString::to_string)
            .collect::<Vec<_>>()
            .join("\n"),
        other => panic!("expected rejection of {text:?}, got {other:?}"),
    }
}

fn std_rejected(text: &str) -> String {
    rejected(text, [1, 1], &[], ResultsFormat::Standard)
}

fn is_fail(text: &str, format: ResultsFormat) -> bool {
    matches!(
        read_with(text, [1, 1], &[], format),
        Ok(ResultsOutcome::Fail)
    )
}

fn aborts(text: &str, asv: [u8; 2], format: ResultsFormat) -> AbortCause {
    match read_with(text, asv, &[], format) {
        Err(ResultsReadError::Abort(c)) => c,
        other => panic!("expected Dakota to abort on {text:?}, got {other:?}"),
    }
}

const BASE: [Option<f64>; 2] = [Some(1.5), Some(2.5)];
const GRADS: &str = "[ 0.1 0.2 ]\n[ 0.3 0.4 ]\n";
const HESS: &str = "[[ 2.0 0.5\n0.5 3.0 ]]\n[[ 4.0 0.0\n0.0 5.0 ]]\n";

fn grads(r: &Responses) -> Vec<Vec<f64>> {
    r.functions
        .iter()
        .map(|f| f.gradient.clone().expect("gradient"))
        .collect()
}

fn hessians(r: &Responses) -> Vec<Vec<Vec<f64>>> {
    r.functions
        .iter()
        .map(|f| f.hessian.clone().expect("hessian"))
        .collect()
}

// ---- s: standard format ----

#[test]
fn s01_value_label() {
    assert_eq!(
        values(&std_ok("1.5 response_fn_1\n2.5 response_fn_2\n")),
        BASE
    );
}

#[test]
fn s02_no_labels() {
    assert_eq!(values(&std_ok("1.5\n2.5\n")), BASE);
}

#[test]
fn s03_wrong_labels() {
    assert_eq!(values(&std_ok("1.5 foo\n2.5 bar\n")), BASE);
}

#[test]
fn s04_one_line_two_values() {
    assert_eq!(values(&std_ok("1.5 2.5\n")), BASE);
}

#[test]
fn s05_one_line_value_label_pairs() {
    assert_eq!(values(&std_ok("1.5 a 2.5 b\n")), BASE);
}

#[test]
fn s06_fortran_d_exponent() {
    assert_eq!(values(&std_ok("1.5D+00\n2.5d0\n")), BASE);
}

#[test]
fn s07_number_forms() {
    assert_eq!(
        values(&std_ok("+1.5e+00 response_fn_1\n25E-1 response_fn_2\n")),
        BASE
    );
}

#[test]
fn s08_integers() {
    assert_eq!(values(&std_ok("1\n2\n")), [Some(1.0), Some(2.0)]);
}

#[test]
fn s09_no_trailing_newline() {
    assert_eq!(
        values(&std_ok("1.5 response_fn_1\n2.5 response_fn_2")),
        BASE
    );
    assert_eq!(values(&std_ok("1.5\n2.5")), BASE);
}

#[test]
fn s10_crlf() {
    assert_eq!(
        values(&std_ok("1.5 response_fn_1\r\n2.5 response_fn_2\r\n")),
        BASE
    );
}

#[test]
fn s11_comment_line_first() {
    assert_eq!(
        std_rejected("# comment\n1.5 response_fn_1\n2.5 response_fn_2\n"),
        "Item \"#\" found while reading function values is not a valid floating point number."
    );
}

#[test]
fn s11b_comment_line_last() {
    assert_eq!(
        std_rejected("1.5 response_fn_1\n2.5 response_fn_2\n# comment\n"),
        "Item \"#\" found while reading function values is not a valid floating point number."
    );
}

#[test]
fn s12_whitespace() {
    let text = "\n\n   1.5\tresponse_fn_1\n\n\t  2.5   response_fn_2  \n\n";
    assert_eq!(values(&std_ok(text)), BASE);
}

#[test]
fn s13_extra_value() {
    assert_eq!(
        std_rejected("1.5\n2.5\n3.5\n"),
        "-- Expected 2 function value(s) but found 3."
    );
}

#[test]
fn s14_too_few_values() {
    assert_eq!(
        std_rejected("1.5 response_fn_1\n"),
        "-- Expected 2 function value(s) but found 1."
    );
}

#[test]
fn s15_empty_file() {
    assert_eq!(
        std_rejected(""),
        "-- Expected 2 function value(s) but found 0."
    );
    assert_eq!(
        std_rejected("\n \n"),
        "-- Expected 2 function value(s) but found 0."
    );
}

#[test]
fn s17_comma_decimal() {
    assert_eq!(
        std_rejected("1,5 response_fn_1\n2,5 response_fn_2\n"),
        "Item \"1,5\" found while reading function values is not a valid floating point number."
    );
}

#[test]
fn s18_label_with_space() {
    assert_eq!(
        std_rejected("1.5 my label\n2.5 response_fn_2\n"),
        "Item \"label\" found while reading function values is not a valid floating point number."
    );
}

#[test]
fn s19_label_before_value() {
    assert_eq!(
        std_rejected("f1 1.5\nf2 2.5\n"),
        "Item \"f1\" found while reading function values is not a valid floating point number."
    );
}

#[test]
fn s20_nan_inf_lower() {
    let v = values(&std_ok("nan\ninf\n"));
    assert!(v[0].unwrap().is_nan());
    assert_eq!(v[1], Some(f64::INFINITY));
}

#[test]
fn s20b_nan_inf_mixed_case() {
    let v = values(&std_ok("NaN\n-Inf\n"));
    assert!(v[0].unwrap().is_nan());
    assert_eq!(v[1], Some(f64::NEG_INFINITY));
}

#[test]
fn s20c_infinity_word() {
    let v = values(&std_ok("NAN\nInfinity\n"));
    assert!(v[0].unwrap().is_nan());
    assert_eq!(v[1], Some(f64::INFINITY));
}

#[test]
fn s20d_overflow() {
    assert_eq!(
        aborts("1e999\n2.5\n", [1, 1], ResultsFormat::Standard),
        AbortCause::ValueOutOfRange {
            token: "1e999".into()
        }
    );
}

#[test]
fn s20e_subnormal() {
    assert_eq!(
        aborts("1e-310\n2.5\n", [1, 1], ResultsFormat::Standard),
        AbortCause::ValueOutOfRange {
            token: "1e-310".into()
        }
    );
}

#[test]
fn s20f_underflow() {
    assert_eq!(
        aborts("1.5\n1e-400\n", [1, 1], ResultsFormat::Standard),
        AbortCause::ValueOutOfRange {
            token: "1e-400".into()
        }
    );
}

#[test]
fn s20g_minus_nan() {
    assert_eq!(
        std_rejected("-nan\n2.5\n"),
        "Item \"-nan\" found while reading function values is not a valid floating point number."
    );
}

#[test]
fn s20h_extremes_ok() {
    let v = values(&std_ok("1.7976931348623157e308\n2.2250738585072014e-308\n"));
    assert_eq!(v, [Some(f64::MAX), Some(f64::MIN_POSITIVE)]);
}

#[test]
fn s20i_subnormal_in_gradient() {
    let r = accepted(
        "1.5\n2.5\n[ 5e-324 0.2 ]\n[ 0.3 0.4 ]\n",
        [3, 3],
        ResultsFormat::Standard,
    );
    assert_eq!(values(&r), BASE);
    // atof keeps the smallest subnormal, 4.94e-324 (Dakota prints 4.9406564584e-324).
    assert_eq!(grads(&r), [vec![5e-324, 0.2], vec![0.3, 0.4]]);
}

#[test]
fn s21_garbage() {
    assert_eq!(
        std_rejected("hello world\n"),
        "Item \"hello\" found while reading function values is not a valid floating point number."
    );
}

#[test]
fn s22_extra_gradient_when_asv1() {
    let text = format!("1.5 response_fn_1\n2.5 response_fn_2\n{GRADS}");
    assert_eq!(std_rejected(&text), "Expected 0 gradients but found 2.");
}

#[test]
fn s23_label_matches_other_fn() {
    assert_eq!(
        values(&std_ok("1.5 response_fn_2\n2.5 response_fn_1\n")),
        BASE
    );
}

#[test]
fn s24_hex_and_underscore() {
    assert_eq!(
        std_rejected("0x1.8p0\n1_000\n"),
        "Item \"0x1.8p0\" found while reading function values is not a valid floating point number."
    );
}

#[test]
fn s25_value_with_trailing_junk() {
    assert_eq!(
        std_rejected("1.5abc\n2.5\n"),
        "Item \"1.5abc\" found while reading function values is not a valid floating point number."
    );
}

// ---- f: failure signalling ----

#[test]
fn f01_fail_default_abort() {
    assert!(is_fail("FAIL\n", ResultsFormat::Standard));
}

#[test]
fn f06_fail_lowercase() {
    assert!(is_fail("fail\n", ResultsFormat::Standard));
    assert!(is_fail("Fail", ResultsFormat::StandardLabeled));
}

#[test]
fn f07_failed_word() {
    assert_eq!(
        std_rejected("Simulation FAILED: diverged\n"),
        "Item \"Simulation\" found while reading function values is not a valid floating point number."
    );
}

#[test]
fn f08_fail_in_label() {
    assert_eq!(
        values(&std_ok("1.5 failure_rate\n2.5 response_fn_2\n")),
        BASE
    );
}

#[test]
fn f09_fail_after_values() {
    assert_eq!(
        std_rejected("1.5 response_fn_1\n2.5 response_fn_2\nFAIL\n"),
        "Item \"FAIL\" found while reading function values is not a valid floating point number."
    );
}

#[test]
fn f18_nan_pstudy_no_capture() {
    let v = values(&std_ok("nan response_fn_1\n2.5 response_fn_2\n"));
    assert!(v[0].unwrap().is_nan());
    assert_eq!(v[1], Some(2.5));
}

#[test]
fn f19_json_fail_recover() {
    assert!(is_fail("{\"fail\": true}", ResultsFormat::Json));
    // "fail": false is not a failure: the file is read normally (and lacks functions).
    assert_eq!(
        rejected("{\"fail\": false}", [1, 1], &[], ResultsFormat::Json),
        "JSON results object does not contain 'functions', or it's not an object"
    );
}

#[test]
fn f20_json_fail_text_recover() {
    let msg = rejected("FAIL\n", [1, 1], &[], ResultsFormat::Json);
    assert!(
        msg.starts_with("JSON parse error at line 1, column 1"),
        "{msg}"
    );
}

#[test]
fn f21_failed_first_token() {
    assert!(is_fail("FAILED\n", ResultsFormat::Standard));
}

#[test]
fn f22_blank_lines_then_fail() {
    assert!(is_fail("\n\n  \n\tFAIL\n", ResultsFormat::Standard));
}

#[test]
fn f23_fail_then_text() {
    assert!(is_fail(
        "FAIL: solver diverged at step 10\n",
        ResultsFormat::Standard
    ));
}

#[test]
fn f23b_fail_space_text() {
    assert!(is_fail("FAIL solver diverged\n", ResultsFormat::Standard));
}

#[test]
fn f24_fail_and_exit_nonzero() {
    // The exit status is not part of the file; the content alone decides.
    assert!(is_fail("FAIL\n", ResultsFormat::Standard));
}

#[test]
fn fail_detection_needs_four_characters() {
    // "FA" at end of file: the failed rewind leaves the stream at EOF, so
    // Dakota finds no values rather than an invalid token.
    assert_eq!(
        std_rejected("FA"),
        "-- Expected 2 function value(s) but found 0."
    );
    assert_eq!(
        std_rejected("FA IL\n"),
        "Item \"FA\" found while reading function values is not a valid floating point number."
    );
}

// ---- g: gradients and Hessians ----

#[test]
fn g01_canonical() {
    let text = format!("1.5 response_fn_1\n2.5 response_fn_2\n{GRADS}{HESS}");
    let r = accepted(&text, [7, 7], ResultsFormat::Standard);
    assert_eq!(values(&r), BASE);
    assert_eq!(grads(&r), [vec![0.1, 0.2], vec![0.3, 0.4]]);
    assert_eq!(
        hessians(&r),
        [
            vec![vec![2.0, 0.5], vec![0.5, 3.0]],
            vec![vec![4.0, 0.0], vec![0.0, 5.0]]
        ]
    );
}

#[test]
fn g02_no_spaces_in_brackets() {
    let text = "1.5 2.5 [0.1 0.2] [0.3 0.4] [[2 0.5 0.5 3]] [[4 0 0 5]]\n";
    assert_eq!(
        rejected(text, [7, 7], &[], ResultsFormat::Standard),
        "Closing bracket ']' not found in expected position for function gradient 1."
    );
}

#[test]
fn g02b_open_bracket_attached() {
    let r = accepted(
        "1.5\n2.5\n[0.1 0.2 ]\n[0.3 0.4 ]\n",
        [3, 3],
        ResultsFormat::Standard,
    );
    assert_eq!(grads(&r), [vec![0.1, 0.2], vec![0.3, 0.4]]);
}

#[test]
fn g02c_close_bracket_attached() {
    assert_eq!(
        rejected(
            "1.5\n2.5\n[ 0.1 0.2]\n[ 0.3 0.4]\n",
            [3, 3],
            &[],
            ResultsFormat::Standard
        ),
        "Closing bracket ']' not found in expected position for function gradient 1."
    );
}

#[test]
fn g02d_multiline_gradient() {
    let r = accepted(
        "1.5\n2.5\n[ 0.1\n  0.2 ] [ 0.3 0.4 ]\n",
        [3, 3],
        ResultsFormat::Standard,
    );
    assert_eq!(grads(&r), [vec![0.1, 0.2], vec![0.3, 0.4]]);
}

#[test]
fn g02e_hessian_close_attached() {
    let text = format!("1.5\n2.5\n{GRADS}[[ 2 0.5 0.5 3]]\n[[ 4 0 0 5]]\n");
    assert_eq!(
        rejected(&text, [7, 7], &[], ResultsFormat::Standard),
        "Closing brackets ']]' not found in expected position for function Hessian 1."
    );
}

#[test]
fn g03_labels_after_brackets() {
    let text = "1.5 response_fn_1\n2.5 response_fn_2\n\
                [ 0.1 0.2 ] response_fn_1 gradient\n[ 0.3 0.4 ] response_fn_2 gradient\n\
                [[ 2 0.5 0.5 3 ]] response_fn_1 Hessian\n[[ 4 0 0 5 ]] response_fn_2 Hessian\n";
    assert_eq!(
        rejected(text, [7, 7], &[], ResultsFormat::Standard),
        "Unexpected data found after reading 1 function gradient(s)."
    );
}

#[test]
fn g04_nonsymmetric_hessian() {
    let text = format!("1.5\n2.5\n{GRADS}[[ 1 2 3 4 ]]\n[[ 4 0 0 5 ]]\n");
    let r = accepted(&text, [7, 7], ResultsFormat::Standard);
    // Stored symmetrized with the lower triangle: [[1 3; 3 4]].
    assert_eq!(hessians(&r)[0], [vec![1.0, 3.0], vec![3.0, 4.0]]);
}

#[test]
fn g05_gradient_too_long() {
    assert_eq!(
        rejected(
            "1.5\n2.5\n[ 0.1 0.2 0.3 ]\n[ 0.3 0.4 ]\n",
            [3, 3],
            &[],
            ResultsFormat::Standard
        ),
        "Closing bracket ']' not found in expected position for function gradient 1."
    );
}

#[test]
fn g06_gradient_too_short() {
    assert_eq!(
        rejected(
            "1.5\n2.5\n[ 0.1 ]\n[ 0.3 0.4 ]\n",
            [3, 3],
            &[],
            ResultsFormat::Standard
        ),
        "Closing bracket ']' not found in expected position for function gradient 1."
    );
}

#[test]
fn g07_interleaved_order() {
    let text = "1.5\n[ 0.1 0.2 ]\n[[ 2 0.5 0.5 3 ]]\n2.5\n[ 0.3 0.4 ]\n[[ 4 0 0 5 ]]\n";
    assert_eq!(
        rejected(text, [7, 7], &[], ResultsFormat::Standard),
        "Unexpected data found after reading 1 function Hessian(s)."
    );
}

#[test]
fn g08_missing_hessians() {
    let text = format!("1.5\n2.5\n{GRADS}");
    assert_eq!(
        rejected(&text, [7, 7], &[], ResultsFormat::Standard),
        "Expected 2 Hessians but found 0."
    );
}

#[test]
fn g09_unclosed_bracket() {
    assert_eq!(
        rejected(
            "1.5\n2.5\n[ 0.1 0.2\n[ 0.3 0.4 ]\n",
            [3, 3],
            &[],
            ResultsFormat::Standard
        ),
        "Closing bracket ']' not found in expected position for function gradient 1."
    );
}

#[test]
fn g10_nan_in_gradient() {
    let text = format!("1.5\n2.5\n[ nan 0.2 ]\n[ 0.3 inf ]\n{HESS}");
    let r = accepted(&text, [7, 7], ResultsFormat::Standard);
    let g = grads(&r);
    assert!(g[0][0].is_nan());
    assert_eq!(g[0][1], 0.2);
    assert_eq!(g[1], [0.3, f64::INFINITY]);
}

#[test]
fn g11_grad_only_asv3_deck() {
    let text = format!("1.5 response_fn_1\n2.5 response_fn_2\n{GRADS}");
    let r = accepted(&text, [3, 3], ResultsFormat::Standard);
    assert_eq!(values(&r), BASE);
    assert_eq!(grads(&r), [vec![0.1, 0.2], vec![0.3, 0.4]]);
    assert!(r.functions.iter().all(|f| f.hessian.is_none()));
}

#[test]
fn g12_gradient_comma_separated() {
    let r = accepted(
        "1.5\n2.5\n[ 0.1, 0.2 ]\n[ 0.3, 0.4 ]\n",
        [3, 3],
        ResultsFormat::Standard,
    );
    assert_eq!(grads(&r), [vec![0.1, 0.2], vec![0.3, 0.4]]);
}

#[test]
fn g13_hessian_lower_triangle() {
    let text = format!("1.5\n2.5\n{GRADS}[[ 2 0.5 3 ]]\n[[ 4 0 5 ]]\n");
    assert_eq!(
        rejected(&text, [7, 7], &[], ResultsFormat::Standard),
        "Closing brackets ']]' not found in expected position for function Hessian 1."
    );
}

#[test]
fn g14_overflow_in_gradient() {
    let r = accepted(
        "1.5\n2.5\n[ 1e999 0.2 ]\n[ 0.3 0.4 ]\n",
        [3, 3],
        ResultsFormat::Standard,
    );
    assert_eq!(grads(&r)[0], [f64::INFINITY, 0.2]);
}

#[test]
fn g15_hessian_only_asv4() {
    let text = format!("1.5\n2.5\n{HESS}");
    let r = accepted(&text, [5, 5], ResultsFormat::Standard);
    assert_eq!(values(&r), BASE);
    assert_eq!(hessians(&r)[1], [vec![4.0, 0.0], vec![0.0, 5.0]]);
    assert!(r.functions.iter().all(|f| f.gradient.is_none()));
}

// ---- j: JSON ----

const J01: &str = r#"{"functions": {"response_fn_1": 1.5, "response_fn_2": 2.5},
 "gradients": {"response_fn_1": [0.1, 0.2], "response_fn_2": [0.3, 0.4]},
 "hessians": {"response_fn_1": [[2.0, 0.5], [0.5, 3.0]], "response_fn_2": [[4.0, 0.0], [0.0, 5.0]]}}"#;

#[test]
fn j01_json_asv7() {
    let r = accepted(J01, [7, 7], ResultsFormat::Json);
    assert_eq!(values(&r), BASE);
    assert_eq!(grads(&r), [vec![0.1, 0.2], vec![0.3, 0.4]]);
    assert_eq!(hessians(&r)[0], [vec![2.0, 0.5], vec![0.5, 3.0]]);
}

#[test]
fn j02_json_functions_only_asv1() {
    let r = accepted(
        r#"{"functions": {"response_fn_1": 1.5, "response_fn_2": 2.5}}"#,
        [1, 1],
        ResultsFormat::Json,
    );
    assert_eq!(values(&r), BASE);
}

#[test]
fn j03_json_missing_hessians_asv7() {
    let text = r#"{"functions": {"response_fn_1": 1.5, "response_fn_2": 2.5},
        "gradients": {"response_fn_1": [0.1, 0.2], "response_fn_2": [0.3, 0.4]}}"#;
    assert_eq!(
        rejected(text, [7, 7], &[], ResultsFormat::Json),
        "JSON results object does not contain 'hessians', or it's not an object"
    );
}

#[test]
fn j04_json_functions_array() {
    assert_eq!(
        rejected(
            r#"{"functions": [1.5, 2.5]}"#,
            [1, 1],
            &[],
            ResultsFormat::Json
        ),
        "JSON results object does not contain 'functions', or it's not an object"
    );
}

#[test]
fn j05_json_wrong_labels() {
    assert_eq!(
        rejected(
            r#"{"functions": {"f1": 1.5, "f2": 2.5}}"#,
            [1, 1],
            &[],
            ResultsFormat::Json
        ),
        "'functions' object in JSON results object does not contain 'response_fn_1'"
    );
}

#[test]
fn j06_json_extra_label() {
    let text =
        r#"{"functions": {"response_fn_1": 1.5, "response_fn_2": 2.5, "extra": 9}, "other": 1}"#;
    assert_eq!(values(&accepted(text, [1, 1], ResultsFormat::Json)), BASE);
}

#[test]
fn j07_json_string_values() {
    let text = r#"{"functions": {"response_fn_1": "1.5", "response_fn_2": " 2.5e0"}}"#;
    assert_eq!(values(&accepted(text, [1, 1], ResultsFormat::Json)), BASE);
    assert_eq!(
        rejected(r#"{"functions": {"response_fn_1": "x", "response_fn_2": 2.5}}"#, [1, 1], &[], ResultsFormat::Json),
        "In JSON results object, function value for 'response_fn_1' could not be converted to a number"
    );
}

#[test]
fn j08_json_nan_literal() {
    let msg = rejected(
        r#"{"functions": {"response_fn_1": NaN, "response_fn_2": 2.5}}"#,
        [1, 1],
        &[],
        ResultsFormat::Json,
    );
    assert!(
        msg.starts_with("JSON parse error at line 1, column "),
        "{msg}"
    );
}

#[test]
fn j09_json_fail_true() {
    assert!(is_fail(r#"{"fail": true}"#, ResultsFormat::Json));
}

#[test]
fn j10_json_not_object() {
    assert_eq!(
        aborts(
            r#"[{"functions": {"response_fn_1": 1.5}}]"#,
            [1, 1],
            ResultsFormat::Json
        ),
        AbortCause::JsonNotObject
    );
}

#[test]
fn j11_json_missing_one_fn() {
    assert_eq!(
        rejected(
            r#"{"functions": {"response_fn_1": 1.5}}"#,
            [1, 1],
            &[],
            ResultsFormat::Json
        ),
        "'functions' object in JSON results object does not contain 'response_fn_2'"
    );
}

#[test]
fn j12_json_metadata() {
    let text = r#"{"functions": {"response_fn_1": 1.5, "response_fn_2": 2.5}, "metadata": {"cost": 42.0}}"#;
    match read_with(text, [1, 1], &["cost"], ResultsFormat::Json) {
        Ok(ResultsOutcome::Values(r)) => {
            assert_eq!(values(&r), BASE);
            assert_eq!(r.metadata[0].value, Some(42.0));
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn j13_json_metadata_missing() {
    let text = r#"{"functions": {"response_fn_1": 1.5, "response_fn_2": 2.5}}"#;
    assert_eq!(
        rejected(text, [1, 1], &["cost"], ResultsFormat::Json),
        "JSON results object does not contain 'metadata', or it's not an object"
    );
}

#[test]
fn j14_standard_text_with_json_deck() {
    let msg = rejected(
        "1.5 response_fn_1\n2.5 response_fn_2\n",
        [1, 1],
        &[],
        ResultsFormat::Json,
    );
    assert!(
        msg.starts_with("JSON parse error at line 1, column "),
        "{msg}"
    );
}

#[test]
fn json_hessian_uses_lower_triangle_and_must_be_square() {
    let text =
        r#"{"hessians": {"response_fn_1": [[1, 2], [3, 4]], "response_fn_2": [[1, 0], [0, 1]]}}"#;
    let r = accepted(text, [4, 4], ResultsFormat::Json);
    assert_eq!(hessians(&r)[0], [vec![1.0, 3.0], vec![3.0, 4.0]]);
    let text =
        r#"{"hessians": {"response_fn_1": [[1, 2], [3]], "response_fn_2": [[1, 0], [0, 1]]}}"#;
    assert_eq!(
        rejected(text, [4, 4], &[], ResultsFormat::Json),
        "In JSON results object, Hessian for 'response_fn_1' is not square"
    );
}

// ---- l: labeled ----

#[test]
fn l01_labeled_ok() {
    let r = accepted(
        "1.5 response_fn_1\n2.5 response_fn_2\n",
        [1, 1],
        ResultsFormat::StandardLabeled,
    );
    assert_eq!(values(&r), BASE);
}

#[test]
fn l02_labeled_missing_labels() {
    assert_eq!(
        rejected("1.5\n2.5\n", [1, 1], &[], ResultsFormat::StandardLabeled),
        "Unexpected data found after reading 0 function value(s)."
    );
}

#[test]
fn l03_labeled_wrong_labels() {
    assert_eq!(
        rejected(
            "1.5 foo\n2.5 bar\n",
            [1, 1],
            &[],
            ResultsFormat::StandardLabeled
        ),
        "Unexpected data found after reading 0 function value(s)."
    );
}

#[test]
fn l04_labeled_out_of_order() {
    assert_eq!(
        rejected(
            "2.5 response_fn_2\n1.5 response_fn_1\n",
            [1, 1],
            &[],
            ResultsFormat::StandardLabeled
        ),
        "-- Function values were not in the expected order."
    );
}

#[test]
fn l05_labeled_grad_hess() {
    let text = format!("1.5 response_fn_1\n2.5 response_fn_2\n{GRADS}{HESS}");
    let r = accepted(&text, [7, 7], ResultsFormat::StandardLabeled);
    assert_eq!(values(&r), BASE);
    assert_eq!(grads(&r)[1], [0.3, 0.4]);
    assert_eq!(hessians(&r)[0], [vec![2.0, 0.5], vec![0.5, 3.0]]);
}

#[test]
fn l06_labeled_legacy_keyword() {
    // The legacy keyword selects the same labeled reader (the deck parser maps
    // it); the canned file without labels is rejected the same way as l02.
    assert_eq!(
        rejected("1.5\n2.5\n", [1, 1], &[], ResultsFormat::StandardLabeled),
        "Unexpected data found after reading 0 function value(s)."
    );
}

#[test]
fn labeled_missing_value_messages() {
    assert_eq!(
        rejected(
            "1.5 response_fn_1\n",
            [1, 1],
            &[],
            ResultsFormat::StandardLabeled
        ),
        "-- Missing function value(s): \"response_fn_2\"."
    );
}

// ---- m: metadata ----

#[test]
fn m01_metadata_ok() {
    let text = "1.5 response_fn_1\n2.5 response_fn_2\n42 cost\n0.5 walltime\n";
    match read_with(text, [1, 1], &["cost", "walltime"], ResultsFormat::Standard) {
        Ok(ResultsOutcome::Values(r)) => {
            assert_eq!(values(&r), BASE);
            let md: Vec<Option<f64>> = r.metadata.iter().map(|m| m.value).collect();
            assert_eq!(md, [Some(42.0), Some(0.5)]);
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn m02_metadata_missing() {
    assert_eq!(
        rejected(
            "1.5 response_fn_1\n2.5 response_fn_2\n",
            [1, 1],
            &["cost", "walltime"],
            ResultsFormat::Standard
        ),
        "-- Expected 4 function value(s) but found 2."
    );
}

#[test]
fn metadata_after_hessians_when_derivatives_requested() {
    // Response::read_core: values, gradients, Hessians, then metadata.
    let text = format!("1.5\n2.5\n{GRADS}42 cost\n");
    match read_with(&text, [3, 3], &["cost"], ResultsFormat::Standard) {
        Ok(ResultsOutcome::Values(r)) => assert_eq!(r.metadata[0].value, Some(42.0)),
        other => panic!("{other:?}"),
    }
    let text = format!("1.5\n2.5\n42 cost\n{GRADS}");
    assert_eq!(
        rejected(&text, [3, 3], &["cost"], ResultsFormat::Standard),
        "-- Expected 2 function value(s) but found 3.\n-- Expected 1 function value(s) but found 0."
    );
}

// ---- writing ----

fn filled(asv: &[u8], with_md: bool) -> Responses {
    let reqs: Vec<FunctionRequest> = asv
        .iter()
        .enumerate()
        .map(|(i, &a)| FunctionRequest {
            label: format!("response_fn_{}", i + 1),
            asv: a,
        })
        .collect();
    let md: Vec<String> = if with_md { vec!["cost".into()] } else { vec![] };
    let mut r = Responses::new(&reqs, &md, 2);
    for (i, f) in r.functions.iter_mut().enumerate() {
        let k = i as f64;
        f.value = Some(1.5 + k);
        f.gradient = Some(vec![0.1 + k, 0.2 + k]);
        f.hessian = Some(vec![vec![2.0 + k, 0.5], vec![0.5, 3.0 + k]]);
    }
    for m in &mut r.metadata {
        m.value = Some(42.0);
    }
    r
}

const V1: &str = "    1.5000000000000000e0 response_fn_1\n";
const G1: &str = "[ 1.0000000000000001e-1 2.0000000000000001e-1 ]\n";
const H1: &str = "[[ 2.0000000000000000e0 5.0000000000000000e-1\n   5.0000000000000000e-1 3.0000000000000000e0 ]]\n";

#[test]
fn write_each_asv_code_golden() {
    // `{:.16e}` of 0.1 is 1.0000000000000001e-1 (the exact double is 0.1000000000000000055…).
    let cases: [(u8, String); 8] = [
        (0, String::new()),
        (1, V1.to_string()),
        (2, G1.to_string()),
        (3, format!("{V1}{G1}")),
        (4, H1.to_string()),
        (5, format!("{V1}{H1}")),
        (6, format!("{G1}{H1}")),
        (7, format!("{V1}{G1}{H1}")),
    ];
    for (asv, want) in cases {
        let r = filled(&[asv], false);
        assert_eq!(
            write_results(&r, ResultsFormat::Standard).unwrap(),
            want,
            "ASV {asv}"
        );
        // And Dakota's reader takes it back bit for bit.
        let text = write_results(&r, ResultsFormat::Standard).unwrap();
        match read_results(
            &text,
            &[FunctionRequest {
                label: "response_fn_1".into(),
                asv,
            }],
            &[],
            2,
            ResultsFormat::Standard,
        ) {
            Ok(ResultsOutcome::Values(back)) => {
                let f = &back.functions[0];
                let o = &r.functions[0];
                assert_eq!(f.value, o.value.filter(|_| asv & 1 != 0));
                assert_eq!(f.gradient, o.gradient.clone().filter(|_| asv & 2 != 0));
                assert_eq!(f.hessian, o.hessian.clone().filter(|_| asv & 4 != 0));
            }
            other => panic!("ASV {asv}: {other:?}"),
        }
    }
}

#[test]
fn write_mixed_asvs_golden() {
    let r = filled(&[1, 2], false);
    let want =
        "    1.5000000000000000e0 response_fn_1\n[ 1.1000000000000001e0 1.2000000000000000e0 ]\n";
    assert_eq!(write_results(&r, ResultsFormat::Standard).unwrap(), want);
    let r = filled(&[1, 0], false);
    assert_eq!(write_results(&r, ResultsFormat::Standard).unwrap(), V1);
    let r = filled(&[3, 3], false);
    let want = format!(
        "{V1}    2.5000000000000000e0 response_fn_2\n{G1}[ 1.1000000000000001e0 1.2000000000000000e0 ]\n"
    );
    assert_eq!(write_results(&r, ResultsFormat::Standard).unwrap(), want);
}

#[test]
fn write_labeled_and_metadata_golden() {
    let r = filled(&[1, 1], true);
    let want =
        format!("{V1}    2.5000000000000000e0 response_fn_2\n    4.2000000000000000e1 cost\n");
    assert_eq!(
        write_results(&r, ResultsFormat::StandardLabeled).unwrap(),
        want
    );
    // With derivatives the metadata go last.
    let r = filled(&[2, 0], true);
    let want = format!("{G1}    4.2000000000000000e1 cost\n");
    assert_eq!(
        write_results(&r, ResultsFormat::StandardLabeled).unwrap(),
        want
    );
}

#[test]
fn write_json_golden() {
    let r = filled(&[7, 1], true);
    let want = "{\n  \"functions\": {\n    \"response_fn_1\": 1.5000000000000000e0,\n    \"response_fn_2\": 2.5000000000000000e0\n  },\n  \"gradients\": {\n    \"response_fn_1\": [1.0000000000000001e-1, 2.0000000000000001e-1]\n  },\n  \"hessians\": {\n    \"response_fn_1\": [[2.0000000000000000e0, 5.0000000000000000e-1], [5.0000000000000000e-1, 3.0000000000000000e0]]\n  },\n  \"metadata\": {\n    \"cost\": 4.2000000000000000e1\n  }\n}\n";
    let text = write_results(&r, ResultsFormat::Json).unwrap();
    assert_eq!(text, want);
    let md = vec!["cost".to_string()];
    let reqs: Vec<FunctionRequest> = r
        .functions
        .iter()
        .map(|f| FunctionRequest {
            label: f.label.clone(),
            asv: f.asv,
        })
        .collect();
    match read_results(&text, &reqs, &md, 2, ResultsFormat::Json) {
        Ok(ResultsOutcome::Values(back)) => {
            assert_eq!(back.functions[0], r.functions[0]);
            assert_eq!(back.functions[1].value, Some(2.5));
            assert_eq!(back.metadata, r.metadata);
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn write_fail_and_batch() {
    assert_eq!(write_fail(ResultsFormat::Standard), "FAIL\n");
    assert_eq!(write_fail(ResultsFormat::Json), "{\"fail\": true}\n");
    assert!(is_fail(
        &write_fail(ResultsFormat::Standard),
        ResultsFormat::Standard
    ));
    assert!(is_fail(
        &write_fail(ResultsFormat::Json),
        ResultsFormat::Json
    ));
    let a = filled(&[1], false);
    let b = filled(&[1], false);
    let text = write_results_batch(
        &[BatchEntry::Responses(&a), BatchEntry::Responses(&b)],
        ResultsFormat::Standard,
    )
    .unwrap();
    assert_eq!(text, format!("{}#\n{V1}", V1));
    let text = write_results_batch(
        &[BatchEntry::Responses(&a), BatchEntry::Fail],
        ResultsFormat::Json,
    )
    .unwrap();
    assert!(text.starts_with("[\n{\n  \"functions\""));
    assert!(text.ends_with("},\n{\"fail\": true}\n]\n"));
    assert_eq!(
        write_results_batch(&[BatchEntry::Fail], ResultsFormat::Standard),
        Err(ResultsError::FailInStandardBatch { index: 1 })
    );
}

#[test]
fn write_validation_errors() {
    let mut r = filled(&[3, 1], false);
    r.functions[1].value = None;
    let err = write_results(&r, ResultsFormat::Standard).unwrap_err();
    assert_eq!(
        err.to_string(),
        "function 2 'response_fn_2': ASV 1 requests the value but none was provided"
    );
    let mut r = filled(&[3], false);
    r.functions[0].gradient = Some(vec![1.0]);
    assert!(matches!(
        write_results(&r, ResultsFormat::Json),
        Err(ResultsError::GradientLength {
            expected: 2,
            found: 1,
            ..
        })
    ));
    let mut r = filled(&[1], false);
    r.functions[0].value = Some(f64::NAN);
    assert!(matches!(
        write_results(&r, ResultsFormat::Standard),
        Err(ResultsError::NonFinite {
            part: Part::Value,
            ..
        })
    ));
    let mut r = filled(&[4], false);
    r.functions[0].hessian = Some(vec![vec![1.0, 2.0]]);
    assert!(matches!(
        write_results(&r, ResultsFormat::Standard),
        Err(ResultsError::HessianShape { .. })
    ));
    let mut r = filled(&[1], true);
    r.metadata[0].value = None;
    assert!(matches!(
        write_results(&r, ResultsFormat::Standard),
        Err(ResultsError::MissingMetadata { .. })
    ));
    let mut r = filled(&[1], false);
    r.functions[0].label = "[x".into();
    assert!(matches!(
        write_results(&r, ResultsFormat::StandardLabeled),
        Err(ResultsError::UnwritableLabel { .. })
    ));
    // In plain standard format the unreadable label is simply left out.
    assert_eq!(
        write_results(&r, ResultsFormat::Standard).unwrap(),
        "    1.5000000000000000e0\n"
    );
}

#[test]
fn write_flushes_subnormals() {
    let mut r = filled(&[3], false);
    r.functions[0].value = Some(1e-310);
    r.functions[0].gradient = Some(vec![-5e-324, f64::MIN_POSITIVE]);
    let text = write_results(&r, ResultsFormat::Standard).unwrap();
    assert_eq!(
        text,
        "    0.0000000000000000e0 response_fn_1\n[ 0.0000000000000000e0 2.2250738585072014e-308 ]\n"
    );
    // Dakota would have aborted on the unflushed value (s20e).
    assert!(matches!(
        read_results(
            "1e-310\n[ 0 0 ]\n",
            &req([3, 0])[..1],
            &[],
            2,
            ResultsFormat::Standard
        ),
        Err(ResultsReadError::Abort(_))
    ));
}
