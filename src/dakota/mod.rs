//! # dakota: the Dakota 6.24 fork-interface file protocol (pure text in, text out)
//!
//! Dakota runs a driver as `driver <params> <results>` (docs/dakota-protocol.md §1); the
//! driver reads the parameters file, computes exactly what the active set
//! vector asks for, and writes the results file.  This module implements both
//! file formats as pure functions on strings; the CLI does the file I/O and
//! atomic writes.
//!
//! * [`params`]: parameters files in the three formats of docs/dakota-protocol.md §2
//!   (standard, aprepro, JSON; batch files of several evaluations), parsed
//!   into [`Evaluation`]s with typed variables, ASV, DVV, analysis components,
//!   string eval ids and metadata labels; and written back byte-for-byte in
//!   Dakota's layout ([`write_standard`], [`write_aprepro`], [`write_json`]).
//! * [`deck`]: the subset of Dakota's input language that NL2SOL calibration
//!   decks use, for the built-in fallback solver.
//! * [`format`]: the one [`ParamsFormat`] and [`ResultsFormat`] that the deck, the
//!   readers and writers, the driver and the fork interface share.
//! * [`results`]: results files, [`results::write`] so Dakota accepts them
//!   ([`write_results`], [`write_fail`], [`write_results_batch`]) and
//!   [`results::read`] by Dakota 6.24's exact rules ([`read_results`]), reproducing
//!   every row of docs/dakota-protocol.md §3.5 that concerns file contents.
//! * [`output`]: Dakota's own tabular data file and the final blocks of its log,
//!   written for the built-in solver and read from a real Dakota run.
//!
//! JSON texts are parsed by serde_json with its `float_roundtrip` feature, which
//! reads Dakota's shortest round-trip doubles back bit for bit.
//!
//! Protocol facts the code relies on, with their evidence ids:
//! * ASV bit 1 value, bit 2 gradient, bit 4 Hessian; write exactly what is
//!   asked (§2.6, s22, p06 ASV 2, p06b ASV 4, p07 ASV `1 0`).
//! * eval_id is a string (`1:2` batch, `2:3` nested, §2.1); response labels
//!   change with calibration data (§2.1), so use positions.
//! * Results: values, then gradients, then Hessians (§3.1, g07); brackets as
//!   separate tokens (g02*); subnormal or out-of-range function values crash
//!   Dakota (s20d–s20f); failure is a first token starting with `fail` or
//!   `{"fail": true}` (§3.4).
//!
//! Nothing here panics on any input: every index into user data is checked,
//! and every malformed input is a typed error naming the line, key or label.

mod cnum;
pub mod deck;
pub mod format;
mod json;
pub mod output;
pub mod params;
pub mod results;

pub use params::{
    detect_format, parse_parameters, write_aprepro, write_json, write_parameters, write_standard,
    AnalysisComponent, DerivativeVariable, Evaluation, FunctionRequest, ParamsError, ParamsFormat,
    VarValue, Variable,
};
pub use results::{
    read_results, read_results_for, write_fail, write_results, write_results_batch, AbortCause,
    BatchEntry, FunctionResponse, MetadataValue, Part, ReadProblem, Responses, ResultsError,
    ResultsFormat, ResultsOutcome, ResultsReadError,
};

#[cfg(test)]
mod params_tests;
#[cfg(test)]
mod prop_tests;
#[cfg(test)]
mod results_tests;
