//! Integration tests of `mlsm calibrate` (the real binary), with small Python drivers that
//! log every call, the committed NIST driver, and the real Dakota where noted.
//!
//! Tests that need Dakota look for it as `mlsm calibrate` does (`$DAKOTA`, `dakota` on PATH,
//! `.venv/bin/dakota` at the repository root). When it is missing they print a message and
//! pass, unless `MLSM_REQUIRE_DAKOTA=1`, in which case they fail.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

mod common;
use common::{mlsm, python, require_dakota, root, text};

/// A test driver: `drv.py MODE LOG PARAMS RESULTS`. It appends one JSON line per call to LOG
/// (argv, cwd, DAKOTA_* variables, the head of PATH, the variables, eval_id) and writes:
/// * `line`: raw model y = a + b t, t = 0..3 (for a calibration data file);
/// * `lineres`: residuals a + b t − (1.1, 2.9, 5.2, 6.8);
/// * `rosen`: Rosenbrock residuals 10(x2 − x1²), 1 − x1;
/// * `failgt`: like `rosen`, but `FAIL` when x1 > 0.5;
/// * `failonce`: like `lineres`, but `FAIL` on the first attempt of every eval id;
/// * `nores`: nothing.
const DRIVER: &str = r#"
import json, os, sys
mode, log, params, results = sys.argv[1], sys.argv[2], sys.argv[-2], sys.argv[-1]
rows = [l.split() for l in open(params) if l.strip()]
n = int(rows[0][0])
x = [float(r[0]) for r in rows[1:1 + n]]
eid = [r[0] for r in rows if r[-1] == 'eval_id'][0]
with open(log, 'a') as f:
    f.write(json.dumps({'argv': sys.argv[3:], 'cwd': os.getcwd(), 'x': x, 'eval_id': eid,
        'env': [os.environ.get('DAKOTA_PARAMETERS_FILE'), os.environ.get('DAKOTA_RESULTS_FILE')],
        'path': os.environ['PATH'].split(':')[:3], 'params': open(params).read()}) + '\n')
def put(v):
    with open(results, 'w') as f:
        f.write(''.join(repr(float(a)) + ' f%d\n' % i for i, a in enumerate(v)))
if mode == 'line':
    put([x[0] + x[1] * t for t in range(4)])
elif mode == 'lineres':
    put([x[0] + x[1] * t - y for t, y in enumerate([1.1, 2.9, 5.2, 6.8])])
elif mode == 'rosen':
    put([10 * (x[1] - x[0] ** 2), 1 - x[0]])
elif mode == 'failgt':
    if x[0] > 0.5:
        open(results, 'w').write('FAIL\n')
    else:
        put([10 * (x[1] - x[0] ** 2), 1 - x[0]])
elif mode == 'failonce':
    mark = os.path.join(os.path.dirname(log), 'seen.%s' % eid)
    if not os.path.exists(mark):
        open(mark, 'w').close()
        open(results, 'w').write('FAIL: first attempt\n')
    else:
        put([x[0] + x[1] * t - y for t, y in enumerate([1.1, 2.9, 5.2, 6.8])])
"#;

struct Case {
    dir: tempfile::TempDir,
}

impl Case {
    fn new() -> Case {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("drv.py"), DRIVER).unwrap();
        Case { dir }
    }
    fn path(&self, p: &str) -> PathBuf {
        self.dir.path().join(p)
    }
    fn driver(&self, mode: &str) -> String {
        format!(
            "{} -S -E {} {mode} {}",
            python(),
            self.path("drv.py").display(),
            self.path("calls.jsonl").display()
        )
    }
    fn write(&self, name: &str, body: &str) -> PathBuf {
        let p = self.path(name);
        std::fs::write(&p, body).unwrap();
        p
    }
    fn calls(&self) -> Vec<serde_json::Value> {
        std::fs::read_to_string(self.path("calls.jsonl"))
            .unwrap_or_default()
            .lines()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect()
    }
    fn run(&self, deck: &str, extra: &[&str]) -> (Output, Option<serde_json::Value>) {
        let json = self.path("out.json");
        std::fs::remove_file(&json).ok();
        let o = mlsm()
            .arg("calibrate")
            .arg(self.path(deck))
            .args(["--solver", "builtin", "--json"])
            .arg(&json)
            .args(extra)
            .current_dir(self.dir.path())
            .output()
            .unwrap();
        let j = std::fs::read_to_string(&json)
            .ok()
            .map(|t| serde_json::from_str(&t).unwrap());
        (o, j)
    }
}

