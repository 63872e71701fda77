//! Reading numbers off a history.

/// Mean period (s) of an oscillating signal from its upward zero crossings
/// (linearly interpolated), or `None` with fewer than two crossings.
///
/// A crossing counts only after the signal has been below `-0.2` times its
/// largest magnitude since the last one, so noise riding on the signal near
/// zero does not add crossings. `start_is_crossing` counts `t = times[0]` as
/// an upward crossing, for a signal that starts at zero and rises (a plate
/// released with a velocity).
pub fn period_from_crossings(
    times: &[f64],
    values: &[f64],
    start_is_crossing: bool,
) -> Option<f64> {
    let n = times.len().min(values.len());
    let amplitude = values[..n].iter().fold(0.0_f64, |a, v| a.max(v.abs()));
    let low = -0.2 * amplitude;
    let mut ups = Vec::new();
    if start_is_crossing {
        ups.push(*times.first()?);
    }
    let mut armed = false;
    for k in 1..n {
        let (a, b) = (values[k - 1], values[k]);
        if b < low {
            armed = true;
        }
        if armed && a < 0.0 && b >= 0.0 {
            let t = times[k - 1] + (times[k] - times[k - 1]) * (-a / (b - a));
            ups.push(t);
            armed = false;
        }
    }
    if ups.len() < 2 {
        return None;
    }
    Some((ups[ups.len() - 1] - ups[0]) / (ups.len() - 1) as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn period_of_a_sine() {
        let t: Vec<f64> = (0..5000).map(|k| k as f64 * 1e-3).collect();
        let y: Vec<f64> = t
            .iter()
            .map(|t| (std::f64::consts::TAU * t / 0.77).sin())
            .collect();
        let p = period_from_crossings(&t, &y, true).unwrap();
        assert!((p - 0.77).abs() < 1e-5, "{p}");
        assert!(period_from_crossings(&t[..100], &y[..100], false).is_none());
    }
}
