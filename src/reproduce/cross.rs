//! Cross-validation: calibrate friction on the measured curve of one shape
//! (Fig 8), then simulate the other shape with those parameters and no
//! further fitting, and compare with its measured curve. A model that follows
//! one run with three free coefficients proves little; one that predicts a
//! second shape it never saw has learnt something about the rig.
//!
//! Friction laws compared (see `friction.rs`): eq 20 as the paper writes it;
//! Stribeck with a separate viscous coefficient μ_v; eq 20 plus a rolling
//! resistance torque e·N at the contact; and eq 20 with the release angle θ₀
//! of the calibration shape as a further unknown (the paper's text and its
//! Figure 8 disagree on KS2's). The paper's own coefficients are the
//! baseline.

use rayon::prelude::*;

use super::curves::Curves;
use crate::error::Result;
use crate::fit::{
    fit, fit_with, with_parameters, Curvature, FitProblem, FitReport, Measured, Parameter,
};
use crate::friction::Treatment;
use crate::model::ModelKind;
use crate::problem::Problem;
use crate::spec::design::Channel;
use crate::trajectory::{run_problem, sample, TrajectoryRow};

/// Most calibration iterations.
const MAX_ITERATIONS: usize = 60;

/// A model reading the calibration is done under.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reading {
    /// The paper's equations (19, 22) with the carrier's vertical inertia.
    PaperCarrier,
    /// The exact Lagrangian model.
    Exact,
}

impl Reading {
    /// Both readings.
    pub const ALL: [Reading; 2] = [Reading::PaperCarrier, Reading::Exact];

    /// Short name.
    pub fn slug(self) -> &'static str {
        match self {
            Reading::PaperCarrier => "paper-carrier",
            Reading::Exact => "exact",
        }
    }

    /// What it is.
    pub fn label(self) -> &'static str {
        match self {
            Reading::PaperCarrier => "paper + carrier inertia",
            Reading::Exact => "exact Lagrangian",
        }
    }

    /// `problem` under this reading, with smooth friction (tanh(v/ε), the
    /// problem's ε): under stick–slip a calibration sees a jump wherever
    /// static friction starts to hold, and KS2, released near its balance,
    /// then either rolls or stays put.
    pub fn apply(self, problem: &Problem) -> Problem {
        let mut p = problem.clone();
        match self {
            Reading::PaperCarrier => {
                p.model = ModelKind::Paper;
                p.options.carrier_inertia = true;
            }
            Reading::Exact => p.model = ModelKind::Exact,
        }
        if let Some(f) = p.setup.friction.as_mut() {
            f.treatment = Treatment::Smooth;
        }
        p
    }
}

/// A friction law with its free parameters.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Law {
    /// Eq 20: μ = sign(v)[μ_k + (μ_s − μ_k)e^{−C_f|v|}] + μ_k v.
    Eq20,
    /// Stribeck with a viscous coefficient of its own: … + μ_v v.
    Viscous,
    /// Eq 20 plus a rolling-resistance torque e·N·sign(q̇) at the contact.
    Rolling,
    /// Eq 20 with the calibration shape's release angle θ₀ unknown.
    ReleaseAngle,
}

impl Law {
    /// Every law tried.
    pub const ALL: [Law; 4] = [Law::Eq20, Law::Viscous, Law::Rolling, Law::ReleaseAngle];

    /// Short name.
    pub fn slug(self) -> &'static str {
        match self {
            Law::Eq20 => "eq20",
            Law::Viscous => "stribeck-viscous",
            Law::Rolling => "rolling-resistance",
            Law::ReleaseAngle => "eq20-release-angle",
        }
    }

    /// The law, as an equation.
    pub fn label(self) -> &'static str {
        match self {
            Law::Eq20 => "eq 20 (μ_s, μ_k, C_f)",
            Law::Viscous => "Stribeck + viscous μ_v v (μ_s, μ_k, C_f, μ_v)",
            Law::Rolling => "eq 20 + rolling resistance e·N (μ_s, μ_k, C_f, e)",
            Law::ReleaseAngle => "eq 20, release angle unknown (μ_s, μ_k, C_f, θ₀)",
        }
    }

    /// The parameters fitted.
    pub fn params(self) -> Vec<Parameter> {
        let mut p = vec![Parameter::MuS, Parameter::MuK, Parameter::CF];
        match self {
            Law::Eq20 => {}
            Law::Viscous => p.push(Parameter::Viscous),
            Law::Rolling => p.push(Parameter::RollingArm),
            Law::ReleaseAngle => p.push(Parameter::ReleaseAngle),
        }
        p
    }

    /// The parameters that carry over to the other shape (a release angle
    /// belongs to its run, not to the rig).
    fn transfers(self, p: Parameter) -> bool {
        p != Parameter::ReleaseAngle
    }
}

