//! The restart journal (`--write-restart` / `--read-restart`, the built-in counterpart of
//! Dakota's `-write_restart` / `-read_restart`; docs/dakota-protocol.md §7). Pure: records
//! to text and text to records; `runner::RestartWriter` appends them to the file.
//!
//! Format: JSON Lines. The first line is a header naming the variables and responses; every
//! further line is one completed evaluation: its id, the variables, the ASV sent, and either
//! the response values (after `failure_capture recover`) or `"failed": true` (a failure that
//! aborted the study). Numbers are stored twice, as JSON numbers for people and as the hex
//! bits of the `f64` (`x_bits`, `values_bits`), which are what is read back, so a served
//! evaluation gives the solver the very bits the driver gave.
//!
//! A record ends with `\n`; a last line without it, or one that does not parse, is a record
//! torn by a kill during the write: [`parse_journal`] drops it and says so. A bad line before
//! the last is an error (the file is not a journal, or was edited).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

/// The first line of a journal.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Header {
    /// Format marker and version (1).
    pub mlsm_restart: u32,
    /// Variable descriptors.
    pub variables: Vec<String>,
    /// Response labels.
    pub responses: Vec<String>,
}

/// One completed evaluation.
#[derive(Debug, Clone, PartialEq)]
pub struct Record {
    /// Evaluation id.
    pub eval_id: usize,
    /// The variables.
    pub x: Vec<f64>,
    /// The active set vector sent.
    pub asv: Vec<u8>,
    /// The response values, or `None` for a failure that aborted the study.
    pub values: Option<Vec<f64>>,
}

#[derive(Serialize, Deserialize)]
struct Line {
    eval_id: usize,
    x: Vec<Option<f64>>,
    x_bits: Vec<String>,
    asv: Vec<u8>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    values: Option<Vec<Option<f64>>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    values_bits: Option<Vec<String>>,
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    failed: bool,
}

fn bits(v: &[f64]) -> Vec<String> {
    v.iter().map(|x| format!("{:016x}", x.to_bits())).collect()
}

fn unbits(v: &[String]) -> Option<Vec<f64>> {
    v.iter()
        .map(|s| u64::from_str_radix(s, 16).ok().map(f64::from_bits))
        .collect()
}

/// The header line (with its `\n`).
pub fn header_line(h: &Header) -> String {
    serde_json::to_string(h).unwrap_or_default() + "\n"
}

/// One record as a journal line (with its `\n`). Non-finite numbers are `null` in the
/// readable copy; the bits carry them exactly.
pub fn record_line(r: &Record) -> String {
    let readable = |v: &[f64]| v.iter().map(|x| x.is_finite().then_some(*x)).collect();
    let line = Line {
        eval_id: r.eval_id,
        x: readable(&r.x),
        x_bits: bits(&r.x),
        asv: r.asv.clone(),
        values: r.values.as_deref().map(readable),
        values_bits: r.values.as_deref().map(bits),
        failed: r.values.is_none(),
    };
    serde_json::to_string(&line).unwrap_or_default() + "\n"
}

/// A journal read back.
#[derive(Debug, Clone, PartialEq)]
pub struct Journal {
    /// The header.
    pub header: Header,
    /// The records, in file order.
    pub records: Vec<Record>,
    /// Length in bytes of the valid part (header and whole records), where appending resumes.
    pub valid_len: usize,
    /// Set when a torn last record was dropped: its line number and why.
    pub torn: Option<(usize, String)>,
}

/// Why a journal cannot be read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("line {line}: {message}")]
pub struct JournalError {
    /// 1-based line.
    pub line: usize,
    /// What is wrong.
    pub message: String,
}

fn decode(text: &str) -> Result<Record, String> {
    let l: Line = serde_json::from_str(text).map_err(|e| e.to_string())?;
    let x = unbits(&l.x_bits).ok_or("x_bits are not 16-digit hex numbers")?;
    if x.len() != l.x.len() {
        return Err("x and x_bits differ in length".into());
    }
    let values = match (&l.values_bits, l.failed) {
        (Some(b), false) => Some(unbits(b).ok_or("values_bits are not 16-digit hex numbers")?),
        (None, true) => None,
        _ => return Err("a record needs either values_bits or \"failed\": true".into()),
    };
    Ok(Record {
        eval_id: l.eval_id,
        x,
        asv: l.asv,
        values,
    })
}

/// Read a journal; a torn last record is dropped and reported in [`Journal::torn`].
pub fn parse_journal(text: &str) -> Result<Journal, JournalError> {
    let mut lines: Vec<&str> = text.split_inclusive('\n').collect();
    let mut torn = None;
    let mut valid_len = text.len();
    if let Some(last) = lines.last() {
        let n = lines.len();
        let complete = last.ends_with('\n');
        let bad = if !complete {
            Some("no end of line (the write was cut off)".to_string())
        } else if n > 1 {
            decode(last.trim_end()).err()
        } else {
            None
        };
        if let Some(why) = bad {
            valid_len -= last.len();
            torn = Some((n, why));
            lines.pop();
        }
    }
    let Some(first) = lines.first() else {
        return Err(JournalError {
            line: 1,
            message: match torn {
                Some((_, why)) => format!("the header is incomplete ({why})"),
                None => "the file is empty: no `mlsm_restart` header".into(),
            },
        });
    };
    let header: Header = serde_json::from_str(first.trim_end()).map_err(|e| JournalError {
        line: 1,
        message: format!("not an mlsm restart journal header ({e})"),
    })?;
    if header.mlsm_restart != 1 {
        return Err(JournalError {
            line: 1,
            message: format!(
                "journal format {} is not supported (this mlsm reads format 1)",
                header.mlsm_restart
            ),
        });
    }
    let mut records = Vec::with_capacity(lines.len().saturating_sub(1));
    for (k, l) in lines.iter().enumerate().skip(1) {
        records.push(decode(l.trim_end()).map_err(|m| JournalError {
            line: k + 1,
            message: format!("not a journal record ({m})"),
        })?);
    }
    Ok(Journal {
        header,
        records,
        valid_len,
        torn,
    })
}

