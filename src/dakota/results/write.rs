//! Writing results files so Dakota 6.24 accepts them (docs/dakota-protocol.md §3).
//!
//! * Only what the ASV asks for is written (§2.6): ASV 0 → nothing for that
//!   function, ASV 2 → the gradient and no value, extra data is an error in
//!   Dakota (s22).
//! * Standard order (§3.1): all requested values in response order, then all
//!   requested gradients `[ g1 … gn ]`, then all requested Hessians
//!   `[[ h11 … hnn ]]` (row-major; rows on separate lines, no `;`, which
//!   Dakota would read as a number).  Metadata values follow the function
//!   values when no derivative is requested (m01); when derivatives are
//!   requested Dakota 6.24's reader expects them **after the Hessians**
//!   (`Response::read_core` reads values, gradients, Hessians, then metadata),
//!   so they are written there.
//! * Brackets are separate tokens: `[ ` … ` ]` and `[[ ` … ` ]]` (g02, g02c,
//!   g02e: an attached closing bracket breaks Dakota).
//! * Numbers are written `{:.16e}` (17 significant digits, round-trip exact;
//!   Dakota reads `3.00000000000000000e0`, t01).  Subnormals are flushed to 0
//!   (a subnormal function value makes Dakota abort, s20e) and non-finite
//!   numbers are a [`ResultsError`]; the caller writes [`write_fail`] instead.
//! * `standard labeled` writes `<value> <label>` (l01, l05); plain `standard`
//!   writes the label too when Dakota would skip it as a label (not a number,
//!   not starting with `[`, no white space), since labels are ignored (s01–s05).
//! * JSON (j01–j13): `{"functions": {label: v}, "gradients": {label: [..]},
//!   "hessians": {label: [[..], ..]}, "metadata": {label: v}}`, keyed by
//!   response label; blocks only when requested.  Failure is `{"fail": true}`
//!   (j09), standard failure is a first token `FAIL` (f01).

use std::fmt;

use thiserror::Error;

use super::{Responses, ResultsFormat};
use crate::dakota::cnum::{dakota_isfloat, fmt_response_number, is_c_space};

/// Which part of a response an error is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Part {
    /// The function value.
    Value,
    /// The gradient.
    Gradient,
    /// The Hessian.
    Hessian,
}

impl fmt::Display for Part {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Value => "value",
            Self::Gradient => "gradient",
            Self::Hessian => "Hessian",
        })
    }
}

/// Why responses cannot be written as a results file Dakota accepts.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ResultsError {
    /// An ASV code outside 0..=7.
    #[error("function {index} '{label}': ASV {asv} is not allowed (0..=7)")]
    InvalidAsv {
        /// 1-based function number.
        index: usize,
        /// Response label.
        label: String,
        /// The code.
        asv: u8,
    },
    /// The ASV requests something that was not provided.
    #[error("function {index} '{label}': ASV {asv} requests the {part} but none was provided")]
    Missing {
        /// 1-based function number.
        index: usize,
        /// Response label.
        label: String,
        /// The function's ASV code.
        asv: u8,
        /// What is missing.
        part: Part,
    },
    /// A NaN or infinity would be written; signal a failure instead.
    #[error("function {index} '{label}': the {part} contains a non-finite number ({number}); write FAIL instead")]
    NonFinite {
        /// 1-based function number.
        index: usize,
        /// Response label.
        label: String,
        /// Where.
        part: Part,
        /// The offending number.
        number: f64,
    },
    /// A gradient of the wrong length.
    #[error("function {index} '{label}': the gradient has {found} entries, expected {expected} (one per derivative variable)")]
    GradientLength {
        /// 1-based function number.
        index: usize,
        /// Response label.
        label: String,
        /// Number of derivative variables.
        expected: usize,
        /// Entries given.
        found: usize,
    },
    /// A Hessian that is not `n_dvv × n_dvv`.
    #[error("function {index} '{label}': the Hessian must be {expected}x{expected} (derivative variables), found {rows} rows with lengths {row_lengths:?}")]
    HessianShape {
        /// 1-based function number.
        index: usize,
        /// Response label.
        label: String,
        /// Number of derivative variables.
        expected: usize,
        /// Rows given.
        rows: usize,
        /// Length of each row given.
        row_lengths: Vec<usize>,
    },
    /// A declared metadata value is missing (Dakota: m02).
    #[error("metadata {index} '{label}': no value provided; Dakota requires every declared metadata value")]
    MissingMetadata {
        /// 1-based metadata number.
        index: usize,
        /// Metadata label.
        label: String,
    },
    /// A non-finite metadata value.
    #[error("metadata {index} '{label}': non-finite value {number}")]
    NonFiniteMetadata {
        /// 1-based metadata number.
        index: usize,
        /// Metadata label.
        label: String,
        /// The value.
        number: f64,
    },
    /// A label that labeled-format Dakota could not match.
    #[error("label '{label}' of item {index} cannot be written in a labeled results file: it must be non-empty, without white space, and not start with '['")]
    UnwritableLabel {
        /// 1-based function (or metadata) number.
        index: usize,
        /// The label.
        label: String,
    },
    /// FAIL inside a standard-format batch aborts Dakota (b01).
    #[error("batch entry {index} is a failure: Dakota 6.24 aborts on FAIL inside a standard-format batch results file (b01); use results_format json")]
    FailInStandardBatch {
        /// 1-based batch entry.
        index: usize,
    },
}

