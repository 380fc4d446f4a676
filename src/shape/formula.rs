//! A shape given as a formula R(θ) in metres.

use num_dual::Dual3;

use super::curve::{closes_on_itself, Domain, Radius, Shape};
use crate::expr::Expr;
use crate::scalar::Scalar;

/// R(θ) from a user formula; derivatives exact, by evaluating the formula on
/// third-order dual numbers (no finite differences).
#[derive(Debug, Clone)]
pub struct FormulaShape {
    expr: Expr,
    domain: Domain,
}

impl FormulaShape {
    /// Wrap a parsed formula in θ over [from, to]; `closed` as found by
    /// [`super::closes_on_itself`].
    pub fn new(expr: Expr, from: f64, to: f64) -> Self {
        let mut shape = FormulaShape {
            expr,
            domain: Domain {
                from,
                to,
                closed: false,
            },
        };
        shape.domain.closed = closes_on_itself(&shape, from, to);
        shape
    }

    /// The formula text.
    pub fn source(&self) -> &str {
        self.expr.source()
    }
}

impl<D: Scalar> Shape<D> for FormulaShape {
    fn domain(&self) -> Domain {
        self.domain
    }

    fn radius(&self, theta: D) -> Radius<D> {
        let theta = self.domain.wrap(theta);
        let x = Dual3::new(theta, D::one(), D::zero(), D::zero());
        let r = self.expr.eval1(x);
        Radius {
            r: r.re,
            dr: r.v1,
            ddr: r.v2,
            dddr: r.v3,
        }
    }
}
