use super::*;

fn paper() -> &'static str {
    preset_text("paper-table2").unwrap()
}

#[test]
fn presets_validate() {
    for (name, text) in PRESETS {
        let s = load(text, name, &[]).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(s.steps > 0 && !s.receivers.is_empty());
    }
}

#[test]
fn paper_preset_matches_table2() {
    let s = load(paper(), "paper-table2", &[]).unwrap();
    assert_eq!(s.params.d, 0.08);
    assert_eq!(s.params.ks, 0.2 * 77_890.0);
    assert_eq!(s.steps, 1000);
    assert_eq!(s.receivers.len(), 11);
    assert!((s.dt_crit * 1000.0 - 19.97).abs() < 0.01);
    // The paper's Ricker starts at 0.33 A0: a warning says so.
    assert!(
        s.warnings.iter().any(|w| w.contains("0.334")),
        "{:?}",
        s.warnings
    );
    // Receivers snap to surface nodes at their offsets.
    for r in &s.receivers {
        assert!((r.position.0 - r.requested.0).abs() <= 0.04 + 1e-12);
        assert_eq!(r.position.1, 0.0);
    }
}

#[test]
fn overrides_apply_and_unknown_keys_fail() {
    let s = load(
        paper(),
        "p",
        &[
            "damping.zeta=0.3".into(),
            "lattice.stiffness_ratio = 0.25".into(),
        ],
    )
    .unwrap();
    assert_eq!(s.zeta, 0.3);
    assert_eq!(s.params.ks, 0.25 * 77_890.0);
    let e = load(paper(), "p", &["lattice.bogus=1".into()])
        .unwrap_err()
        .to_string();
    assert!(e.contains("bogus"), "{e}");
}

#[test]
fn density_and_inertia_ratio_give_table2_mass() {
    let s = load(paper(), "p", &["lattice.mass=nothing".into()]);
    assert!(s.is_err());
    let text = paper()
        .replace("mass = 49.72", "density = 8970.0")
        .replace("inertia = 0.04", "inertia_ratio = 1.0");
    let s = load(&text, "p", &[]).unwrap();
    assert!((s.params.mass - 49.72).abs() < 0.01, "{}", s.params.mass);
    assert!((s.params.inertia - s.params.mass * 0.0064 / 8.0).abs() < 1e-15);
}

#[test]
fn explicit_dt_above_critical_is_refused_with_both_numbers() {
    let s = load(paper(), "p", &[]).unwrap();
    let dt = 1.001 * s.dt_crit;
    let e = load(paper(), "p", &[format!("time.dt={dt}")])
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("time.dt")
            && e.contains(&format!("{dt}"))
            && e.contains(&format!("{:.6}", s.dt_crit)),
        "{e}"
    );
    let ok = load(
        paper(),
        "p",
        &[format!("time.dt={dt}"), "time.allow_unstable=true".into()],
    )
    .unwrap();
    assert_eq!(ok.dt, dt);
    let ok = load(paper(), "p", &[format!("time.dt={}", 0.999 * s.dt_crit)]);
    assert!(ok.is_ok());
}

#[test]
fn analysis_settings_parse_with_defaults_and_name_bad_keys() {
    use crate::analysis::{ReceiverGroup, SPickMethod};
    let with = |extra: &str| load(&format!("{}\n[analysis]\n{extra}", paper()), "test", &[]);
    let st = with("s_pick = { method = \"peak\" }\nps_receivers = \"all\"\n")
        .unwrap()
        .analysis_settings();
    assert_eq!(st.s_pick.method, SPickMethod::Peak);
    assert_eq!(st.s_pick.fraction, 0.25);
    assert_eq!(st.ps_receivers, ReceiverGroup::All);
    let e = with("s_pick = { fraction = 1.5 }\n")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("analysis.s_pick.fraction") && e.contains("(0, 1)"),
        "{e}"
    );
    let e = with("ps_receiver = \"all\"\n").unwrap_err().to_string();
    assert!(e.contains("ps_receiver"), "{e}");
    let e = with("p_pick = { method = \"threshold\", fraction = 0.0 }\n")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("p_pick") && e.contains("threshold fraction"),
        "{e}"
    );
    // `--set` reaches the typed table too.
    let s = load(paper(), "p", &["analysis.min_distance=2.5".into()]).unwrap();
    assert_eq!(s.analysis_settings().min_distance, 2.5);
}

