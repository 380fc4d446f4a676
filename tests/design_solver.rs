//! Inverse design: the benchmark, round trips, the static force target, and
//! an infeasible request.

use std::path::Path;

use kinshape::design::{prepare, solve_prepared, DesignOutcome};
use kinshape::problem::{read_problem_and_design, Problem, ProblemSpec};
use kinshape::spec::design::DesignSpec;

/// A problem and its design section as written.
type Loaded = (Problem, Option<DesignSpec>);
use kinshape::shape::Shape;

fn problems() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("problems")
}

fn solve((problem, design): &Loaded) -> DesignOutcome {
    let prepared = prepare(problem, design.clone(), "test").expect("design builds");
    solve_prepared(&prepared, kinshape::optim::Silent).expect("design runs")
}

fn loaded(spec: ProblemSpec, origin: &str) -> Loaded {
    Problem::with_design(spec, &problems(), origin).unwrap()
}

fn from_json(text: &str) -> Loaded {
    loaded(kinshape::io::parse_json(text, "inline").unwrap(), "inline")
}

#[test]
fn recover_ks2_converges_with_constraints_met() {
    let problem = read_problem_and_design(&problems().join("bench_recover_ks2.json")).unwrap();
    let out = solve(&problem);
    let s = &out.summary;
    eprintln!(
        "recover_ks2: {} — RMS {:.4} mm in {} iterations",
        s.stop_message,
        s.rms * 1e3,
        s.iterations
    );
    assert!(s.converged, "{}", s.stop_message);
    assert!(s.rms < 5e-4, "RMS {} m", s.rms);
    assert!(s.constraints_ok);
    for c in &s.constraints {
        assert!(c.worst >= 0.0, "{} violated: {}", c.name, c.worst);
    }
}

#[test]
fn infeasible_request_stops_with_the_binding_constraint_and_a_feasible_shape() {
    let mut spec: ProblemSpec =
        kinshape::io::read_json(&problems().join("bench_recover_ks2.json")).unwrap();
    let design = spec.design.as_mut().unwrap();
    design.constraints.r_max = Some(0.16);
    design.solver.max_iterations = 25;
    let problem = loaded(spec, "inline");
    let out = solve(&problem);
    let s = &out.summary;
    assert!(!s.converged, "{}", s.stop_message);
    assert!(
        s.stop_message.contains("r_max"),
        "stop reason should name the binding constraint: {}",
        s.stop_message
    );
    assert!(
        s.constraints_ok,
        "the shape returned satisfies the constraints"
    );
    let r_max = |n: usize| {
        (0..n)
            .map(|i| {
                Shape::<f64>::radius(&out.shape, std::f64::consts::TAU * i as f64 / n as f64).r
            })
            .fold(0.0, f64::max)
    };
    assert!(
        r_max(256) <= 0.16 * (1.0 + 1e-9),
        "R max at the 256 constraint angles {}",
        r_max(256)
    );
    assert!(
        r_max(7200) <= 0.16 * 1.001,
        "R max between them {}",
        r_max(7200)
    );
}

#[test]
fn static_force_target_reproduces_the_ks_shape_in_one_step() {
    let problem = from_json(
        r#"{"shape": {"formula": "0.077*exp(0.1*theta)", "from": 0, "to": 6.283185307179586},
            "plate": {"density": 633, "thickness": 0.0159},
            "setup": {"kind": "ground", "fv": 800},
            "start": {"theta": 3.0}, "duration": 1,
            "design": {"knots": 16, "periodic": false,
                       "targets": [{"force_profile": {"fr": "200*theta/(2*pi)+100", "fv": 800}}],
                       "constraints": {"fixed_radii": [{"theta": 0, "r": 0.077}]},
                       "solver": {"rms_tolerance": 1e-8}}}"#,
    );
    let out = solve(&problem);
    // One Gauss–Newton step solves it; a second only polishes the interior-point QP's last digits.
    assert!(
        out.summary.converged && out.summary.iterations <= 2,
        "a linear least-squares problem: {} iterations, {}",
        out.summary.iterations,
        out.summary.stop_message
    );
    let pi = std::f64::consts::PI;
    for i in 0..200 {
        let theta = std::f64::consts::TAU * i as f64 / 199.0;
        let eq33 = 0.077 * ((theta * theta / 2.0 + pi * theta) / (8.0 * pi)).exp();
        let r = Shape::<f64>::radius(&out.shape, theta).r;
        assert!((r / eq33 - 1.0).abs() < 1e-6, "θ = {theta}: {r} vs {eq33}");
    }
}

