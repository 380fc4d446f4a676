//! Constrained nonlinear least squares: min ½‖r(p)‖² subject to g(p) ≥ 0
//! and h(p) = 0.
//!
//! This module knows nothing of kinetic shapes: a problem is anything that
//! implements [`LeastSquares`]. The solver ([`solve`]) is Levenberg–Marquardt
//! with geodesic acceleration; where a constraint is within reach of the
//! step, the step comes from a QP (clarabel) over the linearised rows
//! instead. Constraints that are linear in p (the radius bounds and fixed
//! radii of a ln R spline) are exact there. See `solver.rs` for the loop.

mod candidate;
mod constraints;
mod curvature;
mod damping;
mod direction;
mod dual_qp;
mod iterate;
mod norms;
mod settings;
mod solver;
mod state;
mod stationarity;
mod status;
mod step;
#[cfg(test)]
mod test_problems;
mod trial;

pub use constraints::{Constraints, Group};
pub use norms::{half_norm2, relative_singular_values, rms};
pub use settings::{Settings, SettingsBuilder, SettingsError, Stagnation};
pub use solver::{solve, Observer, Silent};
pub use status::{Iteration, Outcome, SolveStop, Stage, Work};

use nalgebra::DMatrix;

/// A constrained least-squares problem: min ½‖r(p)‖² s.t. g(p) ≥ 0, h(p) = 0.
///
/// Residuals that cannot be computed at p (a model that cannot run there)
/// are returned as NaN: the solver then rejects the step, it never panics.
pub trait LeastSquares: Sync {
    /// Number of parameters.
    fn dim(&self) -> usize;
    /// r(p).
    fn residuals(&self, p: &[f64]) -> Vec<f64>;
    /// r(p) and its Jacobian (one row per residual).
    fn jacobian(&self, p: &[f64]) -> (Vec<f64>, DMatrix<f64>);
    /// Constraint values and Jacobians at p.
    fn constraints(&self, p: &[f64]) -> Constraints {
        Constraints::none(p.len())
    }
    /// Constraint values at p; the Jacobians may be left empty (0 rows).
    /// The solver uses this for trial points and asks for [`Self::constraints`]
    /// only where it keeps a step. Defaults to the full evaluation.
    fn constraint_values(&self, p: &[f64]) -> Constraints {
        self.constraints(p)
    }
    /// The metric M (symmetric positive definite, n × n) in which the
    /// Levenberg–Marquardt damping measures a step: H = JᵀJ + λ·s·M. `None`
    /// (the default) is the identity, right when all parameters share a unit.
    /// A problem whose parameters are samples of a function can damp its
    /// rough directions harder, which keeps steps smooth where the
    /// residuals do not see them.
    fn damping_metric(&self) -> Option<DMatrix<f64>> {
        None
    }
}
