//! The rig's geometry without friction (issue #27's numbers, reproduced with
//! the project's own kinematics): no-slip travel to KS1's corner, its
//! scaling, KS2's equilibrium, each checked against an independent route
//! (a closed form, the exact model's simulated run, a scaled formula), and
//! the inverse dynamics against a run whose friction is known.

mod common;
use common::*;

use std::f64::consts::TAU;
use std::path::Path;

use kinshape::fit::{fit, with_parameters, FitProblem, Measured, Parameter};
use kinshape::model::ModelKind;
use kinshape::problem::{read_problem, Problem};
use kinshape::reproduce::cross::{declared, Reading};
use kinshape::reproduce::inverse::implied;
use kinshape::reproduce::rig::{
    corner_contact, equilibrium, ks1_geometry, no_slip_travel, static_drive,
};
use kinshape::shape::Shape;
use kinshape::spec::design::Channel;
use kinshape::trajectory::{run_problem, sample};

fn shipped(file: &str) -> Problem {
    read_problem(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("problems")
            .join(file),
    )
    .unwrap()
}

#[test]
fn no_slip_travel_of_a_log_spiral_is_its_closed_form() {
    // R = a e^{kθ}: ψ constant, κ = 1, p = R/√(1 + k²), so
    // X = a (e^{kθ₁} − e^{kθ₀}) / (k √(1 + k²)).
    let (a, k) = (0.07, 0.3);
    let shape = formula(&format!("{a}*exp({k}*theta)"), 0.0, TAU);
    let exact = a * ((k * 5.0f64).exp() - (k * 1.0f64).exp()) / (k * (1.0 + k * k).sqrt());
    assert!(rel(no_slip_travel(&shape, 5.0, 1.0), exact) < 1e-12);
}

#[test]
fn ks1_corner_travel_matches_the_simulated_run_and_the_issue() {
    let ks1 = shipped("paper_ks1.json");
    let g = ks1_geometry(&ks1, &[6.1, TAU], 1.099);
    let (t61, c61, x61) = g.travel[0];
    let (_, c2pi, x2pi) = g.travel[1];
    assert_eq!(t61, 6.1);
    // The issue's numbers (computed outside the project): 0.967 and 1.047 m,
    // ≈ +4 cm per 0.1 rad, scales ≈ 1.14 and ≈ 1.05, the corner near θ = 1.6.
    assert!(
        (x61 - 0.967).abs() < 1e-3 && (x2pi - 1.047).abs() < 1e-3,
        "{x61} {x2pi}"
    );
    assert!(
        (g.travel_per_rad - 0.41).abs() < 0.01,
        "{}",
        g.travel_per_rad
    );
    assert!((g.scale_for(x61) - 1.137).abs() < 2e-3 && (g.scale_for(x2pi) - 1.050).abs() < 2e-3);
    assert!((c61 - 1.609).abs() < 1e-3 && (c2pi - c61).abs() < 1e-9);
    // "Rolled to π/4" would put the corner 0.40 m below the platform.
    assert!(
        (g.corner_at_quarter_pi + 0.396).abs() < 2e-3,
        "{}",
        g.corner_at_quarter_pi
    );
    // An independent route: the exact model integrates x = ∫ p q̇ dt to the
    // corner event; friction changes when, not where.
    let out = run_problem(&ks1, Some(ModelKind::Exact)).unwrap();
    assert_eq!(out.summary.stop, "edge_corner");
    assert!(
        (out.summary.x_end - x61).abs() < 1e-5,
        "{} vs {x61}",
        out.summary.x_end
    );
}

#[test]
fn a_scaled_shape_travels_s_times_as_far_to_the_same_corner() {
    let ks1 = shipped("paper_ks1.json");
    let s = 1.137;
    let big = with_parameters(&ks1, &[(Parameter::Scale, s)]).unwrap();
    let (small_shape, big_shape): (&dyn Shape<f64>, &dyn Shape<f64>) = (&ks1.shape, &big.shape);
    assert!(rel(big_shape.radius(2.0).r, s * small_shape.radius(2.0).r) < 1e-12);
    let (c0, c1) = (
        corner_contact(small_shape, 6.1).unwrap(),
        corner_contact(big_shape, 6.1).unwrap(),
    );
    assert!((c0 - c1).abs() < 1e-9);
    let x0 = no_slip_travel(small_shape, 6.1, c0);
    let x1 = run_problem(&big, Some(ModelKind::Exact))
        .unwrap()
        .summary
        .x_end;
    assert!(rel(x1, s * x0) < 1e-4, "{x1} vs {}", s * x0);
    assert!((x1 - 1.099).abs() < 2e-3);
}

