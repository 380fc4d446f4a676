//! Inverse design: the shape that makes a target motion, under manufacturing
//! constraints (ln R spline → forward model on duals → Gauss–Newton SQP).

mod admissible;
pub mod build;
mod continuation;
pub mod designed;
pub mod determined;
pub mod horizon;
pub mod kinds;
pub mod problem;
pub mod report;
pub mod robust;
mod staged;
pub mod staging;
pub mod tolerance;
pub mod warm_start;

pub use crate::spec::DesignSpec;
pub use build::build_design;
pub use designed::DesignedRuns;
pub use determined::Determined;
pub use kinds::{ConstraintKind, ConstraintUnit, ErrorUnit};
pub use problem::{DesignProblem, Scenario, StageUnits, Target, TargetKind};

use std::time::Instant;

use rayon::prelude::*;

use serde::Serialize;

use crate::error::Result;
use crate::optim::{
    self, rms as residual_rms, LeastSquares, Observer, Outcome, Settings, SolveStop,
};
use crate::shape::{AnyShape, LogSpline, ShapeSpec, SplineSpec};

/// One constraint group's worst value at the solution.
#[derive(Debug, Clone, Serialize)]
pub struct ConstraintReport {
    /// The constraint group (`r_min`, `r_max`, `convex`, …).
    pub name: String,
    /// The raw margin: the smallest g over the group (≥ 0 means met), as the
    /// solver sees it: ln(R/r_min), ln(r_max/R), (R² + 2R'² − RR'')/R² −
    /// margin, (1 + S'²)^{3/2} − (tool/R)(1 + S'² − S''), (max − m)/max, or
    /// −|ln R − ln r| for a fixed radius.
    pub worst: f64,
    /// Angle (rad) where it is worst, if the group is over angles.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub at_theta: Option<f64>,
    /// Met within the feasibility tolerance.
    pub ok: bool,
    /// Active at the solution with a positive multiplier.
    pub binding: bool,
    /// What the constraint bounds, in words (`smallest radius`, …).
    pub quantity: String,
    /// That quantity at the worst point, in `unit`.
    pub value: f64,
    /// Its limit, in `unit`.
    pub limit: f64,
    /// The unit of `value` and `limit` (mm, kg, or 1 for a ratio).
    pub unit: ConstraintUnit,
}

impl ConstraintReport {
    /// "smallest radius 35.0 mm (limit 20.0 mm) at θ = 0.00 rad".
    pub fn describe(&self) -> String {
        let unit = match self.unit {
            ConstraintUnit::Ratio => String::new(),
            u => format!(" {}", u.as_str()),
        };
        format!(
            "{} {}{unit} (limit {}{unit}){}",
            self.quantity,
            short(self.value),
            short(self.limit),
            self.at_theta
                .map_or(String::new(), |t| format!(" at θ = {t:.2} rad"))
        )
    }
}

