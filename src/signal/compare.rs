//! Two traces sampled at the same times, compared: the normalised L2 difference over a time
//! window and the onset time of a level (the LSM-against-FEM numbers of Figs. 13–14). Their
//! delay is [`super::xcorr::windowed_delay`].

/// Normalised L2 difference ‖a − b‖/‖b‖ over the samples with t in [t0, t1].
pub fn normalised_l2(times: &[f64], a: &[f64], b: &[f64], t0: f64, t1: f64) -> f64 {
    let (mut num, mut den) = (0.0, 0.0);
    for ((t, x), y) in times.iter().zip(a).zip(b) {
        if *t >= t0 && *t <= t1 {
            num += (x - y) * (x - y);
            den += y * y;
        }
    }
    if den > 0.0 {
        (num / den).sqrt()
    } else {
        f64::NAN
    }
}

/// First time (µs) at which |u| reaches `level`, linearly interpolated between samples.
pub fn onset_time(times: &[f64], u: &[f64], level: f64) -> Option<f64> {
    let k = u.iter().position(|v| v.abs() >= level)?;
    if k == 0 {
        return times.first().copied();
    }
    let (a, b) = (u[k - 1].abs(), u[k].abs());
    let w = if b > a { (level - a) / (b - a) } else { 1.0 };
    Some(times[k - 1] + w * (times[k] - times[k - 1]))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::signal::xcorr::windowed_delay;

    #[test]
    fn delay_l2_and_onset_of_a_shifted_pulse() {
        let t: Vec<f64> = (0..1000).map(|k| k as f64 * 0.01).collect();
        let pulse =
            |t0: f64| -> Vec<f64> { t.iter().map(|x| (-(x - t0).powi(2) / 0.02).exp()).collect() };
        let (a, b) = (pulse(3.0), pulse(3.237));
        let d = windowed_delay(&t, &a, &b, 0.0, 9.99, 1.0).unwrap();
        assert!((d - 0.237).abs() < 2e-3, "{d}");
        assert!((normalised_l2(&t, &a, &a, 0.0, 10.0)).abs() < 1e-15);
        let o = onset_time(&t, &a, 0.5).unwrap();
        assert!((o - (3.0 - (0.02 * 2f64.ln()).sqrt())).abs() < 2e-3, "{o}");
    }
}
