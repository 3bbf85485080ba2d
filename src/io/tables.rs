//! CSV tables of the analysis results: velocities, ratios, spectra and the dispersion study.
//!
//! Every table has one header row with the unit in each column name; numbers use Rust's
//! shortest round-trip formatting; a missing value is an empty field (never NaN).

use std::fmt::Write as _;

use crate::analysis::dispersion::{DispersionStudy, WaveMeasurement};
use crate::analysis::spectra::ReceiverSpectra;
use crate::analysis::{Analysis, FitOutcome};

fn opt(v: Option<f64>) -> String {
    v.filter(|x| x.is_finite())
        .map(|x| x.to_string())
        .unwrap_or_default()
}

/// `velocities.csv`: one row per fit.
pub fn velocities_csv(an: &Analysis) -> String {
    let mut s = String::from(
        "fit,receivers,status,velocity_km_s,se_velocity_km_s,ci95_low_km_s,ci95_high_km_s,intercept_us,se_intercept_us,r_squared,n_used,reason\n",
    );
    let group = serde_json::to_value(an.ps_group)
        .ok()
        .and_then(|v| v.as_str().map(String::from))
        .unwrap_or_default();
    let rows: [(&str, &str, &FitOutcome); 4] = [
        ("P", &group, &an.p),
        ("S", &group, &an.s),
        ("R", "surface", &an.r),
        ("P_surface", "surface", &an.p_surface),
    ];
    for (name, group, f) in rows {
        match f {
            FitOutcome::Fitted(v) => {
                let _ = writeln!(
                    s,
                    "{name},{group},fitted,{},{},{},{},{},{},{},{},",
                    v.velocity_km_s,
                    opt(v.se_velocity_km_s),
                    opt(v.ci95_velocity_km_s.map(|c| c.0)),
                    opt(v.ci95_velocity_km_s.map(|c| c.1)),
                    v.intercept_us,
                    opt(v.se_intercept_us),
                    v.r_squared,
                    v.n_used
                );
            }
            FitOutcome::NoFit { reason } => {
                let _ = writeln!(
                    s,
                    "{name},{group},no_fit,,,,,,,,,\"{}\"",
                    reason.replace('"', "'")
                );
            }
        }
    }
    s
}

/// `ratios.csv`: the per-receiver travel-time ratios (`ps`: (t_S−b_S)/(t_P−b_P) over the
/// P/S group; `pr`: (t_R−b_R)/(t_P−b_P) over the surface receivers).
pub fn ratios_csv(an: &Analysis) -> String {
    let mut s = String::from("ratio,receiver,distance_mm,value\n");
    for (name, list) in [("ps", &an.ratios_ps), ("pr", &an.ratios_pr)] {
        for r in list {
            let _ = writeln!(s, "{name},{},{},{}", r.id, r.distance_mm, opt(r.ratio));
        }
    }
    s
}

/// `spectra.csv`: one row per frequency (MHz), one column per receiver with its normalised
/// amplitude (dimensionless, max 1), up to `fmax_mhz` when given.
pub fn spectra_csv(sp: &ReceiverSpectra, fmax_mhz: Option<f64>) -> String {
    let mut s = String::from("freq_mhz");
    for id in &sp.ids {
        let _ = write!(s, ",{id}_{}_normalised", sp.component.name());
    }
    s.push('\n');
    for (k, f) in sp.freq_mhz.iter().enumerate() {
        if fmax_mhz.is_some_and(|m| *f > m) {
            break;
        }
        let _ = write!(s, "{f}");
        for a in &sp.amplitude {
            let _ = write!(s, ",{}", a.get(k).copied().unwrap_or(0.0));
        }
        s.push('\n');
    }
    s
}

/// `dispersion.csv`: one row per frequency and wave: the measured (ω, k) and phase velocity,
/// the Bloch values at the same ω, and the MCST S speeds.
pub fn dispersion_csv(st: &DispersionStudy) -> String {
    let mut s = String::from(
        "f_mhz,wave,status,omega_rad_per_us,k_per_mm,se_k_per_mm,c_km_s,se_c_km_s,k_bloch_per_mm,c_bloch_km_s,rel_diff_bloch,k_leapfrog_per_mm,c_leapfrog_km_s,rel_diff_leapfrog,group_velocity_km_s,kd,c_mcst_fit_km_s,c_mcst_reference_km_s,receivers_used\n",
    );
    for fr in &st.frequencies {
        for (m, mcst) in [
            (&fr.p, (None, None)),
            (&fr.s, (fr.c_s_mcst_fit_km_s, fr.c_s_mcst_reference_km_s)),
        ] {
            write_measurement(&mut s, fr.f_mhz, fr.omega_rad_us, st.spacing_mm, m, mcst);
        }
    }
    s
}

fn write_measurement(
    s: &mut String,
    f: f64,
    omega: f64,
    d: f64,
    m: &WaveMeasurement,
    mcst: (Option<f64>, Option<f64>),
) {
    let status = serde_json::to_value(m.status)
        .ok()
        .and_then(|v| v.as_str().map(String::from))
        .unwrap_or_default();
    let _ = writeln!(
        s,
        "{f},{},{status},{omega},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
        m.wave.name(),
        opt(m.k_per_mm),
        opt(m.se_k_per_mm),
        opt(m.c_km_s),
        opt(m.se_c_km_s),
        m.k_bloch_per_mm,
        m.c_bloch_km_s,
        opt(m.rel_diff_bloch),
        opt(m.k_leapfrog_per_mm),
        opt(m.c_leapfrog_km_s),
        opt(m.rel_diff_leapfrog),
        m.group_velocity_km_s,
        m.k_bloch_per_mm * d,
        opt(mcst.0),
        opt(mcst.1),
        m.receivers.join(" ")
    );
}

/// `dispersion_curves.csv`: ω(k) along the receiver direction: Bloch P and S, the long-wave
/// S line, and the MCST S curves (fitted and reference).
pub fn dispersion_curves_csv(st: &DispersionStudy) -> String {
    let mut s = String::from(
        "k_per_mm,omega_p_bloch_rad_per_us,omega_s_bloch_rad_per_us,omega_s_long_wave_rad_per_us,omega_s_mcst_fit_rad_per_us,omega_s_mcst_reference_rad_per_us\n",
    );
    for c in &st.curves {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{}",
            c.k_per_mm,
            c.omega_p_bloch,
            c.omega_s_bloch,
            c.omega_s_long_wave,
            opt(c.omega_s_mcst_fit),
            opt(c.omega_s_mcst_reference)
        );
    }
    s
}
