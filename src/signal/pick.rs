//! Arrival picking: P first break, S onset after polarisation rotation, R peak.
//!
//! Every picker looks only inside a caller-given [`TimeWindow`] (absolute µs on
//! the trace clock, fixed per configuration, e.g. from offsets and velocity
//! bounds with [`TimeWindow::from_velocities`]) and returns a [`Pick`]. A trace
//! with nothing above the noise gives [`PickStatus::NoArrival`]; a window that
//! misses the trace or cuts the arrival gives [`PickStatus::OutOfWindow`]. Neither
//! is an error, and `time_us` is `None` for both (never NaN or a silent zero).
//!
//! Methods:
//! - **Threshold first break** ([`ThresholdParams`]). The samples are joined by the
//!   C¹ piecewise-cubic Hermite interpolant I(t) with Catmull-Rom tangents
//!   m_k = (u_{k+1} − u_{k−1})/2 (one-sided at the trace ends). The reference is the
//!   largest |I| on the two pieces next to the largest |u| sample of the window (so
//!   it varies continuously with the signal, also when the largest sample moves to a
//!   neighbour). Threshold θ = max(fraction·reference, noise_floor). With i the first
//!   sample with |u_i| ≥ θ, the pick is the first root of I(t) = sign(u_i)·θ in
//!   [t_{i−1}, t_i], found by bisection of the monotone parts of that cubic piece.
//!   Because I is C¹ and agrees with the samples at the sample times, the pick and
//!   its derivative with respect to the model inputs are continuous also when the
//!   crossing moves from one sample interval to the next (a linear interpolation
//!   would leave a kink there, of relative size ~κdt/2 with κ = |u''/u'|, which
//!   finite-difference gradients see). Interpolation error: the central-difference
//!   tangents are off by δ_k = dt³u'''/6 (their difference by dt⁴u''''/6), which with
//!   the Hermite basis (|h₁₀ + h₁₁| ≤ √3/18, |h₁₁| ≤ 4/27) and the exact-tangent
//!   error dt⁴|u''''|/384 puts I off u by at most
//!   (√3/108)·dt³|u'''| + 0.0273·dt⁴|u''''| to leading order; the crossing time is off
//!   by that over |u'|. A window already above θ at its first sample is `OutOfWindow`.
//! - **AIC first break** ([`AicParams`]), Maeda (1985): on the N window samples,
//!   AIC(k) = k ln var(x₁…x_k) + (N − k − 1) ln var(x_{k+1}…x_N); the onset is the
//!   boundary between samples k and k+1 at the minimum, refined by a parabola
//!   through AIC(k−1), AIC(k), AIC(k+1). Each variance gets a floor
//!   ε = variance_floor·var(window) + noise_floor² so that noise-free (exactly
//!   zero) pre-event samples do not give ln 0. Meant for noisy traces. On
//!   noise-free synthetics prefer the threshold method: there the AIC minimum
//!   is tied to the first non-zero sample, and the pick is a sawtooth in the
//!   onset shift (0.2–0.6 samples late, with jumps of ~0.2 samples once per
//!   sample of shift), not a smooth function of the signal.
//! - **S onset** ([`SOnsetParams`]): (u_x, u_y) are rotated into radial
//!   r̂ = (receiver − source)/|receiver − source| and transverse t̂ = ẑ × r̂ =
//!   (−r̂_y, r̂_x) components ([`rotate_to_ray`]); the S onset is the threshold first
//!   break of the transverse component, searched from max(window start,
//!   t_P + min_delay_after_p). For a surface receiver with a surface source the
//!   ray is horizontal and the transverse component is the vertical one, which
//!   also carries the Rayleigh pulse; the method is meant for buried or angled receivers.
//! - **R peak** ([`RayleighPeakParams`]): the largest sample of the vertical
//!   component (by polarity) inside the window, refined by the vertex of the
//!   parabola through it and its neighbours: δ = (y₋ − y₊)/(2(y₋ − 2y₀ + y₊)).
//!   A maximum on the window edge is `OutOfWindow`. For R moveout by
//!   cross-correlation of neighbouring receivers use
//!   [`cross_correlation_shift`](super::xcorr::cross_correlation_shift).
//!
//! Quality (0 … 1): for onsets 1 − rms/peak, with the rms over the first half
//! of the window samples before the pick (the second half may hold the
//! arrival's own rise below the threshold), so a clean onset has quality 1; for
//! the R peak 1 − (largest local peak of the same polarity outside the main
//! lobe, in the window)/peak.

use serde::{Deserialize, Serialize};

use super::{check_range, SignalError, TimeWindow, Trace};

/// Outcome of a pick.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PickStatus {
    /// An arrival was picked; `time_us` is `Some`.
    Picked,
    /// Nothing in the window exceeds the noise floor (or zero signal).
    NoArrival,
    /// The window holds no usable samples of the trace, or the arrival starts
    /// before the window (onsets) / peaks on its edge (R peak).
    OutOfWindow,
    /// The trace ends before the arrival can have passed (set by the caller that
    /// knows the expected arrival, e.g. [`crate::analysis`]).
    TraceTooShort,
}

/// A picked arrival.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Pick {
    /// Outcome.
    pub status: PickStatus,
    /// Arrival time (µs) when `status` is `Picked`, else `None`.
    pub time_us: Option<f64>,
    /// Pick quality in [0, 1] (see the module docs); 0 unless picked.
    pub quality: f64,
    /// Reference amplitude (trace unit): the refined window peak |u| for onsets,
    /// the signed refined peak value for the R peak; 0 when the window is empty.
    pub amplitude: f64,
}

impl Pick {
    fn picked(time_us: f64, quality: f64, amplitude: f64) -> Self {
        Self {
            status: PickStatus::Picked,
            time_us: Some(time_us),
            quality: quality.clamp(0.0, 1.0),
            amplitude,
        }
    }

