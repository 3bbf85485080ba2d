//! Integration tests of the real `mlsm` binary.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn mlsm() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_mlsm"));
    c.env_remove("MLSM_THREADS");
    c
}

fn data(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(p)
}

fn text(o: &Output) -> (String, String) {
    (
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

#[test]
fn bad_configs_fail_cleanly_with_messages_naming_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let mut n = 0;
    for entry in std::fs::read_dir(data("bad-configs")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("toml") {
            continue;
        }
        let body = std::fs::read_to_string(&path).unwrap();
        let expect: Vec<&str> = body
            .lines()
            .next()
            .and_then(|l| l.strip_prefix("# expect: "))
            .expect("first line of a bad config is `# expect: ...`")
            .split(' ')
            .collect();
        let out = dir.path().join(path.file_stem().unwrap());
        let o = mlsm()
            .arg("run")
            .arg(&path)
            .arg("--out")
            .arg(&out)
            .arg("-q")
            .output()
            .unwrap();
        let (_, err) = text(&o);
        assert_eq!(o.status.code(), Some(2), "{}: {err}", path.display());
        // Fragments are space-separated in the expect line; a quoted fragment may hold spaces.
        let joined = expect.join(" ");
        for frag in split_fragments(&joined) {
            assert!(
                err.contains(&frag),
                "{}: stderr lacks {frag:?}: {err}",
                path.display()
            );
        }
        assert!(
            err.contains(path.file_name().unwrap().to_str().unwrap()),
            "message names the file: {err}"
        );
        assert!(
            !out.exists(),
            "{}: partial output left behind",
            path.display()
        );
        n += 1;
    }
    assert!(n >= 15, "only {n} bad configs found");
}

/// Split `a 'b c' d` into ["a", "b c", "d"].
fn split_fragments(s: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut quoted = false;
    for ch in s.chars() {
        match ch {
            '\'' => {
                quoted = !quoted;
                if !quoted && !cur.is_empty() {
                    out.push(std::mem::take(&mut cur));
                }
            }
            ' ' if !quoted => {
                if !cur.is_empty() {
                    out.push(std::mem::take(&mut cur));
                }
            }
            c => cur.push(c),
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

#[test]
fn bad_overrides_and_presets_are_input_errors() {
    let dir = tempfile::tempdir().unwrap();
    for (args, frag) in [
        (vec!["--preset", "nope"], "unknown preset `nope`"),
        (
            vec!["--preset", "quick", "--set", "novalue"],
            "expected key=value",
        ),
        (vec!["--preset", "quick", "--set", "time.bogus=1"], "bogus"),
        (
            vec!["--preset", "quick", "--set", "damping.zeta=2"],
            "`damping.zeta` = 2: must be in [0, 1]",
        ),
    ] {
        let out = dir.path().join("o");
        let o = mlsm()
            .arg("run")
            .args(&args)
            .arg("-o")
            .arg(&out)
            .arg("-q")
            .output()
            .unwrap();
        let (_, err) = text(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(frag), "{args:?}: {err}");
        assert!(!out.exists());
    }
    let o = mlsm()
        .args(["run", "/nonexistent/cfg.toml", "-o", "/tmp/mlsm-none"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o)
        .1
        .contains("cannot read config /nonexistent/cfg.toml"));
}

fn run_quick(dir: &Path, name: &str, extra: &[&str]) -> PathBuf {
    let out = dir.join(name);
    let o = mlsm()
        .args(["run", "--preset", "quick", "-q", "--set", "time.duration=3"])
        .args(extra)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o).1);
    out
}

#[test]
fn traces_are_bit_identical_across_thread_counts_and_repeats() {
    let dir = tempfile::tempdir().unwrap();
    let a =
        std::fs::read(run_quick(dir.path(), "t1", &["--threads", "1"]).join("traces.csv")).unwrap();
    let b =
        std::fs::read(run_quick(dir.path(), "t2", &["--threads", "2"]).join("traces.csv")).unwrap();
    let c = std::fs::read(run_quick(dir.path(), "t2b", &["--threads", "2"]).join("traces.csv"))
        .unwrap();
    let out = dir.path().join("env3");
    let o = mlsm()
        .args([
            "run",
            "--preset",
            "quick",
            "-q",
            "--set",
            "time.duration=3",
            "--out",
        ])
        .arg(&out)
        .env("MLSM_THREADS", "3")
        .output()
        .unwrap();
    assert!(o.status.success());
    let d = std::fs::read(out.join("traces.csv")).unwrap();
    assert!(a.len() > 10_000);
    assert!(a == b && b == c && c == d);
    let run: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("run.json")).unwrap()).unwrap();
    assert_eq!(run["threads"], 3);
}

