//! Fig. 1: the modified couple stress theory's phase and group velocity (closed form, no runs).

use super::common::*;
use super::{ReproduceError, Scale, StudyOutput, Table};
use crate::plot::{Axis, Figure, LegendPosition, LinePlot, RefLine, Series, PALETTE};
use crate::theory::{self};

/// Fig. 1: c₂* = √(1 + l²k₁²) (Eq. 37) and c_g* = (1 + 2l²k₁²)/√(1 + l²k₁²) (Eq. 38) against
/// l·k₁ on log–log axes.
pub fn study(_scale: Scale) -> Result<StudyOutput, ReproduceError> {
    let study = "fig01_mcst";
    let pts = theory::fig1_curve(1e-2, 1e2, 201).map_err(|e| fail(study, e))?;
    // Eq. 36: the real wave reaches c₁ at l·k₁ = √((λ+µ)/µ); for the Table 2 lattice
    // λ/µ = (1 − ξ)/(1 + ξ).
    let xi = TABLE2.ks / TABLE2.kn;
    let lk_c1 = (1.0 + (1.0 - xi) / (1.0 + xi)).sqrt();
    let phase: Vec<(f64, f64)> = pts.iter().map(|p| (p.lk1, p.c2_star)).collect();
    let group: Vec<(f64, f64)> = pts.iter().map(|p| (p.lk1, p.cg_star)).collect();
    let a = LinePlot::new(
        "(a) phase velocity c₂* = c₂/c₂⁰ (Eq. 37)",
        Axis::log10("l·k₁"),
        Axis::log10("c₂* (dimensionless)"),
    )
    .series(Series::new("c₂* (Eq. 37)", phase))
    .ref_line(RefLine::vertical(lk_c1).label("c₂ = c₁ (Eq. 36, ξ = 0.2)"))
    .legend(LegendPosition::UpperLeft);
    let b = LinePlot::new(
        "(b) group velocity c_g* = c_g/c₂⁰ (Eq. 38)",
        Axis::log10("l·k₁"),
        Axis::log10("c_g* (dimensionless)"),
    )
    .series(Series::new("c_g* (Eq. 38)", group).color(PALETTE[1]))
    .legend(LegendPosition::UpperLeft);
    let fig = Figure::new(
        "Fig. 1 Dimensionless phase and group velocities of the modified couple stress theory against l·k₁",
    )
    .panel(a)
    .panel(b);
    let rows_csv: Vec<Vec<f64>> = pts
        .iter()
        .map(|p| vec![p.lk1, p.c2_star, p.cg_star])
        .collect();
    Ok(StudyOutput {
        tables: vec![Table {
            name: study.into(),
            csv: csv(&["lk1", "c2_star", "cg_star"], &rows_csv),
        }],
        figures: vec![figure(study, fig, 1200, 600)],
        rows: Vec::new(),
        markdown: format!(
            "![{study}]({study}.png)\n\nClosed forms (`crate::theory::mcst`). Both velocities rise monotonically with l·k₁; the \
             phase velocity reaches c₁ at l·k₁ = √((λ+µ)/µ) = {} for the Table 2 lattice (Eq. 36). \
             The paper states no numbers for this figure.\n",
            fmt4(lk_c1)
        ),
    })
}
