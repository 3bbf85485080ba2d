//! Dakota parameters files: parsing (standard, aprepro, JSON, batch) and
//! writing, following docs/dakota-protocol.md §2.
//!
//! # Formats
//!
//! * **standard** (§2.1): every line is `<value right-justified to 43 bytes> <tag>`.
//!   A line is split into *tag = last white-space token* and *value = the rest*,
//!   because descriptors never contain white space (§2.5) while string values
//!   may (`a b str_with_space`).  Sections always come in this order:
//!   `N variables`, `M functions` (`<asv> ASV_i:<label>`, split on the **first**
//!   `:` after `ASV_i`), `K derivative_variables` (`<id> DVV_k:<descriptor>`),
//!   `A analysis_components` (`<component> AC_i:<driver>`), `<id> eval_id`,
//!   `P metadata` (`<name> MD_i`).  Reals are `%.15e` (16 significant digits).
//! * **aprepro** (§2.2): `{ <key padded to 15 bytes> = <value> }`, strings
//!   double-quoted, same section order with the keys `DAKOTA_VARS`,
//!   `DAKOTA_FNS`, `DAKOTA_DER_VARS`, `DAKOTA_AN_COMPS`, `DAKOTA_EVAL_ID`,
//!   `DAKOTA_METADATA`.  Descriptors may contain `=`, `{`, `}`; an unquoted
//!   value is split off at the **last** `=`, a quoted value after the first
//!   white-space-free token (the descriptor) and its `=`.
//! * **json** (§2.3): an object with `variables`, `responses`,
//!   `derivative_variables`, `analysis_components`, `eval_id` (a **string**),
//!   `metadata`; keys sorted, no trailing newline; integers are JSON integers,
//!   reals are shortest round-trip doubles.
//! * **batch** (§2.7): standard and aprepro evaluations are concatenated; a
//!   JSON batch is a top-level array.
//!
//! The format is detected from the first non-blank character: `[` → JSON;
//! `{` followed by `DAKOTA_VARS` → aprepro; any other `{` → JSON; otherwise
//! standard.
//!
//! Values in the standard format carry no type: a value that is a plain
//! integer is an [`VarValue::Integer`], one that parses as a float a
//! [`VarValue::Real`], anything else a [`VarValue::Str`].  (A string variable
//! whose value looks like a number therefore reads back as a number; aprepro
//! and JSON keep the distinction.)
//!
//! Leniency beyond what Dakota 6.24 writes: blank lines and CRLF endings are
//! ignored, and a missing trailing `metadata` section (Dakota before 6.16)
//! reads as no metadata.  Everything else is checked strictly and reported
//! with its line number.

use serde::Serialize;
use thiserror::Error;

use super::cnum::{c_sci15, pad_left_bytes, pad_right_bytes};
pub use super::format::ParamsFormat;

/// A variable's value with its type (docs/dakota-protocol.md §2.3: reals, integers, strings).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "type", content = "value", rename_all = "lowercase")]
pub enum VarValue {
    /// A continuous or discrete real variable.
    Real(f64),
    /// A discrete integer variable.
    Integer(i64),
    /// A discrete string variable (may contain spaces).
    #[serde(rename = "string")]
    Str(String),
}

impl VarValue {
    /// The value as a real number: reals as they are, integers converted;
    /// `None` for strings.
    pub fn as_f64(&self) -> Option<f64> {
        match self {
            Self::Real(x) => Some(*x),
            // i64 → f64 is exact below 2^53, which covers any Dakota integer variable.
            Self::Integer(i) => Some(*i as f64),
            Self::Str(_) => None,
        }
    }
}

/// One variable: its descriptor and typed value.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Variable {
    /// The descriptor (never contains white space, may contain `:=,{}#"[]`).
    pub label: String,
    /// The value.
    #[serde(flatten)]
    pub value: VarValue,
}

/// One response function and its active-set request (docs/dakota-protocol.md §2.6).
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct FunctionRequest {
    /// Response label as Dakota sent it (label churn: use positions, §2.1).
    pub label: String,
    /// Active set code: bit 1 value, bit 2 gradient, bit 4 Hessian (0..=7).
    pub asv: u8,
}

impl FunctionRequest {
    /// Whether the value is requested (ASV bit 1).
    pub fn wants_value(&self) -> bool {
        self.asv & 1 != 0
    }
    /// Whether the gradient is requested (ASV bit 2).
    pub fn wants_gradient(&self) -> bool {
        self.asv & 2 != 0
    }
    /// Whether the Hessian is requested (ASV bit 4).
    pub fn wants_hessian(&self) -> bool {
        self.asv & 4 != 0
    }
}

/// A derivative variable: the 1-based position of a continuous variable in
/// the variables list (docs/dakota-protocol.md §2.4).
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct DerivativeVariable {
    /// 1-based index into [`Evaluation::variables`].
    pub id: usize,
    /// The descriptor, when the format gives it (standard and aprepro do, JSON does not).
    pub descriptor: Option<String>,
}

/// One analysis component and the driver it belongs to.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct AnalysisComponent {
    /// The component string (e.g. `mesh=fine`).
    pub component: String,
    /// The analysis driver it is passed to.
    pub driver: String,
}

