//! Fig. 6: numerical damping, the ζ sweep on the paper model.

use std::fmt::Write as _;

use super::common::*;
use super::{ReproduceError, Scale, StudyOutput, Table};
use crate::analysis::window_speeds;
use crate::plot::{Axis, Figure, LegendPosition, LinePlot, Marker, RefLine, Series, PALETTE};

/// ζ values of the sweep: the paper's 0, 0.2, …, 1.0 and, to resolve the paper's 0.1, 0.05 steps
/// up to 0.3.
const ZETAS: [f64; 10] = [0.0, 0.05, 0.1, 0.15, 0.2, 0.3, 0.4, 0.6, 0.8, 1.0];

/// Fig. 6: the 10 mm surface trace for ζ ∈ {0, 0.2, …, 1.0} (plus 0.05 steps to 0.3), with
/// rotation (I = I⁰) and without (I = 10⁴·I⁰), on the paper's d = 0.2 mm model.
///
/// "Optimal" read from the paper's text (Sec. 3.3): the largest damping whose P and S
/// waveforms still "keep well" while the residual oscillation is removed. Measured as: the
/// largest ζ of the grid whose main pulse (t ≤ t_c + 1.5/f + r/(0.85·c_R)) keeps a normalised
/// inner product ≥ [`FIDELITY_MIN`] with the undamped pulse; the residual (tail) oscillation
/// after that window, RMS about its mean relative to the undamped peak, is reported beside it.
pub fn study(scale: Scale) -> Result<StudyOutput, ReproduceError> {
    let study = "fig06_damping";
    let mut base = paper_model(scale);
    base.d = 0.2;
    base.mass = MassSpec::Density(COPPER_DENSITY);
    base.surface = Some((10.0, 10.0, 1.0));
    if scale == Scale::Full {
        base.radius = 20.0;
        base.sponge = 4.0;
    }
    let cases = [
        ("with rotation (I = I⁰)", 1.0),
        ("without rotation (I = 10⁴·I⁰)", FROZEN_INERTIA_RATIO),
    ];
    let mut models = Vec::new();
    for (_, ir) in cases {
        for z in ZETAS {
            let mut m = base.clone();
            m.inertia = InertiaSpec::Ratio(ir);
            m.zeta = z;
            models.push(m);
        }
    }
    let runs = run_all(study, &models)?;
    let nz = ZETAS.len();
    let mut out = StudyOutput::default();
    let mut panels = Vec::new();
    let mut crit_rows = Vec::new();
    let mut fid_series = Vec::new();
    let mut tail_series = Vec::new();
    let mut md = String::new();
    let mut optimal = [0.0f64; 2];
    for (c, (label, ir)) in cases.iter().enumerate() {
        let group = &runs[c * nz..(c + 1) * nz];
        let r0 = &group[0];
        let times = &r0.out.traces.times;
        let rec = r0
            .surface_index(10.0)
            .ok_or_else(|| fail(study, "no receiver at 10 mm"))?;
        let dist = r0.setup.receivers[rec].offset.unwrap_or(10.0);
        let sp = window_speeds(&r0.setup).map_err(|e| fail(study, e))?;
        let f = base.freq;
        let tc = base.delay + 0.5 * base.period;
        let t_main = tc + 1.5 / f + dist / (0.85 * sp.c_r);
        let i_main = index_at(times, t_main).min(times.len());
        let u0 = r0.uy(rec);
        let peak0 = u0[..i_main].iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let mut plot = LinePlot::new(
            format!("({}) 10 mm surface trace, {label}", ["a", "b"][c]),
            Axis::linear("Time (µs)").range(0.0, 10.0),
            Axis::linear("ζ + 0.09·u_y/max|u_y| (each trace at its ζ)").range(-0.12, 1.12),
        )
        .ref_line(RefLine::vertical(t_main).label("end of main pulse"))
        .legend(LegendPosition::Hidden);
        let mut fid = Vec::new();
        let mut tails = Vec::new();
        let mut best = 0.0;
        for (k, run) in group.iter().enumerate() {
            let z = ZETAS[k];
            let u = run.uy(rec);
            let sim = similarity(&u, &u0, 0..i_main);
            let tail = &u[i_main..];
            let tail_rms = if tail.is_empty() || peak0 == 0.0 {
                f64::NAN
            } else {
                let mean = tail.iter().sum::<f64>() / tail.len() as f64;
                (tail.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / tail.len() as f64).sqrt()
                    / peak0
            };
            let tail_mean = if tail.is_empty() || peak0 == 0.0 {
                f64::NAN
            } else {
                tail.iter().sum::<f64>() / tail.len() as f64 / peak0
            };
            if sim >= FIDELITY_MIN && z > best {
                best = z;
            }
            fid.push((z, sim));
            tails.push((z, tail_rms));
            crit_rows.push(vec![*ir, z, sim, tail_rms, tail_mean]);
            // The paper's six curves.
            // The paper's six curves, each normalised to its own peak and drawn at its ζ
            // (Cundall damping shrinks the 10 mm pulse by orders of magnitude).
            if (z * 5.0 - (z * 5.0).round()).abs() < 1e-9 {
                let peak = u.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                let g = if peak > 0.0 { 0.09 / peak } else { 0.0 };
                let pts: Vec<(f64, f64)> = times
                    .iter()
                    .copied()
                    .zip(u.iter().map(|v| z + g * v))
                    .collect();
                plot = plot.series(Series::new(format!("ζ = {z:.1}"), pts));
                plot = plot.ref_line(
                    RefLine::horizontal(z)
                        .label(format!("ζ = {z:.1}: peak {} µm", fmt4(peak * 1000.0))),
                );
            }
        }
        optimal[c] = best;
        panels.push(plot);
        let marker = [Marker::Circle, Marker::Square][c];
        fid_series.push(
            Series::new(format!("similarity, {label}"), fid)
                .marker(marker)
                .color(PALETTE[c]),
        );
        tail_series.push(
            Series::new(format!("tail RMS, {label}"), tails)
                .marker(marker)
                .color(PALETTE[c]),
        );
        let _ = writeln!(
            md,
            "- {label}: optimal ζ = {best} (main pulse up to {} µs at {} mm).",
            fmt4(t_main),
            fmt4(dist)
        );
    }
    let c = LinePlot::new(
        "(c) main-pulse similarity to ζ = 0",
        Axis::linear("ζ"),
        Axis::linear("⟨u, u₀⟩ / (‖u‖‖u₀‖)"),
    )
    .ref_line(RefLine::horizontal(FIDELITY_MIN).label("keeps the waveform"))
    .legend(LegendPosition::LowerLeft);
    let c = fid_series.into_iter().fold(c, |p, s| p.series(s));
    let d = LinePlot::new(
        "(d) residual oscillation after the main pulse",
        Axis::linear("ζ"),
        Axis::linear("tail RMS / undamped peak"),
    )
    .legend(LegendPosition::UpperRight);
    let d = tail_series.into_iter().fold(d, |p, s| p.series(s));
    let mut fig = Figure::new(format!(
        "Fig. 6 Vertical displacement at 10 mm under different numerical damping ζ (d = 0.2 mm); {}",
        scale_note(scale)
    ))
    .rows(2);
    for p in panels {
        fig = fig.panel(p);
    }
    fig = fig.panel(c).panel(d);
    out.figures.push(figure(study, fig, 1400, 1000));
    out.tables.push(Table {
        name: study.into(),
        csv: csv(
            &[
                "inertia_ratio",
                "zeta",
                "similarity",
                "tail_rms_rel",
                "tail_mean_rel",
            ],
            &crit_rows,
        ),
    });
    let crit = format!(
        "Criterion (from Sec. 3.3's text: waveforms kept, residual oscillation removed): the largest \
         ζ whose main pulse keeps a normalised inner product ≥ {FIDELITY_MIN} with the undamped \
         pulse, on the grid {:?}.",
        ZETAS
    );
    let sim_at = |c: usize, z: f64| {
        crit_rows
            .iter()
            .filter(|r| (r[0] - cases[c].1).abs() < 1e-9 && (r[1] - z).abs() < 1e-9)
            .map(|r| r[2])
            .next()
            .unwrap_or(f64::NAN)
    };
    let crit = format!(
        "{crit} Similarities with rotation: ζ = 0.1 → {}, 0.2 → {}, 0.4 → {}. By eye ζ = 0.2 \
         behaves as the paper describes (panel a: first arrivals kept, the coda gone, the node at \
         rest after ~7 µs), but it also removes the dispersive coda inside the main window and \
         shifts the pulse, which the similarity counts against it.",
        fmt4(sim_at(0, 0.1)),
        fmt4(sim_at(0, 0.2)),
        fmt4(sim_at(0, 0.4))
    );
    out.rows.push(row(
        "fig06_optimal_zeta_with_rotation",
        "Optimal damping ζ with micro-rotation (Sec. 3.3)",
        "0.2",
        Some(0.2),
        optimal[0],
        "",
        TOL_RUN,
        crit.clone(),
    ));
    out.rows.push(row(
        "fig06_optimal_zeta_without_rotation",
        "Optimal damping ζ without micro-rotation (Sec. 3.3: 0.2 for Fig. 6, 'usually 0.1' in the text)",
        "0.1 (text) / 0.2 (Fig. 6)",
        Some(0.1),
        optimal[1],
        "",
        TOL_RUN,
        format!(
            "{crit} The paper is inconsistent here: Fig. 6 is stated to be without micro-rotation \
             and its optimum is 0.2, while the text then gives 0.1 without and 0.2 with rotation; \
             the row compares with the text's 0.1. 'Without rotation' is I = 10⁴·I⁰ here."
        ),
    ));
    let z1 = &runs[nz - 1];
    let rec = z1.surface_index(10.0).unwrap_or(0);
    let moved = z1.uy(rec).iter().fold(0.0f64, |m, v| m.max(v.abs()));
    out.rows.push(row(
        "fig06_zeta1_motion",
        "Largest |u_y| at 10 mm with ζ = 1 (the paper: the node does not move)",
        "0",
        Some(0.0),
        moved * 1000.0,
        "µm",
        TOL_RUN,
        String::new(),
    ));
    out.markdown = format!(
        "![{study}]({study}.png)\n\n{crit}\n\n{md}\nModel: {}, d = 0.2 mm (the paper's), the paper's \
         Ricker (Eq. 61 as written), Δt = 10 ns, 10 µs, absorbing arc.\n",
        scale_note(scale)
    );
    Ok(out)
}
