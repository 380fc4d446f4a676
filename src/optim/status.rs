//! Why a solve stopped, and what it returns.

use std::fmt;

use nalgebra::DMatrix;

use super::constraints::Constraints;

/// Why the solver stopped. One type for every caller (design, fit), with one
/// meaning of "converged": [`SolveStop::is_converged`].
#[derive(Debug, Clone, PartialEq)]
pub enum SolveStop {
    /// √(mean r²) fell to the requested tolerance with the constraints met.
    TargetReached,
    /// First-order optimality: the scaled gradient of the Lagrangian is below
    /// its tolerance with the constraints met (a local minimum).
    Stationary,
    /// Accepted steps became negligible next to the parameters, and the
    /// objective's actual and predicted decrease with them.
    SmallStep,
    /// Accepted steps kept lowering the objective by less than the
    /// stagnation fraction: progress too slow to be worth continuing.
    Stagnated,
    /// No damped step from the current point lowered the merit function.
    NoDescent,
    /// The residuals do not depend on the parameters at the start (their
    /// Jacobian is zero there while they are not): no step can be found,
    /// and the point is no minimum of the problem, only of its model.
    Insensitive,
    /// At the noise the settings give: the last accepted step lowered ‖r‖²
    /// by less than σ², and the model predicts less than σ² from the next.
    NoiseFloor,
    /// The iteration cap was reached.
    MaxIterations,
    /// Stopped by the caller's observer (an interrupt) between iterations.
    Interrupted,
    /// The residuals or constraints were not finite at the start, or the QP
    /// solver failed.
    Failed(String),
}

impl SolveStop {
    /// Converged means: the target was reached, a first-order stationary
    /// point (or a fixed point of the iteration) was found, or the noise
    /// floor the settings give, with the constraints met. Every caller reads
    /// convergence through this.
    pub fn is_converged(&self) -> bool {
        matches!(
            self,
            SolveStop::TargetReached
                | SolveStop::Stationary
                | SolveStop::SmallStep
                | SolveStop::NoiseFloor
        )
    }

    /// A short machine-readable tag.
    pub fn tag(&self) -> &'static str {
        match self {
            SolveStop::TargetReached => "target_reached",
            SolveStop::Stationary => "stationary",
            SolveStop::SmallStep => "small_step",
            SolveStop::Stagnated => "stagnated",
            SolveStop::NoDescent => "no_descent",
            SolveStop::Insensitive => "insensitive",
            SolveStop::NoiseFloor => "noise_floor",
            SolveStop::MaxIterations => "max_iterations",
            SolveStop::Interrupted => "interrupted",
            SolveStop::Failed(_) => "failed",
        }
    }
}

impl fmt::Display for SolveStop {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SolveStop::TargetReached => write!(f, "target reached"),
            SolveStop::Stationary => write!(f, "local minimum (first-order optimality)"),
            SolveStop::SmallStep => write!(f, "local minimum (steps became negligible)"),
            SolveStop::Stagnated => write!(f, "stagnated (steps stopped improving the objective)"),
            SolveStop::NoDescent => write!(f, "no damped step lowered the objective"),
            SolveStop::Insensitive => write!(
                f,
                "the residuals do not depend on the parameters at the start (zero Jacobian)"
            ),
            SolveStop::NoiseFloor => write!(
                f,
                "at the noise (a step lowers ‖r‖² by less than the noise's σ²)"
            ),
            SolveStop::MaxIterations => write!(f, "iteration cap reached"),
            SolveStop::Interrupted => write!(f, "interrupted"),
            SolveStop::Failed(e) => write!(f, "failed: {e}"),
        }
    }
}

/// Which problem an iteration worked on. A staged solve first solves an
/// easier problem to bring the start near (the design's targets on an
/// acceleration, integrated once or twice); its residuals, and so its RMS,
/// are in that problem's units, not the posed one's.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Stage {
    /// The problem as posed.
    #[default]
    Posed,
    /// An easier problem solved first; the number is the caller's (a
    /// design's: how many times its acceleration targets are integrated).
    Preliminary(u8),
}

