//! Reading a results file by Dakota 6.24's rules (docs/dakota-protocol.md §3.5).
//!
//! Standard formats are read as Dakota's `std::istream` code does (see
//! the private `cnum` module): the first four characters after white space spelling
//! `fail` in any case mean failure (f01, f06, f21–f23b); then value tokens in
//! pairs *value, optional label* (labels ignored: s01–s05, f08; a non-number
//! where a value belongs is an error: s11, s17–s21, f07, f09); gradients and
//! Hessians with the bracket rules of g01–g15 (entries converted with `atof`,
//! so `0.1,` reads 0.1, g12; `nan`/`inf` accepted, g10; a non-symmetric Hessian
//! keeps its lower triangle, g04).  Values out of `stod`'s range (`1e999`,
//! `1e-310`, `1e-400`) make Dakota abort (s20d–s20f): reported as
//! [`ResultsReadError::Abort`].  In labeled mode each value must be followed
//! by its expected label, in order (l01–l06).  JSON follows Dakota's
//! `JSONResultsParser` (j01–j14): the document must parse, must be an object
//! (an array aborts Dakota, j10), `"fail": true` is failure, values may be
//! numbers or numeric strings (j07), extra keys are ignored (j06).

use std::collections::BTreeMap;

use serde::Serialize;
use thiserror::Error;

use super::{FunctionResponse, MetadataValue, Responses, ResultsFormat};
use crate::dakota::cnum::{atof, dakota_isfloat, dakota_stod, stod, CStream, Stod};
use serde_json::Value as JValue;

use crate::dakota::json::{self, JsonNumber};
use crate::dakota::params::{Evaluation, FunctionRequest};

/// What Dakota 6.24 makes of a results file it can read.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum ResultsOutcome {
    /// Accepted; unrequested parts are `None`.
    Values(Responses),
    /// The driver signalled failure (`FAIL…` first token, or `{"fail": true}`).
    Fail,
}

