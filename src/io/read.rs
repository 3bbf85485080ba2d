//! Reading `traces.csv` back (the long format written by [`super::traces_csv`]), so that
//! `mlsm analyze` can re-run the analysis on an earlier run.
//!
//! Format: the header `time_us,receiver,x_mm,y_mm,offset_mm,ux_mm,uy_mm,theta_rad`, then one
//! row per (time, receiver), all receivers of one time in the same order, times increasing by
//! a constant sample interval (to 1e-6 of it). `offset_mm` is empty for receivers off the
//! surface line. Every field is checked; errors name the line (1-based), the column and what
//! is allowed. Text in, data out: no file access here.

use crate::config::Setup;
use crate::sim::run::Traces;

/// The header `traces.csv` must start with.
pub const TRACES_HEADER: &str = "time_us,receiver,x_mm,y_mm,offset_mm,ux_mm,uy_mm,theta_rad";

/// A receiver as recorded in `traces.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct TraceReceiver {
    pub id: String,
    /// Snapped position (mm).
    pub position: (f64, f64),
    /// Offset along the surface line (mm).
    pub offset: Option<f64>,
}

/// The contents of `traces.csv`: `data[s * n + r] = [u_x (mm), u_y (mm), θ (rad)]` at `times[s]` (µs).
#[derive(Debug, Clone, PartialEq)]
pub struct TraceTable {
    pub times: Vec<f64>,
    pub receivers: Vec<TraceReceiver>,
    pub data: Vec<[f64; 3]>,
}

/// Why `traces.csv` (or its match with `config.toml`) was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ReadError {
    #[error("traces.csv is empty: expected the header `{TRACES_HEADER}`")]
    Empty,
    #[error("traces.csv line 1: header `{found}`: expected `{TRACES_HEADER}`")]
    Header { found: String },
    #[error("traces.csv line {line}: {found} fields: expected 8 ({TRACES_HEADER})")]
    FieldCount { line: usize, found: usize },
    #[error("traces.csv line {line}, column `{column}`: `{value}`: {allowed}")]
    Field {
        line: usize,
        column: &'static str,
        value: String,
        allowed: &'static str,
    },
    #[error("traces.csv line {line}: {message}")]
    Layout { line: usize, message: String },
    #[error("traces.csv has no data rows")]
    NoRows,
    #[error("traces.csv does not match config.toml: {0}")]
    Mismatch(String),
}

fn number(
    line: usize,
    column: &'static str,
    v: &str,
    allowed: &'static str,
) -> Result<f64, ReadError> {
    match v.trim().parse::<f64>() {
        Ok(x) if x.is_finite() => Ok(x),
        _ => Err(ReadError::Field {
            line,
            column,
            value: v.to_string(),
            allowed,
        }),
    }
}

/// Parse the text of a `traces.csv`.
pub fn parse_traces_csv(text: &str) -> Result<TraceTable, ReadError> {
    let mut lines = text.lines().enumerate();
    let header = loop {
        match lines.next() {
            None => return Err(ReadError::Empty),
            Some((_, l)) if l.trim().is_empty() => continue,
            Some((_, l)) => break l.trim().trim_start_matches('\u{feff}'),
        }
    };
    if header != TRACES_HEADER {
        return Err(ReadError::Header {
            found: header.to_string(),
        });
    }
    let mut times: Vec<f64> = Vec::new();
    let mut receivers: Vec<TraceReceiver> = Vec::new();
    let mut data: Vec<[f64; 3]> = Vec::new();
    // Position within the current time block.
    let mut slot = 0usize;
    let mut first_block = true;
    for (k, raw) in lines {
        let line = k + 1;
        let l = raw.trim_end_matches('\r');
        if l.trim().is_empty() {
            continue;
        }
        let f: Vec<&str> = l.split(',').collect();
        if f.len() != 8 {
            return Err(ReadError::FieldCount {
                line,
                found: f.len(),
            });
        }
        let t = number(line, "time_us", f[0], "a finite time (µs)")?;
        let id = f[1].trim();
        if id.is_empty() {
            return Err(ReadError::Field {
                line,
                column: "receiver",
                value: String::new(),
                allowed: "a receiver id",
            });
        }
        let x = number(line, "x_mm", f[2], "a finite position (mm)")?;
        let y = number(line, "y_mm", f[3], "a finite position (mm)")?;
        let offset = if f[4].trim().is_empty() {
            None
        } else {
            Some(number(
                line,
                "offset_mm",
                f[4],
                "empty or a finite offset (mm)",
            )?)
        };
        let ux = number(line, "ux_mm", f[5], "a finite displacement (mm)")?;
        let uy = number(line, "uy_mm", f[6], "a finite displacement (mm)")?;
        let th = number(line, "theta_rad", f[7], "a finite rotation (rad)")?;
        let new_block = times.last().is_none_or(|&last| t != last);
        if new_block {
            if let Some(&last) = times.last() {
                if first_block {
                    first_block = false;
                }
                if slot != receivers.len() {
                    return Err(ReadError::Layout {
                        line,
                        message: format!(
                            "time {t} µs starts before the {} receivers of time {last} µs are complete ({slot} given)",
                            receivers.len()
                        ),
                    });
                }
                if t <= last {
                    return Err(ReadError::Layout {
                        line,
                        message: format!("time {t} µs does not increase (previous {last} µs)"),
                    });
                }
            }
            times.push(t);
            slot = 0;
        }
        if first_block {
            if receivers.iter().any(|r| r.id == id) {
                return Err(ReadError::Layout {
                    line,
                    message: format!("receiver {id} appears twice at time {t} µs"),
                });
            }
            receivers.push(TraceReceiver {
                id: id.to_string(),
                position: (x, y),
                offset,
            });
        } else {
            let Some(expect) = receivers.get(slot) else {
                return Err(ReadError::Layout {
                    line,
                    message: format!(
                        "more than the {} receivers of the first time at time {t} µs",
                        receivers.len()
                    ),
                });
            };
            if expect.id != id || expect.position != (x, y) || expect.offset != offset {
                return Err(ReadError::Layout {
                    line,
                    message: format!(
                        "receiver {id} at ({x}, {y}) mm where the first time block has {} at ({}, {}) mm in this place",
                        expect.id, expect.position.0, expect.position.1
                    ),
                });
            }
        }
        data.push([ux, uy, th]);
        slot += 1;
    }
    if times.is_empty() {
        return Err(ReadError::NoRows);
    }
    if slot != receivers.len() {
        return Err(ReadError::Layout {
            line: text.lines().count(),
            message: format!(
                "the last time {} µs has {slot} of the {} receivers",
                times.last().copied().unwrap_or(0.0),
                receivers.len()
            ),
        });
    }
    if times.len() >= 2 {
        let dt = times[1] - times[0];
        for (s, t) in times.iter().enumerate() {
            let expected = times[0] + s as f64 * dt;
            if (t - expected).abs() > 1e-6 * dt {
                return Err(ReadError::Layout {
                    line: 2 + s * receivers.len(),
                    message: format!(
                        "time {t} µs breaks the constant sample interval {dt} µs (expected {expected} µs)"
                    ),
                });
            }
        }
    }
    Ok(TraceTable {
        times,
        receivers,
        data,
    })
}

