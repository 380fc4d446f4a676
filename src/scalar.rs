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

/// Below this |x|/|y| [`atan2`] takes the complementary form.
const ATAN2_SWITCH: f64 = 1e-8;

/// atan2(y, x) with derivative parts that exist wherever (x, y) ≠ 0.
///
/// num-dual's own takes the derivatives of atan(y/x), which is 0·∞ = NaN at
/// x = 0 exactly: the polar tangential angle ψ = atan2(R, R') (eq 11) of a
/// circle, R' = 0, where ψ = π/2 and ∂ψ = −∂R'/R. There, and where |x| is
/// below 1e-8·|y| (`ATAN2_SWITCH`), this is sign(y)·π/2 − atan(x/y), the same
/// function; elsewhere it is num-dual's, bit for bit. The value is always
/// f64's atan2 of the real parts.
#[inline]
pub fn atan2<D: Scalar>(y: D, x: D) -> D {
    let (yr, xr) = (y.re(), x.re());
    let value = yr.atan2(xr);
    if D::NDERIV == 0 || xr.abs() > ATAN2_SWITCH * yr.abs() {
        return y.atan2(x);
    }
    if yr == 0.0 {
        // (0, 0): no derivative exists; the value alone.
        return D::from(value);
    }
    let complement = -(x / y).atan();
    complement + (value - complement.re())
}

#[cfg(test)]
mod tests {
    use super::*;
    use num_dual::{Dual2_64, Dual64};

    #[test]
    fn atan2_has_derivatives_where_x_is_zero() {
        // ∂atan2(y, x) = (x ∂y − y ∂x)/(x² + y²); second order along x:
        // ∂²/∂x² = 2xy/(x² + y²)².
        for (y, x) in [
            (0.1, 0.0),
            (0.1, -0.0),
            (-0.3, 0.0),
            (0.1, 1e-12),
            (2.0, 0.5),
            (0.2, -3.0),
        ] {
            let f = atan2(Dual64::from(y), Dual64::from(x).derivative());
            assert_eq!(f.re, f64::atan2(y, x), "value at ({y}, {x})");
            let d = -y / (x * x + y * y);
            assert!(
                (f.eps - d).abs() < 1e-12 * d.abs().max(1.0),
                "∂x at ({y}, {x}): {}",
                f.eps
            );
            let g = atan2(Dual64::from(y).derivative(), Dual64::from(x));
            let dy = x / (x * x + y * y);
            assert!(
                (g.eps - dy).abs() < 1e-12 * dy.abs().max(1.0),
                "∂y at ({y}, {x})"
            );
            let h = atan2(Dual2_64::from(y), Dual2_64::from(x).derivative());
            let d2 = 2.0 * x * y / (x * x + y * y).powi(2);
            assert!(
                (h.v2 - d2).abs() < 1e-10 * d2.abs().max(1.0),
                "∂²x at ({y}, {x}): {}",
                h.v2
            );
        }
        // Away from x = 0 it is the library's own, bit for bit.
        let (y, x) = (Dual64::from(0.3).derivative(), Dual64::from(0.2));
        assert_eq!(atan2(y, x), y.atan2(x));
    }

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