/// One of Dakota 6.24's results-file error messages (exact text as Dakota
/// prints it after `Error(s) encountered reading results file …:`), plus a few
/// checks of ours on JSON sizes, marked as such.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum ReadProblem {
    /// s11, s17–s21, s24, s25, f07, f09.
    #[error("Item \"{token}\" found while reading function values is not a valid floating point number.")]
    NotAFloat {
        /// The offending token.
        token: String,
    },
    /// s13–s15, m02.
    #[error("-- Expected {expected} function value(s) but found {found}.")]
    ValueCount {
        /// Requested values plus metadata.
        expected: usize,
        /// Numbers found.
        found: usize,
    },
    /// Labeled mode: a value without its expected label (l02, l03).
    #[error("Unexpected data found after reading {found} function value(s).")]
    UnexpectedAfterValues {
        /// Values read before the problem.
        found: usize,
    },
    /// Labeled mode, l04.
    #[error("-- Function values were not in the expected order.")]
    OutOfOrder,
    /// Labeled mode: expected labels never seen.
    #[error("-- Missing function value(s): {}.", quoted_list(.labels))]
    MissingValues {
        /// The labels (sorted, as Dakota's `std::map`).
        labels: Vec<String>,
    },
    /// Labeled mode: a label appeared without a value before it.
    #[error("-- Function value label(s) with missing result(s): {}.", quoted_list(.labels))]
    LabelsWithoutValues {
        /// The labels.
        labels: Vec<String>,
    },
    /// Labeled mode: a label appeared twice.
    #[error("-- Function values appearing more than once: {}.", quoted_list(.labels))]
    RepeatedLabels {
        /// The labels.
        labels: Vec<String>,
    },
    /// g02, g02c, g05, g06, g09.
    #[error("Closing bracket ']' not found in expected position for function gradient {index}.")]
    GradientBracket {
        /// 1-based gradient number.
        index: usize,
    },
    /// g03.
    #[error("Unexpected data found after reading {found} function gradient(s).")]
    UnexpectedAfterGradients {
        /// Gradients read.
        found: usize,
    },
    /// s22.
    #[error("Expected {expected} gradients but found {found}.")]
    GradientCount {
        /// Requested.
        expected: usize,
        /// Found.
        found: usize,
    },
    /// g02e, g13.
    #[error("Closing brackets ']]' not found in expected position for function Hessian {index}.")]
    HessianBracket {
        /// 1-based Hessian number.
        index: usize,
    },
    /// g07.
    #[error("Unexpected data found after reading {found} function Hessian(s).")]
    UnexpectedAfterHessians {
        /// Hessians read.
        found: usize,
    },
    /// g08.
    #[error("Expected {expected} Hessians but found {found}.")]
    HessianCount {
        /// Requested.
        expected: usize,
        /// Found.
        found: usize,
    },
    /// j08, j14, f20 (Dakota's nlohmann message differs in wording).
    #[error("JSON parse error at line {line}, column {column}: {message}")]
    JsonSyntax {
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// Parser message.
        message: String,
    },
    /// j03, j04, j13.
    #[error("JSON results object does not contain '{block}', or it's not an object")]
    JsonMissingBlock {
        /// `functions`, `gradients`, `hessians` or `metadata`.
        block: String,
    },
    /// j05, j11.
    #[error("'{block}' object in JSON results object does not contain '{label}'")]
    JsonMissingLabel {
        /// The block.
        block: String,
        /// The response or metadata label.
        label: String,
    },
    /// A value that is neither a number nor a numeric string.
    #[error("In JSON results object, {what} for '{label}' could not be converted to a number")]
    JsonNotANumber {
        /// `function value` or `metadata value`.
        what: String,
        /// The label.
        label: String,
    },
    /// A gradient or Hessian element that is not a number.
    #[error("In JSON results object, {what} for '{label}' contains an element that could not be converted to a number")]
    JsonElementNotANumber {
        /// `gradient` or `Hessian`.
        what: String,
        /// The label.
        label: String,
    },
    /// A gradient or Hessian that is not an array.
    #[error("In JSON results object, {what} for '{label}' is not an array")]
    JsonNotAnArray {
        /// `gradient` or `Hessian`.
        what: String,
        /// The label.
        label: String,
    },
    /// A Hessian row that is not an array.
    #[error("In JSON results object, Hessian for '{label}' contains a row that is not an array")]
    JsonHessianRow {
        /// The label.
        label: String,
    },
    /// A Hessian whose rows differ in length from the row count.
    #[error("In JSON results object, Hessian for '{label}' is not square")]
    JsonNotSquare {
        /// The label.
        label: String,
    },
    /// Our check (Dakota 6.24's reaction not observed): a JSON gradient or
    /// Hessian whose size differs from the number of derivative variables.
    #[error("In JSON results object, {what} for '{label}' has size {found} but the parameters file lists {expected} derivative variables (mlsm check)")]
    JsonDerivativeSize {
        /// `gradient` or `Hessian`.
        what: String,
        /// The label.
        label: String,
        /// Number of derivative variables.
        expected: usize,
        /// Size found.
        found: usize,
    },
}

fn quoted_list(labels: &[String]) -> String {
    labels
        .iter()
        .map(|l| format!("\"{l}\""))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Inputs on which Dakota 6.24 does not report an error but crashes (rc 134).
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum AbortCause {
    /// `std::stod` throws `std::out_of_range` (s20d–s20f).
    #[error("the value \"{token}\" overflows or underflows a normal double: std::out_of_range from stod")]
    ValueOutOfRange {
        /// The token.
        token: String,
    },
    /// j10.
    #[error("JSON results is not an object")]
    JsonNotObject,
}

/// How Dakota 6.24 would react to an unreadable results file.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum ResultsReadError {
    /// Dakota reports these errors and aborts the evaluation (rc 252).
    #[error("Dakota 6.24 would reject the results file: {}", problems_text(.0))]
    Rejected(Vec<ReadProblem>),
    /// Dakota crashes with SIGABRT (rc 134).
    #[error("Dakota 6.24 would abort (SIGABRT, exit 134): {0}")]
    Abort(AbortCause),
}

