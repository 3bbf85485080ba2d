//! The embedded font. DejaVu Sans 2.37 (Bitstream Vera licence, `assets/fonts/`) is compiled
//! into the binary and registered with plotters' `ab_glyph` text renderer; bitmap text is
//! drawn from the same bytes by [`super::text`]. Nothing consults fontconfig or system fonts.
//! SVG output names the same family (with a generic `sans-serif` fallback) and leaves glyph
//! rendering to the viewer.

use std::sync::OnceLock;

use plotters::style::{register_font, FontStyle};

use super::PlotError;

/// The family name used for every text element. plotters looks the registered font up by
/// this exact string, and the SVG backend writes it verbatim as the CSS `font-family` list.
pub(crate) const FAMILY: &str = "DejaVu Sans, sans-serif";

static DEJAVU_SANS: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

/// The embedded TTF.
pub(crate) fn font_bytes() -> &'static [u8] {
    DEJAVU_SANS
}

static REGISTERED: OnceLock<bool> = OnceLock::new();

/// Register the embedded font once per process.
pub(crate) fn ensure_registered() -> Result<(), PlotError> {
    let ok =
        *REGISTERED.get_or_init(|| register_font(FAMILY, FontStyle::Normal, DEJAVU_SANS).is_ok());
    if ok {
        Ok(())
    } else {
        Err(PlotError::Font)
    }
}
