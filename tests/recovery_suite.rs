//! The recovery suite (tests/common/recovery.rs): every case with at most 32
//! knots must recover its true shape (the larger ones run in
//! `cargo bench --bench recovery`, where their iterations and times are
//! reported).

mod common;

use common::recovery::{cases, recover};

#[test]
fn every_small_recovery_problem_is_recovered() {
    let mut failed = Vec::new();
    for case in cases().into_iter().filter(|c| c.knots <= 32) {
        let r = recover(&case);
        let s = &r.outcome.summary;
        eprintln!(
            "{:<34} {:>3} iterations  RMS vs truth {:.3e} (≤ {:.1e})  {}",
            case.name, s.iterations, r.rms_truth, r.threshold, s.stop
        );
        if !r.recovered() {
            failed.push(format!(
                "{}: {:.3e} > {:.1e} ({})",
                case.name, r.rms_truth, r.threshold, s.stop_message
            ));
        }
    }
    assert!(failed.is_empty(), "not recovered:\n{}", failed.join("\n"));
}

/// Targets on an acceleration are solved through an integrated stage first:
/// its iterations are marked, and their RMS is of the integrated channel
/// (x in m for an `a` target), so progress lines can say so.
#[test]
fn the_integrated_stage_is_marked_and_has_its_own_unit() {
    use kinshape::design::{prepare, solve_prepared, ErrorUnit};
    use kinshape::optim::{Iteration, Stage};
    use kinshape::problem::{Problem, ProblemSpec};

    let case = cases()
        .into_iter()
        .find(|c| c.name == "ks2 a 16")
        .expect("the suite has ks2 a 16");
    let spec: ProblemSpec =
        kinshape::io::parse_json(&common::recovery::problem_json(&case), case.name).unwrap();
    let (problem, design) = Problem::with_design(spec, &std::env::temp_dir(), case.name).unwrap();
    let prepared = prepare(&problem, design, case.name).unwrap();
    let units = prepared.design.stage_units();
    assert_eq!(units.of(Stage::Posed), ErrorUnit::MetrePerSecond2);
    assert_eq!(units.of(Stage::Preliminary), ErrorUnit::Metre);
    let mut seen: Vec<(Stage, f64)> = Vec::new();
    solve_prepared(&prepared, |it: &Iteration| seen.push((it.stage, it.rms))).unwrap();
    let first_posed = seen
        .iter()
        .position(|(s, _)| *s == Stage::Posed)
        .expect("the posed problem is solved after the stage");
    assert!(first_posed > 0, "the integrated stage comes first");
    assert!(seen[first_posed..].iter().all(|(s, _)| *s == Stage::Posed));
    // The stage's RMS is millimetres of travel; the posed one's, m/s².
    let (_, stage_rms) = seen[first_posed - 1];
    assert!(stage_rms < 0.01, "integrated stage RMS {stage_rms} m");
}
