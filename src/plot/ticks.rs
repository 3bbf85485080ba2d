//! Tick positions and labels.
//!
//! Axes are drawn in "plot space" t: t = x on a linear axis and t = log10(x) on a log10 axis.
//! Linear ticks are multiples of a "nice" step {1, 2, 5}·10^k chosen so that about `target`
//! ticks fall in the range. Log ticks are whole decades (labelled 10ⁿ) when at least two fall
//! in the range, otherwise the 1–2–5 (or 1…9) multiples of each decade, and for ranges
//! narrower than that the linear ticks of the data values. Labels use U+2212 for minus and
//! `m×10ⁿ` when the magnitudes are ≥ 10⁵ or < 10⁻³.

/// Ticks of one axis in plot space, with their labels and the minor (grid-only) positions.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Ticks {
    pub major: Vec<f64>,
    pub labels: Vec<String>,
    pub minor: Vec<f64>,
}

/// Upper bound on the number of ticks generated for any range (guards degenerate input).
const MAX_TICKS: usize = 60;

/// The nice step {1, 2, 5}·10^k nearest above `span / target`.
fn nice_step(span: f64, target: usize) -> f64 {
    let raw = span / target.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let norm = raw / mag;
    // Slack: 2e-6 / 2 must give the step 1e-6, not 2e-6, despite log10 rounding.
    let slack = 1.0 + 1e-9;
    let m = if norm <= slack {
        1.0
    } else if norm <= 2.0 * slack {
        2.0
    } else if norm <= 5.0 * slack {
        5.0
    } else {
        10.0
    };
    m * mag
}

/// Multiples of a nice step inside [lo, hi] (lo < hi, both finite).
fn linear_values(lo: f64, hi: f64, target: usize) -> (Vec<f64>, f64) {
    let step = nice_step(hi - lo, target);
    if !(step.is_finite() && step > 0.0) {
        return (vec![lo, hi], hi - lo);
    }
    // A relative slack so that ticks exactly at the ends survive rounding.
    let eps = step * 1e-9;
    let k0 = ((lo - eps) / step).ceil();
    let k1 = ((hi + eps) / step).floor();
    let mut out = Vec::new();
    let mut k = k0;
    while k <= k1 && out.len() < MAX_TICKS {
        let v = k * step;
        // Products like 3 × 0.1 carry representation error; snap exact zero.
        out.push(if v.abs() < step * 1e-9 { 0.0 } else { v });
        k += 1.0;
    }
    (out, step)
}

/// Unicode superscript of an integer exponent.
fn superscript(n: i32) -> String {
    n.to_string()
        .chars()
        .map(|c| match c {
            '-' => '⁻',
            '0' => '⁰',
            '1' => '¹',
            '2' => '²',
            '3' => '³',
            '4' => '⁴',
            '5' => '⁵',
            '6' => '⁶',
            '7' => '⁷',
            '8' => '⁸',
            _ => '⁹',
        })
        .collect()
}

/// Replace an ASCII hyphen-minus by the typographic minus sign.
fn minus(s: String) -> String {
    s.replace('-', "−")
}

/// Floor of log10 with a little slack for values like 0.001 that are not exact in binary.
fn floor_log10(v: f64) -> i32 {
    (v.abs().log10() + 1e-9).floor() as i32
}

/// Labels for linear tick values with a common step: fixed decimals, or m×10ⁿ with a common
/// exponent when the largest magnitude is ≥ 10⁵ or < 10⁻³.
pub(crate) fn linear_labels(values: &[f64], step: f64) -> Vec<String> {
    let vmax = values.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    if vmax == 0.0 || !step.is_finite() || step <= 0.0 {
        return values.iter().map(|v| minus(format!("{v}"))).collect();
    }
    let e = floor_log10(vmax);
    let se = floor_log10(step);
    if !(-3..5).contains(&e) {
        let scale = 10f64.powi(e);
        let digits = (e - se).clamp(0, 10) as usize;
        values
            .iter()
            .map(|v| {
                if *v == 0.0 {
                    "0".to_string()
                } else {
                    minus(format!("{:.*}×10{}", digits, v / scale, superscript(e)))
                }
            })
            .collect()
    } else {
        let digits = (-se).clamp(0, 10) as usize;
        values
            .iter()
            .map(|v| {
                let s = format!("{:.*}", digits, v);
                // "-0.0" from rounding a tiny negative: print as zero.
                if s.trim_start_matches('-')
                    .chars()
                    .all(|c| c == '0' || c == '.')
                {
                    "0".to_string()
                } else {
                    minus(s)
                }
            })
            .collect()
    }
}

