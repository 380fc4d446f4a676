//! Attacks on the inputs: a corpus of bad problem files (tests/bad_inputs/),
//! an unwritable output folder, and property tests that random input never
//! panics and random valid shapes and loads never produce NaN.

use std::path::{Path, PathBuf};
use std::process::Command;

use kinshape::problem::{Problem, ProblemSpec};
use proptest::prelude::*;

fn corpus() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/bad_inputs")
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!(
        "kinshape-reliability-{name}-{}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn every_bad_input_in_the_corpus_gets_a_clear_one_line_error_and_no_output() {
    let dir = scratch("corpus");
    for entry in std::fs::read_dir(corpus()).unwrap() {
        let path = entry.unwrap().path();
        std::fs::copy(&path, dir.join(path.file_name().unwrap())).unwrap();
    }
    let manifest = std::fs::read_to_string(corpus().join("manifest.txt")).unwrap();
    let mut checked = 0;
    for line in manifest
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
    {
        let parts: Vec<&str> = line.split('|').map(str::trim).collect();
        let (file, command, needle) = (parts[0], parts[1], parts[2]);
        let out = Command::new(env!("CARGO_BIN_EXE_kinshape"))
            .args([command, file, "-o", "out"])
            .current_dir(&dir)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr).to_string();
        assert_eq!(
            out.status.code(),
            Some(2),
            "{file}: exit code; stderr: {err}"
        );
        assert!(
            err.starts_with("error: ") && err.trim().lines().count() == 1,
            "{file}: one line: {err}"
        );
        assert!(
            err.contains(needle),
            "{file}: the message should name {needle:?}: {err}"
        );
        assert!(
            err.contains(file) || err.contains(".csv") || err.contains("nowhere.json"),
            "{file}: the message should name the file: {err}"
        );
        assert!(
            !err.contains("panicked") && !err.contains("RUST_BACKTRACE"),
            "{file}: {err}"
        );
        assert!(!dir.join("out").exists(), "{file}: output written");
        checked += 1;
    }
    assert!(checked >= 50, "corpus of {checked} cases");
}

#[test]
fn a_curvature_radius_no_shape_can_meet_is_a_reported_stop_not_a_panic() {
    // gems_default asks R ≤ 60 mm: a 1 m curvature radius everywhere cannot
    // hold, and the QP's working set once outgrew the space (exit 101).
    let dir = scratch("curvature");
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/gems_default.json");
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    v["design"]["constraints"]["min_curvature_radius"] = 1.0.into();
    std::fs::write(dir.join("p.json"), v.to_string()).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_kinshape"))
        .args(["design", "p.json", "-o", "out"])
        .current_dir(&dir)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("out/summary.json")).unwrap())
            .unwrap();
    assert_eq!(summary["converged"], false);
    assert_eq!(summary["target_met"], false);
}

/// The shipped design problem: nested sections on many lines.
fn multi_line_problem() -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/bench_recover_ks2.json");
    std::fs::read_to_string(path).unwrap()
}

fn input_error(text: &str) -> Option<kinshape::error::InputError> {
    match kinshape::io::parse_json::<ProblemSpec>(text, "p.json") {
        Err(kinshape::error::Error::Input(e)) => Some(e),
        Err(other) => panic!("not an input error: {other}"),
        Ok(_) => None,
    }
}

#[test]
fn an_unknown_field_is_reported_on_its_own_line_in_every_section() {
    // An unknown key put into each object of the file in turn: the error is
    // at that key's line and column, inside buffered sections (setup,
    // friction, the design's targets) too, where serde notices it only at
    // the section's end.
    let text = multi_line_problem();
    let mut checked = 0;
    for (at, _) in text.match_indices('{') {
        let edited = format!("{} \"zz_unknown\": 1,{}", &text[..=at], &text[at + 1..]);
        let Some(e) = input_error(&edited) else {
            continue; // an object that takes any key
        };
        let line = text[..at].matches('\n').count() + 1;
        let column = text[..=at].rsplit('\n').next().unwrap().chars().count() + 2;
        assert!(e.field.ends_with("zz_unknown"), "{e}");
        assert_eq!(e.position, Some((line, column)), "{e}");
        checked += 1;
    }
    assert!(checked >= 10, "{checked} objects checked");
}

