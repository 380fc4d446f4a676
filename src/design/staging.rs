//! A target on an acceleration: the homotopies that let the solver reach
//! targets on a and θ̈ as it reaches them on x and θ.
//!
//! Why: a residual on a derivative of the motion reads the shape where the
//! contact is at time t, θ(t; p). A change of shape that shifts θ(t) by δθ
//! changes θ̈(t) by ∂θ̈/∂θ·δθ, which carries R'' and R''' of the outline, so
//! the Gauss–Newton model of a θ̈ or an `a` residual holds only over steps
//! far smaller than the distance to the answer: from a start ~70 rad/s² RMS
//! away the solver crawls along the convexity bound (recover_ks2's truth as a
//! θ̈ target: 29 rad/s² after 60 iterations). The same motion as θ(t) or x(t)
//! is smooth in p — each integration divides a harmonic of the error by its
//! frequency — and the solver recovers it in a few iterations.
//!
//! So a design first fits the targets integrated from the release (the
//! known start: θ̇(0) = 0, v(0) = 0; trapezoidal rule over the target's own
//! samples), once or twice ([`Order`]) and in one of two ways
//! ([`Integration`]), then the posed targets without the samples beside a
//! jump ([`without_jumps`]), then the problem as posed. The earlier stages
//! only bring the start into the basin; the answer is the posed problem's,
//! so no stage's approximation enters it.
//!
//! Why two ways: a wheel that sticks drops its acceleration from ~7 m/s² to
//! 0 within one 8 ms sample, where the trapezoidal rule is first order.
//! Integrating the target alone and comparing it with the run's v or x
//! ([`Integration::TargetOnly`]) is smooth in p but fits a drift;
//! integrating the run's sampled acceleration the same way
//! ([`Integration::BothSides`]) makes the truth an exact zero but is rough
//! where the run's events move across samples. `design::staged` tries them
//! in turn (`PATHS`: both sides once, the target alone once, then twice).
//!
//! Why the jump-free stage: one sample on the wrong side of a stick is a
//! ~7 m/s² residual whose Gauss–Newton model holds only within a fraction of
//! a sample's time; without it the shape is fitted on the smooth samples,
//! which then place the stick to within that fraction.

pub use super::integral::Order;
use super::kinds::ErrorUnit;
use super::problem::{DesignProblem, Target, TargetKind};
use crate::optim::Stagnation;
use crate::spec::design::Channel;

/// Most iterations the integrated stage takes: it only has to bring the
/// iterate near the answer; the posed problem is solved after it.
pub const INTEGRATED_STAGE_ITERATIONS: usize = 20;

/// Most iterations the stage without the samples beside a jump takes.
pub const JUMP_FREE_STAGE_ITERATIONS: usize = 20;

/// The integrated stage ends once two accepted steps in a row lower its
/// objective by less than 10 %: it only brings the start near, and where it
/// creeps (its samples crossing the run's events) the later stages do
/// better from where it is. Measured on 48 random sticking shapes at 16
/// knots: 48 reach the tolerance at 10 %, 46 at 5 % (and 47 at 20 %).
pub const INTEGRATED_STAGE_STAGNATION: Stagnation = Stagnation {
    steps: 2,
    fraction: 0.1,
};

/// A second difference of an acceleration target above this fraction of its
/// range marks a jump (a stick, a friction reversal): smooth rolling sampled
/// at 120 Hz stays under 5 %, a stick is 30–50 %.
const JUMP_FRACTION: f64 = 0.1;

/// How an integrated stage compares an acceleration target.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Integration {
    /// The run's sampled acceleration and the target, both integrated
    /// over the target's times ([`TargetKind::Integrated`]): the truth is an
    /// exact zero; rough in p where the run's events cross samples.
    BothSides,
    /// The target integrated, compared with the run's v, ω, x or θ: smooth in
    /// p, but fitted to the quadrature's drift across a stick.
    TargetOnly,
}

/// The RMS unit of each stage of a design's solve ([`DesignProblem::stage_units`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StageUnits {
    posed: ErrorUnit,
    /// The integrated stage's unit, once and twice integrated.
    integrated: [ErrorUnit; 2],
}

impl StageUnits {
    /// The unit an iteration of `stage` reports its RMS in.
    pub fn of(&self, stage: crate::optim::Stage) -> ErrorUnit {
        match stage {
            crate::optim::Stage::Posed => self.posed,
            crate::optim::Stage::Preliminary(1) => self.integrated[0],
            crate::optim::Stage::Preliminary(_) => self.integrated[1],
        }
    }
}

impl DesignProblem {
    /// The units of an iteration's RMS in a solve of this design, found once:
    /// the targets' own ([`DesignProblem::error_unit`]), and, for the
    /// integrated stage that targets on an acceleration are solved through
    /// first, the units of the channels they integrate to.
    pub fn stage_units(&self) -> StageUnits {
        let posed = self.error_unit();
        let unit = |order| {
            integrated(self, Integration::BothSides, order).map_or(posed, |d| d.error_unit())
        };
        StageUnits {
            posed,
            integrated: [unit(Order::Once), unit(Order::Twice)],
        }
    }
}

