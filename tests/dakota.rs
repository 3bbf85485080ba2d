//! The `mlsm dakota` driver: setup errors, physical failures, agreement with `mlsm run`, and
//! end-to-end runs of the real Dakota 6.24 (installed by `scripts/install-dakota`).
//!
//! Tests that need Dakota fail when `MLSM_REQUIRE_DAKOTA=1` (CI) and Dakota is missing;
//! otherwise they print a message and return.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn mlsm() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_mlsm"));
    c.env_remove("MLSM_THREADS");
    c
}

/// The real Dakota: `$MLSM_DAKOTA`, then `dakota` on PATH, then `.venv/bin/dakota`.
fn dakota() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("MLSM_DAKOTA") {
        return Some(PathBuf::from(p));
    }
    let venv = root().join(".venv/bin/dakota");
    let on_path = std::env::var_os("PATH").and_then(|paths| {
        std::env::split_paths(&paths)
            .map(|d| d.join("dakota"))
            .find(|p| p.is_file())
    });
    on_path.or_else(|| venv.is_file().then_some(venv))
}

fn require_dakota(test: &str) -> Option<PathBuf> {
    match dakota() {
        Some(d) => Some(d),
        None if std::env::var("MLSM_REQUIRE_DAKOTA").as_deref() == Ok("1") => {
            panic!("{test}: Dakota is required (MLSM_REQUIRE_DAKOTA=1) but was not found; run scripts/install-dakota")
        }
        None => {
            // Straight to the stderr stream: the harness captures `eprintln!` of passing tests.
            let _ = writeln!(std::io::stderr(), "SKIPPED {test}: Dakota not found (run scripts/install-dakota, or set MLSM_REQUIRE_DAKOTA=1 to make this a failure)");
            None
        }
    }
}

/// A scratch directory holding a small base configuration with five surface P/R ratio
/// residuals (several functions, fast): the protocol tests' model.
fn workdir() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(
        root().join("tests/data/dakota-configs/surface_pr.toml"),
        dir.path().join("surface_pr.toml"),
    )
    .unwrap();
    dir
}

fn params_file(vars: &[(&str, f64)], nfun: usize, asv: u8) -> String {
    let mut s = format!("{:>43} variables\n", vars.len());
    for (k, v) in vars {
        s += &format!("{:>43} {k}\n", format!("{v:.15e}"));
    }
    s += &format!("{:>43} functions\n", nfun);
    for i in 1..=nfun {
        s += &format!("{:>43} ASV_{i}:least_sq_term_{i}\n", asv);
    }
    s += &format!("{:>43} derivative_variables\n", vars.len());
    for (i, (k, _)) in vars.iter().enumerate() {
        s += &format!("{:>43} DVV_{}:{k}\n", i + 1, i + 1);
    }
    s += &format!(
        "{:>43} analysis_components\n{:>43} eval_id\n{:>43} metadata\n",
        0, 1, 0
    );
    s
}

fn run_driver(dir: &Path, config: &str, params: &str) -> (std::process::Output, Option<String>) {
    std::fs::write(dir.join("params.in"), params).unwrap();
    let _ = std::fs::remove_file(dir.join("results.out"));
    let o = mlsm()
        .current_dir(dir)
        .args(["dakota", "--config", config, "params.in", "results.out"])
        .output()
        .unwrap();
    let res = std::fs::read_to_string(dir.join("results.out")).ok();
    (o, res)
}

const TABLE2: [(&str, f64); 3] = [("zeta", 0.12), ("xi", 0.2), ("inertia", 0.3107)];

