//! Tolerance analysis: the sensitivities are the derivatives of the
//! sampled model, the linear spread agrees with the samples' on a small
//! range, and bad sections are refused naming the field.

use std::path::Path;

use kinshape::design::tolerance::{analyse, jacobians, Subject};
use kinshape::problem::{Problem, ProblemSpec};
use serde_json::{json, Value};

fn problems() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("problems")
}

/// The GEMS wheel (ground, smooth friction, fixed-step RK4: a run smooth
/// in every input) with an uncertainty section, with or without its design.
fn gems(
    uncertainty: Value,
    with_design: bool,
) -> kinshape::Result<(Problem, Option<kinshape::spec::DesignSpec>)> {
    let text = std::fs::read_to_string(problems().join("gems_wheel.json")).unwrap();
    let mut v: Value = serde_json::from_str(&text).unwrap();
    v["uncertainty"] = uncertainty;
    if !with_design {
        v.as_object_mut().unwrap().remove("design");
    }
    let spec: ProblemSpec = serde_json::from_value(v).unwrap();
    Problem::with_design(spec, &problems(), "gems_wheel.json")
}

fn section(widths: f64) -> Value {
    json!({"inputs": [
        {"field": "setup.friction.mu_k", "distribution": "uniform", "half_width": 0.2 * widths, "relative": true},
        {"field": "setup.friction.c_f", "distribution": "normal", "sigma": 0.5 * widths},
        {"field": "load_scale", "distribution": "uniform", "half_width": 0.1 * widths},
        {"field": "setup.carried[0].mass", "distribution": "normal", "sigma": 0.1 * widths},
        {"field": "plate.thickness", "distribution": "uniform", "half_width": 0.05 * widths, "relative": true},
        {"field": "start.theta", "distribution": "normal", "sigma": 0.02 * widths},
        {"field": "cut.offset", "distribution": "uniform", "half_width": 0.0003 * widths},
        {"field": "cut.waviness", "sigma": 0.0001 * widths, "correlation_length": 1.5}
    ], "samples": 64, "seed": 3})
}

#[test]
fn sensitivities_are_the_derivatives_of_the_sampled_model() {
    let (problem, design) = gems(section(1.0), true).unwrap();
    let subject = Subject::new(&problem, design.as_ref(), None, "gems").unwrap();
    let j = jacobians(&subject);
    let u = &subject.uncertainty;
    let centre: Vec<f64> = u.inputs.iter().map(|i| i.shift).collect();
    let waves = u.waviness.as_ref().unwrap().variances.len();
    let residuals = |values: &[f64], waviness: Vec<f64>| {
        let w = kinshape::shape::Waviness {
            coefficients: waviness,
        };
        subject
            .run_sample(&u.realise_values(values, Some(w)))
            .residuals
    };
    let mut worst: f64 = 0.0;
    for col in 0..u.dimensions() {
        // A step of 1e-4 of the input's own scale: truncation ~1e-8, round-off ~1e-11.
        let h = if col < centre.len() {
            1e-4 * u.inputs[col].law.swing()
        } else {
            1e-4 * u.waviness.as_ref().unwrap().sigma
        };
        let at = |sign: f64| {
            let (mut v, mut w) = (centre.clone(), vec![0.0; waves]);
            if col < v.len() {
                v[col] += sign * h;
            } else {
                w[col - v.len()] += sign * h;
            }
            residuals(&v, w)
        };
        let (up, down) = (at(1.0), at(-1.0));
        let fd: Vec<f64> = up
            .iter()
            .zip(&down)
            .map(|(a, b)| (a - b) / (2.0 * h))
            .collect();
        let exact = j.residual.column(col);
        let norm = exact.norm();
        let diff: f64 = fd
            .iter()
            .zip(exact.iter())
            .map(|(a, b)| (a - b).powi(2))
            .sum::<f64>()
            .sqrt();
        assert!(norm > 0.0, "input {col} moves the residuals");
        worst = worst.max(diff / norm);
    }
    println!("worst relative difference, duals against central differences: {worst:.2e}");
    assert!(worst < 1e-6, "{worst:e}");
}

#[test]
fn on_a_small_range_the_samples_spread_as_the_linear_estimate_says() {
    // No design section: the error is against the nominal run itself, so
    // √E[RMS²] is the spread alone.
    let (problem, design) = gems(section(0.05), false).unwrap();
    let subject = Subject::new(&problem, design.as_ref(), None, "gems").unwrap();
    let analysis = analyse(&subject, 0, &|| {}).unwrap();
    let r = &analysis.report;
    let l = r.linear;
    println!(
        "√E[RMS²] {:.4e} linear / {:.4e} sampled; end σ {:.4e} / {:.4e}",
        l.rms, l.rms_sampled, l.end_std, l.end_std_sampled
    );
    assert_eq!(r.nominal_rms, 0.0, "the nominal run is its own target");
    assert!(l.reliable && r.failed_samples == 0 && r.differently_stopped == 0);
    assert!((l.rms / l.rms_sampled - 1.0).abs() < 0.1);
    assert!((l.end_std / l.end_std_sampled - 1.0).abs() < 0.1);
    let q = r.rms_quantiles.unwrap();
    assert!(q.p5 <= q.p50 && q.p50 <= q.p90 && q.p90 <= q.p95);
    let ranks: std::collections::BTreeSet<usize> = r.sensitivities.iter().map(|s| s.rank).collect();
    assert_eq!(ranks, (1..=8).collect());
}

