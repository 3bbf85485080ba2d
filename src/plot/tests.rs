//! Rendering tests: every panel kind to PNG and SVG, checked by decoding the PNG and parsing
//! the SVG. Set `MLSM_PLOT_DUMP=<dir>` to also write the rendered files for inspection.

use super::*;
use proptest::prelude::*;

/// Decode a PNG into (width, height, RGB bytes).
fn decode(png_bytes: &[u8]) -> (u32, u32, Vec<u8>) {
    let dec = png::Decoder::new(png_bytes);
    let mut reader = dec.read_info().expect("valid PNG header");
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).expect("valid PNG data");
    assert_eq!(info.color_type, png::ColorType::Rgb);
    assert_eq!(info.bit_depth, png::BitDepth::Eight);
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

fn count_color(rgb: &[u8], c: Rgb) -> usize {
    rgb.chunks(3)
        .filter(|p| p[0] == c.0 && p[1] == c.1 && p[2] == c.2)
        .count()
}

fn non_white(rgb: &[u8]) -> usize {
    rgb.chunks(3).filter(|p| p != &[255, 255, 255]).count()
}

fn dump(name: &str, png: &[u8], svg: &str) {
    if let Ok(dir) = std::env::var("MLSM_PLOT_DUMP") {
        let dir = std::path::Path::new(&dir);
        let _ = std::fs::create_dir_all(dir);
        let _ = std::fs::write(dir.join(format!("{name}.png")), png);
        let _ = std::fs::write(dir.join(format!("{name}.svg")), svg);
    }
}

/// Text elements of a plotters SVG: (x, y, text, text-anchor).
fn svg_texts(svg: &str) -> Vec<(f64, f64, String, String)> {
    let mut out = Vec::new();
    for part in svg.split("<text ").skip(1) {
        let attr = |name: &str| -> f64 {
            let key = format!(" {name}=\"");
            let s = format!(" {part}");
            let i = s.find(&key).map(|i| i + key.len()).unwrap_or(0);
            s[i..]
                .split('"')
                .next()
                .unwrap_or("")
                .parse()
                .unwrap_or(f64::NAN)
        };
        let body = part.split_once(">\n").map(|(_, b)| b).unwrap_or("");
        let text = body.split("\n</text>").next().unwrap_or("").to_string();
        let anchor = part
            .split("text-anchor=\"")
            .nth(1)
            .and_then(|r| r.split('"').next())
            .unwrap_or("")
            .to_string();
        out.push((attr("x"), attr("y"), text, anchor));
    }
    out
}

/// Every text element of the SVG lies inside the canvas, judged from the font's advance
/// widths at the written font size (the same metrics a viewer with DejaVu Sans uses).
pub(crate) fn assert_text_inside(svg: &str, width: f64, height: f64) {
    for part in svg.split("<text ").skip(1) {
        let head = part.split('>').next().unwrap_or("");
        let attr = |name: &str| -> Option<String> {
            let key = format!(" {name}=\"");
            let s = format!(" {head}");
            let i = s.find(&key)? + key.len();
            s[i..].split('"').next().map(str::to_string)
        };
        let num = |name: &str| {
            attr(name)
                .and_then(|v| v.parse::<f64>().ok())
                .unwrap_or(f64::NAN)
        };
        let (x, y, em) = (num("x"), num("y"), num("font-size"));
        let text = part.split_once(">\n").map(|(_, b)| b).unwrap_or("");
        let text = text.split("\n</text>").next().unwrap_or("");
        let text = text
            .replace("&lt;", "<")
            .replace("&gt;", ">")
            .replace("&amp;", "&")
            .replace("&quot;", "\"");
        // plotters writes font-size = size / 1.24; `measure` takes the plotters size.
        let w = super::text::measure(&text, em * 1.24);
        let (a, b) = match attr("text-anchor").as_deref() {
            Some("middle") => (-w / 2.0, w / 2.0),
            Some("end") => (-w, 0.0),
            _ => (0.0, w),
        };
        // Glyphs reach 0.76 em above the baseline (ascenders, parentheses) and 0.24 em below;
        // the baseline sits at y + dy (0.5 ex = 0.273 em for DejaVu Sans).
        let base = match attr("dy").as_deref() {
            Some("0.76em") => 0.76,
            Some("0.5ex") => 0.273,
            _ => -0.273,
        };
        let (v0, v1) = ((base - 0.76) * em, (base + 0.24) * em);
        let rotated = attr("transform").is_some();
        let (x0, x1, y0, y1) = if rotated {
            (x + v0, x + v1, y - b, y - a)
        } else {
            (x + a, x + b, y + v0, y + v1)
        };
        assert!(
            x0 >= 0.0 && x1 <= width && y0 >= 0.0 && y1 <= height,
            "text {text:?} spans x {x0:.1}..{x1:.1}, y {y0:.1}..{y1:.1} outside {width}x{height}"
        );
    }
}

