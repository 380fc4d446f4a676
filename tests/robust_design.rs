//! Robust design over load cases beats a single-case design on the worst case.

use std::path::Path;

use kinshape::design::{prepare, solve_prepared};
use kinshape::optim::rms as residual_rms;
use kinshape::problem::{Problem, ProblemSpec};

#[test]
fn robust_design_has_a_lower_worst_case_error_than_the_nominal_design() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("problems");
    let spec: ProblemSpec = kinshape::io::read_json(&dir.join("gems_wheel.json")).unwrap();
    let solve = |spec: ProblemSpec| {
        let (problem, design_spec) = Problem::with_design(spec, &dir, "gems_wheel.json").unwrap();
        let prepared = prepare(&problem, design_spec, "gems").unwrap();
        let out = solve_prepared(&prepared, kinshape::optim::Silent).unwrap();
        let design = prepared.design;
        (design, out)
    };
    let (robust, robust_out) = solve(spec.clone());
    let mut nominal_spec = spec;
    let design = nominal_spec.design.as_mut().unwrap();
    design.scenarios.retain(|s| s.name == "75 kg");
    let (_, nominal_out) = solve(nominal_spec);
    let worst = |p: &[f64]| {
        robust
            .scenarios
            .iter()
            .map(|s| residual_rms(&robust.residuals_for(s, p)))
            .fold(0.0, f64::max)
    };
    let (w_robust, w_nominal) = (worst(&robust_out.p), worst(&nominal_out.p));
    println!(
        "worst-case RMS over 60/75/95 kg: robust design {:.3} mm, 75 kg design {:.3} mm",
        w_robust * 1e3,
        w_nominal * 1e3
    );
    assert!(robust_out.summary.constraints_ok && nominal_out.summary.constraints_ok);
    assert!(
        w_robust < w_nominal,
        "robust {w_robust} vs nominal {w_nominal}"
    );
}