fn check_finite(x: f64, index: usize, label: &str, part: Part) -> Result<(), ResultsError> {
    if x.is_finite() {
        Ok(())
    } else {
        Err(ResultsError::NonFinite {
            index,
            label: label.to_string(),
            part,
            number: x,
        })
    }
}

fn labeled_label_ok(label: &str) -> bool {
    !label.is_empty() && !label.starts_with('[') && !label.bytes().any(is_c_space)
}

fn plain_label_ok(label: &str) -> bool {
    labeled_label_ok(label) && !dakota_isfloat(label.as_bytes())
}

/// Checks everything `write_results` relies on.
fn validate(r: &Responses, format: ResultsFormat) -> Result<(), ResultsError> {
    let n = r.n_dvv;
    for (i, f) in r.functions.iter().enumerate() {
        let index = i + 1;
        let missing = |part| ResultsError::Missing {
            index,
            label: f.label.clone(),
            asv: f.asv,
            part,
        };
        if f.asv > 7 {
            return Err(ResultsError::InvalidAsv {
                index,
                label: f.label.clone(),
                asv: f.asv,
            });
        }
        if format == ResultsFormat::StandardLabeled && f.asv & 1 != 0 && !labeled_label_ok(&f.label)
        {
            return Err(ResultsError::UnwritableLabel {
                index,
                label: f.label.clone(),
            });
        }
        if f.asv & 1 != 0 {
            let v = f.value.ok_or_else(|| missing(Part::Value))?;
            check_finite(v, index, &f.label, Part::Value)?;
        }
        if f.asv & 2 != 0 {
            let g = f.gradient.as_ref().ok_or_else(|| missing(Part::Gradient))?;
            if g.len() != n {
                return Err(ResultsError::GradientLength {
                    index,
                    label: f.label.clone(),
                    expected: n,
                    found: g.len(),
                });
            }
            for &x in g {
                check_finite(x, index, &f.label, Part::Gradient)?;
            }
        }
        if f.asv & 4 != 0 {
            let h = f.hessian.as_ref().ok_or_else(|| missing(Part::Hessian))?;
            if h.len() != n || h.iter().any(|row| row.len() != n) {
                return Err(ResultsError::HessianShape {
                    index,
                    label: f.label.clone(),
                    expected: n,
                    rows: h.len(),
                    row_lengths: h.iter().map(Vec::len).collect(),
                });
            }
            for &x in h.iter().flatten() {
                check_finite(x, index, &f.label, Part::Hessian)?;
            }
        }
    }
    for (i, m) in r.metadata.iter().enumerate() {
        let index = i + 1;
        let v = m.value.ok_or_else(|| ResultsError::MissingMetadata {
            index,
            label: m.label.clone(),
        })?;
        if !v.is_finite() {
            return Err(ResultsError::NonFiniteMetadata {
                index,
                label: m.label.clone(),
                number: v,
            });
        }
        if format == ResultsFormat::StandardLabeled && !labeled_label_ok(&m.label) {
            return Err(ResultsError::UnwritableLabel {
                index,
                label: m.label.clone(),
            });
        }
    }
    Ok(())
}

fn push_value_line(out: &mut String, x: f64, label: &str, format: ResultsFormat) {
    let num = fmt_response_number(x);
    out.push_str(&format!("{num:>24}"));
    let write_label = match format {
        ResultsFormat::StandardLabeled => true,
        _ => plain_label_ok(label),
    };
    if write_label {
        out.push(' ');
        out.push_str(label);
    }
    out.push('\n');
}

fn write_standard_results(r: &Responses, format: ResultsFormat) -> String {
    let mut out = String::new();
    for f in &r.functions {
        if let (true, Some(v)) = (f.asv & 1 != 0, f.value) {
            push_value_line(&mut out, v, &f.label, format);
        }
    }
    let derivatives = r.any_derivative();
    let push_metadata = |out: &mut String| {
        for m in &r.metadata {
            if let Some(v) = m.value {
                push_value_line(out, v, &m.label, format);
            }
        }
    };
    if !derivatives {
        push_metadata(&mut out);
        return out;
    }
    for f in &r.functions {
        if let (true, Some(g)) = (f.asv & 2 != 0, &f.gradient) {
            out.push('[');
            for &x in g {
                out.push(' ');
                out.push_str(&fmt_response_number(x));
            }
            out.push_str(" ]\n");
        }
    }
    for f in &r.functions {
        if let (true, Some(h)) = (f.asv & 4 != 0, &f.hessian) {
            out.push_str("[[");
            for (i, row) in h.iter().enumerate() {
                if i > 0 {
                    out.push_str("\n  ");
                }
                for &x in row {
                    out.push(' ');
                    out.push_str(&fmt_response_number(x));
                }
            }
            out.push_str(" ]]\n");
        }
    }
    push_metadata(&mut out);
    out
}

