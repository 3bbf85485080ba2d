//! The paper reproduction end to end, on the real binary and the real script:
//! - `scripts/reproduce --quick` (with `MLSM_BIN` = the binary under test) writes every listed
//!   figure (PNG, SVG, data CSV), REPORT.md and report_table.csv; REPORT.md's table says exactly
//!   what report_table.csv says; PNGs stay under 300 KB; with `MLSM_REQUIRE_DAKOTA=1` the report
//!   must state that the real Dakota ran;
//! - a second quick run with one thread regenerates the report's numbers bit for bit;
//! - the committed full-run `results/report_table.csv` regenerates (cheap studies at full scale)
//!   within each row's stated tolerance, and the committed REPORT.md matches its CSV;
//! - bad input: a missing or malformed tabular file and an unknown study name give exit code 2
//!   and a message naming the file (or the study).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use mlsm::reproduce::report::{fmt_sig, MD_DIGITS, TABLE_END, TABLE_START};

const BIN: &str = env!("CARGO_BIN_EXE_mlsm");

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Figure stems every quick run must write.
const FIGURES: &[&str] = &[
    "fig01_mcst",
    "fig09_snapshots",
    "fig13_fem_snapshot",
    "fig14_fem_trace",
    "fem_convergence",
    "fem_refinement",
    "fig15_dispersion",
    "fig04_cosine",
    "fig05_ricker",
    "fig06_damping",
    "fig07_ratio_xi",
    "fig08_spacing",
    "fig10_poisson",
    "fig11_inertia",
    "fig12_calibration_history",
    "calib_band",
];

type Csv = BTreeMap<String, BTreeMap<String, String>>;

/// report_table.csv keyed by id, then column.
fn read_table(path: &Path) -> Csv {
    let mut r = csv::Reader::from_path(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let header: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    assert_eq!(
        header,
        [
            "id",
            "quantity",
            "paper",
            "paper_value",
            "ours",
            "unit",
            "rel_diff",
            "tolerance"
        ]
    );
    let mut out = BTreeMap::new();
    for rec in r.records() {
        let rec = rec.unwrap();
        let m: BTreeMap<String, String> = header
            .iter()
            .cloned()
            .zip(rec.iter().map(String::from))
            .collect();
        assert!(
            out.insert(m["id"].clone(), m).is_none(),
            "duplicate id in {}",
            path.display()
        );
    }
    out
}

/// REPORT.md's table rows: id → cells (id, quantity, paper, ours, unit, rel. diff, tolerance).
fn read_md_table(path: &Path) -> BTreeMap<String, Vec<String>> {
    let md = std::fs::read_to_string(path).unwrap();
    let a = md.find(TABLE_START).expect("table start mark");
    let b = md.find(TABLE_END).expect("table end mark");
    let mut out = BTreeMap::new();
    for line in md[a..b].lines().skip(3) {
        let cells: Vec<String> = line
            .trim()
            .trim_matches('|')
            .split(" | ")
            .map(|c| c.trim().to_string())
            .collect();
        assert_eq!(cells.len(), 7, "row {line:?}");
        out.insert(cells[0].clone(), cells);
    }
    out
}

/// The Markdown table must be the CSV, number for number.
fn assert_md_matches_csv(dir: &Path) {
    let csv = read_table(&dir.join("report_table.csv"));
    let md = read_md_table(&dir.join("REPORT.md"));
    assert_eq!(
        csv.keys().collect::<Vec<_>>(),
        md.keys().collect::<Vec<_>>(),
        "ids of REPORT.md and report_table.csv in {}",
        dir.display()
    );
    for (id, row) in &csv {
        let cells = &md[id];
        let ours: f64 = row["ours"].parse().unwrap_or(f64::NAN);
        assert_eq!(cells[3], fmt_sig(ours, MD_DIGITS), "{id}: ours");
        assert_eq!(cells[4], row["unit"], "{id}: unit");
        let rd = match row["rel_diff"].as_str() {
            "" => "—".to_string(),
            s => format!("{} %", fmt_sig(100.0 * s.parse::<f64>().unwrap(), 3)),
        };
        assert_eq!(cells[5], rd, "{id}: rel. diff");
        let tol: f64 = row["tolerance"].parse().unwrap();
        assert_eq!(cells[6], format!("{tol:e}"), "{id}: tolerance");
        // The relative difference is what ours and paper_value say.
        if let (Ok(p), Ok(d)) = (
            row["paper_value"].parse::<f64>(),
            row["rel_diff"].parse::<f64>(),
        ) {
            assert!(
                ((ours - p) / p.abs() - d).abs() <= 1e-12 * d.abs().max(1.0),
                "{id}"
            );
        }
    }
}

fn dakota_present() -> bool {
    let on_path = std::env::var_os("PATH")
        .is_some_and(|p| std::env::split_paths(&p).any(|d| d.join("dakota").is_file()));
    on_path || root().join(".venv/bin/dakota").is_file()
}

/// One quick run of the script, shared by the tests that read it.
fn quick_run() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("mlsm-reproduce-quick-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let out = Command::new(root().join("scripts/reproduce"))
            .args(["--quick", "--out"])
            .arg(&dir)
            .env("MLSM_BIN", BIN)
            .output()
            .expect("run scripts/reproduce");
        let err = String::from_utf8_lossy(&out.stderr);
        let so = String::from_utf8_lossy(&out.stdout);
        assert!(
            out.status.success(),
            "scripts/reproduce --quick failed:\n{so}\n{err}"
        );
        // A progress line per study.
        for s in [
            "table2",
            "fig01",
            "fig04_05",
            "fig06",
            "fig07",
            "fig08",
            "fig10",
            "fig11",
            "calibration",
        ] {
            assert!(
                err.lines()
                    .any(|l| l.starts_with("mlsm reproduce: [") && l.contains(&format!(" {s} "))),
                "no progress line for {s}:\n{err}"
            );
        }
        dir
    })
}

