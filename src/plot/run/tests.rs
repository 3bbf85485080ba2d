//! The run figures: panels, series and the record section's geometry, then one rendering.

use super::read::{EnergySample, FitRow, PickRow, SpectraTable};
use super::*;
use crate::plot::{render_png, render_svg, Panel};

const INPUTS: RunInputs = RunInputs {
    spacing_mm: 0.2,
    stiffness_ratio: 0.2,
    inertia_ratio: 1.0,
    zeta: 0.0,
    frequency_mhz: 1.0,
};

fn line(fig: &Figure) -> &LinePlot {
    match &fig.panels[0] {
        Panel::Line(l) => l,
        Panel::Field(_) => panic!("a line panel expected"),
    }
}

/// Three surface traces at 0, 1, 2 mm: a pulse arriving at t = 0.5 + r / 2 (2 km/s = 2 mm/µs),
/// amplitude 1/(1 + r)².
fn section_input() -> (Vec<f64>, Vec<SectionTrace>) {
    let times: Vec<f64> = (0..=300).map(|k| k as f64 * 0.01).collect();
    let traces = (0..3)
        .map(|i| {
            let r = i as f64;
            SectionTrace {
                id: format!("s0{i}"),
                distance_mm: r,
                surface: true,
                values: times
                    .iter()
                    .map(|t| (-((t - 0.5 - r / 2.0) / 0.1).powi(2)).exp() / (1.0 + r).powi(2))
                    .collect(),
            }
        })
        .collect();
    (times, traces)
}

/// The record section of [`section_input`] (u_y).
fn section(norm: Normalisation, picks: Option<&[PickRow]>, fits: &[FitRow]) -> Figure {
    let (t, tr) = section_input();
    record_section(&INPUTS, &t, &tr, Quantity::Uy, norm, picks, fits)
}

fn picks() -> Vec<PickRow> {
    [
        (1.0, "P", Some(1.0)),
        (2.0, "P", Some(1.5)),
        (2.0, "S", None),
    ]
    .into_iter()
    .map(|(d, w, t)| PickRow {
        receiver: format!("s0{d}"),
        surface: true,
        distance_mm: d,
        wave: w.to_string(),
        time_us: t,
        used_in_fit: true,
    })
    .collect()
}

#[test]
fn caption_and_short_numbers() {
    assert_eq!(
        INPUTS.caption(),
        "d = 0.2 mm, ξ = 0.2, I/I⁰ = 1, ζ = 0, f = 1 MHz"
    );
    assert_eq!(short(1.0056), "1.006");
    assert_eq!(short(0.08), "0.08");
    assert_eq!(short(1e8), "1e8");
    assert_eq!(short(4.223728876), "4.224");
    assert_eq!(short(12.5), "12.5");
    assert_eq!(short(3.2e-4), "3.2e-4");
    assert_eq!(with_error(4.223728876, Some(0.3821)), "4.22 ± 0.38");
    assert_eq!(with_error(1.8853, Some(0.011056)), "1.885 ± 0.011");
    assert_eq!(with_error(1.81, Some(0.009512)), "1.8100 ± 0.0095");
    assert_eq!(with_error(1.81, None), "1.81");
}

#[test]
fn receiver_spacing_is_the_median_gap() {
    assert_eq!(receiver_spacing(&[0.0, 1.0, 2.0, 4.0]), 1.0);
    assert_eq!(receiver_spacing(&[3.0, 3.0]), 3.0);
    assert_eq!(receiver_spacing(&[0.0]), 1.0);
}

#[test]
fn record_section_per_trace_puts_each_peak_at_the_half_height() {
    let fig = section(Normalisation::PerTrace, None, &[]);
    assert!(fig.title.starts_with("Record section, u_y — d = 0.2 mm"));
    let p = line(&fig);
    assert_eq!(p.series.len(), 3);
    // One legend entry for the traces.
    let named: Vec<&str> = p
        .series
        .iter()
        .map(|s| s.name.as_str())
        .filter(|n| !n.is_empty())
        .collect();
    assert_eq!(named, vec!["surface receivers (u_y)"]);
    for (s, r) in p.series.iter().zip([0.0, 1.0, 2.0]) {
        let top = s.points.iter().map(|p| p.1 - r).fold(f64::MIN, f64::max);
        assert!((top - TRACE_HALF_HEIGHT).abs() < 1e-12, "{top}");
    }
    // Half a spacing below the lowest receiver; above, the top trace's peak + 0.05 spacing.
    let (lo, hi) = p.y.range.unwrap_or((0.0, 0.0));
    assert_eq!(lo, -0.5);
    assert!((hi - 2.5).abs() < 1e-12, "{hi}");
    assert_eq!(p.x.range, Some((0.0, 3.0)));
    assert!(p.title.contains("no analysis"), "{}", p.title);
}

#[test]
fn record_section_common_scale_keeps_amplitude_ratios_and_cuts_the_source_trace() {
    let fig = section(Normalisation::Common, None, &[]);
    let p = line(&fig);
    let top = |k: usize, r: f64| {
        p.series[k]
            .points
            .iter()
            .map(|p| p.1 - r)
            .fold(f64::MIN, f64::max)
    };
    // The 1 mm trace (peak 1/4) sets the scale; the 2 mm one (1/9) is 4/9 of it; the source
    // trace (peak 1, four times the scale) is cut at 2·0.45 mm.
    assert!((top(1, 1.0) - 0.45).abs() < 1e-12);
    assert!((top(2, 2.0) - 0.2).abs() < 1e-12);
    assert!((top(0, 0.0) - 0.9).abs() < 1e-12);
    assert!(p.title.contains("cut at ±0.9 mm: s00"), "{}", p.title);
}

