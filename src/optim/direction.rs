//! Phase: the damped step at one linearisation. The plain
//! Levenberg–Marquardt step when it keeps every linearised constraint;
//! otherwise the exact QP over the linearised rows (the dual active-set
//! method), and clarabel's interior-point QP with an elastic slack only
//! where that fails (rows that cannot all be met, or not within the cap).

use std::time::Instant;

use nalgebra::{DMatrix, DVector};

use super::dual_qp::capped_dual_qp;
use super::solver::{norm, Solver, State};
use super::step::{polish, solve_qp, DampedSystem, QpStep};
use super::Constraints;

/// Rounds of adding violated rows to the interior-point QP's working set.
const WORKING_SET_ROUNDS: usize = 6;

/// One candidate step at the current damping.
pub(super) struct Direction {
    /// The step.
    pub v: Vec<f64>,
    /// (inequality row, multiplier) of the rows the QP held.
    pub ineq_multipliers: Vec<(usize, f64)>,
    /// One multiplier per equality row.
    pub eq_multipliers: Vec<f64>,
    /// Whether a QP made it (some constraint was within reach).
    pub qp: bool,
    /// The damped system it solves.
    pub system: DampedSystem,
    /// The λ this step was made with (raised to fit the step cap).
    pub damping: f64,
    /// A fraction of another direction's step (a backtrack): tried as it
    /// is, without the geodesic acceleration.
    pub backtrack: Option<f64>,
}

impl Direction {
    /// This direction's step shortened to `alpha` of it: still within every
    /// linearised row met at the current point (g + G(αd) = (1 − α)g +
    /// α(g + Gd)), and still the model's descent.
    pub(super) fn shortened(&self, alpha: f64) -> Self {
        Direction {
            v: self.v.iter().map(|v| v * alpha).collect(),
            ineq_multipliers: self.ineq_multipliers.clone(),
            eq_multipliers: self.eq_multipliers.clone(),
            qp: self.qp,
            system: self.system.clone(),
            damping: self.damping,
            backtrack: Some(alpha),
        }
    }

    /// A QP step that is already exact (the active-set solve, or a polished one).
    fn exact(step: QpStep, system: DampedSystem, damping: f64) -> Self {
        Direction {
            v: step.d,
            ineq_multipliers: step.ineq_multipliers,
            eq_multipliers: step.eq_multipliers,
            qp: true,
            system,
            damping,
            backtrack: None,
        }
    }

    /// The interior-point QP's step, polished on its active set where that holds.
    fn from_qp(
        step: QpStep,
        system: DampedSystem,
        damping: f64,
        c: &Constraints,
        tol: f64,
    ) -> Self {
        let step = polish(&system, c, &step, tol).unwrap_or(step);
        Direction::exact(step, system, damping)
    }
}

impl Solver<'_> {
    /// The damped step at the state's λ for the model (JᵀJ + C, Jᵀr).
    pub(super) fn direction(
        &mut self,
        state: &State,
        gauss_newton: &DMatrix<f64>,
        gradient: &DVector<f64>,
    ) -> Result<Direction, String> {
        let clock = Instant::now();
        let result = self.plain_or_qp(state, gauss_newton, gradient);
        self.work.linear_s += clock.elapsed().as_secs_f64();
        result
    }

    fn plain_or_qp(
        &mut self,
        state: &State,
        gauss_newton: &DMatrix<f64>,
        gradient: &DVector<f64>,
    ) -> Result<Direction, String> {
        let (system, v, damping) = self.capped_plain_step(state, gauss_newton, gradient)?;
        let c = &state.current.constraints;
        let broken = self.broken_rows(c, &v);
        if c.eq.is_empty() && self.feasible(c) && !broken.iter().any(|b| *b) {
            return Ok(Direction {
                v,
                ineq_multipliers: Vec::new(),
                eq_multipliers: Vec::new(),
                qp: false,
                system,
                damping,
                backtrack: None,
            });
        }
        let clock = Instant::now();
        let found = capped_dual_qp(
            &system,
            c,
            self.settings.feasibility_tolerance,
            self.settings.max_step,
        );
        self.work.active_set_s += clock.elapsed().as_secs_f64();
        if let Some(step) = found {
            self.work.qps += 1;
            return Ok(Direction::exact(step, system, damping));
        }
        self.elastic_qp(state, system, damping, &broken)
    }

    /// The step cap: damp more until the plain step fits (cheap: n × n).
    fn capped_plain_step(
        &self,
        state: &State,
        gauss_newton: &DMatrix<f64>,
        gradient: &DVector<f64>,
    ) -> Result<(DampedSystem, Vec<f64>, f64), String> {
        let mut damping = state.damping.lambda;
        loop {
            let system = DampedSystem::new(gauss_newton, gradient, damping, &state.damping.metric)
                .ok_or("the damped Gauss–Newton matrix is not positive definite")?;
            let v: Vec<f64> = system.solve_negative(gradient).iter().copied().collect();
            if norm(&v) <= self.settings.max_step || damping > 1e30 {
                return Ok((system, v, damping));
            }
            damping *= 4.0;
        }
    }

    /// Which linearised rows the step d breaks.
    fn broken_rows(&self, c: &Constraints, d: &[f64]) -> Vec<bool> {
        let tol = self.settings.feasibility_tolerance;
        c.linearised_all(d)
            .iter()
            .map(|v| *v < -tol * 1e-3)
            .collect()
    }

    /// The interior-point QP with an elastic slack over a working set of the
    /// rows the plain step breaks (and those active now), grown until no
    /// row is broken, then over every row.
    fn elastic_qp(
        &mut self,
        state: &State,
        system: DampedSystem,
        damping: f64,
        broken_plain: &[bool],
    ) -> Result<Direction, String> {
        let c = &state.current.constraints;
        let tol = self.settings.feasibility_tolerance;
        let max_step = self.settings.max_step;
        let mut rows: Vec<usize> = (0..c.ineq.len())
            .filter(|&i| broken_plain[i] || c.ineq[i] <= tol)
            .collect();
        let elastic = state.penalty.max(1.0) * 1e3;
        for _ in 0..WORKING_SET_ROUNDS {
            let step = solve_qp(&system, c, &rows, max_step, elastic)?;
            self.work.qps += 1;
            let broken = self.broken_rows(c, &step.d);
            let extra: Vec<usize> = (0..c.ineq.len())
                .filter(|i| broken[*i] && !rows.contains(i))
                .collect();
            if extra.is_empty() {
                return Ok(Direction::from_qp(step, system, damping, c, tol));
            }
            rows.extend(extra);
            rows.sort_unstable();
        }
        let all: Vec<usize> = (0..c.ineq.len()).collect();
        let step = solve_qp(&system, c, &all, max_step, elastic)?;
        self.work.qps += 1;
        Ok(Direction::from_qp(step, system, damping, c, tol))
    }
}