/// One iteration (linearisation), for progress lines and the history.
#[derive(Debug, Clone, PartialEq)]
pub struct Iteration {
    /// 1-based count of linearisations.
    pub iteration: usize,
    /// ½‖r‖² after the iteration.
    pub objective: f64,
    /// √(mean r²) after the iteration.
    pub rms: f64,
    /// 2-norm of the step taken (of the last one tried if none was accepted).
    pub step: f64,
    /// The Levenberg–Marquardt damping λ after the iteration.
    pub damping: f64,
    /// Constraint violation after the iteration.
    pub violation: f64,
    /// Whether a step was accepted.
    pub accepted: bool,
    /// Steps tried (damped retries included).
    pub trials: usize,
    /// Whether the accepted step carried geodesic acceleration.
    pub accelerated: bool,
    /// Whether a QP was solved (some constraint was within reach).
    pub qp: bool,
    /// The parameters after the iteration (the accepted point, or the
    /// unchanged one when no step was accepted): what a progress display
    /// draws the iterate from.
    pub p: Vec<f64>,
    /// The problem it worked on (set by a staged solve's caller).
    pub stage: Stage,
}

/// Counts of the work a solve did.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Work {
    /// Residual evaluations (forward simulations), acceleration probes included.
    pub residuals: usize,
    /// Jacobian evaluations.
    pub jacobians: usize,
    /// QPs solved.
    pub qps: usize,
    /// Seconds in residual evaluations.
    pub residual_s: f64,
    /// Seconds in Jacobian evaluations.
    pub jacobian_s: f64,
    /// Seconds in constraint evaluations.
    pub constraint_s: f64,
    /// Seconds in QPs and linear solves.
    pub linear_s: f64,
    /// Of `linear_s`, seconds in the dense active-set QP.
    pub active_set_s: f64,
}

impl std::ops::AddAssign for Work {
    fn add_assign(&mut self, other: Work) {
        self.residuals += other.residuals;
        self.jacobians += other.jacobians;
        self.qps += other.qps;
        self.residual_s += other.residual_s;
        self.jacobian_s += other.jacobian_s;
        self.constraint_s += other.constraint_s;
        self.linear_s += other.linear_s;
        self.active_set_s += other.active_set_s;
    }
}

/// The result of a solve.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// The best feasible point found (or the least infeasible one if none was).
    pub p: Vec<f64>,
    /// ½‖r‖² at `p`.
    pub objective: f64,
    /// r(p).
    pub residuals: Vec<f64>,
    /// The constraints at `p`.
    pub constraints: Constraints,
    /// Why the solver stopped.
    pub stop: SolveStop,
    /// Iterations: linearisations a step was tried from (the final stop
    /// test at the last point reached is not counted).
    pub iterations: usize,
    /// Work done.
    pub work: Work,
    /// ½‖r‖² at the start.
    pub objective_initial: f64,
    /// Inequality rows active at `p` with positive multipliers: the binding constraints.
    pub binding: Vec<usize>,
    /// The scaled gradient of the Lagrangian at `p` (the stationarity measure).
    pub stationarity: f64,
    /// The residual Jacobian at the last linearisation (at `p`, or at the
    /// point before it when the last step reached the target).
    pub jacobian: DMatrix<f64>,
    /// Every iteration.
    pub history: Vec<Iteration>,
}

impl Outcome {
    /// This outcome as the last stage of a staged solve that began with
    /// `earlier`: iterations, work and history count both stages.
    pub fn after(&mut self, earlier: Outcome) {
        let offset = earlier.iterations;
        let mut history = earlier.history;
        history.extend(self.history.drain(..).map(|mut it| {
            it.iteration += offset;
            it
        }));
        self.history = history;
        self.iterations += offset;
        self.work += earlier.work;
    }

    /// Converged in the one sense [`SolveStop::is_converged`] gives, with the
    /// constraints met.
    pub fn converged(&self, feasibility_tolerance: f64) -> bool {
        self.stop.is_converged() && self.constraints.violation() <= feasibility_tolerance
    }
}