fn lre(x: f64, c: f64) -> f64 {
    if x == c {
        16.0
    } else {
        (-((x - c).abs() / c.abs()).log10()).min(16.0)
    }
}

fn best(j: &serde_json::Value) -> Vec<f64> {
    j["best_parameters"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["value"].as_f64().unwrap())
        .collect()
}

/// A deck: `{method}`, `{vars}` (continuous_design body), `{driver}`, `{iface}` (extra
/// interface lines), `{resp}` (extra responses lines), `{terms}`.
fn deck(method: &str, vars: &str, driver: &str, iface: &str, terms: usize, resp: &str) -> String {
    format!(
        "environment\n  tabular_data\n    tabular_data_file = 'tab.dat'\n\
         method\n  nl2sol\n{method}\n\
         variables\n{vars}\n\
         interface\n  analysis_drivers = '{driver}'\n    fork\n{iface}\n\
         responses\n  calibration_terms = {terms}\n{resp}\n  numerical_gradients\n    method_source dakota\n  no_hessians\n"
    )
}

// ---------------------------------------------------------------------------------- bounds

/// Optima on a bound (acceptance 2): y = a + b t against data 1.1 2.9 5.2 6.8 with
/// `upper_bounds 10 1.5` has the exact bounded optimum b = 1.5, a = mean(y − 1.5 t) = 1.75
/// (docs/dakota-protocol.md §4, k02: Dakota found the same); bounded Rosenbrock with x1 ≥ 1.2 has x1 = 1.2,
/// x2 = x1² = 1.44 exactly. LRE ≥ 6 is required in every parameter; the driver logs every call
/// and none lies outside the bounds (finite-difference points included).
#[test]
fn optimum_on_a_bound_to_lre_6_and_no_call_outside_the_bounds() {
    let c = Case::new();
    c.write("exp.dat", "1.1 2.9 5.2 6.8\n");
    let d = deck(
        "    convergence_tolerance 1e-10",
        "  continuous_design = 2\n    initial_point 0 0\n    lower_bounds -10 -10\n    upper_bounds 10 1.5\n    descriptors 'a' 'b'",
        &c.driver("line"),
        "",
        4,
        "  calibration_data_file 'exp.dat' freeform",
    );
    c.write("line.in", &d);
    let (o, j) = c.run("line.in", &[]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    let x = best(&j.unwrap());
    assert!(lre(x[0], 1.75) >= 6.0 && lre(x[1], 1.5) >= 6.0, "{x:?}");
    assert!(out.contains("<<<<< Best parameters          ="), "{out}");
    assert!(out.contains("<<<<< Best model responses ="), "{out}");
    let calls = c.calls();
    assert!(calls.len() > 4);
    for call in &calls {
        let x: Vec<f64> = serde_json::from_value(call["x"].clone()).unwrap();
        assert!(
            (-10.0..=10.0).contains(&x[0]) && (-10.0..=1.5).contains(&x[1]),
            "{x:?}"
        );
    }
    // With data the driver sees the suffixed labels (docs/dakota-protocol.md §2.1, 1 experiment).
    assert!(calls[0]["params"]
        .as_str()
        .unwrap()
        .contains("ASV_1:least_sq_term_1_1"));

    let c = Case::new();
    let d = deck(
        "    convergence_tolerance 1e-12",
        "  continuous_design = 2\n    initial_point 2 3\n    lower_bounds 1.2 -5\n    upper_bounds 4 5\n    descriptors 'x1' 'x2'",
        &c.driver("rosen"),
        "",
        2,
        "",
    );
    c.write("rosen.in", &d);
    let (o, j) = c.run("rosen.in", &[]);
    assert!(o.status.success(), "{}", text(&o).1);
    let x = best(&j.unwrap());
    assert!(lre(x[0], 1.2) >= 6.0 && lre(x[1], 1.44) >= 6.0, "{x:?}");
    for call in c.calls() {
        let x: Vec<f64> = serde_json::from_value(call["x"].clone()).unwrap();
        assert!(
            (1.2..=4.0).contains(&x[0]) && (-5.0..=5.0).contains(&x[1]),
            "{x:?}"
        );
    }
}

// ------------------------------------------------------------------------ the fork protocol

/// What the driver receives (docs/dakota-protocol.md §1, §2.1): the parameters file byte for byte as
/// Dakota 6.24 wrote it for the same deck (fixture `standard_nl2sol_eval1_asv1.in`: x1 = −1.2,
/// x2 = 1, two terms), the file names as the last two arguments, `DAKOTA_PARAMETERS_FILE`,
/// cwd = the deck's directory, `PATH` starting `.:<deck dir>`, eval ids 1, 2, …; no files
/// left behind without `file_save`; and the tabular file with Dakota's header.
#[test]
fn driver_sees_what_dakota_gives_it() {
    let c = Case::new();
    let d = deck(
        "    max_iterations 3",
        "  continuous_design = 2\n    initial_point -1.2 1.0\n    descriptors 'x1' 'x2'",
        &c.driver("rosen"),
        "      parameters_file 'params.in'\n      results_file 'results.out'",
        2,
        "",
    );
    c.write("p01.in", &d);
    let (o, _) = c.run("p01.in", &[]);
    assert!(o.status.success(), "{}", text(&o).1);
    let calls = c.calls();
    let fixture = std::fs::read_to_string(
        root().join("tests/data/dakota-params/standard_nl2sol_eval1_asv1.in"),
    )
    .unwrap();
    assert_eq!(calls[0]["params"].as_str().unwrap(), fixture);
    let dir = std::fs::canonicalize(c.dir.path()).unwrap();
    for (k, call) in calls.iter().enumerate() {
        let argv: Vec<String> = serde_json::from_value(call["argv"].clone()).unwrap();
        assert_eq!(argv, ["params.in", "results.out"]);
        assert_eq!(call["eval_id"], (k + 1).to_string());
        assert_eq!(call["env"][0], "params.in");
        assert_eq!(Path::new(call["cwd"].as_str().unwrap()), dir);
        assert_eq!(call["path"][0], ".");
        assert_eq!(Path::new(call["path"][1].as_str().unwrap()), dir);
    }
    assert!(!c.path("params.in").exists() && !c.path("results.out").exists());
    let tab = std::fs::read_to_string(c.path("tab.dat")).unwrap();
    assert!(
        tab.starts_with("%eval_id interface x1             x2             least_sq_term_1 least_sq_term_2 \n1        NO_ID      -1.2           1              -4.4           2.2            \n"),
        "{tab}"
    );
}

/// `work_directory named 'wd' directory_tag directory_save` + `file_save`: evaluation N runs
/// in `wd.N` with the relative names (p14), files are kept; `asynchronous
/// evaluation_concurrency 2` with named files tags them `.N` automatically (p16); a pre-placed
/// stale results file is deleted before the run (s16b: here a driver that writes nothing then
/// fails with "cannot open results file").
#[test]
fn work_directories_tags_and_concurrency() {
    let c = Case::new();
    let d = deck(
        "    max_iterations 2",
        "  continuous_design = 2\n    initial_point 0.5 0.5\n    descriptors 'a' 'b'",
        &c.driver("lineres"),
        "      parameters_file 'params.in'\n      results_file 'results.out'\n      file_save\n      work_directory named 'wd' directory_tag directory_save\n  asynchronous evaluation_concurrency 2",
        4,
        "",
    );
    c.write("wd.in", &d);
    let (o, j) = c.run("wd.in", &[]);
    assert!(o.status.success(), "{}", text(&o).1);
    let calls = c.calls();
    let n = j.unwrap()["evaluations"]["new"].as_u64().unwrap() as usize;
    assert_eq!(calls.len(), n);
    for call in &calls {
        let id = call["eval_id"].as_str().unwrap().to_string();
        let argv: Vec<String> = serde_json::from_value(call["argv"].clone()).unwrap();
        assert_eq!(
            argv,
            [format!("params.in.{id}"), format!("results.out.{id}")]
        );
        let cwd = PathBuf::from(call["cwd"].as_str().unwrap());
        assert_eq!(
            cwd.file_name().unwrap().to_str().unwrap(),
            format!("wd.{id}")
        );
        assert!(cwd.join(format!("params.in.{id}")).is_file());
        assert!(cwd.join(format!("results.out.{id}")).is_file());
        // The work directory comes first on PATH.
        assert_eq!(Path::new(call["path"][0].as_str().unwrap()), cwd);
    }

    let c = Case::new();
    c.write("results.out", "1 2 3 4\n");
    let d = deck(
        "",
        "  continuous_design = 2\n    initial_point 0.5 0.5\n    descriptors 'a' 'b'",
        &c.driver("nores"),
        "      parameters_file 'params.in'\n      results_file 'results.out'",
        4,
        "",
    );
    let drv_line = d
        .lines()
        .position(|l| l.contains("analysis_drivers"))
        .unwrap()
        + 1;
    c.write("stale.in", &d);
    let (o, _) = c.run("stale.in", &[]);
    let err = text(&o).1;
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains(&format!("line {drv_line}: `analysis_drivers`: evaluation 1: Error: cannot open results file \"results.out\" for evaluation 1")),
        "{err}"
    );
}

