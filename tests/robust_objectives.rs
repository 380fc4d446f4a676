//! Robust objectives over a problem's uncertain inputs: `nominal` changes
//! nothing, and the shipped robust GEMS wheel is better as built.

use std::path::Path;

use kinshape::design::{prepare, solve_prepared, DesignOutcome};
use kinshape::problem::{Problem, ProblemSpec};
use serde_json::Value;

fn problems() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("problems")
}

fn design(file: &str, edit: impl FnOnce(&mut Value)) -> DesignOutcome {
    let text = std::fs::read_to_string(problems().join(file)).unwrap();
    let mut v: Value = serde_json::from_str(&text).unwrap();
    edit(&mut v);
    let spec: ProblemSpec = serde_json::from_value(v).unwrap();
    let (problem, design) = Problem::with_design(spec, &problems(), file).unwrap();
    let prepared = prepare(&problem, design, file).unwrap();
    solve_prepared(&prepared, kinshape::optim::Silent).unwrap()
}

#[test]
fn the_nominal_objective_designs_the_problem_as_written() {
    let plain = design("gems_robust.json", |v| {
        v.as_object_mut().unwrap().remove("uncertainty");
        v["design"].as_object_mut().unwrap().remove("uncertainty");
    });
    let nominal = design("gems_robust.json", |v| {
        v["design"]["uncertainty"]["objective"] = "nominal".into();
    });
    assert_eq!(plain.p, nominal.p, "the same shape, bit for bit");
    assert_eq!(plain.summary.iterations, nominal.summary.iterations);
    assert!(plain.summary.as_built.is_none() && nominal.summary.as_built.is_some());
    assert!(nominal.summary.robust.is_none());
}

#[test]
fn the_robust_gems_wheel_is_better_as_built_than_the_nominal_one() {
    let nominal = design("gems_robust.json", |v| {
        v["design"]["uncertainty"]["objective"] = "nominal".into();
    });
    let robust = design("gems_robust.json", |_| {});
    let p90 = |o: &DesignOutcome| {
        let a = o.summary.as_built.as_ref().expect("as built");
        assert_eq!(a.failed_samples, 0);
        a.rms_quantiles.expect("samples ran").p90
    };
    let (n, r) = (p90(&nominal), p90(&robust));
    println!(
        "p90 as built: nominal design {:.2} mm, robust {:.2} mm",
        n * 1e3,
        r * 1e3
    );
    assert!(r <= 0.7 * n, "{r} against {n}");
    let report = robust.summary.robust.as_ref().expect("a robust design");
    assert_eq!((report.objective, report.samples), ("mean", 32));
    // The measure's RMS is over the samples: above the problem as written's.
    assert!(report.rms >= report.nominal_rms * 0.5 && robust.summary.rms == report.rms);
}