#[test]
fn typed_overrides_equal_text_overrides_and_keep_the_other_keys() {
    let raw = parse_raw(paper(), "p", &[]).unwrap();
    let typed = raw
        .with(
            &[
                Override::new("lattice.inertia_ratio", 1.5).unwrap(),
                Override::new("source.wavelet", "cosine").unwrap(),
                Override::new("time.allow_unstable", true).unwrap(),
            ],
            "p",
        )
        .unwrap();
    let text = parse_config(
        paper(),
        "p",
        &[
            "lattice.inertia_ratio=1.5".into(),
            "source.wavelet=cosine".into(),
            "time.allow_unstable=true".into(),
        ],
    )
    .unwrap();
    assert_eq!(typed, text);
    // The alternative `inertia` is gone, everything else is the preset's.
    assert_eq!(typed.lattice.inertia, None);
    assert_eq!(typed.lattice.inertia_ratio, Some(1.5));
    assert_eq!(typed.lattice.mass, raw.lattice.mass);
    assert_eq!(typed.receivers, raw.receivers);
    // The base is untouched, and a failed override leaves a configuration as it was.
    assert_eq!(raw.lattice.inertia, Some(0.04));
    let mut r = raw.clone();
    let e = r
        .apply(&[Override::new("lattice.bogus", 1.0).unwrap()], "p")
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("p: ") && e.contains("bogus"), "{e}");
    assert_eq!(r, raw);
}

#[test]
fn override_keys_and_values_are_checked() {
    for (text, needle) in [
        ("lattice.spacing", "expected key=value"),
        ("=1", "empty key"),
        ("lattice..spacing=1", "empty key"),
        ("latice.spacing=1", "unknown section `latice`"),
    ] {
        let e = Override::parse(text).unwrap_err().to_string();
        assert!(e.contains(needle) && e.contains(text), "{text}: {e}");
    }
    let o = Override::parse("receivers.points = [[1.0, -2.0]]").unwrap();
    assert_eq!(o.key.to_string(), "receivers.points");
    assert!(matches!(o.value, Value::Toml(_)));
    assert_eq!(Override::parse("a.b=x").unwrap_err().to_string(), "--set a.b=x: unknown section `a`; allowed: version, lattice, boundary, damping, time, source, receivers, output, analysis, dakota");
    // A NaN is a number, refused by the range check of its key (not a type error).
    let e = load(paper(), "p", &["damping.zeta=nan".into()])
        .unwrap_err()
        .to_string();
    assert_eq!(e, "p: `damping.zeta` = NaN: must be in [0, 1]");
    let raw = parse_raw(paper(), "p", &[]).unwrap();
    let nan = raw
        .with(
            &[Override::new("lattice.stiffness_ratio", f64::NAN).unwrap()],
            "p",
        )
        .unwrap();
    let e = Setup::from_raw(&nan, "p").unwrap_err().to_string();
    assert!(
        e.contains("lattice.stiffness_ratio") && e.contains("NaN"),
        "{e}"
    );
}

#[test]
fn dakota_table_is_typed_and_checked() {
    let with = |extra: &str| load(&format!("{}\n[dakota]\n{extra}", paper()), "d.toml", &[]);
    let s =
        with("variables = { xi = \"lattice.stiffness_ratio\" }\nresponses = [\"c_p\"]\n").unwrap();
    let d = s.dakota.unwrap();
    assert_eq!(d.responses, vec!["c_p".to_string()]);
    assert_eq!(d.fd_step, 1e-3);
    for (extra, needle) in [
        (
            "responses = [\"c_q\"]\n",
            "`responses[0]` = \"c_q\": unknown response",
        ),
        ("fd_step = 0.7\n", "`fd_step` = 0.7: must be in (0, 0.5)"),
        (
            "targets = { ratio = -1.0 }\n",
            "`targets.ratio` = -1: must be finite and > 0",
        ),
        (
            "variables = { xi = \"latice.x\" }\n",
            "`variables.xi` = \"latice.x\": unknown section",
        ),
        ("fd_stp = 0.1\n", "unknown field `fd_stp`"),
    ] {
        let e = with(extra).unwrap_err().to_string();
        assert!(
            e.starts_with("d.toml: ") && e.contains(needle),
            "{extra}: {e}"
        );
    }
}

// One record plan, two steppers: the FEM cross-check and the lattice record alike.
use crate::fem::Continuum;

#[test]
fn with_ks_zero_fem_and_lsm_runs_agree_in_a_periodic_box() {
    // Same stiffness (to rounding) and same leapfrog, and with Ks = 0 the LSM's rotation
    // decouples: the two codes must give the same displacements.
    let text = r#"
        version = 1
        [lattice]
        domain = "periodic"
        spacing = 0.08
        nx = 24
        ny = 24
        mass = 49.72
        inertia = 0.04
        normal_stiffness = 77890.0
        shear_stiffness = 0.0
        [boundary]
        edge = "free"
        [time]
        duration = 2.0
        dt = 0.01
        sample_interval = 0.05
        [source]
        mode = "force"
        amplitude = 1.0
        frequency = 2.0
        period = 0.5
        delay = 0.2
        x = 0.9
        y = 0.8
        [receivers]
        points = [[0.5, 0.5], [1.3, 1.1]]
        [output]
        snapshots = [1.0]
        energy_samples = 0
    "#;
    let setup = load(text, "test", &[]).unwrap();
    let fem = setup.run_fem(Continuum::Relaxed, |_, _| {}).unwrap();
    let lsm = setup.run(|_, _| {}).unwrap();
    assert_eq!(fem.traces.times, lsm.traces.times);
    assert_eq!(fem.traces.data.len(), lsm.traces.data.len());
    let umax = lsm
        .traces
        .data
        .iter()
        .fold(0.0f64, |a, d| a.max(d[0].abs()).max(d[1].abs()));
    assert!(umax > 0.0);
    for (f, l) in fem.traces.data.iter().zip(&lsm.traces.data) {
        for c in 0..2 {
            // Stencils agree to ~1e-16 Kn; 200 stable steps keep the difference at rounding.
            assert!((f[c] - l[c]).abs() <= 1e-10 * umax, "{f:?} vs {l:?}");
        }
    }
    assert_eq!(fem.snapshots.len(), 1);
    let (fs, ls) = (&fem.snapshots[0], &lsm.snapshots[0]);
    assert_eq!(fs.t, ls.t);
    for k in 0..fs.uy.len() {
        assert!((fs.uy[k] - ls.uy[k]).abs() <= 1e-10 * umax);
    }
}