fn problems_text(p: &[ReadProblem]) -> String {
    p.iter()
        .map(ToString::to_string)
        .collect::<Vec<_>>()
        .join("\n")
}

/// Internal control flow: an exception Dakota throws immediately.
enum Thrown {
    Problem(ReadProblem),
    Abort(AbortCause),
}

impl From<Thrown> for ResultsReadError {
    fn from(t: Thrown) -> Self {
        match t {
            Thrown::Problem(p) => Self::Rejected(vec![p]),
            Thrown::Abort(a) => Self::Abort(a),
        }
    }
}

fn lossy(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// Reads a results file the way Dakota 6.24 does.
///
/// `expected` gives the response labels and ASV codes (from the parameters
/// file), `metadata` the metadata labels, `n_dvv` the number of derivative
/// variables.  Unrequested parts of the returned [`Responses`] are `None`.
pub fn read_results(
    text: &str,
    expected: &[FunctionRequest],
    metadata: &[String],
    n_dvv: usize,
    format: ResultsFormat,
) -> Result<ResultsOutcome, ResultsReadError> {
    match format {
        ResultsFormat::Standard => read_standard(text, expected, metadata, n_dvv, false),
        ResultsFormat::StandardLabeled => read_standard(text, expected, metadata, n_dvv, true),
        ResultsFormat::Json => read_json(text, expected, metadata, n_dvv),
    }
}

/// [`read_results`] with the request taken from a parsed evaluation.
pub fn read_results_for(
    text: &str,
    eval: &Evaluation,
    format: ResultsFormat,
) -> Result<ResultsOutcome, ResultsReadError> {
    read_results(text, &eval.functions, &eval.metadata, eval.n_dvv(), format)
}

/// Mutable state of one standard-format read.
struct Reader<'a, 's> {
    s: CStream<'s>,
    fn_labels: Vec<&'a str>,
    md_labels: &'a [String],
    n_dvv: usize,
    values: Vec<Option<f64>>,
    grads: Vec<Option<Vec<f64>>>,
    hessians: Vec<Option<Vec<Vec<f64>>>>,
    md: Vec<f64>,
    errors: Vec<ReadProblem>,
}

/// `Response::failure_reported`: after white space, four characters spelling
/// `fail` case-insensitively.  On a mismatch the stream is rewound to 0 —
/// which does nothing once end of file was hit (failbit), as in Dakota.
fn failure_reported(s: &mut CStream<'_>) -> bool {
    let first = s.char();
    if s.ok() {
        if let Some(c) = first {
            s.putback(c);
        }
    }
    for &want in b"fail" {
        let c = s.get().unwrap_or(0);
        if c.to_ascii_lowercase() != want {
            s.seekg(Some(0));
            return false;
        }
    }
    true
}

fn value_from_token(token: &[u8]) -> Result<f64, Thrown> {
    match dakota_stod(token) {
        Stod::Value(v) => Ok(v),
        // dakota_isfloat has accepted the token, so stod converts it; only
        // the range can fail.
        Stod::Invalid | Stod::OutOfRange => Err(Thrown::Abort(AbortCause::ValueOutOfRange {
            token: lossy(token),
        })),
    }
}

impl<'a, 's> Reader<'a, 's> {
    fn token(&mut self) -> &'s [u8] {
        self.s.token().unwrap_or(b"")
    }

    fn store_value(&mut self, asv_len: usize, asv_idx: usize, md_idx: &mut usize, v: f64) {
        if asv_idx < asv_len {
            if let Some(slot) = self.values.get_mut(asv_idx) {
                *slot = Some(v);
            }
        } else {
            if let Some(slot) = self.md.get_mut(*md_idx) {
                *slot = v;
            }
            *md_idx += 1;
        }
    }

    /// `Response::read_flexible_fn_vals`: value tokens, each optionally
    /// followed by one label token, until end of file or a `[`.
    fn flexible_values(&mut self, asv: &[u8], num_md: usize) -> Result<(), Thrown> {
        let nf = asv.len();
        let expected = asv.iter().filter(|&&a| a & 1 != 0).count() + num_md;
        let mut found = 0usize;
        let mut asv_idx = 0usize;
        let mut md_idx = 0usize;
        let mut pos1 = self.s.tellg();
        let mut token1 = self.token();
        let mut pos2 = self.s.tellg();
        let mut token2 = self.token();
        while !token1.is_empty() && token1[0] != b'[' {
            while asv_idx < nf && asv.get(asv_idx).is_some_and(|a| a & 1 == 0) {
                asv_idx += 1;
            }
            if !dakota_isfloat(token1) {
                return Err(Thrown::Problem(ReadProblem::NotAFloat {
                    token: lossy(token1),
                }));
            }
            found += 1;
            if found <= expected {
                let v = value_from_token(token1)?;
                self.store_value(nf, asv_idx, &mut md_idx, v);
            }
            if !token2.is_empty() && (dakota_isfloat(token2) || token2[0] == b'[') {
                token1 = token2;
                pos1 = pos2;
                pos2 = self.s.tellg();
                token2 = self.token();
            } else {
                // token2 is a label (or nothing): skip it
                pos1 = self.s.tellg();
                token1 = self.token();
                pos2 = self.s.tellg();
                token2 = self.token();
            }
            asv_idx += 1;
        }
        self.s.seekg(pos1);
        if found != expected {
            self.errors
                .push(ReadProblem::ValueCount { expected, found });
        }
        Ok(())
    }

    /// `Response::read_labeled_fn_vals`: `<value> <expected label>` pairs.
    fn labeled_values(&mut self, asv: &[u8], num_md: usize) -> Result<(), Thrown> {
        let nf = asv.len();
        // label -> (index, seen); indices >= nf are metadata
        let mut expected: BTreeMap<&[u8], (usize, bool)> = BTreeMap::new();
        for (i, &a) in asv.iter().enumerate() {
            if a & 1 != 0 {
                if let Some(l) = self.fn_labels.get(i) {
                    expected.insert(l.as_bytes(), (i, false));
                }
            }
        }
        for (i, l) in self.md_labels.iter().take(num_md).enumerate() {
            expected.insert(l.as_bytes(), (nf + i, false));
        }
        let mut missing_values = Vec::new();
        let mut repeated = Vec::new();
        let mut max_index = 0usize;
        let mut out_of_order = false;
        let mut found = 0usize;
        let mut pos1 = self.s.tellg();
        let mut token1 = self.token();
        let mut pos2 = self.s.tellg();
        let mut token2 = self.token();
        while !token1.is_empty() && token1[0] != b'[' {
            if dakota_isfloat(token1) && expected.contains_key(token2) {
                let Some(entry) = expected.get_mut(token2) else {
                    break;
                };
                if entry.1 {
                    repeated.push(lossy(token2));
                }
                if entry.0 < max_index {
                    out_of_order = true;
                } else {
                    max_index = entry.0;
                }
                entry.1 = true;
                let index = entry.0;
                found += 1;
                let v = value_from_token(token1)?;
                if index < nf {
                    if let Some(slot) = self.values.get_mut(index) {
                        *slot = Some(v);
                    }
                } else if let Some(slot) = self.md.get_mut(index - nf) {
                    *slot = v;
                }
                pos1 = self.s.tellg();
                token1 = self.token();
                pos2 = self.s.tellg();
                token2 = self.token();
            } else if let Some(entry) = expected.get_mut(token1) {
                missing_values.push(lossy(token1));
                if entry.1 {
                    repeated.push(lossy(token1));
                }
                if entry.0 < max_index {
                    out_of_order = true;
                } else {
                    max_index = entry.0;
                }
                entry.1 = true;
                found += 1;
                pos1 = pos2;
                token1 = token2;
                pos2 = self.s.tellg();
                token2 = self.token();
            } else {
                return Err(Thrown::Problem(ReadProblem::UnexpectedAfterValues {
                    found,
                }));
            }
        }
        self.s.seekg(pos1);
        let missing: Vec<String> = expected
            .iter()
            .filter(|(_, &(_, seen))| !seen)
            .map(|(l, _)| lossy(l))
            .collect();
        if out_of_order {
            self.errors.push(ReadProblem::OutOfOrder);
        }
        if !missing.is_empty() {
            self.errors
                .push(ReadProblem::MissingValues { labels: missing });
        }
        if !missing_values.is_empty() {
            self.errors.push(ReadProblem::LabelsWithoutValues {
                labels: missing_values,
            });
        }
        if !repeated.is_empty() {
            self.errors
                .push(ReadProblem::RepeatedLabels { labels: repeated });
        }
        Ok(())
    }

    fn values(&mut self, labeled: bool, asv: &[u8], num_md: usize) -> Result<(), Thrown> {
        if labeled {
            self.labeled_values(asv, num_md)
        } else {
            self.flexible_values(asv, num_md)
        }
    }

    /// `read_col_vector_trans`: `n` tokens through `atof`; a failed read
    /// keeps the previous token, as the C++ string does.
    fn atof_tokens(&mut self, n: usize) -> Vec<f64> {
        let mut token: &[u8] = b"";
        let mut out = Vec::with_capacity(n);
        for _ in 0..n {
            if let Some(t) = self.s.token() {
                token = t;
            }
            out.push(atof(token));
        }
        out
    }

    fn char0(&mut self) -> u8 {
        self.s.char().unwrap_or(0)
    }

    /// `Response::read_gradients`.
    fn gradients(&mut self, asv: &[u8], expect_metadata: bool) -> Result<(), Thrown> {
        let nf = asv.len();
        let expected = asv.iter().filter(|&&a| a & 2 != 0).count();
        let mut found = 0usize;
        let mut asv_idx = 0usize;
        let mut pos1 = self.s.tellg();
        let mut l1 = self.char0();
        let mut pos2 = self.s.tellg();
        let mut l2 = self.char0();
        while l1 == b'[' && l2 != b'[' {
            self.s.seekg(pos2);
            while asv_idx < nf && asv.get(asv_idx).is_some_and(|a| a & 2 == 0) {
                asv_idx += 1;
            }
            found += 1;
            if found <= expected {
                let g = self.atof_tokens(self.n_dvv);
                if let Some(slot) = self.grads.get_mut(asv_idx) {
                    *slot = Some(g);
                }
            } else {
                self.s.ignore_through(b']');
                self.s.putback(b']');
            }
            if self.char0() != b']' {
                return Err(Thrown::Problem(ReadProblem::GradientBracket {
                    index: found,
                }));
            }
            asv_idx += 1;
            pos1 = self.s.tellg();
            l1 = self.char0();
            pos2 = self.s.tellg();
            l2 = self.char0();
        }
        self.s.seekg(pos1);
        let hessian_follows = l1 == b'[' && l2 == b'[';
        let at_eof = l1 == 0 && l2 == 0;
        if !(hessian_follows || at_eof || expect_metadata) {
            return Err(Thrown::Problem(ReadProblem::UnexpectedAfterGradients {
                found,
            }));
        }
        if found != expected {
            self.errors
                .push(ReadProblem::GradientCount { expected, found });
        }
        Ok(())
    }

    /// `Response::read_hessians`: `n×n` tokens row-major into a symmetric
    /// matrix, so for i > j the entry read last, (i, j), wins (g04).
    fn hessians(&mut self, asv: &[u8], expect_metadata: bool) -> Result<(), Thrown> {
        let nf = asv.len();
        let n = self.n_dvv;
        let expected = asv.iter().filter(|&&a| a & 4 != 0).count();
        let mut found = 0usize;
        let mut asv_idx = 0usize;
        let mut pos1 = self.s.tellg();
        let mut l0 = self.char0();
        let mut l1 = self.char0(); // `s >> l[0] >> l[1]`: fails too once l[0] failed
        while l0 == b'[' && l1 == b'[' {
            while asv_idx < nf && asv.get(asv_idx).is_some_and(|a| a & 4 == 0) {
                asv_idx += 1;
            }
            found += 1;
            if found <= expected {
                let flat = self.atof_tokens(n.saturating_mul(n));
                let mut h = vec![vec![0.0; n]; n];
                for i in 0..n {
                    for j in 0..n {
                        let v = flat.get(i * n + j).copied().unwrap_or(0.0);
                        let (a, b) = if i >= j { (i, j) } else { (j, i) };
                        if let Some(x) = h.get_mut(a).and_then(|r| r.get_mut(b)) {
                            *x = v;
                        }
                    }
                }
                for i in 0..n {
                    for j in (i + 1)..n {
                        let lower = h.get(j).and_then(|r| r.get(i)).copied().unwrap_or(0.0);
                        if let Some(x) = h.get_mut(i).and_then(|r| r.get_mut(j)) {
                            *x = lower;
                        }
                    }
                }
                if let Some(slot) = self.hessians.get_mut(asv_idx) {
                    *slot = Some(h);
                }
            } else {
                self.s.ignore_through(b']');
                self.s.putback(b']');
            }
            let r0 = self.char0();
            let r1 = self.char0();
            if !(r0 == b']' && r1 == b']') {
                return Err(Thrown::Problem(ReadProblem::HessianBracket {
                    index: found,
                }));
            }
            asv_idx += 1;
            pos1 = self.s.tellg();
            l0 = self.char0();
            l1 = self.char0();
        }
        self.s.seekg(pos1);
        let at_eof = l0 == 0;
        if !(at_eof || expect_metadata) {
            return Err(Thrown::Problem(ReadProblem::UnexpectedAfterHessians {
                found,
            }));
        }
        if found != expected {
            self.errors
                .push(ReadProblem::HessianCount { expected, found });
        }
        Ok(())
    }
}

