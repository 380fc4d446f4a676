//! Exact derivatives through events: the event time's derivative parts by
//! one Newton step on duals at the located root, and the design Jacobian
//! through stick–slip switches and an edge stop against central differences.

use std::path::PathBuf;

use kinshape::design::{build_design, DesignProblem};
use kinshape::integrate::{integrate, Event, EventDirection, Method, OdeSystem, Stop};
use kinshape::optim::LeastSquares;
use kinshape::problem::read_problem_and_design;
use kinshape::scalar::Scalar;
use kinshape::simulate::StopReason;
use num_dual::Dual64;

/// y'' = −y as (y, y').
struct Oscillator;
impl<D: Scalar> OdeSystem<D> for Oscillator {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&self, _t: D, y: &[D], dy: &mut [D]) {
        dy[0] = y[1];
        dy[1] = -y[0];
    }
}

#[test]
fn event_time_and_state_carry_their_derivatives() {
    // y = a cos t reaches 1/2 at t* = acos(1/(2a)): at a = 1, t* = π/3,
    // dt*/da = 1/(2 sin t*), and y'(t*) = −a sin t* moves by
    // −sin t* − a cos t*·dt*/da; y(t*) = 1/2 whatever a is.
    let t_star = std::f64::consts::FRAC_PI_3;
    let dt_da = 0.5 / t_star.sin();
    let drate_da = -t_star.sin() - 0.5 * dt_da;
    for method in [
        Method::Rk4 { dt: 1e-3 },
        Method::Dopri {
            rtol: 1e-12,
            atol: 1e-14,
            max_step: 0.5,
        },
    ] {
        let events = [Event::new(
            (),
            EventDirection::Falling,
            |_t, y: &[f64]| y[0] - 0.5,
            |_t, y: &[Dual64]| y[0] - 0.5,
        )];
        let a = Dual64::from(1.0).derivative();
        let out = integrate(
            &Oscillator,
            method,
            0.0,
            vec![a, Dual64::from(0.0)],
            10.0,
            &[],
            &events,
        );
        assert_eq!(out.stop, Stop::Event(()));
        assert!((out.t - t_star).abs() < 1e-9, "{method:?}");
        assert_eq!(out.t_shift.re, 0.0, "the shift has no real part");
        assert!(
            (out.t_shift.eps - dt_da).abs() < 1e-8,
            "{method:?}: dt*/da {} vs {dt_da}",
            out.t_shift.eps
        );
        assert!(
            out.y[0].eps.abs() < 1e-8,
            "{method:?}: dy(t*)/da {}",
            out.y[0].eps
        );
        assert!(
            (out.y[1].eps - drate_da).abs() < 1e-8,
            "{method:?}: dy'(t*)/da {} vs {drate_da}",
            out.y[1].eps
        );
    }
}

/// A design problem from a problem file written for the test.
fn design_from(name: &str, json: &str) -> (DesignProblem, Vec<f64>) {
    let path: PathBuf = std::env::temp_dir().join(format!(
        "kinshape_event_gradients_{}_{name}.json",
        std::process::id()
    ));
    std::fs::write(&path, json).unwrap();
    let (problem, design) = read_problem_and_design(&path).unwrap();
    std::fs::remove_file(&path).ok();
    build_design(&problem, &design.unwrap(), name).unwrap()
}

/// A problem file: shape, setup, start angle, duration, knots, whether the
/// spline is periodic, and the target shape's formula and range.
fn problem_json(
    shape: &str,
    setup: &str,
    theta0: f64,
    duration: f64,
    (knots, periodic): (usize, bool),
    target: &str,
) -> String {
    format!(
        r#"{{
  "name": "event gradients",
  "shape": {shape},
  "plate": {{"density": 633.0, "thickness": 0.0159}},
  "setup": {setup},
  "model": "paper",
  "start": {{"theta": {theta0}, "omega": 0.0}},
  "duration": {duration},
  "output_rate": 120,
  "integrator": {{"method": "rk4", "dt": 0.0008333333333333334}},
  "design": {{
    "knots": {knots},
    "periodic": {periodic},
    "initial": "shape",
    "targets": [{{"channel": "x", "simulate": {target},
                  "times": {{"from": 0.008333333333333333, "to": {duration}, "step": 0.008333333333333333}}}}],
    "constraints": {{"r_min": 0.02, "r_max": 0.4, "convex": true, "samples": 128}},
    "quadrature_points": 4
  }}
}}"#
    )
}

/// The largest error of the dual Jacobian against central differences,
/// relative to each column's largest entry.
fn jacobian_error(design: &DesignProblem, p: &[f64]) -> f64 {
    let (r, jac) = design.jacobian(p);
    let plain = design.residuals(p);
    for (a, b) in r.iter().zip(&plain) {
        assert!((a - b).abs() < 1e-14, "dual value {a} equals f64 value {b}");
    }
    let h = 1e-6;
    let mut worst: f64 = 0.0;
    for j in 0..p.len() {
        let (mut up, mut down) = (p.to_vec(), p.to_vec());
        up[j] += h;
        down[j] -= h;
        let (ru, rd) = (design.residuals(&up), design.residuals(&down));
        let scale = jac.column(j).iter().map(|v| v.abs()).fold(1e-6, f64::max);
        for i in 0..r.len() {
            let fd = (ru[i] - rd[i]) / (2.0 * h);
            worst = worst.max((fd - jac[(i, j)]).abs() / scale);
        }
    }
    worst
}

