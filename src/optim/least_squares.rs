//! The problem the solver is given: residuals, their Jacobian, constraints
//! and the damping metric. A leaf every phase of the loop reads.

use nalgebra::DMatrix;

use super::constraints::Constraints;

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
