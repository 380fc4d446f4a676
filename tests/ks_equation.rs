//! The static kinetic-shape equation reproduces the paper's worked examples.

mod common;
use common::*;
use kinshape::shape::Shape;

const PI: f64 = std::f64::consts::PI;

#[test]
fn eq33_back_wheel_from_eqs_31_32() {
    let shape = ks("200*theta/(2*pi)+100", "800", 0.077, 0.0, TAU).unwrap();
    for i in 0..100 {
        let theta = TAU * i as f64 / 99.0;
        let eq33 = 0.077 * ((theta * theta / 2.0 + PI * theta) / (8.0 * PI)).exp();
        let r = Shape::<f64>::radius(&shape, theta);
        assert!(rel(r.r, eq33) < 1e-9, "θ = {theta}: {} vs {eq33}", r.r);
        // R'/R = Fr/Fv exactly.
        let ratio = (200.0 * theta / TAU + 100.0) / 800.0;
        assert!(rel(r.dr / r.r, ratio) < 1e-12);
    }
}

#[test]
fn eq36_front_wheel_from_eqs_34_35() {
    let shape = ks("140", "800", 0.077, 0.0, TAU).unwrap();
    for i in 0..100 {
        let theta = TAU * i as f64 / 99.0;
        let eq36 = 0.077 * (7.0 * theta / 40.0).exp();
        let r = Shape::<f64>::radius(&shape, theta);
        assert!(rel(r.r, eq36) < 1e-9, "θ = {theta}");
        assert!(rel(r.ddr, eq36 * (7.0f64 / 40.0).powi(2)) < 1e-9);
    }
}

#[test]
fn varying_fv_integrates_to_1e10() {
    // Fr/Fv = 0.2 cos θ / (1 + 0.5 sin θ)... choose one with a closed form:
    // Fr = 0.3 cos θ, Fv = 1 → R = R0 exp(0.3 sin θ); closes over a turn.
    let shape = ks(
        "0.3*cos(theta)*(2+sin(theta))",
        "2+sin(theta)",
        0.1,
        0.0,
        TAU,
    )
    .unwrap();
    for i in 0..200 {
        let theta = TAU * i as f64 / 199.0;
        let exact = 0.1 * (0.3 * theta.sin()).exp();
        assert!(rel(Shape::<f64>::radius(&shape, theta).r, exact) < 1e-10);
    }
    assert!(
        Shape::<f64>::domain(&shape).closed,
        "∫Fr/Fv = 0 over a turn closes the shape"
    );
}

#[test]
fn fv_that_vanishes_or_crosses_zero_is_refused() {
    for fv in ["0", "cos(theta)", "theta-1"] {
        let err = ks("1", fv, 0.1, 0.0, TAU).unwrap_err().to_string();
        assert!(err.contains("fv"), "{err}");
    }
    assert!(ks("1", "1", 0.1, 1.0, 1.0).is_err());
    assert!(ks("1", "1", -0.1, 0.0, 1.0)
        .unwrap_err()
        .to_string()
        .contains("r0"));
    assert!(
        ks("1/(theta-1)", "1", 0.1, 0.0, 2.0).is_err(),
        "Fr infinite at θ = 1 on the check grid"
    );
}
