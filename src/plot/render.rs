//! Drawing a prepared figure on any plotters backend.
//!
//! The layout is computed here in pixels (plotters supplies the backends, text, lines,
//! markers and bitmaps): the figure title (wrapped to the width) over a grid of equal cells;
//! in each cell the panel title, the frame, outward ticks with labels kept inside the cell,
//! axis labels (the y label rotated), grid lines, reference lines, curves clipped to the frame
//! and a legend box. Field panels keep 1 mm = the same number of pixels on both axes and carry
//! a colour bar. Font sizes scale with √(width·height / (1200·800)) clamped to [0.7, 3].
//!
//! Dense curves are reduced per pixel column to first/min/max/last points (M4 decimation),
//! which leaves the drawn line unchanged at pixel level and keeps SVG files small.

use plotters::coord::Shift;
use plotters::element::{
    BitMapElement, Circle, DashedPathElement, PathElement, Polygon, Rectangle,
};
use plotters::prelude::{DrawingArea, DrawingBackend, IntoFont, RGBColor, ShapeStyle, TextStyle};
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{Color, FontTransform};

use super::field::rasterize;
use super::font::FAMILY;
use super::model::{LegendPosition, LineStyle, Marker, Orientation, Rgb, Scale};
use super::prepare::{PAxis, PField, PFigure, PLine, PPanel, PSeries};
use super::text;
use super::ticks::{linear_ticks, log_ticks, Ticks};
use super::PlotError;

/// Smallest panel cell accepted (px).
pub(crate) const MIN_PANEL: (u32, u32) = (160, 120);

/// Fill colour of the stand-in rectangle that SVG output replaces by an embedded PNG.
pub(crate) const PLACEHOLDER: Rgb = Rgb(0x01, 0x02, 0x03);

/// The output being drawn: decides how text and field rasters reach the backend.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Target {
    /// Bitmap: glyphs rasterised by [`super::text`], field pixels copied in.
    Bitmap,
    /// SVG: text elements; a [`PLACEHOLDER`] rectangle per field, whose pixels are handed
    /// back for embedding.
    Svg,
}

/// A raster to embed at pixel rectangle (x, y, w, h) of the SVG.
pub(crate) struct PendingImage {
    pub x: i32,
    pub y: i32,
    pub w: u32,
    pub h: u32,
    pub rgb: Vec<u8>,
}

// Font sizes (px at scale 1).
const TITLE_FIG: f64 = 26.0;
const TITLE_PANEL: f64 = 20.0;
const LABEL: f64 = 18.0;
const TICK: f64 = 16.0;
const LEGEND: f64 = 15.0;
const NOTE: f64 = 13.0;
/// Gap between the frame and an outside legend (px at scale 1).
const LEGEND_GAP: f64 = 12.0;

const BLACK: RGBColor = RGBColor(0, 0, 0);
const GRID_MAJOR: RGBColor = RGBColor(0xd4, 0xd4, 0xd4);
const GRID_MINOR: RGBColor = RGBColor(0xee, 0xee, 0xee);
const REF_GREY: RGBColor = RGBColor(0x55, 0x55, 0x55);
const LEGEND_EDGE: RGBColor = RGBColor(0x99, 0x99, 0x99);
const WHITE: RGBColor = RGBColor(0xff, 0xff, 0xff);

fn de<E: std::fmt::Display>(e: E) -> PlotError {
    PlotError::Drawing(e.to_string())
}

fn rgb(c: Rgb) -> RGBColor {
    RGBColor(c.0, c.1, c.2)
}

/// A pixel rectangle [x0, x1) × [y0, y1).
#[derive(Debug, Clone, Copy)]
struct PxRect {
    x0: i32,
    y0: i32,
    x1: i32,
    y1: i32,
}

/// Linear map from plot space to pixels.
#[derive(Debug, Clone, Copy)]
struct Map {
    t0: f64,
    t1: f64,
    p0: f64,
    p1: f64,
}

impl Map {
    fn px(&self, t: f64) -> f64 {
        self.p0 + (t - self.t0) / (self.t1 - self.t0) * (self.p1 - self.p0)
    }
    fn pxi(&self, t: f64) -> i32 {
        // Inputs are clipped to [t0, t1], so this stays on the canvas.
        self.px(t).round() as i32
    }
}

struct Ctx<'a, DB: DrawingBackend> {
    root: &'a DrawingArea<DB, Shift>,
    /// Font and line scale.
    s: f64,
    mode: Target,
    images: Vec<PendingImage>,
}