/// Point lists of every `<polyline>` with the given stroke colour.
fn svg_polylines(svg: &str, c: Rgb) -> Vec<Vec<(i32, i32)>> {
    let stroke = format!("stroke=\"#{:02X}{:02X}{:02X}\"", c.0, c.1, c.2);
    svg.split("<polyline ")
        .skip(1)
        .filter(|p| p.split("/>").next().unwrap_or("").contains(&stroke))
        .map(|p| {
            let pts = p
                .split("points=\"")
                .nth(1)
                .unwrap_or("")
                .split('"')
                .next()
                .unwrap_or("");
            pts.split_whitespace()
                .filter_map(|xy| {
                    let (x, y) = xy.split_once(',')?;
                    Some((x.parse().ok()?, y.parse().ok()?))
                })
                .collect()
        })
        .collect()
}

/// The frame of the first line panel: the first black unfilled rectangle.
fn svg_first_frame(svg: &str) -> (i32, i32, i32, i32) {
    let part = svg
        .split("<rect ")
        .skip(1)
        .find(|p| p.contains("fill=\"none\" stroke=\"#000000\""))
        .expect("a frame rectangle");
    let attr = |name: &str| -> i32 {
        let key = format!("{name}=\"");
        let i = part.find(&key).map(|i| i + key.len()).unwrap_or(0);
        part[i..]
            .split('"')
            .next()
            .unwrap_or("")
            .parse()
            .unwrap_or(-1)
    };
    (attr("x"), attr("y"), attr("width"), attr("height"))
}

/// Decaying cosine traces like Fig. 4a (displacement in mm, time in µs) and a spectrum.
fn fig4_like() -> Figure {
    let t: Vec<f64> = (0..2000).map(|k| k as f64 * 0.01).collect();
    let trace = |d: f64, amp: f64| -> Vec<f64> {
        t.iter()
            .map(|&ti| {
                let s = ti - d / 3.0;
                if s < 0.0 {
                    0.0
                } else {
                    amp * (-(s / 3.0)).exp() * (2.0 * std::f64::consts::PI * 1.0 * s).cos() * 1e-6
                }
            })
            .collect()
    };
    let f: Vec<f64> = (1..400).map(|k| k as f64 * 0.01).collect();
    let spec: Vec<f64> = f
        .iter()
        .map(|&fi| 1.0 / (1.0 + ((fi - 1.0) / 0.2).powi(2)))
        .collect();
    Figure::new("Fig. 4 Time-domain vertical displacements and spectrum (cosine source)")
        .panel(
            LinePlot::new(
                "(a) receivers at 0, 5, 10 mm",
                Axis::linear("Time (µs)"),
                Axis::linear("Vertical displacement (mm)"),
            )
            .series(Series::from_xy("0 mm", &t, &trace(0.0, 1.0)).unwrap())
            .series(
                Series::from_xy("5 mm", &t, &trace(5.0, 0.6))
                    .unwrap()
                    .line(LineStyle::Dashed),
            )
            .series(
                Series::from_xy("10 mm", &t, &trace(10.0, 0.4))
                    .unwrap()
                    .line(LineStyle::Dotted),
            )
            .ref_line(RefLine::vertical(10.0 / 3.0).label("P arrival at 10 mm")),
        )
        .panel(
            LinePlot::new(
                "(b) spectrum at the source",
                Axis::linear("Frequency (MHz)"),
                Axis::linear("Amplitude (normalised)"),
            )
            .series(
                Series::from_xy("0 mm", &f, &spec)
                    .unwrap()
                    .marker(Marker::Circle)
                    .marker_every(20),
            )
            .ref_line(RefLine::horizontal(0.5).label("half maximum")),
        )
}

/// Dimensionless speed vs l·k on a log axis like Fig. 1.
fn fig1_like() -> Figure {
    let lk: Vec<f64> = (0..=60)
        .map(|i| 10f64.powf(-2.0 + i as f64 * 0.05))
        .collect();
    let vp: Vec<f64> = lk.iter().map(|x| (1.0 + x * x).sqrt()).collect();
    let vg: Vec<f64> = lk
        .iter()
        .map(|x| (1.0 + 2.0 * x * x) / (1.0 + x * x).sqrt())
        .collect();
    Figure::new("Fig. 1 Dimensionless phase and group velocities vs l·k₁").panel(
        LinePlot::new("", Axis::log10("l·k₁ (–)"), Axis::log10("c / c₀ (–)"))
            .series(
                Series::from_xy("phase velocity", &lk, &vp)
                    .unwrap()
                    .marker(Marker::Square)
                    .marker_every(5),
            )
            .series(
                Series::from_xy("group velocity", &lk, &vg)
                    .unwrap()
                    .line(LineStyle::Dashed)
                    .marker(Marker::Triangle)
                    .marker_every(5),
            )
            .legend(LegendPosition::UpperLeft),
    )
}

