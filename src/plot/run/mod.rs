//! The figures of one run (`mlsm plot`, `mlsm run --plot`, `mlsm analyze --plot`): the record
//! section, the amplitude spectra, one field image per snapshot and the energy. Pure: data in,
//! [`Figure`]s out; [`read`] parses the run's files, the CLI reads and writes them.
//!
//! Every figure title ends with the run's key inputs ([`RunInputs::caption`]: d, ξ, I/I⁰, ζ,
//! f), every axis label carries its unit.
//! - [`record_section`]: one trace per receiver at its distance from the source, time on the
//!   horizontal axis. Each trace is drawn as distance + g·u(t): per trace, g scales its peak
//!   |u| to [`TRACE_HALF_HEIGHT`] of the receiver spacing Δ (the median gap between the sorted
//!   distinct distances); with one common g, the largest peak of the receivers away from the
//!   source node sets it, and a trace that would then reach past 2·[`TRACE_HALF_HEIGHT`]·Δ
//!   (the source node's own trace) is cut there and the panel title says so. P, S and R
//!   picks are markers; each fitted velocity of `velocities.csv` is the dashed moveout line
//!   t = b + r/v over the distances of the picks that fed it, its speed ± standard error in
//!   the legend, which stands outside the frame (every corner of a record section carries
//!   traces).
//! - [`spectra_figure`]: the normalised amplitude spectra up to 4 f (at most 10 receivers,
//!   evenly spaced, so that every curve has its own palette colour), the source's centre
//!   frequency as a reference line.
//! - [`snapshot_figure`]: the field drawing of Fig. 9 ([`FieldImage`] with
//!   [`crate::plot::robust_colour_limit`]), one component, excluding the nodes within
//!   `exclude_mm` of the source from the colour limit.
//! - [`energy_figure`]: total, translational and rotational kinetic and potential energy.

pub mod read;

use super::{
    robust_colour_limit, Axis, FieldImage, Figure, LegendPosition, LinePlot, LineStyle, Marker,
    RefLine, Rgb, Series, PALETTE,
};
use read::{EnergySample, FitRow, PickRow, SpectraTable};

/// Size (px) of the line figures, as the reproduction's.
pub const LINE_SIZE: (u32, u32) = (1200, 800);

/// Half the height a trace's peak may take, in receiver spacings.
pub const TRACE_HALF_HEIGHT: f64 = 0.45;

/// Most receivers drawn in the spectra figure (one palette colour each).
pub const MAX_SPECTRA: usize = 10;

/// Colour of surface traces (near black) and of buried traces (purple).
const SURFACE_TRACE: Rgb = Rgb(0x30, 0x30, 0x30);
const BURIED_TRACE: Rgb = PALETTE[4];

/// The inputs a reader needs to tell runs apart.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunInputs {
    /// Lattice spacing d (mm).
    pub spacing_mm: f64,
    /// ξ = Ks/Kn.
    pub stiffness_ratio: f64,
    /// I/I⁰ with I⁰ = m d²/8.
    pub inertia_ratio: f64,
    /// Cundall damping ζ.
    pub zeta: f64,
    /// Source frequency f (MHz).
    pub frequency_mhz: f64,
}

impl RunInputs {
    /// `d = 0.2 mm, ξ = 0.2, I/I⁰ = 1, ζ = 0, f = 1 MHz`.
    pub fn caption(&self) -> String {
        format!(
            "d = {} mm, ξ = {}, I/I⁰ = {}, ζ = {}, f = {} MHz",
            short(self.spacing_mm),
            short(self.stiffness_ratio),
            short(self.inertia_ratio),
            short(self.zeta),
            short(self.frequency_mhz)
        )
    }
}

/// A number with at most 4 significant digits, trailing zeros dropped; powers of ten beyond
/// 1e5 or below 1e-3 in the form `1.5e8`.
pub fn short(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let mag = v.abs().log10().floor();
    if !(-3.0..5.0).contains(&mag) {
        let s = format!("{v:.3e}");
        let (m, e) = s.split_once('e').unwrap_or((&s, "0"));
        let m = trim_zeros(m);
        return format!("{m}e{e}");
    }
    let decimals = (3.0 - mag).max(0.0) as usize;
    trim_zeros(&format!("{v:.decimals$}")).to_string()
}

