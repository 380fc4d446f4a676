//! What a design run reports (summary.json): the RMS error against the
//! tolerance, each constraint group at its worst, each load case and start,
//! and how the summary is made from the solver's outcome.

use serde::Serialize;

use super::designed::DesignedRuns;
use super::determined::{self, Determined};
use super::kinds::{ConstraintKind, ConstraintUnit, ErrorUnit};
use super::problem::DesignProblem;
use super::start::StartObjectives;
use super::{robust, tolerance};
use crate::optim::{rms as residual_rms, Outcome, Settings, SolveStop};
use crate::shape::{AnyShape, LogSpline, ShapeSpec};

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
    pub rms: f64,
    /// The RMS error at which the solver stops, in `rms_unit`.
    pub rms_tolerance: f64,
    /// The unit of `rms` and `rms_tolerance`: the targets' channel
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
    /// and the nominal RMS at the result (`rms` is the measure's).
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
    pub rms: f64,
    /// Its stop reason (tag).
    pub stop: String,
    /// Solver iterations of this start.
    pub iterations: usize,
    /// Whether it ended with the constraints met.
    pub feasible: bool,
    /// Whether it is the result kept.
    pub kept: bool,
}

/// Per-scenario RMS at the solution.
#[derive(Debug, Clone, Serialize)]
pub struct ScenarioReport {
    /// The load case's name.
    pub name: String,
    /// Its weight in the objective.
    pub weight: f64,
    /// RMS target error of this load case, in the targets' units.
    pub rms: f64,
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

/// What the summary is made from besides the design and the solver's outcome.
pub(super) struct SummaryContext<'a> {
    pub(super) settings: &'a Settings,
    pub(super) start: &'a str,
    pub(super) objectives: StartObjectives,
    pub(super) starts: Vec<StartReport>,
    pub(super) wall_s: f64,
    pub(super) runs: &'a DesignedRuns,
    pub(super) nominal_residuals: &'a [f64],
    pub(super) as_built: Option<&'a tolerance::ToleranceReport>,
}

/// The summary of a solved design (summary.json).
pub(super) fn summarise(
    design: &DesignProblem,
    result: &Outcome,
    c: SummaryContext,
) -> DesignSummary {
    let settings = c.settings;
    let determined = determined::determined(design, &c.runs.cases, Some(&result.jacobian));
    let plate_mass_kg = design.plate_properties(&design.shape(&result.p)).mass;
    let constraints = design.reports(result, plate_mass_kg);
    let constraints_ok = constraints.iter().all(|c| c.ok);
    // A robust design's error is its measure's (what the solver minimised).
    let rms = residual_rms(&result.residuals);
    let robust = design.robust.as_ref().map(|r| {
        r.report(
            rms,
            residual_rms(c.nominal_residuals),
            design.scenarios.len(),
        )
    });
    let converged = result.converged(settings.feasibility_tolerance);
    let target_met = rms <= settings.rms_tolerance && constraints_ok;
    let stop_message = describe_stop(
        result,
        (result.stop == SolveStop::Insensitive)
            .then(|| super::admissible::held_words(design, &result.p))
            .flatten(),
        &constraints,
        rms,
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
            rms: residual_rms(&design.case_residuals(c.nominal_residuals, i)),
        })
        .collect();
    let starts = c.starts;
    DesignSummary {
        name: design.problem.name.clone(),
        converged,
        target_met,
        stop_message,
        stop: result.stop.tag().to_string(),
        rms,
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
