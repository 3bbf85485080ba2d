//! Validation of a [`Figure`] and its conversion to plot-space data ready to draw.
//!
//! Plot space: t = x on linear axes, t = log10(x) on log10 axes. Non-finite points are dropped
//! and break lines; lines are clipped to the axis rectangle (Liang–Barsky), markers outside it
//! are dropped. Automatic ranges span the finite data and the reference lines, padded by 5 %
//! of the span on each side (a constant value gets ±10 % of itself, ±1 for zero, ±0.5 decade on
//! a log axis).

use super::field::NodeIndex;
use super::model::{
    Axis, FieldImage, Figure, LegendPosition, LinePlot, LineStyle, Marker, Orientation, Panel, Rgb,
    Scale, PALETTE,
};
use super::PlotError;

/// A validated axis in plot space.
#[derive(Debug, Clone)]
pub(crate) struct PAxis {
    pub label: String,
    pub scale: Scale,
    pub lo: f64,
    pub hi: f64,
}

/// A validated series in plot space.
#[derive(Debug, Clone)]
pub(crate) struct PSeries {
    pub name: String,
    pub color: Rgb,
    pub line: LineStyle,
    pub marker: Option<Marker>,
    /// Clipped polylines.
    pub paths: Vec<Vec<(f64, f64)>>,
    /// Marker positions inside the axis rectangle.
    pub markers: Vec<(f64, f64)>,
    /// All finite points inside the rectangle (for legend placement).
    pub inside: Vec<(f64, f64)>,
}

/// A validated reference line in plot space.
#[derive(Debug, Clone)]
pub(crate) struct PRef {
    pub orientation: Orientation,
    pub t: f64,
    pub label: Option<String>,
}

#[derive(Debug, Clone)]
pub(crate) struct PLine {
    pub title: String,
    pub x: PAxis,
    pub y: PAxis,
    pub series: Vec<PSeries>,
    pub refs: Vec<PRef>,
    pub legend: LegendPosition,
    pub grid: bool,
}

pub(crate) struct PField {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub value_label: String,
    /// Finite values, one per indexed node.
    pub values: Vec<f64>,
    pub index: NodeIndex,
    pub limit: f64,
    /// Pixels farther than `cutoff` (mm) from every node show the background (see
    /// [`super::field`]).
    pub cutoff: f64,
    /// Data extent of the finite nodes (mm), padded by half the node spacing.
    pub x_range: (f64, f64),
    pub y_range: (f64, f64),
}

pub(crate) enum PPanel {
    Line(PLine),
    Field(PField),
}

pub(crate) struct PFigure {
    pub title: String,
    pub rows: usize,
    pub cols: usize,
    pub panels: Vec<PPanel>,
}

/// Validate the figure layout and every panel.
pub(crate) fn prepare(fig: &Figure) -> Result<PFigure, PlotError> {
    let n = fig.panels.len();
    if n == 0 {
        return Err(PlotError::NoPanels {
            figure: fig.title.clone(),
        });
    }
    if fig.rows == 0 || fig.rows > n {
        return Err(PlotError::BadRows {
            figure: fig.title.clone(),
            rows: fig.rows,
            panels: n,
        });
    }
    let cols = n.div_ceil(fig.rows);
    let mut panels = Vec::with_capacity(n);
    for (i, p) in fig.panels.iter().enumerate() {
        panels.push(match p {
            Panel::Line(lp) => PPanel::Line(prepare_line(i + 1, lp)?),
            Panel::Field(f) => PPanel::Field(prepare_field(i + 1, f)?),
        });
    }
    Ok(PFigure {
        title: fig.title.clone(),
        rows: fig.rows,
        cols,
        panels,
    })
}

fn to_t(scale: Scale, v: f64) -> f64 {
    match scale {
        Scale::Linear => v,
        Scale::Log10 => v.log10(),
    }
}

/// Padded automatic range in plot space from the min/max of finite plot-space values.
fn auto_range(scale: Scale, lo: f64, hi: f64) -> (f64, f64) {
    let span = hi - lo;
    if span > 0.0 {
        let pad = 0.05 * span;
        (lo - pad, hi + pad)
    } else {
        let pad = match scale {
            Scale::Log10 => 0.5,
            Scale::Linear if lo != 0.0 => 0.1 * lo.abs(),
            Scale::Linear => 1.0,
        };
        (lo - pad, hi + pad)
    }
}

