//! The figure description: plain data, built by the caller and validated only when rendered.

use super::PlotError;

/// A colour in 8-bit sRGB.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Rgb(pub u8, pub u8, pub u8);

/// The fixed series palette (the ten "Tableau" colours, distinguishable in print and for most
/// colour-vision deficiencies when combined with markers/dashes). Series without an explicit
/// colour take `PALETTE[i % 10]`, `i` being the series index within its panel.
pub const PALETTE: [Rgb; 10] = [
    Rgb(0x1f, 0x77, 0xb4), // blue
    Rgb(0xff, 0x7f, 0x0e), // orange
    Rgb(0x2c, 0xa0, 0x2c), // green
    Rgb(0xd6, 0x27, 0x28), // red
    Rgb(0x94, 0x67, 0xbd), // purple
    Rgb(0x8c, 0x56, 0x4b), // brown
    Rgb(0xe3, 0x77, 0xc2), // pink
    Rgb(0x7f, 0x7f, 0x7f), // grey
    Rgb(0xbc, 0xbd, 0x22), // olive
    Rgb(0x17, 0xbe, 0xcf), // cyan
];

/// Axis scale.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Scale {
    /// Linear axis.
    #[default]
    Linear,
    /// Base-10 logarithmic axis; all data on it must be > 0.
    Log10,
}

/// One axis of a line plot.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// Axis label including the unit, e.g. `"Time (µs)"`.
    pub label: String,
    /// Linear or log10.
    pub scale: Scale,
    /// Fixed `(lower, upper)` range in data units; `None` = data range padded by 5 % (in log10
    /// space for log axes). Data outside a fixed range is clipped at the frame.
    pub range: Option<(f64, f64)>,
}

impl Axis {
    /// A linear axis with an automatic range.
    pub fn linear(label: impl Into<String>) -> Self {
        Self {
            label: label.into(),
            scale: Scale::Linear,
            range: None,
        }
    }

    /// A log10 axis with an automatic range.
    pub fn log10(label: impl Into<String>) -> Self {
        Self {
            label: label.into(),
            scale: Scale::Log10,
            range: None,
        }
    }

    /// Fix the range to `[lo, hi]` (data units).
    pub fn range(mut self, lo: f64, hi: f64) -> Self {
        self.range = Some((lo, hi));
        self
    }
}

/// How the points of a series are joined.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LineStyle {
    /// Solid line.
    #[default]
    Solid,
    /// Dashed line.
    Dashed,
    /// Dotted line.
    Dotted,
    /// No line (markers only).
    None,
}

/// Marker drawn at the points of a series.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Marker {
    /// Filled circle.
    Circle,
    /// Filled square.
    Square,
    /// Filled triangle.
    Triangle,
}

/// One named data series of a line plot (one legend entry).
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend name; an empty name leaves the series out of the legend.
    pub name: String,
    /// `(x, y)` points in data units, drawn in this order. Non-finite points are skipped and
    /// break the line.
    pub points: Vec<(f64, f64)>,
    /// Line style.
    pub line: LineStyle,
    /// Optional marker.
    pub marker: Option<Marker>,
    /// Draw a marker at every `marker_every`-th point (0 is treated as 1).
    pub marker_every: usize,
    /// Colour; `None` takes the palette colour of the series index.
    pub color: Option<Rgb>,
}

impl Series {
    /// A solid-line series from `(x, y)` points.
    pub fn new(name: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self {
            name: name.into(),
            points,
            line: LineStyle::Solid,
            marker: None,
            marker_every: 1,
            color: None,
        }
    }

    /// A solid-line series from separate x and y slices of equal length.
    pub fn from_xy(name: impl Into<String>, x: &[f64], y: &[f64]) -> Result<Self, PlotError> {
        let name = name.into();
        if x.len() != y.len() {
            return Err(PlotError::SeriesLengthMismatch {
                series: name,
                x: x.len(),
                y: y.len(),
            });
        }
        Ok(Self::new(
            name,
            x.iter().copied().zip(y.iter().copied()).collect(),
        ))
    }

    /// Set the line style.
    pub fn line(mut self, line: LineStyle) -> Self {
        self.line = line;
        self
    }

    /// Set the marker.
    pub fn marker(mut self, marker: Marker) -> Self {
        self.marker = Some(marker);
        self
    }

    /// Draw markers only at every `n`-th point.
    pub fn marker_every(mut self, n: usize) -> Self {
        self.marker_every = n;
        self
    }

    /// Set an explicit colour.
    pub fn color(mut self, color: Rgb) -> Self {
        self.color = Some(color);
        self
    }
}

/// Orientation of a reference line.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Orientation {
    /// A vertical line at a given x.
    Vertical,
    /// A horizontal line at a given y.
    Horizontal,
}

/// A thin grey dashed reference line across the whole panel (e.g. a theoretical speed).
#[derive(Debug, Clone, PartialEq)]
pub struct RefLine {
    /// Vertical (at x = `value`) or horizontal (at y = `value`).
    pub orientation: Orientation,
    /// Position in data units of the crossed axis.
    pub value: f64,
    /// Optional text drawn beside the line.
    pub label: Option<String>,
}

impl RefLine {
    /// A vertical line at `x`.
    pub fn vertical(x: f64) -> Self {
        Self {
            orientation: Orientation::Vertical,
            value: x,
            label: None,
        }
    }

    /// A horizontal line at `y`.
    pub fn horizontal(y: f64) -> Self {
        Self {
            orientation: Orientation::Horizontal,
            value: y,
            label: None,
        }
    }

    /// Attach a label.
    pub fn label(mut self, text: impl Into<String>) -> Self {
        self.label = Some(text.into());
        self
    }
}

