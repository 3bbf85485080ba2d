//! Figures for the paper reproduction and for any run ([`run`]: record section, spectra,
//! snapshots, energy): line plots and lattice field images, rendered to PNG bytes and SVG text
//! with the plotters crate. Pure: a [`Figure`] in, bytes/strings out; the
//! caller writes the files (atomically) and the data file beside each figure
//! ([`Figure::data_csv`] gives exactly the plotted data).
//!
//! # What is drawn
//! - A [`Figure`] has one title (the paper figure, e.g. "Fig. 4 …"; wrapped if long) over a
//!   grid of `rows` × ⌈n/rows⌉ equal panels, filled row by row (Fig. 4 a/b: 1×2).
//! - [`LinePlot`]: labelled axes (labels carry their units), linear or log10 on each axis,
//!   fixed or automatic ranges (data and reference lines padded by 5 % of the span; in log10
//!   space on log axes), named [`Series`] with solid/dashed/dotted lines and
//!   circle/square/triangle markers in the fixed [`PALETTE`], vertical/horizontal [`RefLine`]s,
//!   a legend box placed in the inside corner that covers the fewest curve points (or a fixed
//!   corner, or outside the frame on the right, which narrows the frame to make room). Linear ticks
//!   are {1, 2, 5}·10^k multiples; log ticks are decades labelled 10ⁿ (1–2–5 multiples on narrow
//!   ranges) with minor ticks at 2…9. Non-finite points are skipped (the line breaks there);
//!   data beyond a fixed range is clipped at the frame.
//! - [`FieldImage`]: a scalar at scattered lattice nodes (mm) drawn as a raster with equal
//!   scale on both axes: each pixel takes the value of the nearest node within 0.75·a (a = the
//!   median nearest-neighbour spacing; the interior of a triangular lattice is within a/√3 of a
//!   node), elsewhere a light-grey background; the frame encloses the nodes with a/2 to spare. Colours follow ColorBrewer RdBu reversed,
//!   symmetric about 0 over [−L, L], L = max |value| or the given limit; a colour bar with ticks
//!   and the value label (with unit) stands on the right.
//!
//! # Output
//! - [`render_png`]: plotters' bitmap backend into an RGB buffer, encoded as 8-bit RGB PNG
//!   (deflate "best", adaptive filters). Text uses DejaVu Sans compiled into the binary
//!   (registered with plotters' `ab_glyph` renderer; glyphs rasterised with ab_glyph at
//!   sub-pixel positions, since plotters' own path drops side bearings): no fontconfig, no
//!   system fonts. Fonts and lines scale with √(width·height / (1200·800)).
//! - [`render_svg`]: plotters' SVG backend; text stays text (`font-family="DejaVu Sans,
//!   sans-serif"`, escaped), field rasters are embedded as base64 PNG `<image>` elements at the
//!   place of a stand-in rectangle so they keep their drawing order.
//!
//! Sizes that suit the paper's figures: 1200×800 for line figures (one or two panels),
//! about 1200×480 for two half-disc fields side by side (Figs. 9, 13), 800×900 for two rows.
//!
//! Identical input gives identical bytes (no hash-map order or threads reach the output).
//! Every problem with the data is a [`PlotError`] naming the panel and series; nothing panics.

mod error;
mod field;
mod font;
mod model;
mod prepare;
mod render;
pub mod run;
mod text;
mod ticks;

#[cfg(test)]
mod tests;

pub use error::PlotError;
pub use field::robust_colour_limit;
pub use model::{
    Axis, FieldImage, Figure, LegendPosition, LinePlot, LineStyle, Marker, Orientation, Panel,
    RefLine, Rgb, Scale, Series, PALETTE,
};

use plotters::prelude::{BitMapBackend, IntoDrawingArea, SVGBackend};

use render::{Target, PLACEHOLDER};

/// Smallest accepted image side (px).
pub const MIN_SIDE: u32 = 200;
/// Largest accepted image side (px); bounds the RGB buffer at 108 MB.
pub const MAX_SIDE: u32 = 6000;

fn check_size(width: u32, height: u32) -> Result<(), PlotError> {
    let ok = |v: u32| (MIN_SIDE..=MAX_SIDE).contains(&v);
    if ok(width) && ok(height) {
        Ok(())
    } else {
        Err(PlotError::BadSize {
            width,
            height,
            min: MIN_SIDE,
            max: MAX_SIDE,
        })
    }
}

/// Render `fig` as a `width` × `height` px PNG (8-bit RGB).
pub fn render_png(fig: &Figure, width: u32, height: u32) -> Result<Vec<u8>, PlotError> {
    check_size(width, height)?;
    font::ensure_registered()?;
    let prepared = prepare::prepare(fig)?;
    let mut buf = vec![0u8; width as usize * height as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (width, height)).into_drawing_area();
        render::draw(&root, &prepared, width, height, Target::Bitmap)?;
    }
    encode_png(&buf, width, height)
}