/// A round trip: simulate a known spline shape, then design from a different
/// start to the motion it made.
fn round_trip(model: &str, setup: &str, theta0: f64) {
    let known = r#"{"spline": {"theta": [0, 0.785398, 1.570796, 2.356194, 3.141593, 3.926991, 4.712389, 5.497787],
                               "r": [0.10, 0.105, 0.118, 0.135, 0.15, 0.148, 0.13, 0.11], "periodic": true}}"#;
    let text = format!(
        r#"{{"shape": {{"formula": "0.12*exp(0.1*cos(theta-1))", "from": 0, "to": 6.283185307179586}},
            "plate": {{"density": 633, "thickness": 0.0159}},
            "setup": {setup}, "model": "{model}",
            "start": {{"theta": {theta0}}}, "duration": 0.5,
            "integrator": {{"method": "rk4", "dt": 0.001}},
            "design": {{"knots": 8, "periodic": true,
                       "targets": [{{"channel": "x", "simulate": {known}, "times": {{"from": 0.02, "to": 0.5, "step": 0.02}}}}],
                       "constraints": {{"r_min": 0.05, "r_max": 0.3}},
                       "solver": {{"rms_tolerance": 2e-4, "max_iterations": 40}}}}}}"#
    );
    let out = solve(&from_json(&text));
    let s = &out.summary;
    eprintln!(
        "{model} / {setup}: {} in {} iterations, RMS {:.3e} m",
        s.stop_message, s.iterations, s.rms
    );
    assert!(s.converged && s.rms < 2e-4, "{model}: {}", s.stop_message);
}

#[test]
fn round_trip_platform_paper_and_exact() {
    let rig = r#"{"kind": "platform", "platform_mass": 2.5, "fv": 120, "friction": {"mu_s": 0.35, "mu_k": 0.125, "c_f": 9, "treatment": "smooth"}}"#;
    round_trip("paper", rig, 2.0);
    round_trip("exact", rig, 2.0);
}

#[test]
fn round_trip_ground_paper_and_exact() {
    let ground = r#"{"kind": "ground", "fv": 300, "axle_mass": 20, "friction": {"mu_s": 0.05, "mu_k": 0.03, "c_f": 5, "treatment": "smooth"}}"#;
    round_trip("paper", ground, 2.0);
    round_trip("exact", ground, 2.0);
}

#[test]
fn the_built_in_example_converges() {
    let spec: ProblemSpec = kinshape::io::read_json(&problems().join("gems_default.json")).unwrap();
    let problem = loaded(spec, "gems");
    let out = solve(&problem);
    assert!(out.summary.converged, "{}", out.summary.stop_message);
    assert!(
        out.summary.objective_warm_start.unwrap() < out.summary.objective_initial,
        "the warm start improves on the start shape"
    );
}

#[test]
fn release_angle_and_load_cases_are_design_variables_and_scenarios() {
    let text = r#"{"shape": {"formula": "0.12*exp(0.1*cos(theta-1))", "from": 0, "to": 6.283185307179586},
        "plate": {"density": 633, "thickness": 0.0159},
        "setup": {"kind": "ground", "fv": 300, "axle_mass": 20, "friction": {"mu_s": 0.05, "mu_k": 0.03, "c_f": 5, "treatment": "smooth"}},
        "model": "exact", "start": {"theta": 2.2}, "duration": 0.5,
        "integrator": {"method": "rk4", "dt": 0.001},
        "design": {"knots": 8, "periodic": true, "release_angle": true,
                   "targets": [{"channel": "x", "simulate": {"formula": "0.12*exp(0.15*cos(theta-1.3))"}, "times": {"from": 0.05, "to": 0.5, "step": 0.05}}],
                   "scenarios": [{"name": "light", "fv": 250}, {"name": "heavy", "fv": 350, "weight": 2}],
                   "solver": {"rms_tolerance": 1e-6, "max_iterations": 30}}}"#;
    let out = solve(&from_json(text));
    let s = &out.summary;
    assert_eq!(s.scenarios.len(), 2);
    assert!(
        s.release_angle.is_some_and(|a| (a - 2.2).abs() > 1e-6),
        "the release angle moved: {:?}",
        s.release_angle
    );
    assert!(s.objective_final < s.objective_start, "{}", s.stop_message);
    assert!(s.scenarios.iter().all(|sc| sc.rms.is_finite()));
}

#[test]
fn multi_start_is_deterministic_and_keeps_the_best_feasible_start() {
    let mut spec: ProblemSpec =
        kinshape::io::read_json(&problems().join("bench_recover_ks2.json")).unwrap();
    let design = spec.design.as_mut().unwrap();
    design.solver.starts = 4;
    design.solver.max_iterations = 12;
    let problem = loaded(spec, "inline");
    let (a, b) = (solve(&problem), solve(&problem));
    assert_eq!(a.p, b.p, "the same starts give the same result");
    let s = &a.summary;
    assert_eq!(s.starts.len(), 4);
    assert_eq!(s.starts.iter().filter(|x| x.kept).count(), 1);
    let kept = s.starts.iter().find(|x| x.kept).unwrap();
    assert!((kept.objective_final - s.objective_final).abs() <= 1e-15 * s.objective_final.max(1.0));
    for other in s.starts.iter().filter(|x| x.feasible) {
        assert!(kept.objective_final <= other.objective_final, "{other:?}");
    }
    assert!(s.starts[0].label.contains("given"));
}

