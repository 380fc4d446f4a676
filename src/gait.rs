//! Stance phases in a continuous force-plate recording: where the foot is on
//! the plate, found by a threshold with hysteresis on the vertical force.
//!
//! A stance starts where Fv rises through `on_n` and ends where it falls
//! through `off_n` (`off_n` ≤ `on_n`, so noise near one threshold cannot
//! split a step), each crossing placed by linear interpolation between
//! samples. A stance is kept when it lies wholly inside the recording and
//! lasts `min_s`–`max_s`; every other one is reported with the reason it was
//! dropped, so a user sees what the design did not use.

use serde::Serialize;

use crate::error::{field_error, Result};

/// Segmentation settings (N and s), with documented defaults.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StanceSettings {
    /// Fv rising through this starts a stance, N (default 50).
    pub on_n: f64,
    /// Fv falling through this ends it, N (default 20).
    pub off_n: f64,
    /// Shortest stance kept, s (default 0.3: shorter is a tap or noise).
    pub min_s: f64,
    /// Longest stance kept, s (default 1.5: longer is standing, not walking).
    pub max_s: f64,
}

impl Default for StanceSettings {
    fn default() -> Self {
        StanceSettings {
            on_n: 50.0,
            off_n: 20.0,
            min_s: 0.3,
            max_s: 1.5,
        }
    }
}

impl StanceSettings {
    /// Check the thresholds and durations.
    pub fn validate(&self) -> Result<()> {
        if !(self.on_n.is_finite()
            && self.off_n.is_finite()
            && self.off_n >= 0.0
            && self.off_n <= self.on_n)
        {
            return Err(field_error(
                "stance",
                format!(
                    "expected 0 ≤ off ≤ on thresholds in N, got on {} N, off {} N",
                    self.on_n, self.off_n
                ),
            ));
        }
        if !(self.min_s.is_finite()
            && self.max_s.is_finite()
            && 0.0 < self.min_s
            && self.min_s < self.max_s)
        {
            return Err(field_error(
                "stance",
                format!(
                    "expected 0 < shortest < longest stance in s, got {} s and {} s",
                    self.min_s, self.max_s
                ),
            ));
        }
        Ok(())
    }
}

/// One stance phase, s, with its peak load, N.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Stance {
    /// Start, s.
    pub start_s: f64,
    /// End, s.
    pub end_s: f64,
    /// Peak vertical load, N.
    pub peak_n: f64,
}

impl Stance {
    /// Its duration, s.
    pub fn duration(&self) -> f64 {
        self.end_s - self.start_s
    }
}

/// A stance that was found but not kept, and why.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Dropped {
    /// Start, s.
    pub start_s: f64,
    /// End, s.
    pub end_s: f64,
    /// Why it was not kept.
    pub reason: String,
}

/// The stances found in a recording.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Segmentation {
    /// The stances kept, in time order.
    pub kept: Vec<Stance>,
    /// The stances found and dropped, with why.
    pub dropped: Vec<Dropped>,
}

/// Where the segment a→b crosses `level` (linear interpolation).
fn crossing(t: &[f64], f: &[f64], i: usize, level: f64) -> f64 {
    let (f0, f1) = (f[i - 1], f[i]);
    if f1 == f0 {
        return t[i];
    }
    t[i - 1] + (level - f0) / (f1 - f0) * (t[i] - t[i - 1])
}

/// The stance phases of the recording (t s increasing, fv N).
pub fn stances(t: &[f64], fv: &[f64], s: &StanceSettings) -> Segmentation {
    let mut kept = Vec::new();
    let mut dropped = Vec::new();
    let n = t.len().min(fv.len());
    let mut on = n > 0 && fv[0] >= s.on_n;
    // A stance already under way at the first sample is incomplete.
    let mut start = if on { Some((t[0], true)) } else { None };
    let mut peak: f64 = if on { fv[0] } else { 0.0 };
    for i in 1..n {
        if !on && fv[i] >= s.on_n && fv[i - 1] < s.on_n {
            on = true;
            start = Some((crossing(t, fv, i, s.on_n), false));
            peak = fv[i];
        } else if on {
            peak = peak.max(fv[i]);
            if fv[i] < s.off_n && fv[i - 1] >= s.off_n {
                on = false;
                let end = crossing(t, fv, i, s.off_n);
                if let Some((begin, cut)) = start.take() {
                    judge(begin, end, peak, cut, s, &mut kept, &mut dropped);
                }
            }
        }
    }
    if let (true, Some((begin, _))) = (on, start) {
        dropped.push(Dropped {
            start_s: begin,
            end_s: t[n - 1],
            reason: "runs past the end of the recording".into(),
        });
    }
    Segmentation { kept, dropped }
}

