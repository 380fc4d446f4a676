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