/// The RMS tolerance of the integrated stage for a posed tolerance: a rate
/// error ε held over the targets' RMS time τ moves its double integral by
/// about ετ²/2; a tenth of that, so that the posed problem starts
/// well inside its basin (the stage usually ends on stagnation first, at the
/// integration's own error). It only decides when the stage hands over; the
/// posed tolerance decides convergence.
pub fn integrated_tolerance(design: &DesignProblem, tolerance: f64, order: Order) -> f64 {
    let tau = crate::optim::rms(&design.times);
    match order {
        Order::Once => 0.1 * tolerance * tau,
        Order::Twice => 0.1 * tolerance * tau * tau / 2.0,
    }
}

/// The design with every series target on an acceleration (a, d²θ/dt²)
/// integrated `order` times as `how` says, or `None` when no target is on an
/// acceleration or the start is not known well enough to integrate from (the
/// release angle designed, a moving release, or a target whose first sample
/// is far from the release).
pub fn integrated(design: &DesignProblem, how: Integration, order: Order) -> Option<DesignProblem> {
    if design.release_angle || design.problem.omega0 != 0.0 {
        return None;
    }
    let mut any = false;
    let mut targets = Vec::with_capacity(design.targets.len());
    for target in &design.targets {
        match integrate_target(target, design.problem.theta0, how, order) {
            Some(Ok(t)) => {
                any = true;
                targets.push(t);
            }
            Some(Err(())) => return None,
            None => targets.push(target.clone()),
        }
    }
    any.then(|| DesignProblem {
        targets,
        ..design.clone()
    })
}

/// An acceleration target integrated (`Some(Ok)`), one that cannot be
/// (`Some(Err)`), or a target that is not on an acceleration (`None`).
fn integrate_target(
    target: &Target,
    theta0: f64,
    how: Integration,
    order: Order,
) -> Option<Result<Target, ()>> {
    let (channel, times, values) = acceleration_series(target)?;
    // Only θ starts elsewhere than 0 at the release (x, v and ω start at 0).
    let start = if order.channel(channel) == Channel::Theta {
        theta0
    } else {
        0.0
    };
    let Some(integral) = order.integrate(times, values) else {
        return Some(Err(()));
    };
    let kind = match how {
        Integration::BothSides => TargetKind::Integrated {
            channel,
            order,
            times: times.to_vec(),
            values: values.to_vec(),
        },
        Integration::TargetOnly => TargetKind::Series {
            channel: order.channel(channel),
            times: times.to_vec(),
            values: integral.iter().map(|v| start + v).collect(),
        },
    };
    Some(Ok(Target {
        kind,
        weight: target.weight,
    }))
}

/// A series target's channel, times and values when it is on an
/// acceleration (a, d²θ/dt²).
fn acceleration_series(target: &Target) -> Option<(Channel, &[f64], &[f64])> {
    match &target.kind {
        TargetKind::Series {
            channel: channel @ (Channel::A | Channel::ThetaDdot),
            times,
            values,
        } => Some((*channel, times, values)),
        _ => None,
    }
}

/// The design with each acceleration target's samples beside a jump left
/// out (a sample whose second difference exceeds a tenth of the series'
/// range, and its two neighbours), or `None` when no target has one.
pub fn without_jumps(design: &DesignProblem) -> Option<DesignProblem> {
    let mut any = false;
    let targets = design
        .targets
        .iter()
        .map(|target| match jump_free(target) {
            Some(t) => {
                any = true;
                t
            }
            None => target.clone(),
        })
        .collect();
    any.then(|| DesignProblem {
        targets,
        ..design.clone()
    })
}

/// An acceleration target without the samples beside its jumps, or `None`
/// when it is not on an acceleration or has no jump.
fn jump_free(target: &Target) -> Option<Target> {
    let (channel, times, values) = acceleration_series(target)?;
    let keep = away_from_jumps(values);
    if keep.iter().all(|k| *k) {
        return None;
    }
    let pick = |xs: &[f64]| -> Vec<f64> {
        xs.iter()
            .zip(&keep)
            .filter(|(_, k)| **k)
            .map(|(x, _)| *x)
            .collect()
    };
    Some(Target {
        kind: TargetKind::Series {
            channel,
            times: pick(times),
            values: pick(values),
        },
        weight: target.weight,
    })
}

/// Per sample: false for a sample whose second difference exceeds
/// [`JUMP_FRACTION`] of the series' range and for its two neighbours.
fn away_from_jumps(values: &[f64]) -> Vec<bool> {
    let (lo, hi) = values
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
            (l.min(*v), h.max(*v))
        });
    let limit = JUMP_FRACTION * (hi - lo);
    let mut keep = vec![true; values.len()];
    for k in 1..values.len().saturating_sub(1) {
        if (values[k + 1] - 2.0 * values[k] + values[k - 1]).abs() > limit {
            keep[k - 1..=k + 1].iter_mut().for_each(|x| *x = false);
        }
    }
    keep
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_stick_is_left_out_with_its_neighbours_and_smooth_samples_are_kept() {
        // Smooth rolling (a quadratic), then a stick: the acceleration falls to 0.
        let mut a: Vec<f64> = (0..20).map(|k| 7.0 - 0.0075 * (k * k) as f64).collect();
        a.extend([0.0; 10]);
        let keep = away_from_jumps(&a);
        let dropped: Vec<usize> = (0..a.len()).filter(|&k| !keep[k]).collect();
        assert_eq!(dropped, vec![18, 19, 20, 21], "{a:?}");
        let smooth: Vec<f64> = (0..30).map(|k| (0.2 * k as f64).sin()).collect();
        assert!(away_from_jumps(&smooth).iter().all(|k| *k));
    }
}
