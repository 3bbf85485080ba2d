//! Typed deck errors and warnings. Every error names the line (1-based; 0 when
//! the problem concerns the deck as a whole, e.g. a missing block), the
//! keyword as the deck spelled it, and what is allowed instead.

use std::fmt;

/// What went wrong, for callers that want to branch on the class of error.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DeckErrorKind {
    /// Lexical problem: unterminated string, typographic quote, stray `*`/`:`.
    Syntax,
    /// A word that is no keyword of the supported subset (nor of Dakota
    /// as far as this parser knows), or an abbreviation.
    UnknownKeyword,
    /// A real Dakota keyword that the built-in fallback deliberately rejects.
    Unsupported,
    /// A keyword that belongs under a parent keyword which was not given.
    Misplaced,
    /// A keyword or block given twice.
    Duplicate,
    /// One of the required blocks (method, variables, interface, responses)
    /// is missing.
    MissingBlock,
    /// A required keyword is missing (e.g. `analysis_drivers`, `no_hessians`).
    MissingKeyword,
    /// A value of the wrong type or out of its allowed range.
    BadValue,
    /// A list whose length does not match the declared count.
    CountMismatch,
    /// `lower_bounds > upper_bounds`, or an initial point outside the bounds.
    Bounds,
    /// Two mutually exclusive keywords.
    Conflict,
    /// A `*_pointer` naming an id that no block carries.
    Pointer,
    /// A problem in a calibration data file (the line is the data file's).
    Data,
}

/// A deck (or calibration data) error: line, keyword and message.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}: `{keyword}`: {message}", line_label(*.line))]
pub struct DeckError {
    /// Class of the error.
    pub kind: DeckErrorKind,
    /// 1-based line in the deck (or data file); 0 = the deck as a whole.
    pub line: usize,
    /// The offending keyword as spelled in the deck (or a block name).
    pub keyword: String,
    /// What is wrong and what is allowed.
    pub message: String,
}

fn line_label(line: usize) -> String {
    if line == 0 {
        "deck".to_string()
    } else {
        format!("line {line}")
    }
}

impl DeckError {
    /// Build an error.
    pub fn new(
        kind: DeckErrorKind,
        line: usize,
        keyword: impl Into<String>,
        message: impl Into<String>,
    ) -> Self {
        DeckError {
            kind,
            line,
            keyword: keyword.into(),
            message: message.into(),
        }
    }
}

/// Something the deck says that the fallback ignores or that Dakota itself
/// would treat differently; returned as data next to the parsed deck.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DeckWarning {
    /// 1-based line in the deck.
    pub line: usize,
    /// The keyword concerned, as spelled in the deck.
    pub keyword: String,
    /// Explanation.
    pub message: String,
}

impl fmt::Display for DeckWarning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}: `{}`: {}",
            line_label(self.line),
            self.keyword,
            self.message
        )
    }
}
