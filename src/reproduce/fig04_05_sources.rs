//! Figs. 4 and 5: receiver traces and the source node's spectrum for the cosine (Eq. 60) and Ricker (Eq. 61) sources.

use std::fmt::Write as _;

use super::common::*;
use super::{ReproduceError, Scale, StudyOutput, Table};
use crate::analysis::spectra::{receiver_spectra, Component};
use crate::plot::{Axis, Figure, LegendPosition, LinePlot, LineStyle, RefLine, Series};

/// Local maxima of `amp` (normalised spectrum) ≥ `floor` within `[0, fmax]`, merged when closer
/// than `sep` MHz (the larger kept). Returns their frequencies, largest first.
fn spectral_peaks(freq: &[f64], amp: &[f64], floor: f64, fmax: f64, sep: f64) -> Vec<(f64, f64)> {
    let mut peaks: Vec<(f64, f64)> = Vec::new();
    for i in 1..amp.len().saturating_sub(1) {
        if freq[i] > fmax {
            break;
        }
        if amp[i] >= floor && amp[i] >= amp[i - 1] && amp[i] > amp[i + 1] {
            match peaks.last_mut() {
                Some(last) if freq[i] - last.0 < sep => {
                    if amp[i] > last.1 {
                        *last = (freq[i], amp[i]);
                    }
                }
                _ => peaks.push((freq[i], amp[i])),
            }
        }
    }
    peaks.sort_by(|a, b| b.1.total_cmp(&a.1));
    peaks
}

/// A spectral maximum counts as a "sharp peak" when it reaches half the largest.
pub const PEAK_FLOOR: f64 = 0.5;