/// A triangular lattice of spacing `a` (mm) on the half disc y ≤ 0, x² + y² ≤ r², with a
/// "displacement" that is odd in x (the left half negative, the right half positive).
fn half_disc_field(title: &str, a: f64, r: f64, amp: f64) -> FieldImage {
    let (mut xs, mut ys, mut vs) = (Vec::new(), Vec::new(), Vec::new());
    let dy = a * 3f64.sqrt() / 2.0;
    let rows = (r / dy) as i64;
    for j in 0..=rows {
        let y = -(j as f64) * dy;
        let off = if j % 2 == 0 { 0.0 } else { 0.5 * a };
        let n = (r / a) as i64 + 1;
        for i in -n..=n {
            let x = i as f64 * a + off;
            if x * x + y * y <= r * r {
                xs.push(x);
                ys.push(y);
                let rr = x.hypot(y);
                vs.push(amp * x / 6.0 * (-(rr - 6.0).powi(2)).exp());
            }
        }
    }
    FieldImage::new(title, "u_y (mm)", xs, ys, vs)
}

#[test]
fn line_figure_png_has_size_content_and_series_colours() {
    let fig = fig4_like();
    let png_bytes = render_png(&fig, 1200, 800).unwrap();
    let svg = render_svg(&fig, 1200, 800).unwrap();
    dump("fig4_like", &png_bytes, &svg);
    assert_eq!(&png_bytes[..8], b"\x89PNG\r\n\x1a\n");
    // The issue's budget: under ~300 KB for 1200×800.
    assert!(
        png_bytes.len() < 300_000,
        "PNG is {} bytes",
        png_bytes.len()
    );
    let (w, h, rgb) = decode(&png_bytes);
    assert_eq!((w, h), (1200, 800));
    // Not blank: frames, text and three curves cover well over 1 % of the pixels.
    assert!(
        non_white(&rgb) > 10_000,
        "only {} non-white pixels",
        non_white(&rgb)
    );
    // Each palette colour used appears as solid 2 px strokes (hundreds of exact pixels).
    for c in &PALETTE[..3] {
        assert!(
            count_color(&rgb, *c) > 200,
            "colour {c:?}: {} px",
            count_color(&rgb, *c)
        );
    }
    // An unused palette colour does not.
    assert_eq!(count_color(&rgb, PALETTE[5]), 0);
    // The figure title is rasterised from the embedded font: dark glyph pixels in the top band
    // (rows 0..36), where nothing else is drawn.
    let dark = rgb[..1200 * 36 * 3]
        .chunks(3)
        .filter(|p| p.iter().all(|c| *c < 96))
        .count();
    assert!(dark > 500, "{dark} dark title pixels");
}

#[test]
fn line_figure_svg_has_title_labels_legend_and_ticks() {
    let svg = render_svg(&fig4_like(), 1200, 800).unwrap();
    assert_text_inside(&svg, 1200.0, 800.0);
    assert!(svg.starts_with("<svg"));
    assert!(svg.trim_end().ends_with("</svg>"));
    let texts: Vec<String> = svg_texts(&svg).into_iter().map(|t| t.2).collect();
    for want in [
        "Fig. 4 Time-domain vertical displacements and spectrum (cosine source)",
        "(a) receivers at 0, 5, 10 mm",
        "(b) spectrum at the source",
        "Time (µs)",
        "Vertical displacement (mm)",
        "Frequency (MHz)",
        "0 mm",
        "5 mm",
        "10 mm",
        "P arrival at 10 mm",
        "half maximum",
    ] {
        assert!(texts.iter().any(|t| t == want), "missing text {want:?}");
    }
    // Displacements of order 1e-6 mm carry a common exponent on the y ticks.
    assert!(texts.iter().any(|t| t.ends_with("×10⁻⁶")), "{texts:?}");
    assert!(svg.contains("font-family=\"DejaVu Sans, sans-serif\""));
    // Solid series are one polyline each: the blue curve and its legend glyph in both panels.
    // Dashed series are split into many short polylines.
    assert_eq!(svg_polylines(&svg, PALETTE[0]).len(), 4);
    assert!(svg_polylines(&svg, PALETTE[1]).len() > 20);
}

#[test]
fn linear_mapping_puts_ends_on_the_frame_corners() {
    // y = x on fixed ranges [0, 10]²: the line must run from the frame's lower-left corner to
    // its upper-right corner (pixel rounding only).
    let fig = Figure::new("mapping").panel(
        LinePlot::new(
            "",
            Axis::linear("x (mm)").range(0.0, 10.0),
            Axis::linear("y (mm)").range(0.0, 10.0),
        )
        .series(Series::new("y = x", vec![(0.0, 0.0), (10.0, 10.0)]))
        .grid(false),
    );
    let svg = render_svg(&fig, 800, 600).unwrap();
    let (x, y, w, h) = svg_first_frame(&svg);
    let lines = svg_polylines(&svg, PALETTE[0]);
    let line = lines.iter().find(|l| l.len() == 2).expect("the data line");
    assert_eq!(line[0], (x, y + h));
    assert_eq!(line[1], (x + w, y));
}

