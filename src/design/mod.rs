//! Inverse design: the shape that makes a target motion, under manufacturing
//! constraints (ln R spline → forward model on duals → Gauss–Newton SQP).

mod admissible;
pub mod build;
mod continuation;
pub mod designed;
pub mod determined;
pub mod horizon;
mod integral;
pub mod kinds;
mod prepared;
pub mod problem;
pub mod report;
pub mod robust;
mod staged;
pub mod staging;
mod start;
mod summary;
pub mod tolerance;
pub mod warm_start;

pub use crate::spec::DesignSpec;
pub use build::build_design;
pub use designed::DesignedRuns;
pub use determined::Determined;
pub use kinds::{ConstraintKind, ConstraintUnit, ErrorUnit};
pub use prepared::{choose_start, prepare, Prepared};
pub use problem::{DesignProblem, Scenario, Target, TargetKind};
pub use staging::StageUnits;
pub use start::{Start, StartObjectives};
pub use summary::{
    describe_error, ConstraintReport, DesignOutcome, DesignSummary, ScenarioReport, StartReport,
};

use std::time::Instant;

use rayon::prelude::*;

use crate::error::Result;
use crate::optim::{self, rms as residual_rms, LeastSquares, Observer, Outcome, Settings};
use crate::shape::{AnyShape, LogSpline, ShapeSpec, SplineSpec};
use staged::rank;
use summary::{summarise, SummaryContext};

/// The i-th start: the given one for i = 0, then ln R ± 0.1 cos(mθ_j + φ_i)
/// on the knots (m cycling 1, 2, 3; φ_i by the golden angle), so the
/// perturbations are smooth, deterministic and spread in phase.
fn start_point(design: &DesignProblem, p0: &[f64], i: usize) -> (Vec<f64>, String) {
    if i == 0 {
        return (p0.to_vec(), "the given start".into());
    }
    let m = 1 + ((i - 1) / 2) % 3;
    let sign = if i % 2 == 1 { 1.0 } else { -1.0 };
    let phase = i as f64 * 2.399_963_229_728_653;
    let mut p = p0.to_vec();
    for (j, theta) in design.basis.knots().iter().enumerate() {
        p[j] += sign * 0.1 * (m as f64 * theta + phase).cos();
    }
    let label = format!(
        "start {i}: ln R {} 0.1 cos({m}θ + {:.3})",
        if sign > 0.0 { "+" } else { "−" },
        phase % std::f64::consts::TAU
    );
    (p, label)
}

/// Solve from one start: directly (with the integrated stages for targets
/// on an acceleration and the knot continuation for fine splines), then,
/// if that missed its tolerance, along the horizon continuation
/// ([`horizon`]), keeping the better.
fn solve_one(
    design: &DesignProblem,
    p0: &[f64],
    settings: &Settings,
    mut observer: impl Observer,
) -> Outcome {
    let direct =
        continuation::solve_continued(design, p0, settings, staged::Offset(&mut observer, 0));
    if design.robust.is_some() {
        // A sampled measure has no tolerance within reach to rescue: the
        // horizon windows would only spend the samples' runs again.
        return direct;
    }
    horizon::after_a_miss(design, p0, settings, direct, observer)
}

/// Solve from `count` starts, the first on this thread under the observer,
/// the others in parallel; keep the best feasible outcome (the least
/// infeasible if none is), ties to the earlier start.
fn solve_from_starts(
    design: &DesignProblem,
    p0: &[f64],
    settings: &Settings,
    count: usize,
    observer: impl Observer,
) -> (Outcome, Vec<StartReport>) {
    if count <= 1 {
        return (solve_one(design, p0, settings, observer), Vec::new());
    }
    let points: Vec<(Vec<f64>, String)> = (0..count).map(|i| start_point(design, p0, i)).collect();
    // The observer need not be Send: the first start stays on this thread
    // while one helper thread runs the others on rayon's pool.
    // The helper works under this thread's cancellation flag and pool.
    let carried = crate::cancel::carry();
    let (first, rest) = std::thread::scope(|scope| {
        let rest = scope.spawn(|| {
            carried.run(|| {
                points[1..]
                    .par_iter()
                    .panic_fuse() // a cancelled solve skips the starts left
                    .map(|(p, _)| solve_one(design, p, settings, optim::Silent))
                    .collect::<Vec<Outcome>>()
            })
        });
        let first = solve_one(design, &points[0].0, settings, observer);
        (first, rest.join())
    });
    let mut outcomes = vec![first];
    match rest {
        Ok(rest) => outcomes.extend(rest),
        Err(panic) => std::panic::resume_unwind(panic),
    }
    let tol = settings.feasibility_tolerance;
    let feasible = |o: &Outcome| o.constraints.violation() <= tol && o.objective.is_finite();
    let kept = (0..count)
        .min_by(|&a, &b| rank(&outcomes[a], &outcomes[b], tol).then(a.cmp(&b)))
        .unwrap_or(0);
    let reports = outcomes
        .iter()
        .zip(&points)
        .enumerate()
        .map(|(i, (o, (_, label)))| StartReport {
            label: label.clone(),
            objective_final: o.objective,
            rms: residual_rms(&o.residuals),
            stop: o.stop.tag().to_string(),
            iterations: o.iterations,
            feasible: feasible(o),
            kept: i == kept,
        })
        .collect();
    let best = outcomes.into_iter().nth(kept).expect("kept is an index");
    (best, reports)
}

