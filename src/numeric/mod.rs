//! Numerical building blocks that know nothing about kinetic shapes:
//! Gauss–Legendre quadrature and cubic splines, both generic over the scalar.

pub mod quadrature;
pub mod spline;