/// A number to four significant digits, plainly written where it can be.
fn short(v: f64) -> String {
    if !v.is_finite() || (v != 0.0 && (v.abs() >= 1e5 || v.abs() < 1e-3)) {
        return format!("{v:.3e}");
    }
    let decimals = if v == 0.0 {
        0
    } else {
        (3 - v.abs().log10().floor() as i32).max(0) as usize
    };
    let s = format!("{v:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// What a design run reports.
#[derive(Debug, Clone, Serialize)]
pub struct DesignSummary {
    /// The problem's name.
    pub name: String,
    /// The solver stopped at a point that meets its convergence test (target
    /// reached or first-order stationary) with the constraints met.
    pub converged: bool,
    /// The RMS error is within `rms_tolerance` with the constraints met.
    pub target_met: bool,
    /// Why the solver stopped: a code (`target_reached`, `stationary`, …,
    /// as in fit's and simulate's `stop`).
    pub stop: String,
    /// Why the solver stopped, in words.
    pub stop_message: String,
    /// RMS target error, in `rms_unit`.
    pub rms_error: f64,
    /// The RMS error at which the solver stops, in `rms_unit`.
    pub rms_tolerance: f64,
    /// The unit of `rms_error` and `rms_tolerance`: the targets' channel
    /// unit ("m", "m/s", "rad", …) when every target is one channel at weight
    /// 1; otherwise "weighted" (each residual is its channel's SI unit times
    /// its target's weight).
    pub rms_unit: ErrorUnit,
    /// ½‖r‖² at the problem's own shape.
    pub objective_initial: f64,
    /// ½‖r‖² at the warm start from the KS equation, if one was made.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub objective_warm_start: Option<f64>,
    /// ½‖r‖² where the solver started (the better of the two).
    pub objective_start: f64,
    /// ½‖r‖² at the result.
    pub objective_final: f64,
    /// Which start was used (`the problem's shape at the knots`, `warm start …`).
    pub start: String,
    /// Linearisations a step was tried from.
    pub iterations: usize,
    /// Forward simulations, counted as the solver counts them (residual
    /// evaluations, each running every load case), then the designed
    /// shape's runs after the solve: one more (two when the problem's own
    /// load is not a load case; [`DesignedRuns::evaluations`]).
    pub forward_sims: usize,
    /// Jacobian evaluations.
    pub jacobians: usize,
    /// QPs solved (steps where a constraint was within reach).
    pub qps: usize,
    /// Scaled gradient of the Lagrangian at the solution (0 at a stationary point).
    pub stationarity: f64,
    /// Wall time of the solve, s.
    pub wall_s: f64,
    /// Spline knots in ln R.
    pub knots: usize,
    /// Whether the wheel is closed (period 2π).
    pub periodic: bool,
    /// The optimised release angle, rad, when it was a design variable.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub release_angle: Option<f64>,
    /// The plate's mass at the result, kg, by the problem's quadrature: the
    /// one mass every output prints (the max_mass constraint's value, the
    /// report, simulation.json and cohort.csv).
    pub plate_mass_kg: f64,
    /// Every constraint met at the result.
    pub constraints_ok: bool,
    /// Each constraint group's worst value at the result.
    pub constraints: Vec<ConstraintReport>,
    /// The RMS error of each load case at the result.
    pub scenarios: Vec<ScenarioReport>,
    /// Every start of a multi-start solve (`solver.starts` > 1), the kept one marked.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub starts: Vec<StartReport>,
    /// Which part of the shape the targets determine, and what fixed the rest.
    pub determined: Determined,
    /// A robust design's objective: its measure, samples, and the measure's
    /// and the nominal RMS at the result (`rms_error` is the measure's).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub robust: Option<robust::RobustReport>,
    /// The designed shape under a fresh set of the problem's uncertain
    /// inputs (when it has an uncertainty section): quantiles of the RMS
    /// error and the three strongest inputs.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub as_built: Option<tolerance::AsBuilt>,
}

/// One start of a multi-start solve.
#[derive(Debug, Clone, Serialize)]
pub struct StartReport {
    /// Where it started.
    pub label: String,
    /// ½‖r‖² where it ended.
    pub objective_final: f64,
    /// RMS target error where it ended, in the targets' units.
    pub rms_error: f64,
    /// Its stop reason (tag).
    pub stop: String,
    /// Solver iterations of this start.
    pub iterations: usize,
    /// Whether it ended with the constraints met.
    pub feasible: bool,
    /// Whether it is the result kept.
    pub kept: bool,
}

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
            rms_error: residual_rms(&o.residuals),
            stop: o.stop.tag().to_string(),
            iterations: o.iterations,
            feasible: feasible(o),
            kept: i == kept,
        })
        .collect();
    let best = outcomes.into_iter().nth(kept).expect("kept is an index");
    (best, reports)
}

/// How two outcomes of one design compare: a feasible one before an
/// infeasible one, then the lower objective among feasible ones, the lower
/// violation among infeasible ones.
fn rank(a: &Outcome, b: &Outcome, tolerance: f64) -> std::cmp::Ordering {
    use std::cmp::Ordering;
    let feasible = |o: &Outcome| o.constraints.violation() <= tolerance && o.objective.is_finite();
    match (feasible(a), feasible(b)) {
        (true, false) => Ordering::Less,
        (false, true) => Ordering::Greater,
        (true, true) => a.objective.total_cmp(&b.objective),
        (false, false) => a
            .constraints
            .violation()
            .total_cmp(&b.constraints.violation()),
    }
}

