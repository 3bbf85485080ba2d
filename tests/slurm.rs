//! Dakota evaluations as Slurm job steps (`dakota/ci_copper_slurm.in`, `dakota/slurm-eval`) on
//! a running cluster (`scripts/slurm-local start`), with the real Dakota 6.24 and with the
//! built-in solver: results equal to the serial run's bit for bit, a step the scheduler kills
//! (scancel, time limit) as a failed evaluation, a controller that is down as a clear error,
//! and the thread count taken from Slurm's `SLURM_CPUS_PER_TASK`.
//!
//! The cluster is the one `SLURM_CONF` names, else `.slurm-local/slurm.conf` at the repository
//! root; it must answer `scontrol ping`. Without one the tests that need it print a message and
//! pass, unless `MLSM_REQUIRE_SLURM=1` (CI), in which case they fail; Dakota likewise with
//! `MLSM_REQUIRE_DAKOTA=1`.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

mod common;

use common::{require_dakota, root};

/// The directory of the binary under test, put first on PATH so that decks' `mlsm` is it.
fn bin_dir() -> PathBuf {
    Path::new(env!("CARGO_BIN_EXE_mlsm"))
        .parent()
        .unwrap()
        .to_path_buf()
}

fn path_with_mlsm() -> std::ffi::OsString {
    let mut dirs = vec![bin_dir()];
    if let Some(p) = std::env::var_os("PATH") {
        dirs.extend(std::env::split_paths(&p));
    }
    std::env::join_paths(dirs).unwrap()
}

/// The binary under test, with neither thread-count variable inherited.
fn mlsm() -> Command {
    let mut c = common::mlsm();
    c.env_remove("SLURM_CPUS_PER_TASK");
    c
}

fn skip(test: &str, why: &str) {
    // Straight to the stderr stream: the harness captures `eprintln!` of passing tests.
    let _ = writeln!(std::io::stderr(), "SKIPPED {test}: {why}");
}

/// The cluster's slurm.conf when its controller answers.
fn slurm_conf() -> Result<PathBuf, String> {
    let conf = std::env::var_os("SLURM_CONF")
        .map(PathBuf::from)
        .unwrap_or_else(|| root().join(".slurm-local/slurm.conf"));
    if !conf.is_file() {
        return Err(format!("no Slurm configuration at {}", conf.display()));
    }
    let o = Command::new("scontrol")
        .arg("ping")
        .env("SLURM_CONF", &conf)
        .output()
        .map_err(|e| format!("cannot run scontrol: {e}"))?;
    let out = String::from_utf8_lossy(&o.stdout);
    if out.contains(" is UP") {
        Ok(conf)
    } else {
        Err(format!(
            "the Slurm controller of {} does not answer ({})",
            conf.display(),
            out.trim()
        ))
    }
}

fn require_slurm(test: &str) -> Option<PathBuf> {
    match slurm_conf() {
        Ok(c) => Some(c),
        Err(why) if std::env::var("MLSM_REQUIRE_SLURM").as_deref() == Ok("1") => {
            panic!("{test}: a Slurm cluster is required (MLSM_REQUIRE_SLURM=1): {why}; run scripts/slurm-local start")
        }
        Err(why) => {
            skip(test, &format!("{why} (run `eval \"$(scripts/slurm-local start)\"`, or set MLSM_REQUIRE_SLURM=1 to make this a failure)"));
            None
        }
    }
}

/// The solvers a test runs under: the built-in (`None`) always, the real Dakota when installed
/// (required when `MLSM_REQUIRE_DAKOTA=1`), each with the name messages use.
fn solvers(test: &str) -> Vec<(Option<PathBuf>, &'static str)> {
    let mut v = vec![(None, "built-in")];
    if let Some(d) = require_dakota(test) {
        v.push((Some(d), "Dakota"));
    }
    v
}

