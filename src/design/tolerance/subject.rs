//! What a tolerance analysis runs: a shape, its release, the targets it is
//! judged against and the load cases, and the uncertain inputs.

use crate::design::build::build_design;
use crate::design::problem::{DesignProblem, TargetKind};
use crate::error::{Error, Result};
use crate::problem::Problem;
use crate::scalar::Scalar;
use crate::shape::{AnyShape, Shape};
use crate::spec::design::{Channel, DesignSpec, SamplesSpec, TargetSpec};
use crate::uncertainty::{Realisation, Uncertainty};

/// What the RMS error of a sample is measured against.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Against {
    /// The design section's targets, over its load cases.
    Targets,
    /// A problem without a design section: the nominal run's own travel x
    /// at the output times (how far a built one moves from the model).
    NominalRun,
}

/// A shape under a problem's loads and uncertain inputs, ready to sample.
pub struct Subject {
    /// The targets, load cases and run settings (a design's, or the
    /// nominal run's x for a simulation problem).
    pub design: DesignProblem,
    /// The shape analysed.
    pub shape: AnyShape,
    /// Its release angle, rad.
    pub release: f64,
    /// The uncertain inputs.
    pub uncertainty: Uncertainty,
    /// What the error is measured against.
    pub against: Against,
    /// The load case whose runs give the band and the end values: the
    /// problem's own load, or the first case.
    pub band_case: usize,
    /// The channels whose end values the analysis reports (the targets'
    /// channels, x first when it is one).
    pub end_channels: Vec<Channel>,
}

/// Knots of the placeholder spline a simulation problem's subject is built
/// with: the analysis runs the problem's own shape, never the spline.
const PLACEHOLDER_KNOTS: usize = 4;

impl Subject {
    /// The subject of `problem` (with its design section, if any) for
    /// `shape` (the problem's own when None); `origin` names the file.
    pub fn new(
        problem: &Problem,
        design: Option<&DesignSpec>,
        shape: Option<AnyShape>,
        origin: &str,
    ) -> Result<Subject> {
        let uncertainty = problem.uncertainty.clone().ok_or_else(|| {
            Error::input(
                origin,
                "uncertainty",
                "expected an uncertainty section (inputs with distributions, or from_fit) to analyse",
            )
        })?;
        let shape = shape.unwrap_or_else(|| problem.shape.clone());
        let (design, against) = match design {
            Some(spec) => (build_design(problem, spec, origin)?.0, Against::Targets),
            None => (placeholder(problem, origin)?, Against::NominalRun),
        };
        let band_case = design
            .scenarios
            .iter()
            .position(|s| s.problem_load)
            .unwrap_or(0);
        let mut subject = Subject {
            end_channels: end_channels(&design),
            design,
            shape,
            release: problem.theta0,
            uncertainty,
            against,
            band_case,
        };
        if against == Against::NominalRun {
            subject.target_the_nominal_run();
        }
        Ok(subject)
    }

    /// A solved design's shape under the problem's uncertain inputs
    /// (`design` for the problem as written: no robust objective).
    pub fn of_design(
        design: DesignProblem,
        shape: AnyShape,
        release: f64,
        uncertainty: Uncertainty,
    ) -> Subject {
        let band_case = design
            .scenarios
            .iter()
            .position(|s| s.problem_load)
            .unwrap_or(0);
        Subject {
            end_channels: end_channels(&design),
            design,
            shape,
            release,
            uncertainty,
            against: Against::Targets,
            band_case,
        }
    }

    /// The centre of the inputs' distribution as changes: none, or a
    /// calibration's estimates.
    pub fn centre(&self) -> Realisation<f64> {
        let shifts: Vec<f64> = self.uncertainty.inputs.iter().map(|i| i.shift).collect();
        self.uncertainty.realise_values(&shifts, None)
    }

    /// The placeholder target's values set to the nominal run's own x at its
    /// times, in the design's frame: the nominal error is 0 by construction.
    fn target_the_nominal_run(&mut self) {
        let centre = self.centre();
        let setup = self.design.scenarios[0].setup.clone();
        let values = self.design.with_realised(
            &setup,
            &self.shape as &dyn Shape<f64>,
            self.release,
            &centre,
            |e| {
                self.design
                    .times
                    .iter()
                    .map(|t| e.channel_at(Channel::X, Some(*t)))
                    .collect::<Vec<f64>>()
            },
        );
        if let TargetKind::Series { values: v, .. } = &mut self.design.targets[0].kind {
            *v = values;
        }
    }

    /// The series the band is drawn over: the first target over times (its
    /// channel, times and target values), if any.
    pub fn band_target(&self) -> Option<(Channel, &[f64], &[f64])> {
        self.design.targets.iter().find_map(|t| match &t.kind {
            TargetKind::Series {
                channel,
                times,
                values,
            }
            | TargetKind::Integrated {
                channel,
                times,
                values,
                ..
            } => Some((*channel, times.as_slice(), values.as_slice())),
            _ => None,
        })
    }

    /// The shape on the run's scalar.
    pub fn shape_on<D: Scalar>(&self) -> &dyn Shape<D> {
        &self.shape
    }
}

/// A simulation problem as a design with one target, x at every output
/// time after the start (values set from the nominal run afterwards).
fn placeholder(problem: &Problem, origin: &str) -> Result<DesignProblem> {
    let rate = problem.output_rate;
    let n = (problem.duration * rate + 1e-9).floor() as usize;
    let t: Vec<f64> = (1..=n).map(|k| k as f64 / rate).collect();
    if t.is_empty() {
        return Err(Error::input(
            origin,
            "output_rate",
            "expected at least one output time after the start to measure the runs at",
        ));
    }
    let spec = DesignSpec {
        knots: PLACEHOLDER_KNOTS,
        periodic: None,
        from: None,
        to: None,
        initial: Default::default(),
        targets: vec![TargetSpec {
            channel: Some(Channel::X),
            weight: 1.0,
            samples: Some(SamplesSpec {
                value: vec![0.0; t.len()],
                t,
            }),
            csv: None,
            formula: None,
            simulate: None,
            times: None,
            final_value: None,
            at: None,
            force_profile: None,
        }],
        constraints: Default::default(),
        solver: Default::default(),
        release_angle: false,
        scenarios: Vec::new(),
        quadrature_points: 4,
        uncertainty: None,
    };
    Ok(build_design(problem, &spec, origin)?.0)
}

/// The targets' channels, each once, x first when it is one of them.
fn end_channels(design: &DesignProblem) -> Vec<Channel> {
    let mut out: Vec<Channel> = Vec::new();
    for t in &design.targets {
        let channel = match &t.kind {
            TargetKind::Series { channel, .. }
            | TargetKind::Final { channel, .. }
            | TargetKind::Integrated { channel, .. } => *channel,
            TargetKind::Force { .. } => continue,
        };
        if !out.contains(&channel) {
            out.push(channel);
        }
    }
    if let Some(i) = out.iter().position(|c| *c == Channel::X) {
        out.swap(0, i);
    }
    if out.is_empty() {
        out.push(Channel::X);
    }
    out
}
