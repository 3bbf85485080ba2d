//! Text layout and bitmap glyph rendering with the embedded font (ab_glyph).
//!
//! plotters' own ab_glyph text path drops each glyph's left side bearing, which spaces small
//! text unevenly, so bitmap text is drawn here: glyphs at sub-pixel pen positions with kerning,
//! anti-aliased coverage blended by the backend. Sizes follow plotters' convention (font size
//! `s` = an em of s/1.24 px, the `font-size` its SVG backend writes), and the anchor offsets
//! match its SVG output (`dy` = 0.76 em for top, 0.5 ex for centre, −0.5 ex for bottom), so PNG
//! and SVG place text alike. Widths come from the font's advances for both outputs.

use std::sync::OnceLock;

use ab_glyph::{point, Font, FontRef, GlyphId, PxScale, ScaleFont};
use plotters::style::text_anchor::{HPos, VPos};

use super::font::font_bytes;

/// x-height of DejaVu Sans as a fraction of the em (1120 / 2048 units).
const EX: f64 = 1120.0 / 2048.0;

static FONT: OnceLock<Option<FontRef<'static>>> = OnceLock::new();

fn font() -> Option<&'static FontRef<'static>> {
    FONT.get_or_init(|| FontRef::try_from_slice(font_bytes()).ok())
        .as_ref()
}

/// The em size (px) of plotters font size `size`.
fn em(size: f64) -> f64 {
    size / 1.24
}

/// ab_glyph's scale is the ascent-to-descent height; convert from the em.
fn px_scale(f: &FontRef<'static>, size: f64) -> PxScale {
    let upem = f.units_per_em().unwrap_or(2048.0) as f64;
    PxScale::from((em(size) * f.height_unscaled() as f64 / upem) as f32)
}

/// Advance width (px) of `text` at font size `size`.
pub(crate) fn measure(text: &str, size: f64) -> f64 {
    let Some(f) = font() else { return 0.0 };
    let sf = f.as_scaled(px_scale(f, size));
    let mut w = 0.0f32;
    let mut prev: Option<GlyphId> = None;
    for c in text.chars() {
        let id = sf.glyph_id(c);
        if let Some(p) = prev {
            w += sf.kern(p, id);
        }
        w += sf.h_advance(id);
        prev = Some(id);
    }
    w as f64
}

/// Rasterise `text` anchored at `pos` (px); `put(x, y, coverage)` receives every covered
/// pixel. `rotate` turns the text to read upwards (90° anticlockwise about `pos`).
pub(crate) fn raster(
    text: &str,
    size: f64,
    pos: (i32, i32),
    h: HPos,
    v: VPos,
    rotate: bool,
    mut put: impl FnMut(i32, i32, f32),
) {
    let Some(f) = font() else { return };
    let sf = f.as_scaled(px_scale(f, size));
    let e = em(size);
    let width = measure(text, size);
    let dx = match h {
        HPos::Left => 0.0,
        HPos::Center => -width / 2.0,
        HPos::Right => -width,
    };
    let baseline = match v {
        VPos::Top => 0.76 * e,
        VPos::Center => 0.5 * EX * e,
        VPos::Bottom => -0.5 * EX * e,
    };
    let mut pen = dx as f32;
    let mut prev: Option<GlyphId> = None;
    for c in text.chars() {
        let id = sf.glyph_id(c);
        if let Some(p) = prev {
            pen += sf.kern(p, id);
        }
        let glyph = id.with_scale_and_position(sf.scale(), point(pen, baseline as f32));
        if let Some(og) = f.outline_glyph(glyph) {
            let b = og.px_bounds();
            let (bx, by) = (b.min.x as i32, b.min.y as i32);
            og.draw(|x, y, cov| {
                let (u, w) = (bx + x as i32, by + y as i32);
                if rotate {
                    put(pos.0 + w, pos.1 - u, cov);
                } else {
                    put(pos.0 + u, pos.1 + w, cov);
                }
            });
        }
        pen += sf.h_advance(id);
        prev = Some(id);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn advances_match_the_font_metrics() {
        // DejaVu Sans advances (units of 2048/em): 'H' 1540, 'i' 569, space 651. At size 24.8
        // the em is 20 px: "Hi" = (1540 + 569)/2048·20 px (no kerning pair between them).
        let w = measure("Hi", 24.8);
        assert!((w - (1540.0 + 569.0) / 2048.0 * 20.0).abs() < 1e-3, "{w}");
        let w = measure(" ", 24.8);
        assert!((w - 651.0 / 2048.0 * 20.0).abs() < 1e-3, "{w}");
    }

    #[test]
    fn rotation_maps_along_text_to_upwards() {
        // Unrotated "l" covers pixels right of the anchor; rotated ones lie above it.
        let mut flat = Vec::new();
        raster(
            "ll",
            30.0,
            (100, 100),
            HPos::Left,
            VPos::Center,
            false,
            |x, y, _| flat.push((x, y)),
        );
        let mut up = Vec::new();
        raster(
            "ll",
            30.0,
            (100, 100),
            HPos::Left,
            VPos::Center,
            true,
            |x, y, _| up.push((x, y)),
        );
        assert!(!flat.is_empty() && flat.len() == up.len());
        assert!(flat.iter().all(|p| p.0 >= 100));
        assert!(up.iter().all(|p| p.1 <= 100));
    }
}
