//! Starts a user brings: what a start must be before a solve.
//!
//! A start with a hollow (R² + 2R'² − RR'' < 0, where the contact would
//! jump) is refused before the solve when the design asks for a convex
//! shape, or when the start's own contact reaches it: its runs are not
//! runs of the models, so the solver has nothing to start from.
//!
//! A start that does not leave the release (static friction holds it under
//! stick–slip: a circle, or a spiral whose |R'/R| at the release is below
//! μ_s) is a point where the motion, and so every residual, does not depend
//! on the shape: the Jacobian is zero and the solver could only stop there.
//! Before giving up, the KS warm start and the start tilted at the release
//! (ln R + a·sin(θ − θ₀), steepening R'/R there by a) are tried, and the
//! first that rolls within the constraints is the start.

use super::problem::DesignProblem;
use super::start::Start;
use crate::error::{Error, Result};
use crate::friction::Treatment;
use crate::optim::{half_norm2, LeastSquares};
use crate::simulate::StopReason;

/// Tilts a·sin(θ − θ₀) of ln R tried, in turn, on a start that does not
/// leave the release (each with both signs): R'/R at the release changes
/// by a, and a = 1 moves R by at most a factor e.
pub const TILTS: [f64; 7] = [0.1, 0.2, 0.3, 0.45, 0.6, 0.8, 1.0];

/// The start refused when it has a hollow the design cannot start from:
/// the design asks for a convex shape, or the start's contact reaches the
/// hollow. The error names the start (`field`: the shape section, or
/// `design.initial` for the warm start) and the hollow's angle.
pub fn refuse_hollow(design: &DesignProblem, start: &Start, origin: &str) -> Result<()> {
    let Some((theta, value)) = deepest_hollow(design, &start.p) else {
        return Ok(());
    };
    let reached =
        design
            .scenarios
            .iter()
            .find_map(|s| match design.designed_run(&s.setup, &start.p).stop {
                StopReason::NonConvex { theta } => Some(theta),
                _ => None,
            });
    if !design.constraints.convex && reached.is_none() {
        return Ok(());
    }
    let field = if start.label.starts_with("warm start") {
        "design.initial"
    } else {
        "shape"
    };
    let how = match reached {
        Some(at) => format!("its contact reaches a hollow at θ = {at:.3} rad"),
        None => "the design asks for a convex shape (constraints.convex)".into(),
    };
    Err(Error::input(
        origin,
        field,
        format!(
            "expected a convex start: {} has a hollow at θ = {theta:.3} rad ({:.1}°), where \
             1 + S'² − S'' = {value:.3} (S = ln R; below 0 the contact jumps across it), and {how}; \
             start from a convex shape (for a spline, more knots or a smoother formula)",
            start.label,
            theta.to_degrees()
        ),
    ))
}

/// The constraint angle where the start's outline is least convex, with
/// (R² + 2R'² − RR'')/R² = 1 + S'² − S'' there, when that is below 0.
fn deepest_hollow(design: &DesignProblem, p: &[f64]) -> Option<(f64, f64)> {
    let k = design.knots();
    let y = nalgebra::DVector::from_column_slice(&p[..k]);
    let b = &design.sampled;
    let (s1, s2) = (&b.d1 * &y, &b.d2 * &y);
    design
        .constraint_angles
        .iter()
        .enumerate()
        .map(|(i, theta)| (*theta, 1.0 + s1[i] * s1[i] - s2[i]))
        .filter(|(_, v)| *v < 0.0)
        .min_by(|a, b| a.1.total_cmp(&b.1))
}

/// Why the first load case whose run from p does not leave the release is
/// held there: (the case's index, the drive, static friction's limit), or
/// `None` when every case rolls. Only stick–slip friction can hold a run
/// at rest (smooth friction lets any drive move it).
pub fn held_at_release(design: &DesignProblem, p: &[f64]) -> Option<(usize, f64, f64)> {
    design.scenarios.iter().enumerate().find_map(|(i, s)| {
        let sticks = s
            .setup
            .friction
            .is_some_and(|f| f.treatment == Treatment::StickSlip);
        if !sticks {
            return None;
        }
        let run = design.designed_run(&s.setup, p);
        match run.stop {
            StopReason::Stuck { drive, limit } if run.rest_time.is_some_and(|t| t <= 1e-12) => {
                Some((i, drive, limit))
            }
            _ => None,
        }
    })
}

/// `start`, or, when it does not leave the release, the best (lowest
/// objective) of the warm start and the tilted starts ([`TILTS`], both
/// signs) that does, with constraints violated no more than by `start`.
/// `start` itself when none does: the solve then stops at once on its zero
/// Jacobian, and [`held_words`] says why.
pub fn rolling_start(design: &DesignProblem, start: Start) -> Start {
    if held_at_release(design, &start.p).is_none() {
        return start;
    }
    let violation = |p: &[f64]| design.constraints(p).violation();
    let allowed = violation(&start.p) + 1e-12;
    let held = format!("{}, which does not leave the release", start.label);
    let theta0 = design.release(&start.p);
    let warm = super::warm_start::warm_start(design, &start.p)
        .map(|p| (p, format!("warm start from the KS equation (from {held})")));
    let tilts = TILTS.iter().flat_map(|a| [*a, -*a]).map(|a| {
        let sign = if a < 0.0 { "−" } else { "+" };
        let label = format!(
            "{held}, tilted at the release: ln R {sign} {:.2}·sin(θ − {theta0:.3})",
            a.abs()
        );
        (tilted(design, &start.p, a, theta0), label)
    });
    let best = warm
        .into_iter()
        .chain(tilts)
        .filter(|(p, _)| violation(p) <= allowed && held_at_release(design, p).is_none())
        .map(|(p, label)| (half_norm2(&design.residuals(&p)), p, label))
        .filter(|(f, _, _)| f.is_finite())
        .min_by(|x, y| x.0.total_cmp(&y.0));
    match best {
        Some((_, p, label)) => Start {
            p,
            label,
            objectives: start.objectives,
        },
        None => start,
    }
}

/// ln R + a·sin(θ − θ₀) at the knots (the release angle, if designed, kept).
fn tilted(design: &DesignProblem, p: &[f64], a: f64, theta0: f64) -> Vec<f64> {
    let mut out = p.to_vec();
    for (v, knot) in out.iter_mut().zip(design.basis.knots()) {
        *v += a * (knot - theta0).sin();
    }
    out
}

/// The stop in words for a solve that ended where its start was held at
/// the release (`None` when the point at p rolls in every load case).
pub fn held_words(design: &DesignProblem, p: &[f64]) -> Option<String> {
    let (case, drive, limit) = held_at_release(design, p)?;
    let mu_s = design.scenarios[case]
        .setup
        .friction
        .map_or(f64::NAN, |f| f.mu_s);
    let theta0 = design.release(p);
    let slope = {
        use crate::shape::Shape;
        let r = Shape::<f64>::radius(&design.shape(p), theta0);
        r.dr / r.r
    };
    Some(format!(
        "the start does not leave the release: at θ₀ = {theta0:.3} rad static friction holds it \
         in load case '{}' (drive {drive:.4} N·m ≤ limit {limit:.4} N·m; R'/R there is {slope:.3}, \
         μ_s {mu_s}), and neither the KS warm start (where an x target gives one) nor a tilt of \
         ln R by up to ±{:.1}·sin(θ − θ₀) rolls within the constraints; try a start steeper at \
         the release (|R'/R| above μ_s there), another release angle, or friction.treatment \
         \"smooth\"",
        design.scenarios[case].name,
        TILTS[TILTS.len() - 1]
    ))
}
