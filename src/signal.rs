//! Measured signals: resampling onto a uniform grid, the zero-phase
//! first-order Butterworth low-pass the paper used (10 Hz) before
//! differentiating marker positions, the zero-phase fourth-order
//! Butterworth gait labs apply to force plates, and central differences.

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

/// One second-order section, y = (b₀ + b₁z⁻¹ + b₂z⁻²)/(1 + a₁z⁻¹ + a₂z⁻²),
/// run in transposed direct form II.
#[derive(Debug, Clone, Copy)]
struct Biquad {
    b: [f64; 3],
    a: [f64; 2],
}

impl Biquad {
    /// A Butterworth pair of poles with quality `q` at the prewarped cutoff
    /// `k` = tan(π f_c / f_s) (bilinear transform; unit gain at 0 Hz).
    fn lowpass(k: f64, q: f64) -> Biquad {
        let norm = 1.0 / (1.0 + k / q + k * k);
        let b0 = k * k * norm;
        Biquad {
            b: [b0, 2.0 * b0, b0],
            a: [2.0 * (k * k - 1.0) * norm, (1.0 - k / q + k * k) * norm],
        }
    }

    /// Filter `x` in place, started in the steady state of its first value
    /// (so a signal that starts away from zero does not ring).
    fn run(&self, x: &mut [f64]) {
        let Some(&x0) = x.first() else { return };
        let [b0, b1, b2] = self.b;
        let [a1, a2] = self.a;
        let (mut z1, mut z2) = ((1.0 - b0) * x0, (b2 - a2) * x0);
        for v in x.iter_mut() {
            let input = *v;
            let out = b0 * input + z1;
            z1 = b1 * input - a1 * out + z2;
            z2 = b2 * input - a2 * out;
            *v = out;
        }
    }
}

/// Zero-phase fourth-order Butterworth low-pass, as gait labs filter force
/// plates (SciPy's `filtfilt(*butter(4, f_c, fs=f_s), x)`): two
/// second-order sections (pole quality 1/(2 cos π/8) and 1/(2 cos 3π/8)),
/// run forward and then backward, so the phase cancels and the gain is
/// 1/(1 + (Ω/Ω_c)⁸) with Ω = tan(π f/f_s): ½ at the cutoff. The ends are
/// padded with the signal's odd reflection (15 samples, SciPy's default)
/// so the filter starts settled. `cutoff_hz` below the Nyquist rate.
pub fn butterworth4_filtfilt(x: &[f64], cutoff_hz: f64, sample_hz: f64) -> Vec<f64> {
    let n = x.len();
    if n < 2 {
        return x.to_vec();
    }
    let k = (std::f64::consts::PI * cutoff_hz / sample_hz).tan();
    let sections = [
        Biquad::lowpass(k, 1.0 / (2.0 * (std::f64::consts::PI / 8.0).cos())),
        Biquad::lowpass(k, 1.0 / (2.0 * (3.0 * std::f64::consts::PI / 8.0).cos())),
    ];
    let pad = 15.min(n - 1);
    let mut padded = Vec::with_capacity(n + 2 * pad);
    padded.extend((1..=pad).rev().map(|i| 2.0 * x[0] - x[i]));
    padded.extend_from_slice(x);
    padded.extend((1..=pad).map(|i| 2.0 * x[n - 1] - x[n - 1 - i]));
    for s in &sections {
        s.run(&mut padded);
    }
    padded.reverse();
    for s in &sections {
        s.run(&mut padded);
    }
    padded.reverse();
    padded[pad..pad + n].to_vec()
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

    #[test]
    fn fourth_order_butterworth_gain_is_its_closed_form_and_phase_zero() {
        // Forward and back: gain 1/(1 + (Ω/Ω_c)⁸), Ω = tan(πf/f_s); no lag.
        let (fs, fc) = (1000.0, 30.0);
        let gain = |f: f64| {
            let r = (std::f64::consts::PI * f / fs).tan() / (std::f64::consts::PI * fc / fs).tan();
            1.0 / (1.0 + r.powi(8))
        };
        for f in [5.0, 15.0, 30.0, 45.0] {
            let x: Vec<f64> = (0..4000)
                .map(|k| 300.0 + (std::f64::consts::TAU * f * k as f64 / fs).sin())
                .collect();
            let y = butterworth4_filtfilt(&x, fc, fs);
            // Amplitude and phase from the projection on sin and cos, away from the ends.
            let (mut s, mut c) = (0.0, 0.0);
            let range = 1000..3000;
            for k in range.clone() {
                let w = std::f64::consts::TAU * f * k as f64 / fs;
                s += (y[k] - 300.0) * w.sin();
                c += (y[k] - 300.0) * w.cos();
            }
            let n = range.len() as f64 / 2.0;
            let (amp, lag) = ((s * s + c * c).sqrt() / n, c.atan2(s));
            assert!(
                (amp - gain(f)).abs() < 2e-3,
                "{f} Hz: gain {amp}, expected {}",
                gain(f)
            );
            assert!(
                lag.abs() < 1e-3 || gain(f) < 0.01,
                "{f} Hz: phase {lag} rad"
            );
        }
        // The constant level passes unchanged, ends included.
        let flat = butterworth4_filtfilt(&[812.0; 50], fc, fs);
        assert!(flat.iter().all(|v| (v - 812.0).abs() < 1e-9));
    }
}
