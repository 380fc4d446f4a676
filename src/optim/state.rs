//! What the solve loop and its phases (direction, trial, acceptance) all
//! read: the solver, its state and the model at the current point. A leaf
//! below `solver.rs` and the phase files, so no phase imports the loop.

use std::borrow::Cow;

use nalgebra::{DMatrix, DVector};

use super::candidate::Direction;
use super::damping::Damping;
use super::iterate::Iterate;
use super::least_squares::LeastSquares;
use super::settings::Settings;
use super::status::Work;

/// The damped model at one linearisation, and its first step.
pub(super) struct Model {
    /// JᵀJ + C (C: the constraints' curvature).
    pub gauss_newton: DMatrix<f64>,
    /// Jᵀr.
    pub gradient: DVector<f64>,
    /// The step at the damping the model was made with, or why the QP failed.
    pub first: Result<Direction, String>,
    /// The decrease of ½‖r‖² the model predicts for that step.
    pub predicted_decrease: f64,
}

/// What the last iteration's step came to.
#[derive(Debug, Clone, PartialEq)]
pub(super) enum Progress {
    /// A step was accepted; `negligible` when it was below the parameters'
    /// resolution, or lowered the objective by less than the tolerance as
    /// predicted (MINPACK's xtol and ftol), at light damping.
    Accepted {
        /// The step says the iterate is a fixed point.
        negligible: bool,
    },
    /// No damped step lowered the merit.
    NoDescent,
    /// A step's QP failed.
    Failed(String),
}

/// Where the solver stands.
pub(super) struct State {
    /// The current point.
    pub current: Iterate,
    /// The model at the current point (`None` when the point met the target
    /// on arrival and was not linearised).
    pub model: Option<Model>,
    /// λ and its metric.
    pub damping: Damping,
    /// μ of the ℓ₁ merit.
    pub penalty: f64,
    /// −Σ zᵢ∇²gᵢ − Σ yᵢ∇²hᵢ, the constraints' share of the Lagrangian's Hessian.
    pub curvature: DMatrix<f64>,
    /// Σ rᵢ∇²rᵢ learned by the structured secant (`None` unless
    /// [`Settings::secant`] asks for it).
    pub secant: Option<DMatrix<f64>>,
    /// The last iteration's first trial was accepted.
    pub took_first_trial: bool,
    /// Accepted steps in a row that barely lowered the objective.
    pub slow: usize,
    /// Accepted steps in a row that lowered ‖r‖² by less than the noise's σ².
    pub within_noise: usize,
    /// Iterations: linearisations a step was tried from.
    pub iteration: usize,
    /// The last iteration's outcome (`None` before the first).
    pub last: Option<Progress>,
}

impl State {
    /// What the model adds to JᵀJ: the constraints' curvature and the
    /// residuals' secant term.
    pub fn second_order(&self) -> Cow<'_, DMatrix<f64>> {
        match &self.secant {
            Some(secant) => Cow::Owned(&self.curvature + secant),
            None => Cow::Borrowed(&self.curvature),
        }
    }

    /// ½‖r‖² + μ·violation at the current point.
    pub fn merit(&self) -> f64 {
        self.current.objective + self.penalty * self.current.constraints.violation()
    }
}

/// The problem, the settings and the work counters of one solve.
pub(super) struct Solver<'a> {
    pub problem: &'a dyn LeastSquares,
    pub settings: &'a Settings,
    pub work: Work,
}
