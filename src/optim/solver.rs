//! The solve loop, read as named phases: linearise, find the damped step
//! (a QP only when a constraint is in reach), probe the curvature for the
//! geodesic acceleration, try the step, update the damping, record.
//!
//! Levenberg–Marquardt with Moré's (1978) scaling D² = running max of
//! diag(JᵀJ), Nielsen's damping update, and Transtrum & Sethna's (2012)
//! geodesic acceleration a = −H⁻¹Jᵀr_vv, where r_vv, the second directional
//! derivative of r along the velocity v, costs one residual evaluation by
//! finite differences. Constraints enter as linearised rows of a QP with an
//! elastic slack, and steps are judged on the ℓ₁ merit ½‖r‖² + μ·violation.

use std::time::Instant;

use nalgebra::{DMatrix, DVector};

use super::dual_qp::capped_dual_qp;
use super::step::{polish, solve_qp, DampedSystem, QpStep};
use super::{Constraints, Iteration, LeastSquares, Outcome, Settings, StopReason, Work};

/// Receives every iteration, and may ask the solver to stop between them.
pub trait Observer {
    /// Called after each iteration.
    fn observe(&mut self, iteration: &Iteration);
    /// Checked before each iteration: `true` stops with [`StopReason::Interrupted`].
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

/// ½‖r‖².
pub fn half_norm2(r: &[f64]) -> f64 {
    0.5 * r.iter().map(|v| v * v).sum::<f64>()
}

/// The singular values of `m`, largest first, divided by the largest (all 0
/// for a zero matrix): how well each direction is determined.
pub fn relative_singular_values(m: &DMatrix<f64>) -> Vec<f64> {
    let mut s: Vec<f64> = m
        .clone()
        .svd(false, false)
        .singular_values
        .iter()
        .copied()
        .collect();
    s.sort_by(|a, b| b.total_cmp(a));
    let top = s.first().copied().unwrap_or(0.0);
    s.iter()
        .map(|v| if top > 0.0 { v / top } else { 0.0 })
        .collect()
}

/// √(mean r²), 0 for no residuals.
pub fn rms(r: &[f64]) -> f64 {
    if r.is_empty() {
        0.0
    } else {
        (2.0 * half_norm2(r) / r.len() as f64).sqrt()
    }
}

/// A row this close to its bound (relative to its gradient) counts as
/// active when the multipliers are fitted for the stationarity test.
const NEAR_ACTIVE: f64 = 1e-6;
/// Most that λ falls after one very good step (ratio ≈ 1). Nielsen's rule
/// caps it at 3; the curvature-aware metric damps weakly determined, rough
/// directions hard, and a faster release reaches them sooner (recover_ks2
/// at 16/32/64 knots: 5/15/12 iterations, against 5/21/24 with 3).
const MAX_DAMPING_DROP: f64 = 30.0;
/// A small step or a small decrease means convergence only while λ is at
/// most this: a step shrunk by heavy damping says the model is poor there,
/// not that the iterate is a fixed point (it then ends as stagnation or no
/// descent, which do not count as converged).
const SMALL_STEP_DAMPING: f64 = 1.0;
/// Smallest damping λ kept.
const MIN_DAMPING: f64 = 1e-12;
/// Finite-difference step (in units of v) for the second directional derivative.
const PROBE: f64 = 0.1;
/// Rounds of adding violated rows to the QP's working set.
const WORKING_SET_ROUNDS: usize = 6;

/// Where the solver stands.
struct State {
    p: Vec<f64>,
    r: Vec<f64>,
    jac: DMatrix<f64>,
    /// The last iteration's first trial was accepted.
    took_first_trial: bool,
    c: Constraints,
    objective: f64,
    /// λ and Nielsen's growth factor ν.
    damping: f64,
    growth: f64,
    /// s·M: the problem's damping metric M (identity by default) scaled by
    /// s, the running max of diag(JᵀJ), so that λ is dimensionless.
    metric: DMatrix<f64>,
    /// M normalised to a largest diagonal entry of 1.
    shape: DMatrix<f64>,
    /// The running max of diag(JᵀJ).
    scale: f64,
    /// μ of the ℓ₁ merit.
    penalty: f64,
    /// Accepted steps in a row that barely lowered the objective.
    slow: usize,
    /// −Σ zᵢ∇²gᵢ − Σ yᵢ∇²hᵢ, the constraints' share of the Lagrangian's
    /// Hessian, by BFGS secant updates (kept positive semidefinite: negative
    /// curvature is left to the damping).
    curvature: DMatrix<f64>,
}

impl State {
    fn merit(&self) -> f64 {
        self.objective + self.penalty * self.c.violation()
    }

