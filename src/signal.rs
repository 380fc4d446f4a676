//! Measured signals: resampling onto a uniform grid, the zero-phase
//! first-order Butterworth low-pass the paper used (10 Hz) before
//! differentiating marker positions, and central differences.

/// Linear interpolation of (t, y) at uniform times from t₀ every `dt` s.
pub fn resample(t: &[f64], y: &[f64], dt: f64) -> (Vec<f64>, Vec<f64>) {
    if t.len() < 2 || dt.is_nan() || dt <= 0.0 {
        return (t.to_vec(), y.to_vec());
    }
    let n = ((t[t.len() - 1] - t[0]) / dt + 1e-9).floor() as usize + 1;
    let times: Vec<f64> = (0..n).map(|k| t[0] + dt * k as f64).collect();
    let values = times
        .iter()
        .map(|x| {
            let i = t.partition_point(|v| v <= x).clamp(1, t.len() - 1);
            let w = (x - t[i - 1]) / (t[i] - t[i - 1]);
            y[i - 1] + w * (y[i] - y[i - 1])
        })
        .collect();
    (times, values)
}

/// First-order Butterworth low-pass by the bilinear transform (prewarped):
/// y[n] = b (x[n] + x[n−1]) − a y[n−1]. Returns (b, a).
fn butterworth1(cutoff_hz: f64, sample_hz: f64) -> (f64, f64) {
    let k = (std::f64::consts::PI * cutoff_hz / sample_hz).tan();
    (k / (1.0 + k), (k - 1.0) / (1.0 + k))
}

fn one_pass(x: &[f64], b: f64, a: f64) -> Vec<f64> {
    let mut y = Vec::with_capacity(x.len());
    let (mut x_prev, mut y_prev) = (x[0], x[0]);
    for &v in x {
        let out = b * (v + x_prev) - a * y_prev;
        y.push(out);
        x_prev = v;
        y_prev = out;
    }
    y
}

/// Zero-phase filtering: forward then backward (the response is squared, the
/// phase cancels), started at the end values so the ends do not ring.
pub fn filtfilt_lowpass(x: &[f64], cutoff_hz: f64, sample_hz: f64) -> Vec<f64> {
    if x.is_empty() {
        return Vec::new();
    }
    let (b, a) = butterworth1(cutoff_hz, sample_hz);
    let forward = one_pass(x, b, a);
    let mut reversed: Vec<f64> = forward.into_iter().rev().collect();
    reversed = one_pass(&reversed, b, a);
    reversed.reverse();
    reversed
}

/// Central differences (one-sided at the ends) of uniformly sampled y.
pub fn differentiate(y: &[f64], dt: f64) -> Vec<f64> {
    let n = y.len();
    (0..n)
        .map(|i| {
            let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
            if b > a {
                (y[b] - y[a]) / (dt * (b - a) as f64)
            } else {
                0.0
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn filter_passes_slow_signals_and_removes_fast_ones_without_lag() {
        let fs = 120.0;
        let t: Vec<f64> = (0..1200).map(|k| k as f64 / fs).collect();
        let slow: Vec<f64> = t
            .iter()
            .map(|t| (std::f64::consts::TAU * 0.5 * t).sin())
            .collect();
        let fast: Vec<f64> = t
            .iter()
            .map(|t| 0.3 * (std::f64::consts::TAU * 40.0 * t).sin())
            .collect();
        let mixed: Vec<f64> = slow.iter().zip(&fast).map(|(a, b)| a + b).collect();
        let out = filtfilt_lowpass(&mixed, 10.0, fs);
        let err = (100..1100)
            .map(|i| (out[i] - slow[i]).abs())
            .fold(0.0, f64::max);
        assert!(err < 0.03, "zero-phase low-pass error {err}");
    }

    #[test]
    fn derivative_of_a_line_is_its_slope() {
        let y: Vec<f64> = (0..10).map(|k| 2.0 + 0.5 * k as f64 * 0.1).collect();
        assert!(differentiate(&y, 0.1)
            .iter()
            .all(|d| (d - 0.5).abs() < 1e-12));
    }
}
