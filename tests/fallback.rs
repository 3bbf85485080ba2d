//! The built-in fallback against the real Dakota 6.24 on the same decks: analysis components,
//! the four parameter studies, batch, and the restart journal (issue 13). Each Dakota test
//! runs the deck under Dakota and under `mlsm calibrate --solver builtin` in two copies of one
//! directory with the same capturing driver, and compares what the driver received and the
//! tabular files. Tests that need Dakota skip (or fail with `MLSM_REQUIRE_DAKOTA=1`) without
//! it.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use common::{mlsm, python, require_dakota, root, text};

/// `cap.py OUT MODE … PARAMS RESULTS`: copies every parameters file it gets to
/// `OUT/got.NNN.<name>`, logs one JSON line per call to `OUT/calls.jsonl` (the variables as
/// read), and writes, per evaluation in the file (several in batch mode, results separated by
/// `#`): f1 = x1 + 2 x2, f2 = x1·x2 − 1 (`smooth`); the same but `FAIL` when x1 > 2.5
/// (`failgt`); the Rosenbrock residuals 10(x2 − x1²), 1 − x1 after 0.05 s (`slowrosen`).
const CAP: &str = r#"
import json, os, re, shutil, sys, time
out, mode, params, results = sys.argv[1], sys.argv[2], sys.argv[-2], sys.argv[-1]
n = len([f for f in os.listdir(out) if f.startswith('got.')])
shutil.copy(params, os.path.join(out, 'got.%03d.%s' % (n, os.path.basename(params))))
text = open(params).read()
if text.lstrip().startswith('{ DAKOTA_VARS'):
    vals = re.findall(r'\{\s*(\S+)\s*=\s*(.*?)\s*\}', text)
    nv = int(vals[0][1]); evals = [[float(v) for _, v in vals[1:1 + nv]]]
elif text.lstrip()[:1] in '{[':
    j = json.loads(text); j = j if isinstance(j, list) else [j]
    evals = [[v['value'] for v in e['variables']] for e in j]
else:
    rows = [l.split() for l in text.splitlines() if l.strip()]
    evals, i = [], 0
    while i < len(rows):
        nv = int(rows[i][0]); evals.append([float(r[0]) for r in rows[i + 1:i + 1 + nv]])
        i += 1 + nv
        for _ in range(3):
            i += 1 + int(rows[i][0])
        i += 1
        i += 1 + int(rows[i][0])
with open(os.path.join(out, 'calls.jsonl'), 'a') as f:
    f.write(json.dumps({'file': os.path.basename(params), 'x': evals}) + '\n')
sets = []
for x in evals:
    if mode == 'slowrosen':
        time.sleep(0.05)
        sets.append('%r\n%r\n' % (10 * (x[1] - x[0] ** 2), 1 - x[0]))
    elif mode == 'failgt' and x[0] > 2.5:
        sets.append('FAIL\n')
    else:
        sets.append('%r f1\n%r f2\n' % (x[0] + 2 * x[1], x[0] * x[1] - 1))
open(results, 'w').write('#\n'.join(sets))
"#;

struct Run {
    dir: PathBuf,
}

/// Two copies of one set-up: `dakota/` and `builtin/`, each with the deck and the driver.
struct Pair {
    _tmp: tempfile::TempDir,
    dakota: Run,
    builtin: Run,
}

impl Run {
    fn new(dir: PathBuf, deck: &str) -> Run {
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("cap.py"), CAP).unwrap();
        std::fs::write(dir.join("deck.in"), deck).unwrap();
        Run { dir }
    }
    fn read(&self, name: &str) -> String {
        std::fs::read_to_string(self.dir.join(name)).unwrap_or_default()
    }
    /// The parameters files the driver received, by arrival order.
    fn received(&self) -> Vec<(String, String)> {
        let mut names: Vec<String> = std::fs::read_dir(&self.dir)
            .unwrap()
            .filter_map(|e| {
                let n = e.unwrap().file_name().to_string_lossy().into_owned();
                n.starts_with("got.").then_some(n)
            })
            .collect();
        names.sort();
        names
            .into_iter()
            .map(|n| (n.clone(), self.read(&n)))
            .collect()
    }
    fn calls(&self) -> Vec<serde_json::Value> {
        self.read("calls.jsonl")
            .lines()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect()
    }
    fn builtin(&self, extra: &[&str]) -> Output {
        mlsm()
            .args(["calibrate", "deck.in", "--solver", "builtin"])
            .args(extra)
            .current_dir(&self.dir)
            .output()
            .unwrap()
    }
}