// ------------------------------------------------------------------------------- bad decks

/// Acceptance 4: each bad deck is an error naming the line (and the keyword).
#[test]
fn bad_decks_name_the_line() {
    let c = Case::new();
    let good = deck(
        "    max_iterations 5",
        "  continuous_design = 2\n    initial_point 0.5 0.5\n    lower_bounds -1 -1\n    upper_bounds 1 2\n    descriptors 'a' 'b'",
        &c.driver("lineres"),
        "",
        4,
        "",
    );
    let line_of =
        |text: &str, needle: &str| text.lines().position(|l| l.contains(needle)).unwrap() + 1;
    // (name, edit, expected code, expected fragment with the line given by a needle)
    let cases: Vec<(&str, String, i32, String)> = vec![
        {
            let t = good.replace(
                "    descriptors 'a' 'b'",
                "    descriptors 'a' 'b'\n    descriptor_list 'c'",
            );
            let l = line_of(&t, "descriptor_list");
            (
                "unsupported keyword",
                t,
                2,
                format!("line {l}: `descriptor_list`"),
            )
        },
        {
            let t = good.replace("    fork\n", "    system\n");
            let l = line_of(&t, "system");
            ("unsupported interface", t, 2, format!("line {l}: `system`"))
        },
        {
            let t = good[..good.find("responses").unwrap()].to_string();
            let l = t.lines().count();
            (
                "missing block",
                t,
                2,
                format!("line {l} (end of the deck): `responses`"),
            )
        },
        {
            let t = good.replace("initial_point 0.5 0.5", "initial_point 0.5");
            let l = line_of(&t, "initial_point");
            (
                "count mismatch",
                t,
                2,
                format!("line {l}: `initial_point`: 1 value(s) given"),
            )
        },
        {
            let t = good.replace("lower_bounds -1 -1", "lower_bounds -1 3");
            let l = line_of(&t, "upper_bounds");
            (
                "lower > upper",
                t,
                2,
                format!("line {l}: `upper_bounds`: lower bound 3 exceeds upper bound 2"),
            )
        },
        {
            let t = good.replace("initial_point 0.5 0.5", "initial_point 0.5 5");
            let l = line_of(&t, "initial_point");
            (
                "initial point outside",
                t,
                2,
                format!("line {l}: `initial_point`: initial point 5"),
            )
        },
        {
            let t = good.replace(
                &format!("  analysis_drivers = '{}'\n", c.driver("lineres")),
                "",
            );
            let l = line_of(&t, "interface");
            (
                "no analysis_drivers",
                t,
                2,
                format!("line {l}: `interface`: the interface block needs `analysis_drivers"),
            )
        },
        {
            let t = good.replace(&c.driver("lineres"), "no-such-driver-xyz arg");
            let l = line_of(&t, "analysis_drivers");
            ("driver not found", t, 1, format!("line {l}: `analysis_drivers`: evaluation 1: Fork application failure, aborting. System error message: No such file or directory"))
        },
        {
            let t = good.replace(&c.driver("lineres"), &c.driver("nores"));
            let l = line_of(&t, "analysis_drivers");
            (
                "driver writes no results",
                t,
                1,
                format!(
                    "line {l}: `analysis_drivers`: evaluation 1: Error: cannot open results file"
                ),
            )
        },
    ];
    for (name, body, code, fragment) in cases {
        c.write("bad.in", &body);
        let (o, j) = c.run("bad.in", &[]);
        let err = text(&o).1;
        assert_eq!(o.status.code(), Some(code), "{name}: {err}");
        assert!(
            err.contains(&fragment),
            "{name}: expected {fragment:?} in\n{err}"
        );
        assert!(err.contains("bad.in"), "{name}: names the deck: {err}");
        assert!(j.is_none(), "{name}: no JSON after an error");
    }
}

