//! The linear algebra of one step, apart from the iteration loop: the
//! damped Gauss–Newton (Levenberg–Marquardt) system, and the QP with the
//! linearised constraints that replaces it when some constraint is in reach.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use nalgebra::{Cholesky, DMatrix, DVector, Dyn};

use super::constraints::Constraints;

/// The damped model at one point: H = JᵀJ + λ·metric, gradient Jᵀr.
#[derive(Clone)]
pub struct DampedSystem {
    /// Jᵀr.
    pub gradient: DVector<f64>,
    /// H = JᵀJ + λ·metric.
    pub hessian: DMatrix<f64>,
    factor: Cholesky<f64, Dyn>,
}

impl DampedSystem {
    /// Factor JᵀJ + λ·metric (the metric positive definite).
    pub fn new(
        gauss_newton: &DMatrix<f64>,
        gradient: &DVector<f64>,
        damping: f64,
        metric: &DMatrix<f64>,
    ) -> Option<Self> {
        Self::factored(gauss_newton + metric * damping, gradient.clone())
    }

    /// The same model with a ridge μ·I added to H: the KKT form of a
    /// Euclidean step cap whose multiplier is μ/2.
    pub fn with_ridge(&self, ridge: f64) -> Option<Self> {
        let mut hessian = self.hessian.clone();
        for j in 0..hessian.nrows() {
            hessian[(j, j)] += ridge;
        }
        Self::factored(hessian, self.gradient.clone())
    }

    /// H and its Cholesky factor; `None` if H is not positive definite.
    fn factored(hessian: DMatrix<f64>, gradient: DVector<f64>) -> Option<Self> {
        let factor = Cholesky::new(hessian.clone())?;
        Some(DampedSystem {
            gradient,
            hessian,
            factor,
        })
    }

    /// The Cholesky factor L of H = LLᵀ.
    pub fn lower(&self) -> DMatrix<f64> {
        self.factor.l()
    }

    /// Solve H x = −b.
    pub fn solve_negative(&self, b: &DVector<f64>) -> DVector<f64> {
        -self.factor.solve(b)
    }
}

/// The QP's answer: the step and the multipliers of its rows.
pub struct QpStep {
    /// The step d.
    pub d: Vec<f64>,
    /// (inequality row, multiplier ≥ 0) for the rows in the QP.
    pub ineq_multipliers: Vec<(usize, f64)>,
    /// One multiplier per equality row.
    pub eq_multipliers: Vec<f64>,
}

/// min ½dᵀHd + gᵀd + w·t s.t. g_i + G_i d + t ≥ 0 (i in `rows`), t ≥ 0,
/// h + E d = 0, ‖d‖₂ ≤ Δ. The one elastic slack t keeps the QP feasible
/// from an infeasible point. First at 1e-7 without equilibration (fast),
/// then, if clarabel cannot solve that, with its careful defaults.
pub fn solve_qp(
    system: &DampedSystem,
    c: &Constraints,
    rows: &[usize],
    max_step: f64,
    elastic_weight: f64,
) -> Result<QpStep, String> {
    solve_qp_with(system, c, rows, max_step, elastic_weight, true)
        .or_else(|_| solve_qp_with(system, c, rows, max_step, elastic_weight, false))
}

fn solve_qp_with(
    system: &DampedSystem,
    c: &Constraints,
    rows: &[usize],
    max_step: f64,
    elastic_weight: f64,
    fast: bool,
) -> Result<QpStep, String> {
    let n = system.gradient.len();
    // Variables: d (n) and the elastic slack t.
    let nv = n + 1;
    let mut p = DMatrix::zeros(nv, nv);
    p.view_mut((0, 0), (n, n)).copy_from(&system.hessian);
    let mut q: Vec<f64> = system.gradient.iter().copied().collect();
    q.push(elastic_weight);
    let (ne, ni) = (c.eq.len(), rows.len());
    let m = ne + ni + 1 + n + 1;
    let mut a = DMatrix::zeros(m, nv);
    let mut b = vec![0.0; m];
    // h + E d = 0  →  −E d + s = h, s = 0.
    for i in 0..ne {
        for j in 0..n {
            a[(i, j)] = -c.eq_jac[(i, j)];
        }
        b[i] = c.eq[i];
    }
    // g + G d + t ≥ 0  →  −G d − t + s = g, s ≥ 0.
    for (k, &i) in rows.iter().enumerate() {
        for j in 0..n {
            a[(ne + k, j)] = -c.ineq_jac[(i, j)];
        }
        a[(ne + k, n)] = -1.0;
        b[ne + k] = c.ineq[i];
    }
    // t ≥ 0, then (Δ, d) in the second-order cone: ‖d‖₂ ≤ Δ.
    a[(ne + ni, n)] = -1.0;
    b[ne + ni + 1] = max_step;
    for j in 0..n {
        a[(ne + ni + 2 + j, j)] = -1.0;
    }
    let cones = [
        SupportedConeT::ZeroConeT(ne),
        SupportedConeT::NonnegativeConeT(ni + 1),
        SupportedConeT::SecondOrderConeT(n + 1),
    ];
    let tolerance = if fast { 1e-7 } else { 1e-8 };
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .max_iter(200)
        .equilibrate_enable(!fast)
        .tol_gap_abs(tolerance)
        .tol_gap_rel(tolerance)
        .tol_feas(tolerance)
        .build()
        .map_err(|e| format!("{e:?}"))?;
    let mut solver = DefaultSolver::new(&csc(&p, true), &q, &csc(&a, false), &b, &cones, settings)
        .map_err(|e| format!("{e:?}"))?;
    solver.solve();
    let status = solver.solution.status;
    if !matches!(status, SolverStatus::Solved | SolverStatus::AlmostSolved) {
        return Err(format!("QP status {status:?}"));
    }
    let z = &solver.solution.z;
    Ok(QpStep {
        d: solver.solution.x[..n].to_vec(),
        ineq_multipliers: rows
            .iter()
            .enumerate()
            .map(|(k, &i)| (i, z[ne + k]))
            .collect(),
        eq_multipliers: z[..ne].to_vec(),
    })
}