/// Check a fixed range and return it in plot space.
fn fixed_range(
    panel: usize,
    title: &str,
    axis_name: &'static str,
    axis: &Axis,
    lo: f64,
    hi: f64,
) -> Result<(f64, f64), PlotError> {
    let bad = |reason| PlotError::BadRange {
        panel,
        title: title.to_string(),
        axis: axis_name,
        lo,
        hi,
        reason,
    };
    if !(lo.is_finite() && hi.is_finite()) {
        return Err(bad("both bounds must be finite"));
    }
    if lo >= hi {
        return Err(bad("the lower bound must be below the upper bound"));
    }
    if axis.scale == Scale::Log10 && lo <= 0.0 {
        return Err(bad("a log10 axis needs bounds > 0"));
    }
    let (a, b) = (to_t(axis.scale, lo), to_t(axis.scale, hi));
    if !(b - a).is_finite() || b - a <= 0.0 {
        return Err(bad("the span is not representable"));
    }
    Ok((a, b))
}

fn prepare_line(panel: usize, lp: &LinePlot) -> Result<PLine, PlotError> {
    let title = lp.title.as_str();
    if lp.series.is_empty() {
        return Err(PlotError::NoSeries {
            panel,
            title: title.to_string(),
        });
    }
    // Finite points of each series in plot space; log axes reject non-positive values.
    let mut finite: Vec<Vec<Option<(f64, f64)>>> = Vec::with_capacity(lp.series.len());
    for s in &lp.series {
        if s.points.is_empty() {
            return Err(PlotError::EmptySeries {
                panel,
                title: title.to_string(),
                series: s.name.clone(),
            });
        }
        let mut pts = Vec::with_capacity(s.points.len());
        let mut any = false;
        for (k, &(x, y)) in s.points.iter().enumerate() {
            if !(x.is_finite() && y.is_finite()) {
                pts.push(None);
                continue;
            }
            for (axis, name, v) in [(&lp.x, "x", x), (&lp.y, "y", y)] {
                if axis.scale == Scale::Log10 && v <= 0.0 {
                    return Err(PlotError::NonPositiveOnLog {
                        panel,
                        title: title.to_string(),
                        item: format!("series \"{}\"", s.name),
                        axis: name,
                        index: k,
                        value: v,
                    });
                }
            }
            any = true;
            pts.push(Some((to_t(lp.x.scale, x), to_t(lp.y.scale, y))));
        }
        if !any {
            return Err(PlotError::NoFinitePoints {
                panel,
                title: title.to_string(),
                series: s.name.clone(),
                count: s.points.len(),
            });
        }
        finite.push(pts);
    }
    // Reference lines.
    let mut refs = Vec::with_capacity(lp.ref_lines.len());
    for r in &lp.ref_lines {
        let (axis, name) = match r.orientation {
            Orientation::Vertical => (&lp.x, "x"),
            Orientation::Horizontal => (&lp.y, "y"),
        };
        let bad = |reason| PlotError::BadReference {
            panel,
            title: title.to_string(),
            axis: name,
            value: r.value,
            reason,
        };
        if !r.value.is_finite() {
            return Err(bad("the position must be finite"));
        }
        if axis.scale == Scale::Log10 && r.value <= 0.0 {
            return Err(bad("the axis is log10, so the position must be > 0"));
        }
        refs.push(PRef {
            orientation: r.orientation,
            t: to_t(axis.scale, r.value),
            label: r.label.clone(),
        });
    }
    // Ranges.
    let range_of = |axis: &Axis, name: &'static str, pick: fn(&(f64, f64)) -> f64, o| {
        if let Some((lo, hi)) = axis.range {
            return fixed_range(panel, title, name, axis, lo, hi);
        }
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        for p in finite.iter().flatten().flatten() {
            lo = lo.min(pick(p));
            hi = hi.max(pick(p));
        }
        for r in refs.iter().filter(|r| r.orientation == o) {
            lo = lo.min(r.t);
            hi = hi.max(r.t);
        }
        let (a, b) = auto_range(axis.scale, lo, hi);
        if !(b - a).is_finite() || b - a <= 0.0 {
            return Err(PlotError::BadRange {
                panel,
                title: title.to_string(),
                axis: name,
                lo,
                hi,
                reason: "the data span is too wide to draw (overflows); fix the range",
            });
        }
        Ok((a, b))
    };
    let (x0, x1) = range_of(&lp.x, "x", |p| p.0, Orientation::Vertical)?;
    let (y0, y1) = range_of(&lp.y, "y", |p| p.1, Orientation::Horizontal)?;
    let rect = Rect { x0, x1, y0, y1 };

    let series = lp
        .series
        .iter()
        .zip(&finite)
        .enumerate()
        .map(|(i, (s, pts))| {
            let every = s.marker_every.max(1);
            let markers = if s.marker.is_some() {
                pts.iter()
                    .enumerate()
                    .filter(|(k, _)| k % every == 0)
                    .filter_map(|(_, p)| p.filter(|p| rect.contains(*p)))
                    .collect()
            } else {
                Vec::new()
            };
            PSeries {
                name: s.name.clone(),
                color: s.color.unwrap_or(PALETTE[i % PALETTE.len()]),
                line: s.line,
                marker: s.marker,
                paths: if s.line == LineStyle::None {
                    Vec::new()
                } else {
                    clip_polyline(pts, &rect)
                },
                markers,
                inside: pts
                    .iter()
                    .flatten()
                    .copied()
                    .filter(|p| rect.contains(*p))
                    .collect(),
            }
        })
        .collect();
    refs.retain(|r| match r.orientation {
        Orientation::Vertical => r.t >= x0 && r.t <= x1,
        Orientation::Horizontal => r.t >= y0 && r.t <= y1,
    });
    Ok(PLine {
        title: title.to_string(),
        x: PAxis {
            label: lp.x.label.clone(),
            scale: lp.x.scale,
            lo: x0,
            hi: x1,
        },
        y: PAxis {
            label: lp.y.label.clone(),
            scale: lp.y.scale,
            lo: y0,
            hi: y1,
        },
        series,
        refs,
        legend: lp.legend,
        grid: lp.grid,
    })
}