/// A driver writing `FAIL` follows `failure_capture` (docs/dakota-protocol.md §3.4–§3.5, f01–f04): `abort`
/// (the default) stops at the first failure naming the evaluation; `recover 1e3 1e3`
/// substitutes the values and the solve finishes inside the region x1 ≤ 0.5 (the minimum of
/// Rosenbrock restricted by the failures lies on x1 = 0.5); `retry 2` re-runs the same eval
/// id and succeeds.
#[test]
fn fail_follows_failure_capture() {
    let c = Case::new();
    let base = |capture: &str, mode: &str| {
        deck(
            "    max_iterations 200",
            "  continuous_design = 2\n    initial_point -1.2 1.0\n    descriptors 'x1' 'x2'",
            &c.driver(mode),
            capture,
            2,
            "",
        )
    };
    let d = base("", "failgt");
    c.write("abort.in", &d);
    let (o, _) = c.run("abort.in", &[]);
    let err = text(&o).1;
    assert_eq!(o.status.code(), Some(1), "{err}");
    let first_fail = c
        .calls()
        .iter()
        .find(|k| k["x"][0].as_f64().unwrap() > 0.5)
        .map(|k| k["eval_id"].as_str().unwrap().to_string())
        .expect("some evaluation went past x1 = 0.5");
    assert!(
        err.contains(&format!(
            "Failure captured: aborting due to failure in evaluation {first_fail}..."
        )),
        "{err}"
    );
    // Nothing ran after the failure.
    assert_eq!(c.calls().last().unwrap()["eval_id"], first_fail.as_str());

    std::fs::remove_file(c.path("calls.jsonl")).ok();
    let d = base("      failure_capture recover 1e3 1e3", "failgt");
    c.write("recover.in", &d);
    let (o, j) = c.run("recover.in", &[]);
    let err = text(&o).1;
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains("recovering with specified function values"),
        "{err}"
    );
    let x = best(&j.unwrap());
    assert!(x[0] <= 0.5, "{x:?}");

    std::fs::remove_file(c.path("calls.jsonl")).ok();
    let d = deck(
        "",
        "  continuous_design = 2\n    initial_point 0 0\n    descriptors 'a' 'b'",
        &c.driver("failonce"),
        "      failure_capture retry 2",
        4,
        "",
    );
    c.write("retry.in", &d);
    let (o, j) = c.run("retry.in", &[]);
    let err = text(&o).1;
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains("Failure captured: retry attempt 1/2 for evaluation 1."),
        "{err}"
    );
    let x = best(&j.unwrap());
    // OLS of y = a + b t on 1.1 2.9 5.2 6.8: (1.09, 1.94) (docs/dakota-protocol.md §4).
    assert!(lre(x[0], 1.09) >= 3.0 && lre(x[1], 1.94) >= 3.0, "{x:?}");
    // Retries reuse the eval id: eval 1 was run twice.
    let ones = c.calls().iter().filter(|k| k["eval_id"] == "1").count();
    assert_eq!(ones, 2);
}