    fn none(status: PickStatus, amplitude: f64) -> Self {
        Self {
            status,
            time_us: None,
            quality: 0.0,
            amplitude,
        }
    }

    /// True if an arrival was picked.
    pub fn is_picked(&self) -> bool {
        self.status == PickStatus::Picked
    }
}

/// Threshold first-break parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ThresholdParams {
    /// Threshold as a fraction of the window's refined peak |u| (0 < fraction < 1). Default 0.05.
    pub fraction: f64,
    /// Absolute amplitude floor (trace unit, ≥ 0): threshold = max(fraction·peak,
    /// noise_floor), and a window whose peak does not exceed it has no arrival. Default 0.
    pub noise_floor: f64,
}

impl Default for ThresholdParams {
    fn default() -> Self {
        Self {
            fraction: 0.05,
            noise_floor: 0.0,
        }
    }
}

impl ThresholdParams {
    /// Checks 0 < fraction < 1 and noise_floor ≥ 0.
    pub fn validate(&self) -> Result<(), SignalError> {
        check_range(
            "threshold fraction",
            self.fraction,
            self.fraction > 0.0 && self.fraction < 1.0,
            "0 < fraction < 1",
        )?;
        check_range(
            "noise_floor",
            self.noise_floor,
            self.noise_floor >= 0.0,
            "finite and >= 0",
        )
    }
}

/// Maeda AIC first-break parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AicParams {
    /// Variance floor as a fraction of the window variance (≥ 0), added to each
    /// segment variance. Default 1e-6.
    pub variance_floor: f64,
    /// Absolute amplitude floor (trace unit, ≥ 0): its square is added to the
    /// variance floor, and a window whose peak does not exceed it has no arrival. Default 0.
    pub noise_floor: f64,
}

impl Default for AicParams {
    fn default() -> Self {
        Self {
            variance_floor: 1e-6,
            noise_floor: 0.0,
        }
    }
}

impl AicParams {
    /// Checks both parameters are finite and ≥ 0, and the floor is positive
    /// when the noise floor is zero (else ln 0 on noise-free samples).
    pub fn validate(&self) -> Result<(), SignalError> {
        check_range(
            "variance_floor",
            self.variance_floor,
            self.variance_floor >= 0.0,
            "finite and >= 0",
        )?;
        check_range(
            "noise_floor",
            self.noise_floor,
            self.noise_floor >= 0.0,
            "finite and >= 0",
        )?;
        check_range(
            "variance_floor",
            self.variance_floor,
            self.variance_floor > 0.0 || self.noise_floor > 0.0,
            "> 0 when noise_floor is 0",
        )
    }
}

/// The P first-break method, chosen in configuration by `method = "threshold" | "aic"`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "method", rename_all = "snake_case")]
pub enum FirstBreakMethod {
    /// Threshold crossing, linearly interpolated.
    Threshold(ThresholdParams),
    /// Maeda AIC with parabolic refinement.
    Aic(AicParams),
}

impl Default for FirstBreakMethod {
    fn default() -> Self {
        FirstBreakMethod::Threshold(ThresholdParams::default())
    }
}

/// S-onset parameters (threshold first break on the transverse component).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SOnsetParams {
    /// Threshold as a fraction of the transverse refined peak in the search window (0 < f < 1). Default 0.05.
    pub fraction: f64,
    /// Absolute amplitude floor (trace unit, ≥ 0). Default 0.
    pub noise_floor: f64,
    /// The search starts no earlier than t_P + this delay (µs, ≥ 0). Default 0.
    pub min_delay_after_p_us: f64,
}

impl Default for SOnsetParams {
    fn default() -> Self {
        Self {
            fraction: 0.05,
            noise_floor: 0.0,
            min_delay_after_p_us: 0.0,
        }
    }
}

/// Which sign of excursion counts as the R pulse.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Polarity {
    /// Largest positive value.
    Positive,
    /// Largest negative excursion (most negative value).
    Negative,
    /// Largest |u|.
    Absolute,
}

/// R-peak parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RayleighPeakParams {
    /// Polarity of the pulse. Default `absolute`.
    pub polarity: Polarity,
    /// Absolute amplitude floor (trace unit, ≥ 0): a peak not above it is no arrival. Default 0.
    pub noise_floor: f64,
}

impl Default for RayleighPeakParams {
    fn default() -> Self {
        Self {
            polarity: Polarity::Absolute,
            noise_floor: 0.0,
        }
    }
}

/// Radial and transverse components of a two-component recording.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Polarisation {
    /// u·r̂ (r̂ from source to receiver).
    pub radial: Vec<f64>,
    /// u·t̂ with t̂ = ẑ × r̂ = (−r̂_y, r̂_x).
    pub transverse: Vec<f64>,
}

/// Rotates (u_x, u_y) into radial and transverse components for the straight
/// ray from `source_mm` to `receiver_mm` ((x, y) in mm, distinct points).
pub fn rotate_to_ray(
    ux: &[f64],
    uy: &[f64],
    source_mm: [f64; 2],
    receiver_mm: [f64; 2],
) -> Result<Polarisation, SignalError> {
    if ux.len() != uy.len() {
        return Err(SignalError::LengthMismatch {
            what: "u_x and u_y",
            left: ux.len(),
            right: uy.len(),
        });
    }
    super::check_finite("source position (mm)", &source_mm)?;
    super::check_finite("receiver position (mm)", &receiver_mm)?;
    super::check_finite("u_x", ux)?;
    super::check_finite("u_y", uy)?;
    let (dx, dy) = (receiver_mm[0] - source_mm[0], receiver_mm[1] - source_mm[1]);
    let r = dx.hypot(dy);
    if !(r.is_finite() && r > 0.0) {
        return Err(SignalError::InvalidParameter {
            name: "source-receiver distance (mm)",
            value: r,
            allowed: "> 0 (distinct source and receiver)",
        });
    }
    let (cx, cy) = (dx / r, dy / r);
    let radial = ux.iter().zip(uy).map(|(x, y)| x * cx + y * cy).collect();
    let transverse = ux.iter().zip(uy).map(|(x, y)| -x * cy + y * cx).collect();
    Ok(Polarisation { radial, transverse })
}