#[test]
fn setup_errors_write_no_results_and_name_the_item() {
    let dir = workdir();
    let ok = params_file(&TABLE2, 5, 1);
    let cases: Vec<(String, String, &str)> = vec![
        (
            "missing.toml".into(),
            ok.clone(),
            "cannot read the base configuration missing.toml",
        ),
        (
            "surface_pr.toml".into(),
            params_file(&[("zeta", 0.1), ("bogus", 1.0), ("inertia", 0.3)], 5, 1),
            "variable `bogus` is not mapped",
        ),
        (
            "surface_pr.toml".into(),
            params_file(&TABLE2, 6, 1),
            "Dakota asks for 6 functions but the responses configured",
        ),
        (
            "surface_pr.toml".into(),
            params_file(&[("zeta", 1.5), ("xi", 0.2), ("inertia", 0.3)], 5, 1),
            "`damping.zeta` = 1.5: must be in [0, 1]",
        ),
        (
            "surface_pr.toml".into(),
            params_file(&TABLE2, 5, 5),
            "Hessians were requested",
        ),
    ];
    for (cfg, params, frag) in cases {
        let (o, res) = run_driver(dir.path(), &cfg, &params);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{frag}: {err}");
        assert!(err.contains(frag), "expected {frag:?} in: {err}");
        assert!(res.is_none(), "{frag}: a results file was written");
    }
    // No --config at all.
    std::fs::write(dir.path().join("params.in"), &ok).unwrap();
    let o = mlsm()
        .current_dir(dir.path())
        .args(["dakota", "params.in", "results.out"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("no base configuration"));
}

#[test]
fn unstable_inputs_are_a_physical_failure() {
    let dir = workdir();
    // I = 0.01 mg·mm² puts Ω_r at 432 rad/µs, so the fixed Δt = 20 ns exceeds Δt_cr.
    let (o, res) = run_driver(
        dir.path(),
        "surface_pr.toml",
        &params_file(&[("zeta", 0.1), ("xi", 0.2), ("inertia", 0.01)], 5, 1),
    );
    assert!(o.status.success());
    assert_eq!(res.as_deref().map(str::trim), Some("FAIL"));
    assert!(String::from_utf8_lossy(&o.stderr).contains("critical step"));
}

#[test]
fn driver_values_and_gradients_match_standalone_runs_bit_for_bit() {
    let dir = workdir();
    let (o, res) = run_driver(dir.path(), "surface_pr.toml", &params_file(&TABLE2, 5, 3));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let res = res.unwrap();
    let values: Vec<f64> = res
        .lines()
        .take(5)
        .map(|l| l.split_whitespace().next().unwrap().parse().unwrap())
        .collect();
    let grads: Vec<Vec<f64>> = res
        .lines()
        .skip(5)
        .map(|l| {
            l.trim()
                .trim_start_matches('[')
                .trim_end_matches(']')
                .split_whitespace()
                .map(|v| v.parse().unwrap())
                .collect()
        })
        .collect();
    assert_eq!(grads.len(), 5);
    // The same inputs through `mlsm run`.
    let ratios = |sets: &[String], name: &str| -> Vec<f64> {
        let out = dir.path().join(name);
        let mut c = mlsm();
        c.current_dir(dir.path())
            .args(["run", "surface_pr.toml", "-q", "--out"])
            .arg(&out);
        for s in sets {
            c.args(["--set", s]);
        }
        let o = c.output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let an: serde_json::Value =
            serde_json::from_slice(&std::fs::read(out.join("analysis.json")).unwrap()).unwrap();
        an["ratios_pr"]
            .as_array()
            .unwrap()
            .iter()
            .map(|r| r["ratio"].as_f64().unwrap())
            .collect()
    };
    let sets = |x: [f64; 3]| {
        vec![
            format!("damping.zeta={:?}", x[0]),
            format!("lattice.stiffness_ratio={:?}", x[1]),
            format!("lattice.inertia={:?}", x[2]),
        ]
    };
    let base = [0.12, 0.2, 0.3107];
    let r0 = ratios(&sets(base), "base");
    let target = 1.9304;
    for i in 0..5 {
        assert_eq!(values[i], (r0[i] - target) / target, "value {i}");
    }
    // Forward differences with h = 1e-3·|x| (the documented default).
    for j in 0..3 {
        let mut x = base;
        let h = 1e-3 * x[j].abs();
        x[j] += h;
        let r1 = ratios(&sets(x), &format!("fd{j}"));
        for i in 0..5 {
            let f1 = (r1[i] - target) / target;
            assert_eq!(grads[i][j], (f1 - values[i]) / h, "gradient {i},{j}");
        }
    }
}

/// The copper decks' phase response: `mlsm dakota` on the CI copper base and `mlsm run` with
/// the same inputs give the same c_P/c_S residual bit for bit (the run's `phase.json`).
#[test]
fn driver_phase_response_matches_standalone_run_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(
        root().join("dakota/ci_copper.toml"),
        dir.path().join("ci_copper.toml"),
    )
    .unwrap();
    let x = [("zeta", 0.02), ("xi", 0.15), ("inertia", 2.1)];
    let (o, res) = run_driver(dir.path(), "ci_copper.toml", &params_file(&x, 1, 1));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let value: f64 = res
        .unwrap()
        .split_whitespace()
        .next()
        .unwrap()
        .parse()
        .unwrap();
    let out = dir.path().join("run");
    let o = mlsm()
        .current_dir(dir.path())
        .args(["run", "ci_copper.toml", "-q", "--out"])
        .arg(&out)
        .args([
            "--set",
            "damping.zeta=0.02",
            "--set",
            "lattice.stiffness_ratio=0.15",
        ])
        .args(["--set", "lattice.inertia=2.1"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let ph: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("phase.json")).unwrap()).unwrap();
    let ratio = ph["p"]["c_km_s"].as_f64().unwrap() / ph["s"]["c_km_s"].as_f64().unwrap();
    assert_eq!(value, (ratio - 1.9304) / 1.9304);
}

#[test]
fn inspect_prints_parsed_evaluations() {
    let fixture = root().join("tests/data/dakota-params/standard_batch_size3.in");
    let o = mlsm()
        .args(["dakota", "inspect"])
        .arg(&fixture)
        .output()
        .unwrap();
    assert!(o.status.success());
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let evals = v.as_array().unwrap();
    assert_eq!(evals.len(), 3);
    assert_eq!(evals[1]["eval_id"], "1:2");
    assert!(evals[0]["variables"][0]["value"].is_number());
}