/// One evaluation request read from (or written to) a parameters file.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Evaluation {
    /// The format the evaluation was read from.
    pub format: ParamsFormat,
    /// The evaluation id, a string: `1`, `1:2` (batch), `2:3` (nested), §2.1.
    pub eval_id: String,
    /// All variables, active or not, in Dakota's order (§2.4).
    pub variables: Vec<Variable>,
    /// Response functions with their ASV codes, in response order.
    pub functions: Vec<FunctionRequest>,
    /// Derivative variables (DVV); gradients and Hessians have this length.
    pub derivative_variables: Vec<DerivativeVariable>,
    /// Analysis components in order.
    pub analysis_components: Vec<AnalysisComponent>,
    /// Metadata labels whose values the results file must supply.
    pub metadata: Vec<String>,
}

impl Evaluation {
    /// The value of the variable with this descriptor (first match).
    pub fn variable(&self, descriptor: &str) -> Option<&VarValue> {
        self.variables
            .iter()
            .find(|v| v.label == descriptor)
            .map(|v| &v.value)
    }

    /// The variable with this descriptor as a real number (integers converted).
    pub fn real(&self, descriptor: &str) -> Option<f64> {
        self.variable(descriptor).and_then(VarValue::as_f64)
    }

    /// The ASV code of function `index` (0-based).
    pub fn asv(&self, index: usize) -> Option<u8> {
        self.functions.get(index).map(|f| f.asv)
    }

    /// Whether any function value is requested.
    pub fn any_value(&self) -> bool {
        self.functions.iter().any(FunctionRequest::wants_value)
    }

    /// Whether any gradient is requested.
    pub fn any_gradient(&self) -> bool {
        self.functions.iter().any(FunctionRequest::wants_gradient)
    }

    /// Whether any Hessian is requested.
    pub fn any_hessian(&self) -> bool {
        self.functions.iter().any(FunctionRequest::wants_hessian)
    }

    /// Number of derivative variables (the length of every gradient).
    pub fn n_dvv(&self) -> usize {
        self.derivative_variables.len()
    }

    /// Descriptor of derivative variable `k` (0-based): the one the file gave,
    /// else the label of the variable it points to.
    pub fn dvv_descriptor(&self, k: usize) -> Option<&str> {
        let dv = self.derivative_variables.get(k)?;
        match &dv.descriptor {
            Some(d) => Some(d.as_str()),
            None => self
                .variables
                .get(dv.id.checked_sub(1)?)
                .map(|v| v.label.as_str()),
        }
    }
}

/// Why a parameters file could not be read.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum ParamsError {
    /// Nothing but white space.
    #[error("the parameters file is empty; expected a Dakota parameters file (standard, aprepro or JSON)")]
    Empty,
    /// A standard or aprepro line did not have the expected form.
    #[error("{format} parameters file, line {line}: expected {expected}, found {found}")]
    Syntax {
        /// Detected format.
        format: ParamsFormat,
        /// 1-based line number (one past the last line for a truncated file).
        line: usize,
        /// What was expected there.
        expected: String,
        /// What was found (quoted and shortened), or `end of file`.
        found: String,
    },
    /// The JSON text is not valid JSON.
    #[error("JSON parameters file, line {line}, column {column}: {message}")]
    JsonSyntax {
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// The JSON parser's message.
        message: String,
    },
    /// A JSON field is missing or has the wrong type.
    #[error("JSON parameters file, evaluation {evaluation}: `{path}` must be {expected}")]
    JsonField {
        /// 1-based evaluation number within the file (batch files hold several).
        evaluation: usize,
        /// JSON path of the offending field, e.g. `variables[2].value`.
        path: String,
        /// What is allowed there.
        expected: String,
    },
}

/// Parses a Dakota parameters file in any of the three formats, detecting the
/// format; batch files give several evaluations, in file order.
pub fn parse_parameters(text: &str) -> Result<Vec<Evaluation>, ParamsError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    match detect_format(text) {
        None => Err(ParamsError::Empty),
        Some(ParamsFormat::Standard) => parse_standard(text),
        Some(ParamsFormat::Aprepro) => parse_aprepro(text),
        Some(ParamsFormat::Json) => parse_json(text),
    }
}

/// Detects the format from the first non-blank character (see module docs).
pub fn detect_format(text: &str) -> Option<ParamsFormat> {
    let t = text.trim_start();
    if t.is_empty() {
        None
    } else if t.starts_with('[') {
        Some(ParamsFormat::Json)
    } else if let Some(rest) = t.strip_prefix('{') {
        if rest.trim_start().starts_with("DAKOTA_VARS") {
            Some(ParamsFormat::Aprepro)
        } else {
            Some(ParamsFormat::Json)
        }
    } else {
        Some(ParamsFormat::Standard)
    }
}

// ---------------------------------------------------------------------------
// shared line machinery (standard and aprepro)

/// Non-blank lines with their 1-based numbers; `\r` before `\n` is dropped.
struct Lines<'a> {
    lines: Vec<(usize, &'a str)>,
    next: usize,
    format: ParamsFormat,
    /// Line number to report at end of file.
    eof_line: usize,
}

