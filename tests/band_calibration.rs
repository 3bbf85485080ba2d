//! The multi-frequency copper calibration (`dakota/ci_copper_band_nl2sol.in`, the CI-sized
//! variant of `calibrate_copper_band_nl2sol.in`): the `ps_band_ratio_residuals` response
//! (c_P(f)/c_S(f) against copper's 1.9304 at 1, 1.5 and 2 MHz, one Ricker run per frequency),
//! run by the built-in solver and by the real Dakota 6.24, checked against each other, against
//! the exact (leapfrog-discretised Bloch) lattice at the optimum, and rendered by
//! `mlsm reproduce`'s band-fit study. The Dakota part fails when `MLSM_REQUIRE_DAKOTA=1` and
//! Dakota is missing; otherwise it is skipped with a message.

mod common;

use std::path::Path;

use common::{mlsm, require_dakota, root, text};

const FREQS: [f64; 3] = [1.0, 1.5, 2.0];
const TARGET: f64 = 1.9304;

fn case() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    for f in ["ci_copper_band_nl2sol.in", "ci_copper_band.toml"] {
        std::fs::copy(root().join("dakota").join(f), dir.path().join(f)).unwrap();
    }
    dir
}

/// `mlsm calibrate` of the deck with `solver`; the tabular file is renamed to `<solver>.dat`.
fn calibrate(dir: &Path, solver: &str) -> serde_json::Value {
    let json = dir.join(format!("{solver}.json"));
    let o = mlsm()
        .current_dir(dir)
        .args([
            "calibrate",
            "ci_copper_band_nl2sol.in",
            "--solver",
            solver,
            "--json",
        ])
        .arg(&json)
        .output()
        .unwrap();
    let (out, err) = text(&o);
    assert!(o.status.success(), "{solver}: {err}");
    std::fs::write(dir.join(format!("{solver}.log")), out).unwrap();
    std::fs::rename(
        dir.join("ci_copper_band_nl2sol.dat"),
        dir.join(format!("{solver}.dat")),
    )
    .unwrap();
    serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap()
}

fn best(j: &serde_json::Value) -> (Vec<f64>, Vec<f64>) {
    let x = j["best_parameters"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["value"].as_f64().unwrap())
        .collect();
    let r = j["best_residual_terms"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    (x, r)
}

/// `mlsm run` of the base at (ξ, I) with the band run's Ricker at `f` (period and delay 1/f),
/// long enough for every window: its `phase.json`.
fn phase_at(dir: &Path, xi: f64, inertia: f64, f: f64) -> serde_json::Value {
    let out = dir.join(format!("run-{f}"));
    let o = mlsm()
        .arg("run")
        .arg(dir.join("ci_copper_band.toml"))
        .arg("-q")
        .args(["--set", &format!("lattice.stiffness_ratio={xi:?}")])
        .args(["--set", &format!("lattice.inertia={inertia:?}")])
        .args(["--set", &format!("source.frequency={f:?}")])
        .args(["--set", &format!("source.period={:?}", 1.0 / f)])
        .args(["--set", &format!("source.delay={:?}", 1.0 / f)])
        .args(["--set", "time.duration=60.0"])
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o).1);
    serde_json::from_str(&std::fs::read_to_string(out.join("phase.json")).unwrap()).unwrap()
}

