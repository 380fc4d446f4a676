//! Phase: the damped step at one linearisation. The plain
//! Levenberg–Marquardt step when it keeps every linearised constraint;
//! otherwise the exact QP over the linearised rows (the dual active-set
//! method), and clarabel's interior-point QP with an elastic slack only
//! where that fails (rows that cannot all be met, or not within the cap).

use std::time::Instant;

use nalgebra::{DMatrix, DVector};

use super::candidate::Direction;
use super::constraints::Constraints;
use super::dual_qp::capped_dual_qp;
use super::norms::norm;
use super::state::{Solver, State};
use super::step::{solve_qp, DampedSystem};

/// Rounds of adding violated rows to the interior-point QP's working set.
const WORKING_SET_ROUNDS: usize = 6;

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
            let Some(system) =
                DampedSystem::new(gauss_newton, gradient, damping, &state.damping.metric)
            else {
                // Rounding in a learned second-order term can leave H a hair
                // short of definite at light damping: damp more, as LM does.
                if damping > 1e30 {
                    return Err("the damped Gauss–Newton matrix is not positive definite".into());
                }
                damping = (damping * 4.0).max(1e-10);
                continue;
            };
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
