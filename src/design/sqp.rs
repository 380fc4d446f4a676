//! A Gauss–Newton SQP for constrained nonlinear least squares.
//!
//! Each step solves, with clarabel, the QP
//! min ½‖r + J d‖² + ½λ‖d‖² subject to g + G d ≥ 0 (linearised inequalities),
//! h + E d = 0 and a box trust region |d|∞ ≤ Δ, with one elastic slack so the
//! QP is always feasible. Steps are accepted on an ℓ₁ merit function and the
//! trust region grows or shrinks with the ratio of actual to predicted
//! decrease. Rank-deficient Jacobians are handled by the damping and the
//! trust region, not by luck. Rows that cannot become active inside the trust
//! region (g_i > ‖G_i‖₁Δ) are left out of the QP, which keeps it small.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use nalgebra::{DMatrix, DVector};

/// A constrained least-squares problem: min ½‖r(p)‖² s.t. g(p) ≥ 0, h(p) = 0.
pub trait LeastSquares: Sync {
    /// Number of parameters.
    fn dim(&self) -> usize;
    /// r(p).
    fn residuals(&self, p: &[f64]) -> Vec<f64>;
    /// r(p) and its Jacobian (rows: residuals).
    fn jacobian(&self, p: &[f64]) -> (Vec<f64>, DMatrix<f64>);
    /// Constraint values and Jacobians at p.
    fn constraints(&self, p: &[f64]) -> Constraints;
}

/// (name, first row, row count) of each group of inequality rows.
pub type Groups = Vec<(String, usize, usize)>;

/// Constraint values and Jacobians, with named groups for reporting.
#[derive(Debug, Clone)]
pub struct Constraints {
    /// g(p) ≥ 0.
    pub ineq: Vec<f64>,
    pub ineq_jac: DMatrix<f64>,
    /// h(p) = 0.
    pub eq: Vec<f64>,
    pub eq_jac: DMatrix<f64>,
    /// (name, first row, row count) of each inequality group.
    pub groups: Groups,
}

impl Constraints {
    /// None at all, for `n` parameters.
    pub fn none(n: usize) -> Self {
        Constraints {
            ineq: Vec::new(),
            ineq_jac: DMatrix::zeros(0, n),
            eq: Vec::new(),
            eq_jac: DMatrix::zeros(0, n),
            groups: Vec::new(),
        }
    }

    /// Total violation Σ max(0, −g) + Σ |h|.
    pub fn violation(&self) -> f64 {
        self.ineq.iter().map(|g| (-g).max(0.0)).sum::<f64>()
            + self.eq.iter().map(|h| h.abs()).sum::<f64>()
    }

    /// The group a row belongs to.
    pub fn group_of(&self, row: usize) -> &str {
        self.groups
            .iter()
            .find(|(_, start, len)| row >= *start && row < start + len)
            .map_or("constraint", |g| g.0.as_str())
    }
}

/// Solver settings (plain data with defaults).
#[derive(Debug, Clone, Copy)]
pub struct SqpSettings {
    pub max_iterations: usize,
    /// Stop once √(mean r²) is below this (with the constraints met).
    pub rms_tolerance: f64,
    pub initial_radius: f64,
    pub max_radius: f64,
    pub min_radius: f64,
    /// Accept a step when actual/predicted merit decrease exceeds this.
    pub accept_ratio: f64,
    /// Relative damping λ/max diag(JᵀJ): makes the QP strictly convex, so
    /// directions a rank-deficient Jacobian cannot see take no step.
    pub damping: f64,
    /// Constraint violation tolerated as "met".
    pub feasibility_tolerance: f64,
    /// Stop after this many accepted steps in a row that each improve the objective by less than this fraction.
    pub stagnation: (usize, f64),
}

impl Default for SqpSettings {
    fn default() -> Self {
        SqpSettings {
            max_iterations: 60,
            rms_tolerance: 0.0,
            initial_radius: 1.0,
            max_radius: 4.0,
            min_radius: 1e-10,
            accept_ratio: 1e-4,
            damping: 1e-9,
            feasibility_tolerance: 1e-9,
            stagnation: (4, 1e-6),
        }
    }
}

/// Why the solver stopped.
#[derive(Debug, Clone, PartialEq)]
pub enum SqpStop {
    /// RMS below tolerance with constraints met.
    Converged,
    /// The step (trust region) shrank below its floor: a local minimum.
    SmallStep,
    /// Accepted steps stopped improving the objective.
    Stagnated,
    MaxIterations,
    /// The QP solver failed.
    QpFailure(String),
}