fn read_standard(
    text: &str,
    expected: &[FunctionRequest],
    md_labels: &[String],
    n_dvv: usize,
    labeled: bool,
) -> Result<ResultsOutcome, ResultsReadError> {
    let mut s = CStream::new(text.as_bytes());
    if failure_reported(&mut s) {
        return Ok(ResultsOutcome::Fail);
    }
    let nf = expected.len();
    let asv: Vec<u8> = expected.iter().map(|f| f.asv).collect();
    let mut r = Reader {
        s,
        fn_labels: expected.iter().map(|f| f.label.as_str()).collect(),
        md_labels,
        n_dvv,
        values: vec![None; nf],
        grads: vec![None; nf],
        hessians: vec![None; nf],
        md: vec![0.0; md_labels.len()],
        errors: Vec::new(),
    };
    let has_md = !md_labels.is_empty();
    // Response::read_core: with derivatives, metadata come after the Hessians.
    if asv.iter().any(|a| a & 6 != 0) {
        r.values(labeled, &asv, 0)?;
        r.gradients(&asv, has_md)?;
        r.hessians(&asv, has_md)?;
        r.values(labeled, &[], md_labels.len())?;
    } else {
        r.values(labeled, &asv, md_labels.len())?;
        r.gradients(&asv, false)?;
        r.hessians(&asv, false)?;
    }
    if !r.errors.is_empty() {
        return Err(ResultsReadError::Rejected(r.errors));
    }
    Ok(ResultsOutcome::Values(assemble(
        expected, md_labels, n_dvv, r.values, r.grads, r.hessians, &r.md,
    )))
}