    fn update_scale(&mut self, gauss_newton: &DMatrix<f64>) {
        let top = (0..gauss_newton.nrows())
            .map(|i| gauss_newton[(i, i)])
            .fold(self.scale, f64::max);
        self.scale = top.max(1e-300);
        self.metric = &self.shape * self.scale;
    }

    /// ‖x‖ in the damping metric.
    fn metric_norm(&self, x: &[f64]) -> f64 {
        let x = DVector::from_column_slice(x);
        x.dot(&(&self.shape * &x)).max(0.0).sqrt()
    }
}

/// One candidate step at the current damping.
struct Direction {
    v: Vec<f64>,
    ineq_multipliers: Vec<(usize, f64)>,
    eq_multipliers: Vec<f64>,
    qp: bool,
    system: DampedSystem,
    /// The λ this step was made with (raised to fit the step cap).
    damping: f64,
}

impl Direction {
    /// The QP's step, polished on its active set where that holds.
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

    /// A QP step that is already exact (the active-set solve, or a polished one).
    fn exact(step: QpStep, system: DampedSystem, damping: f64) -> Self {
        Direction {
            v: step.d,
            ineq_multipliers: step.ineq_multipliers,
            eq_multipliers: step.eq_multipliers,
            qp: true,
            system,
            damping,
        }
    }
}

/// A step tried and its outcome.
struct Trial {
    p: Vec<f64>,
    r: Vec<f64>,
    /// The Jacobian at `p`, when the trial was evaluated as a linearisation.
    jac: Option<DMatrix<f64>>,
    objective: f64,
    ratio: f64,
    predicted_objective: f64,
    size: f64,
    accelerated: bool,
}

struct Solver<'a> {
    problem: &'a dyn LeastSquares,
    settings: &'a Settings,
    work: Work,
}

