//! The paper reproduction (`scripts/reproduce`, `mlsm reproduce`): every study of the paper as a
//! pure function from a [`Scale`] to a [`StudyOutput`] — tidy CSV tables, figures and the rows
//! of `results/REPORT.md`'s comparison table. No I/O here: the CLI writes the files, runs the
//! Dakota decks and assembles the report.
//!
//! Each study lives in its own file:
//! - [`table2`]: Table 2's inputs against copper and the lattice they define;
//! - [`fig01_mcst`], [`fig04_05_sources`], [`fig06_damping`], [`fig07_ratio_xi`],
//!   [`fig08_spacing`], [`fig10_poisson`], [`fig11_inertia`]: Figs. 1, 4–8, 10 and 11 (theory
//!   curves, sources, the ζ, ξ, d and I sweeps), on the models of [`common`];
//! - [`fem_check`]: Fig. 9 (snapshots, classical against micro-polar) and Figs. 13–14 (LSM
//!   against the P1 FEM on the same nodes, and the FEM's convergence);
//! - [`dispersion_fig`]: Fig. 15 (ω against k, Bloch curves, the Eq. 32 fit);
//! - [`history`]: the calibration history (the analogue of Fig. 12) from Dakota tabular data;
//! - [`calib_band`]: the calibrated lattices across the band (Bloch, leapfrog, simulated),
//!   their stop band and static constants, from the same runs' best points;
//! - [`report`]: the comparison table and `REPORT.md` text.

pub mod band_fit;
pub mod calib_band;
pub mod common;
pub mod dispersion_fig;
pub mod fem_check;
pub mod fig01_mcst;
pub mod fig04_05_sources;
pub mod fig06_damping;
pub mod fig07_ratio_xi;
pub mod fig08_spacing;
pub mod fig10_poisson;
pub mod fig11_inertia;
pub mod history;
pub mod report;
pub mod table2;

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

impl ReportRow {
    /// A row for a value computed from a run's files that the paper gives no number for:
    /// regenerated to 1e-9, with no cause (set `cause` with struct update where one is due).
    pub fn from_run(id: String, quantity: String, paper: &str, ours: f64, unit: &str) -> Self {
        ReportRow {
            id,
            quantity,
            paper: paper.into(),
            paper_value: None,
            ours,
            unit: unit.into(),
            tolerance: 1e-9,
            cause: String::new(),
        }
    }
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
    /// A bad input file (given as text by the CLI): its name, the line (0 when unknown).
    #[error("{file}: line {line}: {message}")]
    Input {
        file: String,
        line: usize,
        message: String,
    },
    #[error(transparent)]
    Plot(#[from] PlotError),
}

/// A study that needs nothing but its scale.
#[derive(Debug, Clone, Copy)]
pub struct Study {
    /// Name used by `mlsm reproduce --only` and in the report.
    pub name: &'static str,
    /// Section heading in REPORT.md.
    pub title: &'static str,
    pub run: fn(Scale) -> Result<StudyOutput, ReproduceError>,
}

/// Every scale-only study, in report order. The calibration history ([`history::study`]) reads
/// the calibration runs' files and is run by the CLI beside these.
pub fn studies() -> Vec<Study> {
    vec![
        Study {
            name: "table2",
            title: "Table 2: the identified inputs and the lattice they define",
            run: table2::study,
        },
        Study {
            name: "fig01",
            title: "Fig. 1: modified couple stress theory, phase and group velocity",
            run: fig01_mcst::study,
        },
        Study {
            name: "fig04_05",
            title: "Figs. 4 and 5: cosine and Ricker sources",
            run: fig04_05_sources::study,
        },
        Study {
            name: "fig06",
            title: "Fig. 6: numerical damping",
            run: fig06_damping::study,
        },
        Study {
            name: "fig07",
            title: "Fig. 7: velocity ratio against stiffness ratio",
            run: fig07_ratio_xi::study,
        },
        Study {
            name: "fig08",
            title: "Fig. 8: lattice spacing",
            run: fig08_spacing::study,
        },
        Study {
            name: "fig09",
            title: "Fig. 9: wavefield snapshots at 4 µs, classical against micro-polar",
            run: fem_check::snapshots,
        },
        Study {
            name: "fig10",
            title:
                "Fig. 10 and Sec. 3.5: velocity ratio and Poisson's ratio with and without rotation",
            run: fig10_poisson::study,
        },
        Study {
            name: "fig11",
            title: "Fig. 11: velocities against micro-inertia",
            run: fig11_inertia::study,
        },
        Study {
            name: "fig13_14",
            title: "Figs. 13 and 14: classical LSM against the P1 FEM on the same nodes, and the FEM's convergence",
            run: fem_check::fem_comparison,
        },
        Study {
            name: "fig15",
            title: "Fig. 15: dispersion, ω against k for P and S, Bloch curves and the Eq. 32 fit",
            run: dispersion_fig::study,
        },
    ]
}