/// The axis rectangle in plot space.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Rect {
    pub x0: f64,
    pub x1: f64,
    pub y0: f64,
    pub y1: f64,
}

impl Rect {
    fn contains(&self, p: (f64, f64)) -> bool {
        p.0 >= self.x0 && p.0 <= self.x1 && p.1 >= self.y0 && p.1 <= self.y1
    }
}

/// Liang–Barsky: the part of segment p→q inside `r`, or `None`. Ends inside are returned
/// unchanged (bit for bit), so consecutive visible segments join exactly.
pub(crate) fn clip_segment(
    p: (f64, f64),
    q: (f64, f64),
    r: &Rect,
) -> Option<((f64, f64), (f64, f64))> {
    let (dx, dy) = (q.0 - p.0, q.1 - p.1);
    let mut t0 = 0.0f64;
    let mut t1 = 1.0f64;
    for (den, num) in [
        (-dx, p.0 - r.x0),
        (dx, r.x1 - p.0),
        (-dy, p.1 - r.y0),
        (dy, r.y1 - p.1),
    ] {
        if den == 0.0 {
            if num < 0.0 {
                return None;
            }
        } else {
            let t = num / den;
            if den < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
        }
    }
    if t0.is_nan() || t1.is_nan() || t0 > t1 {
        return None;
    }
    let at = |t: f64| {
        if t == 0.0 {
            p
        } else if t == 1.0 {
            q
        } else {
            (p.0 + t * dx, p.1 + t * dy)
        }
    };
    let (a, b) = (at(t0), at(t1));
    if !(a.0.is_finite() && a.1.is_finite() && b.0.is_finite() && b.1.is_finite()) {
        return None;
    }
    Some((a, b))
}

/// Split a polyline at non-finite points and clip it to `r`.
pub(crate) fn clip_polyline(pts: &[Option<(f64, f64)>], r: &Rect) -> Vec<Vec<(f64, f64)>> {
    let mut out = Vec::new();
    let mut cur: Vec<(f64, f64)> = Vec::new();
    for w in pts.windows(2) {
        match (w[0], w[1]) {
            (Some(p), Some(q)) => match clip_segment(p, q, r) {
                Some((a, b)) => {
                    if cur.last() != Some(&a) {
                        if cur.len() >= 2 {
                            out.push(std::mem::take(&mut cur));
                        }
                        cur.clear();
                        cur.push(a);
                    }
                    cur.push(b);
                    if b != q {
                        out.push(std::mem::take(&mut cur));
                    }
                }
                None => {
                    if cur.len() >= 2 {
                        out.push(std::mem::take(&mut cur));
                    }
                    cur.clear();
                }
            },
            _ => {
                if cur.len() >= 2 {
                    out.push(std::mem::take(&mut cur));
                }
                cur.clear();
            }
        }
    }
    if cur.len() >= 2 {
        out.push(cur);
    }
    out
}