#[test]
fn a_sample_that_cannot_be_run_is_counted_not_dropped() {
    // A waviness as large as the wheel's convexity allows: some samples'
    // cut outlines have a hollow where the contact runs.
    let (problem, design) = gems(
        json!({"inputs": [{"field": "cut.waviness", "sigma": 0.004, "correlation_length": 0.2}], "samples": 32}),
        true,
    )
    .unwrap();
    let subject = Subject::new(&problem, design.as_ref(), None, "gems").unwrap();
    let r = analyse(&subject, 0, &|| {}).unwrap().report;
    assert_eq!(r.samples, 32);
    assert!(r.failed_samples > 0, "{r:?}");
    let counted: usize = r.failures.iter().map(|(_, n)| n).sum();
    assert_eq!(counted, r.failed_samples);
    assert!(!r.linear.reliable);
}

#[test]
fn bad_sections_are_refused_naming_the_field() {
    let cases = [
        (
            json!({"inputs": [{"field": "setup.friction.mu", "distribution": "uniform", "half_width": 0.1}]}),
            "uncertainty.inputs[0].field",
            "unknown field",
        ),
        (
            json!({"inputs": [{"field": "setup.friction.mu_k", "distribution": "uniform", "half_width": -0.1}]}),
            "uncertainty.inputs[0].half_width",
            "≥ 0",
        ),
        (
            json!({"inputs": [{"field": "setup.friction.mu_k", "distribution": "uniform", "half_width": 0.1}]}),
            "uncertainty.inputs[0]",
            "reaches",
        ),
        (
            json!({"inputs": [{"field": "setup.friction.mu_k", "distribution": "normal", "sigma": 0.3, "relative": true}], "samples": 200}),
            "uncertainty.inputs[0]",
            "μ_k",
        ),
        (
            json!({"inputs": [{"field": "setup.platform_mass", "distribution": "normal", "sigma": 0.1}]}),
            "uncertainty.inputs[0].field",
            "platform setup",
        ),
        (
            json!({"inputs": [{"field": "cut.offset", "distribution": "uniform", "half_width": 0.1, "relative": true}]}),
            "uncertainty.inputs[0].relative",
            "is 0",
        ),
        (
            json!({"inputs": [{"field": "load_scale", "distribution": "uniform", "half_width": 0.1}], "samples": 5000}),
            "uncertainty.samples",
            "4096",
        ),
        (
            json!({"inputs": [{"field": "cut.waviness", "sigma": 0.0001, "correlation_length": 0.01}]}),
            "uncertainty.inputs[0].correlation_length",
            "≥ 0.05",
        ),
        (json!({"inputs": []}), "uncertainty.inputs", "at least one"),
    ];
    for (section, field, words) in cases {
        let e = gems(section.clone(), true)
            .err()
            .unwrap_or_else(|| panic!("{section} refused"));
        let text = e.to_string();
        assert!(
            text.contains(&format!("{field}:")) && text.contains(words),
            "{section}: {text}"
        );
        assert_eq!(e.exit_code(), 2);
    }
}

#[test]
fn the_command_line_refuses_a_bad_section_with_exit_2_and_writes_nothing() {
    let dir = std::env::temp_dir().join(format!("kinshape-tolerance-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let text = std::fs::read_to_string(problems().join("paper_ks1.json")).unwrap();
    let mut v: Value = serde_json::from_str(&text).unwrap();
    v["uncertainty"] = json!({"inputs": [{"field": "setup.friction.mu_k", "distribution": "normal", "sigma": -1}]});
    let problem = dir.join("bad.json");
    std::fs::write(&problem, v.to_string()).unwrap();
    let out = dir.join("out");
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_kinshape"))
        .args([
            "tolerance",
            problem.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("bad.json") && stderr.contains("uncertainty.inputs[0].sigma"),
        "{stderr}"
    );
    assert!(!out.exists(), "nothing written");
    // Without a section at all: the field is named too.
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_kinshape"))
        .args([
            "tolerance",
            problems().join("paper_ks1.json").to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert_eq!(run.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&run.stderr).contains("uncertainty"));
    assert!(!out.exists());
    let _ = std::fs::remove_dir_all(&dir);
}
