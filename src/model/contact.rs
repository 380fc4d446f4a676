//! Rolling-contact kinematics shared by the models (docs/physics.md §1, §5).

use crate::geometry::{arc_rate, convexity};
use crate::scalar::Scalar;
use crate::shape::{Radius, Shape};

/// Everything the models need about the contact at θ.
#[derive(Debug, Clone, Copy)]
pub struct Contact<D> {
    /// R and its derivatives at θ.
    pub radius: Radius<D>,
    /// The contact angle θ.
    pub theta: D,
    /// Support distance p = R sin ψ: axle height above the contact line.
    pub support: D,
    /// Contact offset R cos ψ: horizontal distance from axle to contact.
    pub offset: D,
    /// κ = 1 + ψ' = −dφ/dθ.
    pub kappa: D,
    /// dp/dθ = R cos ψ · κ.
    pub support_rate: D,
    /// d(R cos ψ)/dθ = (R'⁴ + R³R'')/(R²+R'²)^{3/2}.
    pub offset_rate: D,
}

impl<D: Scalar> Contact<D> {
    /// Polar tangential angle ψ = atan2(R, R') (eq 11); computed on demand
    /// since the paper model never needs it.
    pub fn psi(&self) -> D {
        crate::scalar::atan2(self.radius.r, self.radius.dr)
    }

    /// Body rotation implied by a horizontal tangent, φ = −(θ + ψ).
    pub fn phi(&self) -> D {
        -(self.theta + self.psi())
    }
}

/// The contact at θ.
pub fn contact<D: Scalar>(shape: &dyn Shape<D>, theta: D) -> Contact<D> {
    contact_at(shape.radius(theta), theta)
}

/// The contact at θ from R and its derivatives there.
pub fn contact_at<D: Scalar>(radius: Radius<D>, theta: D) -> Contact<D> {
    let (a, b, c) = (radius.r, radius.dr, radius.ddr);
    let s = arc_rate(&radius);
    let support = a * a / s;
    let offset = a * b / s;
    let kappa = convexity(&radius);
    let b2 = b * b;
    Contact {
        radius,
        theta,
        support,
        offset,
        kappa,
        support_rate: offset * kappa,
        offset_rate: (b2 * b2 + a * a * a * c) / (s * s * s),
    }
}

/// A body-frame vector rotated into the world by φ, and its θ-derivative
/// (dφ/dθ = −κ): (v, dv/dθ).
pub fn rotated<D: Scalar>(body: [D; 2], phi: D, kappa: D) -> ([D; 2], [D; 2]) {
    let (s, c) = phi.sin_cos();
    let w = [c * body[0] - s * body[1], s * body[0] + c * body[1]];
    // d/dφ (Rot φ · v) = ẑ × w = (−w_y, w_x); times dφ/dθ = −κ.
    (w, [w[1] * kappa, -(w[0] * kappa)])
}