#[test]
fn quick_run_writes_every_figure_and_the_report() {
    let dir = quick_run();
    for f in FIGURES {
        for ext in ["png", "svg", "data.csv"] {
            let p = dir.join(format!("{f}.{ext}"));
            let len = std::fs::metadata(&p).map(|m| m.len()).unwrap_or(0);
            match ext {
                // A rendered figure with text and curves is never a few bytes.
                "png" => assert!(
                    (10_000..300_000).contains(&len),
                    "{}: {len} bytes (expected 10 KB to 300 KB)",
                    p.display()
                ),
                "svg" => assert!(len > 10_000, "{}: {len} bytes", p.display()),
                _ => {
                    let text = std::fs::read_to_string(&p).unwrap_or_default();
                    assert!(
                        text.starts_with("panel,series,x,y,value\n") && text.lines().count() >= 3,
                        "{}: no plotted data",
                        p.display()
                    );
                }
            }
        }
    }
    let md = std::fs::read_to_string(dir.join("REPORT.md")).unwrap();
    for f in FIGURES {
        assert!(
            md.contains(&format!("({f}.png)")),
            "REPORT.md does not embed {f}.png"
        );
    }
    assert!(
        md.contains("<<<<< Best parameters"),
        "no calibration log excerpt"
    );
    if dakota_present() {
        assert!(
            md.contains("**Calibration solver:** the real Dakota"),
            "Dakota present but not used"
        );
    } else {
        assert!(
            std::env::var("MLSM_REQUIRE_DAKOTA").as_deref() != Ok("1"),
            "MLSM_REQUIRE_DAKOTA=1 but Dakota was not found"
        );
        assert!(
            md.contains("Dakota was not used"),
            "the report must say Dakota did not run"
        );
    }
    assert_md_matches_csv(dir);
    // Every row of the paper's Sec. 3.5 and the ζ/d sweeps is present and finite.
    let t = read_table(&dir.join("report_table.csv"));
    for id in [
        "sec35_ratio_with_rotation",
        "sec35_ratio_without_rotation",
        "fig10_eq75_at_163",
        "fig10_eq75_at_193",
        "fig06_optimal_zeta_with_rotation",
        "fig08_largest_clean_d_delayed",
        "calib_builtin_inertia",
        "calib_static_poisson_builtin",
        "calib_band_builtin_0deg_2_00mhz",
        "calib_band_builtin_30deg_1_00mhz",
        "calib_band_sim_dev_builtin_0deg",
        "calib_stopband_start_builtin_0deg",
        "dispersion_max_dev_leapfrog",
        "eq32_l_sq_bloch_leapfrog",
    ] {
        let v: f64 = t.get(id).unwrap_or_else(|| panic!("no row {id}"))["ours"]
            .parse()
            .unwrap();
        assert!(v.is_finite(), "{id} = {v}");
    }
    // The band study: the static Poisson ratio is (1 − ξ)/(3 + ξ) of the identified ξ, the
    // simulated ratios follow the leapfrog Bloch ones, and the headline says what the
    // single-frequency calibration amounts to.
    let xi: f64 = t["calib_builtin_xi"]["ours"].parse().unwrap();
    let nu: f64 = t["calib_static_poisson_builtin"]["ours"].parse().unwrap();
    assert!(
        (nu - (1.0 - xi) / (3.0 + xi)).abs() < 1e-12,
        "{nu} at ξ = {xi}"
    );
    let dev: f64 = t["calib_band_sim_dev_builtin_0deg"]["ours"]
        .parse()
        .unwrap();
    assert!(dev < 0.02, "simulated vs leapfrog Bloch: {dev}");
    assert!(md.contains("**What the paper's calibration amounts to.**"));
}