/// Figs. 4 and 5: receiver traces at 0, 5 and 10 mm and the source node's spectrum, for the
/// cosine (Eq. 60) and Ricker (Eq. 61) sources as the paper writes them.
pub fn study(scale: Scale) -> Result<StudyOutput, ReproduceError> {
    let study = "fig04_05_sources";
    let ricker = paper_model(scale);
    let mut cosine = ricker.clone();
    cosine.wavelet = "cosine";
    let runs = run_all(study, &[cosine, ricker])?;
    let mut out = StudyOutput::default();
    let mut md = String::new();
    let names = [
        (
            "fig04_cosine",
            "Fig. 4",
            "cosine (Eq. 60, released after T/2)",
        ),
        (
            "fig05_ricker",
            "Fig. 5",
            "Ricker (Eq. 61, as written: no delay)",
        ),
    ];
    for (k, run) in runs.iter().enumerate() {
        let (name, figno, what) = names[k];
        let times = &run.out.traces.times;
        let mut trace_series = Vec::new();
        let mut table_cols: Vec<Vec<f64>> = vec![times.clone()];
        let mut header = vec!["time_us".to_string()];
        for (j, x) in [0.0, 5.0, 10.0].iter().enumerate() {
            let i = run
                .surface_index(*x)
                .ok_or_else(|| fail(study, format!("no surface receiver at {x} mm")))?;
            let off = run.setup.receivers[i].offset.unwrap_or(*x);
            let uy: Vec<f64> = run.uy(i).iter().map(|v| v * 1000.0).collect();
            let pts: Vec<(f64, f64)> = times.iter().copied().zip(uy.iter().copied()).collect();
            let style = [LineStyle::Solid, LineStyle::Dashed, LineStyle::Solid][j];
            trace_series.push(Series::new(format!("{off:.1} mm"), pts).line(style));
            table_cols.push(uy);
            header.push(format!("uy_um_{off:.1}mm"));
        }
        let src = run
            .surface_index(0.0)
            .ok_or_else(|| fail(study, "no source receiver"))?;
        let spectra =
            receiver_spectra(&run.out.traces, Component::Uy).map_err(|e| fail(study, e))?;
        let freq = &spectra.freq_mhz;
        let amp = &spectra.amplitude[src];
        let fmax = 10.0;
        let spec_pts: Vec<(f64, f64)> = freq
            .iter()
            .zip(amp)
            .filter(|(f, _)| **f <= fmax)
            .map(|(f, a)| (*f, *a))
            .collect();
        let peaks = spectral_peaks(freq, amp, PEAK_FLOOR, fmax, 0.5);
        let minor = spectral_peaks(freq, amp, 0.2, fmax, 0.5);
        let a = LinePlot::new(
            format!("(a) vertical displacement, {what}"),
            Axis::linear("Time (µs)").range(0.0, 10.0),
            Axis::linear("u_y (µm)"),
        );
        let a = trace_series.into_iter().fold(a, |p, s| p.series(s));
        let b = LinePlot::new(
            "(b) normalised amplitude spectrum of the source node (0 mm)",
            Axis::linear("Frequency (MHz)").range(0.0, fmax),
            Axis::linear("Normalised amplitude"),
        )
        .series(Series::new("source node", spec_pts.clone()))
        .ref_line(RefLine::vertical(2.0).label("f = 2 MHz"))
        .legend(LegendPosition::UpperRight);
        let title = format!(
            "{figno} Time-domain vertical displacements at 0, 5 and 10 mm and the source spectrum: {what}; {}",
            scale_note(scale)
        );
        out.figures.push(figure(
            name,
            Figure::new(title).panel(a).panel(b),
            1400,
            600,
        ));
        let n = times.len();
        let rows_t: Vec<Vec<f64>> = (0..n)
            .map(|i| table_cols.iter().map(|c| c[i]).collect())
            .collect();
        let hdr: Vec<&str> = header.iter().map(String::as_str).collect();
        out.tables.push(Table {
            name: format!("{name}_traces"),
            csv: csv(&hdr, &rows_t),
        });
        out.tables.push(Table {
            name: format!("{name}_spectrum"),
            csv: csv(
                &["freq_mhz", "amplitude_normalised"],
                &spec_pts
                    .iter()
                    .map(|(f, a)| vec![*f, *a])
                    .collect::<Vec<_>>(),
            ),
        });
        let peak_txt: Vec<String> = minor
            .iter()
            .take(5)
            .map(|(f, a)| format!("{} MHz ({})", fmt4(*f), fmt4(*a)))
            .collect();
        if k == 0 {
            out.rows.push(row(
                "fig04_cosine_spectrum_peaks",
                "Fig. 4b: sharp peaks of the cosine source node's spectrum (local maxima ≥ half the largest, 0–10 MHz)",
                "two sharp peaks",
                Some(2.0),
                peaks.len() as f64,
                "peaks",
                TOL_RUN,
                format!(
                    "Local maxima ≥ 0.2 (normalised): {}. After T/2 = 0.25 µs the source node is released and rings at \
                     the lattice's own frequencies, so the spectrum is not that of the prescribed \
                     half cosine.",
                    peak_txt.join(", ")
                ),
            ));
        } else {
            let w = run.setup.source.map(|s| s.wavelet);
            let jump = w.map(|w| w.initial_jump()).unwrap_or(0.0);
            // The same wavelet delayed by the picking runs' t0 = 0.5 µs.
            let delayed_jump = match w {
                Some(crate::sim::Wavelet::Ricker {
                    amplitude,
                    frequency,
                    period,
                    ..
                }) => crate::sim::Wavelet::Ricker {
                    amplitude,
                    frequency,
                    period,
                    delay: 0.5,
                }
                .initial_jump(),
                _ => f64::NAN,
            };
            let fpk = peaks.first().map(|p| p.0).unwrap_or(f64::NAN);
            out.rows.push(row(
                "fig05_ricker_spectrum_peak",
                "Fig. 5b: peak frequency of the Ricker source node's spectrum",
                "f = 2 MHz (source input)",
                Some(2.0),
                fpk,
                "MHz",
                TOL_RUN,
                format!(
                    "Eq. 61 with T = 0.5 µs, f = 2 MHz centres the wavelet at T/2 = 0.25 µs, only \
                     0.5/f after t = 0, so the prescribed displacement starts at u(0) = {}·A0 (a \
                     jump) and the recorded pulse is truncated at t = 0; that shifts the spectral \
                     peak away from f. Maxima ≥ 0.2: {}.",
                    fmt4(jump),
                    peak_txt.join(", ")
                ),
            ));
            out.rows.push(row(
                "fig05_ricker_initial_jump",
                "Eq. 61 as written: u(0)/A0 of the Ricker source (T = 0.5 µs, f = 2 MHz)",
                "not stated (Fig. 5a starts near 0)",
                None,
                jump,
                "A0",
                TOL_EXACT,
                format!(
                    "The picking runs (Figs. 7, 10, 11) delay the Ricker by t0 = 0.5 µs so that it \
                     starts at rest (|u(0)| = {delayed_jump:.1e}·A0); Figs. 4–6 and 8 use Eq. 61 as written."
                ),
            ));
        }
        let _ = writeln!(
            md,
            "**{figno}** ({what}): ![{name}]({name}.png)\n\nSource-node spectral maxima ≥ 0.2: {}.\n",
            if peak_txt.is_empty() {
                "none".to_string()
            } else {
                peak_txt.join(", ")
            }
        );
    }
    let _ = writeln!(
        md,
        "Model: {}; d = {} mm, R = {} mm, absorbing arc, Δt = 10 ns, 10 µs, ζ = 0.",
        scale_note(scale),
        runs[0].setup.params.d,
        match runs[0].setup.lattice.domain {
            crate::lattice::Domain::HalfDisc { radius } => radius,
            _ => f64::NAN,
        }
    );
    out.markdown = md;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Spectral peaks: two separated maxima are found, largest first; close ones merge.
    #[test]
    fn spectral_peaks_finds_and_merges() {
        let f: Vec<f64> = (0..200).map(|i| i as f64 * 0.05).collect();
        let g = |x: f64, c: f64, w: f64| (-(x - c).powi(2) / w).exp();
        let a: Vec<f64> = f
            .iter()
            .map(|&x| g(x, 2.0, 0.1) + 0.6 * g(x, 6.0, 0.1))
            .collect();
        let p = spectral_peaks(&f, &a, 0.25, 10.0, 0.5);
        assert_eq!(p.len(), 2);
        assert!((p[0].0 - 2.0).abs() < 0.06 && (p[1].0 - 6.0).abs() < 0.06);
    }
}