impl<'a> Lines<'a> {
    fn new(text: &'a str, format: ParamsFormat) -> Self {
        let mut lines = Vec::new();
        let mut count = 0;
        let mut last_empty = true;
        for (i, raw) in text.split('\n').enumerate() {
            count = i + 1;
            last_empty = raw.is_empty();
            let line = raw.strip_suffix('\r').unwrap_or(raw);
            if !line.trim().is_empty() {
                lines.push((i + 1, line));
            }
        }
        Self {
            lines,
            next: 0,
            format,
            // a final empty piece is the end of a newline-terminated file
            eof_line: if last_empty { count } else { count + 1 },
        }
    }

    fn at_end(&self) -> bool {
        self.next >= self.lines.len()
    }

    fn peek(&self) -> Option<(usize, &'a str)> {
        self.lines.get(self.next).copied()
    }

    fn take(&mut self, expected: &str) -> Result<(usize, &'a str), ParamsError> {
        match self.lines.get(self.next).copied() {
            Some(l) => {
                self.next += 1;
                Ok(l)
            }
            None => Err(ParamsError::Syntax {
                format: self.format,
                line: self.eof_line,
                expected: expected.to_string(),
                found: "end of file".to_string(),
            }),
        }
    }

    fn err(&self, line: usize, expected: impl Into<String>, found: &str) -> ParamsError {
        ParamsError::Syntax {
            format: self.format,
            line,
            expected: expected.into(),
            found: quote_short(found),
        }
    }
}

/// Quotes a line for an error message, shortened to 60 characters.
fn quote_short(s: &str) -> String {
    let t = s.trim();
    let mut out: String = t.chars().take(60).collect();
    if out.len() < t.len() {
        out.push('…');
    }
    format!("`{out}`")
}

/// Splits a standard line into (value, tag): tag = last white-space token.
fn split_value_tag(line: &str) -> Option<(&str, &str)> {
    let t = line.trim();
    let cut = t.rfind([' ', '\t'])?;
    let value = t[..cut].trim();
    let tag = &t[cut + 1..];
    if value.is_empty() || tag.is_empty() {
        None
    } else {
        Some((value, tag))
    }
}

fn parse_count(s: &str) -> Option<usize> {
    if s.is_empty() || !s.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    s.parse().ok()
}

fn is_integer_text(s: &str) -> bool {
    let digits = s.strip_prefix(['+', '-']).unwrap_or(s);
    !digits.is_empty() && digits.bytes().all(|b| b.is_ascii_digit())
}

/// Types an untyped value (standard format, unquoted aprepro value).
fn classify_number(s: &str) -> Option<VarValue> {
    if is_integer_text(s) {
        if let Ok(i) = s.parse::<i64>() {
            return Some(VarValue::Integer(i));
        }
    }
    s.parse::<f64>().ok().map(VarValue::Real)
}

fn parse_asv(s: &str) -> Option<u8> {
    parse_count(s)
        .and_then(|v| u8::try_from(v).ok())
        .filter(|&v| v <= 7)
}

/// Strips `PREFIX_k:` from a tag and returns the rest (split on the first `:`).
fn strip_indexed<'t>(tag: &'t str, prefix: &str, k: usize) -> Option<&'t str> {
    tag.strip_prefix(prefix)?
        .strip_prefix(k.to_string().as_str())?
        .strip_prefix(':')
}

fn validate_dvv_id(id: usize, n_vars: usize) -> bool {
    id >= 1 && id <= n_vars
}

// ---------------------------------------------------------------------------
// standard format

fn parse_standard(text: &str) -> Result<Vec<Evaluation>, ParamsError> {
    let mut lines = Lines::new(text, ParamsFormat::Standard);
    let mut evals = Vec::new();
    while !lines.at_end() {
        evals.push(parse_standard_block(&mut lines)?);
    }
    Ok(evals)
}

fn standard_header(lines: &mut Lines<'_>, word: &str) -> Result<usize, ParamsError> {
    let expected = format!("a `<count> {word}` line");
    let (n, line) = lines.take(&expected)?;
    match split_value_tag(line) {
        Some((value, tag)) if tag == word => parse_count(value).ok_or_else(|| {
            lines.err(
                n,
                format!("a non-negative integer count before `{word}`"),
                line,
            )
        }),
        _ => Err(lines.err(n, expected, line)),
    }
}