/// JSON string literal with the escapes JSON requires.
fn json_string(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\r' => out.push_str("\\r"),
            '\t' => out.push_str("\\t"),
            c if (c as u32) < 0x20 => out.push_str(&format!("\\u{:04x}", c as u32)),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

fn write_json_results(r: &Responses) -> String {
    let mut blocks: Vec<String> = Vec::new();
    let block = |name: &str, entries: Vec<String>| -> String {
        format!("  \"{name}\": {{\n{}\n  }}", entries.join(",\n"))
    };
    let values: Vec<String> = r
        .functions
        .iter()
        .filter(|f| f.asv & 1 != 0)
        .filter_map(|f| {
            f.value
                .map(|v| format!("    {}: {}", json_string(&f.label), fmt_response_number(v)))
        })
        .collect();
    if !values.is_empty() {
        blocks.push(block("functions", values));
    }
    let gradients: Vec<String> = r
        .functions
        .iter()
        .filter(|f| f.asv & 2 != 0)
        .filter_map(|f| {
            f.gradient.as_ref().map(|g| {
                let nums: Vec<String> = g.iter().map(|&x| fmt_response_number(x)).collect();
                format!("    {}: [{}]", json_string(&f.label), nums.join(", "))
            })
        })
        .collect();
    if !gradients.is_empty() {
        blocks.push(block("gradients", gradients));
    }
    let hessians: Vec<String> = r
        .functions
        .iter()
        .filter(|f| f.asv & 4 != 0)
        .filter_map(|f| {
            f.hessian.as_ref().map(|h| {
                let rows: Vec<String> = h
                    .iter()
                    .map(|row| {
                        let nums: Vec<String> =
                            row.iter().map(|&x| fmt_response_number(x)).collect();
                        format!("[{}]", nums.join(", "))
                    })
                    .collect();
                format!("    {}: [{}]", json_string(&f.label), rows.join(", "))
            })
        })
        .collect();
    if !hessians.is_empty() {
        blocks.push(block("hessians", hessians));
    }
    let metadata: Vec<String> = r
        .metadata
        .iter()
        .filter_map(|m| {
            m.value
                .map(|v| format!("    {}: {}", json_string(&m.label), fmt_response_number(v)))
        })
        .collect();
    if !metadata.is_empty() {
        blocks.push(block("metadata", metadata));
    }
    if blocks.is_empty() {
        "{}\n".to_string()
    } else {
        format!("{{\n{}\n}}\n", blocks.join(",\n"))
    }
}

/// Writes a results file for one evaluation in `format` (see module docs).
pub fn write_results(responses: &Responses, format: ResultsFormat) -> Result<String, ResultsError> {
    validate(responses, format)?;
    Ok(match format {
        ResultsFormat::Standard | ResultsFormat::StandardLabeled => {
            write_standard_results(responses, format)
        }
        ResultsFormat::Json => write_json_results(responses),
    })
}

/// The failure signal: first token `FAIL` (standard, f01) or `{"fail": true}` (JSON, j09).
pub fn write_fail(format: ResultsFormat) -> String {
    match format {
        ResultsFormat::Standard | ResultsFormat::StandardLabeled => "FAIL\n".to_string(),
        ResultsFormat::Json => "{\"fail\": true}\n".to_string(),
    }
}

/// One evaluation's outcome inside a batch results file.
#[derive(Debug, Clone, Copy)]
pub enum BatchEntry<'a> {
    /// Results to write.
    Responses(&'a Responses),
    /// A failed evaluation.
    Fail,
}

/// Writes a batch results file (docs/dakota-protocol.md §2.7): standard sets separated by a
/// `#` line, or a JSON array.  A failure inside a standard batch is an error
/// because it aborts Dakota (b01); in JSON it is `{"fail": true}` (b04).
pub fn write_results_batch(
    entries: &[BatchEntry<'_>],
    format: ResultsFormat,
) -> Result<String, ResultsError> {
    let mut parts = Vec::with_capacity(entries.len());
    for (i, e) in entries.iter().enumerate() {
        match (e, format) {
            (BatchEntry::Responses(r), _) => {
                let text = write_results(r, format)?;
                parts.push(text.trim_end().to_string());
            }
            (BatchEntry::Fail, ResultsFormat::Json) => parts.push("{\"fail\": true}".to_string()),
            (BatchEntry::Fail, _) => {
                return Err(ResultsError::FailInStandardBatch { index: i + 1 })
            }
        }
    }
    Ok(match format {
        ResultsFormat::Json => format!("[\n{}\n]\n", parts.join(",\n")),
        _ => {
            let mut out = parts.join("\n#\n");
            out.push('\n');
            out
        }
    })
}