// ------------------------------------------------------------------ in-process and forked

/// Copy the CI copper deck with a smaller iteration limit into a temporary directory.
fn copper_case(max_iterations: Option<usize>) -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    let mut d = std::fs::read_to_string(root().join("dakota/ci_copper_nl2sol.in")).unwrap();
    if let Some(k) = max_iterations {
        d = d.replace("max_iterations = 40", &format!("max_iterations = {k}"));
    }
    std::fs::write(dir.path().join("ci_copper_nl2sol.in"), d).unwrap();
    std::fs::copy(
        root().join("dakota/ci_copper.toml"),
        dir.path().join("ci_copper.toml"),
    )
    .unwrap();
    dir
}

fn calibrate_json(dir: &Path, deck: &str, args: &[&str]) -> (serde_json::Value, String) {
    let json = dir.join(format!("{}.json", args.join("_").replace('-', "")));
    let o = mlsm()
        .arg("calibrate")
        .arg(dir.join(deck))
        .args(args)
        .arg("--json")
        .arg(&json)
        .output()
        .unwrap();
    let (_, err) = text(&o);
    assert!(o.status.success(), "{args:?}: {err}");
    (
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap(),
        err,
    )
}

/// Acceptance 5: the in-process `mlsm dakota` gives the same iterates as forking it (the CI
/// copper deck, 3 iterations): every iterate, the best point and the residuals bit for bit
/// (JSON numbers round-trip), and the same evaluation counts.
#[test]
fn in_process_equals_forked() {
    let dir = copper_case(Some(3));
    let (a, err_a) = calibrate_json(dir.path(), "ci_copper_nl2sol.in", &["--solver", "builtin"]);
    let (b, err_b) = calibrate_json(
        dir.path(),
        "ci_copper_nl2sol.in",
        &["--solver", "builtin", "--fork"],
    );
    assert!(err_a.contains("in-process"), "{err_a}");
    assert!(!err_b.contains("in-process"), "{err_b}");
    assert!(a["iterates"].as_array().unwrap().len() >= 3);
    for key in [
        "iterates",
        "best_parameters",
        "best_residual_terms",
        "best_residual_norm",
        "evaluations",
        "termination",
        "confidence_intervals",
    ] {
        assert_eq!(a[key], b[key], "{key}");
    }
}