/// Builds the returned responses; requested parts that Dakota left at its
/// zero initialisation are zero (only reachable when no error was reported).
fn assemble(
    expected: &[FunctionRequest],
    md_labels: &[String],
    n_dvv: usize,
    values: Vec<Option<f64>>,
    grads: Vec<Option<Vec<f64>>>,
    hessians: Vec<Option<Vec<Vec<f64>>>>,
    md: &[f64],
) -> Responses {
    let functions = expected
        .iter()
        .zip(values)
        .zip(grads)
        .zip(hessians)
        .map(|(((f, v), g), h)| FunctionResponse {
            label: f.label.clone(),
            asv: f.asv,
            value: (f.asv & 1 != 0).then(|| v.unwrap_or(0.0)),
            gradient: (f.asv & 2 != 0).then(|| g.unwrap_or_else(|| vec![0.0; n_dvv])),
            hessian: (f.asv & 4 != 0).then(|| h.unwrap_or_else(|| vec![vec![0.0; n_dvv]; n_dvv])),
        })
        .collect();
    let metadata = md_labels
        .iter()
        .enumerate()
        .map(|(i, label)| MetadataValue {
            label: label.clone(),
            value: Some(md.get(i).copied().unwrap_or(0.0)),
        })
        .collect();
    Responses {
        functions,
        metadata,
        n_dvv,
    }
}