#[test]
fn data_beyond_a_fixed_range_is_clipped_to_the_frame() {
    // A sine of amplitude 2 on a fixed range [−1, 1]: every drawn vertex lies on or inside the
    // frame, and vertices lie on the top and bottom edges where the curve was cut.
    let pts: Vec<(f64, f64)> = (0..=400)
        .map(|k| (k as f64 * 0.05, 2.0 * (k as f64 * 0.05).sin()))
        .collect();
    let fig = Figure::new("clip").panel(
        LinePlot::new(
            "",
            Axis::linear("t (µs)"),
            Axis::linear("u (mm)").range(-1.0, 1.0),
        )
        .series(Series::new("sine", pts))
        .grid(false),
    );
    let svg = render_svg(&fig, 800, 600).unwrap();
    let (x, y, w, h) = svg_first_frame(&svg);
    let lines = svg_polylines(&svg, PALETTE[0]);
    let data: Vec<&(i32, i32)> = lines.iter().filter(|l| l.len() > 2).flatten().collect();
    assert!(!data.is_empty());
    for &&(px, py) in &data {
        assert!(
            px >= x && px <= x + w && py >= y && py <= y + h,
            "({px}, {py}) outside"
        );
    }
    assert!(data.iter().any(|p| p.1 == y) && data.iter().any(|p| p.1 == y + h));
}

#[test]
fn non_finite_points_are_skipped_and_break_the_line() {
    let pts = vec![
        (0.0, 1.0),
        (1.0, 2.0),
        (2.0, f64::NAN),
        (3.0, 1.5),
        (4.0, 0.5),
        (f64::INFINITY, 1.0),
    ];
    let fig = Figure::new("gaps").panel(
        LinePlot::new("", Axis::linear("t (µs)"), Axis::linear("u (mm)"))
            .series(Series::new("with gap", pts))
            .grid(false),
    );
    let svg = render_svg(&fig, 800, 600).unwrap();
    let parts: Vec<usize> = svg_polylines(&svg, PALETTE[0])
        .iter()
        .map(|l| l.len())
        .filter(|n| *n >= 2)
        .collect();
    // Two pieces of two points each (legend glyph also has two points: three polylines).
    assert_eq!(parts, vec![2, 2, 2]);
    render_png(&fig, 800, 600).unwrap();
}

#[test]
fn log_axes_place_decades_evenly() {
    let fig = fig1_like();
    let png_bytes = render_png(&fig, 1200, 800).unwrap();
    let svg = render_svg(&fig, 1200, 800).unwrap();
    dump("fig1_like", &png_bytes, &svg);
    assert_text_inside(&svg, 1200.0, 800.0);
    let (_, _, rgb) = decode(&png_bytes);
    assert!(count_color(&rgb, PALETTE[0]) > 200 && count_color(&rgb, PALETTE[1]) > 200);
    // x axis spans 10⁻² … 10¹ (padded): decade labels 10⁻², 10⁻¹, 10⁰, 10¹ at equal spacing.
    let texts = svg_texts(&svg);
    let xs: Vec<f64> = ["10⁻²", "10⁻¹", "10⁰", "10¹"]
        .iter()
        .map(|l| {
            texts
                .iter()
                .filter(|t| t.2 == *l)
                .map(|t| t.0)
                .fold(f64::NAN, f64::max)
        })
        .collect();
    assert!(xs.iter().all(|v| v.is_finite()), "{xs:?}");
    let d: Vec<f64> = xs.windows(2).map(|w| w[1] - w[0]).collect();
    for di in &d {
        // One decade = the same pixel distance, up to 1 px rounding per tick.
        assert!(
            (di - d[0]).abs() <= 1.0 && *di > 100.0,
            "decade spacing {d:?}"
        );
    }
    // The y axis spans 1 … 20 (under three decades): 1–2–5 labels, placed at log10 positions:
    // (y(1) − y(2)) / (y(1) − y(10)) = log10 2, to 1 px over the decade.
    let ypos = |l: &str| {
        texts
            .iter()
            .find(|t| t.2 == l)
            .map(|t| t.1)
            .unwrap_or(f64::NAN)
    };
    let (y1, y2, y5, y10) = (ypos("1"), ypos("2"), ypos("5"), ypos("10"));
    let decade = y1 - y10;
    assert!(decade > 100.0, "y labels {y1} {y2} {y5} {y10}");
    assert!(((y1 - y2) - 2f64.log10() * decade).abs() <= 1.0);
    assert!(((y1 - y5) - 5f64.log10() * decade).abs() <= 1.0);
}

