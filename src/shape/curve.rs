//! The curve every shape is (R(θ) and its derivatives on a range, the
//! [`Shape`] trait, the checks on R): the leaf every kind of shape builds on.

use crate::scalar::Scalar;

/// R and its first three derivatives with respect to θ.
#[derive(Debug, Clone, Copy)]
pub struct Radius<D> {
    /// R, m.
    pub r: D,
    /// dR/dθ, m/rad.
    pub dr: D,
    /// d²R/dθ², m/rad².
    pub ddr: D,
    /// d³R/dθ³, m/rad³.
    pub dddr: D,
}

/// The angular range a shape is defined on, and whether it closes on itself.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Domain {
    /// Start of the range, rad.
    pub from: f64,
    /// End of the range, rad.
    pub to: f64,
    /// R, R', R'' equal at both ends of a full turn: the contact angle wraps.
    pub closed: bool,
}

impl Domain {
    /// Width of the range in rad.
    pub fn span(&self) -> f64 {
        self.to - self.from
    }

    /// A closed shape's angle mapped into [from, from + 2π); others unchanged.
    pub fn wrap<D: Scalar>(&self, theta: D) -> D {
        if !self.closed {
            return theta;
        }
        let turns = ((theta.re() - self.from) / self.span()).floor();
        if turns == 0.0 {
            theta
        } else {
            theta - self.span() * turns
        }
    }

    /// Whether θ lies on the shape (always, for a closed one).
    pub fn contains(&self, theta: f64) -> bool {
        self.closed || (theta >= self.from && theta <= self.to)
    }

    /// `n` evenly spaced angles from `from` to `to`, both included.
    pub fn grid(&self, n: usize) -> impl Iterator<Item = f64> + '_ {
        let n = n.max(2);
        (0..n).map(move |i| self.from + self.span() * i as f64 / (n - 1) as f64)
    }
}

/// A polar curve R(θ) > 0 about the axle.
pub trait Shape<D: Scalar>: Send + Sync {
    /// Where the curve is defined.
    fn domain(&self) -> Domain;

    /// R, R', R'', R''' at θ (wrapped first if the shape is closed).
    fn radius(&self, theta: D) -> Radius<D>;

    /// The real parts of [`Shape::radius`] at a real θ: what event functions
    /// need. Shapes whose values are dual numbers override it so that an
    /// event check costs a plain evaluation, not a differentiated one.
    fn radius_real(&self, theta: f64) -> Radius<f64> {
        let r = self.radius(D::from(theta));
        Radius {
            r: r.r.re(),
            dr: r.dr.re(),
            ddr: r.ddr.re(),
            dddr: r.dddr.re(),
        }
    }

    /// Angles where R''' jumps (spline knots): quadrature panels split there.
    fn breakpoints(&self) -> Vec<f64> {
        Vec::new()
    }
}

/// Number of angles at which a shape is checked for R > 0 and finiteness.
pub const CHECK_SAMPLES: usize = 4096;

/// Smallest and largest radius accepted anywhere on a shape, m: a micron
/// to a kilometre keeps every length, area and mm coordinate finite.
pub const R_RANGE: (f64, f64) = (1e-6, 1e3);

/// Refuse a shape whose R is not within [`R_RANGE`], or whose derivatives
/// are not finite, anywhere on a fine grid of its range.
pub fn check_radius(shape: &dyn Shape<f64>, field: &str) -> crate::Result<()> {
    let domain = shape.domain();
    for theta in domain.grid(CHECK_SAMPLES) {
        let r = shape.radius(theta);
        if !(r.r.is_finite() && r.r >= R_RANGE.0 && r.r <= R_RANGE.1) {
            return Err(crate::error::field_error(
                field,
                format!(
                    "R must lie within {:e}–{:e} m on [{}, {}] rad; R({theta:.6} rad) = {} m",
                    R_RANGE.0,
                    R_RANGE.1,
                    domain.from,
                    domain.to,
                    crate::error::short_number(r.r)
                ),
            ));
        }
        if !(r.dr.is_finite() && r.ddr.is_finite() && r.dddr.is_finite()) {
            return Err(crate::error::field_error(
                field,
                format!("R', R'', R''' must be finite; they are not at θ = {theta:.6} rad"),
            ));
        }
    }
    Ok(())
}

/// Whether R, R', R'' agree at both ends of a full turn (relative 1e-8).
pub fn closes_on_itself(shape: &dyn Shape<f64>, from: f64, to: f64) -> bool {
    if ((to - from) - std::f64::consts::TAU).abs() > 1e-9 {
        return false;
    }
    let (a, b) = (shape.radius(from), shape.radius(to));
    let scale = a.r.abs().max(1e-12);
    let near = |x: f64, y: f64| (x - y).abs() <= 1e-8 * scale.max(x.abs().max(y.abs()));
    near(a.r, b.r) && near(a.dr, b.dr) && near(a.ddr, b.ddr)
}