fn parse_standard_block(lines: &mut Lines<'_>) -> Result<Evaluation, ParamsError> {
    let n_vars = standard_header(lines, "variables")?;
    let mut variables = Vec::new();
    for k in 1..=n_vars {
        let expected = format!("variable {k} of {n_vars} as `<value> <descriptor>`");
        let (n, line) = lines.take(&expected)?;
        let (value, tag) = split_value_tag(line).ok_or_else(|| lines.err(n, &expected, line))?;
        let value = classify_number(value).unwrap_or_else(|| VarValue::Str(value.to_string()));
        variables.push(Variable {
            label: tag.to_string(),
            value,
        });
    }

    let n_fns = standard_header(lines, "functions")?;
    let mut functions = Vec::new();
    for k in 1..=n_fns {
        let expected = format!("function {k} of {n_fns} as `<asv 0..7> ASV_{k}:<label>`");
        let (n, line) = lines.take(&expected)?;
        let parsed = split_value_tag(line)
            .and_then(|(v, tag)| Some((parse_asv(v)?, strip_indexed(tag, "ASV_", k)?)));
        let (asv, label) = parsed.ok_or_else(|| lines.err(n, &expected, line))?;
        functions.push(FunctionRequest {
            label: label.to_string(),
            asv,
        });
    }

    let n_dvv = standard_header(lines, "derivative_variables")?;
    let mut derivative_variables = Vec::new();
    for k in 1..=n_dvv {
        let expected = format!(
            "derivative variable {k} of {n_dvv} as `<id 1..{n_vars}> DVV_{k}:<descriptor>`"
        );
        let (n, line) = lines.take(&expected)?;
        let parsed = split_value_tag(line).and_then(|(v, tag)| {
            let id = parse_count(v).filter(|&id| validate_dvv_id(id, n_vars))?;
            Some((id, strip_indexed(tag, "DVV_", k)?))
        });
        let (id, descriptor) = parsed.ok_or_else(|| lines.err(n, &expected, line))?;
        derivative_variables.push(DerivativeVariable {
            id,
            descriptor: Some(descriptor.to_string()),
        });
    }

    let n_ac = standard_header(lines, "analysis_components")?;
    let mut analysis_components = Vec::new();
    for k in 1..=n_ac {
        let expected = format!("analysis component {k} of {n_ac} as `<component> AC_{k}:<driver>`");
        let (n, line) = lines.take(&expected)?;
        // The driver string may contain spaces (driver arguments), so find
        // the tag by its prefix rather than as the last token.
        let marker = format!(" AC_{k}:");
        let t = line.trim();
        let parsed = t.rfind(&marker).and_then(|pos| {
            let component = t[..pos].trim();
            let driver = t[pos + marker.len()..].trim();
            (!component.is_empty()).then_some((component, driver))
        });
        let (component, driver) = parsed.ok_or_else(|| lines.err(n, &expected, line))?;
        analysis_components.push(AnalysisComponent {
            component: component.to_string(),
            driver: driver.to_string(),
        });
    }

    let expected = "an `<id> eval_id` line";
    let (n, line) = lines.take(expected)?;
    let eval_id = match split_value_tag(line) {
        Some((value, "eval_id")) => value.to_string(),
        _ => return Err(lines.err(n, expected, line)),
    };

    // Dakota 6.24 always writes the metadata section; older versions did not.
    let metadata_follows = lines
        .peek()
        .and_then(|(_, l)| split_value_tag(l))
        .is_some_and(|(_, tag)| tag == "metadata");
    let mut metadata = Vec::new();
    if metadata_follows {
        let n_md = standard_header(lines, "metadata")?;
        for k in 1..=n_md {
            let expected = format!("metadata label {k} of {n_md} as `<name> MD_{k}`");
            let (n, line) = lines.take(&expected)?;
            let md_tag = format!("MD_{k}");
            match split_value_tag(line) {
                Some((name, tag)) if tag == md_tag => metadata.push(name.to_string()),
                _ => return Err(lines.err(n, expected, line)),
            }
        }
    } else if let Some((n, line)) = lines.peek() {
        let starts_block = split_value_tag(line).is_some_and(|(_, tag)| tag == "variables");
        if !starts_block {
            return Err(lines.err(
                n,
                "a `<count> metadata` line or the next evaluation's `<count> variables` line",
                line,
            ));
        }
    }

    Ok(Evaluation {
        format: ParamsFormat::Standard,
        eval_id,
        variables,
        functions,
        derivative_variables,
        analysis_components,
        metadata,
    })
}

// ---------------------------------------------------------------------------
// aprepro format

/// The value part of an aprepro line.
#[derive(Debug, Clone, Copy, PartialEq)]
enum ApValue<'a> {
    /// A double-quoted string (quotes removed, no unescaping: Dakota writes verbatim).
    Quoted(&'a str),
    /// An unquoted number or id.
    Bare(&'a str),
}

impl<'a> ApValue<'a> {
    fn text(self) -> &'a str {
        match self {
            Self::Quoted(s) | Self::Bare(s) => s,
        }
    }
}

/// Splits `{ key = value }` (see module docs for the `=` rules).
fn split_aprepro(line: &str) -> Option<(&str, ApValue<'_>)> {
    let inner = line.trim().strip_prefix('{')?.strip_suffix('}')?.trim();
    if inner.len() >= 2 && inner.ends_with('"') {
        // (a) descriptor = first white-space-free token, then `=`.
        let cut = inner.find([' ', '\t']);
        if let Some(cut) = cut {
            let key = &inner[..cut];
            let after = inner[cut..].trim_start();
            if let Some(v) = after.strip_prefix('=') {
                let v = v.trim_start();
                if v.len() >= 2 && v.starts_with('"') {
                    return Some((key, ApValue::Quoted(&v[1..v.len() - 1])));
                }
            }
        }
        // (b) keys with spaces (a driver with arguments): the first ` = "`.
        if let Some(pos) = inner.find(" = \"") {
            let key = inner[..pos].trim_end();
            let v = inner[pos + 3..].trim_start();
            if !key.is_empty() && v.len() >= 2 {
                return Some((key, ApValue::Quoted(&v[1..v.len() - 1])));
            }
        }
    }
    let pos = inner.rfind('=')?;
    let key = inner[..pos].trim();
    let value = inner[pos + 1..].trim();
    if key.is_empty() || value.is_empty() {
        return None;
    }
    Some((key, ApValue::Bare(value)))
}