#[test]
fn run_writes_every_output_in_its_documented_format() {
    let dir = tempfile::tempdir().unwrap();
    let out = run_quick(
        dir.path(),
        "o",
        &[
            "--set",
            "output.snapshots=[1.0, 2.5]",
            "--set",
            "receivers.points=[[1.0, -2.0]]",
        ],
    );
    let traces = std::fs::read_to_string(out.join("traces.csv")).unwrap();
    let mut lines = traces.lines();
    assert_eq!(
        lines.next().unwrap(),
        "time_us,receiver,x_mm,y_mm,offset_mm,ux_mm,uy_mm,theta_rad"
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    // quick: 7 surface receivers + 1 point; 3 µs at sample interval 0.02 µs.
    let run: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("run.json")).unwrap()).unwrap();
    let steps = run["steps"].as_u64().unwrap();
    let si = run["sample_interval_us"].as_f64().unwrap();
    let dt = run["dt_us"].as_f64().unwrap();
    let samples = (steps as f64 * dt / si).round() as usize + 1;
    assert_eq!(rows.len(), samples * 8);
    assert!(rows.iter().all(|r| r.len() == 8
        && r.iter()
            .skip(5)
            .all(|v| v.parse::<f64>().is_ok_and(f64::is_finite))));
    // The point receiver is snapped to a node within d/√3 (the farthest a point can be from its
    // nearest node) and reported as such.
    let rec = &run["receivers"][7];
    assert_eq!(rec["id"], "p00");
    let (sx, sy) = (
        rec["snapped_mm"][0].as_f64().unwrap(),
        rec["snapped_mm"][1].as_f64().unwrap(),
    );
    assert!(((sx - 1.0).powi(2) + (sy + 2.0).powi(2)).sqrt() <= 0.2 / 3f64.sqrt() + 1e-12);
    for key in [
        "dt_us",
        "dt_crit_us",
        "omega_max_rad_per_us",
        "steps",
        "nodes",
        "bonds",
        "wall_time_s",
        "node_steps_per_s",
        "energy",
        "peak_rss_bytes",
    ] {
        assert!(!run[key].is_null(), "run.json lacks {key}");
    }
    assert!(
        (dt - 0.5 * run["dt_crit_us"].as_f64().unwrap()).abs() < 1e-15,
        "default safety 0.5"
    );
    // The effective config reloads and reproduces the run.
    let again = dir.path().join("again");
    let o = mlsm()
        .arg("run")
        .arg(out.join("config.toml"))
        .args(["-q", "--out"])
        .arg(&again)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o).1);
    assert_eq!(
        traces,
        std::fs::read_to_string(again.join("traces.csv")).unwrap()
    );
    // Two VTK snapshots with as many points as nodes.
    let mut vtus: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "vtu"))
        .collect();
    vtus.sort();
    assert_eq!(vtus.len(), 2);
    let vtu = std::fs::read_to_string(&vtus[0]).unwrap();
    assert!(vtu.contains(&format!("NumberOfPoints=\"{}\"", run["nodes"])));
    assert!(vtu.trim_end().ends_with("</VTKFile>"));
    // No temporary files left behind.
    assert!(std::fs::read_dir(&out).unwrap().all(|e| !e
        .unwrap()
        .file_name()
        .to_string_lossy()
        .ends_with(".tmp")));
}

#[test]
fn bloch_cli_modes() {
    let o = mlsm().args(["bloch", "--k", "3,1"]).output().unwrap();
    assert!(o.status.success());
    let w: Vec<f64> = text(&o)
        .0
        .split_whitespace()
        .map(|s| s.parse().unwrap())
        .collect();
    assert_eq!(w.len(), 3);
    assert!(w[0] < w[1] && w[1] < w[2]);
    let p = mlsm::bloch::LatticeParams {
        d: 0.08,
        mass: 49.72,
        inertia: 0.04,
        kn: 77_890.0,
        ks: 0.2 * 77_890.0,
    };
    let exact = p.frequencies(3.0, 1.0);
    for k in 0..3 {
        assert_eq!(w[k], exact[k], "printed with round-trip precision");
    }
    let o = mlsm()
        .args(["bloch", "--summary", "--set", "lattice.inertia=0.4"])
        .output()
        .unwrap();
    let v: serde_json::Value = serde_json::from_str(&text(&o).0).unwrap();
    for key in [
        "c_p",
        "c_s_relaxed",
        "c_s_frozen",
        "omega_r",
        "omega_max",
        "dt_crit_us",
    ] {
        assert!(v[key].as_f64().is_some_and(|x| x > 0.0), "{key}");
    }
    let expect_r = (3.0 * 0.2 * 77_890.0 * 0.0064 / 0.4f64).sqrt();
    assert!((v["omega_r"].as_f64().unwrap() - expect_r).abs() < 1e-12 * expect_r);
    let o = mlsm()
        .args([
            "bloch",
            "--direction",
            "30",
            "--kmax",
            "20",
            "--points",
            "10",
        ])
        .output()
        .unwrap();
    let csv = text(&o).0;
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(
        lines[0],
        "k_per_mm,omega_1_rad_per_us,omega_2_rad_per_us,omega_3_rad_per_us"
    );
    assert_eq!(lines.len(), 11);
    let last: Vec<f64> = lines[10].split(',').map(|s| s.parse().unwrap()).collect();
    let a = 30f64.to_radians();
    assert_eq!(
        &last[1..],
        &p.frequencies(20.0 * a.cos(), 20.0 * a.sin())[..]
    );
    for bad in [
        vec!["bloch"],
        vec!["bloch", "--k", "x,1"],
        vec!["bloch", "--k", "1,2", "--summary"],
    ] {
        let o = mlsm().args(&bad).output().unwrap();
        assert_eq!(o.status.code(), Some(2), "{bad:?}");
    }
}

#[test]
fn config_prints_presets_that_load() {
    let o = mlsm()
        .args(["config", "--preset", "paper-table2"])
        .output()
        .unwrap();
    assert!(o.status.success());
    let body = text(&o).0;
    assert!(body.contains("# ") && body.contains("spacing = 0.08"));
    let setup = mlsm::config::load(&body, "stdout", &[]).unwrap();
    assert_eq!(setup.steps, 1000);
    let o = mlsm().args(["config", "--list"]).output().unwrap();
    assert!(text(&o).0.contains("paper-table2") && text(&o).0.contains("quick"));
}
