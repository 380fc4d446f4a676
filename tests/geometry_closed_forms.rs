//! Geometry and plate properties against closed forms.

mod common;
use common::*;
use kinshape::geometry::*;
use kinshape::plate::{uniform_properties, PlateQuadrature};
use kinshape::shape::Shape;

const PI: f64 = std::f64::consts::PI;

#[test]
fn circle_has_right_angle_contact_and_closed_form_mass() {
    let a = 0.12;
    let circle = formula("0.12", 0.0, TAU);
    assert!(Shape::<f64>::domain(&circle).closed);
    for i in 0..50 {
        let r = Shape::<f64>::radius(&circle, i as f64 * 0.13);
        assert!((psi(&r) - PI / 2.0).abs() < 1e-15);
        assert!((support_distance(&r) - a).abs() < 1e-15);
        assert!(contact_offset(&r).abs() < 1e-15);
        assert!((curvature_radius(&r) - a).abs() < 1e-14);
        assert!((convexity(&r) - 1.0).abs() < 1e-15);
    }
    let (rho, t) = (633.0, 0.0159);
    let p = uniform_properties::<f64>(&circle, rho, t, &PlateQuadrature::default());
    assert!(rel(p.mass, rho * t * PI * a * a) < 1e-13);
    assert!(rel(p.inertia_axle, rho * t * PI * a.powi(4) / 2.0) < 1e-13);
    assert!(p.centroid[0].abs() < 1e-15 && p.centroid[1].abs() < 1e-15);
}

#[test]
fn log_spiral_has_constant_psi_and_closed_form_curvature() {
    let (a, b) = (0.05, 0.3);
    let spiral = formula("0.05*exp(0.3*theta)", 0.0, TAU);
    for i in 0..60 {
        let theta = TAU * i as f64 / 59.0;
        let r = Shape::<f64>::radius(&spiral, theta);
        let big_r = a * (b * theta).exp();
        assert!((psi(&r) - (1.0 / b).atan()).abs() < 1e-14);
        assert!(psi_prime(&r).abs() < 1e-14);
        assert!(psi_second(&r).abs() < 1e-13);
        assert!(rel(curvature_radius(&r), big_r * (1.0 + b * b).sqrt()) < 1e-13);
        assert!(rel(arc_rate(&r), big_r * (1.0 + b * b).sqrt()) < 1e-13);
    }
    // m = ρt/2 ∫ a² e^{2bθ} = ρt a² (e^{4πb} − 1)/(4b); J = ρt a⁴ (e^{8πb} − 1)/(16b).
    let p = uniform_properties::<f64>(&spiral, 1.0, 1.0, &PlateQuadrature::default());
    assert!(rel(p.mass, a * a * ((4.0 * PI * b).exp() - 1.0) / (4.0 * b)) < 1e-12);
    assert!(
        rel(
            p.inertia_axle,
            a.powi(4) * ((8.0 * PI * b).exp() - 1.0) / (16.0 * b)
        ) < 1e-12
    );
}

#[test]
fn psi_second_matches_finite_difference_of_psi_prime() {
    let shape = ks1();
    for theta in [0.3, 1.7, 2.9, 4.4, 6.0] {
        let h = 1e-5;
        let f = |t: f64| psi_prime(&Shape::<f64>::radius(&shape, t));
        let fd = (f(theta + h) - f(theta - h)) / (2.0 * h);
        let exact = psi_second(&Shape::<f64>::radius(&shape, theta));
        assert!(
            (fd - exact).abs() < 1e-6 * exact.abs().max(1.0),
            "{theta}: {fd} vs {exact}"
        );
    }
}

#[test]
fn paper_shapes_mass_and_inertia_match_independent_quadrature() {
    let (rho, t) = (633.0, 0.0159);
    for (name, shape) in [("KS1", ks1()), ("KS2", ks2())] {
        let p = uniform_properties::<f64>(&shape, rho, t, &PlateQuadrature::default());
        let r = |th: f64| Shape::<f64>::radius(&shape, th).r;
        let mass = rho * t / 2.0 * simpson(|th| r(th).powi(2), 0.0, TAU, 40_000);
        let inertia = rho * t / 4.0 * simpson(|th| r(th).powi(4), 0.0, TAU, 40_000);
        let cx = rho * t / 3.0 * simpson(|th| r(th).powi(3) * th.cos(), 0.0, TAU, 40_000) / mass;
        assert!(rel(p.mass, mass) < 1e-8, "{name} mass {} vs {mass}", p.mass);
        assert!(rel(p.inertia_axle, inertia) < 1e-8, "{name} J_O");
        assert!(
            (p.centroid[0] - cx).abs() < 1e-8 * cx.abs().max(1e-3),
            "{name} centroid"
        );
    }
}

#[test]
fn nonconvex_shape_is_detected() {
    // A dented circle: R = 0.1(1 + 0.3 cos 3θ) has hollows.
    let dented = formula("0.1*(1+0.3*cos(3*theta))", 0.0, TAU);
    let worst = (0..1000)
        .map(|i| convexity(&Shape::<f64>::radius(&dented, TAU * i as f64 / 1000.0)))
        .fold(f64::MAX, f64::min);
    assert!(worst < 0.0);
    assert!(
        !kinshape::inspect::inspect(
            &dented,
            &kinshape::plate::Plate::Uniform {
                density: 1.0,
                thickness: 1.0
            },
            false,
            &[]
        )
        .convex
    );
}
