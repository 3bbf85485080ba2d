//! Table 2's inputs against copper (Table 1), and the numbers of the lattice they define (no runs).

use std::f64::consts::PI;
use std::fmt::Write as _;

use super::common::*;
use super::{ReproduceError, Scale, StudyOutput, Table};
use crate::bloch::LatticeParams;

/// Table 2's inputs checked against copper (Table 1) and the lattice's own numbers.
pub fn study(_scale: Scale) -> Result<StudyOutput, ReproduceError> {
    let study = "table2";
    let t = TABLE2;
    let rho_area = COPPER_DENSITY; // mg/mm² for a 1 m thick 2D cell: 8970 kg/m² = 8970 mg/mm²
    let m_cell = rho_area * 3f64.sqrt() / 2.0 * t.d * t.d;
    let m_eq65 = rho_area * PI * t.d * t.d / 4.0;
    let i0 = t.mass * t.d * t.d / 8.0;
    let params = LatticeParams {
        d: t.d,
        mass: t.mass,
        inertia: t.inertia,
        kn: t.kn,
        ks: t.ks,
    };
    let lw = params.long_wave(0.0);
    let om = params.omega_max();
    let dt_cr = params.dt_critical();
    let cu_ratio_c = (221.1f64 / 59.3).sqrt();
    let rows = vec![
        row(
            "table2_node_mass",
            "Table 2 node mass m from copper's ρ = 8970 kg/m³ at d = 0.08 mm",
            "49.72",
            Some(t.mass),
            m_cell,
            "mg",
            TOL_EXACT,
            format!(
                "Reading chosen: m = ρ·(√3/2)d² (the triangular cell's area, 1 m thick), which gives \
                 {} mg; the paper's Eq. 65 (m = ρπd²/4) would give {} mg, so Table 2 was computed \
                 with the cell area, not Eq. 65.",
                fmt4(m_cell),
                fmt4(m_eq65)
            ),
        ),
        row(
            "table2_inertia_ratio",
            "Table 2 inertia I against the disc value I⁰ = m d²/8 (Eq. 76)",
            "0.04 mg·mm²",
            Some(t.inertia / i0),
            t.inertia / i0,
            "I/I⁰",
            TOL_EXACT,
            format!(
                "I⁰ = {} mg·mm², so Table 2's I = 0.04 is I⁰ rounded: the 'identified' inertia is \
                 the classical disc value, i.e. no micro-inertia beyond the disc.",
                fmt4(i0)
            ),
        ),
        row(
            "table2_xi",
            "Table 2 stiffness ratio ξ = Ks/Kn",
            "15.58/77.89",
            Some(0.2),
            t.ks / t.kn,
            "",
            TOL_EXACT,
            String::new(),
        ),
        row(
            "table2_dt_crit",
            "Critical step Δt_cr = 2/Ω_max for Table 2 (the paper steps at 10 ns)",
            "10 ns used",
            None,
            dt_cr * 1000.0,
            "ns",
            1e-9,
            format!(
                "Ω_max = {} rad/µs (Bloch, at k = ({}, {}) 1/mm); 10 ns is 0.50·Δt_cr.",
                fmt4(om.omega),
                fmt4(om.k.0),
                fmt4(om.k.1)
            ),
        ),
        row(
            "table2_cp_vs_copper",
            "Lattice c_P with Table 2 inputs against copper's c_P (Table 1)",
            "4965 m/s (copper)",
            Some(4.965),
            lw.c_p,
            "km/s",
            1e-9,
            format!(
                "The paper identifies only the ratio c_P/c_S (Eq. 78); the absolute speeds of the \
                 Table 2 lattice are c_P = {} and c_S = {} km/s (relaxed), not copper's 4.965 and \
                 2.572. dakota/calibrate_copper_absolute.in matches them as an extension.",
                fmt4(lw.c_p),
                fmt4(lw.c_s_relaxed)
            ),
        ),
        row(
            "table1_copper_ratio",
            "Copper's c_P/c_S from C11, C44 (Table 1) against the printed speeds' 4965/2572",
            "1.9304",
            Some(4965.0 / 2572.0),
            cu_ratio_c,
            "",
            TOL_EXACT,
            "Table 1's speeds are rounded; √(C11/C44) = √(221.1/59.3).".to_string(),
        ),
    ];
    let tables = vec![Table {
        name: "table2_inputs".into(),
        csv: csv(
            &[
                "d_mm",
                "mass_mg",
                "inertia_mg_mm2",
                "disc_inertia_mg_mm2",
                "kn_kN_per_mm",
                "ks_kN_per_mm",
                "zeta",
                "c_p_km_s",
                "c_s_relaxed_km_s",
                "c_s_frozen_km_s",
                "omega_r_rad_us",
                "omega_max_rad_us",
                "dt_crit_us",
            ],
            &[vec![
                t.d,
                t.mass,
                t.inertia,
                i0,
                t.kn,
                t.ks,
                t.zeta,
                lw.c_p,
                lw.c_s_relaxed,
                lw.c_s_frozen,
                params.omega_r(),
                om.omega,
                dt_cr,
            ]],
        ),
    }];
    let mut md = String::new();
    let _ = writeln!(
        md,
        "Table 2 read as in docs/physics.md: d = 0.08 mm, m = 49.72 mg, I = 0.04 mg·mm², Kn = 77.89 GPa·m \
         (= 77 890 kN/mm), Ks = 15.58 GPa·m, ζ = 0.12. The lattice's exact long-wave speeds \
         (Bloch): c_P = {} km/s, c_S = {} km/s (rotation relaxed) and {} km/s (frozen); \
         Ω_r = {} rad/µs; Ω_max = {} rad/µs; Δt_cr = {} ns.",
        fmt4(lw.c_p),
        fmt4(lw.c_s_relaxed),
        fmt4(lw.c_s_frozen),
        fmt4(params.omega_r()),
        fmt4(om.omega),
        fmt4(dt_cr * 1000.0)
    );
    let _ = study;
    Ok(StudyOutput {
        tables,
        figures: Vec::new(),
        rows,
        markdown: md,
    })
}