// ---- JSON (JSONResultsParser) ----

enum JsonNum {
    Value(f64),
    NotANumber,
}

/// `JSONDoubleElement`: a number, or a string through `std::stod`.
fn json_number(v: &JValue) -> Result<JsonNum, Thrown> {
    match v {
        JValue::Number(n) => Ok(JsonNum::Value(match json::number(n) {
            JsonNumber::Integer(i) => i as f64,
            JsonNumber::Real(x) => x,
        })),
        JValue::String(s) => match stod(s.as_bytes()) {
            Stod::Value(x) => Ok(JsonNum::Value(x)),
            Stod::Invalid => Ok(JsonNum::NotANumber),
            Stod::OutOfRange => Err(Thrown::Abort(AbortCause::ValueOutOfRange {
                token: s.clone(),
            })),
        },
        _ => Ok(JsonNum::NotANumber),
    }
}

fn json_block<'j>(root: &'j JValue, block: &str, label: &str) -> Result<&'j JValue, ReadProblem> {
    let obj =
        root.get(block)
            .filter(|b| b.is_object())
            .ok_or_else(|| ReadProblem::JsonMissingBlock {
                block: block.to_string(),
            })?;
    obj.get(label).ok_or_else(|| ReadProblem::JsonMissingLabel {
        block: block.to_string(),
        label: label.to_string(),
    })
}

