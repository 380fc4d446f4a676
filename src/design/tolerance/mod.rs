//! Tolerance analysis: how far a shape as built moves from its target when
//! the rig, the load and the cut differ from the model by the problem's
//! uncertain inputs (the `uncertainty` section), which input matters most,
//! and whether the first-order picture can be trusted.
//!
//! Two views of the same inputs:
//! - linear sensitivities from exact derivatives of the residuals and the
//!   end values (dual numbers through the integrator, as the design's
//!   Jacobian), each input's swing (one σ or the half-width) carried to the
//!   RMS error and the end value, ranked;
//! - Monte Carlo over the section's samples (in parallel): quantiles of the
//!   RMS error, the band of the target channel over time, and the samples
//!   that stop differently from the nominal run (a stick, a reversal, a
//!   corner it does not have), which make the linear view unreliable.

mod evaluate;
mod monte_carlo;
mod sensitivity;
mod subject;
pub mod write;

pub use evaluate::Signature;
pub use monte_carlo::{quantile, Band, Quantiles, SampleResult};
pub use sensitivity::{jacobians, Jacobians, Sensitivity, SwingUnit};
pub use subject::{Against, Subject};

use serde::Serialize;

use crate::error::{Error, Result};
use crate::optim::rms;
use crate::spec::design::Channel;
use crate::spec::error_unit::ErrorUnit;

/// The first-order estimate of the spread beside the samples' own.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Linear {
    /// √E\[RMS²\] by the linearised residuals, in `rms_unit`.
    pub rms: f64,
    /// √(mean RMS²) over the samples that ran.
    pub rms_sampled: f64,
    /// The first end channel's standard deviation by the linearisation.
    pub end_std: f64,
    /// Its standard deviation over the samples.
    pub end_std_sampled: f64,
    /// Whether every sample ran and stopped as the nominal run did: if not,
    /// the linear view is not to be trusted (the runs are not smooth in the
    /// inputs over their range).
    pub reliable: bool,
}

/// What `kinshape tolerance` reports (tolerance.json).
#[derive(Debug, Clone, Serialize)]
pub struct ToleranceReport {
    /// The problem's name.
    pub name: String,
    /// What the error is measured against: `targets` (a design's) or
    /// `nominal_run` (a simulation problem's own x).
    pub against: &'static str,
    /// The RMS error at the nominal inputs, in `rms_unit`.
    pub nominal_rms: f64,
    /// Quantiles of the samples' RMS errors, in `rms_unit` (SI).
    pub rms_quantiles: Option<Quantiles>,
    /// The unit of every RMS value here.
    pub rms_unit: ErrorUnit,
    /// Samples drawn.
    pub samples: usize,
    /// Samples whose run could not be made (into a hollow, a NaN, …):
    /// counted, never dropped silently, left out of the quantiles.
    pub failed_samples: usize,
    /// Why they failed: (stop code, count).
    pub failures: Vec<(String, usize)>,
    /// Samples whose run stopped otherwise than the nominal one (stuck,
    /// reversed or another stop).
    pub differently_stopped: usize,
    /// Samples with a calibration's input moved onto its physical edge
    /// (its normal approximation reached past a bound the fit kept).
    pub clamped_samples: usize,
    /// How the nominal run stopped.
    pub nominal_stop: String,
    /// The end channel the sensitivities' `end_change` is of.
    pub end_channel: Channel,
    /// The end channel's unit.
    pub end_unit: String,
    /// The end channel's value at the nominal inputs.
    pub end_nominal: f64,
    /// Its quantiles over the samples.
    pub end_quantiles: Option<Quantiles>,
    /// Each input's first-order effect, ranked.
    pub sensitivities: Vec<Sensitivity>,
    /// The linear estimate against the samples.
    pub linear: Linear,
    /// The band of the first target channel over time.
    pub band: Option<Band>,
    /// The sampling: `lhs` or `sobol`, and the seed.
    pub sampling: String,
    /// The seed.
    pub seed: u64,
    /// Wall time, s.
    pub wall_s: f64,
}

/// What a design's summary says of its shape as built (summary.json
/// `as_built`): the Monte-Carlo quantiles on a fresh sample set and the
/// three inputs that move the RMS error most.
#[derive(Debug, Clone, Serialize)]
pub struct AsBuilt {
    /// Samples drawn (a set apart from a robust objective's own).
    pub samples: usize,
    /// Samples whose run could not be made.
    pub failed_samples: usize,
    /// Samples that stopped otherwise than the nominal run.
    pub differently_stopped: usize,
    /// The RMS error with no input changed, in `rms_unit`.
    pub nominal_rms: f64,
    /// Quantiles of the samples' RMS errors, in `rms_unit`.
    pub rms_quantiles: Option<Quantiles>,
    /// The unit.
    pub rms_unit: ErrorUnit,
    /// The three strongest inputs, strongest first.
    pub strongest: Vec<Sensitivity>,
}

