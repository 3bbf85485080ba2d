//! Fig. 8: the lattice spacing sweep.

use super::common::*;
use super::{ReproduceError, Scale, StudyOutput, Table};
use crate::plot::{Axis, Figure, LegendPosition, LinePlot, Marker, RefLine, Series, PALETTE};

/// Fig. 8: the 10 mm surface trace for d = 0.08 … 2 mm (Ricker T = 0.5 µs, f = 2 MHz,
/// Δt = 10 ns, 10 µs), its waveform similarity to the finest spacing's trace, and the stability
/// margin Δt/Δt_cr. A trace is "clean" when the similarity (normalised inner product, so the
/// amplitude, which a one-node displacement source makes grow with d, does not count) is at
/// least [`FIDELITY_MIN`], the same threshold as Fig. 6's "keeps the waveform".
pub fn study(scale: Scale) -> Result<StudyOutput, ReproduceError> {
    let study = "fig08_spacing";
    // Spacings that divide 10 mm, so the receiver sits exactly at 10 mm.
    let ds: Vec<f64> = match scale {
        Scale::Full => vec![0.08, 0.1, 0.125, 0.2, 0.25, 0.4, 0.5, 1.0, 2.0],
        Scale::Quick => vec![0.1, 0.2, 0.25, 0.4, 0.5, 1.0, 2.0],
    };
    let mut base = paper_model(scale);
    base.radius = 20.0;
    base.sponge = 4.0;
    base.mass = MassSpec::Density(COPPER_DENSITY);
    base.inertia = InertiaSpec::Ratio(1.0);
    base.surface = Some((10.0, 10.0, 1.0));
    // The paper's Ricker as written (u(0) = 0.33·A0) and the same Ricker delayed to start at rest.
    let onsets = [
        ("Eq. 61 as written (t0 = 0)", 0.0),
        ("delayed, t0 = 0.5 µs (clean onset)", 0.5),
    ];
    let mut models = Vec::new();
    for (_, delay) in onsets {
        for &d in &ds {
            let mut m = base.clone();
            m.d = d;
            m.delay = delay;
            models.push(m);
        }
    }
    let runs = run_all(study, &models)?;
    let nd = ds.len();
    let mut panels = Vec::new();
    let mut sim_series = Vec::new();
    let mut table = Vec::new();
    let mut clean = [f64::NAN; 2];
    let mut bad = [f64::NAN; 2];
    let mut sims: Vec<Vec<(f64, f64)>> = Vec::new();
    for (c, (label, delay)) in onsets.iter().enumerate() {
        let group = &runs[c * nd..(c + 1) * nd];
        let reference = group[0].uy(0);
        let times = group[0].out.traces.times.clone();
        let mut plot = LinePlot::new(
            format!("({}) 10 mm trace, Ricker {label}", ["a", "b"][c]),
            Axis::linear("Time (µs)").range(0.0, 10.0),
            Axis::linear("offset + 0.45·u_y/max|u_y|"),
        )
        .legend(LegendPosition::Hidden);
        let mut shown = 0usize;
        let mut sim = Vec::new();
        for (k, run) in group.iter().enumerate() {
            let u = run.uy(0);
            if u.len() != reference.len() {
                return Err(fail(study, "traces of different lengths"));
            }
            let s = similarity(&u, &reference, 0..u.len());
            let off = run.setup.receivers[0].offset.unwrap_or(f64::NAN);
            sim.push((ds[k], s));
            table.push(vec![
                *delay,
                ds[k],
                off,
                s,
                run.setup.dt_crit,
                run.setup.dt / run.setup.dt_crit,
            ]);
            if [0.08, 0.2, 0.5, 1.0, 2.0]
                .iter()
                .any(|d| (d - ds[k]).abs() < 1e-12)
                || k == 0
            {
                let peak = u.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                let g = if peak > 0.0 { 0.45 / peak } else { 0.0 };
                let y0 = shown as f64;
                let pts: Vec<(f64, f64)> = times
                    .iter()
                    .copied()
                    .zip(u.iter().map(|v| y0 + g * v))
                    .collect();
                plot = plot
                    .series(Series::new(format!("d = {} mm", ds[k]), pts))
                    .ref_line(RefLine::horizontal(y0).label(format!(
                        "d = {} mm (peak {} µm)",
                        ds[k],
                        fmt4(peak * 1000.0)
                    )));
                shown += 1;
            }
        }
        for &(d, m) in &sim {
            if m >= FIDELITY_MIN && bad[c].is_nan() {
                clean[c] = d;
            } else if m < FIDELITY_MIN && bad[c].is_nan() {
                bad[c] = d;
            }
        }
        sim_series.push(
            Series::new(format!("Ricker {label}"), sim.clone())
                .marker([Marker::Circle, Marker::Square][c])
                .color(PALETTE[c]),
        );
        sims.push(sim);
        panels.push(plot);
    }
    // Stability at Δt = 10 ns: Δt_cr ∝ d at fixed density and I/I⁰, so the smallest stable d.
    let dt_cr0 = runs[0].setup.dt_crit;
    let d_min_stable = ds[0] * 0.01 / dt_cr0;
    let c = LinePlot::new(
        "(c) waveform similarity to the finest spacing",
        Axis::log10("d (mm)"),
        Axis::linear("⟨u_d, u_ref⟩ / (‖u_d‖‖u_ref‖)"),
    )
    .ref_line(RefLine::horizontal(FIDELITY_MIN).label("clean above"))
    .ref_line(RefLine::vertical(0.5).label("paper: clean to 0.5 mm"))
    .legend(LegendPosition::LowerLeft);
    let c = sim_series.into_iter().fold(c, |p, s| p.series(s));
    let mut fig = Figure::new(format!(
        "Fig. 8 Vertical displacement at 10 mm under different lattice spacings (Ricker 2 MHz, T = 0.5 µs, Δt = 10 ns); reference d = {} mm; {}",
        ds[0],
        scale_note(scale)
    ))
    .rows(2);
    for p in panels {
        fig = fig.panel(p);
    }
    fig = fig.panel(c);
    let s_at = |c: usize, d: f64| {
        sims[c]
            .iter()
            .find(|p| (p.0 - d).abs() < 1e-12)
            .map(|p| p.1)
            .unwrap_or(f64::NAN)
    };
    let crit = format!(
        "Clean = waveform similarity (normalised inner product over 0–10 µs) to the d = {} mm trace ≥ \
         {FIDELITY_MIN}, the threshold of Fig. 6.",
        ds[0]
    );
    let rows = vec![
        row(
            "fig08_largest_clean_d",
            "Largest lattice spacing giving a clean 10 mm trace (Sec. 3.4; Ricker as written)",
            "0.5 mm",
            Some(0.5),
            clean[0],
            "mm",
            TOL_RUN,
            format!(
                "{crit} With Eq. 61 as written the source jumps to 0.33·A0 at t = 0, a step whose \
                 energy reaches the lattice's cut-off (∝ 1/d). Similarities d = 0.2 → {}, 0.5 → {}, \
                 1.0 → {}. At every spacing above the finest the 10 mm surface trace carries a \
                 ringing coda whose frequency falls with d (panels a, b: the surface wave of the \
                 lattice is dispersive), with either onset, so the waveforms converge only near \
                 the finest spacing. The paper's 'clean' is qualitative (arrival times \
                 identifiable); the reading chosen here is waveform convergence.",
                fmt4(s_at(0, 0.2)),
                fmt4(s_at(0, 0.5)),
                fmt4(s_at(0, 1.0))
            ),
        ),
        row(
            "fig08_largest_clean_d_delayed",
            "Largest clean lattice spacing, Ricker delayed to start at rest (t0 = 0.5 µs)",
            "0.5 mm",
            Some(0.5),
            clean[1],
            "mm",
            TOL_RUN,
            format!(
                "{crit} Similarities d = 0.2 → {}, 0.25 → {}, 0.5 → {}, 1.0 → {}, 2.0 → {}. The \
                 2 MHz Ricker's S wavelength is ≈ 1.06 mm, so at d = 0.5 mm it spans about two \
                 spacings and its upper band (≈ 4 MHz) about one.",
                fmt4(s_at(1, 0.2)),
                fmt4(s_at(1, 0.25)),
                fmt4(s_at(1, 0.5)),
                fmt4(s_at(1, 1.0)),
                fmt4(s_at(1, 2.0))
            ),
        ),
        row(
            "fig08_first_dispersed_d_delayed",
            "Smallest spacing whose 10 mm trace disperses badly (delayed Ricker)",
            "1.0 mm",
            Some(1.0),
            bad[1],
            "mm",
            TOL_RUN,
            String::new(),
        ),
        row(
            "fig08_smallest_stable_d",
            "Smallest spacing stable at Δt = 10 ns (Eqs. 55–56; density and I/I⁰ fixed)",
            "0.08 mm (smallest used)",
            Some(0.08),
            d_min_stable,
            "mm",
            TOL_RUN,
            format!(
                "Δt_cr = 2/Ω_max ∝ d: {} ns at d = {} mm, so 10 ns stays stable down to d ≈ {} mm; \
                 the paper's 0.08 mm is the smallest it used, with Δt = 0.5·Δt_cr there.",
                fmt4(dt_cr0 * 1000.0),
                ds[0],
                fmt4(d_min_stable)
            ),
        ),
    ];
    Ok(StudyOutput {
        tables: vec![Table {
            name: study.into(),
            csv: csv(
                &[
                    "delay_us",
                    "d_mm",
                    "receiver_offset_mm",
                    "similarity",
                    "dt_crit_us",
                    "dt_over_dt_crit",
                ],
                &table,
            ),
        }],
        figures: vec![figure(study, fig, 1400, 1000)],
        rows,
        markdown: format!(
            "![{study}]({study}.png)\n\n{crit} Every spacing divides 10 mm, so the receiver is \
             exactly at 10 mm; mass from copper's cell density (m ∝ d²) and I = I⁰, so the \
             long-wave speeds do not change with d and only the dispersion does. Traces are drawn \
             normalised to their peaks: a one-node displacement source radiates an amplitude that \
             depends on d. {}.\n",
            scale_note(scale)
        ),
    })
}