/// The driver string for `deck`: `{py} cap.py OUT MODE` with OUT the run's own directory.
fn driver(mode: &str) -> String {
    format!("{} -S -E cap.py . {mode}", python())
}

impl Pair {
    fn new(deck: &str) -> Pair {
        let tmp = tempfile::tempdir().unwrap();
        let dakota = Run::new(tmp.path().join("dakota"), deck);
        let builtin = Run::new(tmp.path().join("builtin"), deck);
        Pair {
            _tmp: tmp,
            dakota,
            builtin,
        }
    }
    fn run_both(&self, dakota: &Path) {
        let o = Command::new(dakota)
            .args(["-i", "deck.in"])
            .current_dir(&self.dakota.dir)
            .output()
            .unwrap();
        assert!(o.status.success(), "dakota: {}", text(&o).0);
        let o = self.builtin.builtin(&[]);
        assert!(o.status.success(), "builtin: {}", text(&o).1);
    }
}

/// Tabular rows as (eval_id, interface, numbers).
fn rows(tab: &str) -> Vec<(String, String, Vec<f64>)> {
    tab.lines()
        .skip(1)
        .map(|l| {
            let w: Vec<&str> = l.split_whitespace().collect();
            (
                w[0].to_string(),
                w[1].to_string(),
                w[2..].iter().map(|v| v.parse().unwrap()).collect(),
            )
        })
        .collect()
}

/// Same header, same points in the same order, values equal to 1e-9 (relative, absolute near
/// zero).
fn assert_same_tabular(a: &str, b: &str, what: &str) {
    assert_eq!(a.lines().next(), b.lines().next(), "{what}: header");
    let (ra, rb) = (rows(a), rows(b));
    assert_eq!(ra.len(), rb.len(), "{what}: rows\n{a}\n{b}");
    assert!(!ra.is_empty(), "{what}: no rows");
    for (x, y) in ra.iter().zip(&rb) {
        assert_eq!((&x.0, &x.1), (&y.0, &y.1), "{what}");
        assert_eq!(x.2.len(), y.2.len(), "{what}");
        for (u, v) in x.2.iter().zip(&y.2) {
            assert!(
                (u - v).abs() <= 1e-9 * u.abs().max(v.abs()).max(1.0),
                "{what}: {u} vs {v}\n{a}\n{b}"
            );
        }
    }
}

fn study_deck(method: &str, vars: &str, iface: &str) -> String {
    format!(
        "environment\n  tabular_data\n    tabular_data_file = 'tab.dat'\n\
         method\n  {method}\n\
         variables\n  continuous_design = 2\n    descriptors 'x1' 'x2'\n{vars}\n\
         interface\n  analysis_drivers = '{}'\n    fork\n{iface}\n\
         responses\n  response_functions = 2\n  no_gradients\n  no_hessians\n",
        driver("smooth")
    )
}