fn parse_aprepro(text: &str) -> Result<Vec<Evaluation>, ParamsError> {
    let mut lines = Lines::new(text, ParamsFormat::Aprepro);
    let mut evals = Vec::new();
    while !lines.at_end() {
        evals.push(parse_aprepro_block(&mut lines)?);
    }
    Ok(evals)
}

fn aprepro_header(lines: &mut Lines<'_>, key: &str) -> Result<usize, ParamsError> {
    let expected = format!("`{{ {key} = <count> }}`");
    let (n, line) = lines.take(&expected)?;
    match split_aprepro(line) {
        Some((k, ApValue::Bare(v))) if k == key => parse_count(v)
            .ok_or_else(|| lines.err(n, format!("a non-negative integer count for {key}"), line)),
        _ => Err(lines.err(n, expected, line)),
    }
}

fn parse_aprepro_block(lines: &mut Lines<'_>) -> Result<Evaluation, ParamsError> {
    let n_vars = aprepro_header(lines, "DAKOTA_VARS")?;
    let mut variables = Vec::new();
    for k in 1..=n_vars {
        let expected =
            format!("variable {k} of {n_vars} as `{{ <descriptor> = <number or \"string\"> }}`");
        let (n, line) = lines.take(&expected)?;
        let (key, value) = split_aprepro(line).ok_or_else(|| lines.err(n, &expected, line))?;
        let value = match value {
            ApValue::Quoted(s) => VarValue::Str(s.to_string()),
            ApValue::Bare(s) => classify_number(s).ok_or_else(|| lines.err(n, &expected, line))?,
        };
        variables.push(Variable {
            label: key.to_string(),
            value,
        });
    }

    let n_fns = aprepro_header(lines, "DAKOTA_FNS")?;
    let mut functions = Vec::new();
    for k in 1..=n_fns {
        let expected = format!("function {k} of {n_fns} as `{{ ASV_{k}:<label> = <asv 0..7> }}`");
        let (n, line) = lines.take(&expected)?;
        let parsed = split_aprepro(line).and_then(|(key, v)| match v {
            ApValue::Bare(v) => Some((parse_asv(v)?, strip_indexed(key, "ASV_", k)?)),
            ApValue::Quoted(_) => None,
        });
        let (asv, label) = parsed.ok_or_else(|| lines.err(n, &expected, line))?;
        functions.push(FunctionRequest {
            label: label.to_string(),
            asv,
        });
    }

    let n_dvv = aprepro_header(lines, "DAKOTA_DER_VARS")?;
    let mut derivative_variables = Vec::new();
    for k in 1..=n_dvv {
        let expected = format!(
            "derivative variable {k} of {n_dvv} as `{{ DVV_{k}:<descriptor> = <id 1..{n_vars}> }}`"
        );
        let (n, line) = lines.take(&expected)?;
        let parsed = split_aprepro(line).and_then(|(key, v)| match v {
            ApValue::Bare(v) => {
                let id = parse_count(v).filter(|&id| validate_dvv_id(id, n_vars))?;
                Some((id, strip_indexed(key, "DVV_", k)?))
            }
            ApValue::Quoted(_) => None,
        });
        let (id, descriptor) = parsed.ok_or_else(|| lines.err(n, &expected, line))?;
        derivative_variables.push(DerivativeVariable {
            id,
            descriptor: Some(descriptor.to_string()),
        });
    }

    let n_ac = aprepro_header(lines, "DAKOTA_AN_COMPS")?;
    let mut analysis_components = Vec::new();
    for k in 1..=n_ac {
        let expected = format!(
            "analysis component {k} of {n_ac} as `{{ AC_{k}:<driver> = \"<component>\" }}`"
        );
        let (n, line) = lines.take(&expected)?;
        let parsed = split_aprepro(line)
            .and_then(|(key, v)| Some((strip_indexed(key, "AC_", k)?, v.text())));
        let (driver, component) = parsed.ok_or_else(|| lines.err(n, &expected, line))?;
        analysis_components.push(AnalysisComponent {
            component: component.to_string(),
            driver: driver.to_string(),
        });
    }

    let expected = "`{ DAKOTA_EVAL_ID = <id> }`";
    let (n, line) = lines.take(expected)?;
    let eval_id = match split_aprepro(line) {
        Some(("DAKOTA_EVAL_ID", v)) => v.text().to_string(),
        _ => return Err(lines.err(n, expected, line)),
    };

    let metadata_follows = lines
        .peek()
        .and_then(|(_, l)| split_aprepro(l))
        .is_some_and(|(key, _)| key == "DAKOTA_METADATA");
    let mut metadata = Vec::new();
    if metadata_follows {
        let n_md = aprepro_header(lines, "DAKOTA_METADATA")?;
        for k in 1..=n_md {
            let expected = format!("metadata label {k} of {n_md} as `{{ MD_{k} = \"<name>\" }}`");
            let (n, line) = lines.take(&expected)?;
            let md_key = format!("MD_{k}");
            match split_aprepro(line) {
                Some((key, v)) if key == md_key => metadata.push(v.text().to_string()),
                _ => return Err(lines.err(n, expected, line)),
            }
        }
    } else if let Some((n, line)) = lines.peek() {
        let starts_block = split_aprepro(line).is_some_and(|(key, _)| key == "DAKOTA_VARS");
        if !starts_block {
            return Err(lines.err(
                n,
                "`{ DAKOTA_METADATA = <count> }` or the next evaluation's `{ DAKOTA_VARS = <count> }`",
                line,
            ));
        }
    }

    Ok(Evaluation {
        format: ParamsFormat::Aprepro,
        eval_id,
        variables,
        functions,
        derivative_variables,
        analysis_components,
        metadata,
    })
}

