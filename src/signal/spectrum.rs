//! Amplitude spectra of real traces with a planned FFT (RustFFT).
//!
//! Convention: X_k = Σ_{n=0}^{N−1} x_n e^{−2πi kn/N} (N = FFT length after
//! zero padding), at frequencies f_k = k/(N·dt) MHz for dt in µs. The one-sided
//! amplitude spectrum is |X_k|·dt (trace unit × µs, the Riemann sum of the
//! continuous transform) for k = 0 … ⌊N/2⌋, normalised so its maximum is 1.
//!
//! [`Spectrum`] owns the planner, the current plan and the work buffers: it
//! plans once per FFT length and reuses the buffers (`process_with_scratch`),
//! so repeated calls with one length allocate nothing.
//!
//! [`fourier_coefficient`](super::phase::fourier_coefficient) evaluates the
//! same sum at an arbitrary frequency (used for phase velocities).

use std::sync::Arc;

use num_complex::Complex;
use rustfft::{Fft, FftPlanner};

use super::{SignalError, Trace};

/// Zero padding applied before the FFT.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Padding {
    /// N = trace length.
    None,
    /// N = the next power of two ≥ trace length.
    NextPowerOfTwo,
    /// N = max(trace length, the given length).
    ToLength(usize),
}

/// Largest FFT length accepted (2²⁶ samples, 1 GiB of complex buffer).
pub const MAX_FFT_LEN: usize = 1 << 26;

impl Padding {
    /// FFT length for a trace of `len` samples (saturating; checked against
    /// [`MAX_FFT_LEN`] where it is used).
    pub fn fft_len(self, len: usize) -> usize {
        match self {
            Padding::None => len,
            Padding::NextPowerOfTwo => len.checked_next_power_of_two().unwrap_or(usize::MAX),
            Padding::ToLength(n) => n.max(len),
        }
    }
}

/// One-sided amplitude spectrum of a real trace.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize)]
pub struct AmplitudeSpectrum {
    /// Frequencies f_k = k/(N dt) (MHz), k = 0 … ⌊N/2⌋.
    pub freq_mhz: Vec<f64>,
    /// |X_k|·dt divided by its maximum (max = 1); all zeros when the trace is zero.
    pub amplitude: Vec<f64>,
    /// The maximum of |X_k|·dt before normalisation (trace unit × µs); 0 for a zero trace.
    pub raw_peak: f64,
    /// FFT length N after padding.
    pub fft_len: usize,
}

impl AmplitudeSpectrum {
    /// Frequency (MHz) of the largest amplitude (first one on ties), `None` for a zero trace.
    pub fn peak_frequency_mhz(&self) -> Option<f64> {
        if self.raw_peak == 0.0 {
            return None;
        }
        let mut best = 0;
        for (i, a) in self.amplitude.iter().enumerate() {
            if *a > self.amplitude[best] {
                best = i;
            }
        }
        self.freq_mhz.get(best).copied()
    }

    /// Frequency resolution 1/(N dt) (MHz).
    pub fn bin_width_mhz(&self) -> Option<f64> {
        self.freq_mhz.get(1).copied()
    }
}

/// FFT planner with reusable buffers.
pub struct Spectrum {
    planner: FftPlanner<f64>,
    plan: Option<Arc<dyn Fft<f64>>>,
    buffer: Vec<Complex<f64>>,
    scratch: Vec<Complex<f64>>,
}

impl std::fmt::Debug for Spectrum {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Spectrum")
            .field("fft_len", &self.plan.as_ref().map(|p| p.len()))
            .finish()
    }
}

impl Default for Spectrum {
    fn default() -> Self {
        Self::new()
    }
}

impl Spectrum {
    /// An empty planner; plans are made on first use of each length.
    pub fn new() -> Self {
        Self {
            planner: FftPlanner::new(),
            plan: None,
            buffer: Vec::new(),
            scratch: Vec::new(),
        }
    }

