//! Typed errors of the figure library. Each names the panel (1-based, with its title), the
//! series or field, and what is allowed.

use thiserror::Error;

/// Why a figure could not be drawn. Every variant names the offending item.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PlotError {
    /// The figure has no panel.
    #[error("figure \"{figure}\" has no panel; add at least one line plot or field image")]
    NoPanels { figure: String },

    /// The requested grid of rows cannot hold the panels.
    #[error(
        "figure \"{figure}\": {rows} row(s) requested for {panels} panel(s); \
         rows must be between 1 and the number of panels"
    )]
    BadRows {
        figure: String,
        rows: usize,
        panels: usize,
    },

    /// Canvas size outside the supported range.
    #[error(
        "image size {width}x{height} px is not supported; each side must be between \
         {min} and {max} px"
    )]
    BadSize {
        width: u32,
        height: u32,
        min: u32,
        max: u32,
    },

    /// The canvas is too small for the grid of panels.
    #[error(
        "figure \"{figure}\": each of the {rows}x{cols} panels would be {panel_width}x{panel_height} \
         px; at least {min_width}x{min_height} px per panel is needed (enlarge the image)"
    )]
    PanelTooSmall {
        figure: String,
        rows: usize,
        cols: usize,
        panel_width: u32,
        panel_height: u32,
        min_width: u32,
        min_height: u32,
    },

    /// A line plot without any series.
    #[error("panel {panel} (\"{title}\") has no series; a line plot needs at least one")]
    NoSeries { panel: usize, title: String },

    /// A series without points.
    #[error("panel {panel} (\"{title}\"), series \"{series}\": no points")]
    EmptySeries {
        panel: usize,
        title: String,
        series: String,
    },

    /// A series whose points are all non-finite (NaN or infinite).
    #[error(
        "panel {panel} (\"{title}\"), series \"{series}\": none of its {count} points is finite \
         (non-finite points are skipped, but at least one must remain)"
    )]
    NoFinitePoints {
        panel: usize,
        title: String,
        series: String,
        count: usize,
    },

    /// A value that cannot be drawn on a log10 axis.
    #[error(
        "panel {panel} (\"{title}\"), {item}: {axis} value {value} at point {index} is not \
         positive, but the {axis} axis is log10 (only values > 0 are allowed)"
    )]
    NonPositiveOnLog {
        panel: usize,
        title: String,
        item: String,
        axis: &'static str,
        index: usize,
        value: f64,
    },

    /// A fixed axis range that cannot be used.
    #[error("panel {panel} (\"{title}\"), {axis} axis range [{lo}, {hi}]: {reason}")]
    BadRange {
        panel: usize,
        title: String,
        axis: &'static str,
        lo: f64,
        hi: f64,
        reason: &'static str,
    },

    /// A reference line that cannot be drawn.
    #[error("panel {panel} (\"{title}\"), reference line at {axis} = {value}: {reason}")]
    BadReference {
        panel: usize,
        title: String,
        axis: &'static str,
        value: f64,
        reason: &'static str,
    },

    /// Series x and y slices of different lengths.
    #[error("series \"{series}\": x has {x} values but y has {y}; they must be equal")]
    SeriesLengthMismatch { series: String, x: usize, y: usize },

    /// Field coordinate and value arrays of different lengths.
    #[error(
        "panel {panel} (\"{title}\"): field arrays differ in length (x: {x}, y: {y}, value: \
         {value}); they must be equal"
    )]
    FieldLengthMismatch {
        panel: usize,
        title: String,
        x: usize,
        y: usize,
        value: usize,
    },

    /// A field image without any node.
    #[error("panel {panel} (\"{title}\"): the field has no node")]
    EmptyField { panel: usize, title: String },

    /// A field image whose nodes are all non-finite.
    #[error(
        "panel {panel} (\"{title}\"): none of the {count} field nodes has finite x, y and value \
         (non-finite nodes are skipped, but at least one must remain)"
    )]
    NoFiniteField {
        panel: usize,
        title: String,
        count: usize,
    },

    /// A colour limit that is not a positive finite number.
    #[error(
        "panel {panel} (\"{title}\"): colour limit {limit} is not allowed; it must be finite and > 0"
    )]
    BadLimit {
        panel: usize,
        title: String,
        limit: f64,
    },

    /// The embedded font could not be registered (corrupt build).
    #[error("the embedded font could not be registered with the renderer")]
    Font,

    /// The drawing backend failed.
    #[error("drawing failed: {0}")]
    Drawing(String),

    /// The PNG or CSV encoder failed.
    #[error("encoding failed: {0}")]
    Encode(String),
}