#[test]
fn a_missing_comma_names_the_field_before_it_at_the_next_key() {
    let text = multi_line_problem();
    let lines: Vec<&str> = text.lines().collect();
    let mut checked = 0;
    for (i, line) in lines.iter().enumerate().filter(|(_, l)| l.ends_with(',')) {
        let mut edited: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
        edited[i].pop();
        let e = input_error(&edited.join("\n")).expect("a syntax error");
        // The field named is the one whose value ended at the comma: a key
        // on the edited line, or (the line closing a section) an earlier one.
        let last = e.field.rsplit('.').next().unwrap();
        let key = format!("\"{}\"", last.split('[').next().unwrap());
        let closes = line.trim_end_matches(',').ends_with(['}', ']']);
        let before = lines[..i].join("\n");
        assert!(
            line.contains(&key) || (closes && before.contains(&key)),
            "line {}: {e}",
            i + 1
        );
        assert!(e.message.contains("a missing comma?"), "{e}");
        assert_eq!(e.position.map(|p| p.0), Some(i + 2), "{e}");
        checked += 1;
    }
    assert!(checked >= 10, "{checked} commas checked");
}

fn kinshape_help(args: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_kinshape"))
        .args(args)
        .output()
        .unwrap();
    assert!(out.status.success(), "{args:?}");
    String::from_utf8(out.stdout).unwrap()
}

#[test]
fn every_flag_and_argument_of_every_command_has_help_text() {
    let top = kinshape_help(&["--help"]);
    let commands: Vec<&str> = top
        .lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| !l.trim().is_empty())
        .filter_map(|l| l.split_whitespace().next())
        .filter(|c| *c != "help")
        .collect();
    assert!(commands.len() >= 10, "{commands:?}");
    let mut flags = 0;
    for command in commands {
        let help = kinshape_help(&[command, "--help"]);
        let lines: Vec<&str> = help.lines().collect();
        let mut in_options = false;
        for (i, line) in lines.iter().enumerate() {
            if matches!(*line, "Options:" | "Arguments:") {
                in_options = true;
                continue;
            }
            if !line.starts_with(' ') && !line.is_empty() {
                in_options = false;
            }
            // clap's long help: the flag at 2–6 spaces, its text below at 10.
            let flag = line.trim_start();
            let indent = line.len() - flag.len();
            if !in_options || !(2..=6).contains(&indent) || !flag.starts_with(['-', '<', '[']) {
                continue;
            }
            let text = lines.get(i + 1).map_or("", |l| l.trim());
            assert!(
                !text.is_empty() && !text.starts_with("[default") && !text.starts_with("[possible"),
                "kinshape {command} --help: {flag} has no description"
            );
            flags += 1;
        }
    }
    assert!(flags >= 50, "{flags} flags checked");
}

