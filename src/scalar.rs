//! The scalar type every model is written over.
//!
//! `f64` for plain runs; num-dual's dual numbers for exact derivatives. Writing
//! the physics once over [`Scalar`] is what makes every model differentiable.

use num_dual::DualNum;

/// A real number, possibly carrying derivative parts.
///
/// `Copy` keeps the physics readable; dynamic-size duals are handled by the
/// design code in static-size chunks instead.
pub trait Scalar: DualNum<Primitive = f64> + Copy + Send + Sync {}

impl<T: DualNum<Primitive = f64> + Copy + Send + Sync> Scalar for T {}

/// The constant `c` as a scalar.
#[inline]
pub fn constant<D: Scalar>(c: f64) -> D {
    D::from(c)
}
