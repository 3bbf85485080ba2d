//! Named responses for Dakota, computed from an [`Analysis`], listed by position.
//!
//! | name | values | meaning |
//! |---|---|---|
//! | `ps_ratio_residuals` | one per receiver of the P/S group | ((t_S−b_S)/(t_P−b_P) − target_ratio)/target_ratio, the terms of Eq. 78 with S picks |
//! | `ps_ratios` | one per receiver of the P/S group | (t_S−b_S)/(t_P−b_P), for decks with `calibration_data_file` |
//! | `pr_ratio_residuals`, `pr_ratios` | one per surface receiver | the same with the Rayleigh pulse in place of S and the surface P fit (what a "largest surface pulse" pick measures) |
//! | `c_p`, `c_s`, `c_r` | 1 each | fitted velocities (km/s): P and S over the P/S group, R over the surface |
//! | `ps_ratio`, `pr_ratio` | 1 each | c_P/c_S (P/S group), c_P/c_R (surface) from the fits |
//! | `poisson_ps`, `poisson_pr` | 1 each | Poisson's ratio from those (Eq. 75) |
//! | `c_p_residual`, `c_s_residual` | 1 each | (c − target)/target against copper's absolute speeds (an extension) |
//! | `ps_phase_ratio_residual` | 1 | (c_P(f)/c_S(f) − target_ratio)/target_ratio with *phase* velocities at the source's Ricker centre frequency f on the buried ray: Eq. 78 with speeds "at a given frequency" |
//! | `ps_phase_ratio`, `c_p_phase`, `c_s_phase` | 1 each | c_P(f)/c_S(f), c_P(f), c_S(f) (km/s) from that measurement |
//! | `c_p_phase_residual`, `c_s_phase_residual` | 1 each | (c(f) − target)/target against copper's absolute speeds |
//! | `ps_band_ratio_residuals` | one per `[analysis] band_freqs_mhz` | (c_P(f)/c_S(f) − target_ratio)/target_ratio at each band frequency f, each from its own Ricker run of centre frequency f: Eq. 78 across the source band |
//! | `ps_band_ratios`, `c_p_band`, `c_s_band` | one per band frequency | c_P(f)/c_S(f), c_P(f), c_S(f) (km/s) from those runs |
//! | `c_p_band_residuals`, `c_s_band_residuals` | one per band frequency | (c(f) − target)/target against copper's absolute speeds |
//!
//! The band runs are the Sec. 5 study's runs ([`super::dispersion::StudyPlan::runs`]: a Ricker
//! of centre frequency f, period and delay 1/f, the duration raised until the S window of the
//! farthest receiver has passed), each measured by [`super::dispersion::phase_at_source_frequency`],
//! the same measurement as the `*_phase*` responses. The driver makes them (crate::driver); a
//! frequency at or above the lower S branch's cut-off for the evaluation's inputs, or one where
//! the S branch is so flat that no receiver's S window fits the record, is a physical failure
//! (`FAIL`).
//!
//! The phase velocities come from [`super::dispersion::phase_at_source_frequency`]: the
//! windowed Fourier phase at f along the buried ray, its least-squares slope k, c = 2πf/k.
//! Unlike first arrivals, which travel at the fastest group velocity in the band (never
//! slower than the relaxed c_S, so c_P/c_S ≤ √3 for any inputs: docs/physics.md), the phase
//! velocity at f falls as f approaches the lower S branch's cut-off ω_c. That is how a
//! ratio such as copper's 1.9304 is reachable at all.
//!
//! The P/S group is the analysis's `ps_receivers` (module docs of [`super`]): buried
//! receivers when the layout has at least two, else the surface line. Its size is fixed by
//! the receiver layout, so [`receiver_counts`] knows the number of values before the run.
//!
//! A response that needs a pick or fit that failed makes the evaluation fail ("no pick"),
//! which the Dakota driver reports as `FAIL`.

use serde::{Deserialize, Serialize};

use super::dispersion::{FrequencyResult, Wave};
use super::{Analysis, AnalysisInput, AnalysisSettings};

/// The response vocabulary.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ResponseName {
    PsRatioResiduals,
    PsRatios,
    PrRatioResiduals,
    PrRatios,
    CP,
    CS,
    CR,
    PsRatio,
    PrRatio,
    PoissonPs,
    PoissonPr,
    CPResidual,
    CSResidual,
    PsPhaseRatioResidual,
    PsPhaseRatio,
    CPPhase,
    CSPhase,
    CPPhaseResidual,
    CSPhaseResidual,
    PsBandRatioResiduals,
    PsBandRatios,
    CPBand,
    CSBand,
    CPBandResiduals,
    CSBandResiduals,
}

