//! Pipelines and resources, through the real binary with real pipes: `-` as a configuration
//! or traces input, `mlsm run` streaming traces.csv, `-o -`, closed pipes, the umask of the
//! output files, and the memory estimate refusing runs that cannot fit.

mod common;

use std::io::{Read, Write};
use std::path::Path;
use std::process::{Command, Output, Stdio};

use common::{mlsm, text};

fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_mlsm")
}

/// Run `mlsm args…` with `input` on stdin; stdout and stderr captured.
fn piped(args: &[&str], input: &[u8]) -> Output {
    let mut child = mlsm()
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdin = child.stdin.take().unwrap();
    let input = input.to_vec();
    // Write from another thread: a large input and a large output must not deadlock.
    let writer = std::thread::spawn(move || {
        let _ = stdin.write_all(&input);
    });
    let out = child.wait_with_output().unwrap();
    writer.join().unwrap();
    out
}

/// `mlsm run --preset quick -q --out DIR`, which must succeed.
fn run_quick_into(dir: &Path) {
    let o = mlsm()
        .args(["run", "--preset", "quick", "-q", "--out"])
        .arg(dir)
        .output()
        .unwrap();
    ok(&o, "run --preset quick --out");
}

fn ok(o: &Output, what: &str) {
    let (_, err) = text(o);
    assert_eq!(o.status.code(), Some(0), "{what}: {err}");
}

fn read(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// `mlsm config --preset quick | mlsm run - | mlsm analyze --config quick.toml -`, as a shell
/// runs it, gives exactly the bytes of the file outputs.
#[test]
fn a_shell_pipeline_gives_the_bytes_of_the_files() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let cfg = d.join("quick.toml");
    let o = mlsm()
        .args(["config", "--preset", "quick"])
        .output()
        .unwrap();
    ok(&o, "config");
    std::fs::write(&cfg, &o.stdout).unwrap();
    // The file way: run into a directory, analyse it there.
    let run_dir = d.join("run");
    run_quick_into(&run_dir);
    let o = mlsm()
        .arg("analyze")
        .arg(&run_dir)
        .arg("-q")
        .output()
        .unwrap();
    ok(&o, "analyze OUT_DIR");
    // The pipe way, through sh.
    let script = format!(
        "set -e; '{b}' config --preset quick | '{b}' run - > '{t}'; \
         '{b}' config --preset quick | '{b}' run - -q | '{b}' analyze --config '{c}' - -q > '{a}'",
        b = bin(),
        t = d.join("piped_traces.csv").display(),
        c = cfg.display(),
        a = d.join("piped_analysis.json").display(),
    );
    let o = Command::new("sh").arg("-c").arg(&script).output().unwrap();
    let (_, err) = text(&o);
    assert_eq!(o.status.code(), Some(0), "{script}: {err}");
    // Diagnostics went to stderr: the summary line of the first `run -` names stdout.
    assert!(
        err.contains("node-steps/s") && err.contains("→ stdout"),
        "{err}"
    );
    let traces = read(&run_dir.join("traces.csv"));
    assert!(traces.len() > 100_000, "{} bytes", traces.len());
    assert!(read(&d.join("piped_traces.csv")) == traces, "traces differ");
    assert!(
        read(&d.join("piped_analysis.json")) == read(&run_dir.join("analysis.json")),
        "analysis.json differs"
    );
}