/// Render `fig` as an SVG document of `width` × `height` px.
pub fn render_svg(fig: &Figure, width: u32, height: u32) -> Result<String, PlotError> {
    check_size(width, height)?;
    font::ensure_registered()?;
    let prepared = prepare::prepare(fig)?;
    let mut svg = String::new();
    let images = {
        let root = SVGBackend::with_string(&mut svg, (width, height)).into_drawing_area();
        render::draw(&root, &prepared, width, height, Target::Svg)?
    };
    if images.is_empty() {
        return Ok(svg);
    }
    // `xlink:href` for SVG 1.1 viewers; `href` for SVG 2.
    svg = svg.replacen(
        "xmlns=\"http://www.w3.org/2000/svg\"",
        "xmlns=\"http://www.w3.org/2000/svg\" xmlns:xlink=\"http://www.w3.org/1999/xlink\"",
        1,
    );
    for im in images {
        let stand_in = format!(
            "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" opacity=\"1\" fill=\"#{:02X}{:02X}{:02X}\" stroke=\"none\"/>",
            im.x, im.y, im.w, im.h, PLACEHOLDER.0, PLACEHOLDER.1, PLACEHOLDER.2
        );
        let Some(at) = svg.find(&stand_in) else {
            return Err(PlotError::Drawing(
                "SVG raster stand-in not found (plotters SVG output changed?)".to_string(),
            ));
        };
        let data = base64(&encode_png(&im.rgb, im.w, im.h)?);
        let image = format!(
            "<image x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" preserveAspectRatio=\"none\" \
             style=\"image-rendering:pixelated\" href=\"data:image/png;base64,{data}\" \
             xlink:href=\"data:image/png;base64,{data}\"/>",
            im.x, im.y, im.w, im.h
        );
        svg.replace_range(at..at + stand_in.len(), &image);
    }
    Ok(svg)
}

/// 8-bit RGB PNG of a `w` × `h` buffer (rows top to bottom).
fn encode_png(rgb: &[u8], w: u32, h: u32) -> Result<Vec<u8>, PlotError> {
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_compression(png::Compression::Best);
        enc.set_adaptive_filter(png::AdaptiveFilterType::Adaptive);
        let mut wr = enc
            .write_header()
            .map_err(|e| PlotError::Encode(e.to_string()))?;
        wr.write_image_data(rgb)
            .map_err(|e| PlotError::Encode(e.to_string()))?;
        wr.finish().map_err(|e| PlotError::Encode(e.to_string()))?;
    }
    Ok(out)
}

/// Standard base64 (RFC 4648, with padding).
fn base64(bytes: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut s = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for c in bytes.chunks(3) {
        let b = [c[0], *c.get(1).unwrap_or(&0), *c.get(2).unwrap_or(&0)];
        let n = (b[0] as u32) << 16 | (b[1] as u32) << 8 | b[2] as u32;
        let idx = [(n >> 18) & 63, (n >> 12) & 63, (n >> 6) & 63, n & 63];
        for (k, i) in idx.iter().enumerate() {
            if k <= c.len() {
                s.push(A[*i as usize] as char);
            } else {
                s.push('=');
            }
        }
    }
    s
}

impl Figure {
    /// The plotted data as CSV (header `panel,series,x,y,value`): one row per series point
    /// (value empty) and per field node (series = the value label). Panels are numbered from 1;
    /// numbers use Rust's shortest round-trip form, so the file reproduces the data exactly.
    pub fn data_csv(&self) -> Result<String, PlotError> {
        let mut w = csv::Writer::from_writer(Vec::new());
        let enc = |e: csv::Error| PlotError::Encode(e.to_string());
        w.write_record(["panel", "series", "x", "y", "value"])
            .map_err(enc)?;
        for (i, p) in self.panels.iter().enumerate() {
            let panel = (i + 1).to_string();
            match p {
                Panel::Line(lp) => {
                    for s in &lp.series {
                        for (x, y) in &s.points {
                            w.write_record([
                                panel.as_str(),
                                s.name.as_str(),
                                &format!("{x:?}"),
                                &format!("{y:?}"),
                                "",
                            ])
                            .map_err(enc)?;
                        }
                    }
                }
                Panel::Field(f) => {
                    if f.x.len() != f.y.len() || f.x.len() != f.value.len() {
                        return Err(PlotError::FieldLengthMismatch {
                            panel: i + 1,
                            title: f.title.clone(),
                            x: f.x.len(),
                            y: f.y.len(),
                            value: f.value.len(),
                        });
                    }
                    for ((x, y), v) in f.x.iter().zip(&f.y).zip(&f.value) {
                        w.write_record([
                            panel.as_str(),
                            f.value_label.as_str(),
                            &format!("{x:?}"),
                            &format!("{y:?}"),
                            &format!("{v:?}"),
                        ])
                        .map_err(enc)?;
                    }
                }
            }
        }
        let bytes = w
            .into_inner()
            .map_err(|e| PlotError::Encode(e.to_string()))?;
        String::from_utf8(bytes).map_err(|e| PlotError::Encode(e.to_string()))
    }
}