/// Draw the whole figure; returns the rasters to embed when `mode` is `Target::Svg`.
pub(crate) fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    fig: &PFigure,
    width: u32,
    height: u32,
    mode: Target,
) -> Result<Vec<PendingImage>, PlotError> {
    let s = ((width as f64 * height as f64) / (1200.0 * 800.0))
        .sqrt()
        .clamp(0.7, 3.0);
    let mut cx = Ctx {
        root,
        s,
        mode,
        images: Vec::new(),
    };
    root.fill(&WHITE).map_err(de)?;
    let (w, h) = (width as i32, height as i32);
    // Figure title.
    let mut top = cx.sz(8.0);
    if !fig.title.trim().is_empty() {
        let max_w = w - cx.sz(24.0);
        let (size, lines) = cx.fit_text(&fig.title, cx.s * TITLE_FIG, 0.7, max_w, 3);
        let line_h = (size * 1.2).round() as i32;
        for (k, line) in lines.iter().enumerate() {
            cx.text(
                line,
                size,
                (w / 2, top + k as i32 * line_h),
                HPos::Center,
                VPos::Top,
                BLACK,
            )?;
        }
        top += lines.len() as i32 * line_h + cx.sz(6.0);
    }
    let (rows, cols) = (fig.rows as i32, fig.cols as i32);
    let cell_w = w / cols;
    let cell_h = (h - top) / rows;
    if cell_w < MIN_PANEL.0 as i32 || cell_h < MIN_PANEL.1 as i32 {
        return Err(PlotError::PanelTooSmall {
            figure: fig.title.clone(),
            rows: fig.rows,
            cols: fig.cols,
            panel_width: cell_w.max(0) as u32,
            panel_height: cell_h.max(0) as u32,
            min_width: MIN_PANEL.0,
            min_height: MIN_PANEL.1,
        });
    }
    for (i, p) in fig.panels.iter().enumerate() {
        let (r, c) = ((i as i32) / cols, (i as i32) % cols);
        let rect = PxRect {
            x0: c * cell_w,
            y0: top + r * cell_h,
            x1: (c + 1) * cell_w,
            y1: top + (r + 1) * cell_h,
        };
        match p {
            PPanel::Line(l) => cx.line_panel(l, rect)?,
            PPanel::Field(f) => cx.field_panel(f, rect)?,
        }
    }
    root.present().map_err(de)?;
    Ok(cx.images)
}

/// Ticks of an axis, dropping any that rounding put outside its range.
fn axis_ticks(a: &PAxis, target: usize) -> Ticks {
    let mut t = match a.scale {
        Scale::Linear => linear_ticks(a.lo, a.hi, target),
        Scale::Log10 => log_ticks(a.lo, a.hi, target),
    };
    let span = a.hi - a.lo;
    let keep = |v: &f64| *v >= a.lo - 1e-9 * span && *v <= a.hi + 1e-9 * span;
    let (major, labels): (Vec<f64>, Vec<String>) = t
        .major
        .iter()
        .copied()
        .zip(t.labels.iter().cloned())
        .filter(|(v, _)| keep(v))
        .unzip();
    t.major = major;
    t.labels = labels;
    t.minor.retain(|v| keep(v));
    t
}

/// Reduce each run of points in one pixel column to its first, lowest, highest and last point.
fn decimate(pts: &[(i32, i32)]) -> Vec<(i32, i32)> {
    let mut out: Vec<(i32, i32)> = Vec::with_capacity(pts.len().min(4096));
    let mut i = 0;
    while i < pts.len() {
        let x = pts[i].0;
        let mut j = i;
        let (mut imin, mut imax) = (i, i);
        while j < pts.len() && pts[j].0 == x {
            if pts[j].1 < pts[imin].1 {
                imin = j;
            }
            if pts[j].1 > pts[imax].1 {
                imax = j;
            }
            j += 1;
        }
        let mut keep = [i, imin, imax, j - 1];
        keep.sort_unstable();
        for (n, &k) in keep.iter().enumerate() {
            if n > 0 && keep[n - 1] == k {
                continue;
            }
            if out.last() != Some(&pts[k]) {
                out.push(pts[k]);
            }
        }
        i = j;
    }
    out
}