/// One accepted or rejected iteration, for progress lines.
#[derive(Debug, Clone)]
pub struct Iteration {
    pub iteration: usize,
    pub objective: f64,
    pub rms: f64,
    pub step: f64,
    pub radius: f64,
    pub violation: f64,
    pub accepted: bool,
}

/// The result of a solve.
#[derive(Debug, Clone)]
pub struct SqpResult {
    /// The best feasible point found (or the least infeasible if none was).
    pub p: Vec<f64>,
    pub objective: f64,
    pub residuals: Vec<f64>,
    pub constraints: Constraints,
    pub stop: SqpStop,
    pub iterations: usize,
    pub forward_sims: usize,
    pub jacobians: usize,
    pub objective_initial: f64,
    /// Rows active (≈ 0) at the solution with positive multipliers: the binding constraints.
    pub binding: Vec<usize>,
    pub history: Vec<Iteration>,
}

fn half_norm2(r: &[f64]) -> f64 {
    0.5 * r.iter().map(|v| v * v).sum::<f64>()
}

fn rms(r: &[f64]) -> f64 {
    if r.is_empty() {
        0.0
    } else {
        (2.0 * half_norm2(r) / r.len() as f64).sqrt()
    }
}

/// A QP step: d, predicted decrease of the model objective, linearised
/// violation after the step, and the largest multiplier.
struct Step {
    d: Vec<f64>,
    /// gᵀd and dᵀ(JᵀJ)d, to predict the decrease along a shortened step.
    slope: f64,
    curvature: f64,
    violation: f64,
    multiplier: f64,
    /// Inequality rows in the QP and their multipliers.
    duals: Vec<(usize, f64)>,
}

/// Dense column-major CSC of a matrix, keeping only the upper triangle if asked.
fn csc(m: &DMatrix<f64>, upper: bool) -> CscMatrix<f64> {
    let (rows, cols) = m.shape();
    let (mut colptr, mut rowval, mut nzval) = (vec![0], Vec::new(), Vec::new());
    for c in 0..cols {
        for r in 0..rows {
            let v = m[(r, c)];
            if v != 0.0 && (!upper || r <= c) {
                rowval.push(r);
                nzval.push(v);
            }
        }
        colptr.push(rowval.len());
    }
    CscMatrix::new(rows, cols, colptr, rowval, nzval)
}

/// The inequality rows worth giving the QP: a row can only become active
/// inside ‖d‖₂ ≤ Δ if g ≤ ‖G_i‖₂Δ.
fn candidate_rows(c: &Constraints, radius: f64) -> Vec<usize> {
    (0..c.ineq.len())
        .filter(|&i| c.ineq[i] <= c.ineq_jac.row(i).norm() * radius * 1.0001 + 1e-300)
        .collect()
}

/// The QP for one step: first to 1e-7 without equilibration (fast), and if
/// clarabel cannot solve that, once more with its careful defaults.
fn solve_qp(
    r: &[f64],
    jac: &DMatrix<f64>,
    c: &Constraints,
    radius: f64,
    damping: f64,
    penalty: f64,
) -> Result<Step, String> {
    solve_qp_with(r, jac, c, radius, damping, penalty, true)
        .or_else(|_| solve_qp_with(r, jac, c, radius, damping, penalty, false))
}