impl DesignProblem {
    /// The solver's settings: as validated from the design section, or,
    /// with only static targets (linear least squares in ln R), one
    /// unrestricted, undamped step.
    pub fn solver_settings(&self) -> Settings {
        if self.dynamic {
            self.settings
        } else {
            Settings {
                max_step: 1e6,
                initial_damping: 1e-12,
                ..self.settings
            }
        }
    }

    /// The finished shape as a shape definition (knot angles and radii).
    pub fn shape_spec(&self, p: &[f64]) -> ShapeSpec {
        let r = p[..self.knots()].iter().map(|v| v.exp()).collect();
        let periodic = self.basis.period().is_some();
        ShapeSpec {
            spline: Some(SplineSpec {
                theta: self.basis.knots().to_vec(),
                r,
                periodic,
            }),
            ..Default::default()
        }
    }

    /// Residuals of one scenario alone at any point p (simulated: a design's
    /// own result reads them from its residuals, [`Self::case_residuals`]).
    pub fn residuals_for(&self, scenario: &Scenario, p: &[f64]) -> Vec<f64> {
        let mut r = self.scenario_residuals(&scenario.setup, p);
        r.extend(self.force_residuals(p));
        r
    }
}

/// A design run end to end ([`run_spec`]): the prepared design, its
/// outcome and the designed shape's run as written (trajectory.csv).
pub struct Designed {
    /// The built design problem, its section as written and its start.
    pub prepared: Prepared,
    /// The solve's outcome and summary.
    pub outcome: DesignOutcome,
    /// The designed shape's run under the problem's own load, as written.
    pub trajectory: crate::trajectory::SimOutput,
}

/// The one design pipeline, run by the CLI, the batch, Python and the
/// tests: build the problem's design section (from `origin`) and choose the
/// start ([`prepare`]), solve under the observer that `observe` makes from
/// the prepared design (it may read the design's units or iteration cap),
/// and add every output to `output` ([`report::write_design`]); publishing
/// `output` is the caller's.
pub fn run_spec<O: Observer>(
    problem: &crate::problem::Problem,
    design: Option<DesignSpec>,
    origin: &str,
    observe: impl FnOnce(&Prepared) -> O,
    output: &mut crate::output::Output,
) -> Result<Designed> {
    let prepared = prepare(problem, design, origin)?;
    let observer = observe(&prepared);
    let outcome = solve_prepared(&prepared, observer)?;
    let trajectory = report::write_design(output, &prepared, &outcome)?;
    Ok(Designed {
        prepared,
        outcome,
        trajectory,
    })
}

/// Solve a prepared design, reporting each iteration to `observer`.
pub fn solve_prepared(prepared: &Prepared, observer: impl Observer) -> Result<DesignOutcome> {
    let start = &prepared.start;
    run_design(
        &prepared.design,
        start.p.clone(),
        &start.label,
        start.objectives,
        observer,
    )
}

/// Run a design from the start parameters, reporting each iteration.
/// `objectives` are ½‖r‖² at the problem's shape and (if made) at the warm start.
pub fn run_design(
    design: &DesignProblem,
    p0: Vec<f64>,
    start: &str,
    objectives: StartObjectives,
    observer: impl Observer,
) -> Result<DesignOutcome> {
    let clock = Instant::now();
    let settings = design.solver_settings();
    let (result, starts) = solve_from_starts(design, &p0, &settings, design.starts, observer);
    let wall_s = clock.elapsed().as_secs_f64();
    // Each load case simulated once more, at the solution; nothing after
    // this simulates again (but a robust design's nominal residuals and the
    // as-built check, which run the shape under other inputs).
    let runs = DesignedRuns::simulate(design, &result.p);
    let nominal_residuals = match &design.robust {
        Some(_) => design.nominal().residuals(&result.p),
        None => result.residuals.clone(),
    };
    let shape_spec = design.shape_spec(&result.p);
    let shape = AnyShape::Spline(LogSpline::new(
        design.basis.clone(),
        result.p[..design.knots()].to_vec(),
    ));
    let as_built = as_built(design, &shape, &result.p)?;
    let context = SummaryContext {
        settings: &settings,
        start,
        objectives,
        starts,
        wall_s,
        runs: &runs,
        nominal_residuals: &nominal_residuals,
        as_built: as_built.as_ref().map(|a| &a.report),
    };
    let summary = summarise(design, &result, context);
    Ok(DesignOutcome {
        summary,
        p: result.p.clone(),
        shape,
        shape_spec,
        result,
        nominal_residuals,
        runs,
        as_built,
    })
}

/// The designed shape under a fresh set of the problem's uncertain inputs
/// (set 1: not the samples a robust objective was optimised on), when the
/// problem has an uncertainty section.
fn as_built(
    design: &DesignProblem,
    shape: &AnyShape,
    p: &[f64],
) -> Result<Option<tolerance::Analysis>> {
    let Some(uncertainty) = design.problem.uncertainty.clone() else {
        return Ok(None);
    };
    let subject = tolerance::Subject::of_design(
        design.nominal(),
        shape.clone(),
        design.release(p),
        uncertainty,
    );
    tolerance::analyse(&subject, 1, &|| {}).map(Some)
}
