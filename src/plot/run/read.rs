//! Reading back the files of a run that the figures draw: `picks.csv`, `velocities.csv`,
//! `spectra.csv` (written by `mlsm run`/`mlsm analyze`, `crate::io::tables`), the energy series
//! of `run.json` and the `.vtu` snapshots (`crate::io::vtk`). Text in, data out: the caller reads
//! the files and adds their paths to the errors. Each error names the file, the line (1-based)
//! or the data array, and what is allowed.

use std::collections::BTreeMap;

/// Why a run file was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RunFileError {
    /// A CSV file whose header lacks a column the figures need.
    #[error("{file}: header `{found}` lacks the column `{column}`")]
    MissingColumn {
        file: &'static str,
        column: &'static str,
        found: String,
    },
    /// A CSV row that cannot be read.
    #[error("{file} line {line}: {message}")]
    Row {
        file: &'static str,
        line: usize,
        message: String,
    },
    /// A CSV field with a value that is not allowed.
    #[error("{file} line {line}, column `{column}`: `{value}`: expected {allowed}")]
    Field {
        file: &'static str,
        line: usize,
        column: String,
        value: String,
        allowed: &'static str,
    },
    /// A file without data rows.
    #[error("{file} has no data rows")]
    NoRows { file: &'static str },
    /// `run.json` that is not the JSON `mlsm run` writes.
    #[error("run.json: {0}")]
    RunJson(String),
    /// A `.vtu` snapshot that is not the layout `mlsm run` writes.
    #[error("VTK snapshot: {0}")]
    Vtu(String),
}

/// One row of `picks.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct PickRow {
    pub receiver: String,
    /// `surface` or `buried`.
    pub surface: bool,
    /// Distance from the source (mm).
    pub distance_mm: f64,
    /// `P`, `S` or `R`.
    pub wave: String,
    /// Arrival time (µs) when the status is `picked`.
    pub time_us: Option<f64>,
    pub used_in_fit: bool,
}

/// One fitted row of `velocities.csv` (rows with status `no_fit` are skipped).
#[derive(Debug, Clone, PartialEq)]
pub struct FitRow {
    /// `P`, `S`, `R` or `P_surface`.
    pub fit: String,
    /// The receiver group: `surface`, `buried` or `all`.
    pub receivers: String,
    pub velocity_km_s: f64,
    pub se_velocity_km_s: Option<f64>,
    pub intercept_us: f64,
}

impl FitRow {
    /// The wave whose picks the fit used (`P_surface` fits P picks).
    pub fn wave(&self) -> &str {
        self.fit.split('_').next().unwrap_or(&self.fit)
    }
}

/// `spectra.csv`: the frequency grid (MHz) and one normalised amplitude column per receiver.
#[derive(Debug, Clone, PartialEq)]
pub struct SpectraTable {
    pub freq_mhz: Vec<f64>,
    /// (receiver id, component name, amplitudes), in column order.
    pub columns: Vec<(String, String, Vec<f64>)>,
}

/// One energy sample of `run.json` (kN·mm).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EnergySample {
    pub t_us: f64,
    pub total: f64,
    pub kinetic_translation: f64,
    pub kinetic_rotation: f64,
    pub potential: f64,
}

/// A snapshot read from `.vtu`: the time, node positions (mm) and the point-data arrays.
#[derive(Debug, Clone, PartialEq)]
pub struct VtuSnapshot {
    pub time_us: f64,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    /// Scalar point data by name (`ux_mm`, `uy_mm`, `theta_rad`).
    pub point_data: BTreeMap<String, Vec<f64>>,
}

/// A CSV reader over `text` with its header checked for `needed` columns; returns the reader
/// and the index of each needed column.
fn csv_columns<'a>(
    file: &'static str,
    text: &'a str,
    needed: &[&'static str],
) -> Result<(csv::Reader<&'a [u8]>, Vec<usize>), RunFileError> {
    let mut rd = csv::ReaderBuilder::new()
        .has_headers(true)
        .flexible(false)
        .from_reader(text.as_bytes());
    let header = rd
        .headers()
        .map_err(|e| RunFileError::Row {
            file,
            line: 1,
            message: e.to_string(),
        })?
        .clone();
    let mut idx = Vec::with_capacity(needed.len());
    for &c in needed {
        match header.iter().position(|h| h.trim() == c) {
            Some(i) => idx.push(i),
            None => {
                return Err(RunFileError::MissingColumn {
                    file,
                    column: c,
                    found: header.iter().collect::<Vec<_>>().join(","),
                })
            }
        }
    }
    Ok((rd, idx))
}