#[test]
fn field_figure_colours_sign_and_keeps_equal_scale() {
    // Fig. 9-like pair: classical vs micro-polar, the second with half the amplitude, on the
    // same colour limit L = 1e-6 mm; the left one peaks at 2L and saturates.
    let r = 10.0;
    let a = 0.1;
    let left = half_disc_field("(a) classical medium", a, r, 2e-6).limit(1e-6);
    let right = half_disc_field("(b) micro-polar medium", a, r, 1e-6).limit(1e-6);
    let fig = Figure::new("Fig. 9 Vertical displacement fields at t = 4.0 µs")
        .panel(left)
        .panel(right);
    let png_bytes = render_png(&fig, 1200, 800).unwrap();
    let svg = render_svg(&fig, 1200, 800).unwrap();
    dump("fig9_like", &png_bytes, &svg);
    assert_text_inside(&svg, 1200.0, 800.0);
    if std::env::var("MLSM_PLOT_DUMP").is_ok() {
        // The size suited to two half discs side by side, and one column of two rows.
        dump(
            "fig9_wide",
            &render_png(&fig, 1200, 480).unwrap(),
            &render_svg(&fig, 1200, 480).unwrap(),
        );
        let tall = fig.clone().rows(2);
        dump(
            "fig9_tall",
            &render_png(&tall, 800, 900).unwrap(),
            &render_svg(&tall, 800, 900).unwrap(),
        );
    }
    assert!(
        png_bytes.len() < 300_000,
        "PNG is {} bytes",
        png_bytes.len()
    );
    let (_, _, rgb) = decode(&png_bytes);
    // Saturated ends of the map appear (left panel reaches ±L) and so does the background.
    assert!(count_color(&rgb, Rgb(0x67, 0x00, 0x1f)) > 10);
    assert!(count_color(&rgb, Rgb(0x05, 0x30, 0x61)) > 10);
    assert!(count_color(&rgb, field::OUTSIDE) > 1000);
    // SVG: two embedded rasters, no stand-in left, labels and colour-bar label present.
    assert_eq!(svg.matches("<image ").count(), 2);
    assert!(!svg.contains("#010203"));
    let texts: Vec<String> = svg_texts(&svg).into_iter().map(|t| t.2).collect();
    for want in [
        "(a) classical medium",
        "(b) micro-polar medium",
        "x (mm)",
        "y (mm)",
        "u_y (mm)",
    ] {
        assert!(texts.iter().any(|t| t == want), "missing {want:?}");
    }
    // Equal scale: the raster of the half disc (node extent plus half a spacing of margin on
    // each side) keeps
    // that aspect ratio to within one pixel.
    let im = svg.split("<image ").nth(1).unwrap();
    let num = |k: &str| -> f64 {
        let key = format!("{k}=\"");
        im[im.find(&key).unwrap() + key.len()..]
            .split('"')
            .next()
            .unwrap()
            .parse()
            .unwrap()
    };
    let (w, h) = (num("width"), num("height"));
    let ext = |v: &[f64]| {
        v.iter().fold(f64::NEG_INFINITY, |m, x| m.max(*x))
            - v.iter().fold(f64::INFINITY, |m, x| m.min(*x))
    };
    let (ex, ey) = match &fig.panels[0] {
        Panel::Field(f) => (ext(&f.x), ext(&f.y)),
        Panel::Line(_) => unreachable!(),
    };
    // ex = 2r = 20 mm; ey = 115 rows · a·√3/2 = 9.959 mm.
    let want = (ex + a) / (ey + a);
    // The height is rounded to whole pixels: within 1 px of w / aspect.
    assert!(
        (w / want - h).abs() <= 1.0,
        "raster {w}x{h}, aspect {} vs {want}",
        w / h
    );
    // And the axes share one scale: px per mm from the tick labels −10 … 10 (x) and 0 … −10
    // (y) of the first panel agree to the 1 px rounding of label positions.
    let t = svg_texts(&svg);
    let first = |l: &str, anchor: &str| {
        t.iter()
            .find(|e| e.2 == l && e.3 == anchor)
            .map(|e| (e.0, e.1))
            .unwrap()
    };
    // x tick labels are centred ("middle"), y tick labels end at the ticks ("end").
    let sx = (first("10", "middle").0 - first("−10", "middle").0) / 20.0;
    let sy = (first("−10", "end").1 - first("0", "end").1) / 10.0;
    assert!((sx - sy).abs() <= 2.0 / 10.0, "x {sx} px/mm, y {sy} px/mm");
    // The embedded PNG decodes to exactly the placed size.
    let b64 = im
        .split("href=\"data:image/png;base64,")
        .nth(1)
        .unwrap()
        .split('"')
        .next()
        .unwrap();
    let (pw, ph, prgb) = decode(&unbase64(b64));
    assert_eq!((pw as f64, ph as f64), (w, h));
    // Left part of the raster negative (blue: b > r), right part positive (red: r > b).
    let px = |i: u32, j: u32| {
        let k = 3 * (j * pw + i) as usize;
        (prgb[k] as i32, prgb[k + 2] as i32)
    };
    let (lr, lb) = px(pw / 2 - pw * 6 / 22, ph / 10);
    let (rr, rb) = px(pw / 2 + pw * 6 / 22, ph / 10);
    assert!(
        lb > lr + 50 && rr > rb + 50,
        "left ({lr},{lb}) right ({rr},{rb})"
    );
}

fn unbase64(s: &str) -> Vec<u8> {
    let val = |c: u8| -> u32 {
        match c {
            b'A'..=b'Z' => (c - b'A') as u32,
            b'a'..=b'z' => (c - b'a' + 26) as u32,
            b'0'..=b'9' => (c - b'0' + 52) as u32,
            b'+' => 62,
            _ => 63,
        }
    };
    let mut out = Vec::new();
    for chunk in s.as_bytes().chunks(4) {
        let pad = chunk.iter().filter(|&&c| c == b'=').count();
        let n = chunk
            .iter()
            .fold(0u32, |n, &c| (n << 6) | if c == b'=' { 0 } else { val(c) });
        let bytes = [(n >> 16) as u8, (n >> 8) as u8, n as u8];
        out.extend_from_slice(&bytes[..3 - pad]);
    }
    out
}