/// One shape's problem and its measured curves.
#[derive(Debug, Clone)]
pub struct Case {
    /// `KS1` or `KS2`.
    pub name: &'static str,
    /// The shape's problem (the paper's coefficients: the calibration's start).
    pub problem: Problem,
    /// Measured x, m (relative to its value at t = 0).
    pub x: Measured,
    /// Measured v, m/s.
    pub v: Measured,
}

impl Case {
    /// A case from a problem and Fig 8's digitised curves: x is taken
    /// relative to its first sample (the platform starts at x = 0; KS2's
    /// mean curve starts at 21.5 mm), both within the run's duration.
    pub fn from_figure(name: &'static str, problem: Problem, fig: &Curves) -> Result<Case> {
        let within = |points: Vec<(f64, f64)>| -> Vec<(f64, f64)> {
            points
                .into_iter()
                .filter(|(t, _)| *t <= problem.duration + 1e-9)
                .collect()
        };
        let x = within(fig.points("x_measured_m"));
        let v = within(fig.points("v_measured_m_s"));
        let x0 = x.first().map_or(0.0, |p| p.1);
        let measured = |pts: &[(f64, f64)], offset: f64, channel: &str| {
            Measured::of_channel(
                pts.iter().map(|p| p.0).collect(),
                pts.iter().map(|p| p.1 - offset).collect(),
                channel,
            )
        };
        Ok(Case {
            name,
            x: measured(&x, x0, "x")?,
            v: measured(&v, 0.0, "v")?,
            problem,
        })
    }
}

/// RMS of a run's channel against a measured curve; past the run's end
/// (the corner touched, or at rest) the last state is held, as in `fit`.
pub fn rms_against(rows: &[TrajectoryRow], measured: &Measured) -> f64 {
    let last = rows
        .last()
        .and_then(|r| r.channel(measured.channel))
        .unwrap_or(f64::NAN);
    let sum: f64 = measured
        .t
        .iter()
        .zip(&measured.value)
        .map(|(t, v)| {
            let d = sample(rows, *t, measured.channel).unwrap_or(last) - v;
            d * d
        })
        .sum();
    (sum / measured.t.len().max(1) as f64).sqrt()
}

/// A run of a case's problem against its measured curves.
#[derive(Debug, Clone)]
pub struct Prediction {
    /// The run's rows.
    pub rows: Vec<TrajectoryRow>,
    /// Why the run ended.
    pub stop: crate::simulate::StopReason,
    /// Travel at the end, m.
    pub x_end: f64,
    /// RMS x, m, against the measured curve.
    pub rms_x: f64,
    /// RMS v, m/s, against the measured curve.
    pub rms_v: f64,
}

fn predict(problem: &Problem, case: &Case) -> Result<Prediction> {
    let out = run_problem(problem, None)?;
    Ok(Prediction {
        rms_x: rms_against(&out.rows, &case.x),
        rms_v: rms_against(&out.rows, &case.v),
        stop: out.summary.stopped.clone(),
        x_end: out.summary.x_end,
        rows: out.rows,
    })
}

/// One calibration and the prediction it makes.
#[derive(Debug, Clone)]
pub struct CrossRow {
    /// The model reading.
    pub reading: Reading,
    /// The friction law.
    pub law: Law,
    /// Calibrated on.
    pub from: &'static str,
    /// Predicted.
    pub to: &'static str,
    /// The calibration, with standard errors and identifiability.
    pub fit: FitReport,
    /// The calibration shape's run at the fitted parameters.
    pub calibrated: Prediction,
    /// The other shape's run with the transferred parameters.
    pub predicted: Prediction,
}