/// The records of a CSV reader with their 1-based line numbers.
fn records(
    file: &'static str,
    rd: csv::Reader<&[u8]>,
) -> Result<Vec<(usize, csv::StringRecord)>, RunFileError> {
    let mut out = Vec::new();
    for rec in rd.into_records() {
        let rec = rec.map_err(|e| RunFileError::Row {
            file,
            line: e.position().map_or(0, |p| p.line() as usize),
            message: e.to_string(),
        })?;
        let line = rec.position().map_or(0, |p| p.line() as usize);
        out.push((line, rec));
    }
    if out.is_empty() {
        return Err(RunFileError::NoRows { file });
    }
    Ok(out)
}

fn field_number(
    file: &'static str,
    line: usize,
    column: &str,
    v: &str,
) -> Result<f64, RunFileError> {
    match v.trim().parse::<f64>() {
        Ok(x) if x.is_finite() => Ok(x),
        _ => Err(RunFileError::Field {
            file,
            line,
            column: column.to_string(),
            value: v.to_string(),
            allowed: "a finite number",
        }),
    }
}

fn optional_number(
    file: &'static str,
    line: usize,
    column: &str,
    v: &str,
) -> Result<Option<f64>, RunFileError> {
    if v.trim().is_empty() {
        Ok(None)
    } else {
        field_number(file, line, column, v).map(Some)
    }
}

/// Parse `picks.csv`.
pub fn parse_picks_csv(text: &str) -> Result<Vec<PickRow>, RunFileError> {
    const F: &str = "picks.csv";
    let cols = [
        "receiver",
        "kind",
        "distance_mm",
        "wave",
        "status",
        "time_us",
        "used_in_fit",
    ];
    let (rd, ix) = csv_columns(F, text, &cols)?;
    let mut out = Vec::new();
    for (line, r) in records(F, rd)? {
        let get = |k: usize| r.get(ix[k]).unwrap_or("").trim();
        let bad = |k: usize, allowed: &'static str| RunFileError::Field {
            file: F,
            line,
            column: cols[k].to_string(),
            value: get(k).to_string(),
            allowed,
        };
        let surface = match get(1) {
            "surface" => true,
            "buried" => false,
            _ => return Err(bad(1, "`surface` or `buried`")),
        };
        let wave = get(3);
        if !matches!(wave, "P" | "S" | "R") {
            return Err(bad(3, "`P`, `S` or `R`"));
        }
        let time_us = match get(4) {
            "picked" => Some(field_number(F, line, cols[5], get(5))?),
            "no_arrival" | "out_of_window" | "trace_too_short" => None,
            _ => {
                return Err(bad(
                    4,
                    "`picked`, `no_arrival`, `out_of_window` or `trace_too_short`",
                ))
            }
        };
        let used_in_fit = match get(6) {
            "true" => true,
            "false" => false,
            _ => return Err(bad(6, "`true` or `false`")),
        };
        out.push(PickRow {
            receiver: get(0).to_string(),
            surface,
            distance_mm: field_number(F, line, cols[2], get(2))?,
            wave: wave.to_string(),
            time_us,
            used_in_fit,
        });
    }
    Ok(out)
}

/// Parse `velocities.csv`; only fitted rows are returned.
pub fn parse_velocities_csv(text: &str) -> Result<Vec<FitRow>, RunFileError> {
    const F: &str = "velocities.csv";
    let cols = [
        "fit",
        "receivers",
        "status",
        "velocity_km_s",
        "se_velocity_km_s",
        "intercept_us",
    ];
    let (rd, ix) = csv_columns(F, text, &cols)?;
    let mut out = Vec::new();
    for (line, r) in records(F, rd)? {
        let get = |k: usize| r.get(ix[k]).unwrap_or("").trim();
        match get(2) {
            "fitted" => {}
            "no_fit" => continue,
            v => {
                return Err(RunFileError::Field {
                    file: F,
                    line,
                    column: "status".into(),
                    value: v.to_string(),
                    allowed: "`fitted` or `no_fit`",
                })
            }
        }
        let fit = get(0);
        if !matches!(fit, "P" | "S" | "R" | "P_surface") {
            return Err(RunFileError::Field {
                file: F,
                line,
                column: "fit".into(),
                value: fit.to_string(),
                allowed: "`P`, `S`, `R` or `P_surface`",
            });
        }
        let velocity = field_number(F, line, cols[3], get(3))?;
        if velocity <= 0.0 {
            return Err(RunFileError::Field {
                file: F,
                line,
                column: cols[3].into(),
                value: get(3).to_string(),
                allowed: "a velocity > 0 (km/s)",
            });
        }
        out.push(FitRow {
            fit: fit.to_string(),
            receivers: get(1).to_string(),
            velocity_km_s: velocity,
            se_velocity_km_s: optional_number(F, line, cols[4], get(4))?,
            intercept_us: field_number(F, line, cols[5], get(5))?,
        });
    }
    Ok(out)
}