/// Issue 13 point 1: two drivers (one with arguments), four analysis components, in each
/// parameters format: the files each driver received under Dakota and under the fallback are
/// identical, byte for byte (the same lines, labels and values), and the results are the sum
/// of the two drivers' (f1 = 2(x1 + 2 x2)).
#[test]
fn analysis_components_as_dakota_passes_them() {
    let Some(dakota) = require_dakota("analysis_components_as_dakota_passes_them") else {
        return;
    };
    for format in ["standard", "aprepro", "json"] {
        let d = format!(
            "environment\n  tabular_data\n    tabular_data_file = 'tab.dat'\n\
             method\n  list_parameter_study\n    list_of_points = 0.5 1.5  2 3\n\
             variables\n  continuous_design = 2\n    descriptors 'x1' 'x2'\n\
             interface\n  analysis_drivers = '{}' '{} --extra arg'\n    fork\n\
             \x20     parameters_file 'params.in' results_file 'results.out' file_tag\n\
             \x20     parameters_format {format}\n\
             \x20   analysis_components 'mesh=fine' 'solverA' 'compB' 'c d'\n\
             responses\n  response_functions = 2\n  no_gradients\n  no_hessians\n",
            driver("smooth"),
            driver("smooth")
        );
        let p = Pair::new(&d);
        p.run_both(&dakota);
        let (a, b) = (p.dakota.received(), p.builtin.received());
        assert_eq!(a.len(), 4, "{format}: two evaluations × two drivers");
        assert_eq!(a, b, "{format}");
        // Driver 1 gets the first two components, driver 2 the last two.
        let first = &a[0].1;
        assert!(
            first.contains("mesh=fine") && !first.contains("compB"),
            "{first}"
        );
        assert!(a[1].1.contains("compB") && !a[1].1.contains("solverA"));
        assert_same_tabular(
            &p.dakota.read("tab.dat"),
            &p.builtin.read("tab.dat"),
            format,
        );
        let r = rows(&p.builtin.read("tab.dat"));
        assert_eq!(r[0].2, vec![0.5, 1.5, 7.0, -0.5]);
    }
    // A component count that does not divide among the drivers is refused as Dakota refuses
    // it, before any evaluation.
    let d = study_deck(
        "list_parameter_study\n    list_of_points = 1 2",
        "",
        "    analysis_components 'a' 'b' 'c'\n",
    )
    .replace(
        &format!("'{}'", driver("smooth")),
        &format!("'{}' 'x'", driver("smooth")),
    );
    let r = Run::new(tempfile::tempdir().unwrap().keep(), &d);
    let o = r.builtin(&[]);
    let err = text(&o).1;
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("analysis_components") && err.contains("evenly divisible"),
        "{err}"
    );
    assert!(r.calls().is_empty());
}

/// Issue 13 point 2: every parameter-study kind, synchronous and with `asynchronous
/// evaluation_concurrency 2`: the same points in the same order and the same values (1e-9) in
/// the tabular file, a repeated point answered by the cache (not run), and the same
/// evaluation counts.
#[test]
fn parameter_studies_match_dakota() {
    let Some(dakota) = require_dakota("parameter_studies_match_dakota") else {
        return;
    };
    let cases = [
        (
            "list_parameter_study\n    list_of_points = 1 2  3 4  1 2  0.1 -7e-3",
            "",
        ),
        (
            "vector_parameter_study\n    final_point 2 0\n    num_steps 4",
            "    initial_point 1 2",
        ),
        (
            "vector_parameter_study\n    step_vector 0.25 -1\n    num_steps 3",
            "    initial_point 1 2",
        ),
        (
            "centered_parameter_study\n    step_vector 0.1 0.5\n    steps_per_variable 2 1",
            "    initial_point 1 2",
        ),
        (
            "multidim_parameter_study\n    partitions 2 3",
            "    lower_bounds 0 -1\n    upper_bounds 1 2",
        ),
    ];
    for (method, vars) in cases {
        for iface in ["", "    asynchronous evaluation_concurrency 2\n"] {
            let what = format!("{} {}", method.lines().next().unwrap(), iface.trim());
            let p = Pair::new(&study_deck(method, vars, iface));
            p.run_both(&dakota);
            assert_same_tabular(&p.dakota.read("tab.dat"), &p.builtin.read("tab.dat"), &what);
            // The same points reached the driver (in any order when concurrent).
            let pts = |r: &Run| {
                let mut v: Vec<String> = r.calls().iter().map(|c| c["x"].to_string()).collect();
                v.sort();
                v
            };
            assert_eq!(pts(&p.dakota), pts(&p.builtin), "{what}");
            if method.starts_with("list") {
                assert_eq!(
                    p.builtin.calls().len(),
                    3,
                    "{what}: the repeated point is cached"
                );
            }
        }
    }
}