/// Run a deck with the real Dakota in `dir`, with `mlsm` on PATH. Returns stdout+stderr.
fn run_dakota(dakota: &Path, dir: &Path, deck: &str) -> String {
    let bin = Path::new(env!("CARGO_BIN_EXE_mlsm"))
        .parent()
        .unwrap()
        .to_path_buf();
    let path = std::env::join_paths(std::iter::once(bin).chain(std::env::split_paths(
        &std::env::var_os("PATH").unwrap_or_default(),
    )))
    .unwrap();
    let o = Command::new(dakota)
        .current_dir(dir)
        .env("PATH", path)
        .args(["-i", deck])
        .output()
        .unwrap();
    let log = format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(o.status.success(), "dakota -i {deck} failed:\n{log}");
    log
}

/// Rows of an annotated tabular file: (header, rows of numbers after the interface column).
fn tabular(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines
        .next()
        .unwrap()
        .split_whitespace()
        .map(String::from)
        .collect();
    let rows = lines
        .map(|l| {
            l.split_whitespace()
                .enumerate()
                .filter(|(i, _)| *i != 1)
                .map(|(_, v)| v.parse().unwrap())
                .collect()
        })
        .collect();
    (header, rows)
}

fn study_deck(name: &str, interface_extra: &str, fail_extra: &str, points: &str) -> String {
    format!(
        "environment\n  tabular_data\n    tabular_data_file = '{name}.dat'\nmethod\n  list_parameter_study\n    list_of_points = {points}\nvariables\n  continuous_design = 3\n    descriptors 'zeta' 'xi' 'inertia'\ninterface\n  analysis_drivers = 'mlsm dakota --config surface_pr.toml'\n    fork\n      parameters_file = 'params.in'\n      results_file = 'results.out'\n      file_tag\n{interface_extra}{fail_extra}responses\n  response_functions = 5\n  no_gradients\n  no_hessians\n"
    )
}

const POINTS: &str = "0.12 0.2 0.3107  0.1 0.25 0.5  0.05 0.3 1.0  0.2 0.15 2.0";

#[test]
fn real_dakota_concurrent_work_directories_match_serial() {
    let Some(dk) = require_dakota("real_dakota_concurrent_work_directories_match_serial") else {
        return;
    };
    let dir = workdir();
    std::fs::write(
        dir.path().join("serial.in"),
        study_deck("serial", "", "", POINTS),
    )
    .unwrap();
    let conc = "      work_directory named 'wd' directory_tag\n        link_files = 'surface_pr.toml'\n        directory_save\n    asynchronous evaluation_concurrency = 2\n";
    std::fs::write(
        dir.path().join("conc.in"),
        study_deck("conc", conc, "", POINTS),
    )
    .unwrap();
    run_dakota(&dk, dir.path(), "serial.in");
    run_dakota(&dk, dir.path(), "conc.in");
    let (hs, serial) = tabular(&dir.path().join("serial.dat"));
    let (hc, conc) = tabular(&dir.path().join("conc.dat"));
    assert_eq!(hs, hc);
    assert_eq!(serial.len(), 4);
    assert_eq!(
        serial, conc,
        "concurrent evaluations in work directories differ from the serial run"
    );
    assert!(dir.path().join("wd.1").is_dir() && dir.path().join("wd.4").is_dir());
}

#[test]
fn real_dakota_failure_capture_recover() {
    let Some(dk) = require_dakota("real_dakota_failure_capture_recover") else {
        return;
    };
    let dir = workdir();
    // The second point (I = 0.01) is unstable at the deck's fixed Δt: the driver writes FAIL.
    let deck = study_deck(
        "recover",
        "",
        "    failure_capture recover -1 -2 -3 -4 -5\n",
        "0.12 0.2 0.3107  0.12 0.2 0.01  0.12 0.2 0.5",
    );
    std::fs::write(dir.path().join("recover.in"), deck).unwrap();
    let log = run_dakota(&dk, dir.path(), "recover.in");
    assert!(
        log.contains(
            "Failure captured: recovering with specified function values for evaluation 2"
        ),
        "{log}"
    );
    let (_, rows) = tabular(&dir.path().join("recover.dat"));
    assert_eq!(rows.len(), 3);
    assert_eq!(&rows[1][4..], &[-1.0, -2.0, -3.0, -4.0, -5.0]);
    assert!(
        rows[0][4..]
            .iter()
            .chain(&rows[2][4..])
            .all(|v| v.abs() < 0.5),
        "{rows:?}"
    );
}

#[test]
fn real_dakota_batch_interface() {
    let Some(dk) = require_dakota("real_dakota_batch_interface") else {
        return;
    };
    let dir = workdir();
    std::fs::write(
        dir.path().join("serial.in"),
        study_deck("serial", "", "", POINTS),
    )
    .unwrap();
    std::fs::write(
        dir.path().join("batch.in"),
        study_deck("batch", "    batch\n      size = 3\n", "", POINTS),
    )
    .unwrap();
    run_dakota(&dk, dir.path(), "serial.in");
    run_dakota(&dk, dir.path(), "batch.in");
    let (_, serial) = tabular(&dir.path().join("serial.dat"));
    let (_, batch) = tabular(&dir.path().join("batch.dat"));
    assert_eq!(serial, batch);
}