/// A window peak: sample index, vertex offset δ ∈ [−½, ½] and the refined
/// polarity-adjusted value (≥ the sample value).
#[derive(Debug, Clone, Copy)]
struct Peak {
    index: usize,
    delta: f64,
    value: f64,
    sign: f64,
}

fn adjusted(x: f64, polarity: Polarity) -> f64 {
    match polarity {
        Polarity::Positive => x,
        Polarity::Negative => -x,
        Polarity::Absolute => x.abs(),
    }
}

/// Largest polarity-adjusted sample in `lo..=hi` (first on ties) with parabolic
/// refinement through its neighbours (which may lie outside the window). The
/// refinement is used only where the sample is a local maximum (|δ| ≤ ½).
fn peak_in(x: &[f64], lo: usize, hi: usize, polarity: Polarity) -> Option<Peak> {
    let seg = x.get(lo..=hi)?;
    let mut best = 0;
    for (i, v) in seg.iter().enumerate() {
        if adjusted(*v, polarity) > adjusted(seg[best], polarity) {
            best = i;
        }
    }
    let index = lo + best;
    let sign = match polarity {
        Polarity::Positive => 1.0,
        Polarity::Negative => -1.0,
        Polarity::Absolute => {
            if x[index] < 0.0 {
                -1.0
            } else {
                1.0
            }
        }
    };
    let y1 = sign * x[index];
    let (mut delta, mut value) = (0.0, y1);
    if let (Some(prev), Some(next)) = (
        index.checked_sub(1).and_then(|i| x.get(i)),
        x.get(index + 1),
    ) {
        let (y0, y2) = (sign * prev, sign * next);
        let den = y0 - 2.0 * y1 + y2;
        if den < 0.0 {
            let d = 0.5 * (y0 - y2) / den;
            if d.abs() <= 0.5 {
                delta = d;
                value = y1 - 0.25 * (y0 - y2) * d;
            }
        }
    }
    Some(Peak {
        index,
        delta,
        value,
        sign,
    })
}

