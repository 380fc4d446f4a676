//! Knot continuation: when a solve on a fine spline ends short of its
//! target, solve the same design on half the knots from the same start,
//! then go on at the full count from that answer (the coarse shape read at
//! the fine knots).
//!
//! Why: with many knots a long first step from a far start can land where
//! the model is poor in many weakly determined directions at once (knots
//! at the ends of the swept arc), and the iterates creep. A coarse spline
//! has fewer of those directions and is smoother; its answer is close to
//! the fine one's, so the fine solve starts inside its basin. A closed
//! shape at 32 knots from a KS2-like start that creeps at 11 mm for 60
//! iterations reaches 0.19 mm at 16 knots, and from there the target at 32.
//! Only a solve that missed its target, or crept towards it, is
//! continued: a design that reaches its target directly without creeping
//! is unchanged.

use std::sync::Arc;

use crate::numeric::spline::{CubicSpline, SampledBasis, SplineBasis};
use crate::optim::{Observer, Outcome, Settings, SolveStop, Stagnation};

use super::build::{evenly, DesignedRange};
use super::problem::DesignProblem;
use super::staged::{rank, solve_staged, Offset};

/// Fewest knots a design must have for a coarse stage (the coarse spline
/// has half as many; fewer than 12 knots rarely carry a target's motion).
pub const MIN_KNOTS: usize = 24;

/// A fine solve that lowers the objective by less than this fraction in
/// each of this many accepted steps in a row is creeping: it stops there
/// and the coarse stage is tried (the stalled 32-knot closed shape above
/// lowers it by ~1% per iteration from its 5th).
pub const CREEP: Stagnation = Stagnation {
    steps: 4,
    fraction: 0.02,
};

/// Solve from p0 (with the integrated stage for rate targets). On a spline
/// of at least [`MIN_KNOTS`] with a positive RMS target, a solve that ends
/// short of it, or creeps ([`CREEP`]), is continued from half the knots;
/// if that misses the target too, the direct solve goes on from where it
/// stopped with the full settings and the better end is kept. The outcome
/// counts every stage's iterations and work.
pub(super) fn solve_continued(
    design: &DesignProblem,
    p0: &[f64],
    settings: &Settings,
    mut observer: impl Observer,
) -> Outcome {
    let coarse = (settings.rms_tolerance > 0.0 && design.knots() >= MIN_KNOTS)
        .then(|| coarsened(design))
        .flatten();
    let Some(coarse) = coarse else {
        return solve_staged(design, p0, settings, observer);
    };
    let watched = Settings {
        stagnation: CREEP,
        ..*settings
    };
    let direct = solve_staged(design, p0, &watched, Offset(&mut observer, 0));
    if !missed(&direct) || observer.interrupted() {
        return direct;
    }
    let done = direct.iterations;
    let start = resampled(design, &coarse, p0);
    let mut first = solve_staged(&coarse, &start, settings, Offset(&mut observer, done));
    let done = done + first.iterations;
    let from = resampled(&coarse, design, &first.p);
    let mut fine = solve_staged(design, &from, settings, Offset(&mut observer, done));
    first.after(direct.clone());
    fine.after(first);
    fine.objective_initial = direct.objective_initial;
    if !missed(&fine) || observer.interrupted() {
        return fine;
    }
    let done = fine.iterations;
    let mut resumed = solve_staged(design, &direct.p, settings, Offset(&mut observer, done));
    if rank(&fine, &resumed, settings.feasibility_tolerance).is_lt() {
        // Keep the continued point; count the resumed solve's work too.
        let (iterations, work) = (resumed.iterations, resumed.work);
        fine.iterations += iterations;
        fine.work += work;
        return fine;
    }
    resumed.after(fine);
    resumed.objective_initial = direct.objective_initial;
    resumed
}

/// A solve that stopped short of its target (not interrupted, not failed,
/// not at the noise floor its settings give).
fn missed(outcome: &Outcome) -> bool {
    !matches!(
        outcome.stop,
        SolveStop::TargetReached
            | SolveStop::NoiseFloor
            | SolveStop::Interrupted
            | SolveStop::Failed(_)
    )
}

/// The same design on half the knots, evenly over the same range; the
/// damping metric's bending weight scaled with knots² as the spec's is.
pub(super) fn coarsened(design: &DesignProblem) -> Option<DesignProblem> {
    let fine = design.basis.knots();
    let n = fine.len() / 2;
    let range = DesignedRange {
        periodic: design.basis.period().is_some(),
        from: fine[0],
        to: fine[fine.len() - 1],
    };
    let knots = evenly(range, n);
    let basis = if range.periodic {
        SplineBasis::periodic(&knots, std::f64::consts::TAU)
    } else {
        SplineBasis::open(&knots)
    }
    .ok()?;
    let basis = Arc::new(basis);
    let fixed_angles: Vec<f64> = design
        .constraints
        .fixed_radii
        .iter()
        .map(|f| f.theta)
        .collect();
    let scale = (n * n) as f64 / (fine.len() * fine.len()) as f64;
    Some(DesignProblem {
        sampled: Arc::new(SampledBasis::new(&basis, &design.constraint_angles)),
        fixed: Arc::new(SampledBasis::new(&basis, &fixed_angles)),
        basis,
        smoothing: design.smoothing * scale,
        ..design.clone()
    })
}

/// Parameters of `from` read on `to`'s knots: ln R there (the spline's
/// value), then the release angle if designed.
pub(super) fn resampled(from: &DesignProblem, to: &DesignProblem, p: &[f64]) -> Vec<f64> {
    let k = from.knots();
    let spline = CubicSpline::new(from.basis.clone(), p[..k].to_vec());
    let mut out: Vec<f64> = to
        .basis
        .knots()
        .iter()
        .map(|t| spline.eval(*t).value)
        .collect();
    if from.release_angle {
        out.push(from.release(p));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::numeric::spline::SplineBasis;

    /// A spline sampled from a coarse one at its own knots returns them,
    /// and a smooth ln R survives fine → coarse → fine to the spline's
    /// accuracy.
    #[test]
    fn resampling_keeps_the_shape() {
        let tau = std::f64::consts::TAU;
        let knots = |n: usize| {
            (0..n)
                .map(|j| tau * j as f64 / n as f64)
                .collect::<Vec<_>>()
        };
        let f = |t: f64| (0.127f64).ln() - 0.71 * t.cos();
        let fine_knots = knots(32);
        let fine_basis = Arc::new(SplineBasis::periodic(&fine_knots, tau).unwrap());
        let p: Vec<f64> = fine_knots.iter().map(|t| f(*t)).collect();
        let spline = CubicSpline::new(fine_basis, p.clone());
        let coarse_knots = knots(16);
        let back: Vec<f64> = coarse_knots.iter().map(|t| spline.eval(*t).value).collect();
        for (t, v) in coarse_knots.iter().zip(&back) {
            assert!(
                (v - f(*t)).abs() < 1e-12,
                "coarse knots are fine knots here"
            );
        }
        let coarse = CubicSpline::new(
            Arc::new(SplineBasis::periodic(&coarse_knots, tau).unwrap()),
            back,
        );
        let worst = fine_knots
            .iter()
            .map(|t| (coarse.eval(*t).value - f(*t)).abs())
            .fold(0.0, f64::max);
        assert!(worst < 1e-3 && worst > 0.0, "interpolation error {worst}");
    }
}