impl Solver<'_> {
    fn residuals(&mut self, p: &[f64]) -> Vec<f64> {
        let clock = Instant::now();
        let r = self.problem.residuals(p);
        self.work.residuals += 1;
        self.work.residual_s += clock.elapsed().as_secs_f64();
        r
    }

    fn linearise(&mut self, p: &[f64]) -> (Vec<f64>, DMatrix<f64>) {
        let clock = Instant::now();
        let out = self.problem.jacobian(p);
        self.work.jacobians += 1;
        self.work.jacobian_s += clock.elapsed().as_secs_f64();
        out
    }

    fn constraints(&mut self, p: &[f64]) -> Constraints {
        let clock = Instant::now();
        let c = self.problem.constraints(p);
        self.work.constraint_s += clock.elapsed().as_secs_f64();
        c
    }

    fn constraint_values(&mut self, p: &[f64]) -> Constraints {
        let clock = Instant::now();
        let c = self.problem.constraint_values(p);
        self.work.constraint_s += clock.elapsed().as_secs_f64();
        c
    }

    fn feasible(&self, c: &Constraints) -> bool {
        c.violation() <= self.settings.feasibility_tolerance
    }

    /// Phase: the damped step at λ. The plain LM step when it keeps every
    /// linearised constraint; otherwise the QP over a working set of the rows
    /// it breaks (and those active now), grown until no row is broken.
    fn direction(
        &mut self,
        state: &State,
        gn: &DMatrix<f64>,
        g: &DVector<f64>,
    ) -> Result<Direction, String> {
        let clock = Instant::now();
        let result = self.direction_inner(state, gn, g);
        self.work.linear_s += clock.elapsed().as_secs_f64();
        result
    }

    fn direction_inner(
        &mut self,
        state: &State,
        gn: &DMatrix<f64>,
        g: &DVector<f64>,
    ) -> Result<Direction, String> {
        // The step cap: damp more until the plain step fits (cheap: n × n).
        let mut damping = state.damping;
        let (system, v) = loop {
            let system = DampedSystem::new(gn, g, damping, &state.metric)
                .ok_or("the damped Gauss–Newton matrix is not positive definite")?;
            let v: Vec<f64> = system.solve_negative(g).iter().copied().collect();
            if norm(&v) <= self.settings.max_step || damping > 1e30 {
                break (system, v);
            }
            damping *= 4.0;
        };
        let c = &state.c;
        let tol = self.settings.feasibility_tolerance;
        let broken = |d: &[f64]| -> Vec<bool> {
            c.linearised_all(d)
                .iter()
                .map(|v| *v < -tol * 1e-3)
                .collect()
        };
        let broken_v = broken(&v);
        let plain_ok = c.eq.is_empty() && self.feasible(c) && !broken_v.iter().any(|b| *b);
        if plain_ok {
            return Ok(Direction {
                v,
                ineq_multipliers: Vec::new(),
                eq_multipliers: Vec::new(),
                qp: false,
                system,
                damping,
            });
        }
        // The exact QP at this λ with the step cap, by the dual active-set
        // method; the interior-point QP only where that fails.
        let clock = Instant::now();
        let found = capped_dual_qp(&system, c, tol, self.settings.max_step);
        self.work.active_set_s += clock.elapsed().as_secs_f64();
        if let Some(step) = found {
            self.work.qps += 1;
            return Ok(Direction::exact(step, system, damping));
        }
        let mut rows: Vec<usize> = (0..c.ineq.len())
            .filter(|&i| broken_v[i] || c.ineq[i] <= tol)
            .collect();
        let elastic = state.penalty.max(1.0) * 1e3;
        for _ in 0..WORKING_SET_ROUNDS {
            let step = solve_qp(&system, c, &rows, self.settings.max_step, elastic)?;
            self.work.qps += 1;
            let broken_d = broken(&step.d);
            let extra: Vec<usize> = (0..c.ineq.len())
                .filter(|i| broken_d[*i] && !rows.contains(i))
                .collect();
            if extra.is_empty() {
                return Ok(Direction::from_qp(step, system, damping, c, tol));
            }
            rows.extend(extra);
            rows.sort_unstable();
        }
        let step = solve_qp(
            &system,
            c,
            &(0..c.ineq.len()).collect::<Vec<_>>(),
            self.settings.max_step,
            elastic,
        )?;
        self.work.qps += 1;
        Ok(Direction::from_qp(step, system, damping, c, tol))
    }

    /// The scaled gradient of the Lagrangian, ‖Jᵀr − Gᵀz − Eᵀy‖∞ /
    /// (max_j ‖J_j‖ ‖r‖), with multipliers fitted by least squares over the
    /// equalities and the inequality rows active now (z ≥ 0: rows whose
    /// fitted multiplier comes out negative are dropped and the fit redone).
    /// Independent of the QP's tolerance and of the damping.
    fn stationarity(state: &State, g: &DVector<f64>) -> (f64, Vec<(usize, f64)>) {
        let c = &state.c;
        let mut active: Vec<usize> = (0..c.ineq.len())
            .filter(|&i| c.ineq[i].abs() <= NEAR_ACTIVE * c.ineq_jac.row(i).norm().max(1.0))
            .collect();
        let n = g.len();
        let mut grad = g.clone();
        let mut fitted = Vec::new();
        for _ in 0..4 {
            let rows = active.len() + c.eq.len();
            if rows == 0 {
                break;
            }
            let a = DMatrix::from_fn(n, rows, |j, k| {
                if k < active.len() {
                    c.ineq_jac[(active[k], j)]
                } else {
                    c.eq_jac[(k - active.len(), j)]
                }
            });
            let Ok(z) = a.clone().svd(true, true).solve(g, 1e-12) else {
                break;
            };
            let negative: Vec<usize> = (0..active.len()).filter(|&k| z[k] < 0.0).collect();
            if negative.is_empty() {
                grad = g - &a * &z;
                fitted = active.iter().enumerate().map(|(k, i)| (*i, z[k])).collect();
                break;
            }
            active = active
                .iter()
                .enumerate()
                .filter(|(k, _)| !negative.contains(k))
                .map(|(_, i)| *i)
                .collect();
        }
        let column = (0..state.jac.ncols())
            .map(|j| state.jac.column(j).norm())
            .fold(0.0, f64::max);
        let scale = column * norm(&state.r);
        let measure = if scale > 0.0 {
            grad.amax() / scale
        } else {
            0.0
        };
        (measure, fitted)
    }

    /// Phase: the geodesic acceleration a = −H⁻¹Jᵀr_vv along v, with r_vv
    /// from one residual evaluation; `None` if the probe is not finite.
    fn acceleration(&mut self, state: &State, dir: &Direction) -> Option<(Vec<f64>, DVector<f64>)> {
        let probe: Vec<f64> = state
            .p
            .iter()
            .zip(&dir.v)
            .map(|(p, v)| p + PROBE * v)
            .collect();
        let r_probe = self.residuals(&probe);
        if r_probe.iter().any(|x| !x.is_finite()) {
            return None;
        }
        let jv = &state.jac * DVector::from_column_slice(&dir.v);
        let r_vv = DVector::from_iterator(
            state.r.len(),
            (0..state.r.len()).map(|i| 2.0 / PROBE * ((r_probe[i] - state.r[i]) / PROBE - jv[i])),
        );
        let a = dir.system.solve_negative(&(state.jac.transpose() * &r_vv));
        Some((a.iter().copied().collect(), r_vv))
    }

    /// p + d + d̂ with d̂ the least-norm step that moves each active row that
    /// came out below its linearisation back onto it.
    fn second_order_correction(
        &self,
        state: &State,
        dir: &Direction,
        d: &[f64],
        at: &Constraints,
    ) -> Option<Vec<f64>> {
        let tol = self.settings.feasibility_tolerance;
        let c = &state.c;
        let mut rows: Vec<(Vec<f64>, f64)> = Vec::new();
        for &(i, z) in &dir.ineq_multipliers {
            let lin = c.linearised_ineq(i, d);
            if (z > 1e-12 || lin.abs() <= tol.max(1e-12)) && at.ineq[i] < lin.min(0.0) {
                rows.push((
                    c.ineq_jac.row(i).iter().copied().collect(),
                    lin.min(0.0) - at.ineq[i],
                ));
            }
        }
        for i in 0..c.eq.len() {
            let lin = c.eq[i]
                + c.eq_jac
                    .row(i)
                    .iter()
                    .zip(d)
                    .map(|(g, x)| g * x)
                    .sum::<f64>();
            rows.push((c.eq_jac.row(i).iter().copied().collect(), lin - at.eq[i]));
        }
        if rows.is_empty() {
            return None;
        }
        let n = d.len();
        let g = DMatrix::from_fn(rows.len(), n, |i, j| rows[i].0[j]);
        let rhs = DVector::from_iterator(rows.len(), rows.iter().map(|r| r.1));
        let correction = g.svd(true, true).solve(&rhs, 1e-12).ok()?;
        if !correction.iter().all(|v| v.is_finite()) {
            return None;
        }
        Some(
            state
                .p
                .iter()
                .zip(d)
                .zip(correction.iter())
                .map(|((p, d), h)| p + d + h)
                .collect(),
        )
    }

    /// Phase: try p + s, s = v (+ ½a), and judge it on the merit function.
    fn try_step(&mut self, state: &State, dir: &Direction) -> Option<Trial> {
        let mut s = dir.v.clone();
        let mut model_r =
            DVector::from_column_slice(&state.r) + &state.jac * DVector::from_column_slice(&dir.v);
        let mut accelerated = false;
        if self.settings.geodesic_acceleration && !dir.qp {
            let (a, r_vv) = self.acceleration(state, dir)?;
            let scaled = |x: &[f64]| state.metric_norm(x);
            // Where the valley bends faster than the step can follow
            // (Transtrum & Sethna's 2|a| > α|v|), the plain step is tried
            // instead of damping at once: it is often accepted (recover_ks2
            // at 32 knots: 14 iterations, against 15 when such steps were
            // rejected outright).
            let follows = 2.0 * scaled(&a) <= self.settings.acceleration_ratio * scaled(&dir.v);
            let with: Vec<f64> = s.iter().zip(&a).map(|(v, a)| v + 0.5 * a).collect();
            let keeps = (0..state.c.ineq.len()).all(|i| {
                state.c.linearised_ineq(i, &with) >= -self.settings.feasibility_tolerance * 1e-3
                    || state.c.ineq[i] < 0.0
            });
            if follows && keeps && norm(&with) <= self.settings.max_step {
                model_r += 0.5 * (&state.jac * DVector::from_column_slice(&a) + r_vv);
                s = with;
                accelerated = true;
            }
        }
        // The model judges the step as planned; the correction below only
        // repairs the constraints' curvature (the usual SOC convention).
        let planned = s.clone();
        let mut p: Vec<f64> = state.p.iter().zip(&s).map(|(p, s)| p + s).collect();
        let mut c = self.constraint_values(&p);
        if dir.qp {
            // Second-order correction: the constraints are cheap next to a
            // simulation, so pull the active rows back onto their
            // linearised values before simulating (against the Maratos effect).
            if let Some(corrected) = self.second_order_correction(state, dir, &s, &c) {
                let c2 = self.constraint_values(&corrected);
                if c2.violation() < c.violation() {
                    s = corrected.iter().zip(&state.p).map(|(a, b)| a - b).collect();
                    p = corrected;
                    c = c2;
                }
            }
        }
        // The model's prediction, before the evaluation, decides how to
        // evaluate: a Jacobian pass gives the residuals too, so when the
        // last step was taken at once (it probably will be again) and the
        // target is not predicted to be reached (then no Jacobian is
        // needed), evaluate the trial as the next linearisation.
        let sv = DVector::from_column_slice(&planned);
        let predicted_objective =
            0.5 * model_r.norm_squared() + 0.5 * sv.dot(&(&state.curvature * &sv));
        let predicted_rms = (2.0 * predicted_objective / state.r.len().max(1) as f64).sqrt();
        let speculate = state.took_first_trial && predicted_rms > 1.5 * self.settings.rms_tolerance;
        let (r, jac) = if speculate {
            let (r, jac) = self.linearise(&p);
            (r, Some(jac))
        } else {
            (self.residuals(&p), None)
        };
        let objective = half_norm2(&r);
        let finite = objective.is_finite() && c.ineq.iter().chain(&c.eq).all(|v| v.is_finite());
        let merit = if finite {
            objective + state.penalty * c.violation()
        } else {
            f64::INFINITY
        };
        // The model of the Lagrangian: the constraints' curvature along s
        // is what the second-order correction will cost the objective.
        let predicted = state.objective - predicted_objective
            + state.penalty * (state.c.violation() - state.c.linearised_violation(&planned));
        let actual = state.merit() - merit;
        let ratio = if predicted > 0.0 {
            actual / predicted
        } else {
            -1.0
        };
        Some(Trial {
            size: norm(&s),
            p,
            r,
            jac,
            objective,
            ratio,
            predicted_objective,
            accelerated,
        })
    }
}