// ------------------------------------------------------------------------- vs real Dakota

/// A small NIST case (Misra1a, start 2) through the real Dakota and through the fallback, the
/// same deck and the committed NIST driver: both reach the certified values to LRE ≥ 6 and
/// agree with each other to 1e-6 relative (both stop at convergence_tolerance 1e-10, where the
/// parameters are determined to about √1e-10 relative or better for this well-conditioned fit).
#[test]
fn nist_misra1a_dakota_and_fallback_agree() {
    let Some(dakota) = require_dakota("nist_misra1a_dakota_and_fallback_agree") else {
        return;
    };
    let work = tempfile::tempdir().unwrap();
    let st = Command::new(python())
        .arg(root().join("scripts/nist-decks"))
        .arg(work.path())
        .args(["--variants", "tight"])
        .output()
        .unwrap();
    assert!(st.status.success(), "{}", text(&st).1);
    let certified = [2.3894212918e2, 5.5015643181e-4];
    let d = work.path().join("tight/dakota/nist-Misra1a-2");
    let o = Command::new(&dakota)
        .args(["-i", "deck.in"])
        .current_dir(&d)
        .output()
        .unwrap();
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    let s = mlsm::calibrate::parse_dakota_output(&out).unwrap();
    let xd: Vec<f64> = s.best_parameters.iter().map(|p| p.value).collect();
    let b = work.path().join("tight/builtin/nist-Misra1a-2");
    let (j, _) = calibrate_json(&b, "deck.in", &["--solver", "builtin"]);
    let xb = best(&j);
    for k in 0..2 {
        assert!(lre(xd[k], certified[k]) >= 6.0, "Dakota b{k}: {}", xd[k]);
        assert!(lre(xb[k], certified[k]) >= 6.0, "built-in b{k}: {}", xb[k]);
        assert!(lre(xb[k], xd[k]) >= 6.0, "b{k}: {} vs {}", xb[k], xd[k]);
    }
    // The same residual norm to its printed digits' worth (16 significant, the minimum is flat).
    assert!((j["best_residual_norm"].as_f64().unwrap() / s.best_residual_norm - 1.0).abs() < 1e-9);
}