/// Run to completion, or kill it after `limit` and fail: a hang must not hang the suite.
fn run_with_deadline(mut cmd: Command, dir: &Path, tag: &str, limit: Duration) -> (Output, f64) {
    let out_path = dir.join(format!("{tag}.stdout"));
    let err_path = dir.join(format!("{tag}.stderr"));
    let t = Instant::now();
    let mut child = cmd
        .stdin(Stdio::null())
        .stdout(std::fs::File::create(&out_path).unwrap())
        .stderr(std::fs::File::create(&err_path).unwrap())
        .spawn()
        .unwrap();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if t.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!(
                "{tag}: still running after {} s; stderr: {}",
                limit.as_secs(),
                std::fs::read_to_string(&err_path).unwrap_or_default()
            );
        }
        std::thread::sleep(Duration::from_millis(100));
    };
    let secs = t.elapsed().as_secs_f64();
    let o = Output {
        status,
        stdout: std::fs::read(&out_path).unwrap(),
        stderr: std::fs::read(&err_path).unwrap(),
    };
    (o, secs)
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A scratch copy of the CI decks (serial and Slurm, with `max_iterations` = `iters`: a few
/// CI-sized evaluations), their base and `slurm-eval`.
fn ci_case(iters: usize) -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    for deck in ["ci_copper_nl2sol.in", "ci_copper_slurm.in"] {
        let d = std::fs::read_to_string(root().join("dakota").join(deck)).unwrap();
        assert!(d.contains("max_iterations = 40"), "{deck}");
        let d = d.replace("max_iterations = 40", &format!("max_iterations = {iters}"));
        std::fs::write(dir.path().join(deck), d).unwrap();
    }
    for f in ["ci_copper.toml", "slurm-eval"] {
        std::fs::copy(root().join("dakota").join(f), dir.path().join(f)).unwrap();
    }
    dir
}

/// `dakota -i DECK` (or `mlsm calibrate DECK --solver builtin`) in `dir` on the cluster `conf`.
fn solve(solver: Option<&Path>, dir: &Path, deck: &str, conf: &Path, limit: u64) -> (Output, f64) {
    let mut c = match solver {
        Some(dakota) => {
            let mut c = Command::new(dakota);
            c.args(["-i", deck]);
            c
        }
        None => {
            let mut c = mlsm();
            c.args(["calibrate", deck, "--solver", "builtin"]);
            c
        }
    };
    c.current_dir(dir)
        .env("PATH", path_with_mlsm())
        .env("SLURM_CONF", conf)
        .env_remove("MLSM_THREADS")
        .env_remove("SLURM_CPUS_PER_TASK");
    let tag = format!(
        "{}-{}",
        if solver.is_some() {
            "dakota"
        } else {
            "builtin"
        },
        deck
    );
    run_with_deadline(c, dir, &tag, Duration::from_secs(limit))
}

/// Issue 15, point 3: the Slurm deck (two job steps at a time, one CPU and so one thread each,
/// a work directory per evaluation) gives tabular data equal to the serial deck's bit for bit,
/// under the real Dakota and under the built-in solver.
#[test]
fn slurm_deck_tabular_equals_the_serial_runs() {
    let test = "slurm_deck_tabular_equals_the_serial_runs";
    let Some(conf) = require_slurm(test) else {
        return;
    };
    for (solver, who) in solvers(test) {
        let solver = solver.as_deref();
        let dir = ci_case(3);
        let (serial, ts) = solve(solver, dir.path(), "ci_copper_nl2sol.in", &conf, 600);
        assert!(serial.status.success(), "{who} serial: {}", stderr(&serial));
        let (slurm, tp) = solve(solver, dir.path(), "ci_copper_slurm.in", &conf, 600);
        assert!(slurm.status.success(), "{who} Slurm: {}", stderr(&slurm));
        let a = std::fs::read_to_string(dir.path().join("ci_copper_nl2sol.dat")).unwrap();
        let b = std::fs::read_to_string(dir.path().join("ci_copper_slurm.dat")).unwrap();
        println!(
            "{who}: serial {ts:.1} s, Slurm {tp:.1} s, {} rows",
            a.lines().count() - 1
        );
        // Three iterations: the start and at least three steps (finite differences are not
        // tabulated).
        assert!(a.lines().count() >= 5, "{who}: {a}");
        assert_eq!(
            a, b,
            "{who}: the Slurm run's tabular data differ from the serial run's"
        );
    }
}

