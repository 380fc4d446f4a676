//! The solve loop, read as named phases (the shape of Clarabel's
//! `solver/core/solver.rs`): initialise; then, until
//! [`Solver::check_termination`] says stop, take one step from the current
//! linearisation ([`Solver::step`]: damped trials until one lowers the
//! merit) and accept it ([`Solver::accept`]: relinearise, update the
//! damping, build the next model); record; finish with the best point.
//!
//! Levenberg–Marquardt with Moré's (1978) scaling, Nielsen's damping update
//! ([`Damping`]) and Transtrum & Sethna's (2012) geodesic acceleration
//! (`trial.rs`); constraints enter as linearised rows of a QP
//! (`direction.rs`), and steps are judged on the ℓ₁ merit ½‖r‖² + μ·violation.

use std::time::Instant;

use nalgebra::{DMatrix, DVector};

use super::candidate::{Direction, Trial};
use super::constraints::Constraints;
use super::curvature::{update_curvature, update_secant};
use super::damping::Damping;
use super::iterate::{Best, Iterate};
use super::least_squares::LeastSquares;
use super::norms::{half_norm2, norm, rms};
use super::settings::Settings;
use super::state::{Model, Progress, Solver, State};
use super::stationarity::stationarity;
use super::status::{Iteration, Outcome, SolveStop, Work};

/// Receives every iteration, and may ask the solver to stop between them.
pub trait Observer {
    /// Called after each iteration.
    fn observe(&mut self, iteration: &Iteration);
    /// Checked before each iteration: `true` stops with [`SolveStop::Interrupted`].
    fn interrupted(&mut self) -> bool {
        false
    }
}

impl<F: FnMut(&Iteration)> Observer for F {
    fn observe(&mut self, iteration: &Iteration) {
        self(iteration)
    }
}

/// An observer that watches nothing.
#[derive(Debug, Clone, Copy, Default)]
pub struct Silent;

impl Observer for Silent {
    fn observe(&mut self, _: &Iteration) {}
}

/// A small step or a small decrease means convergence only while λ is at
/// most this: a step shrunk by heavy damping says the model is poor there,
/// not that the iterate is a fixed point (it then ends as stagnation or no
/// descent, which do not count as converged).
pub(super) const SMALL_STEP_DAMPING: f64 = 1.0;

/// How many times a rejected first step is halved before the damping is
/// raised instead: α = ½ … 1/64 of it (see [`Solver::step`]).
pub(super) const BACKTRACKS: i32 = 6;

/// The last step an iteration tried, for its record.
#[derive(Debug, Clone, Copy, Default)]
struct Tried {
    /// ‖step‖₂.
    size: f64,
    /// Made by a QP.
    qp: bool,
    /// Accepted with the geodesic acceleration.
    accelerated: bool,
}

impl Tried {
    fn accepted(trial: &Trial, dir: &Direction) -> Self {
        Tried {
            size: trial.size,
            qp: dir.qp,
            accelerated: trial.accelerated,
        }
    }

    fn rejected(dir: &Direction) -> Self {
        Tried {
            size: norm(&dir.v),
            qp: dir.qp,
            accelerated: false,
        }
    }
}

/// Minimise ½‖r(p)‖² from `p0` under the problem's constraints.
pub fn solve(
    problem: &dyn LeastSquares,
    p0: &[f64],
    settings: &Settings,
    mut observer: impl Observer,
) -> Outcome {
    let mut solver = Solver {
        problem,
        settings,
        work: Work::default(),
    };
    let mut state = solver.initialise(p0);
    let objective_initial = state.current.objective;
    let mut best = Best::new(&state.current, settings.feasibility_tolerance);
    let mut history = Vec::new();
    let stop = loop {
        if observer.interrupted() {
            break SolveStop::Interrupted;
        }
        if let Some(stop) = solver.check_termination(&state) {
            break stop;
        }
        state.iteration += 1;
        let record = solver.step(&mut state);
        best.offer(&state.current);
        observer.observe(&record);
        history.push(record);
    };
    solver.finish(best, stop, objective_initial, state.iteration, history)
}