// ---------------------------------------------------------------------------
// JSON format

use serde_json::Value as JValue;

use super::json::{self, JsonNumber};

fn parse_json(text: &str) -> Result<Vec<Evaluation>, ParamsError> {
    let root = json::parse(text).map_err(|e| ParamsError::JsonSyntax {
        line: e.line,
        column: e.column,
        message: e.message,
    })?;
    match &root {
        JValue::Array(items) => {
            if items.is_empty() {
                return Err(ParamsError::JsonField {
                    evaluation: 1,
                    path: "(top level)".to_string(),
                    expected: "a non-empty array of evaluation objects".to_string(),
                });
            }
            items
                .iter()
                .enumerate()
                .map(|(i, item)| json_evaluation(i + 1, item, &format!("[{i}]")))
                .collect()
        }
        JValue::Object(_) => Ok(vec![json_evaluation(1, &root, "")?]),
        _ => Err(ParamsError::JsonField {
            evaluation: 1,
            path: "(top level)".to_string(),
            expected: "an evaluation object or an array of them".to_string(),
        }),
    }
}

fn json_evaluation(evaluation: usize, v: &JValue, prefix: &str) -> Result<Evaluation, ParamsError> {
    let field_err = |path: String, expected: &str| ParamsError::JsonField {
        evaluation,
        path,
        expected: expected.to_string(),
    };
    if !v.is_object() {
        return Err(field_err(format!("{prefix}(evaluation)"), "an object"));
    }
    let get_array = |key: &str, required: bool| -> Result<&[JValue], ParamsError> {
        match v.get(key) {
            Some(JValue::Array(a)) => Ok(a.as_slice()),
            None if !required => Ok(&[]),
            _ => Err(field_err(format!("{prefix}{key}"), "an array")),
        }
    };

    let mut variables = Vec::new();
    for (i, item) in get_array("variables", true)?.iter().enumerate() {
        let path = format!("{prefix}variables[{i}]");
        let label = item
            .get("label")
            .and_then(JValue::as_str)
            .ok_or_else(|| field_err(format!("{path}.label"), "a string"))?;
        let value = match item.get("value") {
            Some(JValue::String(s)) => VarValue::Str(s.clone()),
            // An integer literal is an integer variable, anything else a real (§2.3).
            Some(JValue::Number(n)) => match json::number(n) {
                JsonNumber::Integer(i) => VarValue::Integer(i),
                JsonNumber::Real(x) => VarValue::Real(x),
            },
            _ => return Err(field_err(format!("{path}.value"), "a number or a string")),
        };
        variables.push(Variable {
            label: label.to_string(),
            value,
        });
    }

    let mut functions = Vec::new();
    for (i, item) in get_array("responses", true)?.iter().enumerate() {
        let path = format!("{prefix}responses[{i}]");
        let label = item
            .get("label")
            .and_then(JValue::as_str)
            .ok_or_else(|| field_err(format!("{path}.label"), "a string"))?;
        let asv = item
            .get("active_set")
            .and_then(json::as_count)
            .and_then(|a| u8::try_from(a).ok())
            .filter(|&a| a <= 7)
            .ok_or_else(|| field_err(format!("{path}.active_set"), "an integer 0..=7"))?;
        functions.push(FunctionRequest {
            label: label.to_string(),
            asv,
        });
    }

    let n_vars = variables.len();
    let mut derivative_variables = Vec::new();
    for (i, item) in get_array("derivative_variables", true)?.iter().enumerate() {
        let id = json::as_count(item)
            .and_then(|id| usize::try_from(id).ok())
            .filter(|&id| validate_dvv_id(id, n_vars))
            .ok_or_else(|| {
                field_err(
                    format!("{prefix}derivative_variables[{i}]"),
                    &format!("an integer 1..={n_vars} (a position in `variables`)"),
                )
            })?;
        derivative_variables.push(DerivativeVariable {
            id,
            descriptor: None,
        });
    }

    let mut analysis_components = Vec::new();
    for (i, item) in get_array("analysis_components", false)?.iter().enumerate() {
        let path = format!("{prefix}analysis_components[{i}]");
        let component = item
            .get("component")
            .and_then(JValue::as_str)
            .ok_or_else(|| field_err(format!("{path}.component"), "a string"))?;
        let driver = item
            .get("driver")
            .and_then(JValue::as_str)
            .ok_or_else(|| field_err(format!("{path}.driver"), "a string"))?;
        analysis_components.push(AnalysisComponent {
            component: component.to_string(),
            driver: driver.to_string(),
        });
    }

    let eval_id = match v.get("eval_id") {
        Some(JValue::String(s)) => s.clone(),
        Some(n @ JValue::Number(_)) if json::as_count(n).is_some() => {
            json::as_count(n).map(|u| u.to_string()).unwrap_or_default()
        }
        _ => {
            return Err(field_err(
                format!("{prefix}eval_id"),
                "a string such as \"1\" or \"1:2\"",
            ))
        }
    };

    let mut metadata = Vec::new();
    for (i, item) in get_array("metadata", false)?.iter().enumerate() {
        let name = item
            .as_str()
            .ok_or_else(|| field_err(format!("{prefix}metadata[{i}]"), "a string"))?;
        metadata.push(name.to_string());
    }

    Ok(Evaluation {
        format: ParamsFormat::Json,
        eval_id,
        variables,
        functions,
        derivative_variables,
        analysis_components,
        metadata,
    })
}