/// A one-variable deck (r = x − 3 by a shell driver) whose first evaluation hangs until the
/// scheduler ends it; `failure_capture recover 99` turns it into the value 99. `srun_extra` is
/// appended to the srun options (with its leading blank: two blanks would be an empty word).
fn fault_case(name: &str, srun_extra: &str) -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path();
    std::fs::copy(root().join("dakota/slurm-eval"), p.join("slurm-eval")).unwrap();
    let marker = p.join("slow.started");
    let driver = p.join("fault.sh");
    std::fs::write(
        &driver,
        format!(
            "#!/bin/sh\n\
             # $1 params, $2 results: r = x - 3; evaluation 1 waits for the scheduler's kill\n\
             x=$(awk 'NR == 2 {{ print $1 }}' \"$1\")\n\
             id=$(awk '$2 == \"eval_id\" {{ print $1 }}' \"$1\")\n\
             if [ \"$id\" = 1 ]; then touch '{}'; sleep 600; fi\n\
             awk -v x=\"$x\" 'BEGIN {{ printf \"%.17e\\n\", x - 3 }}' > \"$2.tmp\" && mv \"$2.tmp\" \"$2\"\n",
            marker.display()
        ),
    )
    .unwrap();
    std::process::Command::new("chmod")
        .args(["+x"])
        .arg(&driver)
        .status()
        .unwrap();
    let deck = format!(
        "environment\n  tabular_data\n    tabular_data_file = 'fault.dat'\n\
         method\n  nl2sol\n    max_function_evaluations = 12\n\
         variables\n  continuous_design = 1\n    descriptors 'x'\n    initial_point 0.0\n    lower_bounds -10.0\n    upper_bounds 10.0\n\
         interface\n  analysis_drivers = 'slurm-eval srun --quiet -n1 -J {name}{srun_extra} -- {}'\n    fork\n      parameters_file = 'params.in'\n      results_file = 'results.out'\n      work_directory named 'wd' directory_tag\n    failure_capture recover 99.0\n\
         responses\n  calibration_terms = 1\n  numerical_gradients\n    method_source dakota\n    interval_type forward\n    fd_step_size = 1.0e-4\n  no_hessians\n",
        driver.display()
    );
    std::fs::write(p.join("fault.in"), deck).unwrap();
    dir
}

/// Start the fault deck, and `kill` once its slow evaluation runs (None: let Slurm end it).
fn run_fault(
    solver: Option<&Path>,
    dir: &Path,
    conf: &Path,
    kill_name: Option<&str>,
    limit: u64,
) -> (Output, f64) {
    let marker = dir.join("slow.started");
    let done = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let killer = kill_name.map(|name| {
        let (conf, name, marker) = (conf.to_path_buf(), name.to_string(), marker.clone());
        let done = done.clone();
        std::thread::spawn(move || {
            while !marker.exists() {
                if done.load(std::sync::atomic::Ordering::SeqCst) {
                    return false;
                }
                std::thread::sleep(Duration::from_millis(100));
            }
            let st = Command::new("scancel")
                .args(["--name", &name])
                .env("SLURM_CONF", &conf)
                .status()
                .unwrap();
            assert!(st.success(), "scancel --name {name}");
            true
        })
    });
    let r = solve(solver, dir, "fault.in", conf, limit);
    done.store(true, std::sync::atomic::Ordering::SeqCst);
    if let Some(k) = killer {
        assert!(
            k.join().unwrap(),
            "the slow evaluation never started: {}",
            stderr(&r.0)
        );
    }
    r
}

