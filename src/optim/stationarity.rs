//! The first-order measure at a linearisation: the scaled gradient of the
//! Lagrangian, with multipliers fitted on the rows active there.

use nalgebra::{DMatrix, DVector};

use super::iterate::Iterate;
use super::norms::norm;

/// A row this close to its bound (relative to its gradient) counts as
/// active when the multipliers are fitted for the stationarity test.
const NEAR_ACTIVE: f64 = 1e-6;

/// ‖Jᵀr − Gᵀz − Eᵀy‖∞ / (max_j ‖J_j‖ ‖r‖), with multipliers fitted by
/// least squares over the equalities and the inequality rows active at the
/// point (z ≥ 0: rows whose fitted multiplier comes out negative are dropped
/// and the fit redone). Independent of the QP's tolerance and of the
/// damping. Returns the measure and the fitted (row, z).
pub(super) fn stationarity(at: &Iterate, gradient: &DVector<f64>) -> (f64, Vec<(usize, f64)>) {
    let c = &at.constraints;
    let mut active: Vec<usize> = (0..c.ineq.len())
        .filter(|&i| c.ineq[i].abs() <= NEAR_ACTIVE * c.ineq_jac.row(i).norm().max(1.0))
        .collect();
    let n = gradient.len();
    let mut lagrangian = gradient.clone();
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
        let Ok(z) = a.clone().svd(true, true).solve(gradient, 1e-12) else {
            break;
        };
        let negative: Vec<usize> = (0..active.len()).filter(|&k| z[k] < 0.0).collect();
        if negative.is_empty() {
            lagrangian = gradient - &a * &z;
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
    let column = (0..at.jacobian.ncols())
        .map(|j| at.jacobian.column(j).norm())
        .fold(0.0, f64::max);
    let scale = column * norm(&at.r);
    let measure = if scale > 0.0 {
        lagrangian.amax() / scale
    } else {
        0.0
    };
    (measure, fitted)
}