/// Per-scenario RMS at the solution.
#[derive(Debug, Clone, Serialize)]
pub struct ScenarioReport {
    /// The load case's name.
    pub name: String,
    /// Its weight in the objective.
    pub weight: f64,
    /// RMS target error of this load case, in the targets' units.
    pub rms_error: f64,
}

/// The result of a design run.
pub struct DesignOutcome {
    /// What the run reports (written as summary.json).
    pub summary: DesignSummary,
    /// The solution: ln R at the knots (then the release angle, if designed).
    pub p: Vec<f64>,
    /// The designed shape.
    pub shape: AnyShape,
    /// The designed shape as a shape definition (knot angles and radii).
    pub shape_spec: ShapeSpec,
    /// The solver's outcome: its history, work and stop reason.
    pub result: Outcome,
    /// The residuals of the problem as written at the solution, laid out as
    /// [`DesignProblem::case_residuals`] reads them: the solver's own, or,
    /// for a robust design, a run of each load case with no input changed.
    pub nominal_residuals: Vec<f64>,
    /// The designed shape's runs, each made once after the solve.
    pub runs: DesignedRuns,
    /// The designed shape under a fresh set of the uncertain inputs.
    pub as_built: Option<tolerance::Analysis>,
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

    /// A constraint's physical value at angle θ of the designed shape (in
    /// [`ConstraintKind::unit`]): what its raw margin means. Groups over
    /// angles always have θ; the plate mass (`plate_mass`, kg) has none.
    fn physical(
        &self,
        kind: ConstraintKind,
        shape: &LogSpline<f64>,
        theta: Option<f64>,
        plate_mass: f64,
    ) -> f64 {
        let at = theta.map(|t| crate::shape::Shape::<f64>::radius(shape, t));
        match kind {
            ConstraintKind::RMin(_)
            | ConstraintKind::RMax(_)
            | ConstraintKind::FixedRadius { .. } => at.map_or(f64::NAN, |r| r.r * 1e3),
            ConstraintKind::Convex(_) => at.map_or(f64::NAN, |r| {
                crate::geometry::convexity_numerator(&r) / (r.r * r.r)
            }),
            ConstraintKind::MinCurvatureRadius(_) => at.map_or(f64::NAN, |r| {
                let w = r.r * r.r + r.dr * r.dr;
                w * w.sqrt() / crate::geometry::convexity_numerator(&r) * 1e3
            }),
            ConstraintKind::MaxMass(_) => plate_mass,
        }
    }

    fn reports(&self, result: &Outcome, plate_mass: f64) -> Vec<ConstraintReport> {
        let c = &result.constraints;
        let shape = self.shape(&result.p);
        let mut out: Vec<ConstraintReport> = c
            .groups
            .iter()
            .zip(&self.constraint_kinds)
            .map(|(group, &kind)| {
                let (start, len) = (&group.start, &group.len);
                let (k, worst) = c.ineq[*start..start + len].iter().enumerate().fold(
                    (0, f64::MAX),
                    |acc, (k, v)| if *v < acc.1 { (k, *v) } else { acc },
                );
                let angle =
                    (*len == self.constraint_angles.len()).then(|| self.constraint_angles[k]);
                let binding = result
                    .binding
                    .iter()
                    .any(|b| *b >= *start && *b < start + len);
                ConstraintReport {
                    name: group.name.clone(),
                    worst,
                    at_theta: angle,
                    ok: worst >= -1e-9,
                    binding,
                    quantity: kind.quantity().into(),
                    value: self.physical(kind, &shape, angle, plate_mass),
                    limit: kind.limit(),
                    unit: kind.unit(),
                }
            })
            .collect();
        let fixed = ConstraintKind::equalities(&self.constraints);
        for (i, (h, &kind)) in c.eq.iter().zip(&fixed).enumerate() {
            let ConstraintKind::FixedRadius { theta, .. } = kind else {
                continue;
            };
            out.push(ConstraintReport {
                name: format!("{}[{i}]", kind.name()),
                worst: -h.abs(),
                at_theta: Some(theta),
                ok: h.abs() <= 1e-9,
                binding: true,
                quantity: kind.quantity().into(),
                value: self.physical(kind, &shape, Some(theta), plate_mass),
                limit: kind.limit(),
                unit: kind.unit(),
            });
        }
        out
    }
}