fn json_scalar(root: &JValue, block: &str, what: &str, label: &str) -> Result<f64, Thrown> {
    let v = json_block(root, block, label).map_err(Thrown::Problem)?;
    match json_number(v)? {
        JsonNum::Value(x) => Ok(x),
        JsonNum::NotANumber => Err(Thrown::Problem(ReadProblem::JsonNotANumber {
            what: what.to_string(),
            label: label.to_string(),
        })),
    }
}

fn json_vector(items: &[JValue], what: &str, label: &str) -> Result<Vec<f64>, Thrown> {
    items
        .iter()
        .map(|x| match json_number(x)? {
            JsonNum::Value(v) => Ok(v),
            JsonNum::NotANumber => Err(Thrown::Problem(ReadProblem::JsonElementNotANumber {
                what: what.to_string(),
                label: label.to_string(),
            })),
        })
        .collect()
}

fn json_gradient(root: &JValue, label: &str, n_dvv: usize) -> Result<Vec<f64>, Thrown> {
    let v = json_block(root, "gradients", label).map_err(Thrown::Problem)?;
    let items = v.as_array().ok_or_else(|| {
        Thrown::Problem(ReadProblem::JsonNotAnArray {
            what: "gradient".to_string(),
            label: label.to_string(),
        })
    })?;
    let g = json_vector(items, "gradient", label)?;
    if g.len() != n_dvv {
        return Err(Thrown::Problem(ReadProblem::JsonDerivativeSize {
            what: "gradient".to_string(),
            label: label.to_string(),
            expected: n_dvv,
            found: g.len(),
        }));
    }
    Ok(g)
}