/// All names, for messages.
pub const NAMES: &str = "ps_ratio_residuals, ps_ratios, pr_ratio_residuals, pr_ratios, c_p, c_s, c_r, ps_ratio, pr_ratio, poisson_ps, poisson_pr, c_p_residual, c_s_residual, ps_phase_ratio_residual, ps_phase_ratio, c_p_phase, c_s_phase, c_p_phase_residual, c_s_phase_residual, ps_band_ratio_residuals, ps_band_ratios, c_p_band, c_s_band, c_p_band_residuals, c_s_band_residuals";

impl ResponseName {
    pub fn parse(s: &str) -> Option<ResponseName> {
        use ResponseName::*;
        Some(match s {
            "ps_ratio_residuals" => PsRatioResiduals,
            "ps_ratios" => PsRatios,
            "pr_ratio_residuals" => PrRatioResiduals,
            "pr_ratios" => PrRatios,
            "c_p" => CP,
            "c_s" => CS,
            "c_r" => CR,
            "ps_ratio" => PsRatio,
            "pr_ratio" => PrRatio,
            "poisson_ps" => PoissonPs,
            "poisson_pr" => PoissonPr,
            "c_p_residual" => CPResidual,
            "c_s_residual" => CSResidual,
            "ps_phase_ratio_residual" => PsPhaseRatioResidual,
            "ps_phase_ratio" => PsPhaseRatio,
            "c_p_phase" => CPPhase,
            "c_s_phase" => CSPhase,
            "c_p_phase_residual" => CPPhaseResidual,
            "c_s_phase_residual" => CSPhaseResidual,
            "ps_band_ratio_residuals" => PsBandRatioResiduals,
            "ps_band_ratios" => PsBandRatios,
            "c_p_band" => CPBand,
            "c_s_band" => CSBand,
            "c_p_band_residuals" => CPBandResiduals,
            "c_s_band_residuals" => CSBandResiduals,
            _ => return None,
        })
    }

    /// True for the responses measured by phase at the source frequency.
    pub fn needs_phase(self) -> bool {
        use ResponseName::*;
        matches!(
            self,
            PsPhaseRatioResidual
                | PsPhaseRatio
                | CPPhase
                | CSPhase
                | CPPhaseResidual
                | CSPhaseResidual
        )
    }

    /// True for the responses measured on the band runs (one value per band frequency).
    pub fn needs_band(self) -> bool {
        use ResponseName::*;
        matches!(
            self,
            PsBandRatioResiduals
                | PsBandRatios
                | CPBand
                | CSBand
                | CPBandResiduals
                | CSBandResiduals
        )
    }
}

/// Calibration targets.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Targets {
    /// Target c_P/c_S: copper's 4965/2572 = 1.9304 (Table 1).
    pub ratio: f64,
    /// Target c_P and c_S (km/s): copper's 4.965 and 2.572 (Table 1).
    pub c_p: f64,
    pub c_s: f64,
}

impl Default for Targets {
    fn default() -> Self {
        Targets {
            ratio: 1.9304,
            c_p: 4.965,
            c_s: 2.572,
        }
    }
}

/// How many receivers the P/S group and the surface line have (known before the run):
/// the number of values of the `ps_*` and `pr_*` per-receiver responses.
pub fn receiver_counts<'a>(
    input: impl Into<AnalysisInput<'a>>,
    settings: &AnalysisSettings,
) -> (usize, usize) {
    let setup = input.into();
    match super::plan(&setup, setup.receivers, settings) {
        None => (0, 0),
        Some((planned, _)) => (
            planned.iter().filter(|p| p.in_ps).count(),
            planned
                .iter()
                .filter(|p| p.kind == super::ReceiverKind::Surface)
                .count(),
        ),
    }
}

/// The number of values a list of names gives: `counts` from [`receiver_counts`], `n_band`
/// the number of band frequencies.
pub fn count(names: &[ResponseName], counts: (usize, usize), n_band: usize) -> usize {
    names
        .iter()
        .map(|n| match n {
            ResponseName::PsRatioResiduals | ResponseName::PsRatios => counts.0,
            ResponseName::PrRatioResiduals | ResponseName::PrRatios => counts.1,
            n if n.needs_band() => n_band,
            _ => 1,
        })
        .sum()
}

/// The phase velocity (km/s) of `wave` in a measurement, or why there is none.
fn phase_speed(fr: &FrequencyResult, wave: Wave) -> Result<f64, String> {
    let m = if wave == Wave::P { &fr.p } else { &fr.s };
    m.c_km_s.ok_or_else(|| {
        format!(
            "no {} phase velocity at {} MHz: {:?} ({} receivers with the window inside the record)",
            wave.name(),
            fr.f_mhz,
            m.status,
            m.receivers.len()
        )
    })
}