/// The first tabular row's response: the recovered 99 when evaluation 1 failed.
fn first_response(dir: &Path) -> f64 {
    let t = std::fs::read_to_string(dir.join("fault.dat")).unwrap();
    let row = t.lines().nth(1).expect("no evaluation tabulated");
    let w: Vec<&str> = row.split_whitespace().collect();
    assert_eq!(w[0], "1", "{row}");
    w.last().unwrap().parse().unwrap()
}

/// The fault deck's run went on after evaluation 1 was killed: `slurm-eval` said so, the
/// recovered 99 is evaluation 1's value, and Dakota reported the capture.
fn assert_recovered(o: &Output, dir: &Path, who: &str) {
    let err = stderr(o);
    assert!(o.status.success(), "{who}: {err}");
    assert!(
        err.contains("slurm-eval: the Slurm job step was killed by signal"),
        "{who}: {err}"
    );
    assert_eq!(first_response(dir), 99.0, "{who}");
    if who == "Dakota" {
        let out = String::from_utf8_lossy(&o.stdout);
        let captured =
            "Failure captured: recovering with specified function values for evaluation 1.";
        assert!(out.contains(captured), "{out}");
    }
}

/// Issue 15, point 4: a job step cancelled with `scancel` ends as a failed evaluation under
/// both solvers: `slurm-eval` writes `FAIL`, the deck's `failure_capture recover 99` gives
/// evaluation 1 the value 99 (the true residual there is −3), and the study goes on to the end.
#[test]
fn scancel_makes_a_failed_evaluation() {
    let test = "scancel_makes_a_failed_evaluation";
    let Some(conf) = require_slurm(test) else {
        return;
    };
    for (solver, who) in solvers(test) {
        let name = format!("mlsm-test-{}-scancel-{who}", std::process::id());
        let dir = fault_case(&name, "");
        let (o, secs) = run_fault(solver.as_deref(), dir.path(), &conf, Some(&name), 300);
        assert_recovered(&o, dir.path(), who);
        println!("{who}: scancel'ed evaluation recovered, run {secs:.1} s");
    }
}

/// Issue 15, point 4: a job step over its time limit (`srun -t 1`: Slurm's limits are whole
/// minutes, enforced on its next check) ends as a failed evaluation, here under the real
/// Dakota when it is installed (the built-in solver otherwise: one minute's wait is enough).
#[test]
fn time_limit_makes_a_failed_evaluation() {
    let test = "time_limit_makes_a_failed_evaluation";
    let Some(conf) = require_slurm(test) else {
        return;
    };
    let (solver, who) = solvers(test).pop().unwrap();
    let name = format!("mlsm-test-{}-timelimit", std::process::id());
    let dir = fault_case(&name, " -t 1");
    let (o, secs) = run_fault(solver.as_deref(), dir.path(), &conf, None, 400);
    assert_recovered(&o, dir.path(), who);
    assert!(
        stderr(&o).contains("DUE TO TIME LIMIT"),
        "{who}: {}",
        stderr(&o)
    );
    assert!(
        secs >= 60.0,
        "killed after {secs} s, before its 1-minute limit"
    );
    println!("{who}: time-limited evaluation recovered, run {secs:.1} s");
}

