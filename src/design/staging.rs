//! A target on an acceleration, integrated twice: the homotopy that lets the
//! solver reach targets on a and θ̈ as it reaches them on x and θ.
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
//! So the design first fits the targets integrated from the release (the
//! known start: θ(0) = θ₀, θ̇(0) = 0, x(0) = 0, v(0) = 0, trapezoidal rule
//! over the target's own samples), then solves the problem as posed from
//! there. The first stage only brings the start into the basin; the answer is
//! the posed problem's, so the integration's error does not enter it.

use super::problem::{DesignProblem, Target, TargetKind};
use crate::optim::Stagnation;
use crate::spec::design::Channel;

/// Most iterations the integrated stage takes: it only has to bring the
/// iterate near the answer; the posed problem is solved after it.
pub const INTEGRATED_STAGE_ITERATIONS: usize = 20;

/// The integrated stage ends once two accepted steps in a row lower its
/// objective by less than 5 %: it has fitted what the integration kept of the
/// target (sampled rates integrate with an error of their own, largest across
/// a friction reversal, which no shape should be fitted to).
pub const INTEGRATED_STAGE_STAGNATION: Stagnation = Stagnation {
    steps: 2,
    fraction: 0.05,
};

/// The RMS tolerance of the integrated stage for a posed tolerance: a rate
/// error ε held over the targets' RMS time τ moves its double integral by
/// about ετ²/2; a tenth of that, so that the posed problem starts
/// well inside its basin (the stage usually ends on stagnation first, at the
/// integration's own error). It only decides when the stage hands over; the
/// posed tolerance decides convergence.
pub fn integrated_tolerance(design: &DesignProblem, tolerance: f64) -> f64 {
    let tau = crate::optim::rms(&design.times);
    0.1 * tolerance * tau * tau / 2.0
}

/// The design with every series target on an acceleration (a, d²θ/dt²)
/// replaced by the channel it integrates to (x or θ), or `None` when no target
/// is on an acceleration or the start is not known well enough to integrate from (the
/// release angle designed, a moving release, or a target whose first sample
/// is far from the release).
pub fn integrated(design: &DesignProblem) -> Option<DesignProblem> {
    if design.release_angle || design.problem.omega0 != 0.0 {
        return None;
    }
    let mut any = false;
    let mut targets = Vec::with_capacity(design.targets.len());
    for target in &design.targets {
        match integrate_target(target, design.problem.theta0) {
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

/// An acceleration target integrated twice (`Some(Ok)`), one that cannot be
/// (`Some(Err)`), or a target that is not on an acceleration (`None`).
fn integrate_target(target: &Target, theta0: f64) -> Option<Result<Target, ()>> {
    let TargetKind::Series {
        channel,
        times,
        values,
    } = &target.kind
    else {
        return None;
    };
    let (to, start) = match channel {
        Channel::A => (Channel::X, 0.0),
        Channel::ThetaDdot => (Channel::Theta, theta0),
        _ => return None,
    };
    let Some(rate) = from_release(times, values) else {
        return Some(Err(()));
    };
    let integrated = from_release(times, &rate)?;
    Some(Ok(Target {
        kind: TargetKind::Series {
            channel: to,
            times: times.clone(),
            values: integrated.iter().map(|v| start + v).collect(),
        },
        weight: target.weight,
    }))
}

/// ∫₀ᵗ f at each sample time by the trapezoidal rule over the samples, from a
/// value of 0 at the release (t = 0) and f(0) extrapolated linearly from the
/// first two samples. `None` when the samples do not start near the release
/// (the first later than twice the typical spacing) or are not increasing.
fn from_release(times: &[f64], values: &[f64]) -> Option<Vec<f64>> {
    if times.len() < 3 || times.len() != values.len() {
        return None;
    }
    let spacing = (times[times.len() - 1] - times[0]) / (times.len() - 1) as f64;
    if !(times[0] >= 0.0 && times[0] <= 2.0 * spacing && spacing > 0.0) {
        return None;
    }
    if times.windows(2).any(|w| w[1] <= w[0]) {
        return None;
    }
    let (t1, t2) = (times[0], times[1]);
    let f0 = values[0] - (values[1] - values[0]) / (t2 - t1) * t1;
    let mut out = Vec::with_capacity(times.len());
    let (mut t, mut f, mut sum) = (0.0, f0, 0.0);
    for (&tk, &fk) in times.iter().zip(values) {
        sum += 0.5 * (f + fk) * (tk - t);
        out.push(sum);
        (t, f) = (tk, fk);
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trapezoid_from_the_release_integrates_a_line_exactly() {
        // f = 2 + 3t sampled from t = 0.1: ∫₀ᵗ f = 2t + 1.5t², f(0) extrapolated.
        let times: Vec<f64> = (1..=10).map(|k| 0.1 * k as f64).collect();
        let values: Vec<f64> = times.iter().map(|t| 2.0 + 3.0 * t).collect();
        let got = from_release(&times, &values).unwrap();
        for (t, g) in times.iter().zip(&got) {
            assert!((g - (2.0 * t + 1.5 * t * t)).abs() < 1e-12, "{t}: {g}");
        }
    }

    #[test]
    fn twice_integrated_acceleration_converges_at_second_order() {
        // a = cos t: x = 1 − cos t from rest; the error falls 4× per halving.
        let error = |n: usize| {
            let times: Vec<f64> = (1..=n).map(|k| k as f64 / n as f64).collect();
            let a: Vec<f64> = times.iter().map(|t| t.cos()).collect();
            let v = from_release(&times, &a).unwrap();
            let x = from_release(&times, &v).unwrap();
            (x[n - 1] - (1.0 - 1f64.cos())).abs()
        };
        let (coarse, fine) = (error(50), error(100));
        assert!(fine < 1e-4 && coarse / fine > 3.5, "{coarse} → {fine}");
    }

    #[test]
    fn samples_far_from_the_release_are_not_integrated() {
        let times = [0.5, 0.6, 0.7, 0.8];
        assert!(from_release(&times, &[1.0; 4]).is_none());
    }
}
