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
}

/// All names, for messages.
pub const NAMES: &str = "ps_ratio_residuals, ps_ratios, pr_ratio_residuals, pr_ratios, c_p, c_s, c_r, ps_ratio, pr_ratio, poisson_ps, poisson_pr, c_p_residual, c_s_residual, ps_phase_ratio_residual, ps_phase_ratio, c_p_phase, c_s_phase, c_p_phase_residual, c_s_phase_residual";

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

/// The number of values a list of names gives.
pub fn count(names: &[ResponseName], counts: (usize, usize)) -> usize {
    names
        .iter()
        .map(|n| match n {
            ResponseName::PsRatioResiduals | ResponseName::PsRatios => counts.0,
            ResponseName::PrRatioResiduals | ResponseName::PrRatios => counts.1,
            _ => 1,
        })
        .sum()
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
    let mut out = Vec::new();
    let speed = |wave: Wave| -> Result<f64, String> {
        let Some(fr) = phase else {
            return Err("no phase measurement at the source frequency".into());
        };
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
    };
    let fit = |f: &super::FitOutcome, what: &str| -> Result<f64, String> {
        match f {
            super::FitOutcome::Fitted(v) => Ok(v.velocity_km_s),
            super::FitOutcome::NoFit { reason } => Err(format!("no {what} velocity: {reason}")),
        }
    };
    let arrivals = || analysis.ok_or_else(|| "no arrival analysis of the run".to_string());
    for n in names {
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
        assert_eq!(names.len(), 19);
        for n in &names {
            let r = ResponseName::parse(n).unwrap_or_else(|| panic!("{n}"));
            assert_eq!(r.needs_phase(), n.contains("phase"), "{n}");
        }
        assert_eq!(ResponseName::parse("ps_phase_ratios"), None);
    }
}
