//! A shape as a cubic spline in ln R: R = exp(S(θ)), positive by construction.

use std::sync::Arc;

use super::curve::{Domain, Radius, Shape};
use crate::numeric::spline::{CubicSpline, SplineBasis};
use crate::scalar::Scalar;

/// R(θ) = exp(S(θ)), S the interpolating cubic spline through (θ_j, ln R_j);
/// periodic (a closed wheel) or open. Knot values of type `V` (f64, or dual
/// numbers when the shape is a design variable).
#[derive(Debug, Clone)]
pub struct LogSpline<V> {
    spline: CubicSpline<V>,
    /// The same spline through the real parts, for [`Shape::radius_real`].
    real: CubicSpline<f64>,
    domain: Domain,
}

impl<V: Scalar> LogSpline<V> {
    /// Through ln R = `log_r[j]` at the basis' knots. The domain is one full
    /// period for a periodic basis, the knot span otherwise.
    pub fn new(basis: Arc<SplineBasis>, log_r: Vec<V>) -> Self {
        let knots = basis.knots();
        let from = knots[0];
        let (to, closed) = match basis.period() {
            Some(p) => (from + p, (p - std::f64::consts::TAU).abs() < 1e-9),
            None => (knots[knots.len() - 1], false),
        };
        let real = log_r.iter().map(|v| v.re()).collect();
        LogSpline {
            real: CubicSpline::new(basis.clone(), real),
            spline: CubicSpline::new(basis, log_r),
            domain: Domain { from, to, closed },
        }
    }

    /// The knots.
    pub fn knots(&self) -> &[f64] {
        self.spline.basis().knots()
    }

    /// ln R at the knots.
    pub fn log_radii(&self) -> &[V] {
        self.spline.values()
    }

    /// Whether the spline is periodic.
    pub fn periodic(&self) -> bool {
        self.spline.basis().period().is_some()
    }
}

impl<V: Scalar, D: Scalar + From<V>> Shape<D> for LogSpline<V> {
    fn domain(&self) -> Domain {
        self.domain
    }

    fn radius(&self, theta: D) -> Radius<D> {
        exp_of(self.spline.eval(theta))
    }

    fn radius_real(&self, theta: f64) -> Radius<f64> {
        exp_of(self.real.eval(theta))
    }

    fn breakpoints(&self) -> Vec<f64> {
        self.knots().to_vec()
    }
}

/// R and its derivatives from S = ln R and its derivatives.
fn exp_of<D: Scalar>(s: crate::numeric::spline::SplinePoint<D>) -> Radius<D> {
    let r = s.value.exp();
    // Derivatives of exp(S): R' = R S', R'' = R(S'' + S'²), R''' = R(S''' + 3S'S'' + S'³).
    Radius {
        r,
        dr: r * s.d1,
        ddr: r * (s.d2 + s.d1 * s.d1),
        dddr: r * (s.d3 + s.d1 * s.d2 * 3.0 + s.d1 * s.d1 * s.d1),
    }
}