/// The same through std::process pipes, with the configuration itself from stdin: `run -`
/// names it `stdin`, and `analyze --config -` takes it while OUT_DIR gives the traces.
#[test]
fn configurations_and_traces_come_from_stdin() {
    let dir = tempfile::tempdir().unwrap();
    let quick = mlsm()
        .args(["config", "--preset", "quick"])
        .output()
        .unwrap();
    ok(&quick, "config");
    let run = piped(&["run", "-", "-q"], &quick.stdout);
    ok(&run, "run -");
    assert!(run.stderr.is_empty(), "{}", text(&run).1);
    let out = dir.path().join("a");
    run_quick_into(&out);
    assert!(run.stdout == read(&out.join("traces.csv")));
    // `--out -` is stdout too.
    let dash = mlsm()
        .args(["run", "--preset", "quick", "-q", "--out", "-"])
        .output()
        .unwrap();
    ok(&dash, "run --out -");
    assert!(dash.stdout == run.stdout);
    // Traces from stdin, results into a directory: the files of `mlsm analyze OUT_DIR`.
    let cfg = dir.path().join("quick.toml");
    std::fs::write(&cfg, &quick.stdout).unwrap();
    let res = dir.path().join("res");
    let o = piped(
        &[
            "analyze",
            "--config",
            cfg.to_str().unwrap(),
            "-",
            "-q",
            "--out",
            res.to_str().unwrap(),
        ],
        &run.stdout,
    );
    ok(&o, "analyze - --out");
    let o = mlsm().arg("analyze").arg(&out).arg("-q").output().unwrap();
    ok(&o, "analyze OUT_DIR");
    for f in [
        "picks.csv",
        "velocities.csv",
        "ratios.csv",
        "analysis.json",
        "spectra.csv",
    ] {
        assert!(read(&res.join(f)) == read(&out.join(f)), "{f} differs");
    }
    // The configuration from stdin, the traces from OUT_DIR, analysis.json to stdout.
    let o = piped(
        &[
            "analyze",
            out.to_str().unwrap(),
            "--config",
            "-",
            "-q",
            "-o",
            "-",
        ],
        &quick.stdout,
    );
    ok(&o, "analyze OUT_DIR --config - -o -");
    assert!(o.stdout == read(&out.join("analysis.json")));
    // Errors in a piped configuration name stdin.
    let o = piped(&["run", "-"], b"version = 1\n[lattice]\nspacing = 0.2\n");
    let (_, err) = text(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.starts_with("error: stdin: "), "{err}");
}

#[test]
fn empty_stdin_and_impossible_combinations_are_refused() {
    for (args, frag) in [
        (&["run", "-"][..], "config `-`: stdin is empty"),
        (
            &["bloch", "-", "--summary"][..],
            "config `-`: stdin is empty",
        ),
        (&["analyze", "--config", "-", "-"][..], "both read stdin"),
        (&["analyze", "-"][..], "give --config CONFIG"),
        (&["run", "--preset", "quick", "--plot"][..], "--out"),
        (
            &["run", "--preset", "quick", "--plot", "--out", "-"][..],
            "--plot draws into the output directory: give --out DIR",
        ),
        (
            &[
                "run",
                "--preset",
                "quick",
                "--set",
                "output.snapshots=[1.0]",
            ][..],
            "`output.snapshots` = [1.0]: snapshots are files and need --out DIR",
        ),
    ] {
        let o = piped(args, b"");
        let (out, err) = text(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(frag), "{args:?}: {err}");
        assert!(out.is_empty(), "{args:?} wrote to stdout: {out}");
    }
    // Empty after trimming: only whitespace.
    let o = piped(&["run", "-"], b"  \n\n");
    assert_eq!(o.status.code(), Some(2));
}

/// `-o -` is stdout; `-o FILE` writes the same bytes to the file.
#[test]
fn data_commands_take_dash_for_stdout() {
    let dir = tempfile::tempdir().unwrap();
    for args in [
        &["theory", "mcst"][..],
        &[
            "bloch",
            "--preset",
            "quick",
            "--direction",
            "30",
            "--points",
            "50",
        ][..],
    ] {
        let plain = mlsm().args(args).output().unwrap();
        ok(&plain, "plain");
        let dash = mlsm().args(args).args(["-o", "-"]).output().unwrap();
        ok(&dash, "-o -");
        let file = dir.path().join("out.csv");
        let o = mlsm().args(args).arg("-o").arg(&file).output().unwrap();
        ok(&o, "-o FILE");
        assert!(plain.stdout.len() > 100);
        assert!(dash.stdout == plain.stdout, "{args:?}");
        assert!(read(&file) == plain.stdout, "{args:?}");
        assert!(o.stdout.is_empty());
    }
}

