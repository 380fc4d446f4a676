//! Formula shapes: exact derivatives, and dual numbers that agree with f64.

mod common;
use common::*;
use kinshape::shape::{LogSpline, Shape};
use num_dual::{Dual64, DualNum};
use proptest::prelude::*;

const FORMULAS: &[&str] = &[
    "2.75*0.0254*exp(0.32*theta+0.2*sin(theta))",
    "5.0*0.0254*exp(0.71*(1-cos(theta)))",
    "0.1 + 0.02*theta^2 - 0.001*theta^3",
    "0.05*sqrt(1+theta)*cosh(0.1*theta)/(1+0.1*atan(theta))",
];

fn central(f: impl Fn(f64) -> f64, x: f64, h: f64) -> f64 {
    (f(x + h) - f(x - h)) / (2.0 * h)
}

proptest! {
    #[test]
    fn formula_derivatives_match_finite_differences(theta in 0.2f64..6.0, which in 0usize..4) {
        let shape = formula(FORMULAS[which], 0.0, TAU);
        let at = |t: f64| Shape::<f64>::radius(&shape, t);
        let r = at(theta);
        let h = 1e-4;
        let d1 = central(|t| at(t).r, theta, h);
        let d2 = central(|t| at(t).dr, theta, h);
        let d3 = central(|t| at(t).ddr, theta, h);
        prop_assert!((d1 - r.dr).abs() <= 1e-6 * r.dr.abs().max(r.r));
        prop_assert!((d2 - r.ddr).abs() <= 1e-6 * r.ddr.abs().max(r.r));
        prop_assert!((d3 - r.dddr).abs() <= 1e-6 * r.dddr.abs().max(r.r));
    }

    #[test]
    fn dual_evaluation_agrees_with_f64(theta in 0.2f64..6.0, which in 0usize..4) {
        let shape = formula(FORMULAS[which], 0.0, TAU);
        let plain = Shape::<f64>::radius(&shape, theta);
        let dual = Shape::<Dual64>::radius(&shape, Dual64::from_re(theta).derivative());
        prop_assert!((dual.r.re - plain.r).abs() <= 1e-15 * plain.r);
        prop_assert!((dual.ddr.re - plain.ddr).abs() <= 1e-13 * plain.ddr.abs().max(plain.r));
        // The dual part of R is R', of R'' is R'''.
        prop_assert!((dual.r.eps - plain.dr).abs() <= 1e-13 * plain.dr.abs().max(plain.r));
        prop_assert!((dual.ddr.eps - plain.dddr).abs() <= 1e-12 * plain.dddr.abs().max(plain.r));
    }
}

#[test]
fn ks_shape_derivatives_match_finite_differences() {
    let shape = ks("100+50*sin(theta)", "800+100*cos(2*theta)", 0.08, 0.0, TAU).unwrap();
    for theta in [0.1, 1.0, 2.5, 4.0, 6.1] {
        let at = |t: f64| Shape::<f64>::radius(&shape, t);
        let r = at(theta);
        assert!((central(|t| at(t).r, theta, 1e-5) - r.dr).abs() < 1e-8);
        assert!((central(|t| at(t).dr, theta, 1e-5) - r.ddr).abs() < 1e-8);
        assert!((central(|t| at(t).ddr, theta, 1e-5) - r.dddr).abs() < 1e-7);
        let dual = Shape::<Dual64>::radius(&shape, Dual64::from_re(theta).derivative());
        assert!(
            (dual.r.eps - r.dr).abs() < 1e-12,
            "dual derivative of the integrated ln R"
        );
    }
}

#[test]
fn spline_with_dual_knots_is_differentiable_in_them() {
    use kinshape::numeric::spline::SplineBasis;
    use std::sync::Arc;
    let knots: Vec<f64> = (0..16).map(|j| TAU * j as f64 / 16.0).collect();
    let basis = Arc::new(SplineBasis::periodic(&knots, TAU).unwrap());
    let p: Vec<f64> = knots
        .iter()
        .map(|t| (0.127f64).ln() - 0.3 * t.cos())
        .collect();
    let theta = 5.1;
    for j in [0usize, 5, 13] {
        let dual_p: Vec<Dual64> = p
            .iter()
            .enumerate()
            .map(|(i, v)| {
                if i == j {
                    Dual64::from_re(*v).derivative()
                } else {
                    Dual64::from_re(*v)
                }
            })
            .collect();
        let shape = LogSpline::new(basis.clone(), dual_p);
        let d = Shape::<Dual64>::radius(&shape, Dual64::from_re(theta))
            .r
            .eps;
        let at = |h: f64| {
            let mut q = p.clone();
            q[j] += h;
            Shape::<f64>::radius(&LogSpline::new(basis.clone(), q), theta).r
        };
        let fd = (at(1e-6) - at(-1e-6)) / 2e-6;
        assert!(
            (d - fd).abs() < 1e-6 * fd.abs().max(1e-3),
            "knot {j}: {d} vs {fd}"
        );
    }
}

#[test]
fn log_spline_reproduces_a_log_spiral() {
    use kinshape::numeric::spline::SplineBasis;
    use std::sync::Arc;
    let knots: Vec<f64> = (0..9).map(|j| TAU * j as f64 / 8.0).collect();
    let basis = Arc::new(SplineBasis::open(&knots).unwrap());
    let shape = LogSpline::new(
        basis,
        knots.iter().map(|t| (0.05f64).ln() + 0.3 * t).collect(),
    );
    for theta in [0.1, 2.0, 5.5] {
        let r = Shape::<f64>::radius(&shape, theta);
        assert!(rel(r.r, 0.05 * (0.3 * theta).exp()) < 1e-13);
        assert!(rel(r.dr, 0.3 * r.r) < 1e-12);
    }
}