/// failure_capture in a study: `recover` puts its values in the tabular file as Dakota does;
/// the default `abort` stops at the failing evaluation with an error naming it, and the
/// tabular file keeps the evaluations before it.
#[test]
fn study_failures_follow_failure_capture() {
    let Some(dakota) = require_dakota("study_failures_follow_failure_capture") else {
        return;
    };
    let method = "list_parameter_study\n    list_of_points = 1 1  3 1  2 2";
    let recover =
        study_deck(method, "", "    failure_capture recover 99 98\n").replace("smooth", "failgt");
    let p = Pair::new(&recover);
    p.run_both(&dakota);
    assert_same_tabular(
        &p.dakota.read("tab.dat"),
        &p.builtin.read("tab.dat"),
        "recover",
    );
    assert_eq!(
        rows(&p.builtin.read("tab.dat"))[1].2,
        vec![3.0, 1.0, 99.0, 98.0]
    );

    let abort = study_deck(method, "", "").replace("smooth", "failgt");
    let r = Run::new(tempfile::tempdir().unwrap().keep(), &abort);
    let o = r.builtin(&[]);
    let err = text(&o).1;
    assert!(!o.status.success());
    assert!(
        err.contains("evaluation 2") && err.contains("Failure captured: aborting"),
        "{err}"
    );
    let tab = rows(&r.read("tab.dat"));
    assert_eq!(tab.len(), 1, "the evaluation before the abort");
    assert_eq!(r.calls().len(), 2, "nothing runs after the abort");
}

/// Issue 13 point 3: `batch size 2` as Dakota 6.24 runs it: one parameters file per batch
/// with `<batch>:<eval>` ids (the repeated point is not sent), one results file with the
/// sets separated by `#`; the same files and the same tabular data under both.
#[test]
fn batch_interface_as_dakota() {
    let Some(dakota) = require_dakota("batch_interface_as_dakota") else {
        return;
    };
    for format in ["standard", "json"] {
        let iface = format!(
            "      parameters_file 'params.in' results_file 'results.out' file_tag\n\
             \x20     parameters_format {format}\n    batch size 2\n"
        );
        let p = Pair::new(&study_deck(
            "list_parameter_study\n    list_of_points = 1 2  3 4  5 6  1 2  7 8",
            "",
            &iface,
        ));
        p.run_both(&dakota);
        let (a, b) = (p.dakota.received(), p.builtin.received());
        assert_eq!(a.len(), 2, "{format}: two batches");
        assert_eq!(a, b, "{format}");
        assert!(a[1].1.contains("2:5"), "{}", a[1].1);
        assert_same_tabular(
            &p.dakota.read("tab.dat"),
            &p.builtin.read("tab.dat"),
            format,
        );
    }
}

fn rosen_deck() -> String {
    format!(
        "environment\n  tabular_data\n    tabular_data_file = 'tab.dat'\n\
         method\n  nl2sol\n    convergence_tolerance 1e-12\n\
         variables\n  continuous_design = 2\n    initial_point -1.2 1\n    descriptors 'x1' 'x2'\n\
         interface\n  analysis_drivers = '{}'\n    fork\n\
         responses\n  calibration_terms = 2\n  numerical_gradients\n    method_source dakota\n\
         \x20   fd_step_size 1e-6\n  no_hessians\n",
        driver("slowrosen")
    )
}

fn best_bits(out: &str) -> Vec<u64> {
    let j: serde_json::Value = serde_json::from_str(out).unwrap();
    j["best_parameters"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["value"].as_f64().unwrap().to_bits())
        .collect()
}

/// The points of journal records (`x_bits`), rounded to the 16 digits a parameters file
/// carries, as the driver reads them.
fn journaled_points(journal: &str) -> Vec<Vec<f64>> {
    journal
        .lines()
        .skip(1)
        .filter_map(|l| serde_json::from_str::<serde_json::Value>(l).ok())
        .map(|r| {
            r["x_bits"]
                .as_array()
                .unwrap()
                .iter()
                .map(|b| {
                    let x = f64::from_bits(u64::from_str_radix(b.as_str().unwrap(), 16).unwrap());
                    format!("{x:.15e}").parse().unwrap()
                })
                .collect()
        })
        .collect()
}

