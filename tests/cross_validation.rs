//! The cross-validation machinery on synthetic data: two shapes simulated
//! with the same (known) friction, x sampled every 0.01 s, with or without
//! 1 mm of noise. Calibrating on one and predicting the other must give the
//! second run back to within its noise, whatever the paper's own data do.

use std::path::Path;

use kinshape::fit::Measured;
use kinshape::problem::read_problem;
use kinshape::reproduce::cross::{calibrate_and_predict, rms_against, Case, Law, Reading};
use kinshape::spec::design::Channel;
use kinshape::trajectory::{run_problem, sample};

const NOISE_M: f64 = 1e-3;
const TRUTH: (f64, f64, f64) = (0.30, 0.10, 4.0);

/// A deterministic ±√3σ uniform sequence (σ = NOISE_M); seed 0: none.
fn noise(k: usize, seed: u64) -> f64 {
    if seed == 0 {
        return 0.0;
    }
    let mut z = (k as u64 + 1).wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ seed;
    z ^= z >> 31;
    z = z.wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z ^= z >> 29;
    let u = (z >> 11) as f64 / (1u64 << 53) as f64;
    (2.0 * u - 1.0) * 3f64.sqrt() * NOISE_M
}

/// The shipped problem with the paper's coefficients (the calibration's
/// start), and x, v measured from the same rig under `truth` friction.
fn synthetic(file: &str, name: &'static str, seed: u64, truth: (f64, f64, f64)) -> Case {
    let problem = read_problem(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("problems")
            .join(file),
    )
    .unwrap();
    let mut real = Reading::Exact.apply(&problem);
    let f = real.setup.friction.as_mut().unwrap();
    (f.mu_s, f.mu_k, f.c_f) = truth;
    let rows = run_problem(&real, None).unwrap().rows;
    let last = rows.last().unwrap().x;
    let t: Vec<f64> = (1..)
        .map(|k| k as f64 * 0.01)
        .take_while(|t| *t <= problem.duration + 1e-9)
        .collect();
    let x: Vec<f64> = t
        .iter()
        .enumerate()
        .map(|(k, t)| sample(&rows, *t, Channel::X).unwrap_or(last) + noise(k, seed))
        .collect();
    let v: Vec<f64> = t
        .iter()
        .map(|t| sample(&rows, *t, Channel::V).unwrap_or(0.0))
        .collect();
    Case {
        name,
        problem,
        x: Measured::of_channel(t.clone(), x, "x").unwrap(),
        v: Measured::of_channel(t, v, "v").unwrap(),
    }
}

#[test]
fn noise_free_calibration_recovers_the_friction_and_predicts_the_other_shape() {
    let ks1 = synthetic("paper_ks1.json", "KS1", 0, TRUTH);
    let ks2 = synthetic("paper_ks2.json", "KS2", 0, TRUTH);
    for (from, to) in [(&ks1, &ks2), (&ks2, &ks1)] {
        let row = calibrate_and_predict(Reading::Exact, Law::Eq20, from, to).unwrap();
        let p = &row.fit.params;
        for (name, truth) in [("mu_s", TRUTH.0), ("mu_k", TRUTH.1), ("c_f", TRUTH.2)] {
            assert!(
                (p[name].value - truth).abs() < 2e-3 * truth,
                "{} {name}: {} vs {truth}",
                from.name,
                p[name].value
            );
        }
        assert!(
            row.calibrated.rms_x < 1e-5,
            "{} fit {}",
            from.name,
            row.calibrated.rms_x
        );
        assert!(
            row.predicted.rms_x < 1e-4,
            "{} → {}: {} m",
            from.name,
            to.name,
            row.predicted.rms_x
        );
        assert!(row.fit.singular_values[0] == 1.0);
    }
}