/// Calibrate `law` under `reading` on `from`'s measured x, and predict `to`.
pub fn calibrate_and_predict(
    reading: Reading,
    law: Law,
    from: &Case,
    to: &Case,
) -> Result<CrossRow> {
    let start = reading.apply(&from.problem);
    let fp = FitProblem::new(start, &law.params(), from.x.clone())?;
    let report = fit(&fp, MAX_ITERATIONS)?;
    let values: Vec<f64> = fp
        .params
        .iter()
        .map(|p| report.params[p.name()].value)
        .collect();
    let calibrated_problem = fp.apply(&values);
    let calibrated = predict(&calibrated_problem, from)?;
    // The other shape: its own problem and release angle, the rig's fitted
    // friction carried over.
    let transferred: Vec<(Parameter, f64)> = fp
        .params
        .iter()
        .zip(&values)
        .filter(|(p, _)| law.transfers(**p))
        .map(|(p, v)| (*p, *v))
        .collect();
    let predicted = predict(
        &with_parameters(&reading.apply(&to.problem), &transferred)?,
        to,
    )?;
    Ok(CrossRow {
        reading,
        law,
        from: from.name,
        to: to.name,
        fit: report,
        calibrated,
        predicted,
    })
}

/// The paper's coefficients on one case under one reading.
#[derive(Debug, Clone)]
pub struct Baseline {
    /// The model reading.
    pub reading: Reading,
    /// `KS1` or `KS2`.
    pub case: &'static str,
    /// The run with the paper's coefficients.
    pub prediction: Prediction,
}

/// Everything the cross-validation section reports.
#[derive(Debug, Clone)]
pub struct CrossValidation {
    /// Every calibration that ran.
    pub rows: Vec<CrossRow>,
    /// The paper's coefficients on both shapes.
    pub baselines: Vec<Baseline>,
}

impl CrossValidation {
    /// The row with the lowest predicted RMS x.
    pub fn best(&self) -> Option<&CrossRow> {
        self.rows
            .iter()
            .filter(|r| r.predicted.rms_x.is_finite())
            .min_by(|a, b| a.predicted.rms_x.total_cmp(&b.predicted.rms_x))
    }
}

/// Both directions (KS1 → KS2, KS2 → KS1), both readings, every law, in
/// parallel; calibrations that fail to run are left out of the table.
pub fn cross_validate(ks1: &Case, ks2: &Case) -> Result<CrossValidation> {
    let jobs: Vec<(Reading, Law, &Case, &Case)> = Reading::ALL
        .into_iter()
        .flat_map(|reading| {
            Law::ALL
                .into_iter()
                .flat_map(move |law| [(reading, law, ks1, ks2), (reading, law, ks2, ks1)])
        })
        .collect();
    let rows: Vec<CrossRow> = jobs
        .par_iter()
        .filter_map(|(reading, law, from, to)| calibrate_and_predict(*reading, *law, from, to).ok())
        .collect();
    let mut baselines = Vec::new();
    for reading in Reading::ALL {
        for case in [ks1, ks2] {
            baselines.push(Baseline {
                reading,
                case: case.name,
                prediction: predict(&reading.apply(&case.problem), case)?,
            });
        }
    }
    Ok(CrossValidation { rows, baselines })
}

/// The channel's samples of a run, for plots.
pub fn points(rows: &[TrajectoryRow], channel: Channel) -> Vec<(f64, f64)> {
    rows.iter()
        .filter_map(|r| Some((r.t, r.channel(channel)?)))
        .collect()
}

/// The rig's parameters of the declared model (issue: the rig as built):
/// track friction eq 20 with the dynamic contact load, and the rail friction.
pub const RIG_PARAMS: [Parameter; 4] = [
    Parameter::MuS,
    Parameter::MuK,
    Parameter::CF,
    Parameter::RailFriction,
];

