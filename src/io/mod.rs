//! File output: atomic writes and the CSV, JSON and VTK formats.
//!
//! Every file is written to a temporary file in the destination directory and renamed into
//! place, so a reader (a user, a script, Dakota) never sees a partial file.

pub mod read;
pub mod tables;
pub mod vtk;

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::Path;

use anyhow::{Context, Result};

use crate::analysis::Analysis;
use crate::signal::Pick;
use crate::sim::run::Traces;

/// Write `contents` to `path` atomically (temp file in the same directory, fsync, rename).
pub fn write_atomic(path: &Path, contents: &[u8]) -> Result<()> {
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let mut tmp = tempfile::Builder::new()
        .prefix(".mlsm-")
        .suffix(".tmp")
        .tempfile_in(dir)
        .with_context(|| format!("cannot create a temporary file in {}", dir.display()))?;
    tmp.write_all(contents)
        .with_context(|| format!("cannot write {}", path.display()))?;
    tmp.as_file().sync_all().ok();
    tmp.persist(path)
        .map_err(|e| e.error)
        .with_context(|| format!("cannot move the output into place at {}", path.display()))?;
    Ok(())
}

/// Receiver traces as long-format CSV: one row per (time, receiver).
pub fn traces_csv(tr: &Traces) -> String {
    let mut s = String::with_capacity(tr.data.len() * 96 + 128);
    s.push_str("time_us,receiver,x_mm,y_mm,offset_mm,ux_mm,uy_mm,theta_rad\n");
    let n = tr.receivers.len();
    for (k, t) in tr.times.iter().enumerate() {
        for (r, rec) in tr.receivers.iter().enumerate() {
            let [ux, uy, th] = tr.data[k * n + r];
            let off = rec.offset.map(|o| o.to_string()).unwrap_or_default();
            let _ = writeln!(
                s,
                "{t},{},{},{},{off},{ux},{uy},{th}",
                rec.id, rec.position.0, rec.position.1
            );
        }
    }
    s
}

/// Peak resident memory of this process (bytes), from /proc/self/status `VmHWM`.
pub fn peak_rss_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// Picks as CSV: one row per receiver and wave; `time_us` is empty unless `status` is `picked`.
/// `kind` is `surface` or `buried`; `used_in_fit` says whether the pick feeds the velocity fit
/// of its wave (P and S: the P/S group; R: every surface receiver).
pub fn picks_csv(an: &Analysis) -> String {
    let mut s = String::from(
        "receiver,kind,distance_mm,offset_mm,wave,status,time_us,quality,amplitude,used_in_fit\n",
    );
    let name = |v: serde_json::Result<serde_json::Value>| {
        v.ok()
            .and_then(|v| v.as_str().map(String::from))
            .unwrap_or_default()
    };
    for r in &an.receivers {
        let mut waves = vec![("P", r.p, r.in_ps_fit), ("S", r.s, r.in_ps_fit)];
        if let Some(rp) = r.r {
            waves.push(("R", rp, true));
        }
        for (wave, p, used) in waves {
            let p: Pick = p;
            let _ = writeln!(
                s,
                "{},{},{},{},{wave},{},{},{},{},{used}",
                r.id,
                name(serde_json::to_value(r.kind)),
                r.distance_mm,
                r.offset_mm.map(|o| o.to_string()).unwrap_or_default(),
                name(serde_json::to_value(p.status)),
                p.time_us.map(|t| t.to_string()).unwrap_or_default(),
                p.quality,
                p.amplitude
            );
        }
    }
    s
}