/// The exact key of a point (`+0.0` and `-0.0` are the same point).
pub fn point_key(x: &[f64]) -> Vec<u64> {
    x.iter().map(|v| (v + 0.0).to_bits()).collect()
}

/// Journaled evaluations by point and ASV, the first record of each winning (as Dakota's
/// restart serves the first match).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Served {
    map: BTreeMap<ServedKey, Option<Vec<f64>>>,
}

/// A point's exact key and the ASV it was evaluated with.
type ServedKey = (Vec<u64>, Vec<u8>);

impl Served {
    /// From the records of a journal.
    pub fn new(records: &[Record]) -> Self {
        let mut map = BTreeMap::new();
        for r in records {
            map.entry((point_key(&r.x), r.asv.clone()))
                .or_insert_with(|| r.values.clone());
        }
        Served { map }
    }

    /// The journaled outcome at `x` with `asv`: `Some(Some(values))`, `Some(None)` for a
    /// journaled failure, `None` when the point is not in the journal.
    pub fn get(&self, x: &[f64], asv: &[u8]) -> Option<Option<Vec<f64>>> {
        self.map.get(&(point_key(x), asv.to_vec())).cloned()
    }

    /// Number of distinct journaled evaluations.
    pub fn len(&self) -> usize {
        self.map.len()
    }

    /// Whether nothing is journaled.
    pub fn is_empty(&self) -> bool {
        self.map.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn header() -> Header {
        Header {
            mlsm_restart: 1,
            variables: vec!["a".into(), "b".into()],
            responses: vec!["r".into()],
        }
    }

    #[test]
    fn records_round_trip_bit_for_bit() {
        let recs = [
            Record {
                eval_id: 1,
                x: vec![0.1 + 0.2, -0.0],
                asv: vec![1],
                values: Some(vec![f64::NAN, 1e-310, f64::INFINITY]),
            },
            Record {
                eval_id: 2,
                x: vec![1.0 / 3.0, 5.0],
                asv: vec![1],
                values: None,
            },
        ];
        let text: String = std::iter::once(header_line(&header()))
            .chain(recs.iter().map(record_line))
            .collect();
        let j = parse_journal(&text).unwrap();
        assert_eq!(j.torn, None);
        assert_eq!(j.valid_len, text.len());
        assert_eq!(j.records.len(), 2);
        for (a, b) in j.records.iter().zip(&recs) {
            assert_eq!(bits(&a.x), bits(&b.x));
            assert_eq!(a.values.as_deref().map(bits), b.values.as_deref().map(bits));
            assert_eq!((a.eval_id, &a.asv), (b.eval_id, &b.asv));
        }
        let served = Served::new(&j.records);
        assert_eq!(served.get(&[1.0 / 3.0, 5.0], &[1]), Some(None));
        assert_eq!(served.get(&[1.0 / 3.0, 5.0], &[3]), None);
        assert!(served.get(&[0.30000000000000004, 0.0], &[1]).is_some());
    }

    /// Every cut of the last record, at any byte, is dropped with a reason; the records before
    /// it survive and `valid_len` is where the cut record began.
    #[test]
    fn a_torn_last_record_is_dropped_at_any_byte() {
        let good = header_line(&header())
            + &record_line(&Record {
                eval_id: 1,
                x: vec![1.0, 2.0],
                asv: vec![1],
                values: Some(vec![3.0]),
            });
        let last = record_line(&Record {
            eval_id: 2,
            x: vec![1.5, 2.0],
            asv: vec![1],
            values: Some(vec![4.0]),
        });
        for cut in 1..last.len() {
            let text = good.clone() + &last[..cut];
            let j = parse_journal(&text).unwrap();
            assert_eq!(j.records.len(), 1, "cut at {cut}");
            assert_eq!(j.valid_len, good.len());
            assert_eq!(j.torn.as_ref().map(|t| t.0), Some(3));
        }
        let j = parse_journal(&(good.clone() + &last)).unwrap();
        assert_eq!(j.records.len(), 2);
    }

    #[test]
    fn a_bad_line_before_the_last_is_an_error() {
        let text = header_line(&header()) + "{\"eval_id\": 1}\n" + "garbage\n";
        // The last line is dropped as torn, the bad one before it is an error.
        let e = parse_journal(&text).unwrap_err();
        assert_eq!(e.line, 2);
        assert!(parse_journal("").is_err());
        assert!(
            parse_journal("{\"mlsm_restart\": 2, \"variables\": [], \"responses\": []}\n")
                .unwrap_err()
                .message
                .contains("format 2")
        );
    }
}