#[allow(clippy::too_many_arguments)]
fn solve_qp_with(
    r: &[f64],
    jac: &DMatrix<f64>,
    c: &Constraints,
    radius: f64,
    damping: f64,
    penalty: f64,
    fast: bool,
) -> Result<Step, String> {
    let n = jac.ncols();
    let jt = jac.transpose();
    let gauss_newton = &jt * jac;
    let scale = (0..n)
        .map(|i| gauss_newton[(i, i)])
        .fold(0.0, f64::max)
        .max(1e-300);
    let mut hessian = gauss_newton.clone();
    for i in 0..n {
        hessian[(i, i)] += damping * scale;
    }
    let gradient = &jt * DVector::from_column_slice(r);
    // Variables: d (n) and one elastic slack t ≥ 0 shared by all inequalities.
    let nv = n + 1;
    let mut p = DMatrix::zeros(nv, nv);
    p.view_mut((0, 0), (n, n)).copy_from(&hessian);
    let mut q: Vec<f64> = gradient.iter().copied().collect();
    q.push(penalty);
    let rows = candidate_rows(c, radius);
    let (ne, ni) = (c.eq.len(), rows.len());
    let m = ne + ni + 1 + n + 1;
    let mut a = DMatrix::zeros(m, nv);
    let mut b = vec![0.0; m];
    // Equalities h + E d = 0  →  −E d + s = h, s = 0.
    for i in 0..ne {
        for j in 0..n {
            a[(i, j)] = -c.eq_jac[(i, j)];
        }
        b[i] = c.eq[i];
    }
    // Inequalities g + G d + t ≥ 0  →  −G d − t + s = g, s ≥ 0.
    for (k, &i) in rows.iter().enumerate() {
        for j in 0..n {
            a[(ne + k, j)] = -c.ineq_jac[(i, j)];
        }
        a[(ne + k, n)] = -1.0;
        b[ne + k] = c.ineq[i];
    }
    // t ≥ 0, then the trust region (Δ, d) in the second-order cone: ‖d‖₂ ≤ Δ.
    a[(ne + ni, n)] = -1.0;
    b[ne + ni + 1] = radius;
    for j in 0..n {
        a[(ne + ni + 2 + j, j)] = -1.0;
    }
    let cones = [
        SupportedConeT::ZeroConeT(ne),
        SupportedConeT::NonnegativeConeT(ni + 1),
        SupportedConeT::SecondOrderConeT(n + 1),
    ];
    let tolerance = if fast { 1e-7 } else { 1e-8 };
    let qp_settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .max_iter(200)
        .equilibrate_enable(!fast)
        .tol_gap_abs(tolerance)
        .tol_gap_rel(tolerance)
        .tol_feas(tolerance)
        .build()
        .map_err(|e| format!("{e:?}"))?;
    let mut solver =
        DefaultSolver::new(&csc(&p, true), &q, &csc(&a, false), &b, &cones, qp_settings)
            .map_err(|e| format!("{e:?}"))?;
    solver.solve();
    let status = solver.solution.status;
    if std::env::var_os("KINSHAPE_DEBUG").is_some() {
        eprintln!(
            "  qp: status {status:?}, |g| {:.3e}, rows {ni}, t {:.3e}, iterations {}",
            gradient.norm(),
            solver.solution.x[n],
            solver.solution.iterations
        );
    }
    if !matches!(status, SolverStatus::Solved | SolverStatus::AlmostSolved) {
        return Err(format!("QP status {status:?}"));
    }
    let d: Vec<f64> = solver.solution.x[..n].to_vec();
    let dv = DVector::from_column_slice(&d);
    // Predicted by the undamped Gauss–Newton model.
    let (slope, curvature) = (gradient.dot(&dv), dv.dot(&(&gauss_newton * &dv)));
    let lin = |i: usize| {
        c.ineq[i]
            + c.ineq_jac
                .row(i)
                .iter()
                .zip(&d)
                .map(|(g, x)| g * x)
                .sum::<f64>()
    };
    let lin_eq = |i: usize| {
        c.eq[i]
            + c.eq_jac
                .row(i)
                .iter()
                .zip(&d)
                .map(|(g, x)| g * x)
                .sum::<f64>()
    };
    let violation = rows.iter().map(|&i| (-lin(i)).max(0.0)).sum::<f64>()
        + (0..ne).map(|i| lin_eq(i).abs()).sum::<f64>();
    let z = &solver.solution.z;
    let multiplier = z[..ne + ni].iter().map(|v| v.abs()).fold(0.0, f64::max);
    let duals = rows
        .iter()
        .enumerate()
        .map(|(k, &i)| (i, z[ne + k]))
        .collect();
    Ok(Step {
        d,
        slope,
        curvature,
        violation,
        multiplier,
        duals,
    })
}

