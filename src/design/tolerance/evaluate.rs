//! One run of the subject under one sample: every load case's residuals
//! against the targets, and from the band's load case its end values, the
//! band channel at the band's times and how the run stopped.

use super::subject::Subject;
use crate::design::problem::Evaluation;
use crate::scalar::Scalar;
use crate::simulate::Run;
use crate::uncertainty::Realisation;

/// How a run ended, as far as a tolerance analysis compares runs: a
/// sample whose run sticks, reverses or ends where the nominal run does
/// not is one the linear estimate cannot speak for.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Signature {
    /// The stop's code (`duration`, `edge_corner`, `stuck`, …).
    pub stop: &'static str,
    /// Static friction held at some time.
    pub stuck: bool,
    /// The rotation changed direction.
    pub reversed: bool,
}

impl Signature {
    fn of<D: Scalar>(run: &Run<D>) -> Signature {
        let mut sign = 0.0;
        let mut reversed = false;
        for s in run.samples.iter().chain(std::iter::once(&run.end)) {
            let rate = s.y[1].re();
            if rate != 0.0 {
                reversed |= sign != 0.0 && rate.signum() != sign;
                sign = rate.signum();
            }
        }
        Signature {
            stop: run.stop.tag(),
            stuck: run.rest_time.is_some() || run.samples.iter().any(|s| s.stuck),
            reversed,
        }
    }
}

/// One sample's run: residuals over every load case (each times √weight),
/// and from the band's case the end values, the band series and the stop.
pub struct SampleRun<D> {
    /// The residuals, as the design's objective has them.
    pub residuals: Vec<D>,
    /// Each end channel's value at the end of the band's run.
    pub ends: Vec<D>,
    /// The band channel at the band's times.
    pub series: Vec<D>,
    /// How the band case's run stopped (None: it could not be rolled).
    pub signature: Option<Signature>,
    /// Why a run could not be rolled, if one could not (a stop's code).
    pub failure: Option<&'static str>,
}

impl Subject {
    /// Run every load case under `inputs`.
    pub fn run_sample<D: Scalar>(&self, inputs: &Realisation<D>) -> SampleRun<D> {
        let design = &self.design;
        let shape = self.shape_on::<D>();
        let release = D::from(self.release);
        let band = self.band_target();
        let mut out = SampleRun {
            residuals: Vec::new(),
            ends: Vec::new(),
            series: Vec::new(),
            signature: None,
            failure: None,
        };
        for (i, scenario) in design.scenarios.iter().enumerate() {
            design.with_realised(
                &scenario.setup,
                shape,
                release,
                inputs,
                |e: &Evaluation<D>| {
                    if !e.rolls() && out.failure.is_none() {
                        out.failure = Some(e.run.stop.tag());
                    }
                    let w = scenario.weight.sqrt();
                    out.residuals
                        .extend(design.target_residuals(e).into_iter().map(|r| r * w));
                    if i == self.band_case {
                        out.ends = self
                            .end_channels
                            .iter()
                            .map(|c| e.channel_at(*c, None))
                            .collect();
                        if let Some((channel, times, _)) = band {
                            out.series = times
                                .iter()
                                .map(|t| e.channel_at(channel, Some(*t)))
                                .collect();
                        }
                        out.signature = e.rolls().then(|| Signature::of(&e.run));
                    }
                },
            );
        }
        if out.residuals.iter().any(|r| !r.re().is_finite()) && out.failure.is_none() {
            out.failure = Some("non_finite");
        }
        out
    }
}