// ---------------------------------------------------------------------------
// writers

fn standard_value(v: &VarValue) -> String {
    match v {
        VarValue::Real(x) => c_sci15(*x),
        VarValue::Integer(i) => i.to_string(),
        VarValue::Str(s) => s.clone(),
    }
}

fn push_standard_line(out: &mut String, value: &str, tag: &str) {
    out.push_str(&pad_left_bytes(value, 43));
    out.push(' ');
    out.push_str(tag);
    out.push('\n');
}

/// DVV descriptor to write for derivative variable `k` (0-based).
fn dvv_tag_descriptor(eval: &Evaluation, k: usize) -> &str {
    eval.dvv_descriptor(k).unwrap_or("")
}

/// Writes one evaluation exactly as Dakota 6.24 writes a standard parameters
/// file (§2.1): values right-justified to 43 bytes, reals `%.15e`, all six
/// sections in order, trailing newline.  A DVV entry without a descriptor
/// gets the label of the variable it points to.
pub fn write_standard(eval: &Evaluation) -> String {
    let mut out = String::new();
    push_standard_line(&mut out, &eval.variables.len().to_string(), "variables");
    for v in &eval.variables {
        push_standard_line(&mut out, &standard_value(&v.value), &v.label);
    }
    push_standard_line(&mut out, &eval.functions.len().to_string(), "functions");
    for (i, f) in eval.functions.iter().enumerate() {
        let tag = format!("ASV_{}:{}", i + 1, f.label);
        push_standard_line(&mut out, &f.asv.to_string(), &tag);
    }
    push_standard_line(
        &mut out,
        &eval.derivative_variables.len().to_string(),
        "derivative_variables",
    );
    for (k, dv) in eval.derivative_variables.iter().enumerate() {
        let tag = format!("DVV_{}:{}", k + 1, dvv_tag_descriptor(eval, k));
        push_standard_line(&mut out, &dv.id.to_string(), &tag);
    }
    push_standard_line(
        &mut out,
        &eval.analysis_components.len().to_string(),
        "analysis_components",
    );
    for (i, ac) in eval.analysis_components.iter().enumerate() {
        let tag = format!("AC_{}:{}", i + 1, ac.driver);
        push_standard_line(&mut out, &ac.component, &tag);
    }
    push_standard_line(&mut out, &eval.eval_id, "eval_id");
    push_standard_line(&mut out, &eval.metadata.len().to_string(), "metadata");
    for (i, name) in eval.metadata.iter().enumerate() {
        push_standard_line(&mut out, name, &format!("MD_{}", i + 1));
    }
    out
}

fn push_aprepro_line(out: &mut String, key: &str, value: &str, quoted: bool) {
    out.push_str("                    { ");
    out.push_str(&pad_right_bytes(key, 15));
    out.push_str(" = ");
    if quoted {
        // Dakota applies setw(22) to the opening quote only (fixtures).
        out.push_str(&pad_left_bytes("\"", 22));
        out.push_str(value);
        out.push('"');
    } else {
        out.push_str(&pad_left_bytes(value, 22));
    }
    out.push_str(" }\n");
}

