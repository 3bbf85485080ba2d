//! Fig. 7: the velocity ratio c_P/c_S against the stiffness ratio ξ.

use super::common::*;
use super::{ReproduceError, Scale, StudyOutput, Table};
use crate::plot::{
    Axis, Figure, LegendPosition, LinePlot, LineStyle, Marker, RefLine, Series, PALETTE,
};
use crate::theory::{self, RotationLimit};

/// Fig. 7: c_P/c_S against ξ: both rotation limits in closed form and simulated picks (buried
/// P/S at I = I⁰ and at I = 10⁴·I⁰; surface P/R at I = I⁰).
pub fn study(scale: Scale) -> Result<StudyOutput, ReproduceError> {
    let study = "fig07_ratio_xi";
    let xis: Vec<f64> = match scale {
        Scale::Full => vec![0.05, 0.1, 0.2, 0.3, 0.4, 0.6, 0.8, 1.0],
        Scale::Quick => vec![0.05, 0.2, 0.5, 1.0],
    };
    let base = {
        let mut m = picking_model(scale);
        m.dt = None; // ξ up to 1 at I⁰ halves Δt_cr (Ω_r² = 24 Ks/m)
        m.inertia = InertiaSpec::Ratio(1.0);
        m.mass = match m.mass {
            MassSpec::Mass(_) => MassSpec::Density(COPPER_DENSITY),
            x => x,
        };
        m
    };
    let mut models = Vec::new();
    for ir in [1.0, FROZEN_INERTIA_RATIO] {
        for &xi in &xis {
            let mut m = base.clone();
            m.xi = xi;
            m.inertia = InertiaSpec::Ratio(ir);
            models.push(m);
        }
    }
    let runs = run_all(study, &models)?;
    let n = xis.len();
    let curve = theory::fig7_ratio_vs_xi(0.0, 1.0, 101).map_err(|e| fail(study, e))?;
    let mut sim_rel = Vec::new();
    let mut sim_frz = Vec::new();
    let mut sim_pr = Vec::new();
    let mut table = Vec::new();
    let mut dev_rel = 0.0f64;
    let mut dev_frz = 0.0f64;
    for (k, &xi) in xis.iter().enumerate() {
        let a_rel = runs[k].analysis(study)?;
        let a_frz = runs[n + k].analysis(study)?;
        let rel = theory::ratio_sq(xi, RotationLimit::Relaxed)
            .map_err(|e| fail(study, e))?
            .sqrt();
        let frz = theory::ratio_sq(xi, RotationLimit::Frozen)
            .map_err(|e| fail(study, e))?
            .sqrt();
        let (r1, r2, r3) = (
            or_nan(a_rel.ratio_ps),
            or_nan(a_frz.ratio_ps),
            or_nan(a_rel.ratio_pr),
        );
        dev_rel = dev_rel.max((r1 / rel - 1.0).abs());
        dev_frz = dev_frz.max((r2 / frz - 1.0).abs());
        sim_rel.push((xi, r1));
        sim_frz.push((xi, r2));
        sim_pr.push((xi, r3));
        table.push(vec![xi, rel, frz, r1, r2, r3]);
    }
    let fig = Figure::new(format!(
        "Fig. 7 Velocity ratio c_P/c_S against stiffness ratio ξ: rotation limits and simulated picks; {}",
        scale_note(scale)
    ))
    .panel(
        LinePlot::new(
            "c_P/c_S against ξ = Ks/Kn",
            Axis::linear("ξ = Ks/Kn").range(0.0, 1.0),
            Axis::linear("c_P/c_S"),
        )
        .series(Series::new(
            "relaxed √((3+ξ)/(1+ξ)) (Eq. 71)",
            curve.iter().map(|p| (p.xi, p.relaxed)).collect(),
        ))
        .series(
            Series::new(
                "frozen √((3+ξ)/(1+3ξ))",
                curve.iter().map(|p| (p.xi, p.frozen)).collect(),
            )
            .line(LineStyle::Dashed),
        )
        .series(
            Series::new("simulated P/S, I = I⁰", sim_rel)
                .line(LineStyle::None)
                .marker(Marker::Circle)
                .color(PALETTE[0]),
        )
        .series(
            Series::new("simulated P/S, I = 10⁴·I⁰", sim_frz)
                .line(LineStyle::None)
                .marker(Marker::Square)
                .color(PALETTE[1]),
        )
        .series(
            Series::new("simulated P/R (surface Rayleigh), I = I⁰", sim_pr)
                .line(LineStyle::None)
                .marker(Marker::Triangle)
                .color(PALETTE[3]),
        )
        .ref_line(RefLine::horizontal(3f64.sqrt()).label("√3"))
        .ref_line(RefLine::horizontal(COPPER_RATIO).label("copper 1.9304"))
        .legend(LegendPosition::LowerLeft),
    );
    let rows = vec![
        row(
            "fig07_ratio_xi0",
            "c_P/c_S of the LSM at Ks = 0 (Eq. 71; both limits)",
            "√3",
            Some(3f64.sqrt()),
            theory::ratio_sq(0.0, RotationLimit::Relaxed)
                .map_err(|e| fail(study, e))?
                .sqrt(),
            "",
            TOL_EXACT,
            String::new(),
        ),
        row(
            "fig07_sim_relaxed_max_dev",
            "Largest |simulated P/S ÷ Eq. 71 − 1| over ξ, I = I⁰",
            "0 (Eq. 71 plotted)",
            None,
            dev_rel,
            "",
            TOL_RUN,
            "Finite-frequency dispersion of the lattice at the source band (kd and ω/Ω_r not zero) \
             and the pick lags not removed by the fitted intercepts."
                .to_string(),
        ),
        row(
            "fig07_sim_frozen_max_dev",
            "Largest |simulated P/S ÷ frozen limit − 1| over ξ, I = 10⁴·I⁰",
            "not shown by the paper",
            None,
            dev_frz,
            "",
            TOL_RUN,
            "The paper's Fig. 7 ('classical LSM') plots Eq. 71, which is the relaxed limit, although \
             it calls the large-inertia model classical; with I → ∞ the simulated ratios follow \
             the frozen curve √((3+ξ)/(1+3ξ)) instead."
                .to_string(),
        ),
    ];
    Ok(StudyOutput {
        tables: vec![Table {
            name: study.into(),
            csv: csv(
                &[
                    "xi",
                    "ratio_relaxed",
                    "ratio_frozen",
                    "sim_ps_inertia_1",
                    "sim_ps_inertia_1e4",
                    "sim_pr_inertia_1",
                ],
                &table,
            ),
        }],
        figures: vec![figure(study, fig, 1200, 800)],
        rows,
        markdown: format!(
            "![{study}]({study}.png)\n\nSimulated ratios: least-squares P and S (or R) velocities \
             over the buried (surface) receivers, {}; Ricker delayed to start at rest.\n",
            scale_note(scale)
        ),
    })
}