/// Ticks of a linear axis over [lo, hi] (lo < hi, finite).
pub(crate) fn linear_ticks(lo: f64, hi: f64, target: usize) -> Ticks {
    let (mut major, mut step) = linear_values(lo, hi, target);
    // At least two labelled ticks: refine the step while fewer fall inside.
    let mut t = target.max(1);
    while major.len() < 2 && t < 64 {
        t *= 2;
        (major, step) = linear_values(lo, hi, t);
    }
    let labels = linear_labels(&major, step);
    // Minor grid halfway between major ticks.
    let minor = major
        .windows(2)
        .map(|w| 0.5 * (w[0] + w[1]))
        .filter(|v| *v >= lo && *v <= hi)
        .collect();
    Ticks {
        major,
        labels,
        minor,
    }
}

/// Label of the value m·10^d (m integer 1..9).
fn decade_multiple_label(m: u32, d: i32) -> String {
    if (-3..=4).contains(&d) {
        let decimals = (-d).max(0) as usize;
        format!("{:.*}", decimals, m as f64 * 10f64.powi(d))
    } else if m == 1 {
        format!("10{}", superscript(d))
    } else {
        format!("{m}×10{}", superscript(d))
    }
}

/// Plot-space positions and labels of m·10^d (m from `mults`) inside [a, b].
fn multiples(a: f64, b: f64, mults: &[u32]) -> (Vec<f64>, Vec<String>) {
    let eps = 1e-9;
    let mut major = Vec::new();
    let mut labels = Vec::new();
    let mut d = a.floor();
    while d <= b.ceil() && major.len() < MAX_TICKS {
        for &m in mults {
            let t = d + (m as f64).log10();
            if t >= a - eps && t <= b + eps {
                major.push(t);
                labels.push(decade_multiple_label(m, d as i32));
            }
        }
        d += 1.0;
    }
    (major, labels)
}