#[test]
fn base64_matches_rfc4648_vectors() {
    for (plain, enc) in [
        ("", ""),
        ("f", "Zg=="),
        ("fo", "Zm8="),
        ("foo", "Zm9v"),
        ("foob", "Zm9vYg=="),
        ("fooba", "Zm9vYmE="),
        ("foobar", "Zm9vYmFy"),
    ] {
        assert_eq!(base64(plain.as_bytes()), enc);
        assert_eq!(unbase64(enc), plain.as_bytes());
    }
}

#[test]
fn two_row_grid_mixing_panel_kinds() {
    // 2 rows × 2 columns, three panels (the last cell empty), a field among line plots.
    let fig = Figure::new("Fig. 15 Angular frequency vs normalised wave number")
        .rows(2)
        .panel(
            LinePlot::new(
                "(a) P-wave",
                Axis::linear("k·a (–)"),
                Axis::linear("ω (rad/µs)"),
            )
            .series(
                Series::new("LSM", vec![(0.0, 0.0), (1.0, 5.0), (2.0, 8.0)]).marker(Marker::Circle),
            ),
        )
        .panel(
            LinePlot::new(
                "(b) S-wave",
                Axis::linear("k·a (–)"),
                Axis::linear("ω (rad/µs)"),
            )
            .series(
                Series::new("LSM", vec![(0.0, 0.0), (1.0, 3.0), (2.0, 4.5)]).marker(Marker::Square),
            ),
        )
        .panel(half_disc_field("(c) field", 0.5, 10.0, 1.0));
    let png_bytes = render_png(&fig, 1200, 800).unwrap();
    let svg = render_svg(&fig, 1200, 800).unwrap();
    dump("grid_2x2", &png_bytes, &svg);
    assert_text_inside(&svg, 1200.0, 800.0);
    let (w, h, rgb) = decode(&png_bytes);
    assert_eq!((w, h), (1200, 800));
    assert!(count_color(&rgb, PALETTE[0]) > 100);
    assert_eq!(svg.matches("<image ").count(), 1);
}

#[test]
fn long_titles_and_labels_are_wrapped_or_shrunk_to_fit() {
    // A 3-sentence figure title, a long panel title and long axis labels on a small canvas.
    let long =
        "Fig. 4 Time-domain vertical displacements (a) by the cosine function source for the \
                receivers located at 0, 5, and 10 mm from the source and the displacement response \
                spectrum (b) in the frequency domain for the source node at 0.0 mm";
    let fig = Figure::new(long)
        .panel(
            LinePlot::new(
                "(a) time-domain vertical displacement at the receivers 0, 5 and 10 mm from the source",
                Axis::linear("Time after the onset of the cosine source (µs)"),
                Axis::linear("Vertical displacement of the receiver node (mm)"),
            )
            .series(Series::new("a rather long legend entry for the 10 mm receiver", vec![(0.0, -3.3e-7), (20.0, 1.1e-6)])),
        )
        .panel(half_disc_field("(b) field", 0.2, 10.0, 1e-6));
    for (w, h) in [(800u32, 500u32), (1200, 800), (640, 480)] {
        let svg = render_svg(&fig, w, h).unwrap();
        assert_text_inside(&svg, w as f64, h as f64);
        // The figure title is split over several lines, nothing of it lost.
        let words: usize = svg_texts(&svg)
            .iter()
            .filter(|t| t.1 < 80.0)
            .map(|t| t.2.split_whitespace().count())
            .sum();
        assert!(
            words >= long.split_whitespace().count(),
            "{w}x{h}: {words} title words"
        );
        dump(
            &format!("long_{w}x{h}"),
            &render_png(&fig, w, h).unwrap(),
            &svg,
        );
    }
}

#[test]
fn rendering_is_deterministic() {
    let fig = fig4_like();
    assert_eq!(
        render_png(&fig, 900, 600).unwrap(),
        render_png(&fig, 900, 600).unwrap()
    );
    assert_eq!(
        render_svg(&fig, 900, 600).unwrap(),
        render_svg(&fig, 900, 600).unwrap()
    );
}

#[test]
fn special_characters_are_escaped_in_svg() {
    let fig = Figure::new("a < b & c > \"d\"").panel(
        LinePlot::new("", Axis::linear("x"), Axis::linear("y"))
            .series(Series::new("s & t", vec![(0.0, 1.0), (1.0, 2.0)])),
    );
    let svg = render_svg(&fig, 600, 400).unwrap();
    assert!(svg.contains("a &lt; b &amp; c &gt; &quot;d&quot;"));
    assert!(svg.contains("s &amp; t"));
}

fn line_fig(x: Axis, y: Axis, s: Series) -> Figure {
    Figure::new("errors").panel(LinePlot::new("panel A", x, y).series(s))
}