#[test]
fn noisy_calibration_on_ks2_predicts_ks1_within_its_noise() {
    let ks1 = synthetic("paper_ks1.json", "KS1", 1, TRUTH);
    let ks2 = synthetic("paper_ks2.json", "KS2", 2, TRUTH);
    let row = calibrate_and_predict(Reading::Exact, Law::Eq20, &ks2, &ks1).unwrap();
    // The calibration follows its own data to the noise …
    assert!(
        row.calibrated.rms_x < 1.5 * NOISE_M,
        "fit {}",
        row.calibrated.rms_x
    );
    // … and predicts the other shape's noisy curve to within its noise.
    assert!(
        row.predicted.rms_x < 1.5 * NOISE_M,
        "predicted {}",
        row.predicted.rms_x
    );
    for (name, truth) in [("mu_s", TRUTH.0), ("mu_k", TRUTH.1), ("c_f", TRUTH.2)] {
        let e = &row.fit.params[name];
        assert!(e.identified, "{name} {e:?}");
        assert!(
            (e.value - truth).abs() < 3.0 * e.std,
            "{name} {e:?} vs {truth}"
        );
    }
    // The same measure tells a wrong model apart: with the paper's
    // coefficients the synthetic KS1 run is missed by far more than its noise.
    let paper = run_problem(&Reading::Exact.apply(&ks1.problem), None)
        .unwrap()
        .rows;
    assert!(rms_against(&paper, &ks1.x) > 5.0 * NOISE_M);
}

/// A shape's measured x and v from the declared model itself (as printed,
/// no offsets) with the given rig: μ_s, μ_k, C_f, μ_rail.
fn declared_synthetic(file: &str, name: &'static str, rig: [f64; 4]) -> Case {
    use kinshape::fit::{with_parameters, Parameter};
    use kinshape::reproduce::cross::{declared, RIG_PARAMS};
    let problem = read_problem(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("problems")
            .join(file),
    )
    .unwrap();
    let values: Vec<(Parameter, f64)> = RIG_PARAMS.iter().copied().zip(rig).collect();
    let real = with_parameters(&declared(&problem), &values).unwrap();
    let rows = run_problem(&real, None).unwrap().rows;
    let last = rows.last().unwrap().x;
    let t: Vec<f64> = (1..)
        .map(|k| k as f64 * 0.01)
        .take_while(|t| *t <= problem.duration + 1e-9)
        .collect();
    let x: Vec<f64> = t
        .iter()
        .map(|t| sample(&rows, *t, Channel::X).unwrap_or(last))
        .collect();
    let v: Vec<f64> = t
        .iter()
        .map(|t| sample(&rows, *t, Channel::V).unwrap_or(0.0))
        .collect();
    Case {
        name,
        problem,
        x: Measured::of_channel(t.clone(), x, "x").unwrap(),
        v: Measured::of_channel(t, v, "v").unwrap(),
    }
}

#[test]
fn declared_model_on_its_own_rig_predicts_the_other_shape() {
    // When the rig is the declared model (track friction with the dynamic
    // load, rail friction, the shapes as printed), calibrating its eight
    // unknowns on one shape and refitting the other's own four must follow
    // both curves to well under the 8 cm the paper's data are judged by.
    use kinshape::reproduce::cross::declared_cross;
    let rig = [0.30, 0.10, 4.0, 0.15];
    let ks1 = declared_synthetic("paper_ks1.json", "KS1", rig);
    let ks2 = declared_synthetic("paper_ks2.json", "KS2", rig);
    for (from, to) in [(&ks2, &ks1), (&ks1, &ks2)] {
        let row = declared_cross(from, to).unwrap();
        assert!(
            row.calibration.rms_x < 2e-3,
            "{} calibration {} m: {:?}",
            from.name,
            row.calibration.rms_x,
            row.calibration.fit.params
        );
        assert!(
            row.refit.rms_x < 1e-2,
            "{} → {}: {} m",
            from.name,
            to.name,
            row.refit.rms_x
        );
    }
}
