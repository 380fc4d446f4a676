//! The constraints' share of the Lagrangian's Hessian, learned by BFGS
//! secant updates between feasible points.

use nalgebra::{DMatrix, DVector};

use super::Constraints;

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