/// A second quick run with one worker thread gives the same numbers bit for bit (the first ran
/// with all cores): the report is data, not a snapshot.
#[test]
fn quick_numbers_regenerate_with_one_thread() {
    let first = read_table(&quick_run().join("report_table.csv"));
    let dir = std::env::temp_dir().join(format!("mlsm-reproduce-t1-{}", std::process::id()));
    reproduce_into(
        &[
            "--quick",
            "--threads",
            "1",
            "--only",
            "fig04_05,fig07,fig10,fig11",
        ],
        &dir,
    );
    let second = read_table(&dir.join("report_table.csv"));
    assert!(second.len() >= 15, "too few rows: {}", second.len());
    for (id, row) in &second {
        assert_eq!(
            row["ours"], first[id]["ours"],
            "{id} differs between 1 thread and all cores"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// The committed full run regenerates: the cheap full-scale studies are re-run and each row
/// must match results/report_table.csv within its stated tolerance.
#[test]
fn committed_full_results_regenerate_within_tolerance() {
    let committed = root().join("results");
    assert_md_matches_csv(&committed);
    let table = read_table(&committed.join("report_table.csv"));
    let dir = std::env::temp_dir().join(format!("mlsm-reproduce-full-{}", std::process::id()));
    reproduce_into(&["--only", "table2,fig01,fig06,fig10"], &dir);
    let fresh = read_table(&dir.join("report_table.csv"));
    assert!(fresh.len() >= 15);
    for (id, row) in &fresh {
        let c = table
            .get(id)
            .unwrap_or_else(|| panic!("{id} is not in the committed results/report_table.csv"));
        let (a, b): (f64, f64) = (row["ours"].parse().unwrap(), c["ours"].parse().unwrap());
        let tol: f64 = c["tolerance"].parse().unwrap();
        assert!(
            (a - b).abs() <= tol * b.abs().max(1e-300) || a == b,
            "{id}: regenerated {a}, committed {b}, tolerance {tol}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// `mlsm reproduce ARGS --out DIR`, which must succeed.
fn reproduce_into(args: &[&str], dir: &Path) {
    let out = Command::new(BIN)
        .arg("reproduce")
        .args(args)
        .arg("--out")
        .arg(dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn run_fail(args: &[&str]) -> (i32, String) {
    let out = Command::new(BIN).args(args).output().unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).to_string(),
    )
}

#[test]
fn missing_tabular_file_is_named() {
    let dir = std::env::temp_dir().join(format!("mlsm-reproduce-bad-{}", std::process::id()));
    let deck = root().join("dakota/ci_copper_nl2sol.in");
    let (code, err) = run_fail(&[
        "reproduce",
        "--quick",
        "--only",
        "calibration",
        "--out",
        dir.to_str().unwrap(),
        "--deck",
        deck.to_str().unwrap(),
        "--builtin-tabular",
        "/nonexistent/builtin.dat",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("/nonexistent/builtin.dat") && err.contains("built-in tabular file"),
        "{err}"
    );
    // Nothing is written before the inputs are read.
    assert!(!dir.join("REPORT.md").exists());

    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.dat");
    std::fs::write(
        &bad,
        "%eval_id interface zeta xi inertia least_sq_term_1\n1 NO_ID 0.1 0.2 x 0.5\n",
    )
    .unwrap();
    let (code, err) = run_fail(&[
        "reproduce",
        "--only",
        "calibration",
        "--out",
        dir.to_str().unwrap(),
        "--deck",
        deck.to_str().unwrap(),
        "--builtin-tabular",
        bad.to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("bad.dat") && err.contains("line 2") && err.contains("`x` is not a number"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn unknown_study_is_refused() {
    let (code, err) = run_fail(&["reproduce", "--only", "fig99", "--out", "/tmp/unused-mlsm"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("fig99") && err.contains("fig06"), "{err}");
}
