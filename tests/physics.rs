//! Physics checks of whole runs through the library: absorbing edges.

use mlsm::config;

fn trace(overrides: &[&str], rec: usize) -> (Vec<f64>, Vec<f64>) {
    let ov: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    let setup = config::load(config::preset_text("quick").unwrap(), "quick", &ov).unwrap();
    let out = setup.run(|_, _| {}).unwrap();
    (out.traces.times.clone(), out.traces.component(rec, 1))
}

/// The reflected wave is what a run gives minus a reference run in a half-disc so large that no
/// reflection reaches the receiver within the window (R = 45 mm: the earliest reflection needs
/// (2·45 − 10)/c_P ≈ 23 µs > 20 µs). In 2D the direct wave has a long tail, so comparing raw
/// amplitudes after the direct arrival would measure that tail, not the edge.
#[test]
fn absorbing_edge_cuts_reflections_tenfold() {
    let common = [
        "time.duration=20",
        "receivers.surface={start=0,stop=10,step=10}",
    ];
    let with = |r: &str, edge: &str| {
        let mut v: Vec<&str> = common.to_vec();
        v.push(r);
        v.push(edge);
        trace(&v, 1)
    };
    let (t, reference) = with("lattice.radius=45", "boundary.edge=\"fixed\"");
    let (_, fixed) = with("lattice.radius=20", "boundary.edge=\"fixed\"");
    let (_, absorbing) = with("lattice.radius=20", "boundary.edge=\"absorbing\"");
    // Window after the direct arrivals at 10 mm: the Rayleigh pulse (centre at 1 µs + 10/1.93 µs)
    // has passed by 7 µs; the first reflection (via the corner, 30 mm at c_P) is after 8.6 µs.
    let refl = |u: &[f64]| {
        t.iter()
            .zip(u)
            .zip(&reference)
            .filter(|((&tt, _), _)| (7.0..=20.0).contains(&tt))
            .map(|((_, a), b)| (a - b).abs())
            .fold(0.0, f64::max)
    };
    let (rf, ra) = (refl(&fixed), refl(&absorbing));
    eprintln!(
        "reflected amplitude at 10 mm: fixed {rf:e}, absorbing {ra:e}, ratio {:.4}",
        ra / rf
    );
    assert!(rf > 1e-5, "the fixed edge must reflect something: {rf}");
    assert!(ra / rf <= 0.1, "ratio {}", ra / rf);
}
