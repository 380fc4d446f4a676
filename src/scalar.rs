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

/// tanh x as s(1 − e)/(1 + e) with e = exp(−2|x|), s = sign x: one
/// exponential and one division, exact in every derivative order.
///
/// num-dual's own `tanh` on a dual number is sinh/cosh, four transcendentals
/// and a division; this is the smoothed friction sign in every step of a
/// design's Jacobian. e ≤ 1, so nothing overflows; near 0 the error is
/// absolute (≈ 1e-16), which is what the friction law adds it to.
#[inline]
pub fn tanh<D: Scalar>(x: D) -> D {
    let sign = if x.re() < 0.0 { -1.0 } else { 1.0 };
    let e = (x * (-2.0 * sign)).exp();
    (-e + 1.0) / (e + 1.0) * sign
}

#[cfg(test)]
mod tests {
    use super::*;
    use num_dual::{Dual2_64, Dual64};

    #[test]
    fn tanh_matches_the_library_with_derivatives() {
        for x in [
            -400.0, -20.0, -1.3, -1e-9, 0.0, 1e-12, 0.2, 3.0, 19.0, 800.0,
        ] {
            assert!((tanh(x) - f64::tanh(x)).abs() < 2e-16, "tanh({x})");
            let d = tanh(Dual64::from(x).derivative());
            let sech2 = 1.0 - x.tanh() * x.tanh();
            assert!((d.eps - sech2).abs() < 1e-15, "tanh'({x})");
            // Second order: (tanh)'' = −2 tanh sech².
            let h = tanh(Dual2_64::from(x).derivative());
            assert!((h.v2 + 2.0 * x.tanh() * sech2).abs() < 1e-14, "tanh''({x})");
        }
    }
}