#[test]
fn bad_data_gives_typed_errors_naming_the_item() {
    let lin = || Axis::linear("x (mm)");
    let ok = || Series::new("s", vec![(1.0, 1.0), (2.0, 3.0)]);
    let err = |f: &Figure| render_png(f, 600, 400).unwrap_err();

    assert!(matches!(
        err(&Figure::new("empty")),
        PlotError::NoPanels { .. }
    ));
    let e = err(&line_fig(lin(), lin(), Series::new("nothing", vec![])));
    assert_eq!(
        e,
        PlotError::EmptySeries {
            panel: 1,
            title: "panel A".into(),
            series: "nothing".into()
        }
    );
    let e = err(&line_fig(
        lin(),
        lin(),
        Series::new("nan", vec![(f64::NAN, 1.0), (1.0, f64::INFINITY)]),
    ));
    assert!(
        matches!(e, PlotError::NoFinitePoints { count: 2, .. }),
        "{e}"
    );
    assert!(e.to_string().contains("series \"nan\""));
    let e = err(&line_fig(
        Axis::log10("f (MHz)"),
        lin(),
        Series::new("spec", vec![(1.0, 1.0), (0.0, 2.0)]),
    ));
    assert_eq!(
        e,
        PlotError::NonPositiveOnLog {
            panel: 1,
            title: "panel A".into(),
            item: "series \"spec\"".into(),
            axis: "x",
            index: 1,
            value: 0.0
        }
    );
    let e = err(&line_fig(
        lin(),
        Axis::log10("A"),
        Series::new("neg", vec![(1.0, -1.0)]),
    ));
    assert!(matches!(
        e,
        PlotError::NonPositiveOnLog {
            axis: "y",
            index: 0,
            ..
        }
    ));
    let e = err(&line_fig(lin().range(2.0, 1.0), lin(), ok()));
    assert!(matches!(e, PlotError::BadRange { axis: "x", .. }), "{e}");
    let e = err(&line_fig(Axis::log10("f").range(0.0, 1.0), lin(), ok()));
    assert!(matches!(
        e,
        PlotError::BadRange {
            reason: "a log10 axis needs bounds > 0",
            ..
        }
    ));
    let e = err(&line_fig(lin(), lin().range(f64::NAN, 1.0), ok()));
    assert!(matches!(e, PlotError::BadRange { axis: "y", .. }));
    let e = err(&line_fig(
        lin(),
        lin(),
        Series::new("huge", vec![(-1e308, 0.0), (1e308, 1.0)]),
    ));
    assert!(matches!(e, PlotError::BadRange { axis: "x", .. }), "{e}");
    let e = err(&Figure::new("f").panel(LinePlot::new("no series", lin(), lin())));
    assert!(matches!(e, PlotError::NoSeries { panel: 1, .. }));
    let e = err(&Figure::new("f").panel(
        LinePlot::new("r", Axis::log10("f"), lin())
            .series(ok())
            .ref_line(RefLine::vertical(-1.0)),
    ));
    assert!(matches!(e, PlotError::BadReference { axis: "x", .. }));
    let e = err(&Figure::new("f").panel(
        LinePlot::new("r", lin(), lin())
            .series(ok())
            .ref_line(RefLine::horizontal(f64::NAN)),
    ));
    assert!(matches!(e, PlotError::BadReference { axis: "y", .. }));
    assert_eq!(
        Series::from_xy("xy", &[1.0, 2.0], &[1.0]).unwrap_err(),
        PlotError::SeriesLengthMismatch {
            series: "xy".into(),
            x: 2,
            y: 1
        }
    );
    // Layout and size.
    let one = || line_fig(lin(), lin(), ok());
    assert!(matches!(
        err(&one().rows(2)),
        PlotError::BadRows {
            rows: 2,
            panels: 1,
            ..
        }
    ));
    assert!(matches!(
        err(&one().rows(0)),
        PlotError::BadRows { rows: 0, .. }
    ));
    assert!(matches!(
        render_png(&one(), 100, 400).unwrap_err(),
        PlotError::BadSize { width: 100, .. }
    ));
    assert!(matches!(
        render_svg(&one(), 600, 7000).unwrap_err(),
        PlotError::BadSize { height: 7000, .. }
    ));
    let many = (0..8).fold(Figure::new("many"), |f, _| {
        f.panel(LinePlot::new("p", lin(), lin()).series(ok()))
    });
    assert!(matches!(
        err(&many),
        PlotError::PanelTooSmall { cols: 8, .. }
    ));
    // Fields.
    let field = |x: Vec<f64>, y: Vec<f64>, v: Vec<f64>| {
        Figure::new("f").panel(FieldImage::new("fld", "u (mm)", x, y, v))
    };
    assert!(matches!(
        err(&field(vec![0.0, 1.0], vec![0.0], vec![1.0, 2.0])),
        PlotError::FieldLengthMismatch {
            x: 2,
            y: 1,
            value: 2,
            ..
        }
    ));
    assert!(matches!(
        err(&field(vec![], vec![], vec![])),
        PlotError::EmptyField { .. }
    ));
    assert!(matches!(
        err(&field(
            vec![0.0, f64::NAN],
            vec![0.0, 1.0],
            vec![f64::NAN, 1.0]
        )),
        PlotError::NoFiniteField { count: 2, .. }
    ));
    let e = err(&Figure::new("f")
        .panel(FieldImage::new("fld", "u", vec![0.0], vec![0.0], vec![1.0]).limit(0.0)));
    assert!(matches!(e, PlotError::BadLimit { .. }));
    assert!(e.to_string().contains("must be finite and > 0"));
}