/// `v ± se` with the error to two significant digits and `v` to the same decimal place
/// (`4.22 ± 0.38`); `v` alone ([`short`]) without a usable error.
pub fn with_error(v: f64, se: Option<f64>) -> String {
    match se.filter(|s| s.is_finite() && *s > 0.0) {
        Some(s) => {
            let decimals = (1.0 - s.log10().floor()).clamp(0.0, 12.0) as usize;
            format!("{v:.decimals$} ± {s:.decimals$}")
        }
        None => short(v),
    }
}

fn trim_zeros(s: &str) -> &str {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.')
    } else {
        s
    }
}

/// The recorded component shown by the record section and the snapshots.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Quantity {
    /// Horizontal displacement u_x (mm).
    Ux,
    /// Vertical displacement u_y (mm).
    Uy,
    /// Rotation θ (rad).
    Theta,
}

impl Quantity {
    /// Symbol, e.g. `u_y`.
    pub fn symbol(self) -> &'static str {
        match self {
            Quantity::Ux => "u_x",
            Quantity::Uy => "u_y",
            Quantity::Theta => "θ",
        }
    }

    /// Unit, e.g. `mm`.
    pub fn unit(self) -> &'static str {
        match self {
            Quantity::Ux | Quantity::Uy => "mm",
            Quantity::Theta => "rad",
        }
    }

    /// Axis or colour-bar label with unit, e.g. `u_y (mm)`.
    pub fn label(self) -> String {
        format!("{} ({})", self.symbol(), self.unit())
    }

    /// Column in a trace sample `[u_x, u_y, θ]`.
    pub fn column(self) -> usize {
        match self {
            Quantity::Ux => 0,
            Quantity::Uy => 1,
            Quantity::Theta => 2,
        }
    }

    /// Name of the point-data array in the `.vtu` snapshots.
    pub fn vtu_array(self) -> &'static str {
        match self {
            Quantity::Ux => "ux_mm",
            Quantity::Uy => "uy_mm",
            Quantity::Theta => "theta_rad",
        }
    }
}

/// How the record section scales its traces.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Normalisation {
    /// Each trace scaled to its own peak.
    PerTrace,
    /// One factor for all traces (amplitudes comparable).
    Common,
}

/// One receiver's trace for the record section.
#[derive(Debug, Clone, PartialEq)]
pub struct SectionTrace {
    pub id: String,
    /// Distance from the source (mm).
    pub distance_mm: f64,
    /// On the free surface (else buried).
    pub surface: bool,
    /// The component at the sample times.
    pub values: Vec<f64>,
}

fn peak(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |m, x| m.max(x.abs()))
}

/// The receiver spacing Δ (mm): the median gap between the sorted distinct distances; 1 mm
/// (or the only distance) when there is no gap.
pub fn receiver_spacing(distances: &[f64]) -> f64 {
    let mut d: Vec<f64> = distances
        .iter()
        .copied()
        .filter(|x| x.is_finite())
        .collect();
    d.sort_by(f64::total_cmp);
    d.dedup_by(|a, b| (*a - *b).abs() <= 1e-9 * (1.0 + b.abs()));
    let mut gaps: Vec<f64> = d.windows(2).map(|w| w[1] - w[0]).collect();
    gaps.sort_by(f64::total_cmp);
    match gaps.get(gaps.len() / 2) {
        Some(g) if *g > 0.0 => *g,
        _ => d.last().copied().filter(|x| *x > 0.0).unwrap_or(1.0),
    }
}

const WAVES: [(&str, Rgb, Marker); 3] = [
    ("P", PALETTE[0], Marker::Circle),
    ("S", PALETTE[1], Marker::Square),
    ("R", PALETTE[2], Marker::Triangle),
];