/// Wait until no process works in `dir` any more (`/proc/PID/cwd`): the drivers that a killed
/// run had started live on, and one may log its call only after its interpreter has started,
/// which under load takes longer than any fixed sleep.
fn wait_for_orphans(dir: &std::path::Path) {
    let dir = dir.canonicalize().unwrap();
    let started = std::time::Instant::now();
    loop {
        let busy = std::fs::read_dir("/proc").unwrap().flatten().any(|e| {
            e.file_name()
                .to_str()
                .is_some_and(|n| n.parse::<u32>().is_ok())
                && std::fs::read_link(e.path().join("cwd")).is_ok_and(|c| c == dir)
        });
        if !busy {
            return;
        }
        assert!(
            started.elapsed().as_secs() < 60,
            "a driver in {dir:?} did not end"
        );
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
}

/// Issue 13 point 4: a calibration killed by SIGKILL in mid-run and re-run with its journal
/// ends with the same best parameters, bit for bit, as an uninterrupted run, and runs no
/// journaled point again; a torn last record (a kill during the write, made here by cutting
/// the file inside a record) is dropped with a warning and its evaluation runs again.
#[test]
fn restart_after_sigkill_gives_the_same_bits() {
    let tmp = tempfile::tempdir().unwrap();
    let whole = Run::new(tmp.path().join("whole"), &rosen_deck());
    let o = whole.builtin(&["--json", "out.json", "-q"]);
    assert!(o.status.success(), "{}", text(&o).1);
    let reference = best_bits(&whole.read("out.json"));
    let total_runs = whole.calls().len();
    let journal = whole.read("mlsm.rst.jsonl");
    assert_eq!(
        journal.lines().count(),
        total_runs + 1,
        "header + one record per run"
    );

    let killed = Run::new(tmp.path().join("killed"), &rosen_deck());
    let mut child = mlsm()
        .args(["calibrate", "deck.in", "--solver", "builtin", "-q"])
        .current_dir(&killed.dir)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let started = std::time::Instant::now();
    loop {
        let n = killed.read("mlsm.rst.jsonl").lines().count();
        if n > total_runs / 2 {
            break;
        }
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before the kill"
        );
        assert!(started.elapsed().as_secs() < 120, "no progress");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let pid = child.id().to_string();
    assert!(Command::new("kill")
        .args(["-KILL", &pid])
        .status()
        .unwrap()
        .success());
    child.wait().unwrap();
    wait_for_orphans(&killed.dir); // a driver started before the kill logs its call and ends
    let journaled = journaled_points(&killed.read("mlsm.rst.jsonl"));
    assert!(journaled.len() < total_runs, "killed in mid-run");
    let before = killed.calls().len();

    let o = killed.builtin(&[
        "--read-restart",
        "mlsm.rst.jsonl",
        "--json",
        "out.json",
        "-q",
    ]);
    let err = text(&o).1;
    assert!(o.status.success(), "{err}");
    assert_eq!(best_bits(&killed.read("out.json")), reference, "{err}");
    let rerun: Vec<Vec<f64>> = killed.calls()[before..]
        .iter()
        .map(|c| serde_json::from_value(c["x"][0].clone()).unwrap())
        .collect();
    for x in &rerun {
        assert!(
            !journaled.contains(x),
            "journaled point {x:?} was run again"
        );
    }
    assert_eq!(rerun.len() + journaled.len(), total_runs);
    assert_eq!(
        killed.read("mlsm.rst.jsonl").lines().count(),
        total_runs + 1,
        "the journal was continued"
    );

    // A torn last record: cut the complete journal inside its last record.
    let torn = Run::new(tmp.path().join("torn"), &rosen_deck());
    let cut = journal.len() - 20;
    std::fs::write(torn.dir.join("j.jsonl"), &journal[..cut]).unwrap();
    let o = torn.builtin(&["--read-restart", "j.jsonl", "--json", "out.json", "-q"]);
    let err = text(&o).1;
    assert!(o.status.success(), "{err}");
    assert!(err.contains("torn") && err.contains("dropped"), "{err}");
    assert_eq!(best_bits(&torn.read("out.json")), reference);
    assert_eq!(
        torn.calls().len(),
        1,
        "only the torn record's evaluation runs: {err}"
    );
    // A journal that is not one is refused before any evaluation.
    std::fs::write(torn.dir.join("bad.jsonl"), "hello\nworld\n").unwrap();
    let o = torn.builtin(&["--read-restart", "bad.jsonl"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).1.contains("bad.jsonl"), "{}", text(&o).1);
    assert_eq!(torn.calls().len(), 1);
}

/// Issue 13 point 6: `--solver dakota` takes `$DAKOTA` first (here a wrapper that leaves a
/// mark and runs the real Dakota); a `$DAKOTA` that is not an executable is an error.
#[test]
fn solver_dakota_finds_dollar_dakota() {
    let Some(dakota) = require_dakota("solver_dakota_finds_dollar_dakota") else {
        return;
    };
    let r = Run::new(
        tempfile::tempdir().unwrap().keep(),
        &study_deck("list_parameter_study\n    list_of_points = 1 2", "", ""),
    );
    let wrapper = r.dir.join("my-dakota");
    std::fs::write(
        &wrapper,
        format!(
            "#!/bin/sh\ntouch \"{}\"\nexec \"{}\" \"$@\"\n",
            r.dir.join("used").display(),
            dakota.display()
        ),
    )
    .unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&wrapper, std::fs::Permissions::from_mode(0o755)).unwrap();
    let o = mlsm()
        .args(["calibrate", "deck.in", "--solver", "dakota"])
        .env("DAKOTA", &wrapper)
        .current_dir(&r.dir)
        .output()
        .unwrap();
    let err = text(&o).1;
    assert!(o.status.success(), "{err}");
    assert!(err.contains("$DAKOTA"), "{err}");
    assert!(r.dir.join("used").exists());
    let o = mlsm()
        .args(["calibrate", "deck.in", "--solver", "dakota"])
        .env("DAKOTA", r.dir.join("nope"))
        .current_dir(&r.dir)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).1.contains("$DAKOTA"), "{}", text(&o).1);
}

