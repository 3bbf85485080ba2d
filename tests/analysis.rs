//! Acceptance tests of the wave analysis (issue 5): velocity picks on real runs, the
//! dispersion study against the exact lattice, spectra, theory, smoothness in the inputs, and
//! bad input. Library-level unit tests already cover the Eq. 32 fit on synthetic data
//! (noiseless recovery to 1e-6, coverage over 1000 seeds, negative l²), Parseval and the
//! Ricker peak on synthetic traces, and the MCST relations (c_g = dω/dk to 1e-6); these tests
//! add the same checks on simulated data and through the real binary.

use std::path::Path;
use std::process::Command;

use mlsm::analysis::dispersion::{DispersionError, DispersionOptions, Eq32Outcome};
use mlsm::analysis::spectra::{receiver_spectra, Component};
use mlsm::analysis::{analyze, AnalysisSettings, FitOutcome, ReceiverGroup};
use mlsm::config::{self, Setup};
use mlsm::signal::PickStatus;
use mlsm::sim::run::Traces;
use mlsm::study::run_study;
use mlsm::theory::{rayleigh_speed, LatticeLongWave, RotationLimit};

fn mlsm() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_mlsm"));
    c.env_remove("MLSM_THREADS");
    c
}

/// `[x, y]` points (mm) at distances `r` along the direction `deg` from the source at the origin.
fn ray(deg: f64, r: impl Iterator<Item = f64>) -> String {
    let a = deg.to_radians();
    let pts: Vec<String> = r
        .map(|r| format!("[{:.9}, {:.9}]", r * a.cos(), r * a.sin()))
        .collect();
    format!("[{}]", pts.join(", "))
}

fn run(text: &str, overrides: &[String]) -> (Setup, Traces) {
    let setup = config::load(text, "test config", overrides).unwrap();
    let out = setup.run(|_, _| {}).unwrap();
    (setup, out.traces)
}

fn velocity(f: &FitOutcome) -> f64 {
    f.velocity().unwrap_or_else(|| panic!("no velocity: {f:?}"))
}

/// A homogeneous half-disc in the relaxed regime: I = I⁰ puts the rotational resonance at
/// Ω_r = 173 rad/µs, 28× the source's ω = 6.3 rad/µs, so c_S(ω) is within
/// (1/6)(ω/Ω_r)² = 0.02% of the relaxed c_S. d = 0.05 mm and f = 1 MHz give kd = 0.09 (P),
/// 0.15 (S), 0.16 (R). Absorbing sponge 3 mm wide at the arc. Surface receivers every mm,
/// a buried line at 30° from the vertical (along a bond, −60°) from 3 to 10 mm.
fn relaxed_half_disc(spacing: f64) -> String {
    format!(
        r#"
version = 1
[lattice]
domain = "half-disc"
spacing = {spacing}
radius = 14.0
density = 8970.0
inertia_ratio = 1.0
normal_stiffness = 77890.0
stiffness_ratio = 0.2
[boundary]
edge = "absorbing"
sponge_width = 3.0
sponge_strength = 10.0
[time]
duration = 8.0
sample_interval = 0.01
[source]
wavelet = "ricker"
frequency = 1.0
period = 1.0
delay = 1.0
[receivers]
surface = {{ start = 0.0, stop = 10.0, step = 1.0 }}
points = {}
[analysis]
min_distance = 3.0
"#,
        ray(-60.0, (3..=10).map(|r| r as f64))
    )
}

