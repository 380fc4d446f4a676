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
mod least_squares;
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
pub use least_squares::LeastSquares;
pub use norms::{half_norm2, relative_singular_values, rms};
pub use settings::{Settings, SettingsBuilder, SettingsError, Stagnation};
pub use solver::{solve, Observer, Silent};
pub use status::{Iteration, Outcome, SolveStop, Stage, Work};
