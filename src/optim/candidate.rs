//! A step the solver may take ([`Direction`]) and what trying one gave
//! ([`Trial`]): plain data the loop and its phases share.

use nalgebra::DMatrix;

use super::constraints::Constraints;
use super::step::{polish, DampedSystem, QpStep};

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
    pub(super) fn exact(step: QpStep, system: DampedSystem, damping: f64) -> Self {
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
    pub(super) fn from_qp(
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

/// A step tried and its outcome.
pub(super) struct Trial {
    /// The point reached.
    pub p: Vec<f64>,
    /// r there.
    pub r: Vec<f64>,
    /// The Jacobian there, when the trial was evaluated as a linearisation.
    pub jac: Option<DMatrix<f64>>,
    /// ½‖r‖² there.
    pub objective: f64,
    /// Actual over predicted decrease of the merit.
    pub ratio: f64,
    /// ½‖r‖² the model predicted.
    pub predicted_objective: f64,
    /// ‖step‖₂.
    pub size: f64,
    /// Whether the step carried the geodesic acceleration.
    pub accelerated: bool,
}