#[test]
fn velocity_picks_match_long_wave_speeds_and_the_rayleigh_speed() {
    let (setup, traces) = run(&relaxed_half_disc(0.05), &[]);
    let settings = setup.analysis_settings();
    let an = analyze(&setup, &traces, &settings).unwrap();
    let lw = LatticeLongWave::new(
        setup.params.kn,
        setup.params.ks,
        setup.params.mass,
        setup.params.d,
        setup.params.inertia,
    )
    .unwrap();
    let (cp, cs) = (lw.cp(), lw.cs(RotationLimit::Relaxed));
    let cr = rayleigh_speed(cp, cs).unwrap();
    assert_eq!(an.ps_group, ReceiverGroup::Buried);
    let (p, s, r) = (velocity(&an.p), velocity(&an.s), velocity(&an.r));
    // Acceptance: P within 1%, S (buried line) within 2% of the long-wave speeds, R within 2%
    // of the continuum Rayleigh speed of those speeds. Measured: P −0.35%, S +0.17%,
    // R −0.73%. The lattice's own free surface slows R (docs/physics.md: c_R ≈ 0.90 c_S, 1% below
    // the continuum, at kd_R ≈ 0.13 for Table 2); measured −2.0% at kd_R = 0.32 (d = 0.1 mm)
    // and −0.7% at kd_R = 0.16 (d = 0.05 mm, here), so R is what sets the spacing.
    eprintln!(
        "c_P {p:.5} vs {cp:.5} ({:+.3}%), c_S {s:.5} vs {cs:.5} ({:+.3}%), c_R {r:.5} vs {cr:.5} ({:+.3}%)",
        100.0 * (p / cp - 1.0),
        100.0 * (s / cs - 1.0),
        100.0 * (r / cr - 1.0)
    );
    assert!((p / cp - 1.0).abs() < 0.01, "c_P {p} vs {cp}");
    assert!((s / cs - 1.0).abs() < 0.02, "c_S {s} vs {cs}");
    assert!((r / cr - 1.0).abs() < 0.02, "c_R {r} vs {cr}");
    // Every buried receiver has both picks and a P/S ratio near c_P/c_S = 1.633.
    for q in &an.ratios_ps {
        let v = q.ratio.unwrap();
        assert!((v / (cp / cs) - 1.0).abs() < 0.03, "{}: ratio {v}", q.id);
    }
    // The naive reading "largest surface pulse = S" measures c_R, not c_S: 9% slow, and its
    // c_P/c_S is 1.80 instead of 1.63.
    let naive_cs = r;
    let naive_ratio = p / naive_cs;
    eprintln!(
        "naive 'largest surface pulse = S': c_S = {naive_cs:.4} km/s ({:+.2}% off c_S), c_P/c_S = {naive_ratio:.4} (true {:.4})",
        100.0 * (naive_cs / cs - 1.0),
        cp / cs
    );
    assert!(naive_cs / cs < 0.95, "the naive pick must differ from c_S");
    assert!((naive_cs / (0.911 * cs) - 1.0).abs() < 0.02);
    assert!(naive_ratio > 1.75 && (p / s) < 1.66);
    // S onsets picked on the surface line (its transverse component is the vertical one)
    // also give the R speed, not c_S: the reason the default P/S group is the buried one.
    let surface = AnalysisSettings {
        ps_receivers: ReceiverGroup::Surface,
        ..settings.clone()
    };
    let an_surface = analyze(&setup, &traces, &surface).unwrap();
    let s_surface = velocity(&an_surface.s);
    assert!(
        (s_surface / cr - 1.0).abs() < 0.02 && s_surface / cs < 0.95,
        "surface S onsets: {s_surface}"
    );
    // The `peak` S method (largest transverse pulse) on the same traces: also within 2%
    // (measured +0.45%, with 10× smaller per-receiver residuals than the onsets).
    let peak = AnalysisSettings {
        s_pick: mlsm::analysis::SPickSettings {
            method: mlsm::analysis::SPickMethod::Peak,
            ..settings.s_pick
        },
        ..settings.clone()
    };
    let s_peak = velocity(&analyze(&setup, &traces, &peak).unwrap().s);
    assert!((s_peak / cs - 1.0).abs() < 0.02, "peak S {s_peak}");
    // Poisson's ratio from the buried P and S (Eq. 75): ν = 1 − 2/(c_P/c_S)² = 0.25 for ξ = 0.2.
    let nu = an.poisson_ps.unwrap();
    assert!((nu - 0.25).abs() < 0.03, "nu {nu}");
}

/// The Sec. 5 study on a coarse lattice (d = 0.2 mm), so that kd_S runs from 0.3 to 1.2 over
/// 0.5–2 MHz: a buried ray along a bond (−60°) from 4 to 28 mm, sponge 5 mm, R = 34 mm.
fn dispersion_config(spacing: f64, radius: f64, r_max: usize) -> String {
    format!(
        r#"
version = 1
[lattice]
domain = "half-disc"
spacing = {spacing}
radius = {radius}
density = 8970.0
inertia_ratio = 1.0
normal_stiffness = 77890.0
stiffness_ratio = 0.2
[boundary]
edge = "absorbing"
sponge_width = 5.0
sponge_strength = 10.0
[time]
duration = 1.0
sample_interval = 0.02
[receivers]
points = {}
"#,
        ray(-60.0, (2..=r_max / 2).map(|k| 2.0 * k as f64))
    )
}

