//! Source wavelets (paper Eqs. 60–61) and how they act on the source node.
//!
//! Both wavelets of the paper prescribe the vertical displacement of the source node:
//! - cosine (Eq. 60): `u_y = −A0 cos(2πf(t − t0))` for `t0 ≤ t ≤ t0 + T/2`, zero before; after
//!   `t0 + T/2` the node is released and moves freely;
//! - Ricker (Eq. 61): `u_y = −A0 (1 − 2π²f²τ²) exp(−π²f²τ²)`, `τ = t − t0 − T/2`, prescribed for
//!   the whole run (the paper notes it has no cut-off time).
//!
//! `t0` is an optional delay beyond the paper. With the paper's T = 0.5 µs, f = 2 MHz and t0 = 0,
//! the Ricker starts at u(0) ≈ +0.33 A0 (a jump); a delay t0 ≈ 1.5/f − T/2 gives a clean onset.
//! In force mode the same wavelet (amplitude in kN) is a vertical point force instead.
//!
//! Units: A0 in mm (displacement mode) or kN (force mode), f in MHz, T, t0 and t in µs.

use std::f64::consts::PI;

/// The time function of a source.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Wavelet {
    Ricker {
        amplitude: f64,
        frequency: f64,
        period: f64,
        delay: f64,
    },
    Cosine {
        amplitude: f64,
        frequency: f64,
        period: f64,
        delay: f64,
    },
}

/// What the wavelet prescribes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SourceMode {
    /// The vertical displacement of the source node (the paper's choice).
    Displacement,
    /// A vertical point force on the source node.
    Force,
}

/// A source acting on one node (padded lattice index).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Source {
    pub node: usize,
    pub wavelet: Wavelet,
    pub mode: SourceMode,
}

impl Wavelet {
    /// The wavelet at time `t` (µs); `None` once a cosine source has been released.
    pub fn value(&self, t: f64) -> Option<f64> {
        match *self {
            Wavelet::Ricker {
                amplitude,
                frequency,
                period,
                delay,
            } => {
                let tau = t - delay - 0.5 * period;
                let a = PI * PI * frequency * frequency * tau * tau;
                Some(-amplitude * (1.0 - 2.0 * a) * (-a).exp())
            }
            Wavelet::Cosine {
                amplitude,
                frequency,
                period,
                delay,
            } => {
                let tl = t - delay;
                if tl < 0.0 {
                    Some(0.0)
                } else if tl <= 0.5 * period {
                    Some(-amplitude * (2.0 * PI * frequency * tl).cos())
                } else {
                    None
                }
            }
        }
    }

    /// The amplitude A0.
    pub fn amplitude(&self) -> f64 {
        match *self {
            Wavelet::Ricker { amplitude, .. } | Wavelet::Cosine { amplitude, .. } => amplitude,
        }
    }

    /// Centre frequency f (MHz).
    pub fn frequency(&self) -> f64 {
        match *self {
            Wavelet::Ricker { frequency, .. } | Wavelet::Cosine { frequency, .. } => frequency,
        }
    }

    /// |u(0)| / A0: how far from zero the prescribed signal starts. The paper's Ricker gives 0.33.
    pub fn initial_jump(&self) -> f64 {
        let a = self.amplitude();
        if a == 0.0 {
            0.0
        } else {
            self.value(0.0).unwrap_or(0.0).abs() / a.abs()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_ricker_starts_at_a_third_of_a0() {
        let w = Wavelet::Ricker {
            amplitude: 1.0,
            frequency: 2.0,
            period: 0.5,
            delay: 0.0,
        };
        // −(1 − 2·π²/4)·exp(−π²/4) = 0.33317…
        let expect = -(1.0 - 2.0 * PI * PI / 4.0) * (-PI * PI / 4.0).exp();
        assert!((w.value(0.0).unwrap() - expect).abs() < 1e-15);
        assert!((w.initial_jump() - 0.333).abs() < 1e-3);
        // The peak −A0 is at t0 + T/2.
        assert_eq!(w.value(0.25).unwrap(), -1.0);
    }

    #[test]
    fn cosine_is_released_after_half_period() {
        let w = Wavelet::Cosine {
            amplitude: 2.0,
            frequency: 2.0,
            period: 0.5,
            delay: 0.1,
        };
        assert_eq!(w.value(0.05), Some(0.0));
        assert_eq!(w.value(0.1), Some(-2.0));
        assert!(w.value(0.35).is_some());
        assert!(w.value(0.36).is_none());
    }
}
