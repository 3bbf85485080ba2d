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