#[test]
fn dispersion_phase_velocities_match_bloch_and_eq32_gives_negative_l_squared() {
    let text = dispersion_config(0.2, 34.0, 28);
    let options = DispersionOptions {
        freqs_mhz: vec![0.5, 0.8, 1.2, 1.6, 2.0],
        ..DispersionOptions::default()
    };
    let st = run_study(&text, "dispersion test", &[], &options, &|_| {}).unwrap();
    assert!((st.direction_deg + 60.0).abs() < 1e-6);
    let mut kd_max: f64 = 0.0;
    for fr in &st.frequencies {
        for m in [&fr.p, &fr.s] {
            let c = m
                .c_km_s
                .unwrap_or_else(|| panic!("{} MHz {:?}: {m:?}", fr.f_mhz, m.wave));
            let rel = c / m.c_bloch_km_s - 1.0;
            eprintln!(
                "{} MHz {:?}: c {c:.5} ± {:.5}, Bloch {:.5} ({:+.3}%), kd {:.3}, {} receivers",
                fr.f_mhz,
                m.wave,
                m.se_c_km_s.unwrap_or(0.0),
                m.c_bloch_km_s,
                100.0 * rel,
                m.k_bloch_per_mm * st.spacing_mm,
                m.receivers.len()
            );
            // Acceptance: within 1% of the Bloch branch at the same frequency.
            assert!(rel.abs() < 0.01, "{} MHz {:?}: {rel}", fr.f_mhz, m.wave);
            assert!(m.receivers.len() >= 3);
        }
        kd_max = kd_max.max(fr.kd_s);
    }
    assert!(kd_max > 1.0, "kd_S reaches {kd_max}");
    // The Bloch S speed itself departs from the long-wave c_S by more than the tolerance at
    // the top frequency, so the agreement is not the long-wave limit in disguise.
    let top = st.frequencies.last().unwrap();
    assert!(top.s.c_bloch_km_s / st.c_s_relaxed < 0.975);
    // Eq. 32 on the simulated S points: the lattice's S branch curves downwards, so l² < 0
    // (docs/physics.md: a free fit gives l² ≈ −0.047 d² for Table 2 over 0.5–4 MHz along a bond;
    // here kd spans 0.3–1.2). c₀ tends to the relaxed c_S.
    let Eq32Outcome::Fitted(f) = &st.eq32_s else {
        panic!("{:?}", st.eq32_s)
    };
    let d2 = st.spacing_mm * st.spacing_mm;
    eprintln!(
        "Eq. 32: c0 {:?} ± {:?}, l² = {:.5e} ± {:?} mm² = {:.4} d²",
        f.c0_km_s,
        f.se_c0_km_s,
        f.l_sq_mm2,
        f.se_l_sq_mm2,
        f.l_sq_mm2 / d2
    );
    assert!(f.l_sq_mm2 < 0.0 && f.l_mm.is_none());
    assert!(
        f.l_sq_mm2 + 3.0 * f.se_l_sq_mm2.unwrap() < 0.0,
        "negative beyond 3 se"
    );
    // The exact branch gives −0.047 d² over kd_S = 0.12–0.95 (the lattice is self-similar at
    // fixed ξ and I/I⁰, so this holds at any d); the range here (0.3–1.2) and the
    // measurement errors (≤ 0.4% in c, amplified in a curvature) move it: allow ±0.01 d²
    // (measured −0.051 d²).
    assert!(
        (f.l_sq_mm2 / d2 + 0.047).abs() < 0.01,
        "l²/d² = {}",
        f.l_sq_mm2 / d2
    );
    assert!((f.c0_km_s.unwrap() / st.c_s_relaxed - 1.0).abs() < 0.01);
    // No MCST curve from a negative l²; the reference curve uses the paper's l = 71.32 µm,
    // which stiffens: c₂ = c_S √(1 + l²k₁²) above the long-wave c_S.
    for fr in &st.frequencies {
        assert_eq!(fr.c_s_mcst_fit_km_s, None);
        assert!(fr.c_s_mcst_reference_km_s.unwrap() > st.c_s_relaxed);
    }
}

#[test]
fn spectra_of_real_traces_keep_parseval_and_the_source_ricker_peaks_at_f() {
    let text = r#"
version = 1
[lattice]
domain = "half-disc"
spacing = 0.2
radius = 8.0
density = 8970.0
inertia_ratio = 1.0
normal_stiffness = 77890.0
stiffness_ratio = 0.2
[time]
duration = 6.0
sample_interval = 0.02
[source]
frequency = 1.5
period = 1.0
delay = 0.5
[receivers]
surface = { start = 0.0, stop = 4.0, step = 2.0 }
"#;
    let (_, traces) = run(text, &[]);
    let sp = receiver_spectra(&traces, Component::Uy).unwrap();
    let n = sp.fft_len;
    let dt = traces.dt();
    for (r, amp) in sp.amplitude.iter().enumerate() {
        // Parseval for the one-sided spectrum of a real trace zero-padded to even N:
        // Σx² = (1/N)(|X₀|² + 2Σ_{0<k<N/2}|X_k|² + |X_{N/2}|²), with |X_k| = a_k·peak/dt.
        let x = traces.component(r, 1);
        let e_t: f64 = x.iter().map(|v| v * v).sum();
        let scale = sp.raw_peak[r] / dt;
        let mut e_f = 0.0;
        for (k, a) in amp.iter().enumerate() {
            let w = if k == 0 || k == n / 2 { 1.0 } else { 2.0 };
            e_f += w * (a * scale).powi(2);
        }
        e_f /= n as f64;
        assert!(
            ((e_t - e_f) / e_t).abs() < 1e-9,
            "{}: {e_t} vs {e_f}",
            sp.ids[r]
        );
        assert!((amp.iter().cloned().fold(0.0, f64::max) - 1.0).abs() < 1e-15);
    }
    // The source node's u_y is the prescribed Ricker −A0·r(t): its spectrum peaks at f = 1.5
    // MHz (|R(f)| ∝ f² exp(−f²/f_c²)), within one bin of the FFT grid.
    let src = sp.ids.iter().position(|i| i == "s00").unwrap();
    let amp = &sp.amplitude[src];
    let k = (0..amp.len()).fold(0, |b, i| if amp[i] > amp[b] { i } else { b });
    let bin = sp.freq_mhz[1];
    assert!(
        (sp.freq_mhz[k] - 1.5).abs() <= bin,
        "peak {} MHz",
        sp.freq_mhz[k]
    );
}