/// Simulated with parameters p: the stop reason and the stick–slip phases.
fn stop_of(design: &DesignProblem, p: &[f64]) -> (StopReason, usize) {
    let shape = design.shape(p);
    let run = design.evaluate(&design.scenarios[0].setup, &shape, p).run;
    (run.stop, run.phases)
}

const SPIRAL: &str = r#"{"formula": "0.05*exp(0.25*theta)", "from": 0.0, "to": 6.283185307179586}"#;
const SPIRAL_TARGET: &str =
    r#"{"formula": "0.05*exp(0.27*theta+0.02*sin(theta))", "from": 0.0, "to": 6.283185307179586}"#;
const KS2: &str = r#"{"formula": "0.127*exp(-0.71*cos(theta))"}"#;
const KS2_TARGET: &str = r#"{"formula": "0.127*exp(-0.65*cos(theta))"}"#;

/// Below this the Jacobian is exact to the differences' own error; the
/// event times' lost sensitivities gave errors of 1e-2 and more.
const TOLERANCE: f64 = 1e-5;

/// An open spiral rolls down to smaller radii until the corner of its radial
/// edge (R(2π) on the ray θ = 0) reaches the platform at t ≈ 0.29 s; the
/// target x is held from then on, so x(t*) moves with the corner's time.
#[test]
fn design_jacobian_through_an_edge_stop() {
    for treatment in ["smooth", "stick_slip"] {
        let setup = format!(
            r#"{{"kind": "platform", "platform_mass": 2.5, "fv": 120.0,
                 "friction": {{"mu_s": 0.2, "mu_k": 0.1, "c_f": 9.0, "treatment": "{treatment}", "eps": 0.01}}}}"#
        );
        let (design, p0) = design_from(
            treatment,
            &problem_json(SPIRAL, &setup, 3.0, 0.5, (8, false), SPIRAL_TARGET),
        );
        let (stop, _) = stop_of(&design, &p0);
        assert!(
            matches!(stop, StopReason::EdgeCorner { .. }),
            "{treatment}: {stop:?}"
        );
        let error = jacobian_error(&design, &p0);
        eprintln!("{treatment}: relative error {error:e}");
        assert!(error < TOLERANCE, "{treatment}: relative error {error:e}");
    }
}

/// KS2 on the platform under stick–slip friction rolls forward, reverses
/// (a slip–slip switch: friction's sign flips at v = 0) and sticks mid-run.
#[test]
fn design_jacobian_through_a_reversal_and_a_stick() {
    let setup = r#"{"kind": "platform", "platform_mass": 2.5, "fv": 120.0,
        "friction": {"mu_s": 0.35, "mu_k": 0.125, "c_f": 9.0, "treatment": "stick_slip", "eps": 0.01}}"#;
    let (design, p0) = design_from(
        "reversal",
        &problem_json(KS2, setup, 4.9, 0.7, (8, true), KS2_TARGET),
    );
    let (stop, phases) = stop_of(&design, &p0);
    assert!(
        matches!(stop, StopReason::Stuck { .. }) && phases >= 2,
        "{stop:?}, {phases} phases"
    );
    let error = jacobian_error(&design, &p0);
    eprintln!("relative error {error:e}");
    assert!(error < TOLERANCE, "relative error {error:e}");
}

/// KS2 on the ground starts stuck; a growing horizontal load breaks it free
/// at t ≈ 0.07 s (the break-away time moves with the shape), and it
/// reverses at t ≈ 0.56 s and rolls on. Under the Stribeck law μ(0) = μ_s,
/// so q̈ = 0 at the break and the break's own time drops out of the state
/// (the jump f·dt_b/dp is zero); the reversal after it is what fails when
/// the fixed-step grid restarts at the break (relative error 2.4e-3).
#[test]
fn design_jacobian_through_a_break_away_and_a_reversal() {
    let setup = r#"{"kind": "ground", "fv": 120.0, "fh": "-60*t", "axle_mass": 2.0,
        "friction": {"mu_s": 0.35, "mu_k": 0.125, "c_f": 9.0, "treatment": "stick_slip", "eps": 0.01}}"#;
    let (design, p0) = design_from(
        "break_away",
        &problem_json(KS2, setup, 3.6, 0.7, (8, true), KS2_TARGET),
    );
    let shape = design.shape(&p0);
    let run = design.evaluate(&design.scenarios[0].setup, &shape, &p0).run;
    assert!(run.samples[1].stuck, "starts stuck");
    assert!(!run.samples.last().unwrap().stuck, "breaks free");
    assert!(run.phases >= 2, "reverses: {} phases", run.phases);
    let error = jacobian_error(&design, &p0);
    eprintln!("relative error {error:e}");
    assert!(error < TOLERANCE, "relative error {error:e}");
}