    /// Makes the current plan and buffers fit length `n` (re-plans only when `n` changes).
    fn prepare(&mut self, n: usize) -> Arc<dyn Fft<f64>> {
        let plan = match &self.plan {
            Some(p) if p.len() == n => Arc::clone(p),
            _ => {
                let p = self.planner.plan_fft_forward(n);
                self.plan = Some(Arc::clone(&p));
                p
            }
        };
        let scratch_len = plan.get_inplace_scratch_len();
        if self.scratch.len() != scratch_len {
            self.scratch.resize(scratch_len, Complex::new(0.0, 0.0));
        }
        if self.buffer.len() != n {
            self.buffer.resize(n, Complex::new(0.0, 0.0));
        }
        plan
    }

    /// Full complex DFT X_0 … X_{N−1} of `samples` zero-padded per `padding`
    /// (unscaled: no dt factor). Errors on an empty or non-finite input.
    pub fn coefficients(
        &mut self,
        samples: &[f64],
        padding: Padding,
    ) -> Result<&[Complex<f64>], SignalError> {
        if samples.is_empty() {
            return Err(SignalError::TooShort {
                what: "trace",
                len: 0,
                needed: 1,
            });
        }
        super::check_finite("trace", samples)?;
        let n = padding.fft_len(samples.len());
        if n > MAX_FFT_LEN {
            return Err(SignalError::InvalidParameter {
                name: "FFT length after padding",
                value: n as f64,
                allowed: "<= 2^26 samples",
            });
        }
        let plan = self.prepare(n);
        for (b, x) in self
            .buffer
            .iter_mut()
            .zip(samples.iter().chain(std::iter::repeat(&0.0)))
        {
            *b = Complex::new(*x, 0.0);
        }
        plan.process_with_scratch(&mut self.buffer, &mut self.scratch);
        Ok(&self.buffer)
    }

