//! Phase velocity between two receivers at one frequency.
//!
//! Fourier coefficient at frequency f (MHz), ω = 2πf (rad/µs), on absolute
//! times t_n = t0 + n·dt so that traces with different start times share one
//! phase origin: X(f) = Σ_n x_n e^{−iωt_n} dt.
//!
//! For a wave u(x, t) = A cos(ωt − kx + φ₀) travelling towards +x, arg X = φ₀ − kx,
//! so the phase delay from the near receiver (x₁) to the far one (x₂) is
//! Δφ = arg X₁ − arg X₂ = k(x₂ − x₁), and c = ω/k = ω(x₂ − x₁)/Δφ.
//!
//! Only Δφ modulo 2π is measured (as arg(X₁ X₂*) ∈ (−π, π]). It is unwrapped
//! with an approximate velocity c_g ("guess"): Δφ = Δφ_w + 2πm with the integer m
//! nearest to (ω Δx/c_g − Δφ_w)/2π. The result is right when the true travel
//! time between the receivers is within half a period of the guessed one:
//! |Δx/c − Δx/c_g| < 1/(2f).
//!
//! If either trace has |X(f)| < `min_relative_amplitude`·Σ|x_n|dt (an upper
//! bound of |X| at any f), its phase is noise and the status is
//! [`PhaseStatus::NoEnergy`]; a non-positive unwrapped delay (no propagation from
//! near to far under the guess) gives [`PhaseStatus::NonPositiveDelay`].

use num_complex::Complex;
use serde::{Deserialize, Serialize};

use super::{check_range, SignalError, Trace};

/// X(f) = Σ x_n e^{−2πi f t_n} dt (trace unit × µs) at `f_mhz` (MHz), t_n = t0 + n dt (µs).
pub fn fourier_coefficient(trace: Trace<'_>, f_mhz: f64) -> Complex<f64> {
    let w = 2.0 * std::f64::consts::PI * f_mhz;
    let mut s = Complex::new(0.0, 0.0);
    for (n, x) in trace.samples().iter().enumerate() {
        let (sin, cos) = (-w * trace.time_us(n as f64)).sin_cos();
        s += Complex::new(cos, sin) * *x;
    }
    s * trace.dt_us()
}

/// Parameters of [`phase_velocity`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PhaseVelocityParams {
    /// Smallest |X(f)| relative to Σ|x|dt for a usable phase (0 ≤ value < 1). Default 1e-6.
    pub min_relative_amplitude: f64,
}

impl Default for PhaseVelocityParams {
    fn default() -> Self {
        Self {
            min_relative_amplitude: 1e-6,
        }
    }
}

/// Outcome of a phase-velocity measurement.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PhaseStatus {
    /// c and k were measured.
    Measured,
    /// A trace has no usable energy at f.
    NoEnergy,
    /// The unwrapped phase delay is ≤ 0.
    NonPositiveDelay,
}

/// Phase velocity at one frequency.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PhaseVelocity {
    /// Outcome.
    pub status: PhaseStatus,
    /// Phase velocity c = ωΔx/Δφ (km/s), when measured.
    pub c_km_s: Option<f64>,
    /// Wave number k = Δφ/Δx (1/mm), when measured.
    pub k_per_mm: Option<f64>,
    /// Unwrapped phase delay Δφ (rad); 0 with no energy.
    pub delta_phi_rad: f64,
    /// Number of whole cycles m added in unwrapping.
    pub cycles: i64,
    /// |X_far|/|X_near| (0 when the near coefficient is 0).
    pub amplitude_ratio: f64,
}