impl<DB: DrawingBackend> Ctx<'_, DB> {
    /// A length scaled with the figure, in whole pixels (at least 1).
    fn sz(&self, v: f64) -> i32 {
        ((v * self.s).round() as i32).max(1)
    }

    fn style(&self, size: f64) -> TextStyle<'static> {
        TextStyle::from((FAMILY, size).into_font())
    }

    fn text_w(&self, text: &str, size: f64) -> i32 {
        text::measure(text, size).ceil() as i32
    }

    fn text_h(&self, size: f64) -> i32 {
        size.ceil() as i32
    }

    #[allow(clippy::too_many_arguments)]
    fn text_styled(
        &self,
        text: &str,
        size: f64,
        pos: (i32, i32),
        h: HPos,
        v: VPos,
        color: RGBColor,
        rotate: bool,
    ) -> Result<(), PlotError> {
        if text.is_empty() {
            return Ok(());
        }
        if self.mode == Target::Bitmap {
            // Bitmap: our own glyph rasteriser (see `text`), blended by the backend.
            let mut result = Ok(());
            text::raster(text, size, pos, h, v, rotate, |x, y, cov| {
                if result.is_ok() && cov > 0.0 {
                    result = self
                        .root
                        .draw_pixel((x, y), &color.mix(cov.min(1.0) as f64));
                }
            });
            return result.map_err(de);
        }
        let mut st = self.style(size).color(&color).pos(Pos::new(h, v));
        if rotate {
            st = st.transform(FontTransform::Rotate270);
        }
        self.root.draw_text(text, &st, pos).map_err(de)
    }

    fn text(
        &self,
        text: &str,
        size: f64,
        pos: (i32, i32),
        h: HPos,
        v: VPos,
        color: RGBColor,
    ) -> Result<(), PlotError> {
        self.text_styled(text, size, pos, h, v, color, false)
    }

    /// Shrink `text` from `size` down to `min_frac`·size to fit `max_w` px; wrap words at the
    /// smallest size if still too wide (at most `max_lines` lines, the last one takes the rest).
    fn fit_text(
        &self,
        text: &str,
        size: f64,
        min_frac: f64,
        max_w: i32,
        max_lines: usize,
    ) -> (f64, Vec<String>) {
        let text = text.trim();
        let mut sz = size;
        while sz > size * min_frac {
            if self.text_w(text, sz) <= max_w {
                return (sz, vec![text.to_string()]);
            }
            sz *= 0.94;
        }
        let sz = size * min_frac;
        let mut lines: Vec<String> = Vec::new();
        let mut cur = String::new();
        for word in text.split_whitespace() {
            let cand = if cur.is_empty() {
                word.to_string()
            } else {
                format!("{cur} {word}")
            };
            if cur.is_empty() || self.text_w(&cand, sz) <= max_w || lines.len() + 1 >= max_lines {
                cur = cand;
            } else {
                lines.push(std::mem::take(&mut cur));
                cur = word.to_string();
            }
        }
        if !cur.is_empty() {
            lines.push(cur);
        }
        (sz, lines)
    }

    /// Lay out a panel title for cell `r`: (font size, lines, height in px incl. gap below).
    fn title_layout(&self, title: &str, r: PxRect) -> (f64, Vec<String>, i32) {
        if title.trim().is_empty() {
            return (0.0, Vec::new(), 0);
        }
        let (size, lines) = self.fit_text(
            title,
            self.s * TITLE_PANEL,
            0.75,
            r.x1 - r.x0 - self.sz(16.0),
            2,
        );
        let lh = (size * 1.2).round() as i32;
        let height = lines.len() as i32 * lh + self.sz(4.0);
        (size, lines, height)
    }

    /// Draw a laid-out panel title centred over `r` from `y` down.
    fn draw_title(
        &self,
        layout: &(f64, Vec<String>, i32),
        r: PxRect,
        y: i32,
    ) -> Result<(), PlotError> {
        let (size, lines, _) = layout;
        let lh = (size * 1.2).round() as i32;
        for (k, l) in lines.iter().enumerate() {
            self.text(
                l,
                *size,
                ((r.x0 + r.x1) / 2, y + k as i32 * lh),
                HPos::Center,
                VPos::Top,
                BLACK,
            )?;
        }
        Ok(())
    }

    /// Draw a panel title at the top of `r`; returns the y below it.
    fn panel_title(&self, title: &str, r: PxRect) -> Result<i32, PlotError> {
        let y = r.y0 + self.sz(6.0);
        let layout = self.title_layout(title, r);
        self.draw_title(&layout, r, y)?;
        Ok(y + layout.2)
    }

    fn line(&self, pts: Vec<(i32, i32)>, color: RGBColor, width: u32) -> Result<(), PlotError> {
        let st = ShapeStyle {
            color: color.to_rgba(),
            filled: false,
            stroke_width: width,
        };
        self.root.draw(&PathElement::new(pts, st)).map_err(de)
    }

    fn styled_path(
        &self,
        pts: Vec<(i32, i32)>,
        style: LineStyle,
        color: RGBColor,
        width: u32,
    ) -> Result<(), PlotError> {
        let st = ShapeStyle {
            color: color.to_rgba(),
            filled: false,
            stroke_width: width,
        };
        match style {
            LineStyle::Solid => self.root.draw(&PathElement::new(pts, st)).map_err(de),
            LineStyle::Dashed => self
                .root
                .draw(&DashedPathElement::new(pts, self.sz(9.0), self.sz(5.0), st))
                .map_err(de),
            LineStyle::Dotted => self
                .root
                .draw(&DashedPathElement::new(pts, self.sz(2.0), self.sz(4.0), st))
                .map_err(de),
            LineStyle::None => Ok(()),
        }
    }

    fn marker(&self, m: Marker, (x, y): (i32, i32), color: RGBColor) -> Result<(), PlotError> {
        let r = self.sz(4.5);
        let st = color.filled();
        match m {
            Marker::Circle => self.root.draw(&Circle::new((x, y), r, st)).map_err(de),
            Marker::Square => {
                let q = (r as f64 * 0.9).round() as i32;
                self.root
                    .draw(&Rectangle::new([(x - q, y - q), (x + q, y + q)], st))
                    .map_err(de)
            }
            Marker::Triangle => {
                let rf = r as f64 * 1.2;
                let pts = vec![
                    (x, y - rf.round() as i32),
                    (
                        x - (rf * 0.866).round() as i32,
                        y + (rf * 0.5).round() as i32,
                    ),
                    (
                        x + (rf * 0.866).round() as i32,
                        y + (rf * 0.5).round() as i32,
                    ),
                ];
                self.root.draw(&Polygon::new(pts, st)).map_err(de)
            }
        }
    }

    fn frame(&self, r: PxRect) -> Result<(), PlotError> {
        self.root
            .draw(&Rectangle::new(
                [(r.x0, r.y0), (r.x1, r.y1)],
                BLACK.stroke_width(1),
            ))
            .map_err(de)
    }

    /// Ticks and labels on the bottom (x) and left (y) of `plot`; labels are kept inside `cell`.
    #[allow(clippy::too_many_arguments)]
    fn axes(
        &self,
        plot: PxRect,
        cell: PxRect,
        xt: &Ticks,
        yt: &Ticks,
        xm: Map,
        ym: Map,
        minor_ticks: (bool, bool),
    ) -> Result<(), PlotError> {
        let tl = self.sz(6.0);
        let tick = self.s * TICK;
        let th = self.text_h(tick);
        for (t, lab) in xt.major.iter().zip(&xt.labels) {
            let x = xm.pxi(*t);
            self.line(vec![(x, plot.y1), (x, plot.y1 + tl)], BLACK, 1)?;
            let w = self.text_w(lab, tick);
            let lo = cell.x0 + w / 2 + 2;
            let hi = cell.x1 - w / 2 - 2;
            let lx = if lo <= hi { x.clamp(lo, hi) } else { x };
            self.text(
                lab,
                tick,
                (lx, plot.y1 + tl + self.sz(3.0)),
                HPos::Center,
                VPos::Top,
                BLACK,
            )?;
        }
        for (t, lab) in yt.major.iter().zip(&yt.labels) {
            let y = ym.pxi(*t);
            self.line(vec![(plot.x0 - tl, y), (plot.x0, y)], BLACK, 1)?;
            let lo = cell.y0 + th / 2 + 1;
            let hi = cell.y1 - th / 2 - 1;
            let ly = if lo <= hi { y.clamp(lo, hi) } else { y };
            self.text(
                lab,
                tick,
                (plot.x0 - tl - self.sz(4.0), ly),
                HPos::Right,
                VPos::Center,
                BLACK,
            )?;
        }
        if minor_ticks.0 {
            for t in &xt.minor {
                let x = xm.pxi(*t);
                self.line(vec![(x, plot.y1), (x, plot.y1 + tl / 2)], BLACK, 1)?;
            }
        }
        if minor_ticks.1 {
            for t in &yt.minor {
                let y = ym.pxi(*t);
                self.line(vec![(plot.x0 - tl / 2, y), (plot.x0, y)], BLACK, 1)?;
            }
        }
        Ok(())
    }

    /// Choose tick counts so that labels do not collide: y from the height, x from the widths.
    fn choose_x_ticks(&self, len: i32, make: &dyn Fn(usize) -> Ticks) -> Ticks {
        let tick = self.s * TICK;
        let th = self.text_h(tick).max(1);
        let mut target = ((len / (6 * th)).clamp(2, 10)) as usize;
        loop {
            let t = make(target);
            let maxw = t
                .labels
                .iter()
                .map(|l| self.text_w(l, tick))
                .max()
                .unwrap_or(0);
            let need = (maxw + 2 * th) * t.major.len() as i32;
            if need <= len || target <= 2 {
                return t;
            }
            target -= 1;
        }
    }

    fn choose_y_ticks(&self, len: i32, make: &dyn Fn(usize) -> Ticks) -> Ticks {
        let th = self.text_h(self.s * TICK).max(1);
        make(((len as f64 / (2.6 * th as f64)) as usize).clamp(2, 10))
    }

    fn max_label_w(&self, t: &Ticks) -> i32 {
        t.labels
            .iter()
            .map(|l| self.text_w(l, self.s * TICK))
            .max()
            .unwrap_or(0)
    }

    /// Fit an axis label to `len` px by shrinking it (down to half size).
    fn axis_label_size(&self, text: &str, len: i32) -> f64 {
        let mut size = self.s * LABEL;
        while size > self.s * LABEL * 0.5 && self.text_w(text, size) > len {
            size *= 0.94;
        }
        size
    }

    fn line_panel(&mut self, p: &PLine, cell: PxRect) -> Result<(), PlotError> {
        let pad = self.sz(6.0);
        let tl = self.sz(6.0);
        let th = self.text_h(self.s * TICK);
        let lh = self.text_h(self.s * LABEL);
        let title_bottom = self.panel_title(&p.title, cell)?;
        let top = title_bottom + th / 2 + self.sz(2.0);
        let bottom = cell.y1 - pad - lh - self.sz(6.0) - th - self.sz(3.0) - tl;
        let ylen = (bottom - top).max(8);
        let yt = self.choose_y_ticks(ylen, &|n| axis_ticks(&p.y, n));
        let wy = self.max_label_w(&yt);
        let left = cell.x0 + pad + lh + self.sz(8.0) + wy + self.sz(4.0) + tl;
        let mut right = cell.x1 - pad - self.sz(12.0);
        if p.legend == LegendPosition::OutsideRight {
            let (bw, _) = self.legend_box(&p.series);
            if bw > 0 {
                right = cell.x1 - pad - bw - self.sz(LEGEND_GAP);
            }
        }
        let xlen = (right - left).max(8);
        let xt = self.choose_x_ticks(xlen, &|n| axis_ticks(&p.x, n));
        let plot = PxRect {
            x0: left,
            y0: top,
            x1: left + xlen,
            y1: top + ylen,
        };
        let xm = Map {
            t0: p.x.lo,
            t1: p.x.hi,
            p0: plot.x0 as f64,
            p1: plot.x1 as f64,
        };
        let ym = Map {
            t0: p.y.lo,
            t1: p.y.hi,
            p0: plot.y1 as f64,
            p1: plot.y0 as f64,
        };
        // Grid.
        if p.grid {
            for (ticks, minor, color) in [(&xt, true, GRID_MINOR), (&xt, false, GRID_MAJOR)] {
                let list = if minor { &ticks.minor } else { &ticks.major };
                for t in list {
                    let x = xm.pxi(*t);
                    self.line(vec![(x, plot.y0), (x, plot.y1)], color, 1)?;
                }
            }
            for (ticks, minor, color) in [(&yt, true, GRID_MINOR), (&yt, false, GRID_MAJOR)] {
                let list = if minor { &ticks.minor } else { &ticks.major };
                for t in list {
                    let y = ym.pxi(*t);
                    self.line(vec![(plot.x0, y), (plot.x1, y)], color, 1)?;
                }
            }
        }
        // Reference lines.
        let note = self.s * NOTE;
        for r in &p.refs {
            let w = self.sz(1.5) as u32;
            match r.orientation {
                Orientation::Vertical => {
                    let x = xm.pxi(r.t);
                    self.styled_path(
                        vec![(x, plot.y0), (x, plot.y1)],
                        LineStyle::Dashed,
                        REF_GREY,
                        w,
                    )?;
                    if let Some(l) = &r.label {
                        let tw = self.text_w(l, note);
                        let (hp, lx) = if x + tw + self.sz(8.0) < plot.x1 {
                            (HPos::Left, x + self.sz(4.0))
                        } else {
                            (HPos::Right, x - self.sz(4.0))
                        };
                        self.text(
                            l,
                            note,
                            (lx, plot.y0 + self.sz(4.0)),
                            hp,
                            VPos::Top,
                            REF_GREY,
                        )?;
                    }
                }
                Orientation::Horizontal => {
                    let y = ym.pxi(r.t);
                    self.styled_path(
                        vec![(plot.x0, y), (plot.x1, y)],
                        LineStyle::Dashed,
                        REF_GREY,
                        w,
                    )?;
                    if let Some(l) = &r.label {
                        let (vp, ly) = if y - self.text_h(note) - self.sz(6.0) > plot.y0 {
                            (VPos::Bottom, y - self.sz(3.0))
                        } else {
                            (VPos::Top, y + self.sz(3.0))
                        };
                        self.text(
                            l,
                            note,
                            (plot.x1 - self.sz(4.0), ly),
                            HPos::Right,
                            vp,
                            REF_GREY,
                        )?;
                    }
                }
            }
        }
        // Curves.
        let lw = self.sz(2.0) as u32;
        let mut drawn: Vec<Vec<(i32, i32)>> = Vec::new();
        for s in &p.series {
            let color = rgb(s.color);
            for path in &s.paths {
                let px: Vec<(i32, i32)> =
                    path.iter().map(|&(x, y)| (xm.pxi(x), ym.pxi(y))).collect();
                let px = decimate(&px);
                drawn.push(px.clone());
                self.styled_path(px, s.line, color, lw)?;
            }
            if let Some(m) = s.marker {
                let mut pts: Vec<(i32, i32)> = s
                    .markers
                    .iter()
                    .map(|&(x, y)| (xm.pxi(x), ym.pxi(y)))
                    .collect();
                pts.dedup();
                for &q in &pts {
                    self.marker(m, q, color)?;
                }
                drawn.push(pts);
            }
            let inside: Vec<(i32, i32)> = s
                .inside
                .iter()
                .map(|&(x, y)| (xm.pxi(x), ym.pxi(y)))
                .collect();
            drawn.push(inside);
        }
        self.frame(plot)?;
        self.axes(
            plot,
            cell,
            &xt,
            &yt,
            xm,
            ym,
            (p.x.scale == Scale::Log10, p.y.scale == Scale::Log10),
        )?;
        // Axis labels.
        let xs = self.axis_label_size(&p.x.label, cell.x1 - cell.x0 - 2 * pad);
        self.text(
            &p.x.label,
            xs,
            ((plot.x0 + plot.x1) / 2, cell.y1 - pad),
            HPos::Center,
            VPos::Bottom,
            BLACK,
        )?;
        let ys = self.axis_label_size(&p.y.label, cell.y1 - title_bottom - pad);
        self.text_styled(
            &p.y.label,
            ys,
            (cell.x0 + pad + lh / 2, (plot.y0 + plot.y1) / 2),
            HPos::Center,
            VPos::Center,
            BLACK,
            true,
        )?;
        self.legend(&p.series, p.legend, plot, &drawn)?;
        Ok(())
    }

    /// Width and height (px) of the legend box of `series` (0 × 0 when no series is named).
    fn legend_box(&self, series: &[PSeries]) -> (i32, i32) {
        let entries: Vec<&PSeries> = series.iter().filter(|s| !s.name.is_empty()).collect();
        if entries.is_empty() {
            return (0, 0);
        }
        let size = self.s * LEGEND;
        let pad = self.sz(7.0);
        let row = (size * 1.35).round() as i32;
        let tw = entries
            .iter()
            .map(|s| self.text_w(&s.name, size))
            .max()
            .unwrap_or(0);
        (
            pad + self.sz(34.0) + self.sz(7.0) + tw + pad,
            entries.len() as i32 * row + pad,
        )
    }

    fn legend(
        &self,
        series: &[PSeries],
        pos: LegendPosition,
        plot: PxRect,
        drawn: &[Vec<(i32, i32)>],
    ) -> Result<(), PlotError> {
        let entries: Vec<&PSeries> = series.iter().filter(|s| !s.name.is_empty()).collect();
        if entries.is_empty() || pos == LegendPosition::Hidden {
            return Ok(());
        }
        let size = self.s * LEGEND;
        let pad = self.sz(7.0);
        let glyph = self.sz(34.0);
        let row = (size * 1.35).round() as i32;
        let (bw, bh) = self.legend_box(series);
        let inset = self.sz(8.0);
        let corner = |p: LegendPosition| -> (i32, i32) {
            match p {
                LegendPosition::UpperLeft => (plot.x0 + inset, plot.y0 + inset),
                LegendPosition::LowerLeft => (plot.x0 + inset, plot.y1 - inset - bh),
                LegendPosition::LowerRight => (plot.x1 - inset - bw, plot.y1 - inset - bh),
                LegendPosition::OutsideRight => (plot.x1 + self.sz(LEGEND_GAP), plot.y0),
                _ => (plot.x1 - inset - bw, plot.y0 + inset),
            }
        };
        let chosen = if pos == LegendPosition::Auto {
            // Fewest curve samples (every ≤ 4 px along each drawn path) under the box.
            let order = [
                LegendPosition::UpperRight,
                LegendPosition::UpperLeft,
                LegendPosition::LowerRight,
                LegendPosition::LowerLeft,
            ];
            let mut best = (usize::MAX, LegendPosition::UpperRight);
            for c in order {
                let (bx, by) = corner(c);
                let hit = |x: f64, y: f64| {
                    x >= (bx - 3) as f64
                        && x <= (bx + bw + 3) as f64
                        && y >= (by - 3) as f64
                        && y <= (by + bh + 3) as f64
                };
                let mut count = 0usize;
                for path in drawn {
                    for (k, &(x, y)) in path.iter().enumerate() {
                        if hit(x as f64, y as f64) {
                            count += 1;
                        }
                        if let Some(&(x2, y2)) = path.get(k + 1) {
                            let d = ((x2 - x) as f64).hypot((y2 - y) as f64);
                            let n = (d / 4.0) as usize;
                            for m in 1..n.min(10_000) {
                                let f = m as f64 / n as f64;
                                if hit(
                                    x as f64 + f * (x2 - x) as f64,
                                    y as f64 + f * (y2 - y) as f64,
                                ) {
                                    count += 1;
                                }
                            }
                        }
                    }
                }
                if count < best.0 {
                    best = (count, c);
                }
            }
            best.1
        } else {
            pos
        };
        let (bx, by) = corner(chosen);
        self.root
            .draw(&Rectangle::new(
                [(bx, by), (bx + bw, by + bh)],
                WHITE.filled(),
            ))
            .map_err(de)?;
        self.root
            .draw(&Rectangle::new(
                [(bx, by), (bx + bw, by + bh)],
                LEGEND_EDGE.stroke_width(1),
            ))
            .map_err(de)?;
        let lw = self.sz(2.0) as u32;
        for (k, s) in entries.iter().enumerate() {
            let yc = by + pad / 2 + k as i32 * row + row / 2;
            let gx0 = bx + pad;
            let gx1 = gx0 + glyph;
            let color = rgb(s.color);
            self.styled_path(vec![(gx0, yc), (gx1, yc)], s.line, color, lw)?;
            if let Some(m) = s.marker {
                self.marker(m, ((gx0 + gx1) / 2, yc), color)?;
            }
            self.text(
                &s.name,
                size,
                (gx1 + self.sz(7.0), yc),
                HPos::Left,
                VPos::Center,
                BLACK,
            )?;
        }
        Ok(())
    }

    fn field_panel(&mut self, f: &PField, cell: PxRect) -> Result<(), PlotError> {
        let pad = self.sz(6.0);
        let tl = self.sz(6.0);
        let tick = self.s * TICK;
        let th = self.text_h(tick);
        let lh = self.text_h(self.s * LABEL);
        let title = self.title_layout(&f.title, cell);
        let title_top = cell.y0 + self.sz(6.0);
        let lim = f.limit;
        // Colour-bar labels (first guess at the tick count) fix the reserved width.
        let cb_guess = linear_ticks(-lim, lim, 5);
        let wcb = self.max_label_w(&cb_guess);
        let bar_w = self.sz(18.0);
        let gap_cb = self.sz(14.0);
        let cb_total = gap_cb + bar_w + tl + self.sz(4.0) + wcb + self.sz(8.0) + lh + pad;
        let yt_guess = linear_ticks(f.y_range.0, f.y_range.1, 5);
        let wy = self.max_label_w(&yt_guess);
        let left_band = pad + lh + self.sz(8.0) + wy + self.sz(4.0) + tl;
        let above = title.2 + th / 2 + self.sz(2.0);
        let below = tl + self.sz(3.0) + th + self.sz(6.0) + lh + pad;
        let aw = (cell.x1 - cell.x0 - left_band - cb_total).max(8);
        let ah = (cell.y1 - title_top - above - below).max(8);
        // Equal scale: k px per mm on both axes.
        let (dx, dy) = (f.x_range.1 - f.x_range.0, f.y_range.1 - f.y_range.0);
        let k = (aw as f64 / dx).min(ah as f64 / dy);
        let w = ((dx * k).round() as i32).clamp(1, aw);
        let h = ((dy * k).round() as i32).clamp(1, ah);
        // Centre the block (title, image, x labels) in the cell.
        let offset = (ah - h) / 2;
        self.draw_title(&title, cell, title_top + offset)?;
        let title_bottom = title_top + title.2;
        let ix0 = cell.x0 + left_band + (aw - w) / 2;
        let iy0 = title_top + offset + above;
        let xc = 0.5 * (f.x_range.0 + f.x_range.1);
        let yc = 0.5 * (f.y_range.0 + f.y_range.1);
        let xr = (xc - w as f64 / (2.0 * k), xc + w as f64 / (2.0 * k));
        let yr = (yc - h as f64 / (2.0 * k), yc + h as f64 / (2.0 * k));
        let img = rasterize(
            &f.index, &f.values, lim, f.cutoff, xr, yr, w as usize, h as usize,
        );
        match self.mode {
            Target::Bitmap => {
                let el = BitMapElement::with_owned_buffer((ix0, iy0), (w as u32, h as u32), img)
                    .ok_or_else(|| PlotError::Drawing("raster size mismatch".to_string()))?;
                self.root.draw(&el).map_err(de)?;
            }
            Target::Svg => {
                self.root
                    .draw(&Rectangle::new(
                        [(ix0, iy0), (ix0 + w, iy0 + h)],
                        rgb(PLACEHOLDER).filled(),
                    ))
                    .map_err(de)?;
                self.images.push(PendingImage {
                    x: ix0,
                    y: iy0,
                    w: w as u32,
                    h: h as u32,
                    rgb: img,
                });
            }
        }
        let plot = PxRect {
            x0: ix0,
            y0: iy0,
            x1: ix0 + w,
            y1: iy0 + h,
        };
        self.frame(PxRect {
            x0: ix0 - 1,
            y0: iy0 - 1,
            x1: ix0 + w,
            y1: iy0 + h,
        })?;
        let xm = Map {
            t0: xr.0,
            t1: xr.1,
            p0: ix0 as f64,
            p1: (ix0 + w) as f64,
        };
        let ym = Map {
            t0: yr.0,
            t1: yr.1,
            p0: (iy0 + h) as f64,
            p1: iy0 as f64,
        };
        let xaxis = PAxis {
            label: String::new(),
            scale: Scale::Linear,
            lo: xr.0,
            hi: xr.1,
        };
        let yaxis = PAxis {
            hi: yr.1,
            lo: yr.0,
            ..xaxis.clone()
        };
        let xt = self.choose_x_ticks(w, &|n| axis_ticks(&xaxis, n));
        let yt = self.choose_y_ticks(h, &|n| axis_ticks(&yaxis, n));
        let wy = self.max_label_w(&yt);
        self.axes(plot, cell, &xt, &yt, xm, ym, (false, false))?;
        let xs = self.axis_label_size(&f.x_label, cell.x1 - cell.x0 - 2 * pad);
        self.text(
            &f.x_label,
            xs,
            (
                (plot.x0 + plot.x1) / 2,
                plot.y1 + tl + self.sz(3.0) + th + self.sz(6.0),
            ),
            HPos::Center,
            VPos::Top,
            BLACK,
        )?;
        let ys = self.axis_label_size(&f.y_label, cell.y1 - title_bottom - pad);
        let ylx = (plot.x0 - tl - self.sz(4.0) - wy - self.sz(8.0) - lh / 2).max(cell.x0 + lh / 2);
        self.text_styled(
            &f.y_label,
            ys,
            (ylx, (plot.y0 + plot.y1) / 2),
            HPos::Center,
            VPos::Center,
            BLACK,
            true,
        )?;
        // Colour bar: one strip per pixel row (at most 512 strips).
        let bx0 = plot.x1 + gap_cb;
        let bx1 = bx0 + bar_w;
        let strips = h.clamp(1, 512);
        for j in 0..strips {
            let ya = iy0 + (j as f64 * h as f64 / strips as f64).round() as i32;
            let yb = iy0 + ((j + 1) as f64 * h as f64 / strips as f64).round() as i32;
            let v = lim - (j as f64 + 0.5) / strips as f64 * 2.0 * lim;
            let c = rgb(super::field::diverging(v, lim));
            self.root
                .draw(&Rectangle::new([(bx0, ya), (bx1, yb)], c.filled()))
                .map_err(de)?;
        }
        self.frame(PxRect {
            x0: bx0,
            y0: iy0,
            x1: bx1,
            y1: iy0 + h,
        })?;
        let cm = Map {
            t0: -lim,
            t1: lim,
            p0: (iy0 + h) as f64,
            p1: iy0 as f64,
        };
        let cbt = self.choose_y_ticks(h, &|n| linear_ticks(-lim, lim, n.min(7)));
        let mut wmax = 0;
        for (t, lab) in cbt.major.iter().zip(&cbt.labels) {
            let y = cm.pxi(*t);
            self.line(vec![(bx1, y), (bx1 + tl, y)], BLACK, 1)?;
            let ly = y.clamp(
                cell.y0 + th / 2 + 1,
                (cell.y1 - th / 2 - 1).max(cell.y0 + th / 2 + 1),
            );
            self.text(
                lab,
                tick,
                (bx1 + tl + self.sz(4.0), ly),
                HPos::Left,
                VPos::Center,
                BLACK,
            )?;
            wmax = wmax.max(self.text_w(lab, tick));
        }
        let vs = self.axis_label_size(&f.value_label, cell.y1 - title_bottom - pad);
        let vx = (bx1 + tl + self.sz(4.0) + wmax + self.sz(8.0) + lh / 2).min(cell.x1 - lh / 2);
        self.text_styled(
            &f.value_label,
            vs,
            (vx, (plot.y0 + plot.y1) / 2),
            HPos::Center,
            VPos::Center,
            BLACK,
            true,
        )?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimation_keeps_column_extremes_in_order() {
        // Column x = 0: first (0,5), min (0,1), max (0,9), last (0,4); then x = 1 once.
        let pts = [(0, 5), (0, 9), (0, 3), (0, 1), (0, 4), (1, 2)];
        assert_eq!(decimate(&pts), vec![(0, 5), (0, 9), (0, 1), (0, 4), (1, 2)]);
        // A monotone line with one point per column is unchanged.
        let line: Vec<(i32, i32)> = (0..50).map(|i| (i, 2 * i)).collect();
        assert_eq!(decimate(&line), line);
    }
}