/// Each shape's own unknowns in the declared model: the scale on R, the
/// release angle, and the measurement's time and x offsets.
pub const SHAPE_PARAMS: [Parameter; 4] = [
    Parameter::Scale,
    Parameter::ReleaseAngle,
    Parameter::TimeOffset,
    Parameter::XOffset,
];

/// `problem` under the declared model: the exact Lagrangian model, smooth
/// friction, the track's friction with the dynamic contact load
/// N_c + m_plat g and a rail friction μ_r N_c (its start 0).
pub fn declared(problem: &Problem) -> Problem {
    let mut p = Reading::Exact.apply(problem);
    p.options.contact_load = true;
    p
}

/// RMS of a run against a measured curve with the measurement offsets
/// (τ, δ): the model at t + τ, plus δ; before the release the first state,
/// past the run's end the last (as `fit` compares them).
pub fn rms_shifted(rows: &[TrajectoryRow], measured: &Measured, (tau, delta): (f64, f64)) -> f64 {
    let value = |r: Option<&TrajectoryRow>| {
        r.and_then(|r| r.channel(measured.channel))
            .unwrap_or(f64::NAN)
    };
    let (first, last) = (value(rows.first()), value(rows.last()));
    let start = rows.first().map_or(0.0, |r| r.t);
    let sum: f64 = measured
        .t
        .iter()
        .zip(&measured.value)
        .map(|(t, v)| {
            let at = *t + tau;
            let held = if at < start { first } else { last };
            let d = sample(rows, at, measured.channel).unwrap_or(held) + delta - v;
            d * d
        })
        .sum();
    (sum / measured.t.len().max(1) as f64).sqrt()
}