/// Evaluate the responses in order. `phase` is the phase measurement at the source frequency
/// (needed only by the `*_phase*` names), `analysis` the arrival picks (needed by the
/// others). `Err` names the first pick or fit that is missing.
pub fn evaluate(
    names: &[ResponseName],
    analysis: Option<&Analysis>,
    phase: Option<&FrequencyResult>,
    t: &Targets,
) -> Result<Vec<f64>, String> {
    evaluate_with_band(names, analysis, phase, &[], t)
}

/// [`evaluate`] with the band runs' measurements too (one per band frequency, in order; needed
/// only by the `*_band*` names).
pub fn evaluate_with_band(
    names: &[ResponseName],
    analysis: Option<&Analysis>,
    phase: Option<&FrequencyResult>,
    band: &[FrequencyResult],
    t: &Targets,
) -> Result<Vec<f64>, String> {
    let mut out = Vec::new();
    let speed = |wave: Wave| -> Result<f64, String> {
        let Some(fr) = phase else {
            return Err("no phase measurement at the source frequency".into());
        };
        phase_speed(fr, wave)
    };
    let fit = |f: &super::FitOutcome, what: &str| -> Result<f64, String> {
        match f {
            super::FitOutcome::Fitted(v) => Ok(v.velocity_km_s),
            super::FitOutcome::NoFit { reason } => Err(format!("no {what} velocity: {reason}")),
        }
    };
    let arrivals = || analysis.ok_or_else(|| "no arrival analysis of the run".to_string());
    for n in names {
        if n.needs_band() {
            if band.is_empty() {
                return Err("no band measurement (no band runs were made)".into());
            }
            for fr in band {
                let (cp, cs) = (phase_speed(fr, Wave::P)?, phase_speed(fr, Wave::S)?);
                out.push(match n {
                    ResponseName::PsBandRatioResiduals => (cp / cs - t.ratio) / t.ratio,
                    ResponseName::PsBandRatios => cp / cs,
                    ResponseName::CPBand => cp,
                    ResponseName::CSBand => cs,
                    ResponseName::CPBandResiduals => (cp - t.c_p) / t.c_p,
                    _ => (cs - t.c_s) / t.c_s,
                });
            }
            continue;
        }
        match n {
            ResponseName::PsPhaseRatioResidual => {
                out.push((speed(Wave::P)? / speed(Wave::S)? - t.ratio) / t.ratio)
            }
            ResponseName::PsPhaseRatio => out.push(speed(Wave::P)? / speed(Wave::S)?),
            ResponseName::CPPhase => out.push(speed(Wave::P)?),
            ResponseName::CSPhase => out.push(speed(Wave::S)?),
            ResponseName::CPPhaseResidual => out.push((speed(Wave::P)? - t.c_p) / t.c_p),
            ResponseName::CSPhaseResidual => out.push((speed(Wave::S)? - t.c_s) / t.c_s),
            ResponseName::PsRatioResiduals | ResponseName::PsRatios => {
                let a = arrivals()?;
                for r in &a.ratios_ps {
                    let v = r.ratio.ok_or_else(|| {
                        let rec = a.receivers.iter().find(|x| x.id == r.id);
                        format!(
                            "no P/S ratio at receiver {} ({:.3} mm): P {:?}, S {:?}",
                            r.id,
                            r.distance_mm,
                            rec.map(|x| x.p.status),
                            rec.map(|x| x.s.status)
                        )
                    })?;
                    out.push(if *n == ResponseName::PsRatios {
                        v
                    } else {
                        (v - t.ratio) / t.ratio
                    });
                }
            }
            ResponseName::PrRatioResiduals | ResponseName::PrRatios => {
                let a = arrivals()?;
                for r in &a.ratios_pr {
                    let v = r.ratio.ok_or_else(|| {
                        let rec = a.receivers.iter().find(|x| x.id == r.id);
                        format!(
                            "no P/R ratio at receiver {} ({:.3} mm): P {:?}, R {:?}",
                            r.id,
                            r.distance_mm,
                            rec.map(|x| x.p.status),
                            rec.and_then(|x| x.r).map(|p| p.status)
                        )
                    })?;
                    out.push(if *n == ResponseName::PrRatios {
                        v
                    } else {
                        (v - t.ratio) / t.ratio
                    });
                }
            }
            ResponseName::CP => out.push(fit(&arrivals()?.p, "P")?),
            ResponseName::CS => out.push(fit(&arrivals()?.s, "S")?),
            ResponseName::CR => out.push(fit(&arrivals()?.r, "R")?),
            ResponseName::PsRatio => {
                out.push(fit(&arrivals()?.p, "P")? / fit(&arrivals()?.s, "S")?)
            }
            ResponseName::PrRatio => {
                out.push(fit(&arrivals()?.p_surface, "surface P")? / fit(&arrivals()?.r, "R")?)
            }
            ResponseName::PoissonPs => out.push(
                arrivals()?
                    .poisson_ps
                    .ok_or("no Poisson's ratio from P and S")?,
            ),
            ResponseName::PoissonPr => out.push(
                arrivals()?
                    .poisson_pr
                    .ok_or("no Poisson's ratio from P and R")?,
            ),
            ResponseName::CPResidual => out.push((fit(&arrivals()?.p, "P")? - t.c_p) / t.c_p),
            ResponseName::CSResidual => out.push((fit(&arrivals()?.s, "S")? - t.c_s) / t.c_s),
            _ => unreachable!("band responses are handled above"),
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_listed_name_parses_and_phase_names_need_phase() {
        let names: Vec<&str> = NAMES.split(", ").collect();
        assert_eq!(names.len(), 25);
        for n in &names {
            let r = ResponseName::parse(n).unwrap_or_else(|| panic!("{n}"));
            assert_eq!(r.needs_phase(), n.contains("phase"), "{n}");
            assert_eq!(r.needs_band(), n.contains("band"), "{n}");
        }
        assert_eq!(ResponseName::parse("ps_phase_ratios"), None);
    }
}

#[cfg(test)]
mod band_tests {
    use super::*;
    use crate::analysis::dispersion::{MeasureStatus, WaveMeasurement};

    fn wave(wave: Wave, c: Option<f64>) -> WaveMeasurement {
        WaveMeasurement {
            wave,
            status: if c.is_some() {
                MeasureStatus::Measured
            } else {
                MeasureStatus::TooFewReceivers
            },
            receivers: Vec::new(),
            distances_mm: Vec::new(),
            phases_rad: Vec::new(),
            k_per_mm: None,
            se_k_per_mm: None,
            c_km_s: c,
            se_c_km_s: None,
            k_bloch_per_mm: 1.0,
            c_bloch_km_s: 1.0,
            k_leapfrog_per_mm: None,
            c_leapfrog_km_s: None,
            group_velocity_km_s: 1.0,
            rel_diff_bloch: None,
            rel_diff_leapfrog: None,
        }
    }

    fn at(f_mhz: f64, cp: f64, cs: Option<f64>) -> FrequencyResult {
        FrequencyResult {
            f_mhz,
            omega_rad_us: 2.0 * std::f64::consts::PI * f_mhz,
            dt_us: 0.01,
            duration_us: 30.0,
            kd_s: 0.1,
            p: wave(Wave::P, Some(cp)),
            s: wave(Wave::S, cs),
            c_s_mcst_fit_km_s: None,
            c_s_mcst_reference_km_s: None,
        }
    }

    #[test]
    fn band_responses_give_one_value_per_frequency_in_order() {
        let band = [at(1.0, 3.4, Some(2.0)), at(2.0, 3.3, Some(1.65))];
        let t = Targets::default();
        let names: Vec<ResponseName> = [
            "ps_band_ratio_residuals",
            "ps_band_ratios",
            "c_p_band",
            "c_s_band",
            "c_p_band_residuals",
            "c_s_band_residuals",
        ]
        .iter()
        .map(|n| ResponseName::parse(n).unwrap())
        .collect();
        let v = evaluate_with_band(&names, None, None, &band, &t).unwrap();
        let expect = [
            (1.7 - 1.9304) / 1.9304,
            (2.0 - 1.9304) / 1.9304,
            1.7,
            2.0,
            3.4,
            3.3,
            2.0,
            1.65,
            (3.4 - 4.965) / 4.965,
            (3.3 - 4.965) / 4.965,
            (2.0 - 2.572) / 2.572,
            (1.65 - 2.572) / 2.572,
        ];
        assert_eq!(v.len(), expect.len());
        for (a, b) in v.iter().zip(expect) {
            assert!((a - b).abs() < 1e-14, "{a} vs {b}");
        }
        assert_eq!(count(&names, (16, 0), 2), 12);
        // A band name needs the band runs; a phase name still needs its own measurement.
        let e = evaluate_with_band(&names[..1], None, None, &[], &t).unwrap_err();
        assert!(e.contains("no band measurement"), "{e}");
        let phase = [ResponseName::PsPhaseRatio];
        assert!(evaluate_with_band(&phase, None, None, &band, &t).is_err());
    }

    #[test]
    fn a_missing_band_speed_names_the_frequency() {
        let band = [at(1.0, 3.4, Some(2.0)), at(1.5, 3.3, None)];
        let names = [ResponseName::PsBandRatioResiduals];
        let e = evaluate_with_band(&names, None, None, &band, &Targets::default()).unwrap_err();
        assert!(
            e.starts_with("no S phase velocity at 1.5 MHz: TooFewReceivers"),
            "{e}"
        );
    }
}
