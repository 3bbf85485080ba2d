//! `mlsm plot`, `mlsm run --plot` and `mlsm analyze --plot` on quick runs of the real binary:
//! which figures are written, their sizes and weights, that each holds a drawn picture with
//! the expected series, and that bad input exits 2 naming the file.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn mlsm() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_mlsm"));
    c.env_remove("MLSM_THREADS");
    c
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// `mlsm run --preset quick --out DIR -q` with extra arguments; panics unless it succeeds.
fn quick_run(dir: &Path, extra: &[&str]) {
    let o = mlsm()
        .args(["run", "--preset", "quick", "--out"])
        .arg(dir)
        .arg("-q")
        .args(extra)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
}

/// `mlsm plot RUN --out OUT` with extra arguments.
fn plot_into(run: &Path, out: &Path, extra: &[&str]) -> Output {
    mlsm()
        .arg("plot")
        .arg(run)
        .arg("--out")
        .arg(out)
        .args(extra)
        .output()
        .unwrap()
}

const ANALYSIS: [&str; 2] = ["--set", "analysis={}"];
const SNAPSHOTS: [&str; 2] = ["--set", "output.snapshots=[2.0,4.0]"];

/// The tableau palette of the figure library: P, S, R (blue, orange, green), then red, purple.
const BLUE: [u8; 3] = [0x1f, 0x77, 0xb4];
const ORANGE: [u8; 3] = [0xff, 0x7f, 0x0e];
const GREEN: [u8; 3] = [0x2c, 0xa0, 0x2c];
const RED: [u8; 3] = [0xd6, 0x27, 0x28];
/// The record section's surface-trace colour.
const TRACE: [u8; 3] = [0x30, 0x30, 0x30];

/// A decoded figure: size, file weight and RGB pixels.
struct Png {
    width: u32,
    height: u32,
    bytes: usize,
    rgb: Vec<u8>,
}

fn load_png(path: &Path) -> Png {
    let data = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut reader = png::Decoder::new(data.as_slice())
        .read_info()
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb, "{}", path.display());
    buf.truncate(info.buffer_size());
    Png {
        width: info.width,
        height: info.height,
        bytes: data.len(),
        rgb: buf,
    }
}

impl Png {
    fn count(&self, c: [u8; 3]) -> usize {
        self.rgb.chunks(3).filter(|p| *p == c).count()
    }
    fn pixels(&self) -> usize {
        self.rgb.len() / 3
    }
    fn non_white(&self) -> usize {
        self.rgb.chunks(3).filter(|p| *p != [255, 255, 255]).count()
    }
    /// Pixels of saturated colour (channels differing by more than 40): the field raster's
    /// reds and blues, the curves' palette colours; not text, frames or grey.
    fn coloured(&self) -> usize {
        self.rgb
            .chunks(3)
            .filter(|p| {
                let (lo, hi) = (p.iter().min().unwrap(), p.iter().max().unwrap());
                hi - lo > 40
            })
            .count()
    }
}

/// A line figure as the reproduction's: 1200 × 800, between 10 KB and 400 KB (results/ holds
/// 46–282 KB), with a drawn picture (more than 3 % of the pixels not white).
fn check_line_figure(path: &Path) -> Png {
    let p = load_png(path);
    assert_eq!((p.width, p.height), (1200, 800), "{}", path.display());
    assert!(
        (10_000..400_000).contains(&p.bytes),
        "{}: {} bytes",
        path.display(),
        p.bytes
    );
    assert!(
        p.non_white() > p.pixels() * 3 / 100,
        "{}: only {} non-white pixels",
        path.display(),
        p.non_white()
    );
    p
}

/// The text elements of an SVG written by the figure library.
fn svg_texts(path: &Path) -> Vec<String> {
    let svg = std::fs::read_to_string(path).unwrap();
    assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
    svg.split("<text ")
        .skip(1)
        .filter_map(|p| p.split_once(">\n").map(|(_, b)| b))
        .map(|b| b.split("\n</text>").next().unwrap_or("").to_string())
        .collect()
}

fn has(texts: &[String], want: &str) -> bool {
    texts.iter().any(|t| t.contains(want))
}

const CAPTION: &str = "d = 0.2 mm, ξ = 0.2, I/I⁰ = 1, ζ = 0, f = 1 MHz";

fn pngs(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".png") || n.ends_with(".svg"))
        .collect();
    v.sort();
    v
}

