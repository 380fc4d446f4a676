//! The Monte-Carlo part: every sample run (in parallel), their RMS errors'
//! quantiles, the band of the target channel, and the runs that stop
//! differently from the nominal one.

use rayon::prelude::*;
use serde::Serialize;

use super::evaluate::{SampleRun, Signature};
use super::subject::Subject;
use crate::optim::rms;
use crate::uncertainty::Sample;

/// One sample's result.
#[derive(Debug, Clone)]
pub struct SampleResult {
    /// The sample: the change of each input, then the waviness' σ-scaled size.
    pub sample: Sample,
    /// Its RMS error against the targets (None: the run could not be made).
    pub rms: Option<f64>,
    /// Why not, as a stop's code.
    pub failure: Option<&'static str>,
    /// The end channels' values.
    pub ends: Vec<f64>,
    /// The band channel at the band's times.
    pub series: Vec<f64>,
    /// Whether it stopped as the nominal run did.
    pub stopped_as_nominal: bool,
}

/// Quantiles p5, p50, p90 and p95.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Quantiles {
    /// 5 %.
    pub p5: f64,
    /// The median.
    pub p50: f64,
    /// 90 %.
    pub p90: f64,
    /// 95 %.
    pub p95: f64,
}

/// The `level` quantile of sorted values, linear between order
/// statistics (the usual "type 7" definition).
pub fn quantile(sorted: &[f64], level: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let h = (sorted.len() - 1) as f64 * level;
    let (lo, hi) = (h.floor() as usize, h.ceil() as usize);
    sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo])
}

impl Quantiles {
    /// Of finite values (in any order); None when there are none.
    pub fn of(values: impl Iterator<Item = f64>) -> Option<Quantiles> {
        let mut v: Vec<f64> = values.filter(|x| x.is_finite()).collect();
        if v.is_empty() {
            return None;
        }
        v.sort_by(f64::total_cmp);
        Some(Quantiles {
            p5: quantile(&v, 0.05),
            p50: quantile(&v, 0.5),
            p90: quantile(&v, 0.9),
            p95: quantile(&v, 0.95),
        })
    }
}

/// Run every sample; `done` is told each time one finishes.
pub fn run_samples(
    subject: &Subject,
    samples: Vec<Sample>,
    nominal: &Option<Signature>,
    done: &(dyn Fn() + Sync),
) -> Vec<SampleResult> {
    samples
        .into_par_iter()
        .panic_fuse() // a cancelled analysis (`crate::cancel`) skips the samples left
        .map(|sample| {
            let run: SampleRun<f64> = subject.run_sample(&subject.uncertainty.realise(&sample));
            done();
            let rms = run.failure.is_none().then(|| rms(&run.residuals));
            SampleResult {
                stopped_as_nominal: run.signature == *nominal,
                rms,
                failure: run.failure,
                ends: run.ends,
                series: run.series,
                sample,
            }
        })
        .collect()
}

/// The band of a channel over time: its p5, p50 and p95 across the samples
/// that could be run, at each of the band's times.
#[derive(Debug, Clone, Serialize)]
pub struct Band {
    /// The channel (`x`, `v`, …).
    pub channel: String,
    /// Its unit.
    pub unit: String,
    /// Times, s.
    pub t: Vec<f64>,
    /// The target at those times.
    pub target: Vec<f64>,
    /// The nominal run.
    pub nominal: Vec<f64>,
    /// 5 % quantile across samples.
    pub p5: Vec<f64>,
    /// The median.
    pub p50: Vec<f64>,
    /// 95 % quantile.
    pub p95: Vec<f64>,
}

/// Each time's quantiles across the samples' series.
pub fn band_quantiles(results: &[SampleResult], times: usize) -> [Vec<f64>; 3] {
    let mut out = [Vec::new(), Vec::new(), Vec::new()];
    for k in 0..times {
        let at = results
            .iter()
            .filter(|r| r.rms.is_some())
            .filter_map(|r| r.series.get(k).copied());
        let q = Quantiles::of(at);
        out[0].push(q.map_or(f64::NAN, |q| q.p5));
        out[1].push(q.map_or(f64::NAN, |q| q.p50));
        out[2].push(q.map_or(f64::NAN, |q| q.p95));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_interpolate_between_order_statistics() {
        let v: Vec<f64> = (0..=100).map(f64::from).collect();
        let q = Quantiles::of(v.into_iter().rev()).unwrap();
        assert_eq!((q.p5, q.p50, q.p90, q.p95), (5.0, 50.0, 90.0, 95.0));
        assert_eq!(quantile(&[1.0, 2.0], 0.25), 1.25);
        assert!(Quantiles::of([f64::NAN].into_iter()).is_none());
    }
}
