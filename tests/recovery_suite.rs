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
/// its iterations are marked with the number of integrations, and their RMS
/// is of the integrated channel (v in m/s once, x in m twice, for an `a`
/// target), so progress lines can say so.
#[test]
fn the_integrated_stage_is_marked_and_has_its_own_unit() {
    use kinshape::design::{solve_prepared, ErrorUnit};
    use kinshape::optim::{Iteration, Stage};

    let case = cases()
        .into_iter()
        .find(|c| c.name == "ks2 a 16")
        .expect("the suite has ks2 a 16");
    let prepared = common::recovery::prepared(&case);
    let units = prepared.design.stage_units();
    assert_eq!(units.of(Stage::Posed), ErrorUnit::MetrePerSecond2);
    assert_eq!(units.of(Stage::Preliminary(1)), ErrorUnit::MetrePerSecond);
    assert_eq!(units.of(Stage::Preliminary(2)), ErrorUnit::Metre);
    let mut seen: Vec<(Stage, f64)> = Vec::new();
    solve_prepared(&prepared, |it: &Iteration| seen.push((it.stage, it.rms))).unwrap();
    let first_posed = seen
        .iter()
        .position(|(s, _)| *s == Stage::Posed)
        .expect("the posed problem is solved after the stage");
    assert!(first_posed > 0, "the integrated stage comes first");
    // The first path integrates once; this case needs no other path.
    assert!(seen[..first_posed]
        .iter()
        .all(|(s, _)| *s == Stage::Preliminary(1)));
    assert!(seen[first_posed..].iter().all(|(s, _)| *s == Stage::Posed));
    // The stage's RMS is centimetres per second of speed; the posed one's, m/s².
    let (_, stage_rms) = seen[first_posed - 1];
    eprintln!("integrated stage ends at {stage_rms} m/s");
    assert!(stage_rms < 0.05, "integrated stage RMS {stage_rms} m/s");
}

#[test]
fn integrating_both_sides_leaves_the_spline_error_where_the_target_alone_drifts() {
    use kinshape::design::staging::{integrated, Integration, Order};
    use kinshape::optim::{rms, LeastSquares};

    // The wheel sticks within one sample. At the truth's values at the knots
    // (an interpolating spline, not the truth itself) integrating both sides
    // leaves the spline's error: 1.7 mm/s once, 0.58 mm twice. Integrating
    // the target alone adds the trapezoid's drift across the stick: 17 mm/s
    // once, 7.4 mm twice.
    let mut case = cases()
        .into_iter()
        .find(|c| c.name == "five-term a 16 (sticks)")
        .expect("the suite has the sticking case");
    case.start = case.truth;
    let prepared = common::recovery::prepared(&case);
    let p0 = &prepared.start.p;
    let at = |how, order| {
        let stage = integrated(&prepared.design, how, order).expect("an acceleration target");
        rms(&stage.residuals(p0))
    };
    for (order, drift) in [(Order::Once, 1e-2), (Order::Twice, 3e-3)] {
        let both = at(Integration::BothSides, order);
        let target_only = at(Integration::TargetOnly, order);
        eprintln!("{order:?} at the truth: both sides {both:.3e}, target only {target_only:.3e}");
        assert!(
            target_only > drift,
            "{order:?}: the trapezoid's drift across the stick: {target_only}"
        );
        assert!(
            both < 0.15 * target_only,
            "{order:?}: {both} against {target_only}"
        );
    }
}

/// A window keeps the target samples up to its fraction of their span, and
/// the design still evaluates on it (fewer residuals, the same run).
#[test]
fn a_horizon_window_keeps_the_early_samples() {
    use kinshape::design::horizon::windowed;
    use kinshape::optim::LeastSquares;

    let case = cases()
        .into_iter()
        .find(|c| c.name == "five-term x 16 (creeps, then breaks away)")
        .expect("the suite has the breakaway case");
    let prepared = common::recovery::prepared(&case);
    let p0 = &prepared.start.p;
    let full = prepared.design.residuals(p0);
    assert_eq!(full.len(), 96);
    let half = windowed(&prepared.design, 0.5).expect("a series target");
    let r = half.residuals(p0);
    // Samples at k/120 s for k = 1..96: up to 1/120 + 0.5·(0.8 − 1/120) s.
    assert_eq!(r.len(), 48);
    assert_eq!(&r[..], &full[..48], "the same run, the early samples");
    let all = windowed(&prepared.design, 1.0).unwrap();
    assert_eq!(all.residuals(p0), full);
}

/// Under noise the tolerance stop ends at the first iterate within 1.1σ;
/// the noise stop (`solver.noise`) goes on while a step lowers ‖r‖² by more
/// than σ² and ends nearer the truth (0.10 against 0.13 m/s² on the open
/// spiral's `a` target with σ = 0.2 m/s²).
#[test]
fn the_noise_stop_ends_nearer_the_truth_than_the_tolerance_stop() {
    let find = |name: &str| {
        cases()
            .into_iter()
            .find(|c| c.name == name)
            .unwrap_or_else(|| panic!("the suite has {name}"))
    };
    let tolerance = recover(&find("open spiral a 32, 0.2 m/s² noise"));
    let noise = recover(&find("open spiral a 32, 0.2 m/s² noise, noise stop"));
    assert_eq!(tolerance.outcome.summary.stop, "target_reached");
    assert_eq!(noise.outcome.summary.stop, "noise_floor");
    assert!(
        noise.rms_truth < 0.9 * tolerance.rms_truth,
        "noise stop {:.4} m/s² vs tolerance stop {:.4} m/s² from the truth",
        noise.rms_truth,
        tolerance.rms_truth
    );
}