impl AsBuilt {
    /// "RMS error median …, p90 …, p95 …" in the unit a person reads, as
    /// the terminal and the report both say it; none when no sample ran.
    pub fn quantiles_text(&self) -> Option<String> {
        self.rms_quantiles.map(|q| {
            let unit = self.rms_unit;
            format!(
                "RMS error median {}, p90 {}, p95 {}",
                unit.describe(q.p50),
                unit.describe(q.p90),
                unit.describe(q.p95)
            )
        })
    }

    /// From an analysis' report.
    pub fn of(r: &ToleranceReport) -> AsBuilt {
        let mut strongest: Vec<Sensitivity> = r.sensitivities.clone();
        strongest.sort_by_key(|s| s.rank);
        strongest.truncate(3);
        AsBuilt {
            samples: r.samples,
            failed_samples: r.failed_samples,
            differently_stopped: r.differently_stopped,
            nominal_rms: r.nominal_rms,
            rms_quantiles: r.rms_quantiles,
            rms_unit: r.rms_unit,
            strongest,
        }
    }
}

/// A finished analysis: the report and each sample's result (tolerance.csv).
pub struct Analysis {
    /// What tolerance.json holds.
    pub report: ToleranceReport,
    /// Every sample.
    pub results: Vec<SampleResult>,
}

/// Analyse `subject` over samples of set `set` (0: the section's own),
/// telling `done` each time a sample finishes.
pub fn analyse(subject: &Subject, set: u64, done: &(dyn Fn() + Sync)) -> Result<Analysis> {
    let clock = std::time::Instant::now();
    let centre = subject.run_sample(&subject.centre());
    if let Some(why) = centre.failure {
        return Err(Error::Numerical(format!(
            "the nominal run cannot be made ({why}): nothing to measure the samples against"
        )));
    }
    let jac = sensitivity::jacobians(subject);
    let sensitivities = sensitivity::sensitivities(subject, &jac);
    let samples = subject.uncertainty.draw(set);
    let results = monte_carlo::run_samples(subject, samples, &centre.signature, done);
    let (linear_rms, linear_end) =
        sensitivity::linear_spread(&jac, &sensitivity::covariance(subject));
    let ran: Vec<&SampleResult> = results.iter().filter(|r| r.rms.is_some()).collect();
    let failed = results.len() - ran.len();
    let differently = ran.iter().filter(|r| !r.stopped_as_nominal).count();
    let ends: Vec<f64> = ran.iter().filter_map(|r| r.ends.first().copied()).collect();
    let linear = Linear {
        rms: linear_rms,
        rms_sampled: mean_square_root(ran.iter().filter_map(|r| r.rms)),
        end_std: linear_end,
        end_std_sampled: std_dev(&ends),
        reliable: failed == 0 && differently == 0,
    };
    let end_channel = subject.end_channels[0];
    let report = ToleranceReport {
        name: subject.design.problem.name.clone(),
        against: match subject.against {
            Against::Targets => "targets",
            Against::NominalRun => "nominal_run",
        },
        nominal_rms: rms(&centre.residuals),
        rms_quantiles: Quantiles::of(ran.iter().filter_map(|r| r.rms)),
        rms_unit: subject.design.error_unit(),
        samples: results.len(),
        failed_samples: failed,
        failures: failures(&results),
        differently_stopped: differently,
        clamped_samples: results.iter().filter(|r| r.sample.clamped).count(),
        nominal_stop: centre.signature.as_ref().map_or("", |s| s.stop).to_string(),
        end_channel,
        end_unit: end_channel.unit().into(),
        end_nominal: centre.ends.first().copied().unwrap_or(f64::NAN),
        end_quantiles: Quantiles::of(ends.iter().copied()),
        sensitivities,
        linear,
        band: band(subject, &centre.series, &results),
        sampling: format!("{:?}", subject.uncertainty.sampling).to_lowercase(),
        seed: subject.uncertainty.seed,
        wall_s: clock.elapsed().as_secs_f64(),
    };
    Ok(Analysis { report, results })
}

fn band(subject: &Subject, nominal: &[f64], results: &[SampleResult]) -> Option<Band> {
    let (channel, times, target) = subject.band_target()?;
    let [p5, p50, p95] = monte_carlo::band_quantiles(results, times.len());
    Some(Band {
        channel: channel.name().into(),
        unit: channel.unit().into(),
        t: times.to_vec(),
        target: target.to_vec(),
        nominal: nominal.to_vec(),
        p5,
        p50,
        p95,
    })
}

fn failures(results: &[SampleResult]) -> Vec<(String, usize)> {
    let mut out: Vec<(String, usize)> = Vec::new();
    for why in results.iter().filter_map(|r| r.failure) {
        match out.iter_mut().find(|(w, _)| w == why) {
            Some((_, n)) => *n += 1,
            None => out.push((why.to_string(), 1)),
        }
    }
    out
}

fn mean_square_root(values: impl Iterator<Item = f64>) -> f64 {
    let (sum, n) = values.fold((0.0, 0usize), |(s, n), v| (s + v * v, n + 1));
    if n == 0 {
        f64::NAN
    } else {
        (sum / n as f64).sqrt()
    }
}

fn std_dev(values: &[f64]) -> f64 {
    let n = values.len();
    if n < 2 {
        return 0.0;
    }
    let mean = values.iter().sum::<f64>() / n as f64;
    (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
}
