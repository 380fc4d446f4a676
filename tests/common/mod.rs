//! Helpers shared by the integration tests.
#![allow(dead_code)]

use kinshape::expr::Expr;
use kinshape::shape::{AnyShape, FormulaShape, KsShape, Profile};

pub const TAU: f64 = std::f64::consts::TAU;
pub const INCH: f64 = 0.0254;

/// A formula shape over [from, to].
pub fn formula(src: &str, from: f64, to: f64) -> AnyShape {
    AnyShape::Formula(FormulaShape::new(
        Expr::parse(src, &["theta"]).unwrap(),
        from,
        to,
    ))
}

/// The paper's KS1 (eq 26 as printed, docs/physics.md §6).
pub fn ks1() -> AnyShape {
    formula("2.75*0.0254*exp(0.32*theta+0.2*sin(theta))", 0.0, TAU)
}

/// KS2, the text-consistent reading (docs/physics.md §6).
pub fn ks2() -> AnyShape {
    formula("5.0*0.0254*exp(0.71*(1-cos(theta)))", 0.0, TAU)
}

/// A KS shape from formula profiles.
pub fn ks(fr: &str, fv: &str, r0: f64, from: f64, to: f64) -> kinshape::Result<KsShape> {
    let p = |s: &str| Profile::Formula(Expr::parse(s, &["theta"]).unwrap());
    KsShape::new(p(fr), p(fv), r0, from, to)
}

/// Composite Simpson's rule with n (even) intervals: an independent check on
/// the library's Gauss–Legendre quadrature.
pub fn simpson(f: impl Fn(f64) -> f64, a: f64, b: f64, n: usize) -> f64 {
    let h = (b - a) / n as f64;
    let mut sum = f(a) + f(b);
    for i in 1..n {
        sum += f(a + h * i as f64) * if i % 2 == 1 { 4.0 } else { 2.0 };
    }
    sum * h / 3.0
}

/// Relative difference.
pub fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}
#[cfg(feature = "serve")]
pub mod http;
pub mod recovery;