#[test]
fn half_disc_run_records_like_the_lsm_and_holds_fixed_edges() {
    let text = preset_text("quick").unwrap();
    let setup = load(
        text,
        "quick",
        &[
            "lattice.radius=3.0".into(),
            "time.duration=1.5".into(),
            "time.dt=0.01".into(),
            "receivers.surface={ start = 0.0, stop = 2.0, step = 1.0 }".into(),
            "output.snapshots=[0.5, 1.5]".into(),
            "boundary.edge=\"fixed\"".into(),
        ],
    )
    .unwrap();
    let fem = setup.run_fem(Continuum::Relaxed, |_, _| {}).unwrap();
    let lsm = setup.run(|_, _| {}).unwrap();
    assert_eq!(fem.traces.times, lsm.traces.times);
    assert_eq!(fem.traces.receivers, lsm.traces.receivers);
    assert_eq!(fem.snapshots.len(), 2);
    assert_eq!(fem.snapshots[1].t, lsm.snapshots[1].t);
    assert_eq!(fem.stats.energy.len(), lsm.stats.energy.len());
    // The source node follows the prescribed wavelet exactly, in both codes.
    let src = setup.source.unwrap();
    let last = fem.traces.times.len() - 1;
    let t = fem.traces.times[last];
    assert_eq!(fem.traces.data[last * 3][1], src.wavelet.value(t).unwrap());
    // Fixed outer nodes never move.
    let lat = &setup.lattice;
    let held = lat.outer_boundary();
    let snap = &fem.snapshots[1];
    for (k, &p) in lat.nodes.iter().enumerate() {
        if held.contains(&p) {
            assert_eq!((snap.ux[k], snap.uy[k]), (0.0, 0.0));
        }
    }
    assert!(snap.uy.iter().any(|&v| v != 0.0));
    assert_eq!(
        fem.stats.dt_crit,
        2.0 / crate::fem::fem_omega_max_bound(&setup.params, Continuum::Relaxed)
    );
}

/// The analysis's receiver groups on configured layouts (known before the run).
mod analysis_layout {
    use super::*;
    use crate::analysis::{plan, responses, AnalysisSettings, ReceiverGroup, ReceiverKind};

    const BASE: &str = r#"
    version = 1
    [lattice]
    domain = "half-disc"
    spacing = 0.2
    radius = 6.0
    density = 8970.0
    inertia_ratio = 1.0
    normal_stiffness = 77890.0
    stiffness_ratio = 0.2
    [time]
    duration = 1.0
    [source]
    frequency = 1.0
    period = 1.0
    delay = 1.0
    [receivers]
    surface = { start = 0.0, stop = 4.0, step = 1.0 }
    "#;

    fn setup(extra: &str) -> Setup {
        load(&format!("{BASE}{extra}"), "test", &[]).unwrap()
    }

    #[test]
    fn auto_group_prefers_buried_receivers_and_counts_are_known_before_the_run() {
        // Surface line 0..4 mm (s00 at the source is below min_distance = 1 mm): 4 analysed.
        let s = setup("points = [[1.0, -2.0]]\n");
        let st = AnalysisSettings::default();
        let (planned, group) = plan(&s.analysis_input(), &s.receivers, &st).unwrap();
        assert_eq!(
            group,
            ReceiverGroup::Surface,
            "one buried receiver is not enough"
        );
        assert_eq!(planned.len(), 5);
        assert_eq!(responses::receiver_counts(&s, &st), (4, 4));
        let s = setup("points = [[1.0, -2.0], [1.5, -3.0], [1.5, 0.0]]\n");
        let (planned, group) = plan(&s.analysis_input(), &s.receivers, &st).unwrap();
        assert_eq!(group, ReceiverGroup::Buried);
        // A point placed on the surface row is a surface receiver, whatever list it came from.
        let on_surface = planned
            .iter()
            .find(|p| s.receivers[p.index].id == "p02")
            .unwrap();
        assert_eq!(on_surface.kind, ReceiverKind::Surface);
        assert_eq!(responses::receiver_counts(&s, &st), (2, 5));
        let all = AnalysisSettings {
            ps_receivers: ReceiverGroup::All,
            ..AnalysisSettings::default()
        };
        assert_eq!(responses::receiver_counts(&s, &all), (7, 5));
    }
}
