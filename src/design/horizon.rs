//! Horizon continuation: when a design misses its target, solve it again on
//! the target samples up to a growing time, each window from the one
//! before's answer, then on them all.
//!
//! Why: a motion with a late, sensitive event — a wheel that creeps on
//! static friction and then breaks away — is smooth in the shape before the
//! event and steep across it: from a start that breaks away later, every
//! step longer than ~1e-4 in ln R moves the breakaway by a large part of
//! the run, and the iterates creep (a five-term shape at 16, 32 and 64
//! knots: 4.2–4.6 mm after 27–56 iterations). The early samples alone are
//! met at once; a window that ends just after the breakaway begins places
//! it; the full target then takes a few steps (5, 8 and 6 iterations after
//! the direct solve's at 16, 32 and 64 knots, to 0.30, 0.18 and 0.42 mm).

use super::problem::{DesignProblem, Target, TargetKind};
use super::staged::{rank, solve_staged, Offset};
use crate::optim::{rms, Observer, Outcome, Settings, SolveStop};

/// The windows, as fractions of the targets' time span from their first
/// sample: a window the current point already meets costs one simulation.
pub const WINDOWS: [f64; 5] = [0.25, 0.5, 0.625, 0.75, 0.875];

/// Most iterations a window takes: it only has to bring the point near;
/// the full design is solved after the last.
pub const WINDOW_ITERATIONS: usize = 20;

/// How far above its tolerance a solve stopped by the iteration cap must
/// end for the windows to be tried: a capped solve may still be on its way
/// (the designer's 8-iteration edits end so), while the capped misses the
/// windows rescue end 9–20× above it.
pub const FAR_ABOVE: f64 = 3.0;

/// A direct solve that stalled short of a positive tolerance: no damped
/// step lowered the objective, or the steps became negligible, at a point
/// that is not first-order stationary (the breakaway case ends so), or it
/// reached the iteration cap [`FAR_ABOVE`] the tolerance. Not a local
/// minimum ([`SolveStop::Stationary`]: a noisy target's own minimum, or a
/// constrained one such as the shipped crutch tip's and GEMS wheel's, which
/// the windows only find again at six times the iterations), a stagnation
/// (the settings' own "good enough"), a failure or an interrupt, and not a
/// run to its own stop.
pub fn worth_a_horizon(outcome: &Outcome, settings: &Settings) -> bool {
    let tolerance = settings.rms_tolerance;
    let far = rms(&outcome.residuals) > FAR_ABOVE * tolerance;
    tolerance > 0.0
        && match outcome.stop {
            SolveStop::NoDescent | SolveStop::SmallStep => true,
            SolveStop::MaxIterations => far,
            _ => false,
        }
}

/// The design with every series target cut to the samples up to
/// `fraction` of the targets' time span, or `None` when a target is not a
/// series (a final value or a force profile has no time to cut at).
pub fn windowed(design: &DesignProblem, fraction: f64) -> Option<DesignProblem> {
    let (first, last) = span(&design.targets)?;
    let end = first + fraction * (last - first);
    let targets = design
        .targets
        .iter()
        .map(|t| match &t.kind {
            TargetKind::Series {
                channel,
                times,
                values,
            } => {
                let keep = times.partition_point(|s| *s <= end + 1e-12);
                Some(Target {
                    kind: TargetKind::Series {
                        channel: *channel,
                        times: times[..keep].to_vec(),
                        values: values[..keep].to_vec(),
                    },
                    weight: t.weight,
                })
            }
            _ => None,
        })
        .collect::<Option<Vec<_>>>()?;
    Some(DesignProblem {
        targets,
        ..design.clone()
    })
}

/// The first and last sample time over every series target (`None` when a
/// target is not a series or none has samples).
fn span(targets: &[Target]) -> Option<(f64, f64)> {
    let mut out: Option<(f64, f64)> = None;
    for t in targets {
        let TargetKind::Series { times, .. } = &t.kind else {
            return None;
        };
        if let (Some(a), Some(b)) = (times.first(), times.last()) {
            let (lo, hi) = out.unwrap_or((*a, *b));
            out = Some((lo.min(*a), hi.max(*b)));
        }
    }
    out.filter(|(a, b)| b > a)
}

/// The horizon path from p0 after `direct` missed: each window in turn
/// from the one before's answer, then the full design; the better of it and
/// `direct` ([`rank`]), with the iterations and work of both. `direct` as
/// it is when the design cannot be windowed.
pub(super) fn after_a_miss(
    design: &DesignProblem,
    p0: &[f64],
    settings: &Settings,
    direct: Outcome,
    mut observer: impl Observer,
) -> Outcome {
    if !worth_a_horizon(&direct, settings) || observer.interrupted() {
        return direct;
    }
    let Some(windows) = WINDOWS
        .iter()
        .map(|f| windowed(design, *f))
        .collect::<Option<Vec<_>>>()
    else {
        return direct;
    };
    let window_settings = Settings {
        max_iterations: settings.max_iterations.min(WINDOW_ITERATIONS),
        ..*settings
    };
    let mut done = direct.clone();
    let mut from = p0.to_vec();
    // Phase: the windows, each from the one before's answer.
    for window in &windows {
        let offset = Offset(&mut observer, done.iterations);
        let stage = solve_staged(window, &from, &window_settings, offset);
        from.clone_from(&stage.p);
        let mut counted = stage;
        counted.after(done);
        done = counted;
        if observer.interrupted() {
            break;
        }
    }
    // Phase: the design as posed, from the last window's answer.
    let mut full = solve_staged(
        design,
        &from,
        settings,
        Offset(&mut observer, done.iterations),
    );
    full.objective_initial = direct.objective_initial;
    let (iterations, work, history) = {
        let mut all = full.clone();
        all.after(done);
        (all.iterations, all.work, all.history)
    };
    let mut kept = if rank(&full, &direct, settings.feasibility_tolerance).is_lt() {
        full
    } else {
        direct
    };
    kept.iterations = iterations;
    kept.work = work;
    kept.history = history;
    kept
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_span_runs_from_the_first_to_the_last_sample_of_any_series() {
        let t = |times: Vec<f64>| Target {
            kind: TargetKind::Series {
                channel: crate::spec::design::Channel::X,
                values: times.iter().map(|t| 2.0 * t).collect(),
                times,
            },
            weight: 1.0,
        };
        let targets = vec![t(vec![0.1, 0.2, 0.3, 0.4, 0.5]), t(vec![0.3, 0.9])];
        assert_eq!(span(&targets), Some((0.1, 0.9)));
        assert_eq!(span(&[t(vec![0.4])]), None, "one sample spans no time");
        let force = Target {
            kind: TargetKind::Force {
                angles: vec![0.0],
                ratio: vec![0.1],
            },
            weight: 1.0,
        };
        assert_eq!(span(&[targets[0].clone(), force]), None);
    }
}