impl Solver<'_> {
    /// Phase: evaluate and linearise the start, and build its model.
    fn initialise(&mut self, p0: &[f64]) -> State {
        let (r, jacobian) = self.linearise(p0);
        self.work.residuals += 1;
        let constraints = self.constraints(p0);
        let n = p0.len();
        let mut state = State {
            current: Iterate {
                p: p0.to_vec(),
                objective: half_norm2(&r),
                r,
                constraints,
                jacobian,
                multipliers: Vec::new(),
                stationarity: f64::INFINITY,
            },
            model: None,
            damping: Damping::new(
                self.settings.initial_damping,
                normalised_metric(self.problem, n),
            ),
            penalty: 1.0,
            curvature: DMatrix::zeros(n, n),
            secant: self.settings.secant.then(|| DMatrix::zeros(n, n)),
            took_first_trial: true,
            slow: 0,
            within_noise: 0,
            iteration: 0,
            last: None,
        };
        if state.current.is_finite() && !self.target_met(&state.current) {
            self.build_model(&mut state);
        }
        state
    }

    /// Phase: the damped model at the current linearisation, its first step,
    /// the stationarity measure with that step's multipliers, and the merit's
    /// penalty raised to twice the largest multiplier.
    fn build_model(&mut self, state: &mut State) {
        let at = &state.current;
        let jt = at.jacobian.transpose();
        let gauss_newton = &jt * &at.jacobian + &*state.second_order();
        let gradient = &jt * DVector::from_column_slice(&at.r);
        state.damping.rescale(&gauss_newton);
        let first = self.direction(state, &gauss_newton, &gradient);
        if let Ok(dir) = &first {
            let (measure, fitted) = stationarity(&state.current, &gradient);
            state.current.stationarity = measure;
            state.current.multipliers = fitted;
            state
                .current
                .multipliers
                .extend(dir.ineq_multipliers.iter().copied());
            if dir.qp {
                state.penalty = dir
                    .ineq_multipliers
                    .iter()
                    .map(|m| m.1.abs())
                    .chain(dir.eq_multipliers.iter().map(|y| y.abs()))
                    .fold(state.penalty, |a, z| a.max(2.0 * z));
            }
        }
        let predicted_decrease = first.as_ref().map_or(f64::INFINITY, |dir| {
            let at = &state.current;
            let v = DVector::from_column_slice(&dir.v);
            let model_r = DVector::from_column_slice(&at.r) + &at.jacobian * &v;
            let curved = 0.5 * v.dot(&(&*state.second_order() * &v));
            at.objective - 0.5 * model_r.norm_squared() - curved
        });
        state.model = Some(Model {
            gauss_newton,
            gradient,
            first,
            predicted_decrease,
        });
    }

    /// The one stop test, on the state as it stands before an iteration.
    pub(super) fn check_termination(&self, state: &State) -> Option<SolveStop> {
        let at = &state.current;
        if state.iteration == 0 {
            // Every path that builds settings (a builder, a spec, a stage's
            // derived copy) is checked here once, before the first step.
            if let Err(e) = self.settings.validate() {
                return Some(SolveStop::Failed(format!("settings: {e}")));
            }
        }
        if state.iteration == 0 && !at.is_finite() {
            let why = "the residuals or constraints are not finite at the start";
            return Some(SolveStop::Failed(why.into()));
        }
        if self.target_met(at) {
            return Some(SolveStop::TargetReached);
        }
        if state.iteration == 0 && at.objective > 0.0 && at.jacobian.iter().all(|v| *v == 0.0) {
            // Its gradient is zero too, but this is no local minimum.
            return Some(SolveStop::Insensitive);
        }
        match &state.last {
            Some(Progress::Failed(e)) => return Some(SolveStop::Failed(format!("QP: {e}"))),
            Some(Progress::NoDescent) => return Some(SolveStop::NoDescent),
            Some(Progress::Accepted { negligible: true }) => return Some(SolveStop::SmallStep),
            _ => {}
        }
        if state.slow >= self.settings.stagnation.steps {
            return Some(SolveStop::Stagnated);
        }
        if let Some(model) = &state.model {
            let dir = match &model.first {
                Ok(dir) => dir,
                Err(e) => return Some(SolveStop::Failed(format!("QP: {e}"))),
            };
            let feasible = self.feasible(&at.constraints);
            if feasible && at.stationarity <= self.settings.gradient_tolerance {
                return Some(SolveStop::Stationary);
            }
            // ‖r‖² falling by less than σ² (what fitting one more degree of
            // freedom of pure noise would lower it by) at the last step and
            // in the model's next, or at two steps in a row.
            let floor = 0.5 * self.settings.noise * self.settings.noise;
            let quiet = match state.within_noise {
                0 => false,
                1 => model.predicted_decrease < floor,
                _ => true,
            };
            if feasible && floor > 0.0 && quiet {
                return Some(SolveStop::NoiseFloor);
            }
            // A step below the parameters' resolution: a fixed point
            // (zero-residual problems end here, MINPACK's xtol).
            if feasible && dir.damping <= SMALL_STEP_DAMPING && self.negligible(&dir.v, &at.p) {
                return Some(SolveStop::SmallStep);
            }
        }
        (state.iteration >= self.settings.max_iterations).then_some(SolveStop::MaxIterations)
    }

    /// Phase: trials from the current model until one lowers the merit,
    /// then accept it. A rejected first step is first backtracked, halved
    /// up to [`BACKTRACKS`] times along itself (a line search, as IPOPT's);
    /// then λ grows after each rejection (Nielsen). Why both: where the
    /// model holds only over a fraction of its step, the first direction
    /// cut short lowers the objective by far more than the damped ones
    /// (measured on a narrow-arc five-term wheel at 64 knots: 27 % at ⅛ of
    /// the first step where the damped step accepted after five rejections
    /// gave 4 %), and λ, left where it was, does not climb and fall again
    /// by 30× at every iteration.
    fn step(&mut self, state: &mut State) -> Iteration {
        let Some(model) = state.model.take() else {
            let why = "no model at the current point".to_string();
            return self.conclude(state, Progress::Failed(why), None, 0);
        };
        let mut next = model.first;
        let mut trials = 0;
        let mut backtracks: Vec<Direction> = Vec::new();
        loop {
            let dir = match next {
                Ok(dir) => dir,
                Err(e) => return self.conclude(state, Progress::Failed(e), None, trials),
            };
            trials += 1;
            state.damping.lambda = dir.damping;
            let tried = self.try_step(state, &dir);
            let accept_ratio = self.settings.accept_ratio;
            if let Some(trial) = tried.filter(|t| t.ratio > accept_ratio && t.ratio.is_finite()) {
                let tried = Tried::accepted(&trial, &dir);
                let progress = self.accept(state, trial, &dir);
                return self.conclude(state, progress, Some(tried), trials);
            }
            if trials == 1 {
                // Made only now the first step failed; popped longest first.
                backtracks = (1..=BACKTRACKS)
                    .rev()
                    .map(|k| dir.shortened(0.5f64.powi(k)))
                    .collect();
            }
            if let Some(shorter) = backtracks.pop() {
                next = Ok(shorter);
                continue;
            }
            state.damping.reject();
            if trials >= self.settings.max_trials {
                let tried = Tried::rejected(&dir);
                return self.conclude(state, Progress::NoDescent, Some(tried), trials);
            }
            next = self.direction(state, &model.gauss_newton, &model.gradient);
        }
    }

    /// Phase: record what an iteration's trials came to.
    fn conclude(
        &mut self,
        state: &mut State,
        progress: Progress,
        tried: Option<Tried>,
        trials: usize,
    ) -> Iteration {
        let accepted = matches!(progress, Progress::Accepted { .. });
        state.took_first_trial = accepted && trials == 1;
        state.last = Some(progress);
        let tried = tried.unwrap_or_default();
        Iteration {
            iteration: state.iteration,
            objective: state.current.objective,
            rms: rms(&state.current.r),
            step: tried.size,
            damping: state.damping.lambda,
            violation: state.current.constraints.violation(),
            accepted,
            trials,
            accelerated: tried.accelerated,
            qp: tried.qp,
            p: state.current.p.clone(),
            stage: super::status::Stage::Posed,
        }
    }

    /// Phase: accept a trial. Update λ, take the full constraints at the new
    /// point, learn their curvature, relinearise (unless the target is met
    /// there: no Jacobian is needed) and build the next model.
    fn accept(&mut self, state: &mut State, trial: Trial, dir: &Direction) -> Progress {
        let before = state.current.objective.max(1e-300);
        let actual_rel = (state.current.objective - trial.objective) / before;
        let predicted_rel = (state.current.objective - trial.predicted_objective) / before;
        let used_damping = state.damping.lambda;
        state.damping.accept(trial.ratio);
        let constraints = self.constraints(&trial.p);
        let s: Vec<f64> = trial
            .p
            .iter()
            .zip(&state.current.p)
            .map(|(a, b)| a - b)
            .collect();
        if self.feasible(&state.current.constraints) && self.feasible(&constraints) {
            // Multipliers of an elastic (infeasible) QP price the slack, not
            // the curvature: learn only between feasible points.
            let multipliers = (&dir.ineq_multipliers[..], &dir.eq_multipliers[..]);
            let before = &state.current.constraints;
            update_curvature(&mut state.curvature, &s, before, &constraints, multipliers);
        }
        let feasible = self.feasible(&constraints);
        let negligible = feasible
            && used_damping <= SMALL_STEP_DAMPING
            && (self.negligible(&s, &trial.p)
                || (actual_rel.abs() <= self.settings.objective_tolerance
                    && predicted_rel.abs() <= self.settings.objective_tolerance
                    && trial.ratio <= 2.0));
        let floor = 0.5 * self.settings.noise * self.settings.noise;
        state.within_noise = if state.current.objective - trial.objective < floor {
            state.within_noise + 1
        } else {
            0
        };
        state.slow = if actual_rel.abs() < self.settings.stagnation.fraction {
            state.slow + 1
        } else {
            0
        };
        let target =
            self.settings.noise == 0.0 && rms(&trial.r) <= self.settings.rms_tolerance && feasible;
        let (r, jacobian) = match (target, trial.jac) {
            (true, _) => (trial.r, state.current.jacobian.clone()),
            (false, Some(jac)) => (trial.r, jac),
            (false, None) => self.linearise(&trial.p),
        };
        if let (Some(secant), false) = (&mut state.secant, target) {
            update_secant(secant, &s, &state.current.jacobian, &jacobian, &r);
        }
        state.current = Iterate {
            p: trial.p,
            r,
            objective: trial.objective,
            constraints,
            jacobian,
            multipliers: dir.ineq_multipliers.clone(),
            stationarity: state.current.stationarity,
        };
        if !target {
            self.build_model(state);
        }
        Progress::Accepted { negligible }
    }

    /// Phase: the outcome, from the best point.
    fn finish(
        self,
        best: Best,
        stop: SolveStop,
        objective_initial: f64,
        iterations: usize,
        history: Vec<Iteration>,
    ) -> Outcome {
        let mut point = best.point;
        if !point.stationarity.is_finite() {
            // Never measured: the start met the target on arrival.
            let gradient = point.jacobian.transpose() * DVector::from_column_slice(&point.r);
            let (measure, fitted) = stationarity(&point, &gradient);
            point.stationarity = if measure.is_finite() { measure } else { 0.0 };
            point.multipliers = fitted;
        }
        let stop = if self.target_met(&point) && point.is_finite() {
            SolveStop::TargetReached
        } else {
            stop
        };
        Outcome {
            binding: point.binding(),
            stationarity: point.stationarity,
            objective: point.objective,
            p: point.p,
            residuals: point.r,
            constraints: point.constraints,
            jacobian: point.jacobian,
            stop,
            iterations,
            work: self.work,
            objective_initial,
            history,
        }
    }

    /// The target RMS reached with the constraints met (never with a noise
    /// given: the solve goes on to the noise floor).
    fn target_met(&self, at: &Iterate) -> bool {
        self.settings.noise == 0.0
            && rms(&at.r) <= self.settings.rms_tolerance
            && self.feasible(&at.constraints)
    }

    /// A step below the parameters' resolution (MINPACK's xtol).
    fn negligible(&self, step: &[f64], p: &[f64]) -> bool {
        let xtol = self.settings.step_tolerance;
        norm(step) <= xtol * (norm(p) + xtol)
    }

    /// The constraints met to the feasibility tolerance.
    pub(super) fn feasible(&self, c: &Constraints) -> bool {
        c.violation() <= self.settings.feasibility_tolerance
    }

    /// r(p), counted and timed.
    pub(super) fn residuals(&mut self, p: &[f64]) -> Vec<f64> {
        let clock = Instant::now();
        let r = self.problem.residuals(p);
        self.work.residuals += 1;
        self.work.residual_s += clock.elapsed().as_secs_f64();
        r
    }

    /// r(p) and its Jacobian, counted and timed.
    pub(super) fn linearise(&mut self, p: &[f64]) -> (Vec<f64>, DMatrix<f64>) {
        let clock = Instant::now();
        let out = self.problem.jacobian(p);
        self.work.jacobians += 1;
        self.work.jacobian_s += clock.elapsed().as_secs_f64();
        out
    }

    /// The constraints at p with their Jacobians, timed.
    fn constraints(&mut self, p: &[f64]) -> Constraints {
        let clock = Instant::now();
        let c = self.problem.constraints(p);
        self.work.constraint_s += clock.elapsed().as_secs_f64();
        c
    }

    /// The constraint values at p (Jacobians may be empty), timed.
    pub(super) fn constraint_values(&mut self, p: &[f64]) -> Constraints {
        let clock = Instant::now();
        let c = self.problem.constraint_values(p);
        self.work.constraint_s += clock.elapsed().as_secs_f64();
        c
    }
}

/// The problem's damping metric with a largest diagonal entry of 1
/// (identity if it gives none or one that is not positive definite).
fn normalised_metric(problem: &dyn LeastSquares, n: usize) -> DMatrix<f64> {
    problem
        .damping_metric()
        .filter(|m| m.shape() == (n, n) && m.iter().all(|v| v.is_finite()))
        .and_then(|m| {
            let top = m.diagonal().max();
            (top > 0.0 && m.clone().cholesky().is_some()).then(|| m / top)
        })
        .unwrap_or_else(|| DMatrix::identity(n, n))
}