#[test]
fn record_section_draws_picks_and_moveout_lines() {
    let fits = vec![
        FitRow {
            fit: "P".into(),
            receivers: "surface".into(),
            velocity_km_s: 2.0,
            se_velocity_km_s: Some(0.01),
            intercept_us: 0.5,
        },
        // The same group as P: drawn once.
        FitRow {
            fit: "P_surface".into(),
            receivers: "surface".into(),
            velocity_km_s: 2.0,
            se_velocity_km_s: Some(0.01),
            intercept_us: 0.5,
        },
    ];
    let pk = picks();
    let fig = section(Normalisation::PerTrace, Some(&pk), &fits);
    let p = line(&fig);
    let names: Vec<&str> = p.series.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(
        names,
        vec![
            "surface receivers (u_y)",
            "",
            "",
            "P picks",
            "P fit (surface): 2.000 ± 0.010 km/s"
        ]
    );
    assert_eq!(p.series[3].points, vec![(1.0, 1.0), (1.5, 2.0)]);
    assert_eq!(p.series[3].line, LineStyle::None);
    // The moveout line t = 0.5 + r/2 over the picked P distances 1..2 mm.
    assert_eq!(p.series[4].points, vec![(1.0, 1.0), (1.5, 2.0)]);
    assert_eq!(p.legend, LegendPosition::OutsideRight);
}

#[test]
fn spectra_take_at_most_ten_receivers_and_mark_the_source_frequency() {
    let freq: Vec<f64> = (0..100).map(|k| k as f64 * 0.1).collect();
    let columns = (0..23)
        .map(|i| (format!("s{i:02}"), "uy".to_string(), vec![0.5; 100]))
        .collect();
    let table = SpectraTable {
        freq_mhz: freq,
        columns,
    };
    let fig = spectra_figure(&INPUTS, &table, &|id| {
        id[1..].parse::<f64>().ok().map(|v| v * 0.5)
    });
    let p = line(&fig);
    assert_eq!(p.series.len(), MAX_SPECTRA);
    assert_eq!(p.series[0].name, "s00, 0 mm");
    assert_eq!(p.series[9].name, "s22, 11 mm");
    // Up to 4 f = 4 MHz.
    assert_eq!(p.x.range, Some((0.0, 4.0)));
    assert!(p.series[0].points.iter().all(|q| q.0 <= 4.0));
    assert_eq!(p.ref_lines[0].value, 1.0);
    assert!(p.title.contains("10 of the 23 receivers"));
    assert!(fig.title.starts_with("Amplitude spectra, u_y — "));
}

#[test]
fn energy_has_four_series() {
    let e: Vec<EnergySample> = (0..5)
        .map(|k| EnergySample {
            t_us: k as f64,
            total: 3.0,
            kinetic_translation: 1.0,
            kinetic_rotation: 0.5,
            potential: 1.5,
        })
        .collect();
    let fig = energy_figure(&INPUTS, &e);
    let names: Vec<&str> = line(&fig).series.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(
        names,
        vec![
            "total",
            "kinetic, translation",
            "kinetic, rotation",
            "potential"
        ]
    );
    assert_eq!(line(&fig).y.label, "Energy (kN·mm = J)");
}

#[test]
fn snapshot_uses_the_fig9_colour_limit() {
    // Nodes on a line from the source outwards; |value| = 1 within 1 mm, 0.01·k beyond.
    let x: Vec<f64> = (0..=300).map(|k| k as f64 * 0.01).collect();
    let y = vec![0.0; x.len()];
    let v: Vec<f64> = x
        .iter()
        .enumerate()
        .map(|(k, &xi)| if xi <= 1.0 { 1.0 } else { 1e-3 * k as f64 })
        .collect();
    let fig = snapshot_figure(&INPUTS, 2.0, x, y, v, Quantity::Ux, (0.0, 0.0), 1.0);
    let Panel::Field(f) = &fig.panels[0] else {
        panic!("a field panel expected")
    };
    // 200 values 0.101 … 0.3 beyond 1 mm; the 99th percentile is element 198 (0-based): 0.299.
    assert!((f.limit.unwrap_or(0.0) - 0.299).abs() < 1e-12);
    assert_eq!(f.value_label, "u_x (mm)");
    assert!(fig.title.starts_with("u_x at t = 2.000 µs — d = 0.2 mm"));
}

#[test]
fn a_record_section_renders_without_clipped_text() {
    let pk = picks();
    let fig = section(Normalisation::PerTrace, Some(&pk), &[]);
    let png = render_png(&fig, LINE_SIZE.0, LINE_SIZE.1).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    let svg = render_svg(&fig, LINE_SIZE.0, LINE_SIZE.1).unwrap();
    assert!(svg.contains("P picks") && svg.contains("Distance from the source (mm)"));
    crate::plot::tests::assert_text_inside(&svg, LINE_SIZE.0 as f64, LINE_SIZE.1 as f64);
    // The outside legend stands right of the frame: no legend text starts inside it.
    let frame_right = svg
        .split("<rect ")
        .skip(1)
        .find(|p| p.contains("fill=\"none\" stroke=\"#000000\""))
        .and_then(|p| {
            let num = |k: &str| -> Option<f64> {
                let i = p.find(&format!("{k}=\""))? + k.len() + 2;
                p[i..].split('"').next()?.parse().ok()
            };
            Some(num("x")? + num("width")?)
        })
        .expect("a frame");
    let legend_x = svg
        .split("<text ")
        .find(|p| p.contains(">\nP picks\n"))
        .and_then(|p| {
            p.split("x=\"")
                .nth(1)?
                .split('"')
                .next()?
                .parse::<f64>()
                .ok()
        })
        .expect("the legend entry");
    assert!(
        legend_x > frame_right,
        "{legend_x} inside the frame ending at {frame_right}"
    );
}