/// Attach a table to the receivers of the run's `setup` (from its `config.toml`): the ids
/// must be the same, in the same order, at the same snapped positions (to 1e-9 mm).
pub fn traces_for_setup(table: TraceTable, setup: &Setup) -> Result<Traces, ReadError> {
    let mismatch = |m: String| Err(ReadError::Mismatch(m));
    if table.receivers.len() != setup.receivers.len() {
        return mismatch(format!(
            "traces.csv has {} receivers, config.toml {}",
            table.receivers.len(),
            setup.receivers.len()
        ));
    }
    for (a, b) in table.receivers.iter().zip(&setup.receivers) {
        let close = |u: f64, v: f64| (u - v).abs() <= 1e-9 * (1.0 + u.abs().max(v.abs()));
        if a.id != b.id || !close(a.position.0, b.position.0) || !close(a.position.1, b.position.1)
        {
            return mismatch(format!(
                "receiver {} at ({}, {}) mm in traces.csv, but config.toml has {} at ({}, {}) mm there",
                a.id, a.position.0, a.position.1, b.id, b.position.0, b.position.1
            ));
        }
    }
    Ok(Traces {
        times: table.times,
        receivers: setup.receivers.clone(),
        data: table.data,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const OK: &str = "time_us,receiver,x_mm,y_mm,offset_mm,ux_mm,uy_mm,theta_rad\n\
0,s00,0,0,0,0,1e-6,0\n0,p00,1,-2,,0,0,0\n\
0.02,s00,0,0,0,0.5,2e-6,0.1\n0.02,p00,1,-2,,3,4,5\n";

    #[test]
    fn reads_the_written_format() {
        let t = parse_traces_csv(OK).unwrap();
        assert_eq!(t.times, vec![0.0, 0.02]);
        assert_eq!(t.receivers.len(), 2);
        assert_eq!(t.receivers[1].offset, None);
        assert_eq!(t.receivers[0].offset, Some(0.0));
        assert_eq!(t.data[3], [3.0, 4.0, 5.0]);
    }

    #[test]
    fn errors_name_line_and_column() {
        let e = parse_traces_csv("").unwrap_err();
        assert_eq!(e, ReadError::Empty);
        let e = parse_traces_csv("time,receiver\n").unwrap_err().to_string();
        assert!(e.contains("line 1") && e.contains(TRACES_HEADER), "{e}");
        let bad = OK.replace("0.02,p00,1,-2,,3,4,5", "0.02,p00,1,-2,,3,x,5");
        let e = parse_traces_csv(&bad).unwrap_err().to_string();
        assert!(
            e.contains("line 5") && e.contains("uy_mm") && e.contains("`x`"),
            "{e}"
        );
        let bad = OK.replace("0.02,p00,1,-2,,3,4,5", "0.02,p00,1,-2,,3,NaN,5");
        assert!(parse_traces_csv(&bad)
            .unwrap_err()
            .to_string()
            .contains("finite"));
        let bad = OK.replace("0.02,p00,1,-2,,3,4,5\n", "");
        let e = parse_traces_csv(&bad).unwrap_err().to_string();
        assert!(e.contains("1 of the 2 receivers"), "{e}");
        let bad = OK.replace("0.02,p00", "0.02,p01");
        let e = parse_traces_csv(&bad).unwrap_err().to_string();
        assert!(e.contains("line 5") && e.contains("p01"), "{e}");
        let bad = OK.replace("0.02,", "0,");
        let e = parse_traces_csv(&bad).unwrap_err().to_string();
        assert!(e.contains("twice"), "{e}");
        let bad = format!("{OK}0.05,s00,0,0,0,0,0,0\n0.05,p00,1,-2,,0,0,0\n");
        let e = parse_traces_csv(&bad).unwrap_err().to_string();
        assert!(e.contains("sample interval"), "{e}");
        let bad = OK.replace(",0,1e-6,0\n", ",0,1e-6\n");
        assert!(matches!(
            parse_traces_csv(&bad).unwrap_err(),
            ReadError::FieldCount { line: 2, found: 7 }
        ));
        let e = parse_traces_csv(TRACES_HEADER).unwrap_err();
        assert_eq!(e, ReadError::NoRows);
    }
}