/// Ticks of a log10 axis over plot-space [a, b] = [log10 lo, log10 hi] (a < b, finite).
pub(crate) fn log_ticks(a: f64, b: f64, target: usize) -> Ticks {
    let eps = 1e-9;
    let d0 = (a - eps).ceil();
    let d1 = (b + eps).floor();
    let decades = if d1 >= d0 { (d1 - d0) as usize + 1 } else { 0 };
    if decades >= 3 {
        let stride = decades.div_ceil(target.max(2)).max(1);
        let mut major = Vec::new();
        let mut labels = Vec::new();
        let mut d = d0;
        let mut i = 0usize;
        while d <= d1 && major.len() < MAX_TICKS {
            if i % stride == 0 {
                major.push(d);
                labels.push(format!("10{}", superscript(d as i32)));
            }
            d += 1.0;
            i += 1;
        }
        let minor = if b - a <= 12.0 {
            multiples(a, b, &[2, 3, 4, 5, 6, 7, 8, 9]).0
        } else {
            Vec::new()
        };
        return Ticks {
            major,
            labels,
            minor,
        };
    }
    // Fewer than three decades: labelled 1–2–5 multiples (others as minor), else all 1…9.
    let (major, labels) = multiples(a, b, &[1, 2, 5]);
    if major.len() >= 3 {
        return Ticks {
            major,
            labels,
            minor: multiples(a, b, &[3, 4, 6, 7, 8, 9]).0,
        };
    }
    let (major, labels) = multiples(a, b, &[1, 2, 3, 4, 5, 6, 7, 8, 9]);
    if major.len() >= 3 {
        return Ticks {
            major,
            labels,
            minor: Vec::new(),
        };
    }
    // Narrower than a factor of about 1.5: linear ticks of the data values, placed at log10.
    let (lo, hi) = (10f64.powf(a), 10f64.powf(b));
    let (vals, step) = linear_values(lo, hi, target);
    let vals: Vec<f64> = vals.into_iter().filter(|v| *v > 0.0).collect();
    let labels = linear_labels(&vals, step);
    Ticks {
        major: vals.iter().map(|v| v.log10()).collect(),
        labels,
        minor: Vec::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_ticks_are_nice_multiples() {
        // Span 10 with target 5 → raw step 2 → step 2; ticks 0, 2, …, 10 exactly.
        let t = linear_ticks(0.0, 10.0, 5);
        assert_eq!(t.major, vec![0.0, 2.0, 4.0, 6.0, 8.0, 10.0]);
        assert_eq!(t.labels, vec!["0", "2", "4", "6", "8", "10"]);
        // Span 0.7 with target 6 → raw 0.1167 → step 0.2; 0.2·k snapped.
        let t = linear_ticks(-0.33, 0.37, 6);
        assert_eq!(t.labels, vec!["−0.2", "0", "0.2"]);
        assert_eq!(t.major[1], 0.0);
    }

    #[test]
    fn at_least_two_ticks_and_exact_unit_steps() {
        // ±1e-6 with target 2: raw step 1e-6 exactly → ticks −1e-6, 0, 1e-6 (not just 0).
        let t = linear_ticks(-1e-6, 1e-6, 2);
        assert_eq!(t.major.len(), 3);
        // [0.3, 0.7] with target 1: step 0.5 leaves only 0.5 → refined to 0.4, 0.6.
        let t = linear_ticks(0.3, 0.7, 1);
        assert_eq!(t.labels, vec!["0.4", "0.6"]);
    }

    #[test]
    fn small_values_use_a_common_exponent() {
        // Displacements of order 1e-6 mm: step 5e-7 → labels m×10⁻⁶ with one decimal.
        let t = linear_ticks(-1.2e-6, 1.3e-6, 5);
        assert_eq!(
            t.labels,
            vec!["−1.0×10⁻⁶", "−0.5×10⁻⁶", "0", "0.5×10⁻⁶", "1.0×10⁻⁶"]
        );
        let t = linear_ticks(0.0, 3.0e5, 3);
        assert_eq!(t.labels, vec!["0", "1×10⁵", "2×10⁵", "3×10⁵"]);
    }

    #[test]
    fn log_ticks_decades_and_minor() {
        // 10^-2 … 10^2: five decades labelled with superscripts, minor ticks at 2..9 × 10^d.
        let t = log_ticks(-2.0, 2.0, 8);
        assert_eq!(t.major, vec![-2.0, -1.0, 0.0, 1.0, 2.0]);
        assert_eq!(t.labels, vec!["10⁻²", "10⁻¹", "10⁰", "10¹", "10²"]);
        assert_eq!(t.minor.len(), 4 * 8);
        assert!((t.minor[0] - (-2.0 + 2f64.log10())).abs() < 1e-15);
    }

    #[test]
    fn log_ticks_two_decades_use_one_two_five() {
        // 1 … 20: decades 10⁰ and 10¹ only, so the 1–2–5 multiples are labelled.
        let t = log_ticks(0.0, 20f64.log10(), 6);
        assert_eq!(t.labels, vec!["1", "2", "5", "10", "20"]);
        assert!((t.major[2] - 5f64.log10()).abs() < 1e-15);
        assert_eq!(t.minor.len(), 6);
    }

    #[test]
    fn log_ticks_many_decades_are_thinned() {
        // 21 decades with target 5 → stride ceil(21/5) = 5 → 10^-10, 10^-5, 10^0, 10^5, 10^10.
        let t = log_ticks(-10.0, 10.0, 5);
        assert_eq!(t.major, vec![-10.0, -5.0, 0.0, 5.0, 10.0]);
        assert!(t.minor.is_empty());
    }

    #[test]
    fn narrow_log_ranges() {
        // 0.15 … 0.9: one decade boundary inside → 0.2, 0.5 are 1–2–5 multiples (2 ticks, too
        // few) → 1…9 multiples 0.2 … 0.9 (8 ticks).
        let t = log_ticks(0.15f64.log10(), 0.9f64.log10(), 6);
        assert_eq!(
            t.labels,
            vec!["0.2", "0.3", "0.4", "0.5", "0.6", "0.7", "0.8", "0.9"]
        );
        // 1.0 … 1.2: linear ticks of the values, placed at their log10.
        let t = log_ticks(0.0, 1.2f64.log10(), 4);
        assert_eq!(t.labels, vec!["1.00", "1.05", "1.10", "1.15", "1.20"]);
        assert!((t.major[2] - 1.1f64.log10()).abs() < 1e-15);
    }
}