/// Issue 15, point 4: with the controller down (a slurm.conf whose controller port nobody
/// listens on) the study stops at the first evaluation with an error that names Slurm and the
/// command, writes no results file, and does not hang.
#[test]
fn scheduler_down_stops_with_a_clear_error() {
    let test = "scheduler_down_stops_with_a_clear_error";
    let Some(conf) = require_slurm(test) else {
        return;
    };
    // A port that was free a moment ago.
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    for (solver, who) in solvers(test) {
        let solver = solver.as_deref();
        let dir = ci_case(3);
        let text = std::fs::read_to_string(&conf).unwrap();
        let down: String = text
            .lines()
            .map(|l| {
                if l.starts_with("SlurmctldPort=") {
                    format!("SlurmctldPort={port}\n")
                } else {
                    format!("{l}\n")
                }
            })
            .collect();
        assert_ne!(down, text, "no SlurmctldPort line in {}", conf.display());
        let down_conf = dir.path().join("down.conf");
        std::fs::write(&down_conf, down).unwrap();
        let (o, secs) = solve(solver, dir.path(), "ci_copper_slurm.in", &down_conf, 120);
        let err = stderr(&o) + &String::from_utf8_lossy(&o.stdout);
        assert!(
            !o.status.success(),
            "{who}: the run succeeded without a controller"
        );
        assert!(
            err.contains("slurm-eval: `srun --quiet -N1 -n1 -c1 -J mlsm-eval mlsm dakota --config ci_copper.toml")
                && err.contains("Slurm's controller does not answer"),
            "{who}: {err}"
        );
        assert!(
            err.contains("cannot open results file"),
            "{who}: the study did not stop on the missing results file: {err}"
        );
        assert!(
            !dir.path().join("ci_copper_slurm.dat").exists() || {
                let t = std::fs::read_to_string(dir.path().join("ci_copper_slurm.dat")).unwrap();
                t.lines().count() == 1
            }
        );
        println!("{who}: stopped after {secs:.1} s without a controller");
    }
}

/// `mlsm run` on the quick preset for 1 µs: enough to record the thread count in run.json.
const QUICK_RUN: [&str; 7] = [
    "run",
    "--preset",
    "quick",
    "-q",
    "--set",
    "time.duration=1",
    "--out",
];

fn threads_of(out: &Path) -> u64 {
    let run: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("run.json")).unwrap()).unwrap();
    run["threads"].as_u64().unwrap()
}

/// Issue 15, point 2: the thread count comes from `SLURM_CPUS_PER_TASK` when set, and
/// `MLSM_THREADS` and `--threads` override it (run.json records the count used); a value Slurm
/// would never set is refused, naming the variable. On the cluster, `srun -c1` sets it itself.
#[test]
fn threads_follow_slurm_cpus_per_task() {
    let dir = tempfile::tempdir().unwrap();
    let run = |tag: &str, env: &[(&str, &str)], args: &[&str]| {
        let out = dir.path().join(tag);
        let mut c = mlsm();
        c.args(QUICK_RUN)
            .arg(&out)
            .args(args)
            .envs(env.iter().copied());
        (c.output().unwrap(), out)
    };
    for (tag, env, args, want) in [
        ("slurm3", vec![("SLURM_CPUS_PER_TASK", "3")], vec![], 3),
        (
            "env2",
            vec![("SLURM_CPUS_PER_TASK", "3"), ("MLSM_THREADS", "2")],
            vec![],
            2,
        ),
        (
            "flag1",
            vec![("SLURM_CPUS_PER_TASK", "3"), ("MLSM_THREADS", "2")],
            vec!["--threads", "1"],
            1,
        ),
    ] {
        let (o, out) = run(tag, &env, &args);
        assert!(o.status.success(), "{tag}: {}", stderr(&o));
        assert_eq!(threads_of(&out), want, "{tag}");
    }
    let (o, out) = run("bad", &[("SLURM_CPUS_PER_TASK", "0")], &[]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("SLURM_CPUS_PER_TASK = \"0\""),
        "{}",
        stderr(&o)
    );
    assert!(!out.exists());

    let Some(conf) = require_slurm("threads_follow_slurm_cpus_per_task (on the cluster)") else {
        return;
    };
    for (tag, extra, want) in [("srun-c1", "", 1), ("srun-c1-env2", "2", 2)] {
        let out = dir.path().join(tag);
        let mut c = Command::new("srun");
        c.args(["--quiet", "-n1", "-c1"]);
        if !extra.is_empty() {
            c.arg(format!("--export=ALL,MLSM_THREADS={extra}"));
        }
        c.arg(env!("CARGO_BIN_EXE_mlsm"))
            .args(QUICK_RUN)
            .arg(&out)
            .env("SLURM_CONF", &conf)
            .env_remove("MLSM_THREADS")
            .env_remove("SLURM_CPUS_PER_TASK");
        let (o, _) = run_with_deadline(c, dir.path(), tag, Duration::from_secs(120));
        assert!(o.status.success(), "{tag}: {}", stderr(&o));
        assert_eq!(threads_of(&out), want, "{tag}");
    }
}

