//! Fig. 10 and the Sec. 3.5 ratios: Poisson's ratio against c_P/c_S, with and without rotation.

use std::f64::consts::PI;

use super::common::*;
use super::{ReproduceError, Scale, StudyOutput, Table};
use crate::plot::{
    Axis, Figure, LegendPosition, LinePlot, LineStyle, Marker, RefLine, Series, PALETTE,
};
use crate::theory::{self, RotationLimit};

/// Fig. 10 and the Sec. 3.5 numbers: Poisson's ratio against c_P/c_S (Eq. 75), the paper's
/// two points, and the simulated ratios with rotation (Table 2) and without (I = 10⁴·I⁰).
pub fn study(scale: Scale) -> Result<StudyOutput, ReproduceError> {
    let study = "fig10_poisson";
    let base = picking_model(scale);
    let mut frozen = base.clone();
    frozen.inertia = InertiaSpec::Ratio(FROZEN_INERTIA_RATIO);
    let runs = run_all(study, &[base.clone(), frozen])?;
    let a_rot = runs[0].analysis(study)?;
    let a_frz = runs[1].analysis(study)?;
    let nu = |r: f64| theory::poisson_from_ratio(r).unwrap_or(f64::NAN);
    let rot_ps = or_nan(a_rot.ratio_ps);
    let frz_ps = or_nan(a_frz.ratio_ps);
    let rot_pr = or_nan(a_rot.ratio_pr);
    let xi = 0.2;
    let relaxed = theory::ratio_sq(xi, RotationLimit::Relaxed)
        .map_err(|e| fail(study, e))?
        .sqrt();
    let frozen_lim = theory::ratio_sq(xi, RotationLimit::Frozen)
        .map_err(|e| fail(study, e))?
        .sqrt();
    let curve = theory::fig10_poisson_vs_ratio(1.2, 2.2, 201).map_err(|e| fail(study, e))?;
    let params = runs[0].setup.params;
    let omega_src = 2.0 * PI * base.freq;
    let pt = |name: &str, x: f64, m: Marker, c: usize| {
        Series::new(name, vec![(x, nu(x))])
            .line(LineStyle::None)
            .marker(m)
            .color(PALETTE[c])
    };
    let fig = Figure::new(format!(
        "Fig. 10 Poisson's ratio against velocity ratio (Eq. 75): the paper's points and this model's; {}",
        scale_note(scale)
    ))
    .panel(
        LinePlot::new(
            "ν = 1 − 2/(c_P/c_S)² (Eq. 75)",
            Axis::linear("c_P/c_S").range(1.2, 2.2),
            Axis::linear("Poisson's ratio ν"),
        )
        .series(Series::new("Eq. 75", curve.iter().map(|p| (p.ratio, p.poisson)).collect()).color(PALETTE[7]))
        .series(pt("paper: classical LSM 1.63", 1.63, Marker::Square, 0))
        .series(pt("paper: modified LSM 1.93", 1.93, Marker::Square, 3))
        .series(pt("ours: P/S, Table 2 (I = I⁰)", rot_ps, Marker::Circle, 2))
        .series(pt("ours: P/S, I = 10⁴·I⁰", frz_ps, Marker::Circle, 1))
        .series(pt("ours: P/R (surface), Table 2", rot_pr, Marker::Triangle, 4))
        .ref_line(RefLine::horizontal(1.0 / 3.0).label("ν = 1/3 (2D lattice limit)"))
        .ref_line(RefLine::vertical(3f64.sqrt()).label("√3"))
        .legend(LegendPosition::LowerRight),
    );
    let increase = rot_ps / frz_ps - 1.0;
    let rows = vec![
        row(
            "sec35_ratio_without_rotation",
            "c_P/c_S without rotation (Sec. 3.5, simulated, I = 10⁴·I⁰)",
            "1.63",
            Some(1.63),
            frz_ps,
            "",
            TOL_RUN,
            format!(
                "The paper's 1.63 is Eq. 71 at ξ = 0.2: √(3.2/1.2) = {} — the rotation-relaxed limit. \
                 Freezing the rotation (the paper's 'classical LSM', large I) gives the frozen limit \
                 √(3.2/1.6) = {} instead, which the simulation follows.",
                fmt4(relaxed),
                fmt4(frozen_lim)
            ),
        ),
        row(
            "sec35_ratio_with_rotation",
            "c_P/c_S with rotation (Sec. 3.5, simulated P/S, Table 2 inputs)",
            "1.93",
            Some(1.93),
            rot_ps,
            "",
            TOL_RUN,
            format!(
                "With Table 2's I = I⁰ the rotational resonance Ω_r = {} rad/µs lies far above the \
                 source's ω = {} rad/µs, so the rotation is relaxed and c_P/c_S stays near Eq. 71's \
                 {}; in both limits c_P/c_S ≤ √3 = 1.732. A ratio of 1.93 needs the source band \
                 close below Ω_r (larger I, see Fig. 11 and the calibration), or a Rayleigh pick: \
                 the surface P/R ratio of the same run is {}.",
                fmt4(params.omega_r()),
                fmt4(omega_src),
                fmt4(relaxed),
                fmt4(rot_pr)
            ),
        ),
        row(
            "sec35_ratio_pr_with_rotation",
            "c_P/c_R on the surface line with rotation (the Rayleigh pulse read as 'S')",
            "1.93",
            Some(1.93),
            rot_pr,
            "",
            TOL_RUN,
            {
                // What the continuum's Rayleigh factor explains, and what is left to the
                // lattice's own (dispersive) surface wave at the picked frequency.
                let factor = theory::rayleigh_speed_ratio(relaxed, 1.0).unwrap_or(f64::NAN);
                let c_s = params.long_wave(0.0).c_s_relaxed;
                let c_r = or_nan(a_rot.r.velocity());
                format!(
                    "The largest surface arrival is the Rayleigh wave. The continuum's Rayleigh \
                     factor c_R/c_S = {} (for these inputs) explains only part of it: \
                     {}/{} = {}. The picked surface pulse travels at {} km/s, {} % below the \
                     continuum's c_R = {} km/s, at kd_R ≈ {} (2 MHz): the rest is the lattice's \
                     own surface-wave dispersion (not computed by a module here; a lattice-slab \
                     solve would give it), so the number depends on how the pulse is picked, and \
                     that it lands near the paper's 1.93 is partly coincidence.",
                    fmt4(factor),
                    fmt4(relaxed),
                    fmt4(factor),
                    fmt4(relaxed / factor),
                    fmt4(c_r),
                    fmt4(100.0 * (1.0 - c_r / (factor * c_s))),
                    fmt4(factor * c_s),
                    fmt4(omega_src / c_r * params.d)
                )
            },
        ),
        row(
            "sec35_ratio_increase",
            "Increase of c_P/c_S by the rotation (Sec. 3.5)",
            "18.41 %",
            Some(0.1841),
            increase,
            "fraction",
            TOL_RUN,
            "Here 'with' is Table 2 (I = I⁰) and 'without' I = 10⁴·I⁰; the increase comes from the \
             frozen S being faster (√((1+3ξ)/(1+ξ)) = 1.155 at ξ = 0.2), not from a micro-inertia \
             effect above √3."
                .to_string(),
        ),
        row(
            "sec35_poisson_without_rotation",
            "Poisson's ratio without rotation (Eq. 75 of the simulated ratio)",
            "0.247",
            Some(0.247),
            nu(frz_ps),
            "",
            TOL_RUN,
            String::new(),
        ),
        row(
            "sec35_poisson_with_rotation",
            "Poisson's ratio with rotation (Eq. 75 of the simulated ratio)",
            "0.463",
            Some(0.463),
            nu(rot_ps),
            "",
            TOL_RUN,
            format!(
                "ν ≤ 1/3 whenever c_P/c_S ≤ √3 (Eq. 75), so it follows the ratio rows. Eq. 75 gives a \
                 material constant only of a long-wave ratio: here the static (relaxed) value \
                 (1 − ξ)/(3 + ξ) = {}; the paper's 0.463 is Eq. 75 of a near-resonance ratio \
                 (calib_static_poisson_* and calib_eq75_nu_2mhz_* rows).",
                fmt4(theory::static_poisson(params.xi(), theory::RotationLimit::Relaxed).unwrap_or(f64::NAN))
            ),
        ),
        row(
            "fig10_eq75_at_163",
            "Eq. 75 at the paper's c_P/c_S = 1.63",
            "0.247",
            Some(0.247),
            nu(1.63),
            "",
            TOL_EXACT,
            String::new(),
        ),
        row(
            "fig10_eq75_at_193",
            "Eq. 75 at the paper's c_P/c_S = 1.93",
            "0.463",
            Some(0.463),
            nu(1.93),
            "",
            TOL_EXACT,
            "The paper's 0.463 is Eq. 75 of its 1.93, a ratio that this model reaches only near the \
             rotational resonance: there Eq. 75 gives no material constant. The calibrated \
             lattice's static (long-wave) Poisson ratio is in the calib_static_poisson_* rows."
                .to_string(),
        ),
        row(
            "sec35_excess_over_sqrt3",
            "How far 1.93 exceeds √3 (Sec. 3.5)",
            "6.13 %",
            Some(0.0613),
            1.93 / 3f64.sqrt() - 1.0,
            "fraction",
            TOL_EXACT,
            "Computed from the paper's own numbers: 1.93/√3 − 1 = 11.43 %, not 6.13 %. (1.93/1.8188 − 1 \
             = 6.13 % would need a limit of 1.8188, which no formula of the paper gives.)"
                .to_string(),
        ),
        row(
            "sec35_poisson_increase",
            "Increase of Poisson's ratio 0.247 → 0.463 (Sec. 3.5)",
            "87.45 %",
            Some(0.8745),
            0.463 / 0.247 - 1.0,
            "fraction",
            TOL_EXACT,
            "From the paper's own numbers (consistent).".to_string(),
        ),
    ];
    Ok(StudyOutput {
        tables: vec![Table {
            name: study.into(),
            csv: csv(
                &[
                    "case",
                    "inertia_ratio",
                    "ratio_ps",
                    "ratio_pr",
                    "poisson_ps",
                    "c_p_km_s",
                    "c_s_km_s",
                    "c_r_km_s",
                ],
                &[
                    vec![
                        1.0,
                        params.inertia / params.reference_inertia(),
                        rot_ps,
                        rot_pr,
                        nu(rot_ps),
                        or_nan(a_rot.p.velocity()),
                        or_nan(a_rot.s.velocity()),
                        or_nan(a_rot.r.velocity()),
                    ],
                    vec![
                        2.0,
                        FROZEN_INERTIA_RATIO,
                        frz_ps,
                        or_nan(a_frz.ratio_pr),
                        nu(frz_ps),
                        or_nan(a_frz.p.velocity()),
                        or_nan(a_frz.s.velocity()),
                        or_nan(a_frz.r.velocity()),
                    ],
                ],
            ),
        }],
        figures: vec![figure(study, fig, 1200, 800)],
        rows,
        markdown: format!(
            "![{study}]({study}.png)\n\nCase 1: Table 2 inputs (rotation free, I = I⁰); case 2: \
             I = 10⁴·I⁰ (rotation frozen). {}; Ricker {} MHz delayed to start at rest; P/S on the \
             buried 45° line, P/R on the surface line.\n",
            scale_note(scale),
            base.freq
        ),
    })
}
