//! Test helpers: a small deterministic RNG and analytic pulses.

/// SplitMix64 (Steele, Lea & Flood 2014): a tiny, well-mixed 64-bit generator.
pub(crate) struct SplitMix64(u64);

impl SplitMix64 {
    pub(crate) fn new(seed: u64) -> Self {
        Self(seed)
    }

    pub(crate) fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1) with 53 random bits.
    pub(crate) fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Standard normal by Box–Muller (one of the pair; u₁ ∈ (0, 1] avoids ln 0).
    pub(crate) fn normal(&mut self) -> f64 {
        let u1 = 1.0 - self.uniform();
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
}

/// Ricker wavelet r(t) = (1 − 2π²f²(t − t0)²) exp(−π²f²(t − t0)²), f in MHz, t in µs.
pub(crate) fn ricker(t: f64, f: f64, t0: f64) -> f64 {
    let a = (std::f64::consts::PI * f * (t - t0)).powi(2);
    (1.0 - 2.0 * a) * (-a).exp()
}

/// Hann pulse of duration `width` starting at `t_on`: sin²(π(t − t_on)/width) inside, 0 outside.
pub(crate) fn hann(t: f64, t_on: f64, width: f64) -> f64 {
    let u = (t - t_on) / width;
    if (0.0..=1.0).contains(&u) {
        (std::f64::consts::PI * u).sin().powi(2)
    } else {
        0.0
    }
}

/// Samples `f` at t = t0 + n dt, n = 0..n.
pub(crate) fn sample(n: usize, dt: f64, t0: f64, f: impl Fn(f64) -> f64) -> Vec<f64> {
    (0..n).map(|i| f(t0 + i as f64 * dt)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splitmix_reference_values() {
        // First outputs for seed 0 of the reference SplitMix64 (as used to seed xoshiro).
        let mut r = SplitMix64::new(0);
        assert_eq!(r.next_u64(), 0xE220_A839_7B1D_CDAF);
        assert_eq!(r.next_u64(), 0x6E78_9E6A_A1B9_65F4);
    }

    #[test]
    fn normal_moments() {
        // 2e5 draws: mean and variance within 5 standard errors
        // (se(mean) = 1/√n ≈ 2.2e-3, se(var) = √(2/n) ≈ 3.2e-3).
        let mut r = SplitMix64::new(42);
        let n = 200_000;
        let xs: Vec<f64> = (0..n).map(|_| r.normal()).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n as f64 - 1.0);
        assert!(mean.abs() < 5.0 * 2.24e-3, "mean {mean}");
        assert!((var - 1.0).abs() < 5.0 * 3.17e-3, "var {var}");
    }
}