fn json_hessian(root: &JValue, label: &str, n_dvv: usize) -> Result<Vec<Vec<f64>>, Thrown> {
    let problem = Thrown::Problem;
    let v = json_block(root, "hessians", label).map_err(problem)?;
    let rows = v.as_array().ok_or_else(|| {
        problem(ReadProblem::JsonNotAnArray {
            what: "Hessian".to_string(),
            label: label.to_string(),
        })
    })?;
    let n = rows.len();
    let mut parsed_rows = Vec::with_capacity(n);
    for row in rows {
        let items = row.as_array().ok_or_else(|| {
            problem(ReadProblem::JsonHessianRow {
                label: label.to_string(),
            })
        })?;
        if items.len() != n {
            return Err(problem(ReadProblem::JsonNotSquare {
                label: label.to_string(),
            }));
        }
        parsed_rows.push(items);
    }
    // Dakota reads the lower triangle only (j <= i) and mirrors it.
    let mut h = vec![vec![0.0; n]; n];
    for (i, items) in parsed_rows.iter().enumerate() {
        let lower = items.get(..=i).unwrap_or(&[]);
        for (j, x) in json_vector(lower, "Hessian", label)?
            .into_iter()
            .enumerate()
        {
            if let Some(slot) = h.get_mut(i).and_then(|r| r.get_mut(j)) {
                *slot = x;
            }
            if let Some(slot) = h.get_mut(j).and_then(|r| r.get_mut(i)) {
                *slot = x;
            }
        }
    }
    if n != n_dvv {
        return Err(problem(ReadProblem::JsonDerivativeSize {
            what: "Hessian".to_string(),
            label: label.to_string(),
            expected: n_dvv,
            found: n,
        }));
    }
    Ok(h)
}

fn read_json(
    text: &str,
    expected: &[FunctionRequest],
    md_labels: &[String],
    n_dvv: usize,
) -> Result<ResultsOutcome, ResultsReadError> {
    let root = json::parse(text).map_err(|e| {
        ResultsReadError::Rejected(vec![ReadProblem::JsonSyntax {
            line: e.line,
            column: e.column,
            message: e.message,
        }])
    })?;
    if !root.is_object() {
        return Err(ResultsReadError::Abort(AbortCause::JsonNotObject));
    }
    if root.get("fail").and_then(JValue::as_bool) == Some(true) {
        return Ok(ResultsOutcome::Fail);
    }
    let mut responses = Responses::new(expected, md_labels, n_dvv);
    for f in &mut responses.functions {
        if f.asv & 1 != 0 {
            f.value = Some(json_scalar(&root, "functions", "function value", &f.label)?);
        }
        if f.asv & 2 != 0 {
            f.gradient = Some(json_gradient(&root, &f.label, n_dvv)?);
        }
        if f.asv & 4 != 0 {
            f.hessian = Some(json_hessian(&root, &f.label, n_dvv)?);
        }
    }
    for m in &mut responses.metadata {
        m.value = Some(json_scalar(&root, "metadata", "metadata value", &m.label)?);
    }
    Ok(ResultsOutcome::Values(responses))
}