/// Phase velocity at `f_mhz` between `near` (offset `x_near_mm`) and `far`
/// (offset `x_far_mm` ≠ `x_near_mm`), unwrapped with `c_guess_km_s` (module docs).
pub fn phase_velocity(
    near: Trace<'_>,
    far: Trace<'_>,
    x_near_mm: f64,
    x_far_mm: f64,
    f_mhz: f64,
    c_guess_km_s: f64,
    params: &PhaseVelocityParams,
) -> Result<PhaseVelocity, SignalError> {
    check_range("frequency (MHz)", f_mhz, f_mhz > 0.0, "finite and > 0")?;
    check_range(
        "guessed velocity (km/s)",
        c_guess_km_s,
        c_guess_km_s > 0.0,
        "finite and > 0",
    )?;
    check_range("near offset (mm)", x_near_mm, true, "finite")?;
    check_range("far offset (mm)", x_far_mm, true, "finite")?;
    let dx = x_far_mm - x_near_mm;
    check_range(
        "receiver separation (mm)",
        dx,
        dx != 0.0,
        "non-zero (distinct offsets)",
    )?;
    let m = params.min_relative_amplitude;
    check_range(
        "min_relative_amplitude",
        m,
        (0.0..1.0).contains(&m),
        "0 <= value < 1",
    )?;
    let (x1, x2) = (
        fourier_coefficient(near, f_mhz),
        fourier_coefficient(far, f_mhz),
    );
    let l1 = |t: Trace<'_>| t.samples().iter().map(|v| v.abs()).sum::<f64>() * t.dt_us();
    let usable =
        |x: Complex<f64>, bound: f64| bound > 0.0 && x.norm() >= m * bound && x.norm() > 0.0;
    let amplitude_ratio = if x1.norm() > 0.0 {
        x2.norm() / x1.norm()
    } else {
        0.0
    };
    if !usable(x1, l1(near)) || !usable(x2, l1(far)) {
        return Ok(PhaseVelocity {
            status: PhaseStatus::NoEnergy,
            c_km_s: None,
            k_per_mm: None,
            delta_phi_rad: 0.0,
            cycles: 0,
            amplitude_ratio,
        });
    }
    let omega = 2.0 * std::f64::consts::PI * f_mhz;
    let wrapped = (x1 * x2.conj()).arg();
    let expected = omega * dx / c_guess_km_s;
    let cycles_f = ((expected - wrapped) / (2.0 * std::f64::consts::PI)).round();
    // |cycles| ≤ |ωΔx/c_g|/2π + 1, finite for validated inputs; saturating cast.
    let cycles = cycles_f as i64;
    let delta = wrapped + 2.0 * std::f64::consts::PI * cycles_f;
    let c = omega * dx / delta;
    if !(c.is_finite() && c > 0.0) {
        return Ok(PhaseVelocity {
            status: PhaseStatus::NonPositiveDelay,
            c_km_s: None,
            k_per_mm: None,
            delta_phi_rad: delta,
            cycles,
            amplitude_ratio,
        });
    }
    Ok(PhaseVelocity {
        status: PhaseStatus::Measured,
        c_km_s: Some(c),
        k_per_mm: Some(delta / dx),
        delta_phi_rad: delta,
        cycles,
        amplitude_ratio,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::theory::CoupleStress;

    /// Sum of plane harmonics u(x, t) = Σ_j a_j cos(ω_j t − k_j x + φ_j) with
    /// k_j = k₁(ω_j) of the MCST (Eq. 33), i.e. exact phase velocity c₂(ω_j).
    fn wave_train(m: &CoupleStress, freqs: &[f64], x: f64, n: usize, dt: f64) -> Vec<f64> {
        (0..n)
            .map(|i| {
                let t = i as f64 * dt;
                freqs
                    .iter()
                    .enumerate()
                    .map(|(j, f)| {
                        let w = 2.0 * std::f64::consts::PI * f;
                        let a = 1.0 / (1.0 + j as f64);
                        a * (w * t - m.k1(w) * x + 0.3 * j as f64).cos()
                    })
                    .sum()
            })
            .collect()
    }

    #[test]
    fn exact_phase_velocity_of_dispersive_harmonics() {
        // Frequencies on the DFT grid of the record (f = j/(N dt)) are
        // orthogonal over it, so X(f_j) holds only harmonic j and the phase
        // delay is exactly k_j Δx: c is recovered to rounding (1e-10 relative,
        // the phase error ~1e-13 rad against Δφ ~ 1–40 rad). The receivers are
        // 5 mm apart (up to 20 wavelengths: the unwrapping is exercised) and the
        // guess is slow by 80% of the documented half-period criterion.
        let m = CoupleStress::from_speeds(3.47, 2.12, 0.07).unwrap();
        let (n, dt) = (2000usize, 0.01);
        let df = 1.0 / (n as f64 * dt);
        let freqs: Vec<f64> = [10usize, 25, 40, 80, 120, 200]
            .iter()
            .map(|j| *j as f64 * df)
            .collect();
        let (x1, x2) = (4.0, 9.0);
        let a = wave_train(&m, &freqs, x1, n, dt);
        let b = wave_train(&m, &freqs, x2, n, dt);
        let (ta, tb) = (
            Trace::new(&a, dt, 0.0).unwrap(),
            Trace::new(&b, dt, 0.0).unwrap(),
        );
        for f in &freqs {
            let w = 2.0 * std::f64::consts::PI * f;
            let exact = m.phase_velocity_at(w);
            // Guessed travel time 0.4 periods late: 80% of the allowed 1/(2f).
            let guess = (x2 - x1) / ((x2 - x1) / exact + 0.4 / f);
            let p =
                phase_velocity(ta, tb, x1, x2, *f, guess, &PhaseVelocityParams::default()).unwrap();
            assert_eq!(p.status, PhaseStatus::Measured);
            let c = p.c_km_s.unwrap();
            assert!(((c - exact) / exact).abs() < 1e-10, "f {f}: {c} vs {exact}");
            assert!(((p.k_per_mm.unwrap() - m.k1(w)) / m.k1(w)).abs() < 1e-10);
        }
    }

    #[test]
    fn unwrapping_fails_exactly_beyond_half_a_period() {
        // One harmonic at 2 MHz, c = 2 km/s, Δx = 10 mm: travel time 5 µs.
        // Guesses whose travel time is within 1/(2f) = 0.25 µs are right; a guess
        // 0.3 µs off lands one cycle away.
        let (n, dt, f, c) = (1000usize, 0.01, 2.0, 2.0);
        let w = 2.0 * std::f64::consts::PI * f;
        let make = |x: f64| -> Vec<f64> {
            (0..n)
                .map(|i| (w * (i as f64 * dt) - w / c * x).cos())
                .collect()
        };
        let (a, b) = (make(0.0), make(10.0));
        let (ta, tb) = (
            Trace::new(&a, dt, 0.0).unwrap(),
            Trace::new(&b, dt, 0.0).unwrap(),
        );
        let p = PhaseVelocityParams::default();
        for &dt_guess in &[-0.2, 0.0, 0.2] {
            let cg = 10.0 / (5.0 + dt_guess);
            let r = phase_velocity(ta, tb, 0.0, 10.0, f, cg, &p).unwrap();
            assert!((r.c_km_s.unwrap() - c).abs() < 1e-9, "guess {cg}: {:?}", r);
        }
        let r = phase_velocity(ta, tb, 0.0, 10.0, f, 10.0 / 5.3, &p).unwrap();
        let wrong = 10.0 * w / (w * 5.0 + 2.0 * std::f64::consts::PI);
        assert!((r.c_km_s.unwrap() - wrong).abs() < 1e-9);
    }

    #[test]
    fn no_energy_and_errors() {
        let (n, dt) = (1000usize, 0.01);
        // A harmonic on the grid at 1 MHz has (to rounding) no energy at 2 MHz.
        let a: Vec<f64> = (0..n)
            .map(|i| (2.0 * std::f64::consts::PI * 1.0 * i as f64 * dt).cos())
            .collect();
        let ta = Trace::new(&a, dt, 0.0).unwrap();
        let r =
            phase_velocity(ta, ta, 0.0, 1.0, 2.0, 2.0, &PhaseVelocityParams::default()).unwrap();
        assert_eq!(r.status, PhaseStatus::NoEnergy);
        assert_eq!(r.c_km_s, None);
        let z = vec![0.0; n];
        let tz = Trace::new(&z, dt, 0.0).unwrap();
        let r =
            phase_velocity(ta, tz, 0.0, 1.0, 1.0, 2.0, &PhaseVelocityParams::default()).unwrap();
        assert_eq!(r.status, PhaseStatus::NoEnergy);
        assert!(
            phase_velocity(ta, ta, 1.0, 1.0, 1.0, 2.0, &PhaseVelocityParams::default()).is_err()
        );
        assert!(
            phase_velocity(ta, ta, 0.0, 1.0, -1.0, 2.0, &PhaseVelocityParams::default()).is_err()
        );
        assert!(
            phase_velocity(ta, ta, 0.0, 1.0, 1.0, 0.0, &PhaseVelocityParams::default()).is_err()
        );
        // Identical traces: zero delay, no propagation.
        let r =
            phase_velocity(ta, ta, 0.0, 1.0, 1.0, 1e6, &PhaseVelocityParams::default()).unwrap();
        assert_eq!(r.status, PhaseStatus::NonPositiveDelay);
    }
}