/// Minimise ½‖r(p)‖² from p0 under the problem's constraints.
pub fn solve(
    problem: &dyn LeastSquares,
    p0: &[f64],
    settings: &SqpSettings,
    mut observe: impl FnMut(&Iteration),
) -> SqpResult {
    let mut p = p0.to_vec();
    let (mut r, mut jac) = problem.jacobian(&p);
    let mut c = problem.constraints(&p);
    let (mut sims, mut jacobians) = (1usize, 1usize);
    let objective_initial = half_norm2(&r);
    let mut radius = settings.initial_radius;
    let damping = settings.damping;
    let mut penalty: f64 = 1.0;
    let mut history = Vec::new();
    let mut best = (p.clone(), r.clone(), c.clone(), objective_initial);
    let mut slow = 0usize;
    let mut last_duals: Vec<(usize, f64)> = Vec::new();
    let feasible = |c: &Constraints| c.violation() <= settings.feasibility_tolerance;
    let mut stop = SqpStop::MaxIterations;
    let mut iteration = 0;
    while iteration < settings.max_iterations {
        if rms(&r) < settings.rms_tolerance && feasible(&c) {
            stop = SqpStop::Converged;
            break;
        }
        iteration += 1;
        let step = match solve_qp(&r, &jac, &c, radius, damping, penalty.max(1.0) * 1e3) {
            Ok(s) => s,
            Err(e) => {
                stop = SqpStop::QpFailure(e);
                break;
            }
        };
        penalty = penalty.max(2.0 * step.multiplier);
        let f = half_norm2(&r);
        let merit = f + penalty * c.violation();
        let size = step.d.iter().map(|v| v * v).sum::<f64>().sqrt();
        // Try the step, then (rejected) up to two shorter ones along it: a
        // simulation is far cheaper than the Jacobian a new iteration needs.
        let mut outcome = None;
        for alpha in [1.0, 0.4, 0.16] {
            let trial: Vec<f64> = p.iter().zip(&step.d).map(|(a, b)| a + alpha * b).collect();
            let r_trial = problem.residuals(&trial);
            sims += 1;
            let c_trial = problem.constraints(&trial);
            let f_trial = half_norm2(&r_trial);
            let merit_trial = if f_trial.is_finite() {
                f_trial + penalty * c_trial.violation()
            } else {
                f64::INFINITY
            };
            let model = -(alpha * step.slope + 0.5 * alpha * alpha * step.curvature);
            let predicted = model + penalty * alpha * (c.violation() - step.violation);
            let ratio = if predicted > 0.0 {
                (merit - merit_trial) / predicted
            } else {
                -1.0
            };
            if std::env::var_os("KINSHAPE_DEBUG").is_some() {
                eprintln!("  α {alpha} ratio {ratio:.3e} predicted {predicted:.3e} actual {:.3e} size {:.3e}", merit - merit_trial, alpha * size);
            }
            if ratio > settings.accept_ratio && merit_trial < merit {
                outcome = Some((alpha, ratio, trial, r_trial, c_trial, f_trial));
                break;
            }
        }
        let accepted = outcome.is_some();
        match outcome {
            Some((alpha, ratio, trial, _, c_trial, f_trial)) => {
                let improvement = (f - f_trial) / f.max(1e-300);
                p = trial;
                (r, jac) = problem.jacobian(&p);
                jacobians += 1;
                c = c_trial;
                last_duals = step.duals;
                if alpha < 1.0 || ratio < 0.25 {
                    radius = 0.5 * alpha * size;
                } else if ratio > 0.75 && size > 0.9 * radius {
                    radius = (3.0 * radius).min(settings.max_radius);
                }
                slow = if improvement.abs() < settings.stagnation.1 {
                    slow + 1
                } else {
                    0
                };
            }
            None => radius = 0.25 * 0.16 * size,
        }
        let objective = half_norm2(&r);
        let better = if feasible(&best.2) {
            feasible(&c) && objective < best.3
        } else {
            feasible(&c) || c.violation() < best.2.violation()
        };
        if better {
            best = (p.clone(), r.clone(), c.clone(), objective);
        }
        let it = Iteration {
            iteration,
            objective,
            rms: rms(&r),
            step: size,
            radius,
            violation: c.violation(),
            accepted,
        };
        observe(&it);
        history.push(it);
        if slow >= settings.stagnation.0 {
            stop = SqpStop::Stagnated;
            break;
        }
        if radius < settings.min_radius {
            stop = SqpStop::SmallStep;
            break;
        }
    }
    if rms(&best.1) < settings.rms_tolerance && feasible(&best.2) {
        stop = SqpStop::Converged;
    }
    let (p, residuals, constraints, objective) = best;
    let binding = last_duals
        .iter()
        .filter(|(i, z)| *z > 1e-9 && constraints.ineq.get(*i).is_some_and(|g| g.abs() < 1e-6))
        .map(|(i, _)| *i)
        .collect();
    SqpResult {
        p,
        objective,
        residuals,
        constraints,
        stop,
        iterations: iteration,
        forward_sims: sims,
        jacobians,
        objective_initial,
        binding,
        history,
    }
}

/// RMS of a residual vector.
pub fn residual_rms(r: &[f64]) -> f64 {
    rms(r)
}