fn prepare_field(panel: usize, f: &FieldImage) -> Result<PField, PlotError> {
    let title = f.title.as_str();
    if f.x.len() != f.y.len() || f.x.len() != f.value.len() {
        return Err(PlotError::FieldLengthMismatch {
            panel,
            title: title.to_string(),
            x: f.x.len(),
            y: f.y.len(),
            value: f.value.len(),
        });
    }
    if f.x.is_empty() {
        return Err(PlotError::EmptyField {
            panel,
            title: title.to_string(),
        });
    }
    let mut xs = Vec::with_capacity(f.x.len());
    let mut ys = Vec::with_capacity(f.x.len());
    let mut vs = Vec::with_capacity(f.x.len());
    for ((x, y), v) in f.x.iter().zip(&f.y).zip(&f.value) {
        if x.is_finite() && y.is_finite() && v.is_finite() {
            xs.push(*x);
            ys.push(*y);
            vs.push(*v);
        }
    }
    if xs.is_empty() {
        return Err(PlotError::NoFiniteField {
            panel,
            title: title.to_string(),
            count: f.x.len(),
        });
    }
    let limit = match f.limit {
        Some(l) if l.is_finite() && l > 0.0 => l,
        Some(l) => {
            return Err(PlotError::BadLimit {
                panel,
                title: title.to_string(),
                limit: l,
            })
        }
        None => {
            let m = vs.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            // An all-zero field still gets a valid (arbitrary) scale.
            if m > 0.0 {
                m
            } else {
                1.0
            }
        }
    };
    let (x0, x1) = minmax(&xs);
    let (y0, y1) = minmax(&ys);
    let index = NodeIndex::new(xs, ys);
    let ext = (x1 - x0).max(y1 - y0);
    let spacing = index
        .typical_spacing()
        .unwrap_or(if ext > 0.0 { ext } else { 1.0 });
    let cutoff = 0.75 * spacing;
    // Half a spacing of margin: the frame cuts straight through the scalloped fringe that the
    // cutoff leaves outside the outer rows (every point within a/2 of a row is covered).
    let margin = 0.5 * spacing;
    let x_range = (x0 - margin, x1 + margin);
    let y_range = (y0 - margin, y1 + margin);
    let ok = |r: (f64, f64)| (r.1 - r.0).is_finite() && r.1 > r.0;
    if !ok(x_range) || !ok(y_range) {
        return Err(PlotError::BadRange {
            panel,
            title: title.to_string(),
            axis: if ok(x_range) { "y" } else { "x" },
            lo: if ok(x_range) { y0 } else { x0 },
            hi: if ok(x_range) { y1 } else { x1 },
            reason: "the node coordinates span too wide a range to draw (overflows)",
        });
    }
    Ok(PField {
        title: title.to_string(),
        x_label: f.x_label.clone(),
        y_label: f.y_label.clone(),
        value_label: f.value_label.clone(),
        values: vs,
        index,
        limit,
        cutoff,
        x_range,
        y_range,
    })
}

fn minmax(v: &[f64]) -> (f64, f64) {
    v.iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(*x), b.max(*x))
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    const R: Rect = Rect {
        x0: 0.0,
        x1: 1.0,
        y0: 0.0,
        y1: 1.0,
    };

    #[test]
    fn clip_segment_cases() {
        // Inside: unchanged. Crossing x = 1 at y = 0.5 exactly (slope 1/2 from (0, 0)... ).
        assert_eq!(
            clip_segment((0.2, 0.2), (0.8, 0.4), &R),
            Some(((0.2, 0.2), (0.8, 0.4)))
        );
        assert_eq!(
            clip_segment((0.0, 0.25), (2.0, 0.75), &R),
            Some(((0.0, 0.25), (1.0, 0.5)))
        );
        // Entirely outside, and parallel outside.
        assert_eq!(clip_segment((2.0, 2.0), (3.0, 0.5), &R), None);
        assert_eq!(clip_segment((-1.0, 2.0), (3.0, 2.0), &R), None);
        // Through the whole box along the diagonal.
        assert_eq!(
            clip_segment((-1.0, -1.0), (2.0, 2.0), &R),
            Some(((0.0, 0.0), (1.0, 1.0)))
        );
    }

    #[test]
    fn clip_polyline_splits_at_gaps_and_exits() {
        let p = |x: f64, y: f64| Some((x, y));
        // In, out (exit at x = 1), back in, NaN gap, in.
        let pts = vec![
            p(0.1, 0.5),
            p(0.5, 0.5),
            p(1.5, 0.5),
            p(0.5, 0.6),
            None,
            p(0.2, 0.2),
            p(0.3, 0.3),
        ];
        let paths = clip_polyline(&pts, &R);
        assert_eq!(
            paths,
            vec![
                vec![(0.1, 0.5), (0.5, 0.5), (1.0, 0.5)],
                vec![(1.0, 0.55), (0.5, 0.6)],
                vec![(0.2, 0.2), (0.3, 0.3)],
            ]
        );
    }

    #[test]
    fn auto_range_pads_five_percent() {
        assert_eq!(auto_range(Scale::Linear, 0.0, 10.0), (-0.5, 10.5));
        assert_eq!(auto_range(Scale::Linear, 2.0, 2.0), (1.8, 2.2));
        assert_eq!(auto_range(Scale::Linear, 0.0, 0.0), (-1.0, 1.0));
        assert_eq!(auto_range(Scale::Log10, 1.0, 1.0), (0.5, 1.5));
    }
}
