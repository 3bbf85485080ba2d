//! `mlsm bench`: node-steps per second of the time stepping on the paper-size model.

use std::time::Instant;

use anyhow::{Context, Result};
use clap::Args;
use serde_json::json;

use super::{ConfigSource, InputError};
use crate::io::peak_rss_bytes;
use crate::sim::Simulation;

#[derive(Args, Debug)]
pub struct BenchArgs {
    #[command(flatten)]
    pub source: ConfigSource,
    /// Thread count to measure (default: 1 and 2).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Time steps to time.
    #[arg(long, default_value_t = 1000)]
    pub steps: u64,
    /// Repetitions; the best is reported.
    #[arg(long, default_value_t = 3)]
    pub repeat: u32,
    /// One JSON object per thread count instead of text.
    #[arg(long)]
    pub json: bool,
    /// Measure the Dakota driver's per-evaluation overhead instead (everything but the time
    /// stepping: process start, parsing, lattice build and Δt_cr, set-up, analysis, writing).
    #[arg(long)]
    pub driver_overhead: bool,
    /// Draw the scaling figure from a CSV written by `scripts/bench-scaling` (columns kernel,
    /// threads, radius_d, nodes, steps, node_steps_per_s, simd) instead of measuring; needs -o.
    #[arg(long, value_name = "CSV")]
    pub plot_scaling: Option<std::path::PathBuf>,
    /// The PNG that --plot-scaling writes.
    #[arg(
        short = 'o',
        long = "out",
        value_name = "PNG",
        requires = "plot_scaling"
    )]
    pub out: Option<std::path::PathBuf>,
}

pub fn run(a: BenchArgs) -> Result<()> {
    if let Some(csv) = &a.plot_scaling {
        let Some(png) = &a.out else {
            return Err(InputError("--plot-scaling needs -o PNG".into()).into());
        };
        return plot_scaling(csv, png);
    }
    if a.driver_overhead {
        return driver_overhead(&a);
    }
    let mut src = a.source.clone();
    // Damping on, as in the paper's runs.
    if src.config.is_none() && src.preset.is_none() {
        src.preset = Some("paper-table2".into());
    }
    let setup = src.load("paper-table2")?;
    let counts: Vec<usize> = match a.threads {
        Some(0) => return Err(InputError("--threads must be ≥ 1".into()).into()),
        Some(n) => vec![n],
        None => vec![1, 2],
    };
    if a.steps == 0 || a.repeat == 0 {
        return Err(InputError("--steps and --repeat must be ≥ 1".into()).into());
    }
    for threads in counts {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()?;
        let (best, nodes, simd) = pool.install(|| {
            let mut sim = Simulation::new(setup.model());
            // Every node in motion, as in a run once the wave has spread and as in the C
            // reference kernel: a field of zeros would be faster than any real run.
            sim.set_state(|x, y| {
                (
                    [0.0; 3],
                    [
                        1e-3 * hash01(x, y, 1),
                        1e-3 * hash01(x, y, 2),
                        1e-2 * hash01(x, y, 3),
                    ],
                )
            });
            for _ in 0..20 {
                sim.step();
            }
            let mut best = f64::INFINITY;
            for _ in 0..a.repeat {
                let t = Instant::now();
                for _ in 0..a.steps {
                    sim.step();
                }
                best = best.min(t.elapsed().as_secs_f64());
            }
            (best, sim.lattice.node_count(), sim.simd_name())
        });
        let rate = nodes as f64 * a.steps as f64 / best;
        let rss = peak_rss_bytes();
        if a.json {
            println!(
                "{}",
                json!({"threads": threads, "nodes": nodes, "steps": a.steps, "seconds": best,
                       "node_steps_per_s": rate, "zeta": setup.zeta, "simd": simd,
                       "peak_rss_bytes": rss})
            );
        } else {
            println!(
                "threads {threads}: {nodes} nodes × {} steps in {best:.3} s = {:.1} M node-steps/s (ζ = {}, {}, peak RSS {:.1} MB)",
                a.steps,
                rate / 1e6,
                setup.zeta,
                simd,
                rss.unwrap_or(0) as f64 / 1e6
            );
        }
    }
    Ok(())
}