/// Issue 13 point 7: what the fallback refuses fails before any evaluation, naming the line
/// and the keyword; the project's figure decks pass the fallback's checks (`mlsm study`, the
/// alias, runs them; `check` stops before the simulations).
#[test]
fn refusals_name_line_and_keyword_and_fig_decks_check() {
    let tmp = tempfile::tempdir().unwrap();
    let refused = [
        (study_deck("sampling\n    samples 4", "", ""), "sampling"),
        (
            study_deck(
                "list_parameter_study\n    import_points_file 'p.dat'",
                "",
                "",
            ),
            "import_points_file",
        ),
        (
            study_deck("list_parameter_study\n    list_of_points 1 2", "", "")
                .replace("no_gradients", "numerical_gradients"),
            "numerical_gradients",
        ),
        (
            study_deck("multidim_parameter_study\n    partitions 2", "", ""),
            "multidim_parameter_study",
        ),
    ];
    for (k, (d, keyword)) in refused.iter().enumerate() {
        let r = Run::new(tmp.path().join(format!("r{k}")), d);
        let o = r.builtin(&[]);
        let err = text(&o).1;
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(
            err.contains(&format!("`{keyword}`")) && err.contains("line "),
            "{err}"
        );
        assert!(r.calls().is_empty(), "{keyword}: nothing ran");
    }
    for fig in ["fig6_damping", "fig7_xi", "fig8_spacing", "fig11_inertia"] {
        let dir = tmp.path().join(fig);
        std::fs::create_dir_all(&dir).unwrap();
        let deck = std::fs::read_to_string(root().join("dakota").join(format!("{fig}.in")))
            .unwrap()
            .replacen("environment\n", "environment\n  check\n", 1);
        std::fs::write(dir.join("deck.in"), deck).unwrap();
        std::fs::copy(root().join("dakota/study.toml"), dir.join("study.toml")).unwrap();
        let o = mlsm()
            .args(["study", "deck.in", "--solver", "builtin"])
            .current_dir(&dir)
            .output()
            .unwrap();
        let err = text(&o).1;
        assert!(o.status.success(), "{fig}: {err}");
        assert!(
            err.contains("deck checked") && err.contains("6 responses"),
            "{err}"
        );
    }
}