/// The band fit under both solvers, against the exact lattice and against each other.
///
/// Truth: at the built-in optimum each frequency's ratio is re-measured by `mlsm run` (the
/// same measurement on a longer record: equal to 1e-9) and compared with the leapfrog Bloch
/// velocities, which `phase.json` gives beside the measurement: P and S each within 5e-3
/// (the phase measurement's bound, tests/analysis.rs), so the ratio within 1e-2.
/// Solvers: the objective is stationary at the minimum, so the two optima's ½‖r‖² agree to
/// 1% although the valley lets ξ and I move together (their correlation is above 0.99: the
/// band fixes the rotational resonance Ω_r² = 3ξKn d²/I, not ξ and I apart); the standard
/// errors implied by Dakota's 95% intervals (half-width / t(0.975, 1) = 12.706) agree with
/// the built-in's to 25% (each from its own Jacobian at its own optimum).
#[test]
fn band_deck_builtin_and_dakota_agree_and_match_the_exact_lattice() {
    let dir = case();
    let b = calibrate(dir.path(), "builtin");
    let (xb, rb) = best(&b);
    assert_eq!((xb.len(), rb.len()), (2, 3), "{b}");
    let half = |r: &[f64]| 0.5 * r.iter().map(|v| v * v).sum::<f64>();
    // No (ξ, I) matches copper across the band: the low frequencies miss by several percent.
    assert!(rb[0] < -0.05 && rb[1] < -0.05, "{rb:?}");
    for (k, &f) in FREQS.iter().enumerate() {
        let ph = phase_at(dir.path(), xb[0], xb[1], f);
        let c = |w: &str, key: &str| ph[w][key].as_f64().unwrap();
        for w in ["p", "s"] {
            assert_eq!(ph[w]["status"], "measured", "{f} MHz {w}");
            let rel = c(w, "rel_diff_leapfrog");
            assert!(rel.abs() <= 5e-3, "{f} MHz {w}: {rel}");
        }
        let calibrated = TARGET * (1.0 + rb[k]);
        let measured = c("p", "c_km_s") / c("s", "c_km_s");
        let bloch = c("p", "c_leapfrog_km_s") / c("s", "c_leapfrog_km_s");
        println!(
            "{f} MHz: calibrated {calibrated}, re-measured {measured}, leapfrog Bloch {bloch}"
        );
        assert!((measured / calibrated - 1.0).abs() < 1e-9, "{f} MHz");
        assert!((bloch / calibrated - 1.0).abs() < 1e-2, "{f} MHz");
    }
    let cov = &b["covariance"];
    let (c00, c01, c11) = (
        cov[0][0].as_f64().unwrap(),
        cov[0][1].as_f64().unwrap(),
        cov[1][1].as_f64().unwrap(),
    );
    let rho = c01 / (c00 * c11).sqrt();
    assert!(rho.abs() > 0.99, "correlation {rho}");

    let mut reproduce = vec![
        "--band-builtin-tabular".to_string(),
        "builtin.dat".into(),
        "--band-builtin-json".into(),
        "builtin.json".into(),
        "--band-builtin-log".into(),
        "builtin.log".into(),
    ];
    if require_dakota("band_deck_builtin_and_dakota_agree").is_some() {
        let d = calibrate(dir.path(), "dakota");
        let (xd, rd) = best(&d);
        println!("built-in {xb:?} {rb:?}; Dakota {xd:?} {rd:?}");
        assert!(
            (half(&rd) / half(&rb) - 1.0).abs() < 1e-2,
            "½‖r‖²: Dakota {}, built-in {}",
            half(&rd),
            half(&rb)
        );
        let se_b = b["standard_errors"].as_array().unwrap();
        let ci = d["confidence_intervals"].as_array().unwrap();
        assert_eq!(ci.len(), 2, "{d}");
        for (k, c) in ci.iter().enumerate() {
            let se_d = (c["upper"].as_f64().unwrap() - c["lower"].as_f64().unwrap()) / 2.0 / 12.706;
            let se = se_b[k].as_f64().unwrap();
            assert!(
                (se_d / se - 1.0).abs() < 0.25,
                "{}: {se_d} vs {se}",
                c["descriptor"]
            );
        }
        reproduce.extend(
            [
                "--band-dakota-tabular",
                "dakota.dat",
                "--band-dakota-json",
                "dakota.json",
            ]
            .map(String::from),
        );
    }
    // The report's band-fit study renders these runs.
    let o = mlsm()
        .current_dir(dir.path())
        .args(["reproduce", "--only", "band_fit", "--out", "report"])
        .args(["--band-deck", "ci_copper_band_nl2sol.in"])
        .args(&reproduce)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o).1);
    let table = std::fs::read_to_string(dir.path().join("report/report_table.csv")).unwrap();
    let row = table
        .lines()
        .find(|l| l.starts_with("calib_bandfit_builtin_ratio_1p5mhz,"))
        .unwrap_or_else(|| panic!("{table}"));
    assert!(
        row.contains(&format!("{:?}", TARGET * (1.0 + rb[1]))[..8]),
        "{row}"
    );
    let md = std::fs::read_to_string(dir.path().join("report/REPORT.md")).unwrap();
    assert!(md.contains("(calib_band_fit.png)"), "{md}");
}

/// Setup errors and physical failures of the band responses: no band frequencies is a setup
/// error naming the key (no results file); a frequency with no measurable S for the inputs
/// (past the rotational resonance) is `FAIL`.
#[test]
fn band_responses_refuse_a_missing_band_and_fail_above_the_cut_off() {
    let dir = case();
    let base = std::fs::read_to_string(dir.path().join("ci_copper_band.toml")).unwrap();
    let no_band = base.replace("band_freqs_mhz = [1.0, 1.5, 2.0]\n", "");
    assert_ne!(no_band, base);
    std::fs::write(dir.path().join("no_band.toml"), no_band).unwrap();
    let params = |xi: f64, inertia: f64| {
        format!(
            "2 variables\n{xi} xi\n{inertia} inertia\n3 functions\n1 ASV_1:a\n1 ASV_2:b\n1 ASV_3:c\n\
             0 derivative_variables\n0 analysis_components\n1 eval_id\n0 metadata\n"
        )
    };
    std::fs::write(dir.path().join("p.in"), params(0.01, 0.5)).unwrap();
    let o = mlsm()
        .current_dir(dir.path())
        .args(["dakota", "--config", "no_band.toml", "p.in", "r0.out"])
        .output()
        .unwrap();
    let err = text(&o).1;
    assert!(!o.status.success());
    assert!(
        err.contains("no_band.toml") && err.contains("band_freqs_mhz"),
        "{err}"
    );
    assert!(!dir.path().join("r0.out").exists());
    // ξ = 0.01, I = 0.5 mg·mm² put Ω_r = √(3ξKn d²/I) at 1.63 MHz on this lattice: at 2 MHz
    // there is no propagating S packet to measure (either the frequency is refused as above
    // the S branch's cut-off before any run, or the branch is so flat there that no S window
    // fits the record): a physical failure.
    let o = mlsm()
        .current_dir(dir.path())
        .args([
            "dakota",
            "--config",
            "ci_copper_band.toml",
            "p.in",
            "r1.out",
        ])
        .output()
        .unwrap();
    let err = text(&o).1;
    let r = std::fs::read_to_string(dir.path().join("r1.out")).unwrap();
    assert!(r.starts_with("FAIL"), "{r}\n{err}");
    assert!(
        err.contains("cut-off") || err.contains("no S phase velocity at 2 MHz"),
        "{err}"
    );
}