/// Where a design starts: parameters, a label, and ½‖r‖² at the problem's
/// shape and at the warm start (when asked for one).
pub struct Start {
    /// The parameters: ln R at the knots (then the release angle, if designed).
    pub p: Vec<f64>,
    /// What the start is, in words.
    pub label: String,
    /// ½‖r‖² at the problem's shape and at the warm start (when made).
    pub objectives: StartObjectives,
}

/// ½‖r‖² where a design could start, as the choice of start measured them
/// (none when no warm start was asked for: the solver measures the start).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StartObjectives {
    /// At the problem's own shape.
    pub shape: Option<f64>,
    /// At the warm start from the KS equation (None: not made, or its run failed).
    pub warm_start: Option<f64>,
}

/// A problem's design, ready to solve: the built design problem, its
/// section as written, and the start chosen.
pub struct Prepared {
    /// The built design problem.
    pub design: DesignProblem,
    /// The design section as written.
    pub spec: DesignSpec,
    /// The start chosen.
    pub start: Start,
}

/// Build a problem's design section (from `origin`) and choose the start.
pub fn prepare(
    problem: &crate::problem::Problem,
    design: Option<DesignSpec>,
    origin: &str,
) -> Result<Prepared> {
    let spec = design
        .ok_or_else(|| crate::error::Error::input(origin, "design", "expected a design section"))?;
    let (design, p0) = build_design(problem, &spec, origin)?;
    let start = admissible::rolling_start(&design, choose_start(&design, &spec, p0));
    admissible::refuse_hollow(&design, &start, origin)?;
    Ok(Prepared {
        design,
        spec,
        start,
    })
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

/// The problem's shape at the knots, or the KS-equation warm start when
/// asked for and better (with no more constraint violation).
pub fn choose_start(design: &DesignProblem, spec: &DesignSpec, p0: Vec<f64>) -> Start {
    let objective = |p: &[f64]| 0.5 * design.residuals(p).iter().map(|r| r * r).sum::<f64>();
    if spec.initial == crate::spec::design::Initial::WarmStart {
        if let Some(w) = warm_start::warm_start(design, &p0) {
            let (f0, fw) = (objective(&p0), objective(&w));
            // A warm start whose run fails (NaN) is no start: it is not reported.
            let objectives = StartObjectives {
                shape: Some(f0),
                warm_start: fw.is_finite().then_some(fw),
            };
            if fw < f0
                && design.constraints(&w).violation() <= design.constraints(&p0).violation() + 1e-12
            {
                return Start {
                    p: w,
                    label: "warm start from the KS equation".into(),
                    objectives,
                };
            }
            return Start {
                p: p0,
                label: "the problem's shape at the knots (better than the warm start)".into(),
                objectives,
            };
        }
    }
    Start {
        p: p0,
        label: "the problem's shape at the knots".into(),
        objectives: StartObjectives::default(),
    }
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

/// What the summary is made from besides the design and the solver's outcome.
struct SummaryContext<'a> {
    settings: &'a Settings,
    start: &'a str,
    objectives: StartObjectives,
    starts: Vec<StartReport>,
    wall_s: f64,
    runs: &'a DesignedRuns,
    nominal_residuals: &'a [f64],
    as_built: Option<&'a tolerance::ToleranceReport>,
}

/// The summary of a solved design (summary.json).
fn summarise(design: &DesignProblem, result: &Outcome, c: SummaryContext) -> DesignSummary {
    let settings = c.settings;
    let determined = determined::determined(design, &c.runs.cases, Some(&result.jacobian));
    let plate_mass_kg = design.plate_properties(&design.shape(&result.p)).mass;
    let constraints = design.reports(result, plate_mass_kg);
    let constraints_ok = constraints.iter().all(|c| c.ok);
    // A robust design's error is its measure's (what the solver minimised).
    let rms_error = residual_rms(&result.residuals);
    let robust = design.robust.as_ref().map(|r| {
        r.report(
            rms_error,
            residual_rms(c.nominal_residuals),
            design.scenarios.len(),
        )
    });
    let converged = result.converged(settings.feasibility_tolerance);
    let target_met = rms_error <= settings.rms_tolerance && constraints_ok;
    let stop_message = describe_stop(
        result,
        (result.stop == SolveStop::Insensitive)
            .then(|| admissible::held_words(design, &result.p))
            .flatten(),
        &constraints,
        rms_error,
        settings.rms_tolerance,
        design.error_unit(),
    );
    let scenarios = design
        .scenarios
        .iter()
        .enumerate()
        .map(|(i, s)| ScenarioReport {
            name: s.name.clone(),
            weight: s.weight,
            rms_error: residual_rms(&design.case_residuals(c.nominal_residuals, i)),
        })
        .collect();
    let starts = c.starts;
    DesignSummary {
        name: design.problem.name.clone(),
        converged,
        target_met,
        stop_message,
        stop: result.stop.tag().to_string(),
        rms_error,
        rms_tolerance: settings.rms_tolerance,
        rms_unit: design.error_unit(),
        objective_initial: c.objectives.shape.unwrap_or(result.objective_initial),
        objective_warm_start: c.objectives.warm_start,
        objective_start: result.objective_initial,
        objective_final: result.objective,
        // The start the kept result came from (a multi-start may keep a perturbation).
        start: match starts.iter().position(|s| s.kept) {
            Some(k) if k > 0 => format!("{}, perturbed as {}", c.start, starts[k].label),
            _ => c.start.to_string(),
        },
        iterations: result.iterations,
        forward_sims: result.work.residuals + c.runs.evaluations(),
        jacobians: result.work.jacobians,
        qps: result.work.qps,
        stationarity: result.stationarity,
        wall_s: c.wall_s,
        knots: design.knots(),
        periodic: design.basis.period().is_some(),
        release_angle: design.release_angle.then(|| design.release(&result.p)),
        plate_mass_kg,
        constraints_ok,
        constraints,
        scenarios,
        starts,
        determined,
        robust,
        as_built: c.as_built.map(tolerance::AsBuilt::of),
    }
}

impl DesignProblem {
    /// Residuals of one scenario alone at any point p (simulated: a design's
    /// own result reads them from its residuals, [`Self::case_residuals`]).
    pub fn residuals_for(&self, scenario: &Scenario, p: &[f64]) -> Vec<f64> {
        let mut r = self.scenario_residuals(&scenario.setup, p);
        r.extend(self.force_residuals(p));
        r
    }
}

fn describe_stop(
    result: &Outcome,
    words: Option<String>,
    constraints: &[ConstraintReport],
    rms: f64,
    tolerance: f64,
    unit: ErrorUnit,
) -> String {
    let (rms_text, tol_text) = (unit.describe(rms), unit.describe(tolerance));
    let binding: Vec<String> = constraints
        .iter()
        .filter(|c| c.binding)
        .map(|c| match c.at_theta {
            Some(t) => format!("{} (at θ = {t:.3} rad)", c.name),
            None => c.name.clone(),
        })
        .collect();
    let bound = if binding.is_empty() {
        String::new()
    } else {
        format!("; binding constraint: {}", binding.join(", "))
    };
    let against = if result.stop == SolveStop::TargetReached {
        format!("RMS error {rms_text} ≤ {tol_text}")
    } else if tolerance == 0.0 {
        format!("RMS error {rms_text}")
    } else if rms <= tolerance {
        format!("RMS error {rms_text} (target {tol_text} met)")
    } else {
        format!("RMS error {rms_text} (target {tol_text} not met)")
    };
    let words = words.unwrap_or_else(|| result.stop.to_string());
    format!("{words}: {against}{bound}")
}

/// An RMS target error as a person reads it: mm for travel, degrees beside
/// radians, the SI unit otherwise; `unit` is [`DesignSummary::rms_unit`].
pub fn describe_error(value: f64, unit: &ErrorUnit) -> String {
    unit.describe(value)
}