/// The equality-constrained QP min ½dᵀHd + gᵀd s.t. G_A d = −g_A (rows
/// `active`), E d = −h, by its KKT system. Returns d, the multipliers z of
/// the active rows (Hd + g = G_Aᵀz + Eᵀy) and y of the equalities.
fn solve_kkt(
    system: &DampedSystem,
    c: &Constraints,
    active: &[usize],
) -> Option<(Vec<f64>, Vec<f64>, Vec<f64>)> {
    let n = system.gradient.len();
    let (na, ne) = (active.len(), c.eq.len());
    let m = na + ne;
    if m == 0 {
        let d = system.solve_negative(&system.gradient);
        return Some((d.iter().copied().collect(), Vec::new(), Vec::new()));
    }
    if m >= n {
        return None;
    }
    let mut k = DMatrix::zeros(n + m, n + m);
    let mut rhs = DVector::zeros(n + m);
    k.view_mut((0, 0), (n, n)).copy_from(&system.hessian);
    for j in 0..n {
        rhs[j] = -system.gradient[j];
    }
    let mut put = |row: usize, jac: &DMatrix<f64>, i: usize, value: f64| {
        for j in 0..n {
            k[(n + row, j)] = jac[(i, j)];
            k[(j, n + row)] = jac[(i, j)];
        }
        rhs[n + row] = -value;
    };
    for (row, &i) in active.iter().enumerate() {
        put(row, &c.ineq_jac, i, c.ineq[i]);
    }
    for i in 0..ne {
        put(na + i, &c.eq_jac, i, c.eq[i]);
    }
    let x = k.lu().solve(&rhs)?;
    if !x.iter().all(|v| v.is_finite()) {
        return None;
    }
    Some((
        x.rows(0, n).iter().copied().collect(),
        (0..na).map(|r| -x[n + r]).collect(),
        (0..ne).map(|i| -x[n + na + i]).collect(),
    ))
}

/// Polish a QP step on its active set: solve the equality-constrained QP on
/// the rows with a positive multiplier exactly by its KKT system. The
/// interior-point answer is good to its tolerance (~1e-7); near a solution
/// the steps are smaller than that, and only the exact one still points
/// the right way. Returns `None` when the polished step breaks a row or
/// gives a negative multiplier (the active set was not the right one).
pub fn polish(system: &DampedSystem, c: &Constraints, step: &QpStep, tol: f64) -> Option<QpStep> {
    let top = step
        .ineq_multipliers
        .iter()
        .map(|m| m.1)
        .fold(0.0, f64::max);
    let active: Vec<usize> = step
        .ineq_multipliers
        .iter()
        .filter(|(i, z)| {
            *z > 1e-6 * top.max(1e-12) && c.linearised_ineq(*i, &step.d) <= tol.max(1e-9)
        })
        .map(|m| m.0)
        .collect();
    if active.is_empty() && c.eq.is_empty() {
        return None;
    }
    let (d, z, y) = solve_kkt(system, c, &active)?;
    if z.iter().any(|v| *v < 0.0) || c.linearised_all(&d).iter().any(|v| *v < -tol.max(1e-9)) {
        return None;
    }
    Some(QpStep {
        d,
        ineq_multipliers: active.into_iter().zip(z).collect(),
        eq_multipliers: y,
    })
}

/// Column-major CSC of a dense matrix, only its upper triangle if asked.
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
