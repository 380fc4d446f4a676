//! One solve of a design from one start: on targets on an acceleration, the
//! paths through the stages of [`super::staging`], then the design as posed.

use super::problem::DesignProblem;
use super::staging::{self, Integration, Order};
use crate::optim::{self, LeastSquares, Observer, Outcome, Settings, SolveStop};

/// The paths a design with targets on an acceleration is solved along, in
/// turn, each from p0: the next runs only while the best so far missed the
/// tolerance for want of a better start ([`worth_a_second_path`]).
///
/// Measured on 356 unseen recovery problems with `a` and θ̈ targets (random
/// closed five-term shapes at 16 and 32 knots on the platform and the ground
/// rig, release angles 3.6–5.8 rad, open spirals from far starts): this
/// order reaches the tolerance on 353, in 7.7–10.9 iterations on average;
/// the two paths integrating twice that came before it reached 345. One
/// integration (to v or ω) leaves a drift the size of one jump's sample
/// error, not its double integral, and keeps the stage nearer the posed
/// problem; integrating both sides is tried first (the truth a zero), the
/// target alone next (smooth in p where the run's events cross samples),
/// the target integrated twice last (smoothest, farthest from the posed
/// problem: it rescues far starts).
pub const PATHS: [(Integration, Order); 3] = [
    (Integration::BothSides, Order::Once),
    (Integration::TargetOnly, Order::Once),
    (Integration::TargetOnly, Order::Twice),
];

/// One solve from p0. On a design with targets on an acceleration: the
/// [`PATHS`] in turn while the best outcome so far is
/// [`worth_a_second_path`], keeping the best ([`rank`]); each path has the
/// iteration cap, and iterations, work and history count every path run.
/// Otherwise the design as posed.
pub(super) fn solve_staged(
    design: &DesignProblem,
    p0: &[f64],
    settings: &Settings,
    mut observer: impl Observer,
) -> Outcome {
    let mut best: Option<Outcome> = None;
    for path in PATHS {
        if best.as_ref().is_some_and(|b| !worth_a_second_path(&b.stop)) {
            break;
        }
        let used = best.as_ref().map_or(0, |b| b.iterations);
        let mut offset = Offset(&mut observer, used);
        let Some(outcome) = solve_path(design, p0, settings, path, &mut offset) else {
            break;
        };
        best = Some(match best {
            None => outcome,
            Some(earlier) => kept(earlier, outcome, settings.feasibility_tolerance),
        });
    }
    best.unwrap_or_else(|| optim::solve(design, p0, settings, observer))
}

/// A path that ended short of the tolerance for want of a better start: at
/// the iteration cap, without descent, or at a stationary point or fixed
/// point above the tolerance (measured: every first path the fallback
/// rescued ended on one of these). Not a path that stagnated (the settings'
/// own "good enough", such as the designer's exploring stop), reached the
/// target, failed or was interrupted.
fn worth_a_second_path(stop: &SolveStop) -> bool {
    matches!(
        stop,
        SolveStop::MaxIterations
            | SolveStop::NoDescent
            | SolveStop::Stationary
            | SolveStop::SmallStep
    )
}

/// The better of two outcomes (the earlier on a tie), with the iterations,
/// work and history of both, in the order they ran.
fn kept(first: Outcome, second: Outcome, tolerance: f64) -> Outcome {
    let mut both = second.clone();
    both.after(first.clone());
    let mut kept = if rank(&second, &first, tolerance).is_lt() {
        second
    } else {
        first
    };
    kept.iterations = both.iterations;
    kept.work = both.work;
    kept.history = both.history;
    kept
}