#[test]
fn lattice_long_wave_ratios_agree_with_the_bloch_module() {
    // theory::longwave (closed forms, Eqs. 62–71 and the frozen limit) against
    // bloch::long_wave (eigenvalues of H(εk̂)/ε² at εd = 1e-6, truncation ~1e-12):
    // to 1e-8, in several directions and for several lattices.
    for &(kn, xi, mass, d, inertia) in &[
        (77_890.0, 0.2, 49.72, 0.08, 0.04),
        (1000.0, 0.05, 3.0, 0.2, 1e-3),
        (5000.0, 1.0, 10.0, 0.1, 5.0),
        (77_890.0, 0.0, 49.72, 0.08, 0.04),
    ] {
        let p = mlsm::bloch::LatticeParams {
            d,
            mass,
            inertia,
            kn,
            ks: xi * kn,
        };
        let lw = LatticeLongWave::new(kn, xi * kn, mass, d, inertia).unwrap();
        for deg in [0.0f64, 13.0, 30.0, 47.0, 90.0] {
            let b = p.long_wave(deg.to_radians());
            let rel = |a: f64, b: f64| (a / b - 1.0).abs();
            // With Ks = 0 bloch::long_wave's static condensation divides by H_θθ = 0, so its
            // relaxed c_S is NaN and its relaxed c_P comes out 0 (reported to the lead); the
            // two limits coincide there, so that case is compared in the frozen limit only.
            if xi > 0.0 {
                let (a, r) = (b.c_p / b.c_s_relaxed, lw.ratio(RotationLimit::Relaxed));
                assert!(rel(a, r) < 1e-8, "xi {xi} {deg}°: relaxed {a} vs {r}");
                assert!(rel(b.c_p, lw.cp()) < 1e-8, "xi {xi} {deg}°");
            }
            let (a, r) = (b.c_p_frozen / b.c_s_frozen, lw.ratio(RotationLimit::Frozen));
            assert!(rel(a, r) < 1e-8, "xi {xi} {deg}°: frozen {a} vs {r}");
            assert!(rel(b.c_p_frozen, lw.cp()) < 1e-8, "xi {xi} {deg}°");
        }
        assert!((p.omega_r() / lw.omega_r() - 1.0).abs() < 1e-12 || xi == 0.0);
    }
}

