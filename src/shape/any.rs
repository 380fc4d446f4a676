//! [`AnyShape`], every kind of shape in one type: above the kinds, below the
//! definitions and files that build one.

use super::curve::{Domain, Radius, Shape};
use super::formula::FormulaShape;
use super::ks::KsShape;
use super::log_spline::LogSpline;
use crate::scalar::Scalar;

/// Any shape the program can build from a file or the command line.
#[derive(Debug, Clone)]
pub enum AnyShape {
    /// R(θ) given by a formula.
    Formula(FormulaShape),
    /// A cubic spline in ln R through points.
    Spline(LogSpline<f64>),
    /// The kinetic-shape equation's solution.
    Ks(KsShape),
}

impl<D: Scalar> Shape<D> for AnyShape {
    fn domain(&self) -> Domain {
        match self {
            AnyShape::Formula(s) => Shape::<D>::domain(s),
            AnyShape::Spline(s) => Shape::<D>::domain(s),
            AnyShape::Ks(s) => Shape::<D>::domain(s),
        }
    }

    fn radius(&self, theta: D) -> Radius<D> {
        match self {
            AnyShape::Formula(s) => s.radius(theta),
            AnyShape::Spline(s) => s.radius(theta),
            AnyShape::Ks(s) => s.radius(theta),
        }
    }

    fn breakpoints(&self) -> Vec<f64> {
        match self {
            AnyShape::Formula(s) => Shape::<D>::breakpoints(s),
            AnyShape::Spline(s) => Shape::<D>::breakpoints(s),
            AnyShape::Ks(s) => Shape::<D>::breakpoints(s),
        }
    }
}