#[test]
fn degenerate_but_valid_inputs_render() {
    // A single point, a constant series, an all-zero field, a single field node, nodes on a
    // line: all render without error.
    let single = Figure::new("single").panel(
        LinePlot::new("", Axis::linear("x"), Axis::log10("y"))
            .series(Series::new("p", vec![(0.0, 5.0)]).marker(Marker::Triangle)),
    );
    let (_, _, rgb) = decode(&render_png(&single, 600, 400).unwrap());
    assert!(count_color(&rgb, PALETTE[0]) > 10);
    let constant = Figure::new("constant").panel(
        LinePlot::new("", Axis::linear("x"), Axis::linear("y"))
            .series(Series::new("c", vec![(0.0, 3.0), (1.0, 3.0)])),
    );
    render_svg(&constant, 600, 400).unwrap();
    let zeros = Figure::new("zeros").panel(FieldImage::new(
        "z",
        "u (mm)",
        vec![0.0, 1.0, 0.5],
        vec![0.0, 0.0, 0.8],
        vec![0.0; 3],
    ));
    render_png(&zeros, 600, 400).unwrap();
    let one = Figure::new("one").panel(FieldImage::new(
        "o",
        "u (mm)",
        vec![2.0],
        vec![3.0],
        vec![-1.0],
    ));
    render_svg(&one, 600, 400).unwrap();
    let line: Vec<f64> = (0..50).map(|i| i as f64 * 0.1).collect();
    let on_line = Figure::new("line").panel(FieldImage::new(
        "l",
        "u (mm)",
        line.clone(),
        vec![0.0; 50],
        line,
    ));
    render_png(&on_line, 600, 400).unwrap();
}

#[test]
fn data_csv_round_trips_the_plotted_values() {
    let fig = Figure::new("csv")
        .panel(
            LinePlot::new("", Axis::linear("x"), Axis::linear("y"))
                .series(Series::new("a,b", vec![(0.1, 1e-7), (1.0 / 3.0, -2.5e300)])),
        )
        .panel(FieldImage::new(
            "f",
            "u (mm)",
            vec![0.5],
            vec![-0.25],
            vec![1e-9],
        ));
    let csv = fig.data_csv().unwrap();
    let mut rd = csv::Reader::from_reader(csv.as_bytes());
    assert_eq!(
        rd.headers().unwrap(),
        vec!["panel", "series", "x", "y", "value"]
    );
    let rows: Vec<csv::StringRecord> = rd.records().map(|r| r.unwrap()).collect();
    assert_eq!(rows.len(), 3);
    assert_eq!(&rows[0][1], "a,b");
    assert_eq!(rows[1][2].parse::<f64>().unwrap(), 1.0 / 3.0);
    assert_eq!(rows[1][3].parse::<f64>().unwrap(), -2.5e300);
    assert_eq!(&rows[2][0], "2");
    assert_eq!(rows[2][4].parse::<f64>().unwrap(), 1e-9);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    /// Arbitrary values (NaN, ±∞, huge, tiny, negative) on any axis scale never panic: the
    /// renderer returns an image or a typed error.
    #[test]
    fn arbitrary_series_never_panic(
        xs in proptest::collection::vec(prop_oneof![
            Just(f64::NAN), Just(f64::INFINITY), Just(-0.0), Just(1e-300), Just(1e300),
            -1e6f64..1e6, any::<f64>()
        ], 1..40),
        ys in proptest::collection::vec(any::<f64>(), 1..40),
        logx in any::<bool>(),
        logy in any::<bool>(),
        fixed in proptest::option::of((any::<f64>(), any::<f64>())),
    ) {
        let ax = |log: bool| if log { Axis::log10("a") } else { Axis::linear("a") };
        let mut x_axis = ax(logx);
        if let Some((lo, hi)) = fixed {
            x_axis = x_axis.range(lo, hi);
        }
        let pts: Vec<(f64, f64)> = xs.iter().copied().zip(ys.iter().copied().cycle()).collect();
        let fig = Figure::new("prop").panel(
            LinePlot::new("p", x_axis, ax(logy))
                .series(Series::new("s", pts).marker(Marker::Circle).line(LineStyle::Dashed))
                .ref_line(RefLine::vertical(xs[0])),
        );
        let _ = render_png(&fig, 300, 240);
        let _ = render_svg(&fig, 300, 240);
    }

    /// Arbitrary field nodes never panic either.
    #[test]
    fn arbitrary_fields_never_panic(
        nodes in proptest::collection::vec((any::<f64>(), -1e3f64..1e3, any::<f64>()), 1..60),
        limit in proptest::option::of(any::<f64>()),
    ) {
        let mut f = FieldImage::new(
            "f",
            "u",
            nodes.iter().map(|n| n.0).collect(),
            nodes.iter().map(|n| n.1).collect(),
            nodes.iter().map(|n| n.2).collect(),
        );
        f.limit = limit;
        let fig = Figure::new("prop").panel(f);
        let _ = render_png(&fig, 300, 240);
        let _ = render_svg(&fig, 300, 240);
    }
}
