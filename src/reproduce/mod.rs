//! The paper reproduction (`scripts/reproduce`, `mlsm reproduce`): every study of the paper as a
//! pure function from a [`Scale`] to a [`StudyOutput`] — tidy CSV tables, figures and the rows
//! of `results/REPORT.md`'s comparison table. No I/O here: the CLI writes the files, runs the
//! Dakota decks and assembles the report.
//!
//! Each study lives in its own file:
//! - [`paper`]: Figs. 1, 4–8, 10 and 11 (theory curves, sources, the ζ, ξ, d and I sweeps);
//! - [`fem_check`]: Fig. 9 (snapshots, classical against micro-polar) and Figs. 13–14 (LSM
//!   against the P1 FEM on the same nodes, and the FEM's convergence);
//! - [`dispersion_fig`]: Fig. 15 (ω against k, Bloch curves, the Eq. 32 fit);
//! - [`history`]: the calibration history (the analogue of Fig. 12) from Dakota tabular data;
//! - [`report`]: the comparison table and `REPORT.md` text.

pub mod dispersion_fig;
pub mod fem_check;
pub mod history;
pub mod paper;
pub mod report;

use thiserror::Error;

use crate::plot::{Figure, PlotError};

/// Model sizes of a reproduction run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scale {
    /// Coarse, CI-sized models: the whole reproduction in under 10 minutes on 2 cores.
    Quick,
    /// The paper's model sizes.
    Full,
}

/// A tidy CSV table, written as `results/<name>.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// File stem, e.g. `fig06_damping`.
    pub name: String,
    /// The CSV text, header first.
    pub csv: String,
}

/// A figure, written as `results/<name>.png` and `.svg`, with its data as `<name>.data.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct NamedFigure {
    /// File stem, e.g. `fig06_damping`.
    pub name: String,
    pub figure: Figure,
    /// Image size (px).
    pub width: u32,
    pub height: u32,
}

/// One row of the report's table: a number the paper states against this implementation's.
#[derive(Debug, Clone, PartialEq)]
pub struct ReportRow {
    /// Stable identifier, e.g. `ratio_with_rotation`; the regeneration test keys on it.
    pub id: String,
    /// What it is, e.g. "c_P/c_S with rotation (Sec. 3.5)".
    pub quantity: String,
    /// The paper's value as printed (text: some are ranges or qualitative).
    pub paper: String,
    /// The paper's value as a number, when it has one.
    pub paper_value: Option<f64>,
    /// This implementation's value.
    pub ours: f64,
    /// Unit of both values ("" for dimensionless).
    pub unit: String,
    /// Relative tolerance within which a re-run must regenerate `ours` (from the numerics:
    /// deterministic runs are bit-identical, so this covers quick-vs-full model differences
    /// only when the row says so).
    pub tolerance: f64,
    /// The physical or numerical cause of any difference, with numbers.
    pub cause: String,
}

/// What a study produces.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct StudyOutput {
    pub tables: Vec<Table>,
    pub figures: Vec<NamedFigure>,
    pub rows: Vec<ReportRow>,
    /// Markdown section for REPORT.md (figures are referenced by file name).
    pub markdown: String,
}

/// Why a study could not be completed.
#[derive(Debug, Error)]
pub enum ReproduceError {
    #[error("{study}: {message}")]
    Study { study: String, message: String },
    #[error(transparent)]
    Plot(#[from] PlotError),
}