fn wave_style(wave: &str) -> (Rgb, Marker) {
    WAVES
        .iter()
        .find(|w| w.0 == wave)
        .map_or((PALETTE[7], Marker::Circle), |w| (w.1, w.2))
}

/// The record section (module docs). `times` are the sample times (µs), `picks` and `fits`
/// the rows of `picks.csv` and `velocities.csv` when the run was analysed.
pub fn record_section(
    inputs: &RunInputs,
    times: &[f64],
    traces: &[SectionTrace],
    q: Quantity,
    norm: Normalisation,
    picks: Option<&[PickRow]>,
    fits: &[FitRow],
) -> Figure {
    let distances: Vec<f64> = traces.iter().map(|t| t.distance_mm).collect();
    let spacing = receiver_spacing(&distances);
    let half = TRACE_HALF_HEIGHT * spacing;
    let away: Vec<&SectionTrace> = traces.iter().filter(|t| t.distance_mm > 1e-9).collect();
    let common_peak = if away.is_empty() {
        traces.iter().map(|t| peak(&t.values)).fold(0.0, f64::max)
    } else {
        away.iter().map(|t| peak(&t.values)).fold(0.0, f64::max)
    };
    let cap = 2.0 * half;
    let mut clipped = Vec::new();
    let mut series = Vec::new();
    let (mut named_surface, mut named_buried) = (false, false);
    for t in traces {
        let p = peak(&t.values);
        let gain = match norm {
            Normalisation::PerTrace if p > 0.0 => half / p,
            Normalisation::Common if common_peak > 0.0 => half / common_peak,
            _ => 0.0,
        };
        let mut cut = false;
        let pts: Vec<(f64, f64)> = times
            .iter()
            .zip(&t.values)
            .map(|(&time, &u)| {
                let mut e = gain * u;
                if e.abs() > cap {
                    cut = true;
                    e = cap.copysign(e);
                }
                (time, t.distance_mm + e)
            })
            .collect();
        if cut {
            clipped.push(t.id.clone());
        }
        let named = if t.surface {
            &mut named_surface
        } else {
            &mut named_buried
        };
        let name = if *named {
            String::new()
        } else {
            *named = true;
            format!(
                "{} receivers ({})",
                if t.surface { "surface" } else { "buried" },
                q.symbol()
            )
        };
        series.push(Series::new(name, pts).color(if t.surface {
            SURFACE_TRACE
        } else {
            BURIED_TRACE
        }));
    }
    let mut n_picks = 0;
    if let Some(picks) = picks {
        for (wave, color, marker) in WAVES {
            let pts: Vec<(f64, f64)> = picks
                .iter()
                .filter(|p| p.wave == wave)
                .filter_map(|p| p.time_us.map(|t| (t, p.distance_mm)))
                .collect();
            if pts.is_empty() {
                continue;
            }
            n_picks += pts.len();
            series.push(
                Series::new(format!("{wave} picks"), pts)
                    .line(LineStyle::None)
                    .marker(marker)
                    .color(color),
            );
        }
        for f in fits {
            // A P fit over the surface group is the same line as P_surface: draw it once.
            if f.fit == "P_surface"
                && fits
                    .iter()
                    .any(|g| g.fit == "P" && g.receivers == f.receivers)
            {
                continue;
            }
            let wave = f.wave();
            let in_group = |p: &PickRow| match f.receivers.as_str() {
                "surface" => p.surface,
                "buried" => !p.surface,
                _ => true,
            };
            let r: Vec<f64> = picks
                .iter()
                .filter(|p| p.wave == wave && p.time_us.is_some() && in_group(p))
                .map(|p| p.distance_mm)
                .collect();
            let (r0, r1) = if r.is_empty() {
                minmax(&distances)
            } else {
                minmax(&r)
            };
            let line = |r: f64| (f.intercept_us + r / f.velocity_km_s, r);
            let speed = with_error(f.velocity_km_s, f.se_velocity_km_s);
            let (color, _) = wave_style(wave);
            series.push(
                Series::new(
                    format!("{wave} fit ({}): {speed} km/s", f.receivers),
                    vec![line(r0), line(r1)],
                )
                .line(if f.fit == "P_surface" {
                    LineStyle::Dotted
                } else {
                    LineStyle::Dashed
                })
                .color(color),
            );
        }
    }
    let (d0, d1) = minmax(&distances);
    // The frame holds every drawn excursion and at least half a spacing around the receivers.
    let drawn: Vec<f64> = series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.1))
        .collect();
    let (y0, y1) = minmax(&drawn);
    let y_range = (
        (d0 - 0.5 * spacing).min(y0 - 0.05 * spacing),
        (d1 + 0.5 * spacing).max(y1 + 0.05 * spacing),
    );
    let (t0, t1) = minmax(times);
    let t1 = if t1 > t0 { t1 } else { t0 + 1.0 };
    let scale_note = match norm {
        Normalisation::PerTrace => format!("each trace scaled to its peak |{}|", q.symbol()),
        Normalisation::Common => format!(
            "one scale: {} mm of distance = {} {} of {}",
            short(half),
            short(common_peak),
            q.unit(),
            q.symbol()
        ),
    };
    let clip_note = if clipped.is_empty() {
        String::new()
    } else {
        format!("; cut at ±{} mm: {}", short(cap), clipped.join(", "))
    };
    let picks_note = match picks {
        Some(_) if n_picks > 0 => "; picks and fitted moveout from the analysis",
        Some(_) => "; the analysis picked no arrival",
        None => "; no analysis (picks.csv) in this run",
    };
    let panel = LinePlot::new(
        format!("{scale_note}{clip_note}{picks_note}"),
        Axis::linear("Time (µs)").range(t0, t1),
        Axis::linear("Distance from the source (mm)").range(y_range.0, y_range.1),
    )
    .legend(LegendPosition::OutsideRight);
    let panel = series.into_iter().fold(panel, |p, s| p.series(s));
    Figure::new(format!(
        "Record section, {} — {}",
        q.symbol(),
        inputs.caption()
    ))
    .panel(panel)
}