fn judge(
    begin: f64,
    end: f64,
    peak: f64,
    cut_at_start: bool,
    s: &StanceSettings,
    kept: &mut Vec<Stance>,
    dropped: &mut Vec<Dropped>,
) {
    let duration = end - begin;
    let reason = if cut_at_start {
        Some("already under way at the start of the recording".to_string())
    } else if duration < s.min_s {
        Some(format!("{duration:.3} s is shorter than {} s", s.min_s))
    } else if duration > s.max_s {
        Some(format!("{duration:.3} s is longer than {} s", s.max_s))
    } else {
        None
    };
    match reason {
        Some(reason) => dropped.push(Dropped {
            start_s: begin,
            end_s: end,
            reason,
        }),
        None => kept.push(Stance {
            start_s: begin,
            end_s: end,
            peak_n: peak,
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Steps of a half-sine load (peak 800 N) starting at `starts`, each
    /// `stance` s long, sampled at 1 kHz over `total` s.
    fn walk(starts: &[f64], stance: f64, total: f64, noise: f64) -> (Vec<f64>, Vec<f64>) {
        let t: Vec<f64> = (0..=(total * 1000.0) as usize)
            .map(|i| i as f64 / 1000.0)
            .collect();
        let f = t
            .iter()
            .enumerate()
            .map(|(i, &x)| {
                let load: f64 = starts
                    .iter()
                    .filter(|&&s| x >= s && x <= s + stance)
                    .map(|&s| 800.0 * (std::f64::consts::PI * (x - s) / stance).sin())
                    .sum();
                // Deterministic "noise": a fast, bounded wobble.
                load + noise * ((i * 7919) % 13) as f64 / 6.0 - noise
            })
            .collect();
        (t, f)
    }

    #[test]
    fn known_steps_are_found_where_the_thresholds_are_crossed() {
        let starts = [0.5, 1.5, 2.5, 3.5];
        let (t, f) = walk(&starts, 0.6, 4.5, 0.0);
        let s = StanceSettings::default();
        let seg = stances(&t, &f, &s);
        assert_eq!(seg.kept.len(), 4, "{seg:?}");
        for (k, start) in seg.kept.iter().zip(starts) {
            // 800 sin(πτ/0.6) = 50 at τ = 0.6 asin(1/16)/π, = 20 at the mirrored end.
            let on = 0.6 * (50.0f64 / 800.0).asin() / std::f64::consts::PI;
            let off = 0.6 - 0.6 * (20.0f64 / 800.0).asin() / std::f64::consts::PI;
            assert!((k.start_s - (start + on)).abs() < 1e-5, "{k:?}");
            assert!((k.end_s - (start + off)).abs() < 1e-5, "{k:?}");
            assert!((k.peak_n - 800.0).abs() < 0.1);
        }
    }

    #[test]
    fn noise_does_not_split_a_step_and_incomplete_or_odd_steps_are_dropped() {
        // Noise of ±15 N: below the 30 N hysteresis band.
        let (t, f) = walk(&[-0.3, 1.2, 2.4], 0.6, 3.2, 15.0);
        let seg = stances(&t, &f, &StanceSettings::default());
        assert_eq!(seg.kept.len(), 2, "{seg:?}");
        assert_eq!(seg.dropped.len(), 1);
        assert!(seg.dropped[0].reason.contains("start of the recording"));
        // A missing step leaves a gap; a tap is too short; the last step is cut.
        let (t, mut f) = walk(&[0.5, 2.5, 3.5], 0.6, 3.8, 0.0);
        for (x, v) in t.iter().zip(f.iter_mut()) {
            if (1.6..1.7).contains(x) {
                *v = 300.0;
            }
        }
        let seg = stances(&t, &f, &StanceSettings::default());
        assert_eq!(seg.kept.len(), 2, "{seg:?}");
        let reasons: Vec<&str> = seg.dropped.iter().map(|d| d.reason.as_str()).collect();
        assert!(reasons.iter().any(|r| r.contains("shorter")), "{reasons:?}");
        assert!(
            reasons.iter().any(|r| r.contains("end of the recording")),
            "{reasons:?}"
        );
    }

    #[test]
    fn settings_are_checked() {
        let bad = StanceSettings {
            on_n: 10.0,
            off_n: 20.0,
            ..StanceSettings::default()
        };
        assert!(bad.validate().is_err());
        assert!(StanceSettings::default().validate().is_ok());
    }
}