/// Parse `spectra.csv` (`freq_mhz`, then `{id}_{component}_normalised` columns).
pub fn parse_spectra_csv(text: &str) -> Result<SpectraTable, RunFileError> {
    const F: &str = "spectra.csv";
    let (mut rd, _) = csv_columns(F, text, &["freq_mhz"])?;
    let header = rd
        .headers()
        .map_err(|e| RunFileError::Row {
            file: F,
            line: 1,
            message: e.to_string(),
        })?
        .clone();
    if header.get(0).map(str::trim) != Some("freq_mhz") {
        return Err(RunFileError::Row {
            file: F,
            line: 1,
            message: "the first column must be `freq_mhz`".into(),
        });
    }
    let mut columns = Vec::new();
    for h in header.iter().skip(1) {
        let name = h.trim();
        let parsed = name
            .strip_suffix("_normalised")
            .and_then(|s| s.rsplit_once('_'));
        match parsed {
            Some((id, comp)) if !id.is_empty() && !comp.is_empty() => {
                columns.push((id.to_string(), comp.to_string(), Vec::new()))
            }
            _ => {
                return Err(RunFileError::Row {
                    file: F,
                    line: 1,
                    message: format!(
                        "column `{name}`: expected `RECEIVER_COMPONENT_normalised`, e.g. `s01_uy_normalised`"
                    ),
                })
            }
        }
    }
    if columns.is_empty() {
        return Err(RunFileError::Row {
            file: F,
            line: 1,
            message: "no receiver column after `freq_mhz`".into(),
        });
    }
    let mut freq = Vec::new();
    for (line, r) in records(F, rd)? {
        freq.push(field_number(F, line, "freq_mhz", r.get(0).unwrap_or(""))?);
        for (k, c) in columns.iter_mut().enumerate() {
            let v = r.get(k + 1).unwrap_or("");
            c.2.push(field_number(F, line, h_name(&header, k + 1), v)?);
        }
    }
    Ok(SpectraTable {
        freq_mhz: freq,
        columns,
    })
}

fn h_name(h: &csv::StringRecord, k: usize) -> &str {
    h.get(k).unwrap_or("")
}

/// The energy series of `run.json` (`energy.series`); empty when the run sampled none.
pub fn parse_run_json_energy(text: &str) -> Result<Vec<EnergySample>, RunFileError> {
    let v: serde_json::Value =
        serde_json::from_str(text).map_err(|e| RunFileError::RunJson(e.to_string()))?;
    let Some(series) = v.get("energy").and_then(|e| e.get("series")) else {
        return Err(RunFileError::RunJson(
            "no `energy.series` array (the file `mlsm run` writes has one)".into(),
        ));
    };
    let Some(list) = series.as_array() else {
        return Err(RunFileError::RunJson(
            "`energy.series` is not an array".into(),
        ));
    };
    let mut out = Vec::with_capacity(list.len());
    for (k, s) in list.iter().enumerate() {
        let num = |key: &str| -> Result<f64, RunFileError> {
            s.get(key)
                .and_then(serde_json::Value::as_f64)
                .filter(|x| x.is_finite())
                .ok_or_else(|| {
                    RunFileError::RunJson(format!(
                        "energy.series[{k}].{key}: expected a finite number"
                    ))
                })
        };
        out.push(EnergySample {
            t_us: num("t_us")?,
            total: num("total")?,
            kinetic_translation: num("kinetic_translation")?,
            kinetic_rotation: num("kinetic_rotation")?,
            potential: num("potential")?,
        });
    }
    Ok(out)
}

/// The value of attribute `name` in the tag text `tag` (`<DataArray a="1" …>`).
fn attr<'a>(tag: &'a str, name: &str) -> Option<&'a str> {
    let key = format!(" {name}=\"");
    let i = tag.find(&key)? + key.len();
    tag[i..].split('"').next()
}