fn minmax(v: &[f64]) -> (f64, f64) {
    let (a, b) = v
        .iter()
        .filter(|x| x.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(*x), b.max(*x))
        });
    if a.is_finite() {
        (a, b)
    } else {
        (0.0, 0.0)
    }
}

/// The spectra of `spectra.csv` up to 4 f; `distance_of` gives a receiver's distance (mm)
/// for the legend.
pub fn spectra_figure(
    inputs: &RunInputs,
    table: &SpectraTable,
    distance_of: &dyn Fn(&str) -> Option<f64>,
) -> Figure {
    let n = table.columns.len();
    let chosen: Vec<usize> = if n <= MAX_SPECTRA {
        (0..n).collect()
    } else {
        let mut v: Vec<usize> = (0..MAX_SPECTRA)
            .map(|k| (k * (n - 1) + (MAX_SPECTRA - 1) / 2) / (MAX_SPECTRA - 1))
            .collect();
        v.dedup();
        v
    };
    let f_top = table.freq_mhz.last().copied().unwrap_or(0.0);
    let fmax = (4.0 * inputs.frequency_mhz).min(f_top);
    let fmax = if fmax > 0.0 { fmax } else { 1.0 };
    let comp = table.columns.first().map(|c| c.1.as_str()).unwrap_or("uy");
    let symbol = match comp {
        "ux" => "u_x",
        "uy" => "u_y",
        "theta" => "θ",
        other => other,
    };
    let mut panel = LinePlot::new(
        if chosen.len() < n {
            format!(
                "{} of the {n} receivers, evenly spaced (all are in spectra.csv)",
                chosen.len()
            )
        } else {
            format!("all {n} receivers")
        },
        Axis::linear("Frequency (MHz)").range(0.0, fmax),
        Axis::linear(format!("Normalised amplitude of {symbol} (–)")).range(0.0, 1.05),
    )
    .ref_line(
        RefLine::vertical(inputs.frequency_mhz)
            .label(format!("source f = {} MHz", short(inputs.frequency_mhz))),
    )
    .legend(LegendPosition::OutsideRight);
    for &k in &chosen {
        let (id, _, amp) = &table.columns[k];
        let pts: Vec<(f64, f64)> = table
            .freq_mhz
            .iter()
            .copied()
            .zip(amp.iter().copied())
            .take_while(|(f, _)| *f <= fmax * (1.0 + 1e-12))
            .collect();
        let name = match distance_of(id) {
            Some(d) => format!("{id}, {} mm", short(d)),
            None => id.clone(),
        };
        panel = panel.series(Series::new(name, pts));
    }
    Figure::new(format!(
        "Amplitude spectra, {symbol} — {}",
        inputs.caption()
    ))
    .panel(panel)
}