#[test]
fn an_unwritable_output_folder_is_refused() {
    let dir = scratch("unwritable");
    std::fs::write(dir.join("blocker"), "a file, not a folder").unwrap();
    let problem = Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/paper_ks1.json");
    let out = Command::new(env!("CARGO_BIN_EXE_kinshape"))
        .args(["simulate", problem.to_str().unwrap(), "-o", "blocker/out"])
        .current_dir(&dir)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("blocker"), "{err}");
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn random_bytes_never_panic_the_problem_parser(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
        let text = String::from_utf8_lossy(&bytes);
        if let Ok(spec) = kinshape::io::parse_json::<ProblemSpec>(&text, "fuzz") {
            let _ = Problem::from_spec(spec, Path::new("."), "fuzz");
        }
    }

    #[test]
    fn random_json_like_text_never_panics(text in r#"\{("[a-z_]{1,12}": ?(-?[0-9.e]{1,8}|"[a-z0-9*+()/. ]{0,20}"|\{\}|\[\]|true|null), ?){0,6}\}"#) {
        if let Ok(spec) = kinshape::io::parse_json::<ProblemSpec>(&text, "fuzz") {
            let _ = Problem::from_spec(spec, Path::new("."), "fuzz");
        }
    }

    #[test]
    fn random_formulas_never_panic(text in r"[-+*/^(), 0-9.a-z]{0,40}") {
        if let Ok(e) = kinshape::expr::Expr::parse(&text, &["theta", "t"]) {
            let _: f64 = e.eval(&[1.3, 0.2]);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    #[test]
    fn random_valid_shapes_and_loads_never_produce_nan(
        radii in proptest::collection::vec(0.05f64..0.2, 6..10),
        fv in 10.0f64..500.0,
        mass in 0.5f64..5.0,
        theta0 in 0.0f64..std::f64::consts::TAU,
        exact in any::<bool>(),
        ground in any::<bool>(),
    ) {
        let n = radii.len();
        let theta: Vec<f64> = (0..n).map(|j| std::f64::consts::TAU * j as f64 / n as f64).collect();
        let setup = if ground {
            format!(r#"{{"kind": "ground", "fv": {fv}, "axle_mass": {mass}, "friction": {{"mu_s": 0.1, "mu_k": 0.05, "c_f": 5, "treatment": "smooth"}}}}"#)
        } else {
            format!(r#"{{"kind": "platform", "platform_mass": {mass}, "fv": {fv}, "friction": {{"mu_s": 0.35, "mu_k": 0.125, "c_f": 9}}}}"#)
        };
        let text = format!(
            r#"{{"shape": {{"spline": {{"theta": {theta:?}, "r": {radii:?}, "periodic": true}}}},
                "plate": {{"density": 633, "thickness": 0.0159}}, "setup": {setup},
                "model": "{}", "start": {{"theta": {theta0}}}, "duration": 0.5}}"#,
            if exact { "exact" } else { "paper" }
        );
        let spec: ProblemSpec = kinshape::io::parse_json(&text, "prop").unwrap();
        // A start in a hollow is refused, which is right; everything else must run clean.
        if let Ok(problem) = Problem::from_spec(spec, Path::new("."), "prop") {
            let out = kinshape::trajectory::run_problem(&problem, None).expect("a valid problem runs");
            for r in &out.rows {
                prop_assert!([r.t, r.theta, r.x, r.v, r.a, r.kinetic, r.potential].iter().all(|v| v.is_finite()));
            }
            prop_assert!(out.summary.t_end > 0.0);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    /// Inside the documented caps every run is bounded: validation refuses a
    /// fixed step that would take more than MAX_STEPS steps, and an accepted
    /// run takes no more steps than its duration allows (fixed: duration/dt
    /// plus the steps events split; adaptive: duration / the floor step).
    #[test]
    fn random_valid_problems_finish_within_a_bounded_number_of_steps(
        duration in 0.01f64..3.0,
        log_dt in -9.0f64..-1.0,
        log_rtol in -16.0f64..-2.0,
        method in 0usize..3,
    ) {
        let dt = 10f64.powf(log_dt);
        let rtol = 10f64.powf(log_rtol);
        let integrator = match method {
            0 => format!(r#"{{"method": "rk4", "dt": {dt:e}}}"#),
            1 => format!(r#"{{"method": "euler", "dt": {dt:e}}}"#),
            _ => format!(r#"{{"method": "dopri", "rtol": {rtol:e}}}"#),
        };
        let text = format!(r#"{{"shape": {{"formula": "0.1*exp(0.3*theta)", "from": 0, "to": 6}},
            "plate": {{"density": 633, "thickness": 0.0159}},
            "setup": {{"kind": "platform", "platform_mass": 2.5, "fv": 120,
                       "friction": {{"mu_s": 0.35, "mu_k": 0.125, "c_f": 9}}}},
            "start": {{"theta": 5.5}}, "duration": {duration}, "integrator": {integrator}}}"#);
        let spec: ProblemSpec = kinshape::io::parse_json(&text, "prop").unwrap();
        let accepted = Problem::from_spec(spec, Path::new("."), "prop");
        let max = kinshape::integrate::MAX_STEPS;
        match (method, accepted) {
            (0 | 1, Ok(_)) => prop_assert!(duration / dt <= max),
            (0 | 1, Err(e)) => {
                prop_assert!(duration / dt > max, "{e}");
                prop_assert!(e.to_string().contains("integrator.dt"));
            }
            (_, Ok(problem)) => {
                // Only the quick ones are run here; the floor bounds the rest.
                if rtol >= 1e-9 {
                    let out = kinshape::trajectory::run_problem(&problem, None).unwrap();
                    prop_assert!((out.summary.steps as f64) <= max);
                }
            }
            (_, Err(e)) => {
                prop_assert!(rtol < 1e-14, "{e}");
                prop_assert!(e.to_string().contains("integrator.rtol"));
            }
        }
        if method < 2 && duration / dt <= 2e4 {
            let problem = Problem::from_spec(
                kinshape::io::parse_json(&text, "prop").unwrap(), Path::new("."), "prop").unwrap();
            let out = kinshape::trajectory::run_problem(&problem, None).unwrap();
            prop_assert!(out.summary.steps as f64 <= (duration / dt).ceil() + 2.0);
        }
    }
}
