//! `mlsm bench`: node-steps per second of the time stepping on the paper-size model.

use std::time::Instant;

use anyhow::Result;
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
}

pub fn run(a: BenchArgs) -> Result<()> {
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
