//! Normalised amplitude spectra of every receiver's trace, as in the paper's Figs. 4b and 5b.
//!
//! Each trace is zero-padded to the next power of two and transformed with one planned FFT
//! ([`Spectrum`], planned once, buffers reused for all receivers). The one-sided amplitude
//! |X_k|·dt at f_k = k/(N dt) (MHz) is divided by its own maximum, so every receiver's
//! spectrum peaks at 1 (a zero trace stays zero). Conventions: [`crate::signal::spectrum`].

use serde::Serialize;

use super::AnalysisError;
use crate::signal::{AmplitudeSpectrum, Padding, Spectrum, Trace};
use crate::sim::run::Traces;

/// Which recorded component to transform.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Component {
    /// Horizontal displacement u_x (mm).
    Ux,
    /// Vertical displacement u_y (mm).
    Uy,
    /// Rotation θ (rad).
    Theta,
}

impl Component {
    fn index(self) -> usize {
        match self {
            Component::Ux => 0,
            Component::Uy => 1,
            Component::Theta => 2,
        }
    }

    /// Short name used in column headers.
    pub fn name(self) -> &'static str {
        match self {
            Component::Ux => "ux",
            Component::Uy => "uy",
            Component::Theta => "theta",
        }
    }
}

/// The spectra of all receivers on one frequency grid.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReceiverSpectra {
    pub component: Component,
    /// Frequencies f_k (MHz), k = 0 … N/2.
    pub freq_mhz: Vec<f64>,
    /// Receiver ids, in trace order.
    pub ids: Vec<String>,
    /// Per receiver, |X_k|·dt divided by its maximum (dimensionless, max 1).
    pub amplitude: Vec<Vec<f64>>,
    /// Per receiver, the maximum of |X_k|·dt before normalisation (mm·µs or rad·µs).
    pub raw_peak: Vec<f64>,
    /// FFT length N after padding.
    pub fft_len: usize,
}

/// Normalised amplitude spectra of `component` for every receiver of `traces`.
pub fn receiver_spectra(
    traces: &Traces,
    component: Component,
) -> Result<ReceiverSpectra, AnalysisError> {
    if traces.times.len() < 2 {
        return Err(AnalysisError::TooFewSamples(traces.times.len()));
    }
    let dt = traces.dt();
    let t0 = traces.times.first().copied().unwrap_or(0.0);
    let mut planner = Spectrum::new();
    let mut buf = AmplitudeSpectrum::default();
    let mut out = ReceiverSpectra {
        component,
        freq_mhz: Vec::new(),
        ids: Vec::with_capacity(traces.receivers.len()),
        amplitude: Vec::with_capacity(traces.receivers.len()),
        raw_peak: Vec::with_capacity(traces.receivers.len()),
        fft_len: 0,
    };
    let mut samples = Vec::with_capacity(traces.times.len());
    for (r, rec) in traces.receivers.iter().enumerate() {
        samples.clear();
        samples.extend(traces.component(r, component.index()));
        let tr = Trace::new(&samples, dt, t0)?;
        planner.amplitude(tr, Padding::NextPowerOfTwo, &mut buf)?;
        if out.freq_mhz.is_empty() {
            out.freq_mhz = buf.freq_mhz.clone();
            out.fft_len = buf.fft_len;
        }
        out.ids.push(rec.id.clone());
        out.amplitude.push(buf.amplitude.clone());
        out.raw_peak.push(buf.raw_peak);
    }
    Ok(out)
}