/// A reader that stops early (`| head`) ends the writer quietly with 141 = 128 + SIGPIPE.
#[test]
fn a_closed_pipe_ends_quietly_with_141() {
    for args in [
        // Traces of about 600 kB, far more than a pipe buffer.
        &[
            "run",
            "--preset",
            "quick",
            "--set",
            "time.duration=20",
            "-q",
        ][..],
        &[
            "bloch",
            "--preset",
            "quick",
            "--direction",
            "0",
            "--points",
            "200000",
        ][..],
    ] {
        let mut child = mlsm()
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let mut head = [0u8; 100];
        child
            .stdout
            .as_mut()
            .unwrap()
            .read_exact(&mut head)
            .unwrap();
        drop(child.stdout.take());
        let o = child.wait_with_output().unwrap();
        let (_, err) = text(&o);
        assert_eq!(o.status.code(), Some(141), "{args:?}: {err}");
        assert!(err.is_empty(), "{args:?}: {err}");
    }
    // And through a shell, as users write it.
    let script = format!(
        "'{}' run --preset quick --set time.duration=20 -q | head -n 2 >/dev/null",
        bin()
    );
    let o = Command::new("sh").arg("-c").arg(&script).output().unwrap();
    assert_eq!(o.status.code(), Some(0));
    assert!(o.stderr.is_empty(), "{}", text(&o).1);
}

/// Output files get the umask's permissions (not the temporary file's 0600).
#[cfg(unix)]
#[test]
fn outputs_honour_the_umask() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempfile::tempdir().unwrap();
    for (umask, mode) in [("022", 0o644), ("027", 0o640), ("002", 0o664)] {
        let out = dir.path().join(format!("u{umask}"));
        let curve = dir.path().join(format!("c{umask}.csv"));
        let script = format!(
            "umask {umask} && '{b}' run --preset quick --set 'analysis={{}}' --set \
             'output.snapshots=[1.0]' -q --out '{o}' && '{b}' theory mcst -o '{c}'",
            b = bin(),
            o = out.display(),
            c = curve.display()
        );
        let o = Command::new("sh").arg("-c").arg(&script).output().unwrap();
        assert_eq!(o.status.code(), Some(0), "{}", text(&o).1);
        let mut files: Vec<_> = std::fs::read_dir(&out)
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        files.push(curve);
        assert!(files.len() >= 9, "{files:?}");
        for f in files {
            let m = std::fs::metadata(&f).unwrap().permissions().mode() & 0o777;
            assert_eq!(m, mode, "umask {umask}: {} has {m:o}", f.display());
        }
    }
}

/// Runs that cannot fit are refused before any allocation: exit 2, the keys and the estimate
/// named, no abort. Both commands used to die with "memory allocation of … bytes failed".
#[test]
fn runs_too_large_for_memory_are_refused_with_the_estimate() {
    for (set, part) in [
        ("lattice.spacing=0.0001", "lattice "),
        ("time.duration=1e9", "traces "),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("o");
        let o = mlsm()
            .args(["run", "--preset", "quick", "--set", set, "--out"])
            .arg(&out)
            .env("RUST_BACKTRACE", "1")
            .output()
            .unwrap();
        let (_, err) = text(&o);
        assert_eq!(o.status.code(), Some(2), "{set}: {err}");
        for frag in [
            "preset quick: `lattice.spacing, lattice.radius, time.duration, time.sample_interval, receivers`",
            "the run needs about",
            " GiB of memory",
            part,
            "node-steps",
            "more than the available memory (MemAvailable, ",
        ] {
            assert!(err.contains(frag), "{set}: {frag:?} missing: {err}");
        }
        assert!(
            !err.contains("panicked") && !err.contains("backtrace") && !err.contains("allocation"),
            "{err}"
        );
        assert!(!out.exists());
    }
    // --max-memory (here from the environment) is a limit too, with units.
    let o = mlsm()
        .args(["run", "--preset", "quick", "-q", "--max-memory", "100KiB"])
        .output()
        .unwrap();
    let (out, err) = text(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("more than --max-memory (100 KiB)"), "{err}");
    assert!(out.is_empty());
    let o = mlsm()
        .args(["run", "--preset", "quick", "-q"])
        .env("MLSM_MAX_MEMORY", "64MiB")
        .output()
        .unwrap();
    ok(&o, "run within MLSM_MAX_MEMORY");
    let o = mlsm()
        .args([
            "bloch",
            "--preset",
            "quick",
            "--summary",
            "--max-memory",
            "2 parsecs",
        ])
        .output()
        .unwrap();
    let (_, err) = text(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("unknown unit `parsecs`"), "{err}");
}