    /// One-sided amplitude spectrum of `trace` into `out` (its vectors are
    /// reused: no allocation when the length does not change).
    pub fn amplitude(
        &mut self,
        trace: Trace<'_>,
        padding: Padding,
        out: &mut AmplitudeSpectrum,
    ) -> Result<(), SignalError> {
        let dt = trace.dt_us();
        let coeffs = self.coefficients(trace.samples(), padding)?;
        let n = coeffs.len();
        let half = n / 2 + 1;
        out.fft_len = n;
        out.freq_mhz.clear();
        out.amplitude.clear();
        let df = 1.0 / (n as f64 * dt);
        let mut peak = 0.0f64;
        for (k, c) in coeffs.iter().take(half).enumerate() {
            let a = c.norm() * dt;
            peak = peak.max(a);
            out.freq_mhz.push(k as f64 * df);
            out.amplitude.push(a);
        }
        out.raw_peak = peak;
        if peak > 0.0 {
            out.amplitude.iter_mut().for_each(|a| *a /= peak);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::signal::testutil::{ricker, sample, SplitMix64};

    fn naive_dft(x: &[f64], n: usize) -> Vec<Complex<f64>> {
        (0..n)
            .map(|k| {
                let mut s = Complex::new(0.0, 0.0);
                for (j, v) in x.iter().enumerate() {
                    let ph = -2.0 * std::f64::consts::PI * ((k * j) % n) as f64 / n as f64;
                    s += Complex::new(ph.cos(), ph.sin()) * v;
                }
                s
            })
            .collect()
    }

    #[test]
    fn matches_naive_dft() {
        // Random data, lengths with small and large prime factors. The naive
        // DFT reduces k·j mod N so its twiddles are exact to rounding; both
        // sums have error ~ε·√N·|x|, so 1e-12 relative to Σ|x| has margin.
        let mut rng = SplitMix64::new(7);
        let mut s = Spectrum::new();
        for &(len, pad) in &[
            (64, Padding::None),
            (97, Padding::None),
            (100, Padding::NextPowerOfTwo),
            (30, Padding::ToLength(45)),
        ] {
            let x: Vec<f64> = (0..len).map(|_| rng.normal()).collect();
            let n = pad.fft_len(len);
            let naive = naive_dft(&x, n);
            let fast = s.coefficients(&x, pad).unwrap();
            assert_eq!(fast.len(), n);
            let scale: f64 = x.iter().map(|v| v.abs()).sum();
            for (a, b) in fast.iter().zip(&naive) {
                assert!((a - b).norm() < 1e-12 * scale, "len {len}: {a} vs {b}");
            }
        }
    }

    #[test]
    fn parseval_identity() {
        // Σ|x|² = (1/N) Σ|X_k|², exact in exact arithmetic; rounding ~ε·log N.
        let mut rng = SplitMix64::new(11);
        let mut s = Spectrum::new();
        for &len in &[128usize, 1000, 1023] {
            let x: Vec<f64> = (0..len).map(|_| rng.normal()).collect();
            let e_t: f64 = x.iter().map(|v| v * v).sum();
            let coeffs = s.coefficients(&x, Padding::NextPowerOfTwo).unwrap();
            let n = coeffs.len() as f64;
            let e_f: f64 = coeffs.iter().map(|c| c.norm_sqr()).sum::<f64>() / n;
            assert!(
                ((e_t - e_f) / e_t).abs() < 1e-9,
                "len {len}: {e_t} vs {e_f}"
            );
        }
    }

    #[test]
    fn ricker_spectrum_peaks_at_centre_frequency() {
        // |R(f)| ∝ f² exp(−f²/f_c²) peaks at f_c exactly; the FFT samples it on
        // a grid of width 1/(N dt), so the argmax is within one bin.
        let mut s = Spectrum::new();
        let mut out = AmplitudeSpectrum::default();
        for &(fc, dt, n) in &[
            (2.0, 0.01, 1000usize),
            (0.5, 0.01, 2000),
            (4.0, 0.005, 1500),
        ] {
            let x = sample(n, dt, 0.0, |t| ricker(t, fc, 1.5 / fc + 1.0));
            let tr = Trace::new(&x, dt, 0.0).unwrap();
            s.amplitude(tr, Padding::NextPowerOfTwo, &mut out).unwrap();
            let fpk = out.peak_frequency_mhz().unwrap();
            let bin = out.bin_width_mhz().unwrap();
            assert!((fpk - fc).abs() <= bin, "fc {fc}: peak {fpk}, bin {bin}");
            assert!((out.amplitude.iter().cloned().fold(0.0, f64::max) - 1.0).abs() < 1e-15);
            assert_eq!(out.freq_mhz.len(), out.fft_len / 2 + 1);
        }
    }

    #[test]
    fn zero_trace_has_no_peak_and_buffers_are_reused() {
        let mut s = Spectrum::new();
        let mut out = AmplitudeSpectrum::default();
        let x = vec![0.0; 50];
        s.amplitude(Trace::new(&x, 0.1, 0.0).unwrap(), Padding::None, &mut out)
            .unwrap();
        assert_eq!(out.raw_peak, 0.0);
        assert_eq!(out.peak_frequency_mhz(), None);
        assert!(out.amplitude.iter().all(|a| *a == 0.0));
        // Same length again: the plan is kept (same Arc) and the vectors keep their storage.
        let ptr = out.amplitude.as_ptr();
        let plan_before = s.plan.clone().unwrap();
        let y: Vec<f64> = (0..50).map(|i| (i as f64 * 0.3).sin()).collect();
        s.amplitude(Trace::new(&y, 0.1, 0.0).unwrap(), Padding::None, &mut out)
            .unwrap();
        assert_eq!(out.amplitude.as_ptr(), ptr);
        assert!(Arc::ptr_eq(s.plan.as_ref().unwrap(), &plan_before));
        assert!(s.coefficients(&[], Padding::None).is_err());
        assert!(s.coefficients(&[1.0, f64::NAN], Padding::None).is_err());
        assert!(s
            .coefficients(&[1.0], Padding::ToLength(usize::MAX))
            .is_err());
    }
}