/// Issue 15, point 4, with the built-in solver's restart journal: a cluster study killed
/// mid-way (its whole process group, srun steps included, as when the batch job that holds it
/// ends) resumes with `--read-restart`, serves the journaled evaluations instead of submitting
/// them again, and ends with the tabular data of an uninterrupted serial run, bit for bit.
#[test]
fn interrupted_slurm_study_resumes_from_the_journal() {
    use std::os::unix::process::CommandExt;
    let test = "interrupted_slurm_study_resumes_from_the_journal";
    let Some(conf) = require_slurm(test) else {
        return;
    };
    let dir = ci_case(3);
    let p = dir.path();
    let (serial, _) = solve(None, p, "ci_copper_nl2sol.in", &conf, 600);
    assert!(serial.status.success(), "serial: {}", stderr(&serial));
    let journal = p.join("mlsm.rst.jsonl");
    let _ = std::fs::remove_file(&journal);
    // The first run, killed once the journal holds its header and five evaluations.
    let mut first = mlsm();
    first
        .args(["calibrate", "ci_copper_slurm.in", "--solver", "builtin"])
        .current_dir(p)
        .env("PATH", path_with_mlsm())
        .env("SLURM_CONF", &conf)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .process_group(0);
    let mut child = first.spawn().unwrap();
    let t = Instant::now();
    let journaled = || {
        std::fs::read_to_string(&journal)
            .map(|s| s.lines().count())
            .unwrap_or(0)
    };
    while journaled() < 6 {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the first run ended before it was interrupted"
        );
        assert!(t.elapsed().as_secs() < 300, "no journal after 300 s");
        std::thread::sleep(Duration::from_millis(50));
    }
    let st = Command::new("kill")
        .args(["-KILL", "--", &format!("-{}", child.id())])
        .status()
        .unwrap();
    assert!(st.success());
    let _ = child.wait();
    let mut second = mlsm();
    second
        .args(["calibrate", "ci_copper_slurm.in", "--solver", "builtin"])
        .args(["--read-restart", "mlsm.rst.jsonl"])
        .current_dir(p)
        .env("PATH", path_with_mlsm())
        .env("SLURM_CONF", &conf);
    let (o, secs) = run_with_deadline(second, p, "resumed", Duration::from_secs(600));
    let err = stderr(&o);
    assert!(o.status.success(), "resumed: {err}");
    let served = err
        .lines()
        .find_map(|l| {
            l.strip_prefix("mlsm calibrate: ")?
                .split(" of ")
                .next()?
                .parse::<usize>()
                .ok()
        })
        .unwrap_or_else(|| panic!("no `N of M evaluations served` line: {err}"));
    assert!(served >= 5, "only {served} served from the journal: {err}");
    assert!(
        err.contains("evaluations served from the restart journal"),
        "{err}"
    );
    let a = std::fs::read_to_string(p.join("ci_copper_nl2sol.dat")).unwrap();
    let b = std::fs::read_to_string(p.join("ci_copper_slurm.dat")).unwrap();
    assert_eq!(
        a, b,
        "the resumed study's tabular data differ from the serial run's"
    );
    println!("resumed with {served} journaled evaluations in {secs:.1} s");
}
