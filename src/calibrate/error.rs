//! Typed errors of `mlsm calibrate`. Each names the deck line (0 = the deck as a whole, shown as
//! `deck`) and the keyword concerned, as [`DeckError`] does.

use thiserror::Error;

use crate::dakota::deck::DeckError;

fn at(line: usize) -> String {
    if line == 0 {
        "deck".to_string()
    } else {
        format!("line {line}")
    }
}

/// Why a calibration cannot start or had to stop.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum CalibrateError {
    /// The deck does not parse or validate (the parser's error names line and keyword).
    #[error("{0}")]
    Deck(#[from] DeckError),

    /// A construct the deck parser accepts (Dakota has it) but the built-in solver cannot honour.
    #[error("{}: `{keyword}`: {message}", at(*.line))]
    Unsupported {
        /// Deck line of the keyword.
        line: usize,
        /// The keyword.
        keyword: String,
        /// Why, and what to use instead.
        message: String,
    },

    /// A value the fallback must refuse (e.g. a negative weight).
    #[error("{}: `{keyword}`: {message}", at(*.line))]
    BadValue {
        /// Deck line of the keyword.
        line: usize,
        /// The keyword.
        keyword: String,
        /// What is wrong and what is allowed.
        message: String,
    },

    /// The calibration data file does not match the deck.
    #[error("{}: `calibration_data_file` {file}: {source}", at(*.line))]
    Data {
        /// Deck line of `calibration_data_file`.
        line: usize,
        /// The file as named in the deck.
        file: String,
        /// The data error (its line is the data file's).
        source: DeckError,
    },

    /// The `analysis_drivers` string cannot be turned into a command.
    #[error("{}: `analysis_drivers`: driver {driver:?}: {message}", at(*.line))]
    DriverCommand {
        /// Deck line of `analysis_drivers`.
        line: usize,
        /// The driver string.
        driver: String,
        /// What is wrong.
        message: String,
    },

    /// The study was aborted during an evaluation, as Dakota aborts it: the driver could not be
    /// run or wrote no readable results, or it failed under `failure_capture abort`, or retries
    /// or continuation were exhausted.
    #[error("{}: `{keyword}`: evaluation {eval_id}: {message}", at(*.line))]
    Aborted {
        /// Deck line of `analysis_drivers` (or of `failure_capture` for a captured failure).
        line: usize,
        /// `analysis_drivers` or `failure_capture`.
        keyword: String,
        /// Dakota's evaluation id.
        eval_id: usize,
        /// Dakota's message for the abort.
        message: String,
    },
}