/// BFGS update of the constraints' curvature from a step s and the change
/// of the constraint Jacobians, weighted by the step's multipliers:
/// w = −Σ zᵢ(∇gᵢ(p + s) − ∇gᵢ(p)) − Σ yᵢ(∇hᵢ(p + s) − ∇hᵢ(p)) ≈ C s.
/// Reset when no constraint carried a multiplier.
fn update_curvature(
    curvature: &mut DMatrix<f64>,
    s: &[f64],
    before: &Constraints,
    after: &Constraints,
    (ineq, eq): &(Vec<(usize, f64)>, Vec<f64>),
) {
    let n = s.len();
    let mut w = DVector::zeros(n);
    let mut any = false;
    for &(i, z) in ineq {
        if z > 0.0 && i < after.ineq.len() {
            w -= (after.ineq_jac.row(i) - before.ineq_jac.row(i)).transpose() * z;
            any = true;
        }
    }
    for (i, y) in eq.iter().enumerate() {
        if i < after.eq.len() {
            w -= (after.eq_jac.row(i) - before.eq_jac.row(i)).transpose() * *y;
            any |= *y != 0.0;
        }
    }
    if !any {
        curvature.fill(0.0);
        return;
    }
    let s = DVector::from_column_slice(s);
    let sw = s.dot(&w);
    if sw.is_nan() || sw <= 1e-12 * s.norm() * w.norm() {
        return;
    }
    let cs = &*curvature * &s;
    let scs = s.dot(&cs);
    if scs > 1e-12 * sw {
        *curvature -= &cs * cs.transpose() / scs;
    }
    *curvature += &w * w.transpose() / sw;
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

/// The Euclidean norm of a step.
pub(super) fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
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
    // Phase: initialise.
    let (r, jac) = solver.linearise(p0);
    solver.work.residuals += 1;
    let c = solver.constraints(p0);
    let objective_initial = half_norm2(&r);
    let mut state = State {
        p: p0.to_vec(),
        took_first_trial: true,
        metric: DMatrix::identity(p0.len(), p0.len()),
        shape: normalised_metric(problem, p0.len()),
        scale: 0.0,
        r,
        jac,
        c,
        objective: objective_initial,
        damping: settings.initial_damping,
        growth: 2.0,
        penalty: 1.0,
        slow: 0,
        curvature: DMatrix::zeros(p0.len(), p0.len()),
    };
    let mut history = Vec::new();
    let mut best = (
        state.p.clone(),
        state.r.clone(),
        state.c.clone(),
        state.objective,
    );
    let mut multipliers: Vec<(usize, f64)> = Vec::new();
    let mut stationarity = f64::INFINITY;
    let mut iteration = 0;
    let start_finite = objective_initial.is_finite()
        && state.jac.iter().all(|v| v.is_finite())
        && state
            .c
            .ineq
            .iter()
            .chain(&state.c.eq)
            .all(|v| v.is_finite());
    let mut stop = if start_finite {
        StopReason::MaxIterations
    } else {
        StopReason::Failed("the residuals or constraints are not finite at the start".into())
    };
    while start_finite && iteration < settings.max_iterations {
        if observer.interrupted() {
            stop = StopReason::Interrupted;
            break;
        }
        if rms(&state.r) <= settings.rms_tolerance && solver.feasible(&state.c) {
            stop = StopReason::TargetReached;
            break;
        }
        iteration += 1;
        // Phase: the damped model at this linearisation.
        let jt = state.jac.transpose();
        let gn = &jt * &state.jac + &state.curvature;
        let g = &jt * DVector::from_column_slice(&state.r);
        state.update_scale(&gn);
        let mut trials = 0;
        let mut last_size = 0.0;
        let mut accepted = None;
        let mut qp = false;
        let mut step_multipliers = (Vec::new(), Vec::new());
        while trials < settings.max_trials {
            let dir = match solver.direction(&state, &gn, &g) {
                Ok(d) => d,
                Err(e) => {
                    stop = StopReason::Failed(format!("QP: {e}"));
                    break;
                }
            };
            if trials == 0 {
                // Phase: stationarity, with the multipliers of this step.
                let (measure, fitted) = Solver::stationarity(&state, &g);
                stationarity = measure;
                // Binding: rows with a positive multiplier, fitted on the
                // active rows or given by this step's QP.
                multipliers = fitted;
                multipliers.extend(dir.ineq_multipliers.iter().copied());
                if dir.qp {
                    state.penalty = dir
                        .ineq_multipliers
                        .iter()
                        .map(|m| m.1.abs())
                        .chain(dir.eq_multipliers.iter().map(|y| y.abs()))
                        .fold(state.penalty, |a, z| a.max(2.0 * z));
                }
                if stationarity <= settings.gradient_tolerance && solver.feasible(&state.c) {
                    stop = StopReason::Stationary;
                    break;
                }
                // A step below the parameters' resolution: a fixed point
                // (zero-residual problems end here, MINPACK's xtol).
                let size = norm(&dir.v);
                if size <= settings.step_tolerance * (norm(&state.p) + settings.step_tolerance)
                    && dir.damping <= SMALL_STEP_DAMPING
                    && solver.feasible(&state.c)
                {
                    stop = StopReason::SmallStep;
                    break;
                }
            }
            trials += 1;
            qp = dir.qp;
            state.damping = dir.damping;
            step_multipliers = (dir.ineq_multipliers.clone(), dir.eq_multipliers.clone());
            last_size = norm(&dir.v);
            match solver.try_step(&state, &dir) {
                Some(t) if t.ratio > settings.accept_ratio && t.ratio.is_finite() => {
                    accepted = Some(t);
                    break;
                }
                _ => {
                    // Phase: damp more and retry (Nielsen).
                    state.damping *= state.growth;
                    state.growth *= 2.0;
                }
            }
        }
        if matches!(
            stop,
            StopReason::Stationary | StopReason::SmallStep | StopReason::Failed(_)
        ) {
            if trials == 0 {
                // Only the stop test ran, at a point the last iteration
                // reached and linearised: not an iteration (as the target
                // test at the top of the loop is not).
                iteration -= 1;
            }
            break;
        }
        let was_accepted = accepted.is_some();
        state.took_first_trial = was_accepted && trials == 1;
        let mut accelerated = false;
        match accepted {
            Some(t) => {
                // Phase: accept, relinearise, update λ.
                let actual_rel = (state.objective - t.objective) / state.objective.max(1e-300);
                let predicted_rel =
                    (state.objective - t.predicted_objective) / state.objective.max(1e-300);
                let p_norm = norm(&t.p);
                let used_damping = state.damping;
                state.damping = (state.damping
                    * MAX_DAMPING_DROP
                        .recip()
                        .max(1.0 - (2.0 * t.ratio - 1.0).powi(3)))
                .max(MIN_DAMPING);
                state.growth = 2.0;
                accelerated = t.accelerated;
                last_size = t.size;
                // The trial's constraints are values only: the full set
                // (with Jacobians) is made once a step is kept.
                let c = solver.constraints(&t.p);
                let s: Vec<f64> = t.p.iter().zip(&state.p).map(|(a, b)| a - b).collect();
                if solver.feasible(&state.c) && solver.feasible(&c) {
                    // Multipliers of an elastic (infeasible) QP price the
                    // slack, not the curvature: learn only between feasible points.
                    update_curvature(&mut state.curvature, &s, &state.c, &c, &step_multipliers);
                }
                if rms(&t.r) <= settings.rms_tolerance && solver.feasible(&c) {
                    // Done: no Jacobian is needed at the last point.
                    stop = StopReason::TargetReached;
                    state.r = t.r;
                } else {
                    let (r, jac) = match t.jac {
                        Some(jac) => (t.r, jac),
                        None => solver.linearise(&t.p),
                    };
                    state.r = r;
                    state.jac = jac;
                }
                state.p = t.p;
                state.c = c;
                state.objective = t.objective;
                state.slow = if actual_rel.abs() < settings.stagnation.1 {
                    state.slow + 1
                } else {
                    0
                };
                let feasible = solver.feasible(&state.c);
                if feasible
                    && used_damping <= SMALL_STEP_DAMPING
                    && (t.size <= settings.step_tolerance * (p_norm + settings.step_tolerance)
                        || (actual_rel.abs() <= settings.objective_tolerance
                            && predicted_rel.abs() <= settings.objective_tolerance
                            && t.ratio <= 2.0))
                {
                    stop = StopReason::SmallStep;
                }
            }
            None => stop = StopReason::NoDescent,
        }
        let better = if solver.feasible(&best.2) {
            solver.feasible(&state.c) && state.objective < best.3
        } else {
            solver.feasible(&state.c) || state.c.violation() < best.2.violation()
        };
        if better {
            best = (
                state.p.clone(),
                state.r.clone(),
                state.c.clone(),
                state.objective,
            );
        }
        let it = Iteration {
            iteration,
            objective: state.objective,
            rms: rms(&state.r),
            step: last_size,
            damping: state.damping,
            violation: state.c.violation(),
            accepted: was_accepted,
            trials,
            accelerated,
            qp,
        };
        observer.observe(&it);
        history.push(it);
        if matches!(
            stop,
            StopReason::SmallStep | StopReason::NoDescent | StopReason::TargetReached
        ) {
            break;
        }
        if state.slow >= settings.stagnation.0 {
            stop = StopReason::Stagnated;
            break;
        }
    }
    if rms(&best.1) <= settings.rms_tolerance && solver.feasible(&best.2) && start_finite {
        stop = StopReason::TargetReached;
    }
    let (p, residuals, constraints, objective) = best;
    let binding = multipliers
        .iter()
        .filter(|(i, z)| *z > 1e-9 && constraints.ineq.get(*i).is_some_and(|g| g.abs() < 1e-6))
        .map(|(i, _)| *i)
        .collect();
    Outcome {
        p,
        objective,
        residuals,
        constraints,
        stop,
        iterations: iteration,
        work: solver.work,
        objective_initial,
        binding,
        stationarity,
        jacobian: state.jac,
        history,
    }
}
