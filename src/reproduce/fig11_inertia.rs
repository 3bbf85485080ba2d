//! Fig. 11: P and S velocities against the micro-inertia I/I⁰.

use std::f64::consts::PI;

use rayon::prelude::*;

use super::common::*;
use super::{ReproduceError, Scale, StudyOutput, Table};
use crate::plot::{
    Axis, Figure, LegendPosition, LinePlot, LineStyle, Marker, RefLine, Series, PALETTE,
};
use crate::theory::{self, RotationLimit};

/// Fig. 11: dimensionless P and S velocities (c/c⁰, c⁰ the smallest of the sweep, as in the
/// paper) against I/I⁰ from 1 to 10⁵, simulated picks and the exact (Bloch) phase velocity at
/// the source's centre frequency along the receivers' ray.
pub fn study(scale: Scale) -> Result<StudyOutput, ReproduceError> {
    let study = "fig11_inertia";
    let ratios: Vec<f64> = match scale {
        Scale::Full => vec![1.0, 3.0, 10.0, 30.0, 100.0, 300.0, 1e3, 1e4, 1e5],
        Scale::Quick => vec![1.0, 10.0, 100.0, 1e3, 1e5],
    };
    let mut base = picking_model(scale);
    base.mass = MassSpec::Density(COPPER_DENSITY);
    let models: Vec<Model> = ratios
        .iter()
        .map(|&r| {
            let mut m = base.clone();
            m.inertia = InertiaSpec::Ratio(r);
            m
        })
        .collect();
    let runs = run_all(study, &models)?;
    let mut cp = Vec::new();
    let mut cs = Vec::new();
    for run in &runs {
        let a = run.analysis(study)?;
        cp.push(or_nan(a.p.velocity()));
        cs.push(or_nan(a.s.velocity()));
    }
    let min_finite = |v: &[f64]| {
        v.iter()
            .copied()
            .filter(|x| x.is_finite())
            .fold(f64::INFINITY, f64::min)
    };
    let (cp0, cs0) = (min_finite(&cp), min_finite(&cs));
    // Bloch along the buried ray (−45°) at ω = 2πf, on a fine log grid.
    let p0 = runs[0].setup.params;
    let i0 = p0.reference_inertia();
    let omega = 2.0 * PI * base.freq;
    let angle = -PI / 4.0;
    let grid: Vec<f64> = (0..=100)
        .map(|i| 10f64.powf(5.0 * i as f64 / 100.0))
        .collect();
    let bloch: Vec<(f64, Option<f64>, Option<f64>)> = grid
        .par_iter()
        .map(|&r| {
            let mut p = p0;
            p.inertia = r * i0;
            let (a, b) = bloch_phase_speeds(p, angle, omega);
            (r, a, b)
        })
        .collect();
    let series_sim = |v: &[f64], c0: f64| -> Vec<(f64, f64)> {
        ratios.iter().zip(v).map(|(r, c)| (*r, c / c0)).collect()
    };
    let b_p: Vec<(f64, f64)> = bloch
        .iter()
        .map(|(r, a, _)| (*r, or_nan(*a) / cp0))
        .collect();
    let b_s: Vec<(f64, f64)> = bloch
        .iter()
        .map(|(r, _, b)| (*r, or_nan(*b) / cs0))
        .collect();
    let lw = theory::LatticeLongWave::new(p0.kn, p0.ks, p0.mass, p0.d, i0)
        .map_err(|e| fail(study, e))?;
    // I/I⁰ at which Ω_r equals the source's ω (Ω_r² ∝ 1/I).
    let res_ratio = (lw.omega_r() / omega).powi(2);
    let a = LinePlot::new("(a) P wave", Axis::log10("I/I⁰"), Axis::linear("c_P/c_P⁰"))
        .series(Series::new("Bloch phase velocity at f", b_p).line(LineStyle::Dashed))
        .series(
            Series::new("simulated (first break)", series_sim(&cp, cp0))
                .line(LineStyle::None)
                .marker(Marker::Circle)
                .color(PALETTE[0]),
        )
        .legend(LegendPosition::Auto);
    let b = LinePlot::new("(b) S wave", Axis::log10("I/I⁰"), Axis::linear("c_S/c_S⁰"))
        .series(
            Series::new("Bloch phase velocity at f", b_s)
                .line(LineStyle::Dashed)
                .color(PALETTE[1]),
        )
        .series(
            Series::new("simulated (onset)", series_sim(&cs, cs0))
                .line(LineStyle::None)
                .marker(Marker::Square)
                .color(PALETTE[1]),
        )
        .ref_line(RefLine::vertical(res_ratio).label("Ω_r = ω"))
        .ref_line(
            RefLine::horizontal(lw.cs(RotationLimit::Relaxed) / cs0).label("long-wave relaxed"),
        )
        .ref_line(RefLine::horizontal(lw.cs(RotationLimit::Frozen) / cs0).label("long-wave frozen"))
        .legend(LegendPosition::UpperLeft);
    let fig = Figure::new(format!(
        "Fig. 11 Dimensionless P and S velocities against dimensionless micro-inertia I/I⁰ (c⁰: smallest simulated); {}",
        scale_note(scale)
    ))
    .panel(a)
    .panel(b);
    let idx = |r: f64| ratios.iter().position(|x| (x - r).abs() < 1e-9);
    let cs_at = |r: f64| idx(r).map(|i| cs[i]).unwrap_or(f64::NAN);
    let cp_var = cp
        .iter()
        .copied()
        .filter(|x| x.is_finite())
        .fold(f64::NEG_INFINITY, f64::max)
        / cp0
        - 1.0;
    let rows = vec![
        row(
            "fig11_cp_variation",
            "Spread of c_P over I/I⁰ = 1 … 10⁵ (max/min − 1)",
            "little effect",
            None,
            cp_var,
            "",
            TOL_RUN,
            String::new(),
        ),
        row(
            "fig11_cs_rise_1e3",
            "c_S(10³·I⁰)/c_S(I⁰) − 1: the S wave speeds up with I (Sec. 3.5)",
            "considerable (tends to the classical LSM)",
            None,
            cs_at(1e3) / cs_at(1.0) - 1.0,
            "",
            TOL_RUN,
            format!(
                "Long-wave limits: frozen/relaxed c_S = √((1+3ξ)/(1+ξ)) = {}. Between them the S \
                 speed dips where the source band meets the rotational resonance (Ω_r = ω at \
                 I/I⁰ = {}): the S branch ends at ω_c = Ω_r√((1+ξ)/(1+3ξ)) and a stop band follows.",
                fmt4((1.6f64 / 1.2).sqrt()),
                fmt4(res_ratio)
            ),
        ),
        row(
            "fig11_cs_settled_1e3",
            "|c_S(10³·I⁰)/c_S(10⁵·I⁰) − 1|: S settled by 10³·I⁰ (Sec. 3.5)",
            "≈ 0 ('stable by 10³')",
            Some(0.0),
            (cs_at(1e3) / cs_at(1e5) - 1.0).abs(),
            "",
            TOL_RUN,
            String::new(),
        ),
    ];
    let mut table = Vec::new();
    for (i, r) in ratios.iter().enumerate() {
        let mut p = p0;
        p.inertia = r * i0;
        let (bp, bs) = bloch_phase_speeds(p, angle, omega);
        table.push(vec![*r, cp[i], cs[i], or_nan(bp), or_nan(bs)]);
    }
    Ok(StudyOutput {
        tables: vec![Table {
            name: study.into(),
            csv: csv(
                &[
                    "inertia_ratio",
                    "c_p_sim_km_s",
                    "c_s_sim_km_s",
                    "c_p_bloch_km_s",
                    "c_s_bloch_km_s",
                ],
                &table,
            ),
        }],
        figures: vec![figure(study, fig, 1400, 600)],
        rows,
        markdown: format!(
            "![{study}]({study}.png)\n\nc⁰ = {} km/s (P) and {} km/s (S), the smallest simulated \
             speeds. Bloch: phase velocity ω/k of the exact lattice at ω = 2πf = {} rad/µs along \
             the buried ray; the S curve has a gap where ω falls in the stop band ω_c < ω < Ω_r. \
             {}.\n",
            fmt4(cp0),
            fmt4(cs0),
            fmt4(omega),
            scale_note(scale)
        ),
    })
}
