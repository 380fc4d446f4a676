//! A design simulates each load case once after its solve, and writing it
//! (trajectory.csv, the report's curves, the swept arcs) simulates nothing:
//! counted by the process's simulation counter against a bare solve of the
//! same problem, and by summary.json's `forward_sims`. One test in this
//! file: the counter is the process's, so nothing may run beside it.

use std::path::Path;

use kinshape::design::report::write_design;
use kinshape::design::{prepare, solve_prepared};
use kinshape::optim::Silent;
use kinshape::output::Output;
use kinshape::problem::{Problem, ProblemSpec};
use kinshape::simulate::simulations_started;

/// Solve `json`'s design bare and as the CLI does, then write it; returns
/// the simulations after the solve and while writing, and checks
/// `forward_sims` against the bare solve's residual evaluations.
fn simulations_after_the_solve(json: &str, evaluations_after: usize) -> (usize, usize) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("problems");
    let spec: ProblemSpec = kinshape::io::parse_json(json, "test").unwrap();
    let (problem, design) = Problem::with_design(spec, &root, "test").unwrap();
    let prepared = prepare(&problem, design, "test").unwrap();
    let settings = prepared.design.solver_settings();
    let c0 = simulations_started();
    let bare = kinshape::optim::solve(&prepared.design, &prepared.start.p, &settings, Silent);
    let c1 = simulations_started();
    let outcome = solve_prepared(&prepared, Silent).unwrap();
    let c2 = simulations_started();
    let mut files = Output::files();
    write_design(&mut files, &prepared, &outcome).unwrap();
    let c3 = simulations_started();
    assert_eq!(outcome.p, bare.p, "the same solve");
    assert_eq!(
        outcome.summary.forward_sims,
        bare.work.residuals + evaluations_after
    );
    assert!(files.take("trajectory.csv").is_some());
    ((c2 - c1) - (c1 - c0), c3 - c2)
}

#[test]
fn each_load_case_is_simulated_once_after_the_solve_and_never_while_writing() {
    let nominal = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/bench_recover_ks2.json"),
    )
    .unwrap();
    // One load case, the problem's own: one run after the solve, and it is
    // trajectory.csv's.
    assert_eq!(simulations_after_the_solve(&nominal, 1), (1, 0));
    // Two load cases, neither the problem's own load: one run each, and
    // one under the problem's load for trajectory.csv. Run to the solver's
    // own stop: no shape meets both loads to 0.5 mm, and a design that
    // stalls short of a positive tolerance goes on along the horizon
    // continuation, which a bare solve does not.
    let cases = nominal
        .replace(
            "\"quadrature_points\": 4",
            "\"quadrature_points\": 4, \"scenarios\": [{\"name\": \"light\", \"fv\": 100.0}, {\"name\": \"heavy\", \"fv\": 140.0}]",
        )
        .replace("\"rms_tolerance\": 0.0005", "\"rms_tolerance\": 0.0");
    assert_ne!(cases, nominal);
    assert_eq!(simulations_after_the_solve(&cases, 2), (3, 0));
}