/// Parse a snapshot `.vtu` in the ASCII layout `mlsm run` writes (`crate::io::vtk`): the
/// `TIME` field, `Points` (x y z per node) and scalar `PointData` arrays.
pub fn parse_vtu(text: &str) -> Result<VtuSnapshot, RunFileError> {
    let err = |m: String| RunFileError::Vtu(m);
    if !text.contains("<VTKFile type=\"UnstructuredGrid\"") {
        return Err(err(
            "not a VTK XML UnstructuredGrid file (expected `<VTKFile type=\"UnstructuredGrid\"`)"
                .into(),
        ));
    }
    let piece = text
        .find("<Piece ")
        .ok_or_else(|| err("no <Piece> element".into()))?;
    let piece_tag = &text[piece..text[piece..].find('>').map_or(text.len(), |e| piece + e)];
    let n: usize = attr(piece_tag, "NumberOfPoints")
        .and_then(|v| v.parse().ok())
        .ok_or_else(|| err("<Piece> has no NumberOfPoints".into()))?;
    let mut time = None;
    let mut points: Option<Vec<f64>> = None;
    let mut point_data = BTreeMap::new();
    let points_start = text.find("<Points>");
    let pd_start = text.find("<PointData");
    let mut at = 0;
    while let Some(k) = text[at..].find("<DataArray") {
        let start = at + k;
        let tag_end = text[start..]
            .find('>')
            .map(|e| start + e)
            .ok_or_else(|| err("unterminated <DataArray> tag".into()))?;
        let tag = &text[start..tag_end];
        let body_end = text[tag_end..]
            .find("</DataArray>")
            .map(|e| tag_end + e)
            .ok_or_else(|| err("a <DataArray> without </DataArray>".into()))?;
        let body = &text[tag_end + 1..body_end];
        at = body_end;
        let name = attr(tag, "Name").unwrap_or("");
        let what = if name.is_empty() {
            "the Points array".to_string()
        } else {
            format!("array {name}")
        };
        if attr(tag, "format") != Some("ascii") {
            return Err(err(format!("{what}: only format=\"ascii\" is read")));
        }
        let values = |expect: usize| -> Result<Vec<f64>, RunFileError> {
            let mut v = Vec::with_capacity(expect);
            for (i, tok) in body.split_ascii_whitespace().enumerate() {
                match tok.parse::<f64>() {
                    Ok(x) if x.is_finite() => v.push(x),
                    _ => {
                        return Err(err(format!(
                            "{what}, value {}: `{tok}` is not a finite number",
                            i + 1
                        )))
                    }
                }
            }
            if v.len() != expect {
                return Err(err(format!(
                    "{what} has {} values; expected {expect} ({n} points)",
                    v.len()
                )));
            }
            Ok(v)
        };
        let comps: usize = attr(tag, "NumberOfComponents")
            .and_then(|c| c.parse().ok())
            .unwrap_or(1);
        if name == "TIME" {
            time = values(1)?.first().copied();
        } else if points_start.is_some_and(|p| start > p) && points.is_none() && name.is_empty() {
            if comps != 3 {
                return Err(err(format!(
                    "the Points array has NumberOfComponents={comps}; expected 3"
                )));
            }
            points = Some(values(3 * n)?);
        } else if pd_start.is_some_and(|p| start > p) && comps == 1 {
            point_data.insert(name.to_string(), values(n)?);
        }
    }
    let time_us = time.ok_or_else(|| err("no TIME field (the snapshot time)".into()))?;
    let pts = points.ok_or_else(|| err("no <Points> array".into()))?;
    let (x, y) = pts.chunks(3).map(|p| (p[0], p[1])).unzip();
    Ok(VtuSnapshot {
        time_us,
        x,
        y,
        point_data,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn picks_and_fits_read_the_written_format() {
        let picks = "receiver,kind,distance_mm,offset_mm,wave,status,time_us,quality,amplitude,used_in_fit\n\
s01,surface,1,1,P,picked,0.73,0.99,0.0001,true\n\
s01,surface,1,1,S,out_of_window,,0,0,true\n\
p00,buried,2.5,,P,picked,1.1,0.9,0.0002,false\n";
        let p = parse_picks_csv(picks).unwrap();
        assert_eq!(p.len(), 3);
        assert_eq!(p[0].time_us, Some(0.73));
        assert_eq!(p[1].time_us, None);
        assert!(!p[2].surface && !p[2].used_in_fit && p[2].distance_mm == 2.5);
        let bad = picks.replace("buried,2.5", "deep,2.5");
        let e = parse_picks_csv(&bad).unwrap_err().to_string();
        assert!(
            e.contains("picks.csv line 4") && e.contains("`kind`") && e.contains("deep"),
            "{e}"
        );
        let e = parse_picks_csv("receiver,kind\n").unwrap_err().to_string();
        assert!(e.contains("lacks the column `distance_mm`"), "{e}");

        let vel = "fit,receivers,status,velocity_km_s,se_velocity_km_s,ci95_low_km_s,ci95_high_km_s,intercept_us,se_intercept_us,r_squared,n_used,reason\n\
P,surface,fitted,4.2,0.38,3.3,5.6,0.58,0.08,0.96,6,\n\
R,surface,no_fit,,,,,,,,,\"R over the surface receivers: span 1, needs 2\"\n";
        let f = parse_velocities_csv(vel).unwrap();
        assert_eq!(f.len(), 1);
        assert_eq!(
            (f[0].wave(), f[0].velocity_km_s, f[0].se_velocity_km_s),
            ("P", 4.2, Some(0.38))
        );
        let e = parse_velocities_csv(&vel.replace("4.2,", "-4.2,"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 2") && e.contains("> 0"), "{e}");
    }

    #[test]
    fn spectra_columns_are_split_into_receiver_and_component() {
        let t = "freq_mhz,s00_uy_normalised,p_1_uy_normalised\n0,0.1,0.2\n0.5,1,0.7\n";
        let s = parse_spectra_csv(t).unwrap();
        assert_eq!(s.freq_mhz, vec![0.0, 0.5]);
        assert_eq!(s.columns[1].0, "p_1");
        assert_eq!(s.columns[1].1, "uy");
        assert_eq!(s.columns[1].2, vec![0.2, 0.7]);
        let e = parse_spectra_csv("freq_mhz,amp\n0,1\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("`amp`"), "{e}");
        let e = parse_spectra_csv(&t.replace("0.7", "x"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("line 3") && e.contains("p_1_uy_normalised"),
            "{e}"
        );
    }

    #[test]
    fn energy_series_of_run_json() {
        let j = r#"{"energy": {"series": [{"t_us": 0.0, "total": 1.0, "kinetic_translation": 0.5, "kinetic_rotation": 0.1, "potential": 0.4}]}}"#;
        let e = parse_run_json_energy(j).unwrap();
        assert_eq!(e[0].potential, 0.4);
        assert!(parse_run_json_energy(r#"{"energy": {"series": []}}"#)
            .unwrap()
            .is_empty());
        let e = parse_run_json_energy(r#"{"energy": {"series": [{"t_us": 0}]}}"#)
            .unwrap_err()
            .to_string();
        assert!(e.contains("energy.series[0].total"), "{e}");
    }

    #[test]
    fn vtu_round_trip_through_the_writer() {
        use crate::lattice::{Domain, Lattice};
        use crate::sim::run::Snapshot;
        let lat = Lattice::new(0.5, Domain::HalfDisc { radius: 3.0 });
        let n = lat.nodes.len();
        let snap = Snapshot {
            requested: 1.25,
            t: 1.25,
            ux: (0..n).map(|k| k as f64 * 1e-7).collect(),
            uy: (0..n).map(|k| -(k as f64) * 3e-7).collect(),
            th: vec![0.0; n],
        };
        let text = crate::io::vtk::snapshot_vtu(&lat, &snap);
        let v = parse_vtu(&text).unwrap();
        assert_eq!(v.time_us, 1.25);
        assert_eq!(v.x.len(), n);
        for (k, &p) in lat.nodes.iter().enumerate() {
            assert_eq!((v.x[k], v.y[k]), lat.position(p));
        }
        assert_eq!(v.point_data["uy_mm"], snap.uy);
        assert_eq!(v.point_data["ux_mm"], snap.ux);
        assert_eq!(v.point_data["theta_rad"], snap.th);
        // A truncated array names the array and the counts.
        let cut = text.replacen("\n-0.0000003\n", "\n", 1);
        let e = parse_vtu(&cut).unwrap_err().to_string();
        assert!(e.contains("array uy_mm") && e.contains("expected"), "{e}");
        let e = parse_vtu("<xml/>").unwrap_err().to_string();
        assert!(e.contains("UnstructuredGrid"), "{e}");
    }
}
