//! Calibration data files (`calibration_data_file` / `scalar_data_file`).
//!
//! Layout per experiment row (Dakota reference manual,
//! `responses calibration_terms calibration_data_file`; docs/dakota-protocol.md §4,
//! experiments k03, k04, k07):
//! `[exp_id] y_1 .. y_N [σ²_t for every term t with variance type 'scalar']`.
//! `annotated` files start with one header line (e.g. `%exp_id y1 y2`) and
//! carry the `exp_id` column; `freeform` files hold numbers only;
//! `custom_annotated` selects `header` and `exp_id` separately.
//!
//! This reader is line based: one non-blank line is one experiment (Dakota
//! writes and documents the files that way). Values must be finite numbers
//! and variances must be `> 0`.

use super::error::{DeckError, DeckErrorKind};
use super::types::{CalibrationResponses, DataFileFormat, ExperimentData, VarianceType};

const KW: &str = "calibration data";

fn data_err(kind: DeckErrorKind, line: usize, message: impl Into<String>) -> DeckError {
    DeckError::new(kind, line, KW, message)
}

/// Read `n_experiments` rows of `n_cols` numbers; returns (line, values).
fn read_rows(
    text: &str,
    format: DataFileFormat,
    n_cols: usize,
    n_experiments: usize,
    columns: &str,
) -> Result<Vec<(usize, Vec<f64>)>, DeckError> {
    if n_cols == 0 || n_experiments == 0 {
        return Err(data_err(
            DeckErrorKind::Data,
            0,
            "the number of calibration terms and of experiments must both be at least 1",
        ));
    }
    let mut header_pending = format.header;
    let mut rows: Vec<(usize, Vec<f64>)> = Vec::new();
    let mut last_line = 0usize;
    for (k, raw) in text.lines().enumerate() {
        let line = k + 1;
        let trimmed = raw.trim();
        if trimmed.is_empty() {
            continue;
        }
        last_line = line;
        if header_pending {
            header_pending = false;
            continue;
        }
        if rows.len() == n_experiments {
            return Err(data_err(
                DeckErrorKind::Data,
                line,
                format!("more data rows than num_experiments = {n_experiments}"),
            ));
        }
        let mut toks = trimmed.split_whitespace();
        if format.exp_id {
            let id = toks.next().unwrap_or_default();
            if id.parse::<f64>().map(|v| v.is_finite()) != Ok(true) {
                return Err(data_err(
                    DeckErrorKind::Data,
                    line,
                    format!("experiment id `{id}` is not a number"),
                ));
            }
        }
        let mut values = Vec::with_capacity(n_cols.min(1 << 16));
        for (c, tok) in toks.enumerate() {
            let v = tok.parse::<f64>().ok().filter(|v| v.is_finite());
            match v {
                Some(v) => values.push(v),
                None => {
                    let hint = if rows.is_empty() && !format.header && c == 0 {
                        " (a header line needs `annotated` or `custom_annotated header` in the deck)"
                    } else {
                        ""
                    };
                    return Err(data_err(
                        DeckErrorKind::Data,
                        line,
                        format!("column {}: `{tok}` is not a finite number{hint}", c + 1),
                    ));
                }
            }
        }
        if values.len() != n_cols {
            return Err(data_err(
                DeckErrorKind::CountMismatch,
                line,
                format!(
                    "row has {} value(s), expected {n_cols} ({columns}){}",
                    values.len(),
                    if format.exp_id {
                        " after the exp_id column"
                    } else {
                        ""
                    }
                ),
            ));
        }
        rows.push((line, values));
    }
    if rows.len() < n_experiments {
        return Err(data_err(
            DeckErrorKind::Data,
            last_line,
            format!(
                "found {} experiment row(s), but num_experiments is {n_experiments}",
                rows.len()
            ),
        ));
    }
    Ok(rows)
}

/// Parse calibration data text with `n_terms` observations per experiment
/// and no variance columns: `annotated` = header line + `exp_id` column,
/// otherwise freeform. Returns `rows[e][t]`.
pub fn parse_calibration_data(
    text: &str,
    annotated: bool,
    n_terms: usize,
    n_experiments: usize,
) -> Result<Vec<Vec<f64>>, DeckError> {
    let format = if annotated {
        DataFileFormat::ANNOTATED
    } else {
        DataFileFormat::FREEFORM
    };
    let columns = format!("{n_terms} observation(s)");
    Ok(read_rows(text, format, n_terms, n_experiments, &columns)?
        .into_iter()
        .map(|(_, v)| v)
        .collect())
}

impl CalibrationResponses {
    /// Parse the text of this deck's calibration data file according to its
    /// format, `num_experiments` and `experiment_variance_type`.
    pub fn parse_data(&self, text: &str) -> Result<ExperimentData, DeckError> {
        let spec = self.calibration_data.as_ref().ok_or_else(|| {
            data_err(
                DeckErrorKind::MissingKeyword,
                0,
                "the deck has no calibration_data_file",
            )
        })?;
        let n = self.calibration_terms;
        let scalar: Vec<bool> = (0..n)
            .map(|t| spec.variance_types.get(t) == Some(&VarianceType::Scalar))
            .collect();
        let n_var = scalar.iter().filter(|s| **s).count();
        let columns = format!("{n} observation(s) + {n_var} variance(s)");
        let rows = read_rows(text, spec.format, n + n_var, spec.num_experiments, &columns)?;
        let mut observations = Vec::with_capacity(rows.len());
        let mut variances = Vec::with_capacity(rows.len());
        for (line, row) in rows {
            let (obs, var) = row.split_at(n.min(row.len()));
            let mut var_iter = var.iter();
            let mut row_var = Vec::with_capacity(n);
            for (t, is_scalar) in scalar.iter().enumerate() {
                if *is_scalar {
                    let v = var_iter.next().copied().unwrap_or(f64::NAN);
                    if v.is_nan() || v <= 0.0 {
                        return Err(data_err(
                            DeckErrorKind::Data,
                            line,
                            format!("variance {v} for term {} must be > 0", t + 1),
                        ));
                    }
                    row_var.push(Some(v));
                } else {
                    row_var.push(None);
                }
            }
            observations.push(obs.to_vec());
            variances.push(row_var);
        }
        Ok(ExperimentData {
            observations,
            variances,
        })
    }
}
