//! Helpers shared by the integration tests that run `mlsm calibrate` and the real Dakota.
#![allow(dead_code)]

use std::io::Write;
use std::path::PathBuf;
use std::process::{Command, Output};

pub fn mlsm() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_mlsm"));
    c.env_remove("MLSM_THREADS");
    c
}

pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

pub fn text(o: &Output) -> (String, String) {
    (
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// The real Python interpreter (not a pyenv shim, which costs ~200 ms per start).
pub fn python() -> String {
    let o = Command::new("python3")
        .args(["-c", "import sys; print(sys.executable)"])
        .output()
        .expect("python3 is needed for the calibrate tests (test drivers are Python scripts)");
    String::from_utf8_lossy(&o.stdout).trim().to_string()
}

pub fn dakota() -> Option<PathBuf> {
    if let Some(d) = std::env::var_os("DAKOTA") {
        return Some(PathBuf::from(d));
    }
    if let Some(p) = std::env::var_os("PATH") {
        for d in std::env::split_paths(&p) {
            if d.join("dakota").is_file() {
                return Some(d.join("dakota"));
            }
        }
    }
    let v = root().join(".venv/bin/dakota");
    v.is_file().then_some(v)
}

/// Dakota, or `None` after printing why the test is skipped (a failure when
/// `MLSM_REQUIRE_DAKOTA=1`).
pub fn require_dakota(test: &str) -> Option<PathBuf> {
    let d = dakota();
    if d.is_none() {
        assert!(
            std::env::var("MLSM_REQUIRE_DAKOTA").as_deref() != Ok("1"),
            "{test}: MLSM_REQUIRE_DAKOTA=1 but Dakota was not found (scripts/install-dakota)"
        );
        // Straight to the stderr stream: the test harness captures `println!`/`eprintln!` of a
        // passing test, and a skip must be visible.
        let _ = writeln!(
            std::io::stderr(),
            "{test}: SKIPPED: Dakota not found (scripts/install-dakota installs it)"
        );
    }
    d
}
