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
    write_atomic_with(path, |w| w.write_all(contents))
}

/// Permissions a new output file is opened with, before the umask: `rw-rw-rw-`, so the file
/// ends up as any program's output would (`rw-r--r--` under the usual umask 022), not with
/// the temporary file's private `rw-------`.
#[cfg(unix)]
const OUTPUT_MODE: u32 = 0o666;

/// Write a file atomically from a writer: `fill` streams the contents into a buffered
/// temporary file in the destination directory, which is then synced and renamed into place.
/// The file gets the umask's permissions. A failed `fill` leaves nothing behind.
pub fn write_atomic_with(
    path: &Path,
    fill: impl FnOnce(&mut dyn std::io::Write) -> std::io::Result<()>,
) -> Result<()> {
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let mut builder = tempfile::Builder::new();
    builder.prefix(".mlsm-").suffix(".tmp");
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        // The mode goes to open(2), which applies the umask.
        builder.permissions(std::fs::Permissions::from_mode(OUTPUT_MODE));
    }
    let tmp = builder
        .tempfile_in(dir)
        .with_context(|| format!("cannot create a temporary file in {}", dir.display()))?;
    let mut w = std::io::BufWriter::with_capacity(1 << 16, tmp);
    fill(&mut w)
        .and_then(|_| w.flush())
        .with_context(|| format!("cannot write {}", path.display()))?;
    let tmp = w
        .into_inner()
        .map_err(|e| e.into_error())
        .with_context(|| format!("cannot write {}", path.display()))?;
    tmp.as_file().sync_all().ok();
    tmp.persist(path)
        .map_err(|e| e.error)
        .with_context(|| format!("cannot move the output into place at {}", path.display()))?;
    Ok(())
}

/// Receiver traces as long-format CSV: one row per (time, receiver).
pub fn traces_csv(tr: &Traces) -> String {
    let mut s = Vec::with_capacity(tr.data.len() * 96 + 128);
    // Writing into a Vec cannot fail.
    let _ = write_traces_csv(&mut s, tr);
    String::from_utf8(s).unwrap_or_default()
}

/// The same CSV streamed into `w` (a file or stdout), row by row, without building it in
/// memory: `mlsm run` writes exactly these bytes to traces.csv or to stdout.
pub fn write_traces_csv(w: &mut dyn std::io::Write, tr: &Traces) -> std::io::Result<()> {
    w.write_all(b"time_us,receiver,x_mm,y_mm,offset_mm,ux_mm,uy_mm,theta_rad\n")?;
    let n = tr.receivers.len();
    let mut line = String::with_capacity(192);
    for (k, t) in tr.times.iter().enumerate() {
        for (r, rec) in tr.receivers.iter().enumerate() {
            let [ux, uy, th] = tr.data[k * n + r];
            line.clear();
            let _ = write!(
                line,
                "{t},{},{},{},",
                rec.id, rec.position.0, rec.position.1
            );
            if let Some(o) = rec.offset {
                let _ = write!(line, "{o}");
            }
            let _ = writeln!(line, ",{ux},{uy},{th}");
            w.write_all(line.as_bytes())?;
        }
    }
    Ok(())
}

/// Peak resident memory of this process (bytes), from /proc/self/status `VmHWM`.
pub fn peak_rss_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// Memory the kernel could give this process without swapping (bytes), from /proc/meminfo
/// `MemAvailable`; `None` where that is unknown.
pub fn mem_available_bytes() -> Option<u64> {
    let info = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = info.lines().find(|l| l.starts_with("MemAvailable:"))?;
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
