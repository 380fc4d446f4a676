//! Contact geometry of a polar curve on flat ground (docs/physics.md §1).
//!
//! All functions take R and its derivatives at the contact angle θ and are
//! generic over the scalar.

use crate::scalar::Scalar;
use crate::shape::Radius;

/// Polar tangential angle ψ = atan2(R, R') ∈ (0, π) (paper eq 11), between
/// the radius vector and the tangent.
pub fn psi<D: Scalar>(r: &Radius<D>) -> D {
    crate::scalar::atan2(r.r, r.dr)
}

/// ds/dθ = √(R² + R'²).
pub fn arc_rate<D: Scalar>(r: &Radius<D>) -> D {
    (r.r * r.r + r.dr * r.dr).sqrt()
}

/// Height of the axle above the contact line, p = R sin ψ = R²/√(R²+R'²).
pub fn support_distance<D: Scalar>(r: &Radius<D>) -> D {
    r.r * r.r / arc_rate(r)
}

/// Horizontal offset of the contact from the axle, R cos ψ = R R'/√(R²+R'²).
pub fn contact_offset<D: Scalar>(r: &Radius<D>) -> D {
    r.r * r.dr / arc_rate(r)
}

/// R² + 2R'² − R R'': positive where the curve is convex.
pub fn convexity_numerator<D: Scalar>(r: &Radius<D>) -> D {
    r.r * r.r + r.dr * r.dr * 2.0 - r.r * r.ddr
}

/// 1 + ψ' = (R² + 2R'² − R R'')/(R² + R'²): dφ/dθ up to sign; ≤ 0 means the
/// contact would jump across a hollow.
pub fn convexity<D: Scalar>(r: &Radius<D>) -> D {
    convexity_numerator(r) / (r.r * r.r + r.dr * r.dr)
}

/// dψ/dθ.
pub fn psi_prime<D: Scalar>(r: &Radius<D>) -> D {
    convexity(r) - D::one()
}

/// d²ψ/dθ², which needs R'''.
pub fn psi_second<D: Scalar>(r: &Radius<D>) -> D {
    let n = convexity_numerator(r);
    let d = r.r * r.r + r.dr * r.dr;
    let dn = r.r * r.dr * 2.0 + r.dr * r.ddr * 3.0 - r.r * r.dddr;
    let dd = (r.r * r.dr + r.dr * r.ddr) * 2.0;
    (dn * d - n * dd) / (d * d)
}

/// Signed radius of curvature ρ = (R²+R'²)^{3/2}/(R² + 2R'² − R R'');
/// negative where the curve is concave.
pub fn curvature_radius<D: Scalar>(r: &Radius<D>) -> D {
    let d = r.r * r.r + r.dr * r.dr;
    d * d.sqrt() / convexity_numerator(r)
}

/// Signed curvature 1/ρ (finite at inflections, unlike ρ).
pub fn curvature<D: Scalar>(r: &Radius<D>) -> D {
    let d = r.r * r.r + r.dr * r.dr;
    convexity_numerator(r) / (d * d.sqrt())
}