#[test]
fn theory_cli_writes_self_consistent_csv() {
    let out = mlsm()
        .args(["theory", "mcst", "--points", "7", "--omega-max", "60"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header[0], "omega_rad_per_us");
    let col = |n: &str| header.iter().position(|h| *h == n).unwrap();
    let (c2_0, l) = (2.572, 0.07132);
    let mut rows = 0;
    for line in lines {
        let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        let (w, k1s, k2s) = (
            v[col("omega_rad_per_us")],
            v[col("k1_sq_per_mm2")],
            v[col("k2_sq_per_mm2")],
        );
        // Eq. 32 at the root of Eq. 33 returns ω; Vieta for Eqs. 33–34: k₁² + k₂² = −1/l².
        let back = k1s.sqrt() * c2_0 * (1.0 + l * l * k1s).sqrt();
        assert!((back / w - 1.0).abs() < 1e-12, "{back} vs {w}");
        assert!(((k1s + k2s) * l * l + 1.0).abs() < 1e-10);
        // Eqs. 37–38 in terms of lk₁, and c₂ = ω/k₁.
        let lk = v[col("lk1")];
        assert!((v[col("c2_star")] - (1.0 + lk * lk).sqrt()).abs() < 1e-12);
        assert!((v[col("cg_star")] - (1.0 + 2.0 * lk * lk) / (1.0 + lk * lk).sqrt()).abs() < 1e-12);
        assert!((v[col("c2_km_s")] / (w / v[col("k1_per_mm")]) - 1.0).abs() < 1e-12);
        rows += 1;
    }
    assert_eq!(rows, 7);
    // Table 2 in the relaxed limit (ξ = 0.2): c_R/c_S = 0.911 (docs/physics.md).
    let out = mlsm()
        .args(["theory", "rayleigh", "--cp", "3.4687", "--cs", "2.1242"])
        .output()
        .unwrap();
    let text = String::from_utf8(out.stdout).unwrap();
    let row: Vec<f64> = text
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .map(|x| x.parse().unwrap())
        .collect();
    assert!((row[3] - 0.911).abs() < 0.5e-3, "{text}");
    // Fig. 7 at ξ = 0.2: (c_P/c_S)² = 8/3 relaxed and 2 frozen (exact).
    let dir = tempfile::tempdir().unwrap();
    let f7 = dir.path().join("fig7.csv");
    let o = mlsm()
        .args([
            "theory",
            "ratio-vs-xi",
            "--xi-min",
            "0",
            "--xi-max",
            "0.4",
            "--points",
            "3",
            "--out",
        ])
        .arg(&f7)
        .output()
        .unwrap();
    assert!(o.status.success());
    let body = std::fs::read_to_string(&f7).unwrap();
    let mid: Vec<f64> = body
        .lines()
        .nth(2)
        .unwrap()
        .split(',')
        .map(|x| x.parse().unwrap())
        .collect();
    assert!((mid[0] - 0.2).abs() < 1e-15);
    assert!((mid[1] * mid[1] - 8.0 / 3.0).abs() < 1e-14 && (mid[2] * mid[2] - 2.0).abs() < 1e-14);
    // Fig. 10: ν = 1 − 2/r² (Eq. 75) at r = √3 is 1/3.
    let o = mlsm()
        .args([
            "theory",
            "poisson-vs-ratio",
            "--ratio-min",
            "1.7320508075688772",
            "--ratio-max",
            "2",
            "--points",
            "2",
        ])
        .output()
        .unwrap();
    let text = String::from_utf8(o.stdout).unwrap();
    let row: Vec<f64> = text
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .map(|x| x.parse().unwrap())
        .collect();
    assert!((row[1] - 1.0 / 3.0).abs() < 1e-15);
    // Bad input: exit code 2 and a message naming the flag or quantity.
    let o = mlsm()
        .args(["theory", "mcst", "--points", "1"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--points"));
    let o = mlsm()
        .args(["theory", "rayleigh", "--cp", "1", "--cs", "2"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("c_P"));
}

/// A small, fast model for the sweeps: d = 0.2 mm, f = 1 MHz, buried ray at −60° from 3 to
/// 9 mm, sampled every Δt (0.025 µs).
fn sweep_config() -> String {
    format!(
        r#"
version = 1
[lattice]
domain = "half-disc"
spacing = 0.2
radius = 12.0
density = 8970.0
inertia_ratio = 1.0
normal_stiffness = 77890.0
stiffness_ratio = 0.2
[boundary]
edge = "absorbing"
sponge_width = 3.0
sponge_strength = 10.0
[time]
duration = 7.5
sample_interval = 0.02
[source]
frequency = 1.0
period = 1.0
delay = 1.0
[receivers]
points = {}
[analysis]
"#,
        ray(-60.0, (3..=9).map(|r| r as f64))
    )
}

/// (c_P, c_S, c_P/c_S, per-receiver P/S ratios) at ξ.
fn responses_at(text: &str, xi: f64) -> (f64, f64, f64, Vec<f64>) {
    let (setup, traces) = run(text, &[format!("lattice.stiffness_ratio={xi:?}")]);
    let an = analyze(&setup, &traces, &setup.analysis_settings()).unwrap();
    let (p, s) = (velocity(&an.p), velocity(&an.s));
    let ratios = an.ratios_ps.iter().map(|r| r.ratio.unwrap()).collect();
    (p, s, p / s, ratios)
}

#[test]
fn picks_are_smooth_in_the_inputs() {
    use rayon::prelude::*;
    let text = sweep_config();
    // 50 values of ξ across 3% (0.2 … 0.206).
    let xs: Vec<f64> = (0..50).map(|i| 0.2 + 0.006 * i as f64 / 49.0).collect();
    let h = xs[1] - xs[0];
    let results: Vec<(f64, f64, f64, Vec<f64>)> =
        xs.par_iter().map(|&x| responses_at(&text, x)).collect();
    // The smooth reference: the long-wave curves c_P ∝ √(3 + ξ), c_S ∝ √(1 + ξ) and
    // c_P/c_S = √((3 + ξ)/(1 + ξ)), whose second differences are c''h². A picked response is
    // that curve plus a smooth bias (near field, dispersion), so its second differences may be
    // a few times larger; a stated bound of 10× still rejects the kinks a linear
    // interpolation of the threshold crossing leaves (measured ~100× before the C¹ cubic),
    // and a staircase in samples, whose steps are 1e5–1e6× larger.
    let cp0 = |x: f64| (3.0 + x).sqrt();
    let cs0 = |x: f64| (1.0 + x).sqrt();
    let second = |f: &dyn Fn(f64) -> f64, x: f64| f(x + h) - 2.0 * f(x) + f(x - h);
    let scale_p = results[0].0 / cp0(xs[0]);
    let scale_s = results[0].1 / cs0(xs[0]);
    let ratio0 = |x: f64| cp0(x) / cs0(x);
    let mut theory_d2 = [0.0f64; 3];
    for &x in &xs[1..49] {
        theory_d2[0] = theory_d2[0].max((scale_p * second(&cp0, x)).abs());
        theory_d2[1] = theory_d2[1].max((scale_s * second(&cs0, x)).abs());
        theory_d2[2] = theory_d2[2].max(second(&ratio0, x).abs());
    }
    // The size of one sample-interval step: one pick moving by a sample Δt_s changes the
    // slowness fit by Δt_s·(x_i − x̄)/Sxx, i.e. c by c²·Δt_s·max|x_i − x̄|/Sxx.
    let dt_s = 0.025;
    let dist: Vec<f64> = (3..=9).map(|r| r as f64).collect();
    let mean = dist.iter().sum::<f64>() / dist.len() as f64;
    let sxx: f64 = dist.iter().map(|x| (x - mean).powi(2)).sum();
    let lever = dist.iter().map(|x| (x - mean).abs()).fold(0.0, f64::max) / sxx;
    for (j, name) in ["c_P", "c_S", "c_P/c_S"].iter().enumerate() {
        let v: Vec<f64> = results.iter().map(|r| [r.0, r.1, r.2][j]).collect();
        let d1: Vec<f64> = v.windows(2).map(|w| w[1] - w[0]).collect();
        let d2 = d1
            .windows(2)
            .map(|w| (w[1] - w[0]).abs())
            .fold(0.0, f64::max);
        let mean_d1 = d1.iter().sum::<f64>() / d1.len() as f64;
        let dev = d1.iter().map(|d| (d - mean_d1).abs()).fold(0.0, f64::max);
        let c = v[0];
        let step = match j {
            0 | 1 => c * c * dt_s * lever,
            // The ratio moves by c_P/c_S times the relative change of either speed.
            _ => c * results[0].1 * dt_s * lever,
        };
        eprintln!(
            "{name}: max|Δ²| {d2:.3e} (smooth curve {:.3e}), max|Δ − mean Δ| {dev:.3e}, sample step {step:.3e}",
            theory_d2[j]
        );
        assert!(
            d2 <= 10.0 * theory_d2[j],
            "{name}: second differences {d2:e}"
        );
        assert!(
            dev < 1e-3 * step,
            "{name}: a step of {dev:e} against {step:e}"
        );
    }
    // The per-receiver ratios (Dakota's ps_ratio_residuals) are smooth too: no step of even
    // 1e-3 of what one sample of the S pick would do (Δt_s/(t_P − b_P) ≈ 0.02–0.03).
    assert_eq!(results[0].3.len(), dist.len());
    for (i, r) in dist.iter().enumerate() {
        let v: Vec<f64> = results.iter().map(|res| res.3[i]).collect();
        let d1: Vec<f64> = v.windows(2).map(|w| w[1] - w[0]).collect();
        let mean_d1 = d1.iter().sum::<f64>() / d1.len() as f64;
        let dev = d1.iter().map(|d| (d - mean_d1).abs()).fold(0.0, f64::max);
        assert!(
            dev < 1e-3 * dt_s / (r / results[0].0),
            "receiver {i}: {dev:e}"
        );
    }
    // Forward differences at a relative step of 1e-4 against central ones at 1e-3, at the
    // ends and the middle of the sweep: agreement to 1e-2 relative (Dakota's NL2SOL uses
    // forward differences; the picks must not make them depend on the step).
    for &x in &[xs[0], xs[25], xs[49]] {
        let base = responses_at(&text, x);
        let (hf, hc) = (1e-4 * x, 1e-3 * x);
        let fwd = responses_at(&text, x + hf);
        let (up, down) = (responses_at(&text, x + hc), responses_at(&text, x - hc));
        for j in 0..3 {
            let g = |r: &(f64, f64, f64, Vec<f64>)| [r.0, r.1, r.2][j];
            let df = (g(&fwd) - g(&base)) / hf;
            let dc = (g(&up) - g(&down)) / (2.0 * hc);
            assert!(
                ((df - dc) / dc).abs() < 1e-2,
                "ξ {x} response {j}: forward {df} central {dc}"
            );
        }
    }
}

#[test]
fn bad_input_gives_clear_errors_or_no_pick_status() {
    // An empty frequency list, and a frequency above the lattice's cut-off (named).
    let text = dispersion_config(0.25, 12.0, 8);
    let mut o = DispersionOptions::default();
    let e = run_study(&text, "t", &[], &o, &|_| {}).unwrap_err();
    assert_eq!(e, DispersionError::NoFrequencies);
    assert!(e.to_string().contains("empty"));
    o.freqs_mhz = vec![1.0, 50.0];
    let e = run_study(&text, "t", &[], &o, &|_| {}).unwrap_err();
    let DispersionError::AboveCutoff {
        cutoff_mhz, wave, ..
    } = &e
    else {
        panic!("{e}")
    };
    // The S branch along a bond tops out at the zone edge: below Ω_max/2π of the lattice.
    let setup = config::load(&text, "t", &[]).unwrap();
    assert!(*cutoff_mhz > 1.0 && *cutoff_mhz < setup.omega_max / (2.0 * std::f64::consts::PI));
    assert_eq!(*wave, "S");
    let msg = e.to_string();
    assert!(
        msg.contains("cut-off") && msg.contains(&format!("{cutoff_mhz:.6}")),
        "{msg}"
    );
    o.freqs_mhz = vec![1.0, -2.0];
    assert!(matches!(
        run_study(&text, "t", &[], &o, &|_| {}).unwrap_err(),
        DispersionError::BadFrequency { index: 2, .. }
    ));
    // Receivers too close together to resolve a velocity: two buried receivers 0.4 mm apart
    // span less than one S wavelength (2.1 mm at 1 MHz), so the fits are "no fit" with the
    // span named, and the responses fail instead of reporting a number.
    let close = sweep_config().replace(
        &ray(-60.0, (3..=9).map(|r| r as f64)),
        &ray(-60.0, [5.0, 5.4].into_iter()),
    );
    let (setup, traces) = run(&close, &[]);
    let an = analyze(&setup, &traces, &setup.analysis_settings()).unwrap();
    for f in [&an.p, &an.s] {
        let FitOutcome::NoFit { reason } = f else {
            panic!("{f:?}")
        };
        assert!(
            reason.contains("span") && reason.contains("2.12"),
            "{reason}"
        );
    }
    assert!(an
        .receivers
        .iter()
        .all(|r| r.p.status == PickStatus::Picked));
    let names = [mlsm::analysis::responses::ResponseName::CS];
    let e = mlsm::analysis::responses::evaluate(&names, Some(&an), None, &Default::default())
        .unwrap_err();
    assert!(e.contains("no S velocity"), "{e}");
    // Traces shorter than the arrival window: the run stops before S reaches the far
    // receivers, which get the status `trace_too_short`, never a number.
    let (setup, traces) = run(&sweep_config(), &["time.duration=3.0".into()]);
    let an = analyze(&setup, &traces, &setup.analysis_settings()).unwrap();
    let far = an.receivers.last().unwrap();
    assert_eq!(far.s.status, PickStatus::TraceTooShort);
    assert_eq!(far.s.time_us, None);
    let near = &an.receivers[0];
    assert_eq!(near.p.status, PickStatus::Picked);
    // A trace of one sample is an error, not a pick.
    let (setup, mut traces) = run(&sweep_config(), &["time.duration=0.1".into()]);
    traces.times.truncate(1);
    traces.data.truncate(traces.receivers.len());
    let e = analyze(&setup, &traces, &AnalysisSettings::default()).unwrap_err();
    assert!(e.to_string().contains("at least 2"), "{e}");
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

#[test]
fn analyze_reproduces_the_run_analysis_from_the_files() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("sweep.toml");
    std::fs::write(&cfg, sweep_config()).unwrap();
    let run_dir = dir.path().join("run");
    let o = mlsm()
        .arg("run")
        .arg(&cfg)
        .arg("--out")
        .arg(&run_dir)
        .arg("-q")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in [
        "picks.csv",
        "velocities.csv",
        "ratios.csv",
        "analysis.json",
        "spectra.csv",
    ] {
        assert!(run_dir.join(f).exists(), "{f}");
    }
    // Re-analysed from config.toml + traces.csv: the same files, byte for byte (traces.csv
    // holds round-trip floats, so the re-read traces are the recorded ones).
    let again = dir.path().join("again");
    let o = mlsm()
        .arg("analyze")
        .arg(&run_dir)
        .arg("--out")
        .arg(&again)
        .arg("-q")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in [
        "picks.csv",
        "velocities.csv",
        "ratios.csv",
        "analysis.json",
        "spectra.csv",
    ] {
        assert_eq!(read(&run_dir.join(f)), read(&again.join(f)), "{f}");
    }
    let picks = read(&again.join("picks.csv"));
    assert!(picks.starts_with("receiver,kind,distance_mm,offset_mm,wave,status,time_us"));
    assert!(!picks.contains("NaN") && !read(&again.join("analysis.json")).contains("NaN"));
    let spectra = read(&again.join("spectra.csv"));
    assert!(spectra
        .lines()
        .next()
        .unwrap()
        .starts_with("freq_mhz,p00_uy_normalised"));
    // A changed analysis setting changes the S picks; other keys are refused (exit 2).
    let peak = dir.path().join("peak");
    let o = mlsm()
        .arg("analyze")
        .arg(&run_dir)
        .args(["--out"])
        .arg(&peak)
        .args(["--set", "analysis.s_pick.method=\"peak\"", "-q"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_ne!(read(&peak.join("picks.csv")), picks);
    let o = mlsm()
        .arg("analyze")
        .arg(&run_dir)
        .args(["--set", "lattice.spacing=0.1"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("only analysis.*"));
    // A damaged traces.csv is named with its line.
    let broken = dir.path().join("broken");
    std::fs::create_dir(&broken).unwrap();
    std::fs::copy(run_dir.join("config.toml"), broken.join("config.toml")).unwrap();
    let body = read(&run_dir.join("traces.csv"));
    let mut lines: Vec<&str> = body.lines().collect();
    lines[5] = "0.1,p00,oops";
    std::fs::write(broken.join("traces.csv"), lines.join("\n")).unwrap();
    let o = mlsm().arg("analyze").arg(&broken).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("line 6") && err.contains("traces.csv"),
        "{err}"
    );
    let o = mlsm()
        .arg("analyze")
        .arg(dir.path().join("missing"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("config.toml"));
}

#[test]
fn dispersion_cli_is_deterministic_across_thread_counts_and_refuses_bad_lists() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("d.toml");
    std::fs::write(&cfg, dispersion_config(0.25, 16.0, 10)).unwrap();
    let mut outputs = Vec::new();
    for threads in ["1", "2"] {
        let out = dir.path().join(format!("t{threads}"));
        let o = mlsm()
            .arg("dispersion")
            .arg(&cfg)
            .args(["--freqs-mhz", "1.5,2.5", "--threads", threads, "--out"])
            .arg(&out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            err.contains("1.5 MHz done") && err.contains("Eq. 32"),
            "{err}"
        );
        outputs.push((
            read(&out.join("dispersion.csv")),
            read(&out.join("dispersion.json")),
        ));
        assert!(read(&out.join("dispersion_curves.csv")).starts_with("k_per_mm,"));
    }
    assert_eq!(outputs[0], outputs[1], "results depend on the thread count");
    let csv = &outputs[0].0;
    assert!(csv.starts_with("f_mhz,wave,status,omega_rad_per_us,k_per_mm"));
    assert_eq!(csv.lines().count(), 1 + 2 * 2);
    assert!(!csv.contains("NaN"));
    for (args, frag) in [
        (vec!["--freqs-mhz", ""], "empty"),
        (vec!["--freqs-mhz", "1,x"], "`x`"),
        (vec!["--freqs-mhz", "1,100"], "cut-off"),
    ] {
        let o = mlsm()
            .arg("dispersion")
            .arg(&cfg)
            .args(&args)
            .arg("-q")
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(frag), "{args:?}: {err}");
    }
}

/// The phase measurement behind the `*_phase*` Dakota responses (issue 2's calibration) on the
/// CI copper model, against the exact lattice: with ζ = 0 (no damping, so the lattice is
/// linear and Bloch applies) the P and S phase velocities at the source's 2 MHz agree with
/// the leapfrog-discretised Bloch values to 5e-3. The tolerance: the first 2-D near-field
/// correction is 1/(8 k² r₁ r₂) < 1e-4 here; what remains is the windowing of the dispersed
/// S packet and the other wave's near field on each component, measured at ≤ 2.1e-3 when
/// written (so 5e-3 is a bound, not a fit). At I = I⁰ the ratio is the relaxed one, below
/// √3; near the rotational resonance (I = 3.6 I⁰) it is copper's 1.93, above √3: the
/// finite-frequency effect that makes the paper's target reachable at all.
#[test]
fn phase_velocities_at_the_source_frequency_match_the_leapfrog_lattice() {
    let dir = tempfile::tempdir().unwrap();
    let base = Path::new(env!("CARGO_MANIFEST_DIR")).join("dakota/ci_copper.toml");
    let phase = |name: &str, xi: f64, inertia: f64| -> serde_json::Value {
        let out = dir.path().join(name);
        let o = mlsm()
            .arg("run")
            .arg(&base)
            .args(["-q", "--set", "damping.zeta=0.0"])
            .args(["--set", &format!("lattice.stiffness_ratio={xi}")])
            .args(["--set", &format!("lattice.inertia={inertia}")])
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        serde_json::from_str(&read(&out.join("phase.json"))).unwrap()
    };
    let mut ratios = Vec::new();
    for (name, xi, inertia) in [("reference", 0.2, 0.4915), ("resonant", 0.1, 1.7676)] {
        let ph = phase(name, xi, inertia);
        for w in ["p", "s"] {
            let m = &ph[w];
            assert_eq!(m["status"], "measured", "{name} {w}");
            assert_eq!(m["receivers"].as_array().unwrap().len(), 16, "{name} {w}");
            let rel = m["rel_diff_leapfrog"].as_f64().unwrap();
            println!(
                "{name} {w}: c = {} km/s, leapfrog Bloch rel. diff {rel:e}",
                m["c_km_s"]
            );
            assert!(rel.abs() <= 5e-3, "{name} {w}: {rel}");
        }
        ratios.push(ph["p"]["c_km_s"].as_f64().unwrap() / ph["s"]["c_km_s"].as_f64().unwrap());
    }
    let sqrt3 = 3f64.sqrt();
    assert!(ratios[0] < sqrt3 && ratios[1] > 1.9, "{ratios:?}");
}