/// Writes one evaluation in Dakota 6.24's aprepro layout (§2.2): 20 spaces,
/// `{ `, key left-justified to 15 bytes, ` = `, numbers right-justified to 22
/// bytes, strings as 21 spaces and the double-quoted string, ` }`.
pub fn write_aprepro(eval: &Evaluation) -> String {
    let mut out = String::new();
    let count = |n: usize| n.to_string();
    push_aprepro_line(&mut out, "DAKOTA_VARS", &count(eval.variables.len()), false);
    for v in &eval.variables {
        match &v.value {
            VarValue::Str(s) => push_aprepro_line(&mut out, &v.label, s, true),
            other => push_aprepro_line(&mut out, &v.label, &standard_value(other), false),
        }
    }
    push_aprepro_line(&mut out, "DAKOTA_FNS", &count(eval.functions.len()), false);
    for (i, f) in eval.functions.iter().enumerate() {
        let key = format!("ASV_{}:{}", i + 1, f.label);
        push_aprepro_line(&mut out, &key, &f.asv.to_string(), false);
    }
    push_aprepro_line(
        &mut out,
        "DAKOTA_DER_VARS",
        &count(eval.derivative_variables.len()),
        false,
    );
    for (k, dv) in eval.derivative_variables.iter().enumerate() {
        let key = format!("DVV_{}:{}", k + 1, dvv_tag_descriptor(eval, k));
        push_aprepro_line(&mut out, &key, &dv.id.to_string(), false);
    }
    push_aprepro_line(
        &mut out,
        "DAKOTA_AN_COMPS",
        &count(eval.analysis_components.len()),
        false,
    );
    for (i, ac) in eval.analysis_components.iter().enumerate() {
        let key = format!("AC_{}:{}", i + 1, ac.driver);
        push_aprepro_line(&mut out, &key, &ac.component, true);
    }
    push_aprepro_line(&mut out, "DAKOTA_EVAL_ID", &eval.eval_id, false);
    push_aprepro_line(
        &mut out,
        "DAKOTA_METADATA",
        &count(eval.metadata.len()),
        false,
    );
    for (i, name) in eval.metadata.iter().enumerate() {
        push_aprepro_line(&mut out, &format!("MD_{}", i + 1), name, true);
    }
    out
}

use serde_json::Value as Json;

fn json_value(eval: &Evaluation) -> Json {
    use serde_json::Map;
    let mut obj = Map::new();
    // Inserted in sorted key order, as Dakota writes them.
    let acs: Vec<Json> = eval
        .analysis_components
        .iter()
        .map(|ac| {
            let mut m = Map::new();
            m.insert("component".into(), Json::from(ac.component.clone()));
            m.insert("driver".into(), Json::from(ac.driver.clone()));
            Json::Object(m)
        })
        .collect();
    obj.insert("analysis_components".into(), Json::Array(acs));
    let dvv: Vec<Json> = eval
        .derivative_variables
        .iter()
        .map(|d| Json::from(d.id))
        .collect();
    obj.insert("derivative_variables".into(), Json::Array(dvv));
    obj.insert("eval_id".into(), Json::from(eval.eval_id.clone()));
    let md: Vec<Json> = eval
        .metadata
        .iter()
        .map(|m| Json::from(m.clone()))
        .collect();
    obj.insert("metadata".into(), Json::Array(md));
    let responses: Vec<Json> = eval
        .functions
        .iter()
        .map(|f| {
            let mut m = Map::new();
            m.insert("active_set".into(), Json::from(f.asv));
            m.insert("label".into(), Json::from(f.label.clone()));
            Json::Object(m)
        })
        .collect();
    obj.insert("responses".into(), Json::Array(responses));
    let vars: Vec<Json> = eval
        .variables
        .iter()
        .map(|v| {
            let mut m = Map::new();
            m.insert("label".into(), Json::from(v.label.clone()));
            let value = match &v.value {
                // Non-finite reals become `null` (JSON has no NaN).
                VarValue::Real(x) => Json::from(*x),
                VarValue::Integer(i) => Json::from(*i),
                VarValue::Str(s) => Json::from(s.clone()),
            };
            m.insert("value".into(), value);
            Json::Object(m)
        })
        .collect();
    obj.insert("variables".into(), Json::Array(vars));
    Json::Object(obj)
}

fn pretty(v: &Json) -> String {
    let mut buf = Vec::new();
    let fmt = serde_json::ser::PrettyFormatter::with_indent(b"    ");
    let mut ser = serde_json::Serializer::with_formatter(&mut buf, fmt);
    // Serializing a `Value` into a Vec cannot fail (no I/O, no non-string keys).
    if v.serialize(&mut ser).is_err() {
        return String::new();
    }
    String::from_utf8(buf).unwrap_or_default()
}

/// Writes one evaluation in Dakota 6.24's JSON layout (§2.3): keys sorted,
/// 4-space indentation, shortest round-trip reals, no trailing newline.
pub fn write_json(eval: &Evaluation) -> String {
    pretty(&json_value(eval))
}

/// Writes a parameters file holding one or more evaluations in `format`
/// (a batch: concatenated blocks, or a JSON array when there is more than one).
pub fn write_parameters(evals: &[Evaluation], format: ParamsFormat) -> String {
    match format {
        ParamsFormat::Standard => evals.iter().map(write_standard).collect(),
        ParamsFormat::Aprepro => evals.iter().map(write_aprepro).collect(),
        ParamsFormat::Json => match evals {
            [single] => write_json(single),
            many => pretty(&Json::Array(many.iter().map(json_value).collect())),
        },
    }
}
