//! Which part of a designed shape the targets determine, and which part the
//! damping and the constraints fixed: what a user needs to know about the
//! wheel they cut (the contact only ever touches the arc it sweeps).

use nalgebra::DMatrix;
use serde::Serialize;

use super::problem::{DesignProblem, TargetKind};
use crate::simulate::Run;

/// The arc of contact angles one load case swept at the solution.
#[derive(Debug, Clone, Serialize)]
pub struct Swept {
    /// The load case.
    pub scenario: String,
    /// Smallest and largest contact angle θ over the run (rad, unwrapped).
    pub from: f64,
    /// See `from`.
    pub to: f64,
}

/// What the targets determine.
#[derive(Debug, Clone, Serialize)]
pub struct Determined {
    /// The θ ranges the contact swept (for static force targets: the angles
    /// of the targets).
    pub swept: Vec<Swept>,
    /// Knot angles (rad) whose ln R the targets reach: inside a swept range
    /// or one knot spacing from it (a cubic piece spans neighbouring knots).
    pub knots_shaped: Vec<f64>,
    /// Knot angles the targets do not reach: their radii come from the
    /// start, moved only through the plate's inertia and the constraints.
    pub knots_free: Vec<f64>,
    /// Singular values of the residual Jacobian at the last linearisation,
    /// largest first, each relative to the largest.
    pub singular_values: Vec<f64>,
    /// Directions with a relative singular value below 1e-6: the targets
    /// do not fix them.
    pub undetermined_directions: usize,
    /// How the undetermined part was fixed.
    pub held_by: String,
}

/// Below this relative singular value a direction counts as undetermined.
const UNDETERMINED: f64 = 1e-6;

/// The arcs each load case's run swept at the target times and its end,
/// then the angles of the static force targets.
fn swept(design: &DesignProblem, runs: &[Run<f64>]) -> Vec<Swept> {
    let mut swept = Vec::new();
    if design.dynamic {
        for (s, run) in design.scenarios.iter().zip(runs) {
            let at_target = |t: f64| {
                let i = design.times.partition_point(|x| *x < t - 1e-9);
                design.times.get(i).is_some_and(|x| (x - t).abs() < 1e-9)
            };
            let angles = run
                .samples
                .iter()
                .filter(|x| at_target(x.t))
                .chain(std::iter::once(&run.end))
                .map(|x| x.y[0]);
            let (from, to) = angles.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), t| {
                (a.min(t), b.max(t))
            });
            if from.is_finite() && to.is_finite() {
                swept.push(Swept {
                    scenario: s.name.clone(),
                    from,
                    to,
                });
            }
        }
    }
    for t in &design.targets {
        if let TargetKind::Force { angles, .. } = &t.kind {
            let (from, to) = angles
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), t| {
                    (a.min(*t), b.max(*t))
                });
            if from.is_finite() {
                swept.push(Swept {
                    scenario: "force target".into(),
                    from,
                    to,
                });
            }
        }
    }
    swept
}

/// The analysis from the designed runs (one per load case, in the
/// scenarios' order: [`DesignedRuns::cases`](super::designed::DesignedRuns))
/// and the Jacobian `jac` at (or next to) the solution. A run's arc is read
/// at the target times and its end: what the targets see.
pub fn determined(
    design: &DesignProblem,
    runs: &[Run<f64>],
    jac: Option<&DMatrix<f64>>,
) -> Determined {
    let swept = swept(design, runs);
    let knots = design.basis.knots();
    let spacing = if knots.len() > 1 {
        (knots[knots.len() - 1] - knots[0]) / (knots.len() - 1) as f64
    } else {
        0.0
    };
    let period = design.basis.period();
    let reached = |k: f64| {
        swept.iter().any(|s| {
            let (a, b) = (s.from - spacing, s.to + spacing);
            match period {
                // The nearest copy k + n·period to the range.
                Some(per) => {
                    let n = ((a - k) / per).ceil();
                    k + n * per <= b
                }
                None => k >= a && k <= b,
            }
        })
    };
    let (knots_shaped, knots_free): (Vec<f64>, Vec<f64>) = knots.iter().partition(|k| reached(**k));
    let singular_values: Vec<f64> = jac
        .filter(|j| j.nrows() > 0 && j.iter().all(|v| v.is_finite()))
        .map(crate::optim::relative_singular_values)
        .unwrap_or_default();
    let undetermined_directions = singular_values
        .iter()
        .filter(|v| **v < UNDETERMINED)
        .count();
    let held_by = if knots_free.is_empty() && undetermined_directions == 0 {
        "nothing needed: the targets reach every knot".to_string()
    } else {
        format!(
            "{} knot(s) outside the swept arc and {} undetermined direction(s) are held by the solver's damping \
             (steps stay near the start in directions the targets do not see, rough ones damped hardest: solver.smoothing) \
             and by the constraints (radius bounds, convexity, mass), not by the motion",
            knots_free.len(),
            undetermined_directions
        )
    };
    Determined {
        swept,
        knots_shaped,
        knots_free,
        singular_values,
        undetermined_directions,
        held_by,
    }
}