#[test]
fn ks2_released_at_3_6_reaches_its_equilibrium_0_632_m_away() {
    let ks2 = shipped("paper_ks2.json");
    let eq = equilibrium(&ks2, 3.6).unwrap();
    // R₂ is even in θ and smallest at θ = 0 ≡ 2π: the drive vanishes there
    // and changes sign across it.
    assert!((eq - TAU).abs() < 1e-6, "{eq}");
    assert!(static_drive(&ks2, TAU - 0.1) * static_drive(&ks2, TAU + 0.1) < 0.0);
    let x = no_slip_travel(&ks2.shape, 3.6, eq);
    assert!((x - 0.632).abs() < 1e-3, "{x}");
}

#[test]
fn inverse_dynamics_recovers_the_friction_a_run_was_made_with() {
    // A run with known smooth eq 20 friction (N = Fv), read back through the
    // inverse: μ_eff must be μ(v) = μ_k + (μ_s − μ_k)e^{−C_f|v|} + μ_k|v|.
    let ks1 = Reading::Exact.apply(&shipped("paper_ks1.json"));
    let rows = run_problem(&ks1, None).unwrap().rows;
    let pick = |ch: Channel| -> Vec<(f64, f64)> {
        // On the run's own output times: a is not interpolated.
        (1..140)
            .map(|k| k as f64 * 0.01)
            .filter_map(|t| Some((t, sample(&rows, t, ch)?)))
            .collect()
    };
    let (x, v, a) = (pick(Channel::X), pick(Channel::V), pick(Channel::A));
    let h = implied("KS1", &ks1, (1.0, 6.1), [&x, &v, &a]).unwrap();
    assert!(h.points.len() > 80, "{}", h.points.len());
    for p in &h.points {
        let s = p.v.abs();
        let mu = 0.125 + (0.35 - 0.125) * (-9.0 * s).exp() + 0.125 * s;
        // tanh(v/0.01) is 1 to 1e-4 above 0.05 m/s; θ is read off a table.
        assert!(
            (p.mu_fv - mu).abs() < 2e-3,
            "t {}: {} vs {mu}",
            p.t,
            p.mu_fv
        );
    }
}

#[test]
fn fit_recovers_a_scale_and_the_measurement_offsets() {
    // Synthetic KS1 data from a shape 1.1 times as large, measured from
    // 0.05 s after the release with its x origin 1 cm off: fitting s, τ, δ
    // from 1, 0, 0 must give them back.
    let base = declared(&shipped("paper_ks1.json"));
    let truth = with_parameters(&base, &[(Parameter::Scale, 1.1)]).unwrap();
    let mut long = truth.clone();
    long.duration += 0.1;
    let rows = run_problem(&long, None).unwrap().rows;
    let last = rows.last().unwrap().x;
    let t: Vec<f64> = (0..120).map(|k| k as f64 * 0.01).collect();
    let x: Vec<f64> = t
        .iter()
        .map(|t| sample(&rows, t + 0.05, Channel::X).unwrap_or(last) - 0.01)
        .collect();
    let measured = Measured::of_channel(t, x, "x").unwrap();
    let params = [Parameter::Scale, Parameter::TimeOffset, Parameter::XOffset];
    let report = fit(&FitProblem::new(base, &params, measured).unwrap(), 40).unwrap();
    let got = |n: &str| report.params[n].value;
    assert!((got("scale") - 1.1).abs() < 1e-3, "{report:?}");
    assert!((got("t_offset") - 0.05).abs() < 2e-3, "{report:?}");
    assert!((got("x_offset") + 0.01).abs() < 1e-3, "{report:?}");
    assert!(report.rms < 1e-4 && report.params.values().all(|e| e.identified));
}