/// The CI copper deck (`dakota/ci_copper_nl2sol.in`) with `--solver builtin` and with the real
/// Dakota (`--solver dakota`): issue 2's "the CI-sized NL2SOL deck converges and its identified
/// inputs reproduce the target ratio to ≤ 1e-3", and issue 3's copper comparison.
///
/// One residual (c_P/c_S at 2 MHz against 1.9304) for three inputs: the solutions form a
/// two-parameter family, so the two solvers stop at different members (when written: Dakota at
/// ζ 0.060, ξ 0.147, I 2.33; built-in at ζ 0, ξ 0.100, I 1.77) and the identified inputs are not
/// comparable. What is compared is what the deck asks for: both must stop on NL2SOL's absolute
/// function convergence (½r² ≤ 1.25e-7, |r| ≤ 5e-4), inside the bounds; and re-running
/// `mlsm run` at each identified point must give the same ratio (through `phase.json`), within
/// 1e-3 of 1.9304.
#[test]
fn ci_copper_deck_builtin_vs_dakota() {
    let Some(_) = require_dakota("ci_copper_deck_builtin_vs_dakota") else {
        return;
    };
    let dir = copper_case(None);
    let (b, _) = calibrate_json(dir.path(), "ci_copper_nl2sol.in", &["--solver", "builtin"]);
    let (d, err) = calibrate_json(dir.path(), "ci_copper_nl2sol.in", &["--solver", "dakota"]);
    assert!(err.contains("solver: Dakota"), "{err}");
    let (lo, hi) = ([0.0, 0.1, 0.3], [0.02, 0.5, 10.0]);
    for (who, j) in [("built-in", &b), ("Dakota", &d)] {
        let x = best(j);
        let r = j["best_residual_terms"].as_array().unwrap();
        assert_eq!(r.len(), 1, "{who}");
        let r = r[0].as_f64().unwrap();
        println!(
            "copper {who}: x = {x:?}, residual {r:e}, {}",
            j["termination"]
        );
        assert!(
            j["termination"]
                .as_str()
                .unwrap()
                .contains("ABSOLUTE FUNCTION CONVERGENCE"),
            "{who}: {}",
            j["termination"]
        );
        assert!(r.abs() <= 5e-4, "{who}: residual {r}");
        for k in 0..3 {
            assert!(x[k] >= lo[k] && x[k] <= hi[k], "{who}: {x:?}");
        }
        // The identified inputs through `mlsm run`.
        let out = dir.path().join(format!("run-{who}"));
        let o = mlsm()
            .current_dir(dir.path())
            .args(["run", "ci_copper.toml", "-q", "--out"])
            .arg(&out)
            // 16 significant digits: what the parameters file gave the driver.
            .args(["--set", &format!("damping.zeta={:.15e}", x[0])])
            .args(["--set", &format!("lattice.stiffness_ratio={:.15e}", x[1])])
            .args(["--set", &format!("lattice.inertia={:.15e}", x[2])])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", text(&o).1);
        let ph: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("phase.json")).unwrap())
                .unwrap();
        let ratio = ph["p"]["c_km_s"].as_f64().unwrap() / ph["s"]["c_km_s"].as_f64().unwrap();
        // The built-in solver's numbers are exact; Dakota prints its best point to 11 digits,
        // and the rounded point's ratio differs by the damping jitter (≤ 1e-4 at ζ ≤ 0.06).
        let rerun = (ratio - 1.9304) / 1.9304;
        if who == "built-in" {
            assert_eq!(rerun, r, "run and driver differ");
        } else {
            assert!((rerun - r).abs() <= 1e-4, "Dakota: rerun {rerun} vs {r}");
        }
        assert!((ratio / 1.9304 - 1.0).abs() <= 1e-3, "{who}: ratio {ratio}");
    }
}

/// `--solver dakota` runs the real Dakota and its JSON reads Dakota's blocks (y = a + b t with
/// the bound b ≤ 1.5: Dakota prints 1.75, 1.5); without Dakota, `--solver dakota` is an error
/// and auto falls back to the built-in solver, saying why.
#[test]
fn solver_selection_says_which_and_why() {
    let c = Case::new();
    let d = deck(
        "",
        "  continuous_design = 2\n    initial_point 0 0\n    upper_bounds 10 1.5\n    descriptors 'a' 'b'",
        &c.driver("lineres"),
        "",
        4,
        "",
    );
    c.write("sel.in", &d);
    let o = mlsm()
        .args(["calibrate"])
        .arg(c.path("sel.in"))
        .env("PATH", "/usr/bin:/bin")
        .current_dir("/")
        .output()
        .unwrap();
    let err = text(&o).1;
    // The executable lives in target/, under the repository: its .venv may hold Dakota.
    if root().join(".venv/bin/dakota").is_file() {
        assert!(err.contains("solver: Dakota"), "{err}");
    } else {
        assert!(
            err.contains("built-in") && err.contains("Dakota not found"),
            "{err}"
        );
    }
    assert!(o.status.success(), "{err}");
    if require_dakota("solver_selection_says_which_and_why").is_some() {
        let (j, err) = calibrate_json(c.dir.path(), "sel.in", &["--solver", "dakota"]);
        assert!(err.contains("solver: Dakota"), "{err}");
        let x = best(&j);
        // Dakota prints 1.7500000000e+00 and 1.5000000000e+00 (docs/dakota-protocol.md §4, k02).
        assert_eq!(x, vec![1.75, 1.5]);
        assert_eq!(j["solver"], "dakota");
    }
}
