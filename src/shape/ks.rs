//! The static kinetic-shape equation (paper eq 2, corrected; docs/physics.md §2).
//!
//! Moment balance about the contact, Fv·R cos ψ = Fr·R sin ψ, gives
//! R'/R = Fr/Fv, so R(θ) = R(θ_i) exp ∫_{θ_i}^{θ} Fr(u)/Fv(u) du. The seed
//! prints Fv/Fr inside the integral; the paper's own eqs 33 and 36 need Fr/Fv.

use std::sync::Arc;

use num_dual::Dual2;

use super::curve::{closes_on_itself, Domain, Radius, Shape};
use crate::error::{field_error, Result};
use crate::expr::Expr;
use crate::numeric::quadrature::{panel_edges, GaussLegendre};
use crate::numeric::spline::{CubicSpline, SplineBasis};
use crate::scalar::Scalar;

/// A force profile over the contact angle θ, in newtons.
#[derive(Debug, Clone)]
pub enum Profile {
    /// A constant force, N.
    Constant(f64),
    /// A formula in `theta`, N.
    Formula(Expr),
    /// Cubic spline through a table (θ, F).
    Table(CubicSpline<f64>),
}

impl Profile {
    /// F(θ).
    pub fn eval<D: Scalar>(&self, theta: D) -> D {
        match self {
            Profile::Constant(c) => D::from(*c),
            Profile::Formula(e) => e.eval1(theta),
            Profile::Table(s) => s.eval(theta).value,
        }
    }

    fn breakpoints(&self) -> Vec<f64> {
        match self {
            Profile::Table(s) => s.basis().knots().to_vec(),
            _ => Vec::new(),
        }
    }
}

/// Equal panels the ratio Fr/Fv is integrated over (10-point Gauss–Legendre
/// each: far below 1e-10 relative for any smooth profile).
const PANELS: usize = 256;
const POINTS: usize = 10;
/// Angles at which Fv is checked for vanishing or changing sign.
const FV_CHECKS: usize = 8192;

/// R(θ) = R0 exp ∫_{from}^{θ} Fr/Fv, the shape that reacts with Fr under Fv.
#[derive(Debug, Clone)]
pub struct KsShape {
    fr: Profile,
    fv: Profile,
    r0: f64,
    domain: Domain,
    rule: Arc<GaussLegendre>,
    edges: Vec<f64>,
    /// ∫ Fr/Fv from `from` to each panel edge.
    cumulative: Vec<f64>,
}

impl KsShape {
    /// Build the shape; refuses an Fv that vanishes or changes sign, and
    /// non-finite forces, naming the field.
    pub fn new(fr: Profile, fv: Profile, r0: f64, from: f64, to: f64) -> Result<Self> {
        if !(r0.is_finite() && r0 > 0.0) {
            return Err(field_error(
                "r0",
                format!("expected a radius > 0 m, got {r0}"),
            ));
        }
        if !(from.is_finite() && to.is_finite() && from < to) {
            return Err(field_error(
                "from",
                format!("expected from < to (rad), got from = {from}, to = {to}"),
            ));
        }
        check_profiles(&fr, &fv, from, to)?;
        let mut breaks = fr.breakpoints();
        breaks.extend(fv.breakpoints());
        let edges = panel_edges(from, to, PANELS, &breaks);
        let rule = Arc::new(GaussLegendre::new(POINTS));
        let mut shape = KsShape {
            fr,
            fv,
            r0,
            domain: Domain {
                from,
                to,
                closed: false,
            },
            rule,
            edges,
            cumulative: Vec::new(),
        };
        shape.cumulative = shape.cumulate();
        shape.domain.closed = closes_on_itself(&shape, from, to);
        Ok(shape)
    }

    /// Fr/Fv at θ.
    pub fn ratio<D: Scalar>(&self, theta: D) -> D {
        self.fr.eval(theta) / self.fv.eval(theta)
    }

    /// R at the start of the range.
    pub fn r0(&self) -> f64 {
        self.r0
    }

    fn cumulate(&self) -> Vec<f64> {
        let mut total = 0.0;
        let mut out = vec![0.0];
        for pair in self.edges.windows(2) {
            total += self
                .rule
                .integrate(pair[0], pair[1], |u: f64| self.ratio(u));
            out.push(total);
        }
        out
    }

    /// ln(R/R0) at θ: the tabulated integral to the panel edge below θ plus
    /// the rest of the way by Gauss–Legendre in the scalar type, so that the
    /// result is differentiable in θ.
    fn log_growth<D: Scalar>(&self, theta: D) -> D {
        let x = theta.re();
        let k = self
            .edges
            .partition_point(|e| *e <= x)
            .saturating_sub(1)
            .min(self.edges.len() - 2);
        let start = self.edges[k];
        let rest = self
            .rule
            .integrate(D::from(start), theta, |u| self.ratio(u));
        rest + self.cumulative[k]
    }
}

fn check_profiles(fr: &Profile, fv: &Profile, from: f64, to: f64) -> Result<()> {
    let mut sign = 0.0;
    for i in 0..=FV_CHECKS {
        let theta = from + (to - from) * i as f64 / FV_CHECKS as f64;
        let v = fv.eval(theta);
        if !v.is_finite() || v == 0.0 || (sign != 0.0 && v.signum() != sign) {
            return Err(field_error("fv", format!("Fv must not vanish or change sign on [{from}, {to}] rad; Fv({theta:.6} rad) = {v} N")));
        }
        sign = v.signum();
        let r = fr.eval(theta);
        if !r.is_finite() {
            return Err(field_error(
                "fr",
                format!("Fr must be finite on [{from}, {to}] rad; Fr({theta:.6} rad) = {r} N"),
            ));
        }
    }
    Ok(())
}

impl<D: Scalar> Shape<D> for KsShape {
    fn domain(&self) -> Domain {
        self.domain
    }

    fn radius(&self, theta: D) -> Radius<D> {
        let theta = self.domain.wrap(theta);
        let r = (self.log_growth(theta)).exp() * self.r0;
        // g = Fr/Fv = (ln R)'; R' = R g, R'' = R(g' + g²), R''' = R(g'' + 3 g g' + g³).
        let g = self.ratio(Dual2::new(theta, D::one(), D::zero()));
        let (g0, g1, g2) = (g.re, g.v1, g.v2);
        Radius {
            r,
            dr: r * g0,
            ddr: r * (g1 + g0 * g0),
            dddr: r * (g2 + g0 * g1 * 3.0 + g0 * g0 * g0),
        }
    }

    fn breakpoints(&self) -> Vec<f64> {
        let mut b = self.fr.breakpoints();
        b.extend(self.fv.breakpoints());
        b
    }
}

/// A table profile from (θ, F) pairs: an open not-a-knot cubic spline.
pub fn table_profile(theta: &[f64], value: &[f64]) -> Result<Profile> {
    if theta.len() != value.len() {
        return Err(field_error(
            "value",
            format!(
                "expected as many values as angles ({}), got {}",
                theta.len(),
                value.len()
            ),
        ));
    }
    if let Some(i) = value.iter().position(|v| !v.is_finite()) {
        return Err(field_error(
            format!("value[{i}]"),
            "expected a finite force in N",
        ));
    }
    let basis = Arc::new(SplineBasis::open(theta)?);
    Ok(Profile::Table(CubicSpline::new(basis, value.to_vec())))
}