#[test]
fn summary_says_which_arc_the_targets_shape() {
    let problem = read_problem_and_design(&problems().join("bench_recover_ks2.json")).unwrap();
    let out = solve(&problem);
    let d = &out.summary.determined;
    // The benchmark's contact starts at θ0 = 4.9 and rolls toward larger θ
    // past 2π (docs/benchmark_recover_ks2.md: it sweeps [4.90, 6.94]).
    let w = &d.swept[0];
    assert!((w.from - 4.9).abs() < 0.01, "{w:?}");
    assert!(w.to > std::f64::consts::TAU && w.to < 7.0, "{w:?}");
    // θ = π is nowhere near the arc: that knot is free; the knot at 5.5 is shaped.
    assert!(d
        .knots_free
        .iter()
        .any(|k| (k - std::f64::consts::PI).abs() < 1e-9));
    assert!(d
        .knots_shaped
        .iter()
        .any(|k| (k - 5.497787143782138).abs() < 1e-9));
    assert_eq!(d.knots_shaped.len() + d.knots_free.len(), 16);
    // Six directions the motion does not see (the brief's six zero singular values).
    assert_eq!(d.undetermined_directions, 6, "{:?}", d.singular_values);
    assert!((d.singular_values[0] - 1.0).abs() < 1e-12);
}

#[test]
fn constraints_are_reported_in_physical_units_with_their_limits() {
    let problem = read_problem_and_design(&problems().join("gems_default.json")).unwrap();
    let out = solve(&problem);
    let c = &out.summary.constraints;
    let r_min = c.iter().find(|c| c.name == "r_min").unwrap();
    assert_eq!(r_min.unit.as_str(), "mm");
    assert!((r_min.limit - 20.0).abs() < 1e-9, "r_min 0.02 m is 20 mm");
    // The raw margin is ln(R/r_min): the value in mm must agree with it.
    assert!((r_min.value / r_min.limit - r_min.worst.exp()).abs() < 1e-9);
    let text = r_min.describe();
    assert!(
        text.starts_with("smallest radius ") && text.contains("mm (limit 20 mm) at θ = "),
        "{text}"
    );
    for c in c {
        assert!(c.value.is_finite() && c.limit.is_finite(), "{c:?}");
        assert!(
            !c.unit.as_str().is_empty() && !c.quantity.is_empty(),
            "{c:?}"
        );
    }
}

/// recover_ks2 under stick–slip from a circle: static friction holds the
/// circle at the release (no drive at all), so every residual's derivative
/// is zero there. The design starts from a tilted circle that rolls instead;
/// when the constraints allow no start that rolls (r_max 0.12 m leaves
/// tilts too shallow to beat μ_s = 0.35), it stops at once and says why.
#[test]
fn a_start_held_at_the_release_is_tilted_or_refused_with_its_reason() {
    let path = problems().join("bench_recover_ks2.json");
    let text = std::fs::read_to_string(path)
        .unwrap()
        .replace("0.127*exp(-0.30*cos(theta))", "0.10+0*theta")
        .replace("\"smooth\"", "\"stick_slip\"");
    let (problem, design) = from_json(&text);
    let prepared = prepare(&problem, design.clone(), "test").unwrap();
    assert!(
        prepared.start.label.contains("does not leave the release")
            && prepared.start.label.contains("tilted"),
        "{}",
        prepared.start.label
    );
    let out = solve_prepared(&prepared, kinshape::optim::Silent).unwrap();
    assert!(out.summary.iterations > 0, "{}", out.summary.stop_message);
    assert!(
        out.summary.objective_final < 0.01 * out.summary.objective_initial,
        "{}",
        out.summary.stop_message
    );

    let tight = text.replace("\"r_max\": 0.40", "\"r_max\": 0.12");
    assert_ne!(tight, text);
    let out = solve(&from_json(&tight));
    let s = &out.summary;
    assert_eq!((s.iterations, s.stop.as_str()), (0, "insensitive"));
    assert!(!s.converged);
    assert!(
        s.stop_message
            .starts_with("the start does not leave the release: at θ₀ = 4.900 rad"),
        "{}",
        s.stop_message
    );
    assert!(s.stop_message.contains("; try "), "{}", s.stop_message);
}