fn rms(x: &[f64]) -> f64 {
    if x.is_empty() {
        0.0
    } else {
        (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt()
    }
}

/// Catmull-Rom tangent at sample `k` (per sample): (x_{k+1} − x_{k−1})/2, one-sided at the
/// ends of the trace. Requires `x.len() ≥ 2` and `k < x.len()`.
fn tangent(x: &[f64], k: usize) -> f64 {
    let n = x.len();
    if k == 0 {
        x[1] - x[0]
    } else if k + 1 >= n {
        x[n - 1] - x[n - 2]
    } else {
        0.5 * (x[k + 1] - x[k - 1])
    }
}

/// The cubic Hermite piece on samples [k, k + 1] with Catmull-Rom tangents, as
/// I(s) = ((c₀ s + c₁) s + c₂) s + c₃ for s ∈ [0, 1] (s in samples from k). Requires k + 1 < len.
fn hermite_piece(x: &[f64], k: usize) -> [f64; 4] {
    let (x0, x1) = (x[k], x[k + 1]);
    let (m0, m1) = (tangent(x, k), tangent(x, k + 1));
    [
        2.0 * (x0 - x1) + m0 + m1,
        3.0 * (x1 - x0) - 2.0 * m0 - m1,
        m0,
        x0,
    ]
}

fn cubic_at(c: &[f64; 4], s: f64) -> f64 {
    ((c[0] * s + c[1]) * s + c[2]) * s + c[3]
}

/// The stationary points of a cubic piece inside (0, 1), ascending (roots of
/// 3c₀s² + 2c₁s + c₂); the count is the second value.
fn stationary_points(c: &[f64; 4]) -> ([f64; 2], usize) {
    let (a, b, cc) = (3.0 * c[0], 2.0 * c[1], c[2]);
    let mut out = [0.0; 2];
    let mut n = 0;
    let mut push = |s: f64, out: &mut [f64; 2]| {
        if s.is_finite() && s > 0.0 && s < 1.0 && n < 2 {
            out[n] = s;
            n += 1;
        }
    };
    let scale = a.abs().max(b.abs()).max(cc.abs());
    if scale == 0.0 {
        return (out, 0);
    }
    if a.abs() <= 1e-14 * scale {
        if b != 0.0 {
            push(-cc / b, &mut out);
        }
    } else {
        let disc = b * b - 4.0 * a * cc;
        if disc >= 0.0 {
            // Stable form: q = −(b + sign(b)√disc)/2, roots q/a and cc/q.
            let q = -0.5 * (b + b.signum() * disc.sqrt());
            let (r1, r2) = if q != 0.0 {
                (q / a, cc / q)
            } else {
                (0.0, 0.0)
            };
            let (lo, hi) = if r1 <= r2 { (r1, r2) } else { (r2, r1) };
            push(lo, &mut out);
            if hi != lo {
                push(hi, &mut out);
            }
        }
    }
    (out, n)
}

/// The first s ∈ [0, 1] with I(s) = y, given I(0) < y ≤ I(1) or I(0) > y ≥ I(1): the piece
/// is split at its stationary points into monotone parts and the first part that brackets y is
/// bisected to full precision (deterministic, continuous in the samples).
fn first_crossing(c: &[f64; 4], y: f64) -> f64 {
    let (st, n) = stationary_points(c);
    let mut edges = [0.0; 4];
    edges[1..=n].copy_from_slice(&st[..n]);
    edges[n + 1] = 1.0;
    let edges = &edges[..n + 2];
    let g = |s: f64| cubic_at(c, s) - y;
    let below = g(0.0) < 0.0;
    for w in edges.windows(2) {
        let (mut a, mut b) = (w[0], w[1]);
        let gb = g(b);
        let crossed = if below { gb >= 0.0 } else { gb <= 0.0 };
        if !crossed {
            continue;
        }
        for _ in 0..80 {
            let m = 0.5 * (a + b);
            if m <= a || m >= b {
                break;
            }
            let gm = g(m);
            let past = if below { gm >= 0.0 } else { gm <= 0.0 };
            if past {
                b = m;
            } else {
                a = m;
            }
        }
        return b;
    }
    1.0
}

/// Largest |I(t)| of the cubic interpolant on the pieces next to sample `i` (the largest |x|
/// sample of a window), with the sample value itself as the floor. Continuous in the samples,
/// also when the largest sample moves to a neighbour (both share a piece).
fn refined_abs_peak(x: &[f64], i: usize) -> f64 {
    let mut best = x[i].abs();
    if x.len() < 2 {
        return best;
    }
    let first = i.saturating_sub(1);
    let last = (i + 1).min(x.len() - 1);
    for k in first..last {
        let c = hermite_piece(x, k);
        let (st, n) = stationary_points(&c);
        for s in &st[..n] {
            best = best.max(cubic_at(&c, *s).abs());
        }
    }
    best
}

/// Threshold crossing in `window` (params validated by the caller).
fn threshold_pick(trace: Trace<'_>, window: TimeWindow, fraction: f64, noise_floor: f64) -> Pick {
    let x = trace.samples();
    let Some((lo, hi)) = trace.index_range(window) else {
        return Pick::none(PickStatus::OutOfWindow, 0.0);
    };
    if hi < lo + 2 {
        return Pick::none(PickStatus::OutOfWindow, 0.0);
    }
    let Some(peak) = peak_in(x, lo, hi, Polarity::Absolute) else {
        return Pick::none(PickStatus::OutOfWindow, 0.0);
    };
    let reference = refined_abs_peak(x, peak.index);
    if !(reference > noise_floor && reference > 0.0) {
        return Pick::none(PickStatus::NoArrival, reference.max(0.0));
    }
    let thr = (fraction * reference).max(noise_floor);
    if x[lo].abs() >= thr {
        return Pick::none(PickStatus::OutOfWindow, reference);
    }
    for i in lo + 1..=hi {
        let b = x[i].abs();
        if b >= thr {
            // |x_{i−1}| < θ ≤ |x_i|: the interpolant crosses sign(x_i)·θ inside the piece.
            let y = if x[i] < 0.0 { -thr } else { thr };
            let s = first_crossing(&hermite_piece(x, i - 1), y);
            let t = trace.time_us((i - 1) as f64 + s);
            let q = 1.0 - rms(&x[lo..lo + (i - lo) / 2]) / reference;
            return Pick::picked(t, q, reference);
        }
    }
    Pick::none(PickStatus::NoArrival, reference)
}

/// Maeda AIC onset in `window` (params validated by the caller).
fn aic_pick(trace: Trace<'_>, window: TimeWindow, p: &AicParams) -> Pick {
    let x = trace.samples();
    let Some((lo, hi)) = trace.index_range(window) else {
        return Pick::none(PickStatus::OutOfWindow, 0.0);
    };
    let n = hi + 1 - lo;
    if n < 6 {
        return Pick::none(PickStatus::OutOfWindow, 0.0);
    }
    let Some(peak) = peak_in(x, lo, hi, Polarity::Absolute) else {
        return Pick::none(PickStatus::OutOfWindow, 0.0);
    };
    if !(peak.value > p.noise_floor && peak.value > 0.0) {
        return Pick::none(PickStatus::NoArrival, peak.value.max(0.0));
    }
    let w = &x[lo..=hi];
    let mean = w.iter().sum::<f64>() / n as f64;
    // Prefix sums of deviations from the window mean (variance is shift-invariant;
    // removing the mean limits cancellation in Σd² − (Σd)²/k).
    let mut s1 = vec![0.0; n + 1];
    let mut s2 = vec![0.0; n + 1];
    for (i, v) in w.iter().enumerate() {
        let d = v - mean;
        s1[i + 1] = s1[i] + d;
        s2[i + 1] = s2[i] + d * d;
    }
    let var_total = (s2[n] / n as f64 - (s1[n] / n as f64).powi(2)).max(0.0);
    let eps = p.variance_floor * var_total + p.noise_floor * p.noise_floor;
    if !(eps.is_finite() && eps > 0.0) {
        return Pick::none(PickStatus::NoArrival, peak.value);
    }
    let var = |a: usize, b: usize| {
        let m = (b - a) as f64;
        let mu = (s1[b] - s1[a]) / m;
        ((s2[b] - s2[a]) / m - mu * mu).max(0.0) + eps
    };
    // AIC(k), k = samples in the first segment, 2 ≤ k ≤ n − 2.
    let aic: Vec<f64> = (2..=n - 2)
        .map(|k| k as f64 * var(0, k).ln() + (n - k - 1) as f64 * var(k, n).ln())
        .collect();
    let mut best = 0;
    for (i, a) in aic.iter().enumerate() {
        if *a < aic[best] {
            best = i;
        }
    }
    if best == 0 || best + 1 == aic.len() {
        return Pick::none(PickStatus::OutOfWindow, peak.value);
    }
    let (a0, a1, a2) = (aic[best - 1], aic[best], aic[best + 1]);
    let den = a0 - 2.0 * a1 + a2;
    let delta = if den > 0.0 {
        (0.5 * (a0 - a2) / den).clamp(-0.5, 0.5)
    } else {
        0.0
    };
    let k = best + 2;
    // The split after k samples lies between window samples k − 1 and k.
    let t = trace.time_us(lo as f64 + k as f64 - 0.5 + delta);
    let q = 1.0 - rms(&w[..k / 2]) / peak.value;
    Pick::picked(t, q, peak.value)
}

/// P first break of `trace` inside `window` with the configured method.
pub fn pick_first_break(
    trace: Trace<'_>,
    window: TimeWindow,
    method: &FirstBreakMethod,
) -> Result<Pick, SignalError> {
    window.validate()?;
    match method {
        FirstBreakMethod::Threshold(p) => {
            p.validate()?;
            Ok(threshold_pick(trace, window, p.fraction, p.noise_floor))
        }
        FirstBreakMethod::Aic(p) => {
            p.validate()?;
            Ok(aic_pick(trace, window, p))
        }
    }
}

/// S onset on the `transverse` component (see [`rotate_to_ray`]) inside
/// `window`, searched from max(window start, t_P + min_delay) when `p_pick` is picked.
pub fn pick_s_onset(
    transverse: Trace<'_>,
    window: TimeWindow,
    p_pick: &Pick,
    params: &SOnsetParams,
) -> Result<Pick, SignalError> {
    window.validate()?;
    ThresholdParams {
        fraction: params.fraction,
        noise_floor: params.noise_floor,
    }
    .validate()?;
    check_range(
        "min_delay_after_p_us",
        params.min_delay_after_p_us,
        params.min_delay_after_p_us >= 0.0,
        "finite and >= 0",
    )?;
    let start = match p_pick.time_us {
        Some(tp) if p_pick.is_picked() => window.start_us.max(tp + params.min_delay_after_p_us),
        _ => window.start_us,
    };
    if start.is_nan() || start >= window.end_us {
        return Ok(Pick::none(PickStatus::OutOfWindow, 0.0));
    }
    let search = TimeWindow {
        start_us: start,
        end_us: window.end_us,
    };
    Ok(threshold_pick(
        transverse,
        search,
        params.fraction,
        params.noise_floor,
    ))
}

/// R (Rayleigh) pulse peak of the `vertical` component inside `window`.
pub fn pick_rayleigh_peak(
    vertical: Trace<'_>,
    window: TimeWindow,
    params: &RayleighPeakParams,
) -> Result<Pick, SignalError> {
    window.validate()?;
    check_range(
        "noise_floor",
        params.noise_floor,
        params.noise_floor >= 0.0,
        "finite and >= 0",
    )?;
    let x = vertical.samples();
    let Some((lo, hi)) = vertical.index_range(window) else {
        return Ok(Pick::none(PickStatus::OutOfWindow, 0.0));
    };
    if hi < lo + 2 {
        return Ok(Pick::none(PickStatus::OutOfWindow, 0.0));
    }
    let Some(peak) = peak_in(x, lo, hi, params.polarity) else {
        return Ok(Pick::none(PickStatus::OutOfWindow, 0.0));
    };
    if !(peak.value > params.noise_floor && peak.value > 0.0) {
        return Ok(Pick::none(
            PickStatus::NoArrival,
            peak.sign * peak.value.max(0.0),
        ));
    }
    if peak.index == lo || peak.index == hi {
        return Ok(Pick::none(PickStatus::OutOfWindow, peak.sign * peak.value));
    }
    // The main lobe: samples falling monotonically away from the peak.
    let y = |i: usize| adjusted(x[i], params.polarity);
    let (mut left, mut right) = (peak.index, peak.index);
    while left > lo && y(left - 1) <= y(left) {
        left -= 1;
    }
    while right < hi && y(right + 1) <= y(right) {
        right += 1;
    }
    // Largest local maximum of the polarity-adjusted signal outside the main lobe.
    let mut second = 0.0f64;
    for i in (lo + 1..hi).filter(|i| *i < left || *i > right) {
        if y(i) >= y(i - 1) && y(i) > y(i + 1) {
            second = second.max(y(i));
        }
    }
    let t = vertical.time_us(peak.index as f64 + peak.delta);
    Ok(Pick::picked(
        t,
        1.0 - second / peak.value,
        peak.sign * peak.value,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::signal::testutil::{hann, ricker, sample, SplitMix64};

    const DT: f64 = 0.01;

    fn first_break(x: &[f64], w: (f64, f64), fraction: f64) -> Pick {
        let tr = Trace::new(x, DT, 0.0).unwrap();
        let m = FirstBreakMethod::Threshold(ThresholdParams {
            fraction,
            noise_floor: 0.0,
        });
        pick_first_break(tr, TimeWindow::new(w.0, w.1).unwrap(), &m).unwrap()
    }

    /// κ = max|u''|/min|u'| of the Hann pulse sin²(πτ/W) over τ ∈ [τc − h, τc + h].
    fn hann_kappa(tau_c: f64, width: f64, h: f64) -> f64 {
        let w = 2.0 * std::f64::consts::PI / width;
        let d1 = |t: f64| (0.5 * w * (w * t).sin()).abs();
        let d2 = |t: f64| (0.5 * w * w * (w * t).cos()).abs();
        let (a, b) = (tau_c - h, tau_c + h);
        let max_d2 = d2(a).max(d2(b));
        let min_d1 = d1(a).min(d1(b));
        max_d2 / min_d1
    }

    #[test]
    fn threshold_pick_is_smooth_in_onset_shift() {
        // 51 Hann pulses (width 0.5 µs) with onsets shifted by δ = 3dt/50 each
        // across 3 samples. The exact threshold crossing is t_on + τc with
        // τc = (W/π) asin(√fraction): a straight line in the shift. Linear
        // interpolation bounds (module docs): |error| ≤ κh²/8, and per shift
        // |Δt̂ − δ| ≤ κhδ/2, |Δ²t̂| ≤ κhδ. A pick that moved in steps of dt would
        // have |Δt̂ − δ| ≈ δ (κh/2 is 0.05–0.19 here) and |Δ²t̂| ≈ dt.
        let width = 0.5;
        let delta = 3.0 * DT / 50.0;
        for &fraction in &[0.05f64, 0.2] {
            let tau_c = width / std::f64::consts::PI * fraction.sqrt().asin();
            let kappa = hann_kappa(tau_c, width, DT);
            let mut picks = Vec::new();
            for j in 0..51 {
                let t_on = 1.0 + j as f64 * delta;
                let x = sample(400, DT, 0.0, |t| 1e-3 * hann(t, t_on, width));
                let p = first_break(&x, (0.5, 3.0), fraction);
                assert_eq!(p.status, PickStatus::Picked);
                let t = p.time_us.unwrap();
                let err = t - (t_on + tau_c);
                assert!(
                    err.abs() <= kappa * DT * DT / 8.0 * 1.05,
                    "f {fraction} j {j}: err {err:e}"
                );
                picks.push(t);
                assert!(
                    (p.quality - 1.0).abs() < 1e-12,
                    "clean onset quality {}",
                    p.quality
                );
            }
            let mut max_d1 = 0.0f64;
            let mut max_d2 = 0.0f64;
            for w in picks.windows(3) {
                max_d1 = max_d1.max((w[1] - w[0] - delta).abs());
                max_d2 = max_d2.max((w[2] - 2.0 * w[1] + w[0]).abs());
            }
            assert!(
                max_d1 <= kappa * DT * delta / 2.0 * 1.05,
                "f {fraction}: step dev {max_d1:e}"
            );
            assert!(
                max_d2 <= kappa * DT * delta * 1.05,
                "f {fraction}: 2nd diff {max_d2:e}"
            );
            assert!(max_d1 < 0.2 * delta && max_d2 < 0.03 * DT);
        }
    }

    #[test]
    fn cubic_crossing_error_and_smoothness_bounds() {
        // Hann onsets sin²(πτ/W) = (1 − cos ωτ)/2, ω = 2π/W, shifted by δ = 3dt/50 across 3
        // samples. With u' = (ω/2) sin ωτ, u''' = −(ω³/2) sin ωτ and u'''' = −(ω⁴/2) cos ωτ,
        // the interpolation bound of the module docs gives a crossing-time error
        // |e| ≤ (√3/108)dt³ω² + 0.0273·dt⁴ω³|cot ωτ| (τ within a sample of the crossing),
        // 10% added for the next Taylor terms. The exact crossing is linear in the shift,
        // so the first and second differences of the picks deviate from δ and 0 by
        // |Δe| ≤ 2 max|e| and |Δ²e| ≤ 4 max|e|: here ~1e-6 µs, against the
        // κ·dt·δ ≈ 1.6e-4 µs (κ = |u''/u'|) a linear interpolation gives.
        let width = 0.5;
        let w = 2.0 * std::f64::consts::PI / width;
        let delta = 3.0 * DT / 50.0;
        for &fraction in &[0.05f64, 0.2, 0.5] {
            let tau_c = 2.0 / w * fraction.sqrt().asin();
            let cot = |t: f64| 1.0 / (w * t).tan();
            let e_max = (3f64.sqrt() / 108.0 * DT.powi(3) * w * w
                + 0.0273 * DT.powi(4) * w.powi(3) * cot(tau_c - DT).abs())
                * 1.1;
            let mut picks = Vec::new();
            for j in 0..51 {
                let t_on = 1.0 + j as f64 * delta;
                let x = sample(400, DT, 0.0, |t| 1e-3 * hann(t, t_on, width));
                let p = first_break(&x, (0.5, 3.0), fraction);
                let t = p.time_us.unwrap();
                let err = t - (t_on + tau_c);
                assert!(
                    err.abs() <= e_max,
                    "f {fraction} j {j}: err {err:e} > {e_max:e}"
                );
                picks.push(t);
            }
            for v in picks.windows(3) {
                assert!((v[1] - v[0] - delta).abs() <= 2.0 * e_max);
                assert!((v[2] - 2.0 * v[1] + v[0]).abs() <= 4.0 * e_max);
            }
            // Below the inflection (fraction < ½) the linear kink κ·dt·δ is positive; the
            // cubic bound is at least 4× smaller (measured |Δ²| ≈ 5e-7 µs, 1/100–1/300 of it).
            if fraction < 0.5 {
                let linear_kink = w / (w * tau_c).tan() * DT * delta;
                assert!(4.0 * e_max < 0.25 * linear_kink, "f {fraction}");
            }
        }
    }

    #[test]
    fn rayleigh_peak_is_smooth_and_accurate() {
        // Ricker at 2 MHz, dt = 0.01 µs. Near its peak r ≈ 1 − 3a u² + 2.5a² u⁴
        // (a = π²f²), so the parabola's vertex bias is at most 0.1925·(5/6)a h²
        // samples (p(4p² − 1)·quartic/quadratic ratio, maximised at p = 1/√12),
        // = 6.3e-4 samples; the bias is a smooth periodic function of the shift
        // (continuous with its slope where the largest sample switches), so the
        // second differences are ≤ 12·(5/6)a h²·(δ/h)² samples.
        let f = 2.0;
        let a = (std::f64::consts::PI * f).powi(2);
        let ratio = 5.0 / 6.0 * a * DT * DT;
        let bias_bound = 0.1925 * ratio * DT;
        let delta = 3.0 * DT / 50.0;
        let mut picks = Vec::new();
        for j in 0..51 {
            let tc = 2.0 + j as f64 * delta;
            let x = sample(500, DT, 0.0, |t| -2e-3 * ricker(t, f, tc));
            let tr = Trace::new(&x, DT, 0.0).unwrap();
            let params = RayleighPeakParams {
                polarity: Polarity::Negative,
                noise_floor: 0.0,
            };
            let p = pick_rayleigh_peak(tr, TimeWindow::new(1.0, 3.5).unwrap(), &params).unwrap();
            let t = p.time_us.unwrap();
            assert!(
                (t - tc).abs() <= bias_bound * 1.1,
                "j {j}: err {:e}",
                t - tc
            );
            assert!(p.amplitude < -1.999e-3 && p.amplitude > -2.001e-3);
            // Ricker side lobes have the other sign, so no competing negative peak.
            assert!((p.quality - 1.0).abs() < 1e-12, "q {}", p.quality);
            picks.push(t);
        }
        let d2_bound = 12.0 * ratio * (delta / DT).powi(2) * DT;
        for w in picks.windows(3) {
            let d2 = (w[2] - 2.0 * w[1] + w[0]).abs();
            assert!(d2 <= d2_bound * 1.1, "2nd diff {d2:e} > {d2_bound:e}");
        }
    }

    #[test]
    fn rayleigh_quality_sees_competing_peak() {
        // Two positive pulses, the second at 60% of the first: quality 0.4.
        let x = sample(500, DT, 0.0, |t| {
            ricker(t, 2.0, 1.5) + 0.6 * ricker(t, 2.0, 3.0)
        });
        let tr = Trace::new(&x, DT, 0.0).unwrap();
        let p = pick_rayleigh_peak(
            tr,
            TimeWindow::new(0.5, 4.5).unwrap(),
            &RayleighPeakParams {
                polarity: Polarity::Positive,
                noise_floor: 0.0,
            },
        )
        .unwrap();
        assert!((p.time_us.unwrap() - 1.5).abs() < 1e-3);
        assert!((p.quality - 0.4).abs() < 1e-3, "{}", p.quality);
        // A window that cuts the big pulse on its rising edge: peak on the edge.
        let p = pick_rayleigh_peak(
            tr,
            TimeWindow::new(0.5, 1.45).unwrap(),
            &RayleighPeakParams::default(),
        )
        .unwrap();
        assert_eq!(p.status, PickStatus::OutOfWindow);
        assert_eq!(p.time_us, None);
    }

    #[test]
    fn empty_and_silent_traces_give_status_not_numbers() {
        let zeros = vec![0.0; 300];
        let tr = Trace::new(&zeros, DT, 0.0).unwrap();
        let w = TimeWindow::new(0.5, 2.5).unwrap();
        for m in [
            FirstBreakMethod::default(),
            FirstBreakMethod::Aic(AicParams::default()),
        ] {
            let p = pick_first_break(tr, w, &m).unwrap();
            assert_eq!(p.status, PickStatus::NoArrival);
            assert_eq!(p.time_us, None);
        }
        let r = pick_rayleigh_peak(tr, w, &RayleighPeakParams::default()).unwrap();
        assert_eq!(r.status, PickStatus::NoArrival);
        // Below an absolute noise floor: no arrival.
        let weak = sample(300, DT, 0.0, |t| 1e-9 * hann(t, 1.0, 0.5));
        let tr = Trace::new(&weak, DT, 0.0).unwrap();
        let m = FirstBreakMethod::Threshold(ThresholdParams {
            fraction: 0.05,
            noise_floor: 1e-8,
        });
        assert_eq!(
            pick_first_break(tr, w, &m).unwrap().status,
            PickStatus::NoArrival
        );
        // Window beyond the trace end, and a window starting inside the pulse.
        let late = TimeWindow::new(5.0, 6.0).unwrap();
        assert_eq!(
            pick_first_break(tr, late, &FirstBreakMethod::default())
                .unwrap()
                .status,
            PickStatus::OutOfWindow
        );
        let x = sample(300, DT, 0.0, |t| hann(t, 1.0, 0.5));
        let tr = Trace::new(&x, DT, 0.0).unwrap();
        let inside = TimeWindow::new(1.2, 2.5).unwrap();
        assert_eq!(
            pick_first_break(tr, inside, &FirstBreakMethod::default())
                .unwrap()
                .status,
            PickStatus::OutOfWindow
        );
        // Invalid parameters are errors naming the parameter.
        let bad = FirstBreakMethod::Threshold(ThresholdParams {
            fraction: 1.5,
            noise_floor: 0.0,
        });
        let e = pick_first_break(tr, w, &bad).unwrap_err();
        assert!(e.to_string().contains("threshold fraction"), "{e}");
        let bad_w = TimeWindow {
            start_us: 2.0,
            end_us: 1.0,
        };
        assert!(pick_first_break(tr, bad_w, &FirstBreakMethod::default()).is_err());
    }

    #[test]
    fn aic_finds_noisy_onset() {
        // Hann onset at 1.2 µs (width 0.5 µs, amplitude 1) in Gaussian noise of
        // σ = 0.02 (SNR 50 in amplitude). The pulse rises quadratically: it
        // reaches 1σ 2.3 samples and 10σ 7.4 samples after its start
        // (τ = (W/π) asin √(kσ)). AIC locates the variance change, so over 50
        // seeds the pick must fall after onset − 1 sample and before the 10σ
        // point (a 100:1 variance contrast cannot be missed). Observed: 2.4–5.1
        // samples late.
        let tau_10 = 0.5 / std::f64::consts::PI * (10.0f64 * 0.02).sqrt().asin();
        let mut rng = SplitMix64::new(3);
        for _ in 0..50 {
            let x: Vec<f64> = sample(400, DT, 0.0, |t| hann(t, 1.2, 0.5))
                .into_iter()
                .map(|v| v + 0.02 * rng.normal())
                .collect();
            let tr = Trace::new(&x, DT, 0.0).unwrap();
            let p = pick_first_break(
                tr,
                TimeWindow::new(0.5, 1.45).unwrap(),
                &FirstBreakMethod::Aic(AicParams::default()),
            )
            .unwrap();
            assert_eq!(p.status, PickStatus::Picked);
            let err = p.time_us.unwrap() - 1.2;
            assert!(err > -DT && err < tau_10, "AIC error {err}");
            // Quality 1 − rms/peak ≈ 1 − σ/1: the rms of ≥ 17 noise samples has a
            // relative spread ≤ 1/√34 = 0.17 and the peak is 1 + O(σ), so
            // |q − 0.98| < 3.5·0.17·σ ≈ 0.012.
            assert!((p.quality - 0.98).abs() < 0.012, "quality {}", p.quality);
        }
    }

    #[test]
    fn aic_on_noise_free_onset_is_within_a_sample() {
        // On an exactly-zero pre-event segment the AIC minimum sits at the
        // first non-zero sample; the pick is within one sample of the onset.
        let delta = 3.0 * DT / 50.0;
        for j in 0..51 {
            let t_on = 1.0 + j as f64 * delta;
            let x = sample(400, DT, 0.0, |t| hann(t, t_on, 0.5));
            let tr = Trace::new(&x, DT, 0.0).unwrap();
            let p = pick_first_break(
                tr,
                TimeWindow::new(0.5, 1.3).unwrap(),
                &FirstBreakMethod::Aic(AicParams::default()),
            )
            .unwrap();
            let err = p.time_us.unwrap() - t_on;
            assert!(err.abs() < DT, "j {j}: err {err}");
        }
    }

    #[test]
    fn s_onset_on_transverse_component_of_buried_receiver() {
        // Source at the origin, receiver at (6, −8) mm (10 mm). A P pulse
        // polarised along the ray arrives at t_P = 1.0 µs and an S pulse
        // polarised across it at t_S = 1.6 µs, with the same amplitude. After
        // rotation the transverse component holds only S, so the S onset is the
        // threshold crossing t_S + τc (to the κh²/8 interpolation bound); the
        // unrotated u_y would put the "S" pick on the P arrival.
        let (tp, ts, width) = (1.0, 1.6, 0.5);
        let (rx, ry) = (0.6, -0.8);
        let (txx, tyy) = (-ry, rx);
        let p_sig = |t: f64| hann(t, tp, width);
        let s_sig = |t: f64| hann(t, ts, width);
        let ux = sample(500, DT, 0.0, |t| p_sig(t) * rx + s_sig(t) * txx);
        let uy = sample(500, DT, 0.0, |t| p_sig(t) * ry + s_sig(t) * tyy);
        let pol = rotate_to_ray(&ux, &uy, [0.0, 0.0], [6.0, -8.0]).unwrap();
        let w = TimeWindow::new(0.5, 3.0).unwrap();
        let radial = Trace::new(&pol.radial, DT, 0.0).unwrap();
        let p = pick_first_break(radial, w, &FirstBreakMethod::default()).unwrap();
        let tau_c = width / std::f64::consts::PI * 0.05f64.sqrt().asin();
        let bound = hann_kappa(tau_c, width, DT) * DT * DT / 8.0 * 1.05;
        assert!((p.time_us.unwrap() - (tp + tau_c)).abs() <= bound);
        let transverse = Trace::new(&pol.transverse, DT, 0.0).unwrap();
        let s = pick_s_onset(transverse, w, &p, &SOnsetParams::default()).unwrap();
        assert!(
            (s.time_us.unwrap() - (ts + tau_c)).abs() <= bound,
            "{:?}",
            s
        );
        let uy_tr = Trace::new(&uy, DT, 0.0).unwrap();
        let wrong = pick_s_onset(
            uy_tr,
            w,
            &Pick::none(PickStatus::NoArrival, 0.0),
            &SOnsetParams::default(),
        )
        .unwrap();
        assert!((wrong.time_us.unwrap() - (tp + tau_c)).abs() < 0.05);
        // The P gate: searching from t_P + 0.7 µs starts past the S onset
        // while S is above threshold, which is reported, not mis-picked.
        let gated = SOnsetParams {
            min_delay_after_p_us: 0.7,
            ..SOnsetParams::default()
        };
        let s2 = pick_s_onset(transverse, w, &p, &gated).unwrap();
        assert_eq!(s2.status, PickStatus::OutOfWindow);
        assert!(rotate_to_ray(&ux, &uy[..10], [0.0, 0.0], [1.0, 0.0]).is_err());
        assert!(rotate_to_ray(&ux, &uy, [1.0, 1.0], [1.0, 1.0]).is_err());
    }

    #[test]
    fn params_deserialize_with_defaults_and_reject_unknown_keys() {
        let m: FirstBreakMethod =
            toml::from_str("method = \"threshold\"\nfraction = 0.1\n").unwrap();
        assert_eq!(
            m,
            FirstBreakMethod::Threshold(ThresholdParams {
                fraction: 0.1,
                noise_floor: 0.0
            })
        );
        let m: FirstBreakMethod = toml::from_str("method = \"aic\"\n").unwrap();
        assert_eq!(m, FirstBreakMethod::Aic(AicParams::default()));
        let e = toml::from_str::<FirstBreakMethod>("method = \"threshold\"\nfractoin = 0.1\n")
            .unwrap_err();
        assert!(e.to_string().contains("fractoin"), "{e}");
        assert!(toml::from_str::<FirstBreakMethod>("method = \"sta_lta\"\n").is_err());
        let s: SOnsetParams = toml::from_str("min_delay_after_p_us = 0.3\n").unwrap();
        assert_eq!(s.fraction, 0.05);
        assert!(toml::from_str::<RayleighPeakParams>("polarity = \"up\"\n").is_err());
        let r: RayleighPeakParams = toml::from_str("polarity = \"negative\"\n").unwrap();
        assert_eq!(r.polarity, Polarity::Negative);
    }
}