/// The energy of `run.json` against time.
pub fn energy_figure(inputs: &RunInputs, samples: &[EnergySample]) -> Figure {
    type Get = fn(&EnergySample) -> f64;
    let parts: [(&str, Get, LineStyle, Marker); 4] = [
        ("total", |e| e.total, LineStyle::Solid, Marker::Circle),
        (
            "kinetic, translation",
            |e| e.kinetic_translation,
            LineStyle::Dashed,
            Marker::Square,
        ),
        (
            "kinetic, rotation",
            |e| e.kinetic_rotation,
            LineStyle::Dotted,
            Marker::Triangle,
        ),
        (
            "potential",
            |e| e.potential,
            LineStyle::Dashed,
            Marker::Circle,
        ),
    ];
    let every = samples.len().div_ceil(25).max(1);
    let mut panel = LinePlot::new(
        format!("the whole lattice, {} samples", samples.len()),
        Axis::linear("Time (µs)"),
        Axis::linear("Energy (kN·mm = J)"),
    );
    for (k, (name, get, line, marker)) in parts.into_iter().enumerate() {
        panel = panel.series(
            Series::new(name, samples.iter().map(|e| (e.t_us, get(e))).collect())
                .line(line)
                .marker(marker)
                .marker_every(every)
                .color(PALETTE[k]),
        );
    }
    Figure::new(format!("Energy — {}", inputs.caption())).panel(panel)
}

/// One snapshot: the component `q` at the nodes (mm) at `time_us`, with the colour limit of
/// Fig. 9 over the nodes farther than `exclude_mm` from `source` (the CLI passes one S
/// wavelength c_S/f, which the panel title names).
#[allow(clippy::too_many_arguments)]
pub fn snapshot_figure(
    inputs: &RunInputs,
    time_us: f64,
    x: Vec<f64>,
    y: Vec<f64>,
    values: Vec<f64>,
    q: Quantity,
    source: (f64, f64),
    exclude_mm: f64,
) -> Figure {
    let limit = robust_colour_limit(&x, &y, &[&values], source, exclude_mm);
    let field = FieldImage::new(
        format!(
            "colour scale ±{} {}: the 99th percentile of |{}| beyond {} mm (one S wavelength) of the source; larger values saturate",
            short(limit),
            q.unit(),
            q.symbol(),
            short(exclude_mm)
        ),
        q.label(),
        x,
        y,
        values,
    )
    .limit(limit);
    Figure::new(format!(
        "{} at t = {:.3} µs — {}",
        q.symbol(),
        time_us,
        inputs.caption()
    ))
    .panel(field)
}

/// Image size (px) of a snapshot figure of the nodes `x`, `y`: 1200 px wide, tall enough for
/// the field at equal scale plus the titles and the axis labels.
pub fn snapshot_size(x: &[f64], y: &[f64]) -> (u32, u32) {
    let (x0, x1) = minmax(x);
    let (y0, y1) = minmax(y);
    let aspect = if x1 > x0 { (y1 - y0) / (x1 - x0) } else { 1.0 };
    // About 900 px of the width go to the field; titles and labels take about 200 px.
    let h = (900.0 * aspect + 200.0).clamp(400.0, 1400.0);
    (1200, h.round() as u32)
}

#[cfg(test)]
mod tests;
