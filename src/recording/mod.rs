//! Force-plate recordings as labs keep them: C3D files (analog force-plate
//! channels with their scales, offsets and units, several plates, gait
//! events) and OpenSim `.mot`/`.sto` ground reactions, read into vertical
//! ground-reaction forces on a uniform time grid; and the processing a
//! recording gets before its stances are found and designed over (an
//! optional zero-phase low-pass, resampling to the design's rate).
//!
//! The C3D reader follows the format's specification (c3d.org, "The C3D
//! File Format User Guide") itself rather than a crate: see [`c3d`] for why.
//!
//! **Bounds.** A file is read whole only when it is a regular file of at
//! most [`crate::io::MAX_INPUT_BYTES`]; every count in it (frames, channels,
//! parameter sizes) is checked against the bytes actually there before
//! anything is allocated, so time and memory are linear in the file's size.

pub mod c3d;
pub mod c3d_write;
mod forces;
pub mod mot;

use std::path::Path;

pub use forces::{EventKind, ForceRecording, ForceSignal, Format, GaitEvent, Side, Signal};

use crate::error::{field_error, Result};

/// Read a C3D or OpenSim recording (by extension); errors name the file.
pub fn read_force_recording(path: &Path) -> Result<ForceRecording> {
    let bytes = crate::io::read_bytes(path)?;
    read_force_bytes(&bytes, Format::of(path))
        .map_err(|e| e.within(&path.display().to_string(), ""))
}

/// [`read_force_recording`] of a file's bytes; errors name no file.
pub fn read_force_bytes(bytes: &[u8], format: Format) -> Result<ForceRecording> {
    match format {
        Format::C3d => c3d::read(bytes),
        Format::Mot => match std::str::from_utf8(bytes) {
            Ok(text) => mot::read(text.strip_prefix('\u{feff}').unwrap_or(text)),
            Err(e) => Err(field_error(
                "",
                format!("expected UTF-8 text; byte {} is not", e.valid_up_to()),
            )),
        },
        Format::Csv => Err(field_error(
            "",
            "expected a C3D (.c3d) or OpenSim (.mot, .sto) recording",
        )),
    }
}

/// What a recording gets before its stances are found: an optional
/// zero-phase low-pass, then resampling down to a rate.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Processing {
    /// Cutoff of the zero-phase fourth-order Butterworth, Hz.
    pub lowpass_hz: Option<f64>,
    /// Resample to this rate, Hz, when the recording is faster (never up:
    /// a load is interpolated linearly between samples anyway).
    pub rate_hz: Option<f64>,
}

/// Largest spread of a "uniform" recording's steps, relative to the mean step.
const UNIFORM_TOLERANCE: f64 = 1e-3;

impl Processing {
    /// Whether it changes anything.
    pub fn is_none(&self) -> bool {
        self.lowpass_hz.is_none() && self.rate_hz.is_none()
    }

    /// Check the settings: a cutoff > 0 Hz, a rate > 0 Hz. Errors name
    /// `lowpass_hz` or `rate_hz`.
    pub fn validate(&self) -> Result<()> {
        if let Some(f) = self.lowpass_hz {
            if !(f.is_finite() && f > 0.0) {
                return Err(field_error(
                    "lowpass_hz",
                    format!("expected a cutoff > 0 Hz, got {f}"),
                ));
            }
        }
        if let Some(r) = self.rate_hz {
            if !(r.is_finite() && r > 0.0) {
                return Err(field_error(
                    "rate_hz",
                    format!("expected a rate > 0 Hz, got {r}"),
                ));
            }
        }
        Ok(())
    }

    /// Apply to samples (t s increasing, f N): the low-pass needs uniform
    /// steps and a cutoff below half the rate.
    pub fn apply(&self, t: Vec<f64>, f: Vec<f64>) -> Result<(Vec<f64>, Vec<f64>)> {
        self.validate()?;
        if self.is_none() || t.len() < 2 {
            return Ok((t, f));
        }
        let rate = uniform_rate(&t)?;
        let f = match self.lowpass_hz {
            Some(cutoff) if cutoff >= 0.5 * rate => {
                return Err(field_error(
                    "lowpass_hz",
                    format!(
                        "a cutoff of {cutoff} Hz is not below half the recording's {rate:.6} Hz: expected less than {:.6} Hz",
                        0.5 * rate
                    ),
                ))
            }
            Some(cutoff) => crate::signal::butterworth4_filtfilt(&f, cutoff, rate),
            None => f,
        };
        match self.rate_hz {
            Some(target) if target < rate * (1.0 - 1e-9) => {
                Ok(crate::signal::resample(&t, &f, 1.0 / target))
            }
            _ => Ok((t, f)),
        }
    }
}

/// The rate of uniformly spaced times, Hz; an error (naming `lowpass_hz`) otherwise.
fn uniform_rate(t: &[f64]) -> Result<f64> {
    let n = t.len() - 1;
    let step = (t[n] - t[0]) / n as f64;
    let worst = t
        .windows(2)
        .map(|w| ((w[1] - w[0]) - step).abs())
        .fold(0.0, f64::max);
    if step.is_nan() || step <= 0.0 || worst > UNIFORM_TOLERANCE * step {
        return Err(field_error(
            "lowpass_hz",
            format!(
                "the low-pass needs uniformly spaced samples; the steps vary by up to {worst:.3e} s around {step:.3e} s"
            ),
        ));
    }
    Ok(1.0 / step)
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn processing_resamples_down_only_and_needs_uniform_steps_to_filter() {
        let t: Vec<f64> = (0..=1000).map(|k| k as f64 / 1000.0).collect();
        let f: Vec<f64> = t.iter().map(|x| 100.0 * x).collect();
        let p = Processing {
            lowpass_hz: None,
            rate_hz: Some(100.0),
        };
        let (t2, f2) = p.apply(t.clone(), f.clone()).unwrap();
        assert_eq!(t2.len(), 101);
        assert!((f2[50] - 50.0).abs() < 1e-9);
        let up = Processing {
            rate_hz: Some(5000.0),
            ..p
        };
        assert_eq!(up.apply(t.clone(), f.clone()).unwrap().0.len(), 1001);
        let mut bent = t.clone();
        bent[500] += 4e-4;
        let filter = Processing {
            lowpass_hz: Some(20.0),
            rate_hz: None,
        };
        let e = filter.apply(bent, f.clone()).unwrap_err().to_string();
        assert!(e.contains("uniformly spaced"), "{e}");
        let nyquist = Processing {
            lowpass_hz: Some(600.0),
            rate_hz: None,
        };
        assert!(nyquist
            .apply(t, f)
            .unwrap_err()
            .to_string()
            .contains("half"));
    }
}
