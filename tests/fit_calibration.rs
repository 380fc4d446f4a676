//! `fit` recovers known parameters from a synthetic noisy trajectory, within
//! the uncertainty it reports.

use std::path::Path;

use kinshape::fit::{fit, FitProblem, Measured, Parameter};
use kinshape::problem::{Problem, ProblemSpec};

const TRUTH: &str = r#"{"name": "KS1 smooth", "shape": {"formula": "2.75*0.0254*exp(0.32*theta+0.2*sin(theta))", "from": 0.0, "to": 6.283185307179586},
 "plate": {"density": 633.0, "thickness": 0.0159},
 "setup": {"kind": "platform", "platform_mass": 2.5, "fv": 120.0, "friction": {"mu_s": 0.35, "mu_k": 0.125, "c_f": 9.0, "treatment": "smooth"}},
 "model": "exact", "start": {"theta": 6.1, "omega": 0.0}, "duration": 0.9, "output_rate": 120}"#;

fn problem(text: &str) -> Problem {
    let spec: ProblemSpec = kinshape::io::parse_json(text, "test").unwrap();
    Problem::from_spec(spec, Path::new("."), "test").unwrap()
}

/// Gaussian noise from a fixed-seed generator (Box–Muller on an LCG).
fn noise(n: usize, sigma: f64) -> Vec<f64> {
    let mut state: u64 = 0x2545_f491_4f6c_dd1d;
    let mut uniform = || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((state >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    };
    (0..n)
        .map(|_| sigma * (-2.0 * uniform().ln()).sqrt() * (std::f64::consts::TAU * uniform()).cos())
        .collect()
}

#[test]
fn fit_recovers_friction_within_its_reported_uncertainty() {
    let truth = kinshape::trajectory::run_problem(&problem(TRUTH), None).unwrap();
    let sigma = 5e-4;
    let e = noise(truth.rows.len(), sigma);
    let measured = Measured {
        t: truth.rows.iter().map(|r| r.t).collect(),
        value: truth.rows.iter().zip(&e).map(|(r, e)| r.x + e).collect(),
        channel: kinshape::spec::design::Channel::X,
    };
    let guess = TRUTH.replace(
        r#""mu_s": 0.35, "mu_k": 0.125, "c_f": 9.0"#,
        r#""mu_s": 0.3, "mu_k": 0.1, "c_f": 7.0"#,
    );
    let names = ["mu_s", "mu_k", "c_f"];
    let params: Vec<Parameter> = names.iter().map(|n| n.parse().unwrap()).collect();
    assert_eq!(params, [Parameter::MuS, Parameter::MuK, Parameter::CF]);
    assert!("mass"
        .parse::<Parameter>()
        .unwrap_err()
        .contains("expected one of mu_s"));
    let fp = FitProblem::new(problem(&guess), &params, measured).unwrap();
    let report = fit(&fp, 60).unwrap();
    eprintln!("{report:?}");
    assert!(
        (report.rms - sigma).abs() < 0.2 * sigma,
        "residual ≈ the noise: {} vs {sigma}",
        report.rms
    );
    for (name, value) in [("mu_s", 0.35), ("mu_k", 0.125), ("c_f", 9.0)] {
        let est = &report.params[name];
        eprintln!("{name}: {} ± {} (truth {value})", est.value, est.std);
        assert!(est.std > 0.0 && est.std.is_finite());
        assert!(
            (est.value - value).abs() < 3.0 * est.std,
            "{name}: {} ± {} does not cover {value}",
            est.value,
            est.std
        );
    }
}

/// The fit reads the model at each measured time shifted by τ exactly (the
/// run is sampled there), not by linear interpolation between its output
/// samples, which makes the residuals kink in τ at every output time. Data
/// made from the same run at t + τ are met to rounding, where interpolating
/// a 120 Hz run between its samples is off by ~10 µm.
#[test]
fn residuals_read_the_run_at_the_shifted_measured_times() {
    use kinshape::optim::LeastSquares;
    use kinshape::spec::design::Channel;
    use kinshape::trajectory::{run, run_sampled_at, Frame};

    let truth = problem(TRUTH);
    let tau = 0.0037;
    let t: Vec<f64> = (1..60).map(|k| 0.0131 * k as f64).collect();
    let shifted: Vec<f64> = t.iter().map(|t| t + tau).collect();
    let exact = run_sampled_at(&truth, None, Frame::Travel, &shifted).unwrap();
    let value: Vec<f64> = shifted.iter().map(|s| exact.at(*s, Channel::X)).collect();
    let measured = Measured {
        t: t.clone(),
        value: value.clone(),
        channel: Channel::X,
    };
    let fp = FitProblem::new(truth.clone(), &[Parameter::TimeOffset], measured)
        .unwrap()
        .start_at(Parameter::TimeOffset, tau);
    let worst = fp
        .residuals(&[1.0])
        .iter()
        .fold(0.0f64, |a, r| a.max(r.abs()));
    assert!(worst < 1e-12, "the exact run at t + τ: {worst:e} m");
    let plain = run(&truth, None, Frame::Travel).unwrap();
    let interpolated = shifted
        .iter()
        .zip(&value)
        .map(|(s, v)| (plain.at(*s, Channel::X) - v).abs())
        .fold(0.0f64, f64::max);
    assert!(
        interpolated > 1e-6,
        "interpolation's own error: {interpolated:e} m"
    );
}