/// A reproducible value in [−½, ½) from a position and a salt (splitmix64 of the bits).
fn hash01(x: f64, y: f64, salt: u64) -> f64 {
    let mut z =
        x.to_bits() ^ y.to_bits().rotate_left(32) ^ salt.wrapping_mul(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^= z >> 31;
    (z >> 11) as f64 / (1u64 << 53) as f64 - 0.5
}

/// The main copper deck's base configuration (the paper model, the buried ray, the phase
/// response), compiled in so the benchmark measures exactly what that deck's driver does.
const OVERHEAD_BASE: &str = include_str!("../../dakota/copper.toml");

fn driver_overhead(a: &BenchArgs) -> Result<()> {
    use crate::dakota::params::parse_parameters;
    use crate::dakota::results::{write_results, Responses};
    use crate::driver::Driver;
    let base = OVERHEAD_BASE;
    let params = "                                          3 variables\n                      6.000000000000000e-02 zeta\n                      2.000000000000000e-01 xi\n                      4.000000000000000e-02 inertia\n                                          1 functions\n                                          1 ASV_1:least_sq_term_1\n                                          3 derivative_variables\n                                          1 DVV_1:zeta\n                                          2 DVV_2:xi\n                                          3 DVV_3:inertia\n                                          0 analysis_components\n                                          1 eval_id\n                                          0 metadata\n";
    let reps = a.repeat.max(1) as usize * 5;
    let dir = tempfile::tempdir()?;
    // Traces to analyse come from one untimed run.
    let driver = Driver::new(base, "overhead")?;
    let vals = [
        ("damping.zeta".to_string(), 0.06),
        ("lattice.stiffness_ratio".to_string(), 0.2),
        ("lattice.inertia".to_string(), 0.04),
    ];
    let setup = driver.setup_at(&vals)?.map_err(anyhow::Error::msg)?;
    let out = setup.run(|_, _| {})?;
    let mut best = [f64::INFINITY; 6];
    for _ in 0..reps {
        let t = Instant::now();
        let d = Driver::new(base, "overhead")?;
        let t1 = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let evals = parse_parameters(params).map_err(anyhow::Error::msg)?;
        let t2 = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let s = d.setup_at(&vals)?.map_err(anyhow::Error::msg)?;
        let t3 = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let sim = Simulation::new(s.model());
        let t4 = t.elapsed().as_secs_f64();
        drop(sim);
        let t = Instant::now();
        // What the driver does with a finished run (analysis, responses), exactly.
        let values = d
            .values_from_traces(&s, &out.traces)?
            .map_err(anyhow::Error::msg)?;
        let t5 = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let mut r = Responses::for_evaluation(&evals[0]);
        for (f, v) in r.functions.iter_mut().zip(&values) {
            f.value = Some(*v);
        }
        let body = write_results(&r, crate::dakota::results::ResultsFormat::Standard)
            .map_err(anyhow::Error::msg)?;
        crate::io::write_atomic(&dir.path().join("results.out"), body.as_bytes())?;
        let t6 = t.elapsed().as_secs_f64();
        for (b, v) in best.iter_mut().zip([t1, t2, t3, t4, t5, t6]) {
            *b = b.min(v);
        }
    }
    // Process start and exit of this binary.
    let exe = std::env::current_exe()?;
    let mut start = f64::INFINITY;
    for _ in 0..reps {
        let t = Instant::now();
        std::process::Command::new(&exe).arg("--version").output()?;
        start = start.min(t.elapsed().as_secs_f64());
    }
    let names = [
        "base config + [dakota]",
        "parameters file",
        "setup: lattice + Δt_cr",
        "simulation set-up",
        "analysis + phase + resp.",
        "results write",
    ];
    let total: f64 = best.iter().sum::<f64>() + start;
    if a.json {
        let mut m = serde_json::Map::new();
        m.insert("process_start_ms".into(), json!(start * 1e3));
        for (n, b) in names.iter().zip(best) {
            m.insert(format!("{n}_ms"), json!(b * 1e3));
        }
        m.insert("total_ms".into(), json!(total * 1e3));
        m.insert("nodes".into(), json!(setup.lattice.node_count()));
        println!("{}", serde_json::Value::Object(m));
    } else {
        println!(
            "Dakota driver overhead per evaluation, paper model ({} nodes), best of {reps}:",
            setup.lattice.node_count()
        );
        println!("  {:<26} {:>7.2} ms", "process start + exit", start * 1e3);
        for (n, b) in names.iter().zip(best) {
            println!("  {n:<26} {:>7.2} ms", b * 1e3);
        }
        println!(
            "  {:<26} {:>7.2} ms (time stepping excluded)",
            "total",
            total * 1e3
        );
    }
    Ok(())
}

/// One row of the scaling CSV.
#[derive(Debug, serde::Deserialize)]
struct ScalingRow {
    kernel: String,
    threads: usize,
    nodes: u64,
    node_steps_per_s: f64,
}

/// The scaling figure: node-steps/s against nodes for each kernel and thread count, and the
/// ratio mlsm/C at each size.
fn plot_scaling(csv_path: &std::path::Path, png: &std::path::Path) -> Result<()> {
    use crate::plot::{Axis, LinePlot, LineStyle, Marker, RefLine, Series, PALETTE};
    use std::collections::BTreeMap;
    let name = csv_path.display();
    let text = std::fs::read_to_string(csv_path).with_context(|| format!("cannot read {name}"))?;
    let mut rd = csv::Reader::from_reader(text.as_bytes());
    // (kernel, threads) → nodes → rate
    let mut rates: BTreeMap<(String, usize), BTreeMap<u64, f64>> = BTreeMap::new();
    for (k, row) in rd.deserialize::<ScalingRow>().enumerate() {
        let row = row.map_err(|e| InputError(format!("{name}: record {}: {e}", k + 1)))?;
        if row.kernel != "c" && row.kernel != "mlsm" {
            return Err(InputError(format!(
                "{name}: record {}: kernel {:?}: allowed are \"c\" and \"mlsm\"",
                k + 1,
                row.kernel
            ))
            .into());
        }
        if !(row.node_steps_per_s.is_finite() && row.node_steps_per_s > 0.0 && row.nodes > 0) {
            return Err(InputError(format!(
                "{name}: record {}: nodes and node_steps_per_s must be positive",
                k + 1
            ))
            .into());
        }
        rates
            .entry((row.kernel, row.threads))
            .or_default()
            .insert(row.nodes, row.node_steps_per_s);
    }
    if rates.is_empty() {
        return Err(InputError(format!("{name}: no records")).into());
    }
    let threads: Vec<usize> = {
        let mut t: Vec<usize> = rates.keys().map(|k| k.1).collect();
        t.sort_unstable();
        t.dedup();
        t
    };
    let mut speed = LinePlot::new(
        "Time stepping against model size",
        Axis::log10("nodes"),
        Axis::log10("M node-steps/s"),
    )
    .grid(true);
    let mut ratio = LinePlot::new(
        "mlsm / C, same size and threads",
        Axis::log10("nodes"),
        Axis::linear("ratio"),
    )
    .grid(true)
    .ref_line(RefLine::horizontal(1.0));
    for (ti, &t) in threads.iter().enumerate() {
        let colour = PALETTE[ti % PALETTE.len()];
        let c = rates.get(&("c".to_string(), t));
        let m = rates.get(&("mlsm".to_string(), t));
        for (kernel, data, line, marker) in [
            ("C", c, LineStyle::Dashed, Marker::Square),
            ("mlsm", m, LineStyle::Solid, Marker::Circle),
        ] {
            if let Some(d) = data {
                let pts = d.iter().map(|(&n, &r)| (n as f64, r / 1e6)).collect();
                speed = speed.series(
                    Series::new(
                        format!("{kernel}, {t} thread{}", if t == 1 { "" } else { "s" }),
                        pts,
                    )
                    .line(line)
                    .marker(marker)
                    .color(colour),
                );
            }
        }
        if let (Some(c), Some(m)) = (c, m) {
            // The script writes mlsm's node count on both kernels' rows, so sizes pair by key.
            let pts: Vec<(f64, f64)> = m
                .iter()
                .filter_map(|(n, &rm)| c.get(n).map(|&rc| (*n as f64, rm / rc)))
                .collect();
            ratio = ratio.series(
                Series::new(format!("{t} thread{}", if t == 1 { "" } else { "s" }), pts)
                    .marker(Marker::Circle)
                    .color(colour),
            );
        }
    }
    let fig = crate::plot::Figure::new("mlsm bench and the C reference kernel")
        .panel(speed)
        .panel(ratio)
        .rows(1);
    let bytes =
        crate::plot::render_png(&fig, 1400, 560).context("cannot draw the scaling figure")?;
    crate::io::write_atomic(png, &bytes)?;
    eprintln!("wrote {}", png.display());
    Ok(())
}