/// The estimate against the measured peak resident memory (run.json) on four lattice sizes
/// from 5 to about 330 MB.
///
/// The estimate counts every byte the run allocates (config/estimate.rs); the resident set
/// also holds the program itself, measured here as the peak of a tiny run (its own estimate
/// subtracted), and it holds zero-filled pages only once they are written. The simulator
/// writes its zero-filled grid arrays only at the nodes: eleven of the twelve fields (all but
/// the sponge decay, filled with 1.0) and the validated lattice's two flag arrays, 90 bytes
/// per grid point. So the measured growth lies between the estimate with those 90 bytes
/// counted at the nodes' fraction of the grid only and the estimate itself; 3 % above covers
/// allocator headers and page rounding.
#[test]
fn the_estimate_matches_the_measured_peak_memory() {
    let dir = tempfile::tempdir().unwrap();
    let run = |d: &str| -> serde_json::Value {
        let out = dir.path().join(d);
        let o = mlsm()
            .args(["run", "--preset", "quick", "-q", "--threads", "1"])
            .args(["--set", &format!("lattice.spacing={d}")])
            .args(["--set", "time.duration=0.05", "--out"])
            .arg(&out)
            .output()
            .unwrap();
        ok(&o, d);
        serde_json::from_slice(&read(&out.join("run.json"))).unwrap()
    };
    let num = |v: &serde_json::Value, k: &str| v[k].as_f64().unwrap_or(f64::NAN);
    let tiny = run("0.4");
    let base = num(&tiny, "peak_rss_bytes") - num(&tiny["estimate"], "total_bytes");
    assert!(base > 0.0 && base < 64e6, "program alone: {base} bytes");
    for d in ["0.05", "0.025", "0.0125", "0.01"] {
        let j = run(d);
        let e = &j["estimate"];
        let (est, p, n) = (
            num(e, "total_bytes"),
            num(e, "grid_points"),
            num(e, "nodes"),
        );
        assert_eq!(num(&j, "nodes"), j["nodes"].as_f64().unwrap());
        let grown = num(&j, "peak_rss_bytes") - base;
        let low = est - 90.0 * p * (1.0 - n / p);
        eprintln!(
            "d = {d}: estimate {:.1} MB, measured {:.1} MB above the program's {:.1} MB \
             (ratio {:.3}, lower bound {:.1} MB)",
            est / 1e6,
            grown / 1e6,
            base / 1e6,
            grown / est,
            low / 1e6
        );
        assert!(
            grown >= low && grown <= 1.03 * est,
            "d = {d}: measured {grown} outside [{low}, {}]",
            1.03 * est
        );
    }
}

/// The estimate's record in run.json and the refusal message, against golden files (the
/// quick preset's numbers follow from its configuration alone; `MLSM_BLESS=1` rewrites them).
#[test]
fn estimate_record_and_refusal_message_match_the_golden_files() {
    let golden = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/golden");
    let check = |name: &str, got: &str| {
        let path = golden.join(name);
        if std::env::var_os("MLSM_BLESS").is_some() {
            std::fs::create_dir_all(&golden).unwrap();
            std::fs::write(&path, got).unwrap();
        }
        let want = String::from_utf8(read(&path)).unwrap();
        assert_eq!(got, want, "{} differs", path.display());
    };
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("q");
    run_quick_into(&out);
    let j: serde_json::Value = serde_json::from_slice(&read(&out.join("run.json"))).unwrap();
    assert!(j["peak_rss_bytes"].as_u64().is_some(), "{j}");
    let est = serde_json::to_string_pretty(&j["estimate"]).unwrap() + "\n";
    check("quick_estimate.json", &est);
    let o = mlsm()
        .args(["run", "--preset", "quick", "--max-memory", "100KiB"])
        .args([
            "--set",
            "output.snapshots=[1.0, 2.0]",
            "--set",
            "analysis={}",
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    check("quick_refused.txt", &text(&o).1);
}