/// Where the legend box goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LegendPosition {
    /// The inside corner that covers the fewest data points.
    #[default]
    Auto,
    /// Upper right inside corner.
    UpperRight,
    /// Upper left inside corner.
    UpperLeft,
    /// Lower left inside corner.
    LowerLeft,
    /// Lower right inside corner.
    LowerRight,
    /// Outside the frame, right of it and aligned with its top; the frame narrows to make room
    /// (for plots whose every corner carries data, e.g. a record section).
    OutsideRight,
    /// No legend.
    Hidden,
}

/// A panel of x–y curves.
#[derive(Debug, Clone, PartialEq)]
pub struct LinePlot {
    /// Panel title, e.g. `"(a) time domain"`; may be empty.
    pub title: String,
    /// Horizontal axis.
    pub x: Axis,
    /// Vertical axis.
    pub y: Axis,
    /// Curves, drawn in order (later on top).
    pub series: Vec<Series>,
    /// Reference lines, drawn beneath the curves.
    pub ref_lines: Vec<RefLine>,
    /// Legend placement.
    pub legend: LegendPosition,
    /// Light grid lines at the ticks.
    pub grid: bool,
}

impl LinePlot {
    /// An empty panel with the given title and axes, grid on, legend placed automatically.
    pub fn new(title: impl Into<String>, x: Axis, y: Axis) -> Self {
        Self {
            title: title.into(),
            x,
            y,
            series: Vec::new(),
            ref_lines: Vec::new(),
            legend: LegendPosition::Auto,
            grid: true,
        }
    }

    /// Add a series.
    pub fn series(mut self, s: Series) -> Self {
        self.series.push(s);
        self
    }

    /// Add a reference line.
    pub fn ref_line(mut self, r: RefLine) -> Self {
        self.ref_lines.push(r);
        self
    }

    /// Set the legend position.
    pub fn legend(mut self, pos: LegendPosition) -> Self {
        self.legend = pos;
        self
    }

    /// Turn the grid on or off.
    pub fn grid(mut self, on: bool) -> Self {
        self.grid = on;
        self
    }
}

/// A scalar field at scattered lattice nodes, drawn as a raster with a symmetric diverging
/// colour map centred on 0 and a colour bar. The x and y axes use the same scale (mm per
/// pixel), so the lattice keeps its shape.
#[derive(Debug, Clone, PartialEq)]
pub struct FieldImage {
    /// Panel title, e.g. `"(a) classical medium"`.
    pub title: String,
    /// Horizontal axis label, default `"x (mm)"`.
    pub x_label: String,
    /// Vertical axis label, default `"y (mm)"`.
    pub y_label: String,
    /// Colour-bar label with unit, e.g. `"u_y (mm)"`.
    pub value_label: String,
    /// Node x coordinates (mm).
    pub x: Vec<f64>,
    /// Node y coordinates (mm).
    pub y: Vec<f64>,
    /// Node values (unit given by `value_label`).
    pub value: Vec<f64>,
    /// Colour limit L: the map spans [−L, L] (values beyond saturate). `None` = max |value|.
    /// Give two panels the same limit to compare them on one scale.
    pub limit: Option<f64>,
}

impl FieldImage {
    /// A field from node coordinates (mm) and values; axis labels default to `x (mm)`, `y (mm)`.
    pub fn new(
        title: impl Into<String>,
        value_label: impl Into<String>,
        x: Vec<f64>,
        y: Vec<f64>,
        value: Vec<f64>,
    ) -> Self {
        Self {
            title: title.into(),
            x_label: "x (mm)".to_string(),
            y_label: "y (mm)".to_string(),
            value_label: value_label.into(),
            x,
            y,
            value,
            limit: None,
        }
    }

    /// Fix the symmetric colour limit L (> 0).
    pub fn limit(mut self, limit: f64) -> Self {
        self.limit = Some(limit);
        self
    }

    /// Set the axis labels.
    pub fn axis_labels(mut self, x: impl Into<String>, y: impl Into<String>) -> Self {
        self.x_label = x.into();
        self.y_label = y.into();
        self
    }
}

/// One panel of a figure.
#[derive(Debug, Clone, PartialEq)]
pub enum Panel {
    /// Curves.
    Line(LinePlot),
    /// A raster field with colour bar.
    Field(FieldImage),
}

impl Panel {
    /// The panel title.
    pub fn title(&self) -> &str {
        match self {
            Panel::Line(p) => &p.title,
            Panel::Field(f) => &f.title,
        }
    }
}

impl From<LinePlot> for Panel {
    fn from(p: LinePlot) -> Self {
        Panel::Line(p)
    }
}

impl From<FieldImage> for Panel {
    fn from(f: FieldImage) -> Self {
        Panel::Field(f)
    }
}

/// A figure: one title over a grid of `rows` × ⌈panels/rows⌉ panels, filled row by row.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// Figure title naming the paper figure, e.g. `"Fig. 4 Time-domain vertical displacements"`.
    /// Long titles are wrapped.
    pub title: String,
    /// Number of panel rows (1 or 2 for the paper's figures).
    pub rows: usize,
    /// Panels in reading order.
    pub panels: Vec<Panel>,
}

impl Figure {
    /// An empty one-row figure.
    pub fn new(title: impl Into<String>) -> Self {
        Self {
            title: title.into(),
            rows: 1,
            panels: Vec::new(),
        }
    }

    /// Add a panel.
    pub fn panel(mut self, p: impl Into<Panel>) -> Self {
        self.panels.push(p.into());
        self
    }

    /// Set the number of panel rows.
    pub fn rows(mut self, rows: usize) -> Self {
        self.rows = rows;
        self
    }
}