#[test]
fn plot_of_a_run_without_analysis_or_snapshots() {
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("run");
    quick_run(&run, &[]);
    let o = plot_into(&run, &run, &[]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stderr(&o).contains("no spectra.png"), "{}", stderr(&o));
    assert_eq!(
        pngs(&run),
        vec!["energy.png", "record_section.png", "record_section.svg"]
    );
    let rs = check_line_figure(&run.join("record_section.png"));
    // Seven traces of 1200 px at 2 px width: thousands of trace-coloured pixels, no pick colours.
    assert!(rs.count(TRACE) > 5_000, "{} trace pixels", rs.count(TRACE));
    assert_eq!(rs.count(BLUE) + rs.count(ORANGE) + rs.count(GREEN), 0);
    let t = svg_texts(&run.join("record_section.svg"));
    for want in [
        &format!("Record section, u_y — {CAPTION}") as &str,
        "Time (µs)",
        "Distance from the source (mm)",
        "surface receivers (u_y)",
        "each trace scaled to its peak |u_y|; no analysis (picks.csv) in this run",
    ] {
        assert!(has(&t, want), "record_section.svg lacks {want:?}: {t:?}");
    }
    assert!(!has(&t, "P picks"));
    // Energy: total, kinetic translation and rotation, potential in four palette colours.
    let e = check_line_figure(&run.join("energy.png"));
    for c in [BLUE, ORANGE, GREEN, RED] {
        assert!(e.count(c) > 200, "energy colour {c:?}: {} px", e.count(c));
    }
}

/// The fit's legend text as the figure writes it: the error to two significant digits, the
/// velocity to the same decimal place.
fn legend_speed(v: f64, se: f64) -> String {
    let decimals = (1.0 - se.log10().floor()) as usize;
    format!("{v:.decimals$} ± {se:.decimals$}")
}