/// One path: the integrated stage (`how`, `order`), the stage without the samples
/// beside a jump ([`staging::without_jumps`]), then the design as posed, each
/// from the one before's answer unless that is worse for the posed problem
/// than p0. `None` when the design has no target on an acceleration to
/// integrate.
fn solve_path(
    design: &DesignProblem,
    p0: &[f64],
    settings: &Settings,
    (how, order): (Integration, Order),
    observer: &mut impl Observer,
) -> Option<Outcome> {
    let integrated = staging::integrated(design, how, order)?;
    let objective_initial = optim::half_norm2(&design.residuals(p0));
    let mut from = p0.to_vec();
    let mut done = Vec::new();
    // Phase: the integrated targets.
    let integrated_settings = Settings {
        rms_tolerance: staging::integrated_tolerance(design, settings.rms_tolerance, order),
        stagnation: staging::INTEGRATED_STAGE_STAGNATION,
        max_iterations: settings
            .max_iterations
            .min(staging::INTEGRATED_STAGE_ITERATIONS),
        // The targets' noise is in the posed units; the stage stops at its tolerance.
        noise: 0.0,
        ..*settings
    };
    let stage = optim::solve(
        &integrated,
        &from,
        &integrated_settings,
        Preliminary(&mut *observer, order),
    );
    go_on(design, objective_initial, &stage, &mut from);
    done.push(stage);
    // Phase: the posed targets without the samples beside a jump.
    if let Some(jump_free) = staging::without_jumps(design) {
        let used = iterations(&done);
        let jump_free_settings = Settings {
            max_iterations: remaining(settings, used).min(staging::JUMP_FREE_STAGE_ITERATIONS),
            noise: 0.0,
            ..*settings
        };
        let offset = Offset(&mut *observer, used);
        let stage = optim::solve(&jump_free, &from, &jump_free_settings, offset);
        go_on(design, objective_initial, &stage, &mut from);
        done.push(stage);
    }
    // Phase: the design as posed.
    let used = iterations(&done);
    let posed_settings = Settings {
        max_iterations: remaining(settings, used),
        ..*settings
    };
    let mut outcome = optim::solve(design, &from, &posed_settings, Offset(observer, used));
    outcome.objective_initial = objective_initial;
    outcome.work.residuals += 1 + done.len();
    for stage in done.into_iter().rev() {
        outcome.after(stage);
    }
    Some(outcome)
}

/// The next stage starts from this one's answer, unless that is worse for
/// the posed problem than the start.
fn go_on(design: &DesignProblem, objective_initial: f64, stage: &Outcome, from: &mut Vec<f64>) {
    let staged = optim::half_norm2(&design.residuals(&stage.p));
    if staged <= objective_initial || !objective_initial.is_finite() {
        from.clone_from(&stage.p);
    }
}

fn iterations(done: &[Outcome]) -> usize {
    done.iter().map(|o| o.iterations).sum()
}

/// The iterations left of the cap after `used` (at least one).
fn remaining(settings: &Settings, used: usize) -> usize {
    settings.max_iterations.saturating_sub(used).max(1)
}

/// An observer seen through a later stage: iteration numbers continue.
pub(super) struct Offset<'a, O>(pub &'a mut O, pub usize);

impl<O: Observer> Observer for Offset<'_, O> {
    fn observe(&mut self, iteration: &optim::Iteration) {
        let mut shifted = iteration.clone();
        shifted.iteration += self.1;
        self.0.observe(&shifted)
    }

    fn interrupted(&mut self) -> bool {
        self.0.interrupted()
    }
}

/// An observer seen through a staged solve's first stage: its iterations
/// are marked [`optim::Stage::Preliminary`] with the number of integrations
/// (their RMS is the integrated targets', in their units).
struct Preliminary<'a, O>(&'a mut O, Order);

impl<O: Observer> Observer for Preliminary<'_, O> {
    fn observe(&mut self, iteration: &optim::Iteration) {
        let mut marked = iteration.clone();
        marked.stage = optim::Stage::Preliminary(self.1.times());
        self.0.observe(&marked)
    }

    fn interrupted(&mut self) -> bool {
        self.0.interrupted()
    }
}

/// How two outcomes of one design compare: a feasible one before an
/// infeasible one, then the lower objective among feasible ones, the lower
/// violation among infeasible ones.
pub(super) fn rank(a: &Outcome, b: &Outcome, tolerance: f64) -> std::cmp::Ordering {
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
