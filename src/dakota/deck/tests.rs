//! Tests against outside truth: the deck files in `tests/data/decks/` (their
//! text is the truth for every asserted value and line), Dakota's documented
//! defaults, and the exact arithmetic of the list abbreviations.

use super::*;
use proptest::prelude::*;

fn corpus(path: &str) -> String {
    let full = format!("{}/tests/data/decks/{path}", env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(&full).unwrap_or_else(|e| panic!("cannot read {full}: {e}"))
}

/// 1-based line of the first occurrence of `needle` in `text`.
fn line_of(text: &str, needle: &str) -> usize {
    text.lines()
        .position(|l| l.contains(needle))
        .map(|i| i + 1)
        .unwrap_or_else(|| panic!("`{needle}` not in text"))
}

fn good(path: &str) -> (String, CalibrationDeck) {
    let text = corpus(path);
    let deck = parse_deck(&text).unwrap_or_else(|e| panic!("{path}: {e}"));
    (text, deck)
}

fn numerical(deck: &CalibrationDeck) -> &NumericalGradients {
    match &deck.responses.gradients {
        Gradients::Numerical(n) => n,
        other => panic!("expected numerical gradients, got {other:?}"),
    }
}

// ----------------------------------------------------------------------------
// tokenizer
// ----------------------------------------------------------------------------

#[test]
fn tokenizer_lines_quotes_comments_separators() {
    let text = "method, # comment 'not a string'\n  max_iterations=5 x\n'a b' \"it's\"\n";
    let t = tokenize(text).unwrap();
    let got: Vec<(usize, TokenKind, &str)> = t
        .iter()
        .map(|t| (t.line, t.kind, t.text.as_str()))
        .collect();
    assert_eq!(
        got,
        vec![
            (1, TokenKind::Word, "method"),
            (2, TokenKind::Word, "max_iterations"),
            (2, TokenKind::Word, "5"),
            (2, TokenKind::Word, "x"),
            (3, TokenKind::Quoted, "a b"),
            (3, TokenKind::Quoted, "it's"),
        ]
    );
}

#[test]
fn tokenizer_hash_inside_quotes_is_text_and_backslash_continuation_is_blank() {
    let t = tokenize("a 'x#1' \\\n b \\   # trailing comment\n c d\\e").unwrap();
    let words: Vec<&str> = t.iter().map(|t| t.text.as_str()).collect();
    assert_eq!(words, vec!["a", "x#1", "b", "c", "d\\e"]);
    assert_eq!(t[2].line, 2);
    assert_eq!(t[3].line, 3);
}

#[test]
fn tokenizer_star_and_colon_are_tokens() {
    let t = tokenize("3*-2.0 0:0.5:1").unwrap();
    let kinds: Vec<TokenKind> = t.iter().map(|t| t.kind).collect();
    use TokenKind::*;
    assert_eq!(
        kinds,
        vec![Word, Star, Word, Word, Colon, Word, Colon, Word]
    );
}

#[test]
fn tokenizer_rejects_unterminated_and_typographic_quotes() {
    let e = tokenize("a\n 'open string\n'x'").unwrap_err();
    assert_eq!((e.kind, e.line), (DeckErrorKind::Syntax, 2));
    assert!(e.message.contains("unterminated string"), "{e}");
    let e = tokenize("descriptors \u{2019}x\u{2019}").unwrap_err();
    assert_eq!(e.kind, DeckErrorKind::Syntax);
    assert!(e.message.contains("typographic quotes"), "{e}");
}

#[test]
fn crlf_deck_parses_like_lf_deck() {
    let lf = corpus("good/k03_freeform_data.in");
    let crlf = lf.replace('\n', "\r\n");
    assert_eq!(parse_deck(&lf).unwrap(), parse_deck(&crlf).unwrap());
}

// ----------------------------------------------------------------------------
// list abbreviations (manual, "Specifying Arguments")
// ----------------------------------------------------------------------------

fn lower_bounds_of(list: &str, n: usize) -> Vec<f64> {
    let deck = format!(
        "method nl2sol variables continuous_design {n} lower_bounds {list} \
         interface analysis_drivers 'd' fork \
         responses calibration_terms 1 analytic_gradients no_hessians"
    );
    parse_deck(&deck)
        .unwrap_or_else(|e| panic!("{list}: {e}"))
        .variables
        .lower_bounds
}

#[test]
fn list_repetition_and_sequences_expand_exactly() {
    assert_eq!(lower_bounds_of("3*-2.0", 3), vec![-2.0; 3]);
    assert_eq!(lower_bounds_of("3 * -2.0", 3), vec![-2.0; 3]);
    assert_eq!(lower_bounds_of("-3:-1", 3), vec![-3.0, -2.0, -1.0]);
    assert_eq!(lower_bounds_of("0 : 0.5 : 1", 3), vec![0.0, 0.5, 1.0]);
    assert_eq!(lower_bounds_of("5:-2:1", 3), vec![5.0, 3.0, 1.0]);
    // Manual example: 2*0.0:0.1:1.0 is the 11-point sequence twice. The
    // values are L + k*S, so compare against exactly that formula.
    let v = lower_bounds_of("2*0.0:0.1:1.0", 22);
    let seq: Vec<f64> = (0..11).map(|k| k as f64 * 0.1).collect();
    assert_eq!(v[..11], seq[..]);
    assert_eq!(v[11..], seq[..]);
    // Mixed with plain numbers and commas.
    assert_eq!(
        lower_bounds_of("1, 2*7, 8:9", 5),
        vec![1.0, 7.0, 7.0, 8.0, 9.0]
    );
}

#[test]
fn list_abbreviation_errors() {
    let deck = |list: &str| {
        format!(
            "method nl2sol variables continuous_design 2 lower_bounds {list} \
             interface analysis_drivers 'd' responses calibration_terms 1 analytic_gradients no_hessians"
        )
    };
    for (list, fragment) in [
        ("0.5*2 1", "repeat count"),
        ("* 2 1", "must follow a number"),
        ("1:0:5", "empty or unbounded"),
        ("1:-1:5", "empty or unbounded"),
        ("1 2:", "must be followed by a number"),
        ("20000000*1", "repeat count"),
    ] {
        let e = parse_deck(&deck(list)).unwrap_err();
        assert!(e.message.contains(fragment), "{list}: {e}");
        assert_eq!(e.keyword, "lower_bounds", "{list}: {e}");
    }
}

#[test]
fn malformed_numbers_and_unknown_words_are_named() {
    let deck = |list: &str| {
        format!(
            "method nl2sol\nvariables continuous_design 2\n lower_bounds {list}\n\
             interface analysis_drivers 'd' responses calibration_terms 1 analytic_gradients no_hessians"
        )
    };
    for bad in ["1 5e", "1 1d0", "1 0x10", "1 -"] {
        let e = parse_deck(&deck(bad)).unwrap_err();
        let word = bad.split(' ').nth(1).unwrap();
        assert_eq!((e.line, e.keyword.as_str()), (3, word), "{bad}: {e}");
        assert!(e.message.contains("not a valid number"), "{bad}: {e}");
    }
    // An unknown word lists what is allowed in the open scopes.
    let e = parse_deck(&deck("1 2 lower_bnds 3")).unwrap_err();
    assert_eq!(e.kind, DeckErrorKind::UnknownKeyword);
    assert!(
        e.message
            .contains("allowed here: initial_point, lower_bounds, upper_bounds, scale_types, scales, descriptors, id_variables, continuous_design"),
        "{e}"
    );
}

// ----------------------------------------------------------------------------
// good corpus
// ----------------------------------------------------------------------------

#[test]
fn rosen_opt_nls_reference_example() {
    let (_, d) = good("good/rosen_opt_nls.in");
    assert_eq!(
        d.environment.tabular_data,
        Some(TabularData {
            file: "rosen_opt_nls.dat".into(),
            format: TabularFormat::ANNOTATED
        })
    );
    assert_eq!(d.method.max_iterations, Some(100));
    assert_eq!(d.method.convergence_tolerance, Some(1e-4));
    assert_eq!(d.model, Some(SingleModel::default()));
    assert_eq!(d.variables.initial_point, vec![-1.2, 1.0]);
    assert_eq!(d.variables.lower_bounds, vec![-2.0, -2.0]);
    assert_eq!(d.variables.upper_bounds, vec![2.0, 2.0]);
    assert_eq!(d.variables.descriptors, vec!["x1", "x2"]);
    assert_eq!(d.interface.analysis_drivers, vec!["rosenbrock"]);
    assert_eq!(d.responses.calibration_terms, 2);
    assert_eq!(d.responses.gradients, Gradients::Analytic);
    assert!(d.warnings.is_empty(), "{:?}", d.warnings);
}

#[test]
fn nl2test_style_commas_tags_and_minus_one() {
    let (_, d) = good("good/nl2test_style.in");
    assert_eq!(d.method.output, OutputLevel::Silent);
    assert_eq!(d.method.convergence_tolerance, Some(-1.0));
    // -1 means NL2SOL's internal default: nothing is passed on.
    assert_eq!(d.method.effective_convergence_tolerance(), None);
    assert!(d.method.speculative);
    assert_eq!(d.variables.initial_point, vec![0.5, 1.5, -1.0, 0.01, 0.02]);
    assert_eq!(d.variables.lower_bounds, vec![f64::NEG_INFINITY; 5]);
    assert_eq!(d.responses.calibration_terms, 33);
    assert_eq!(d.responses.descriptors.len(), 33);
    assert_eq!(d.responses.descriptors[32], "least_sq_term_33");
}

#[test]
fn textbook_datafile_freeform_and_file_tag() {
    let (text, d) = good("good/textbook_nls_datafile.in");
    assert_eq!(d.method.max_iterations, Some(50));
    assert_eq!(d.method.convergence_tolerance, Some(1e-8));
    assert_eq!(d.variables.lower_bounds, vec![0.5, -2.9]);
    assert_eq!(d.variables.upper_bounds, vec![5.8, 2.9]);
    assert_eq!(d.interface.parameters_file.as_deref(), Some("text_book.in"));
    assert_eq!(d.interface.results_file.as_deref(), Some("text_book.out"));
    assert!(d.interface.file_tag);
    assert!(!d.interface.file_save, "file_save is commented out");
    assert_eq!(
        d.responses.calibration_data,
        Some(CalibrationDataSpec {
            line: line_of(&text, "calibration_data_file"),
            file: "dakota_users_textbook_nls_datafile.lsq.dat".into(),
            format: DataFileFormat::FREEFORM,
            num_experiments: 1,
            variance_types: vec![],
        })
    );
}

#[test]
fn k03_freeform_data_deck_and_file() {
    let (_, d) = good("good/k03_freeform_data.in");
    assert_eq!(
        d.environment,
        Environment {
            tabular_data: Some(TabularData {
                file: "k03.dat".into(),
                format: TabularFormat::FREEFORM
            }),
            output_precision: Some(12),
            ..Environment::default()
        }
    );
    assert_eq!(d.method.convergence_tolerance, Some(1e-10));
    assert_eq!(d.method.effective_max_function_evaluations(), 200);
    assert_eq!(d.method.effective_max_iterations(), DEFAULT_MAX_ITERATIONS);
    assert_eq!(d.variables.initial_point, vec![0.0, 0.0]);
    assert_eq!(
        d.interface.analysis_drivers,
        vec!["python3 linear_driver.py"]
    );
    let g = numerical(&d);
    assert_eq!(
        g.source,
        GradientSource::Dakota {
            ignore_bounds: false
        }
    );
    assert_eq!(g.interval, IntervalType::Forward);
    assert_eq!(g.step_size, vec![1e-6]);
    assert_eq!(g.step_for(1), 1e-6);
    let data = d.responses.parse_data(&corpus("data/k03_exp.dat")).unwrap();
    assert_eq!(data.observations, vec![vec![1.1, 2.9, 5.2, 6.8]]);
    assert_eq!(data.variances, vec![vec![None; 4]]);
}

#[test]
fn k04_calibration_data_block_annotated() {
    let (text, d) = good("good/k04_calibration_data_block.in");
    let spec = d.responses.calibration_data.clone().unwrap();
    assert_eq!(spec.file, "exp_annot.dat");
    assert_eq!(spec.line, line_of(&text, "scalar_data_file"));
    assert_eq!(spec.format, DataFileFormat::ANNOTATED);
    assert_eq!(spec.num_experiments, 1);
    // The same data as k03, so Dakota gave the same answer (docs/dakota-protocol.md k04).
    let data = d
        .responses
        .parse_data(&corpus("data/k04_exp_annot.dat"))
        .unwrap();
    assert_eq!(data.observations, vec![vec![1.1, 2.9, 5.2, 6.8]]);
    // Defaults for an unspecified numerical_gradients: dakota, forward,
    // relative, 0.001 (DataResponses.cpp, Model.cpp).
    let g = numerical(&d);
    assert_eq!(
        (g.source, g.interval, g.step_type, g.step_size.clone()),
        (
            GradientSource::Dakota {
                ignore_bounds: false
            },
            IntervalType::Forward,
            FdStepType::Relative,
            vec![0.001]
        )
    );
}

#[test]
fn k07_two_experiments_with_scalar_variance() {
    let (_, d) = good("good/k07_two_experiments.in");
    let spec = d.responses.calibration_data.clone().unwrap();
    assert_eq!(
        spec.format,
        DataFileFormat {
            header: true,
            exp_id: false
        }
    );
    assert_eq!(spec.num_experiments, 2);
    assert_eq!(spec.variance_types, vec![VarianceType::Scalar; 4]);
    let g = numerical(&d);
    assert_eq!(g.interval, IntervalType::Central);
    assert_eq!(g.step_size, vec![1e-5, 2e-5]);
    assert_eq!(g.step_for(1), 2e-5);
    let data = d
        .responses
        .parse_data(&corpus("data/k07_exp2.dat"))
        .unwrap();
    assert_eq!(
        data.observations,
        vec![vec![1.1, 2.9, 5.2, 6.8], vec![1.0, 3.1, 4.9, 7.2]]
    );
    assert_eq!(
        data.variances,
        vec![
            vec![Some(0.01), Some(0.01), Some(0.01), Some(0.04)],
            vec![Some(0.02), Some(0.02), Some(0.02), Some(0.08)]
        ]
    );
}

#[test]
fn k05_weights_and_nl2sol_tolerances() {
    let (_, d) = good("good/k05_weights.in");
    assert_eq!(d.responses.weights, Some(vec![1.0, 1.0, 1.0, 100.0]));
    let m = &d.method;
    assert_eq!(m.x_conv_tol, Some(1e-7));
    assert_eq!(m.false_conv_tol, Some(1e-13));
    assert_eq!(m.initial_trust_radius, Some(2.0));
    assert_eq!(m.singular_radius, Some(0.5));
    assert_eq!(m.singular_conv_tol, Some(1e-11));
    assert_eq!(m.absolute_conv_tol, Some(0.05));
    assert_eq!(m.function_precision, Some(1e-12));
    assert!(m.regression_diagnostics);
    assert_eq!(
        m.effective_convergence_tolerance(),
        Some(DEFAULT_CONVERGENCE_TOLERANCE)
    );
    assert_eq!(d.variables.lower_bounds, vec![f64::NEG_INFINITY; 2]);
    assert_eq!(d.variables.upper_bounds, vec![10.0, 1.5]);
}

#[test]
fn k06_primary_scales_scaling_and_vendor_gradients() {
    let (_, d) = good("good/k06_primary_scales.in");
    assert!(d.method.scaling);
    assert_eq!(d.method.output, OutputLevel::Verbose);
    assert_eq!(d.responses.primary_scales, Some(vec![2.0; 4]));
    assert_eq!(d.variables.scale_types, vec![ScaleType::Value; 2]);
    assert_eq!(d.variables.scales, vec![2.0, 4.0]);
    assert_eq!(numerical(&d).source, GradientSource::Vendor);
}

#[test]
fn full_interface_every_option_and_pointers() {
    let (_, d) = good("good/full_interface.in");
    assert_eq!(
        d.environment,
        Environment {
            tabular_data: Some(TabularData {
                file: "full.dat".into(),
                format: TabularFormat {
                    header: true,
                    eval_id: true,
                    interface_id: false
                }
            }),
            output_precision: None,
            top_method_pointer: Some("NLS".into()),
            output_file: Some("dakota.out".into()),
            error_file: Some("dakota.err".into()),
            write_restart: Some("dakota.rst".into()),
            check: false,
        }
    );
    assert_eq!(d.method.id.as_deref(), Some("NLS"));
    assert_eq!(d.method.model_pointer.as_deref(), Some("M1"));
    assert_eq!(d.method.final_solutions, Some(1));
    assert_eq!(
        d.model,
        Some(SingleModel {
            id: Some("M1".into()),
            interface_pointer: Some("I1".into()),
            variables_pointer: Some("V1".into()),
            responses_pointer: Some("R1".into()),
            hierarchical_tagging: true,
        })
    );
    assert_eq!(d.variables.descriptors, vec!["E_mod", "nu", "l_mcst"]);
    assert_eq!(d.variables.initial_point, vec![1.0, 2.0, 3.0]);
    let i = &d.interface;
    assert_eq!(
        *i,
        Interface {
            id: Some("I1".into()),
            analysis_drivers: vec!["mlsm dakota --config base.toml".into(), "post.sh".into()],
            analysis_components: Vec::new(),
            parameters_file: Some("params.json".into()),
            results_file: Some("results.json".into()),
            file_tag: true,
            file_save: true,
            parameters_format: ParamsFormat::Json,
            results_format: ResultsFormat::Json,
            work_directory: Some(WorkDirectory {
                named: Some("wd".into()),
                directory_tag: true,
                directory_save: true,
                link_files: vec!["base.toml".into(), "mesh".into()],
                copy_files: vec!["template.in".into()],
                replace: false,
            }),
            allow_existing_results: true,
            failure_capture: FailureCapture::Recover(vec![99.0, 98.0]),
            deactivate: Deactivate {
                active_set_vector: true,
                evaluation_cache: true,
                strict_cache_equality: true,
                cache_tolerance: Some(1e-12),
                restart_file: true,
            },
            concurrency: Concurrency::Asynchronous {
                evaluation_concurrency: Some(2)
            },
        }
    );
    assert!(i.effective_file_tag());
    assert_eq!(d.responses.descriptors, vec!["c_p", "c_s"]);
    let g = numerical(&d);
    assert_eq!(
        g.source,
        GradientSource::Dakota {
            ignore_bounds: true
        }
    );
    assert_eq!(g.step_type, FdStepType::Absolute);
    assert_eq!(g.interval, IntervalType::Central);
    assert_eq!(g.step_size, vec![1e-4]);
    assert!(d.warnings.is_empty(), "{:?}", d.warnings);
}

#[test]
fn defaults_are_dakotas() {
    let (text, d) = good("good/defaults_minimal.in");
    // Vgen_ContinuousDes: 0 repaired into [l, u]: l = 0.5 > 0 -> 0.5;
    // u = -1 < 0 -> -1; [-1, 1] contains 0 -> 0.
    assert_eq!(d.variables.initial_point, vec![0.5, -1.0, 0.0]);
    assert_eq!(d.variables.descriptors, vec!["cdv_1", "cdv_2", "cdv_3"]);
    assert!(d.variables.scale_types.is_empty() && d.variables.scales.is_empty());
    assert_eq!(
        d.responses.descriptors,
        vec!["least_sq_term_1", "least_sq_term_2"]
    );
    assert_eq!(d.responses.weights, None);
    assert_eq!(d.responses.calibration_data, None);
    assert_eq!(d.environment, Environment::default());
    assert_eq!(d.model, None);
    let m = &d.method;
    assert_eq!(m.output, OutputLevel::Normal);
    assert_eq!(m.effective_convergence_tolerance(), Some(1e-4));
    assert_eq!(m.effective_max_iterations(), 100);
    assert_eq!(m.effective_max_function_evaluations(), 1000);
    assert_eq!(m.effective_function_precision(), 1e-10);
    assert_eq!(m.effective_x_conv_tol(), None);
    assert_eq!(m.covariance, 0);
    let i = &d.interface;
    assert_eq!(i.parameters_file, None);
    assert_eq!(i.parameters_format, ParamsFormat::Standard);
    assert_eq!(i.results_format, ResultsFormat::Standard);
    assert_eq!(i.failure_capture, FailureCapture::Abort);
    assert_eq!(i.concurrency, Concurrency::Synchronous);
    assert_eq!(i.work_directory, None);
    assert!(!i.effective_file_tag());
    assert_eq!(numerical(&d).step_size, vec![0.001]);
    // `fork` omitted: assumed, with a warning naming the interface line.
    assert_eq!(
        d.warnings,
        vec![DeckWarning {
            line: line_of(&text, "interface"),
            keyword: "interface".into(),
            message: "no interface type given; assuming `fork`".into(),
        }]
    );
}

#[test]
fn syntax_edge_cases_deck() {
    let (_, d) = good("good/syntax_edge_cases.in");
    assert_eq!(d.method.max_iterations, Some(7));
    assert_eq!(d.variables.lower_bounds, vec![-2.0; 3]);
    assert_eq!(d.variables.upper_bounds, vec![2.0; 3]);
    assert_eq!(d.variables.initial_point, vec![0.0, 0.5, 1.0]);
    assert_eq!(d.variables.descriptors, vec!["x#1", "it's", "T[K]"]);
    assert_eq!(
        d.interface.analysis_drivers,
        vec!["driver --flag 'a b' # not a comment"]
    );
    assert_eq!(d.interface.parameters_format, ParamsFormat::Aprepro);
    assert_eq!(d.interface.results_format, ResultsFormat::StandardLabeled);
    assert_eq!(
        d.interface.concurrency,
        Concurrency::Batch { size: Some(3) }
    );
    assert_eq!(d.interface.failure_capture, FailureCapture::Continuation);
    assert_eq!(d.responses.descriptors, vec!["r:1", "f=2"]);
    assert_eq!(numerical(&d).step_size, vec![1e-3; 3]);
}

#[test]
fn method_unknowns_are_warnings_with_lines() {
    let (text, d) = good("good/method_unknowns.in");
    let got: Vec<(usize, &str)> = d
        .warnings
        .iter()
        .map(|w| (w.line, w.keyword.as_str()))
        .collect();
    assert_eq!(
        got,
        vec![
            (line_of(&text, "gradient_tolerance"), "gradient_tolerance"),
            (line_of(&text, "search_method"), "search_method"),
            (line_of(&text, "search_method"), "trust_region"),
            (line_of(&text, "variable_tolerance"), "variable_tolerance"),
            (line_of(&text, "covariance"), "covariance"),
            (line_of(&text, "asynchronous"), "asynchronous"),
            (line_of(&text, "graphics"), "graphics"),
        ]
    );
    assert!(d.warnings[0].message.contains("optpp_cg"));
    assert!(d.warnings[1].message.contains("optpp_fd_newton"));
    assert!(d.warnings[4].message.contains("-parser nidr"));
    assert!(d.warnings[5].message.contains("enabling file_tag"));
    assert_eq!(d.method.covariance, 1);
    // The values after unknown keywords were skipped, not misread.
    assert_eq!(d.method.convergence_tolerance, None);
    assert!(d.interface.effective_file_tag() && !d.interface.file_tag);
    assert_eq!(d.interface.parameters_format, ParamsFormat::Aprepro);
    assert_eq!(d.interface.results_format, ResultsFormat::StandardLabeled);
}

#[test]
fn keyword_order_inside_nested_scopes_is_free() {
    // `id_variables` closes the continuous_design scope; `initial_point`
    // after it re-opens it because its parent was already given.
    let deck = "method nl2sol variables continuous_design 2 descriptors 'p' 'q' \
                id_variables 'V' initial_point 1 2 \
                interface fork analysis_drivers 'd' \
                responses no_hessians analytic_gradients calibration_terms 1";
    let d = parse_deck(deck).unwrap();
    assert_eq!(d.variables.initial_point, vec![1.0, 2.0]);
    assert_eq!(d.variables.id.as_deref(), Some("V"));
}

// ----------------------------------------------------------------------------
// bad corpus
// ----------------------------------------------------------------------------

#[test]
fn base_of_bad_corpus_is_valid() {
    let (_, d) = good("bad/base.in");
    assert_eq!(d.responses.calibration_terms, 4);
}

/// 1-based line of the n-th line whose trimmed text starts with `needle`;
/// `needle#n` selects the n-th such line (default the first).
fn line_starting(text: &str, locator: &str) -> usize {
    let (needle, nth) = match locator.rsplit_once('#') {
        Some((n, k)) => (n, k.parse::<usize>().unwrap()),
        None => (locator, 1),
    };
    text.lines()
        .enumerate()
        .filter(|(_, l)| l.trim_start().starts_with(needle))
        .nth(nth - 1)
        .map(|(i, _)| i + 1)
        .unwrap_or_else(|| panic!("no line starting with `{needle}`"))
}

/// (file, kind, start of the expected line (`""` = whole deck),
///  keyword, message fragment)
const BAD: &[(&str, DeckErrorKind, &str, &str, &str)] = {
    use DeckErrorKind::*;
    &[
        (
            "missing_method",
            MissingBlock,
            "",
            "method",
            "no `method` block",
        ),
        (
            "missing_responses",
            MissingBlock,
            "",
            "responses",
            "no `responses` block",
        ),
        (
            "missing_variables",
            MissingBlock,
            "",
            "variables",
            "no `variables` block",
        ),
        (
            "missing_interface",
            MissingBlock,
            "",
            "interface",
            "no `interface` block",
        ),
        (
            "two_methods",
            Duplicate,
            "method#2",
            "method",
            "two methods",
        ),
        (
            "initial_point_count",
            CountMismatch,
            "initial_point",
            "initial_point",
            "1 value(s) given, but `continuous_design 2`",
        ),
        (
            "continuous_design_count",
            CountMismatch,
            "initial_point",
            "initial_point",
            "2 value(s) given, but `continuous_design 3`",
        ),
        (
            "response_descriptors_count",
            CountMismatch,
            "descriptors 'y1'",
            "descriptors",
            "3 value(s) given, but `calibration_terms 4`",
        ),
        (
            "lower_above_upper",
            Bounds,
            "upper_bounds",
            "upper_bounds",
            "lower bound -10 exceeds upper bound -20 for variable 2 (`b`)",
        ),
        (
            "initial_outside_bounds",
            Bounds,
            "initial_point",
            "initial_point",
            "initial point 11 of variable 2 (`b`) is outside its bounds [-10, 10]",
        ),
        (
            "missing_driver",
            MissingKeyword,
            "interface",
            "interface",
            "needs `analysis_drivers",
        ),
        (
            "system_interface",
            Unsupported,
            "system",
            "system",
            "supports `fork` only",
        ),
        (
            "direct_interface",
            Unsupported,
            "direct",
            "direct",
            "can only `fork` external drivers",
        ),
        (
            "analytic_hessians",
            Unsupported,
            "analytic_hessians",
            "analytic_hessians",
            "must say `no_hessians`",
        ),
        (
            "missing_hessians",
            MissingKeyword,
            "responses",
            "responses",
            "needs `no_hessians`",
        ),
        (
            "no_gradients",
            Unsupported,
            "no_gradients",
            "no_gradients",
            "NL2SOL needs gradients",
        ),
        (
            "missing_gradients",
            MissingKeyword,
            "responses",
            "responses",
            "needs a gradient specification",
        ),
        (
            "unknown_keyword",
            UnknownKeyword,
            "descriptor_list",
            "descriptor_list",
            "unknown or unsupported keyword in the `variables` block",
        ),
        (
            "abbreviation",
            UnknownKeyword,
            "continuous_des",
            "continuous_des",
            "did you mean `continuous_design`?",
        ),
        (
            "other_method",
            Unsupported,
            "optpp_g_newton",
            "optpp_g_newton",
            "runs `nl2sol` and the list, vector",
        ),
        (
            "no_method_name",
            MissingKeyword,
            "method",
            "method",
            "names no method",
        ),
        (
            "unterminated_string",
            Syntax,
            "analysis_drivers",
            "'python3 driver.py",
            "unterminated string",
        ),
        (
            "typographic_quotes",
            Syntax,
            "descriptors",
            "\u{2019}",
            "typographic quotes",
        ),
        (
            "duplicate_keyword",
            Duplicate,
            "cdv_lower_bounds",
            "cdv_lower_bounds",
            "given twice (first as `lower_bounds` on line 19)",
        ),
        (
            "descriptor_whitespace",
            BadValue,
            "descriptors",
            "descriptors",
            "Descriptor 'with space' contains whitespace",
        ),
        (
            "descriptor_number",
            BadValue,
            "descriptors",
            "descriptors",
            "Descriptor '1e5' cannot be a number",
        ),
        (
            "descriptor_duplicate",
            BadValue,
            "descriptors",
            "descriptors",
            "Duplicate variable descriptor 'a'",
        ),
        (
            "primary_scale_types",
            Unsupported,
            "primary_scale_types",
            "primary_scale_types",
            "use `primary_scales`",
        ),
        (
            "method_pointer_mismatch",
            Pointer,
            "top_method_pointer",
            "top_method_pointer",
            "'nl2' names no method: the `method` block's id_method is 'nls'",
        ),
        (
            "interface_pointer_mismatch",
            Pointer,
            "interface_pointer",
            "interface_pointer",
            "no `interface` block has `id_interface` 'IF'",
        ),
        (
            "recover_length",
            CountMismatch,
            "failure_capture",
            "recover",
            "must equal the total number of functions: 2 given, 4 calibration terms",
        ),
        (
            "batch_retry",
            Conflict,
            "failure_capture",
            "failure_capture",
            "failure_capture mode 'retry' disallowed in 'batch' mode",
        ),
        (
            "fd_step_size_count",
            CountMismatch,
            "fd_step_size",
            "fd_step_size",
            "3 value(s) given; expected 1 (applied to all) or 2 (one per variable)",
        ),
        (
            "variance_diagonal",
            Unsupported,
            "experiment_variance_type",
            "experiment_variance_type",
            "applies to field responses only",
        ),
        (
            "num_experiments_without_file",
            Misplaced,
            "num_experiments",
            "num_experiments",
            "given without `calibration_data_file`",
        ),
        (
            "misplaced_sub_keyword",
            Misplaced,
            "initial_point",
            "initial_point",
            "belongs under `continuous_design`, which must be given before it",
        ),
        (
            "keyword_of_other_block",
            Misplaced,
            "no_hessians",
            "no_hessians",
            "belongs to the `responses` block",
        ),
        (
            "stray_value",
            BadValue,
            "max_iterations",
            "60",
            "after `max_iterations` (line 10), which takes no further values",
        ),
        (
            "integer_expected",
            BadValue,
            "max_iterations",
            "max_iterations",
            "expected an integer, found `50.5`",
        ),
        (
            "unquoted_string",
            BadValue,
            "analysis_drivers",
            "analysis_drivers",
            "expected one or more quoted strings after `analysis_drivers`, found `driver`",
        ),
        (
            "strategy_block",
            Unsupported,
            "strategy",
            "strategy",
            "removed in Dakota 6",
        ),
        (
            "parameters_format_yaml",
            UnknownKeyword,
            "parameters_format yaml",
            "yaml",
            "unknown or unsupported keyword in the `interface` block",
        ),
        (
            "nan_bound",
            BadValue,
            "lower_bounds",
            "lower_bounds",
            "`nan` is not an allowed value",
        ),
        (
            "overflow_value",
            BadValue,
            "convergence_tolerance",
            "convergence_tolerance",
            "`1e999` overflows a double",
        ),
        (
            "results_json_labeled",
            Conflict,
            "labeled",
            "labeled",
            "conflicts with `results_format json`",
        ),
        (
            "scale_type_unknown",
            BadValue,
            "scale_types",
            "scale_types",
            "'linear' is not a scale type",
        ),
        (
            "config_variables",
            Unsupported,
            "num_config_variables",
            "num_config_variables",
            "need state variables",
        ),
        (
            "covariance_range",
            BadValue,
            "covariance",
            "covariance",
            "-3..=3",
        ),
        (
            "text_before_block",
            Syntax,
            "nl2sol",
            "nl2sol",
            "expected a block keyword",
        ),
        (
            "zero_calibration_terms",
            BadValue,
            "calibration_terms",
            "calibration_terms",
            "must be an integer >= 1, found 0",
        ),
        (
            "negative_step",
            BadValue,
            "fd_step_size",
            "fd_step_size",
            "step sizes must be finite and > 0, found -0.000001",
        ),
        (
            "sequence_bad_step",
            BadValue,
            "lower_bounds",
            "lower_bounds",
            "empty or unbounded",
        ),
        (
            "objective_functions",
            Unsupported,
            "objective_functions",
            "objective_functions",
            "declare `calibration_terms`",
        ),
        (
            "conflicting_gradients",
            Conflict,
            "analytic_gradients",
            "analytic_gradients",
            "conflicts with `numerical_gradients`",
        ),
        (
            "model_not_single",
            MissingKeyword,
            "model",
            "model",
            "must say `single`",
        ),
    ]
};

#[test]
fn bad_corpus_errors_name_line_keyword_and_problem() {
    let mut files: Vec<String> = std::fs::read_dir(format!(
        "{}/tests/data/decks/bad",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap()
    .map(|e| e.unwrap().file_name().into_string().unwrap())
    .filter(|f| f.ends_with(".in") && f != "base.in")
    .collect();
    files.sort();
    let mut listed: Vec<String> = BAD.iter().map(|b| format!("{}.in", b.0)).collect();
    listed.sort();
    assert_eq!(files, listed, "every bad deck must have an expectation");

    let mut failures = Vec::new();
    for &(file, kind, locate, keyword, fragment) in BAD {
        let text = corpus(&format!("bad/{file}.in"));
        let Err(e) = parse_deck(&text) else {
            failures.push(format!("{file}: accepted"));
            continue;
        };
        let line = if locate.is_empty() {
            0
        } else {
            line_starting(&text, locate)
        };
        if e.kind != kind || e.line != line || e.keyword != keyword || !e.message.contains(fragment)
        {
            failures.push(format!(
                "{file}: got {:?} {e}; expected {kind:?} line {line} `{keyword}` containing {fragment:?}",
                e.kind
            ));
        }
    }
    assert!(failures.is_empty(), "\n{}", failures.join("\n"));
}

#[test]
fn error_display_names_line_and_keyword() {
    let e = DeckError::new(DeckErrorKind::BadValue, 7, "max_iterations", "bad");
    assert_eq!(e.to_string(), "line 7: `max_iterations`: bad");
    let e = DeckError::new(DeckErrorKind::MissingBlock, 0, "method", "no block");
    assert_eq!(e.to_string(), "deck: `method`: no block");
}

// ----------------------------------------------------------------------------
// calibration data text
// ----------------------------------------------------------------------------

#[test]
fn calibration_data_simple_api() {
    let rows = parse_calibration_data("1.1 2.9\n\n  3.5e0\t4\r\n", false, 2, 2).unwrap();
    assert_eq!(rows, vec![vec![1.1, 2.9], vec![3.5, 4.0]]);
    let rows = parse_calibration_data(&corpus("data/k04_exp_annot.dat"), true, 4, 1).unwrap();
    assert_eq!(rows, vec![vec![1.1, 2.9, 5.2, 6.8]]);
}

#[test]
fn calibration_data_errors_name_data_line() {
    let cases: &[(&str, bool, usize, usize, usize, &str)] = &[
        ("1 2 3\n", false, 2, 1, 1, "row has 3 value(s), expected 2"),
        (
            "1 2\n3 4\n",
            false,
            2,
            1,
            2,
            "more data rows than num_experiments = 1",
        ),
        (
            "1 2\n",
            false,
            2,
            2,
            1,
            "found 1 experiment row(s), but num_experiments is 2",
        ),
        (
            "%y1 y2\n1 2\n",
            false,
            2,
            1,
            1,
            "a header line needs `annotated`",
        ),
        (
            "1 nan\n",
            false,
            2,
            1,
            1,
            "column 2: `nan` is not a finite number",
        ),
        (
            "%h\nx 1 2\n",
            true,
            2,
            1,
            2,
            "experiment id `x` is not a number",
        ),
        (
            "%h\n1 1 2 3\n",
            true,
            2,
            1,
            2,
            "row has 3 value(s), expected 2 (2 observation(s)) after the exp_id column",
        ),
        ("", false, 2, 1, 0, "found 0 experiment row(s)"),
        ("1\n", false, 0, 1, 0, "must both be at least 1"),
    ];
    for &(text, annotated, n, e, line, fragment) in cases {
        let err = parse_calibration_data(text, annotated, n, e).unwrap_err();
        assert_eq!(err.line, line, "{text:?}: {err}");
        assert!(err.message.contains(fragment), "{text:?}: {err}");
    }
}

#[test]
fn calibration_data_variance_must_be_positive() {
    let (_, d) = good("good/k07_two_experiments.in");
    let e = d
        .responses
        .parse_data("%h\n1 2 3 4 0.1 0.1 0.1 0.1\n1 2 3 4 0.1 0 0.1 0.1\n")
        .unwrap_err();
    assert_eq!(e.line, 3);
    assert!(
        e.message.contains("variance 0 for term 2 must be > 0"),
        "{e}"
    );
    let (_, d) = good("good/defaults_minimal.in");
    let e = d.responses.parse_data("1 2").unwrap_err();
    assert_eq!(e.kind, DeckErrorKind::MissingKeyword);
}

// ----------------------------------------------------------------------------
// robustness: no input may panic
// ----------------------------------------------------------------------------

const VOCAB: &[&str] = &[
    "environment",
    "method",
    "model",
    "variables",
    "interface",
    "responses",
    "nl2sol",
    "continuous_design",
    "initial_point",
    "lower_bounds",
    "upper_bounds",
    "descriptors",
    "analysis_drivers",
    "fork",
    "calibration_terms",
    "numerical_gradients",
    "analytic_gradients",
    "no_hessians",
    "fd_step_size",
    "dakota",
    "vendor",
    "central",
    "calibration_data_file",
    "calibration_data",
    "scalar_data_file",
    "num_experiments",
    "experiment_variance_type",
    "custom_annotated",
    "header",
    "annotated",
    "freeform",
    "failure_capture",
    "recover",
    "retry",
    "batch",
    "size",
    "asynchronous",
    "evaluation_concurrency",
    "work_directory",
    "named",
    "parameters_format",
    "results_format",
    "json",
    "standard",
    "labeled",
    "aprepro",
    "single",
    "interface_pointer",
    "id_interface",
    "top_method_pointer",
    "id_method",
    "model_pointer",
    "id_model",
    "output",
    "silent",
    "covariance",
    "max_iterations",
    "weights",
    "primary_scales",
    "scale_types",
    "scales",
    "deactivate",
    "strict_cache_equality",
    "cache_tolerance",
    "tabular_data",
    "tabular_data_file",
    "1",
    "2",
    "0",
    "-1",
    "1e999",
    "nan",
    "inf",
    "-inf",
    "3*",
    "*",
    ":",
    "0:0.5:1",
    "2*1",
    "'a'",
    "'b'",
    "\"x y\"",
    "'scalar'",
    "'none'",
    "=",
    ",",
    "#",
    "\\\n",
    "\n",
    "'",
    "\u{2019}",
    "9999999",
    "-0",
    ".5",
    "1e-300",
];

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_text_never_panics(text in "\\PC{0,300}") {
        let _ = parse_deck(&text);
        let _ = parse_calibration_data(&text, true, 3, 2);
        let _ = parse_calibration_data(&text, false, 1, 1);
    }

    #[test]
    fn keyword_soup_never_panics(words in proptest::collection::vec(proptest::sample::select(VOCAB), 0..80)) {
        let text = words.join(" ");
        if let Ok(deck) = parse_deck(&text) {
            // Whatever is accepted is internally consistent.
            let n = deck.variables.len();
            prop_assert!(n >= 1);
            prop_assert_eq!(deck.variables.lower_bounds.len(), n);
            prop_assert_eq!(deck.variables.upper_bounds.len(), n);
            prop_assert_eq!(deck.variables.descriptors.len(), n);
            prop_assert_eq!(deck.responses.descriptors.len(), deck.responses.calibration_terms);
            for i in 0..n {
                let (l, x, u) = (deck.variables.lower_bounds[i], deck.variables.initial_point[i], deck.variables.upper_bounds[i]);
                prop_assert!(l <= x && x <= u);
            }
            let _ = deck.responses.parse_data(&text);
        }
    }

    #[test]
    fn mutated_good_deck_never_panics(cut in 0usize..2000, insert in proptest::sample::select(VOCAB)) {
        let base = corpus("good/full_interface.in");
        let mut at = cut.min(base.len());
        while !base.is_char_boundary(at) { at -= 1; }
        let text = format!("{} {} {}", &base[..at], insert, &base[at..]);
        let _ = parse_deck(&text);
    }
}

// ----------------------------------------------------------------------------
// generated decks: values written are values read, exactly
// ----------------------------------------------------------------------------

/// Join tokens with a random separator each (whitespace, `=`, `,`, newline,
/// a trailing comment, a backslash continuation) and random keyword case.
fn render(tokens: &[String], seps: &[u8], upper: &[bool]) -> String {
    let mut out = String::new();
    for (k, t) in tokens.iter().enumerate() {
        let is_kw = t.chars().next().is_some_and(|c| c.is_ascii_alphabetic());
        if is_kw && upper.get(k % upper.len().max(1)).copied().unwrap_or(false) {
            out.push_str(&t.to_ascii_uppercase());
        } else {
            out.push_str(t);
        }
        out.push_str(
            match seps.get(k % seps.len().max(1)).copied().unwrap_or(0) % 6 {
                0 => " ",
                1 => " = ",
                2 => ", ",
                3 => "\n",
                4 => " # comment 'x' \"y\"\n",
                _ => " \\\n  ",
            },
        );
    }
    out
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    #[test]
    fn generated_decks_round_trip(
        lows in proptest::collection::vec(-1.0e3f64..1.0e3, 1..6),
        widths in proptest::collection::vec(0.0f64..1.0e3, 6),
        fracs in proptest::collection::vec(0.0f64..=1.0, 6),
        weights in proptest::collection::vec(0.0f64..10.0, 1..5),
        step in 1.0e-8f64..1.0e-1,
        per_var_steps in any::<bool>(),
        pformat in 0usize..3,
        rformat in 0usize..3,
        capture in 0usize..4,
        conc in 0usize..3,
        k in 1usize..9,
        tol in proptest::option::of(-1.0f64..1.0),
        seps in proptest::collection::vec(any::<u8>(), 1..40),
        upper in proptest::collection::vec(any::<bool>(), 1..40),
    ) {
        let n = lows.len();
        let m = weights.len();
        let ups: Vec<f64> = (0..n).map(|i| lows[i] + widths[i]).collect();
        let xs: Vec<f64> = (0..n)
            .map(|i| (lows[i] + fracs[i] * (ups[i] - lows[i])).clamp(lows[i], ups[i]))
            .collect();
        let names: Vec<String> = (0..n).map(|i| format!("p{i}")).collect();
        let steps: Vec<f64> = if per_var_steps {
            (0..n).map(|i| step * (i + 1) as f64).collect()
        } else {
            vec![step]
        };
        let q = |s: &str| format!("'{s}'");
        let nums = |v: &[f64]| v.iter().map(|x| format!("{x:?}")).collect::<Vec<_>>();
        let mut t: Vec<String> = Vec::new();
        let mut push = |items: Vec<String>| t.extend(items);
        push(vec!["method".into(), "nl2sol".into()]);
        if let Some(tol) = tol {
            push(vec!["convergence_tolerance".into(), format!("{tol:?}")]);
        }
        push(vec!["variables".into(), "continuous_design".into(), n.to_string()]);
        push(vec!["initial_point".into()]);
        push(nums(&xs));
        push(vec!["lower_bounds".into()]);
        push(nums(&lows));
        push(vec!["upper_bounds".into()]);
        push(nums(&ups));
        push(vec!["descriptors".into()]);
        push(names.iter().map(|s| q(s)).collect());
        push(vec!["interface".into(), "fork".into(), "analysis_drivers".into(), "\"drv --x 'a b'\"".to_string()]);
        push(vec!["parameters_format".into(), ["standard", "aprepro", "json"][pformat].into()]);
        push(match rformat {
            0 => vec!["results_format".into(), "standard".into()],
            1 => vec!["results_format".into(), "standard".into(), "labeled".into()],
            _ => vec!["results_format".into(), "json".into()],
        });
        let recover: Vec<f64> = (0..m).map(|i| 90.0 + i as f64).collect();
        push(match capture {
            0 => vec!["failure_capture".into(), "abort".into()],
            1 => vec!["failure_capture".into(), "retry".into(), k.to_string()],
            2 => [vec!["failure_capture".into(), "recover".into()], nums(&recover)].concat(),
            _ => vec!["failure_capture".into(), "continuation".into()],
        });
        match conc {
            1 => push(vec!["asynchronous".into(), "evaluation_concurrency".into(), k.to_string()]),
            2 => push(vec!["batch".into(), "size".into(), k.to_string()]),
            _ => {}
        }
        push(vec!["responses".into(), "calibration_terms".into(), m.to_string(), "weights".into()]);
        push(nums(&weights));
        push(vec!["numerical_gradients".into(), "fd_step_size".into()]);
        push(nums(&steps));
        push(vec!["no_hessians".into()]);

        let text = render(&t, &seps, &upper);
        let parsed = parse_deck(&text);
        if conc == 2 && capture == 1 {
            let e = parsed.expect_err("batch + retry must be rejected");
            prop_assert_eq!(e.kind, DeckErrorKind::Conflict);
            return Ok(());
        }
        let d = parsed.map_err(|e| TestCaseError::fail(format!("{e}\n{text}")))?;
        prop_assert_eq!(&d.variables.initial_point, &xs);
        prop_assert_eq!(&d.variables.lower_bounds, &lows);
        prop_assert_eq!(&d.variables.upper_bounds, &ups);
        prop_assert_eq!(&d.variables.descriptors, &names);
        prop_assert_eq!(d.method.convergence_tolerance, tol);
        prop_assert_eq!(&d.interface.analysis_drivers, &vec!["drv --x 'a b'".to_string()]);
        prop_assert_eq!(
            d.interface.parameters_format,
            [ParamsFormat::Standard, ParamsFormat::Aprepro, ParamsFormat::Json][pformat]
        );
        prop_assert_eq!(
            d.interface.results_format,
            [
                ResultsFormat::Standard,
                ResultsFormat::StandardLabeled,
                ResultsFormat::Json
            ][rformat]
        );
        let want_capture = match capture {
            0 => FailureCapture::Abort,
            1 => FailureCapture::Retry(k as u32),
            2 => FailureCapture::Recover(recover.clone()),
            _ => FailureCapture::Continuation,
        };
        prop_assert_eq!(&d.interface.failure_capture, &want_capture);
        let want_conc = match conc {
            1 => Concurrency::Asynchronous { evaluation_concurrency: Some(k) },
            2 => Concurrency::Batch { size: Some(k) },
            _ => Concurrency::Synchronous,
        };
        prop_assert_eq!(d.interface.concurrency, want_conc);
        prop_assert_eq!(d.responses.calibration_terms, m);
        prop_assert_eq!(d.responses.weights.as_ref(), Some(&weights));
        prop_assert_eq!(&numerical(&d).step_size, &steps);
    }
}