/// One fit of the declared model to a case, and its run.
#[derive(Debug, Clone)]
pub struct DeclaredFit {
    /// The fit, with standard errors, correlations and identified flags.
    pub fit: FitReport,
    /// The fitted problem.
    pub problem: Problem,
    /// The run at the fitted parameters.
    pub rows: Vec<TrajectoryRow>,
    /// Measurement offsets (τ s, δ m) fitted.
    pub offsets: (f64, f64),
    /// RMS x, m, against the measured curve (with the offsets).
    pub rms_x: f64,
    /// RMS v, m/s, against the measured curve (with τ).
    pub rms_v: f64,
    /// Why the run ended, and the travel then (m).
    pub stop: (&'static str, f64),
}

/// Most iterations of a declared-model fit (eight unknowns): past where the
/// calibrations on the paper's curves end at their own stop (with the
/// secant term, KS2's at a negligible step after ~90, KS1's at first order
/// after ~210; at the old cap of 100 both stopped while still creeping).
const DECLARED_ITERATIONS: usize = 300;

/// Where a calibration of the rig's rail friction starts: the order of the
/// slope of the implied resistance against |q/p| (inverse dynamics).
pub const RAIL_START: f64 = 0.1;

/// Fit `params` of the declared model to `case`'s x from `start`, with the
/// scale and offsets starting at `from` (the values of an earlier stage).
fn declared_fit(
    start: Problem,
    params: &[Parameter],
    case: &Case,
    from: &[(Parameter, f64)],
) -> Result<DeclaredFit> {
    let fp = from.iter().try_fold(
        FitProblem::new(start, params, case.x.clone())?,
        |fp, (p, v)| Ok::<_, crate::error::Error>(fp.start_at(*p, *v)),
    )?;
    let report = fit_with(&fp, DECLARED_ITERATIONS, Curvature::Secant)?;
    let values: Vec<f64> = params
        .iter()
        .map(|p| report.params[p.name()].value)
        .collect();
    let offsets = (
        fp.offset(&values, Parameter::TimeOffset),
        fp.offset(&values, Parameter::XOffset),
    );
    let problem = fp.apply(&values);
    let out = run_problem(&problem, None)?;
    Ok(DeclaredFit {
        rms_x: rms_shifted(&out.rows, &case.x, offsets),
        rms_v: rms_shifted(&out.rows, &case.v, (offsets.0, 0.0)),
        stop: (out.summary.stop, out.summary.x_end),
        rows: out.rows,
        offsets,
        fit: report,
        problem,
    })
}

/// The declared model calibrated on one shape and predicting the other.
#[derive(Debug, Clone)]
pub struct DeclaredRow {
    /// Calibrated on.
    pub from: &'static str,
    /// Predicted.
    pub to: &'static str,
    /// Rig and shape unknowns fitted on `from`.
    pub calibration: DeclaredFit,
    /// `to` as its file has it (s = 1, its θ₀, no offsets), with the rig's
    /// fitted parameters: a prediction with no fitting at all.
    pub as_printed: Prediction,
    /// `to`'s own unknowns (s, θ₀, τ, δ) fitted with the rig's parameters
    /// held at `from`'s: what the transferred resistance predicts once the
    /// other shape's geometry and release are read from its own curve.
    pub refit: DeclaredFit,
}

/// Calibrate the declared model on `from` (rig and shape unknowns, in two
/// stages: its own unknowns first, under the paper's friction), then
/// predict `to` with the rig's parameters: as printed, and with `to`'s own
/// geometry, release and offsets fitted while the rig's stay fixed.
pub fn declared_cross(from: &Case, to: &Case) -> Result<DeclaredRow> {
    // In two stages: the shape's own unknowns under the paper's friction
    // (and μ_rail = RAIL_START), then everything from there.
    let start = with_parameters(
        &declared(&from.problem),
        &[(Parameter::RailFriction, RAIL_START)],
    )?;
    let own = declared_fit(start.clone(), &SHAPE_PARAMS, from, &[])?;
    let value = |p: Parameter| own.fit.params[p.name()].value;
    let stage = with_parameters(
        &start,
        &[(Parameter::ReleaseAngle, value(Parameter::ReleaseAngle))],
    )?;
    let carried =
        [Parameter::Scale, Parameter::TimeOffset, Parameter::XOffset].map(|p| (p, value(p)));
    let all: Vec<Parameter> = RIG_PARAMS.iter().chain(&SHAPE_PARAMS).copied().collect();
    let calibration = declared_fit(stage, &all, from, &carried)?;
    let rig: Vec<(Parameter, f64)> = RIG_PARAMS
        .iter()
        .map(|p| (*p, calibration.fit.params[p.name()].value))
        .collect();
    let target = with_parameters(&declared(&to.problem), &rig)?;
    let as_printed = predict(&target, to)?;
    let refit = refit_own(&target, to)?;
    Ok(DeclaredRow {
        from: from.name,
        to: to.name,
        calibration,
        as_printed,
        refit,
    })
}

/// Release angles a refit starts from, about the file's (rad): the fit of
/// θ₀ has local minima a rad or so apart (KS2 released near its balance).
const REFIT_RELEASES: [f64; 3] = [0.0, -0.3, 0.3];

/// `case`'s own unknowns fitted with the rig's parameters held, from each
/// release in [`REFIT_RELEASES`] (kept on an open shape's range); the best.
fn refit_own(target: &Problem, case: &Case) -> Result<DeclaredFit> {
    let d = crate::shape::Shape::<f64>::domain(&target.shape);
    let mut best: Option<DeclaredFit> = None;
    for shift in REFIT_RELEASES {
        let mut theta0 = target.theta0 + shift;
        if !d.closed {
            theta0 = theta0.clamp(d.from, d.to);
        }
        let start = with_parameters(target, &[(Parameter::ReleaseAngle, theta0)])?;
        let Ok(f) = declared_fit(start, &SHAPE_PARAMS, case, &[]) else {
            continue;
        };
        if best.as_ref().is_none_or(|b| f.fit.rms < b.fit.rms) {
            best = Some(f);
        }
    }
    best.ok_or_else(|| crate::error::Error::Numerical(format!("no refit of {} ran", case.name)))
}

/// Both directions of the declared model, in parallel.
pub fn declared_both(ks1: &Case, ks2: &Case) -> Result<Vec<DeclaredRow>> {
    [(ks1, ks2), (ks2, ks1)]
        .par_iter()
        .map(|(from, to)| declared_cross(from, to))
        .collect()
}
