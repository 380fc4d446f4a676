//! The constraints' share of the Lagrangian's Hessian, learned by BFGS
//! secant updates between feasible points.

use nalgebra::{DMatrix, DVector};

use super::constraints::Constraints;

/// BFGS update of the constraints' curvature C from a step s and the change
/// of the constraint Jacobians, weighted by the step's multipliers:
/// w = −Σ zᵢ(∇gᵢ(p + s) − ∇gᵢ(p)) − Σ yᵢ(∇hᵢ(p + s) − ∇hᵢ(p)) ≈ C s.
/// Reset when no constraint carried a multiplier; kept positive
/// semidefinite (negative curvature is left to the damping).
pub(super) fn update_curvature(
    curvature: &mut DMatrix<f64>,
    s: &[f64],
    before: &Constraints,
    after: &Constraints,
    (ineq, eq): (&[(usize, f64)], &[f64]),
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

/// The residuals' share of the Hessian, Σ rᵢ∇²rᵢ, which Gauss–Newton leaves
/// out: learned by the structured secant of Dennis, Gay and Welsch (NL2SOL,
/// 1981), y♯ = (J(p + s) − J(p))ᵀ r(p + s) ≈ (Σ rᵢ∇²rᵢ) s, sized by their
/// τ = min(1, |sᵀy♯| / sᵀSs) and updated as BFGS, so it stays positive
/// semidefinite (negative curvature is left to the damping). Where the
/// residuals are large (a model that cannot fit its data exactly, as a rig's
/// calibration on measured curves), Gauss–Newton alone converges only
/// linearly and creeps; with the term the model sees the curvature that
/// stops its steps short.
pub(super) fn update_secant(
    secant: &mut DMatrix<f64>,
    s: &[f64],
    jacobian_before: &DMatrix<f64>,
    jacobian_after: &DMatrix<f64>,
    r_after: &[f64],
) {
    let s = DVector::from_column_slice(s);
    let r = DVector::from_column_slice(r_after);
    let y = (jacobian_after - jacobian_before).transpose() * r;
    let sy = s.dot(&y);
    if !sy.is_finite() || sy <= 1e-12 * s.norm() * y.norm() {
        return;
    }
    let ss = &*secant * &s;
    let sss = s.dot(&ss);
    if sss > 0.0 {
        let tau = (sy / sss).min(1.0);
        *secant *= tau;
    }
    let ss = &*secant * &s;
    let sss = s.dot(&ss);
    if sss > 1e-12 * sy {
        *secant -= &ss * ss.transpose() / sss;
    }
    *secant += &y * y.transpose() / sy;
    let symmetric = (&*secant + secant.transpose()) * 0.5;
    *secant = symmetric;
}
