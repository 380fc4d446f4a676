//! What the solver holds about one point, and the best point so far.

use nalgebra::DMatrix;

use super::constraints::Constraints;

/// Everything the solver knows at one point, kept together so that the
/// point it returns carries its own Jacobian and multipliers.
#[derive(Debug, Clone)]
pub(super) struct Iterate {
    /// The parameters.
    pub p: Vec<f64>,
    /// r(p).
    pub r: Vec<f64>,
    /// ½‖r‖².
    pub objective: f64,
    /// The constraints at p, with their Jacobians.
    pub constraints: Constraints,
    /// The residual Jacobian at p, or at the point before when p met the
    /// target on arrival (no linearisation was needed there).
    pub jacobian: DMatrix<f64>,
    /// (inequality row, multiplier): fitted on the rows active at p, or
    /// given by the QP of the step that reached p.
    pub multipliers: Vec<(usize, f64)>,
    /// The scaled gradient of the Lagrangian at the last linearisation.
    pub stationarity: f64,
}

impl Iterate {
    /// Whether the values at p are all finite (a start the solver can use).
    pub fn is_finite(&self) -> bool {
        self.objective.is_finite()
            && self.jacobian.iter().all(|v| v.is_finite())
            && self
                .constraints
                .ineq
                .iter()
                .chain(&self.constraints.eq)
                .all(|v| v.is_finite())
    }

    /// Rows active at p with a positive multiplier: the binding constraints.
    pub fn binding(&self) -> Vec<usize> {
        self.multipliers
            .iter()
            .filter(|(i, z)| {
                *z > 1e-9
                    && self
                        .constraints
                        .ineq
                        .get(*i)
                        .is_some_and(|g| g.abs() < 1e-6)
            })
            .map(|(i, _)| *i)
            .collect()
    }
}

/// The best point so far: the feasible one with the least objective, or,
/// while none is feasible, the least infeasible.
#[derive(Debug, Clone)]
pub(super) struct Best {
    /// The point, with its Jacobian and multipliers.
    pub point: Iterate,
    /// Constraint violation counted as met.
    tolerance: f64,
}

impl Best {
    /// The start as the best so far.
    pub fn new(start: &Iterate, tolerance: f64) -> Self {
        Best {
            point: start.clone(),
            tolerance,
        }
    }

    /// Keep `candidate` if it is better, or if it is the same point
    /// measured further (its multipliers and stationarity are newer).
    pub fn offer(&mut self, candidate: &Iterate) {
        let feasible = |c: &Constraints| c.violation() <= self.tolerance;
        let (best, new) = (&self.point, candidate);
        let better = if new.p == best.p {
            true
        } else if feasible(&best.constraints) {
            feasible(&new.constraints) && new.objective < best.objective
        } else {
            feasible(&new.constraints) || new.constraints.violation() < best.constraints.violation()
        };
        if better {
            self.point = candidate.clone();
        }
    }
}