#[test]
fn run_plot_with_analysis_and_snapshots_draws_everything_and_plot_redraws_it_identically() {
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("run");
    let mut args = vec!["--plot"];
    args.extend(ANALYSIS);
    args.extend(SNAPSHOTS);
    quick_run(&run, &args);
    let figs = vec![
        "energy.png",
        "record_section.png",
        "record_section.svg",
        "snapshot_00_t1.997us.png",
        "snapshot_01_t3.995us.png",
        "spectra.png",
    ];
    assert_eq!(pngs(&run), figs);

    // Record section: traces, P/S/R picks and moveout lines in their colours; the legend gives
    // the fitted speeds of velocities.csv.
    let rs = check_line_figure(&run.join("record_section.png"));
    for (name, c) in [("P", BLUE), ("S", ORANGE), ("R", GREEN), ("trace", TRACE)] {
        assert!(rs.count(c) > 300, "{name} colour: {} px", rs.count(c));
    }
    let t = svg_texts(&run.join("record_section.svg"));
    for want in ["P picks", "S picks", "R picks", "picks and fitted moveout"] {
        assert!(has(&t, want), "record_section.svg lacks {want:?}");
    }
    let vel = std::fs::read_to_string(run.join("velocities.csv")).unwrap();
    let mut fitted = 0;
    for line in vel.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        if f[2] != "fitted" || f[0] == "P_surface" {
            continue;
        }
        let (v, se): (f64, f64) = (f[3].parse().unwrap(), f[4].parse().unwrap());
        let want = format!("{} fit ({}): {} km/s", f[0], f[1], legend_speed(v, se));
        assert!(has(&t, &want), "record_section.svg lacks {want:?}: {t:?}");
        fitted += 1;
    }
    assert_eq!(fitted, 3, "{vel}");

    // Spectra: one palette colour per receiver (7), the source frequency marked.
    let sp = check_line_figure(&run.join("spectra.png"));
    for c in [BLUE, ORANGE, GREEN, RED] {
        assert!(
            sp.count(c) > 200,
            "spectra colour {c:?}: {} px",
            sp.count(c)
        );
    }

    // Snapshots: 1200 px wide, the half disc (20 × 10 mm) at equal scale; the field raster
    // covers a large part of the picture in the diverging reds and blues.
    for name in ["snapshot_00_t1.997us.png", "snapshot_01_t3.995us.png"] {
        let p = load_png(&run.join(name));
        assert_eq!(p.width, 1200, "{name}");
        assert!(
            (500..=800).contains(&p.height),
            "{name}: height {}",
            p.height
        );
        assert!(
            (10_000..400_000).contains(&p.bytes),
            "{name}: {} bytes",
            p.bytes
        );
        assert!(
            p.coloured() > p.pixels() / 20,
            "{name}: {} coloured pixels of {}",
            p.coloured(),
            p.pixels()
        );
    }

    // `mlsm plot` on the same directory writes the same bytes.
    let again = tmp.path().join("again");
    let o = plot_into(&run, &again, &[]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(pngs(&again), figs);
    for f in &figs {
        assert!(
            std::fs::read(run.join(f)).unwrap() == std::fs::read(again.join(f)).unwrap(),
            "{f} differs between mlsm run --plot and mlsm plot"
        );
    }

    // Another component on one common scale.
    let ux = tmp.path().join("ux");
    let o = plot_into(
        &run,
        &ux,
        &["--component", "ux", "--normalise", "common", "-q"],
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let t = svg_texts(&ux.join("record_section.svg"));
    assert!(
        has(&t, &format!("Record section, u_x — {CAPTION}")),
        "{t:?}"
    );
    assert!(has(&t, "one scale: 0.45 mm of distance ="), "{t:?}");
}

#[test]
fn analyze_plot_draws_with_the_new_results() {
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("run");
    quick_run(&run, &[]);
    let res = tmp.path().join("res");
    let o = mlsm()
        .arg("analyze")
        .arg(&run)
        .arg("--out")
        .arg(&res)
        .args(["--plot", "-q"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(
        pngs(&res),
        vec![
            "energy.png",
            "record_section.png",
            "record_section.svg",
            "spectra.png"
        ]
    );
    assert!(has(&svg_texts(&res.join("record_section.svg")), "P picks"));
    check_line_figure(&res.join("spectra.png"));
    // Nothing was written into the run directory.
    assert!(pngs(&run).is_empty());
}

/// `mlsm plot DIR` fails with exit 2 and a message containing every fragment; no figure is
/// written.
fn assert_bad(dir: &Path, fragments: &[&str]) {
    let out = dir.with_extension("figs");
    let o = plot_into(dir, &out, &[]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    for f in fragments {
        assert!(err.contains(f), "stderr lacks {f:?}: {err}");
    }
    assert!(!out.join("record_section.png").exists());
}

fn copy_run(from: &Path, to: &Path) -> PathBuf {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let p = e.unwrap().path();
        std::fs::copy(&p, to.join(p.file_name().unwrap())).unwrap();
    }
    to.to_path_buf()
}

#[test]
fn bad_input_exits_2_and_names_the_file() {
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("run");
    let mut args = ANALYSIS.to_vec();
    args.extend(SNAPSHOTS);
    quick_run(&run, &args);

    // Not a run: an empty directory, and one that does not exist.
    let empty = tmp.path().join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    assert_bad(
        &empty,
        &[&empty.join("config.toml").display().to_string(), "mlsm run"],
    );
    let missing = tmp.path().join("nowhere");
    assert_bad(&missing, &["nowhere", "is not a directory"]);

    // A missing traces file.
    let d = copy_run(&run, &tmp.path().join("no-traces"));
    std::fs::remove_file(d.join("traces.csv")).unwrap();
    assert_bad(&d, &[&d.join("traces.csv").display().to_string()]);

    // A traces file with a bad field.
    let d = copy_run(&run, &tmp.path().join("bad-traces"));
    let t = std::fs::read_to_string(d.join("traces.csv")).unwrap();
    let mut lines: Vec<&str> = t.lines().collect();
    lines[3] = "0,s02,2,0,2,0,oops,0";
    std::fs::write(d.join("traces.csv"), lines.join("\n")).unwrap();
    assert_bad(&d, &["traces.csv line 4", "uy_mm", "oops"]);

    // A picks file with an unknown status.
    let d = copy_run(&run, &tmp.path().join("bad-picks"));
    let t = std::fs::read_to_string(d.join("picks.csv")).unwrap();
    std::fs::write(d.join("picks.csv"), t.replacen(",picked,", ",maybe,", 1)).unwrap();
    assert_bad(&d, &["picks.csv", "line 2", "`status`", "maybe"]);

    // A snapshot missing, and one truncated.
    let d = copy_run(&run, &tmp.path().join("no-snapshot"));
    std::fs::remove_file(d.join("snapshot_01_t3.995us.vtu")).unwrap();
    assert_bad(&d, &["2 snapshot(s)", "snapshot_01_t"]);
    let d = copy_run(&run, &tmp.path().join("bad-snapshot"));
    let vtu = d.join("snapshot_00_t1.997us.vtu");
    let t = std::fs::read_to_string(&vtu).unwrap();
    let cut = t
        .find("<DataArray type=\"Float64\" Name=\"uy_mm\"")
        .unwrap();
    let body_start = cut + t[cut..].find('\n').unwrap() + 1;
    let second = body_start + t[body_start..].find('\n').unwrap() + 1;
    std::fs::write(&vtu, format!("{}{}", &t[..body_start], &t[second..])).unwrap();
    assert_bad(
        &d,
        &[&vtu.display().to_string(), "array uy_mm has 4580 values"],
    );

    // An unknown component is a usage error.
    let o = mlsm()
        .arg("plot")
        .arg(&run)
        .args(["--component", "uz"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("uz"));
}

#[test]
fn the_readme_picture_is_what_its_command_draws() {
    // README: `mlsm run --preset quick --set 'analysis={}' --out quick --plot`, whose
    // quick/record_section.png is committed as assets/quick_record_section.png.
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("quick");
    quick_run(&run, &["--set", "analysis={}", "--plot"]);
    let readme =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("README.md")).unwrap();
    assert!(readme.contains("mlsm run --preset quick --set 'analysis={}' --out quick --plot"));
    assert!(readme.contains("(assets/quick_record_section.png)"));
    let committed = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/quick_record_section.png");
    assert!(
        std::fs::read(run.join("record_section.png")).unwrap() == std::fs::read(&committed).unwrap(),
        "assets/quick_record_section.png is not what the README's command draws now; regenerate it: \
         mlsm run --preset quick --set 'analysis={{}}' --out quick --plot && \
         cp quick/record_section.png assets/quick_record_section.png"
    );
    check_line_figure(&committed);
}
