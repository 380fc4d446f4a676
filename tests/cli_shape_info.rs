//! The `shape` and `info` commands: outputs, file format, and bad input.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn kinshape(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_kinshape"))
        .args(args)
        .current_dir(dir)
        .env("RUST_BACKTRACE", "1")
        .output()
        .expect("binary runs")
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("kinshape-test-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).to_string()
}

#[test]
fn shape_writes_a_file_info_reads_back() {
    let dir = scratch("roundtrip");
    let out = kinshape(
        &[
            "shape",
            "--fr",
            "140",
            "--fv",
            "800",
            "--r0",
            "0.077",
            "-o",
            "front.json",
        ],
        &dir,
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let file: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("front.json")).unwrap()).unwrap();
    assert_eq!(file["format"], "kinshape-shape");
    let samples = file["samples"].as_array().unwrap();
    assert!(samples.len() >= 720);
    let last = samples.last().unwrap();
    assert!(
        (last[1].as_f64().unwrap() - 0.077 * (7.0 * std::f64::consts::TAU / 40.0).exp()).abs()
            < 1e-12
    );

    let info = kinshape(&["info", "front.json", "--at", "0,pi", "--json"], &dir);
    assert!(info.status.success(), "{}", stderr(&info));
    let v: serde_json::Value = serde_json::from_slice(&info.stdout).unwrap();
    for key in [
        "mass_kg",
        "inertia_axle_kg_m2",
        "centroid_m",
        "r_min_m",
        "r_max_m",
        "convex",
        "min_radius_of_curvature_m",
        "samples",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    assert_eq!(v["convex"], true);
    assert!((v["r_min_m"].as_f64().unwrap() - 0.077).abs() < 1e-12);
    let s = &v["samples"][1];
    assert!(
        (s["psi"].as_f64().unwrap() - (40.0f64 / 7.0).atan()).abs() < 1e-12,
        "log spiral ψ = atan(Fv/Fr)"
    );
    assert!((s["theta"].as_f64().unwrap() - std::f64::consts::PI).abs() < 1e-15);
}

#[test]
fn info_from_formula_with_plate() {
    let dir = scratch("formula");
    let out = kinshape(
        &[
            "info",
            "--r",
            "0.1",
            "--density",
            "1000",
            "--thickness",
            "0.01",
            "--json",
        ],
        &dir,
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let mass = v["mass_kg"].as_f64().unwrap();
    assert!((mass - 1000.0 * 0.01 * std::f64::consts::PI * 0.01).abs() < 1e-12);
    assert_eq!(v["plate_assumed"], false);
}

#[test]
fn bad_input_exits_2_names_the_argument_and_writes_nothing() {
    let dir = scratch("bad");
    std::fs::write(dir.join("broken.json"), "{\"format\": \"kinshape-shape\", ").unwrap();
    std::fs::write(dir.join("wrong.json"), "{\"format\": \"kinshape-shape\", \"version\": 1, \"from\": 0, \"to\": 1, \"closed\": false, \"samples\": [[0, 0.1], [1, -0.1]]}").unwrap();
    let cases: &[(&[&str], &str)] = &[
        (
            &["shape", "--fr", "1", "--fv", "0", "-o", "out.json"],
            "--fv",
        ),
        (
            &["shape", "--fr", "1", "--fv", "cos(theta)", "-o", "out.json"],
            "--fv",
        ),
        (
            &[
                "shape", "--fr", "1", "--fv", "1", "--from", "3", "--to", "1", "-o", "out.json",
            ],
            "--to",
        ),
        (
            &[
                "shape", "--fr", "1", "--fv", "1", "--r0", "-1", "-o", "out.json",
            ],
            "--r0",
        ),
        (
            &[
                "shape", "--fr", "1", "--fv", "1", "--r0", "NaN", "-o", "out.json",
            ],
            "--r0",
        ),
        (
            &[
                "shape",
                "--fr",
                "blah(theta)",
                "--fv",
                "1",
                "-o",
                "out.json",
            ],
            "--fr",
        ),
        (
            &[
                "shape", "--fr", "1", "--fv", "1", "--r0", "1e-3", "--to", "100", "-o", "out.json",
            ],
            "--to",
        ),
        (&["info", "--r", "0.1-theta"], "--r"),
        (&["info", "--r", "0.1*unknown(theta)"], "unknown"),
        (
            &[
                "info",
                "--r",
                "0.1",
                "--density",
                "-3",
                "--thickness",
                "0.01",
            ],
            "--density",
        ),
        (&["info", "missing.json"], "missing.json"),
        (&["info", "broken.json"], "broken.json"),
        (&["info", "wrong.json"], "samples"),
    ];
    for (args, needle) in cases {
        let out = kinshape(args, &dir);
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains(needle),
            "{args:?}: message should name {needle}: {err}"
        );
        assert_eq!(err.trim().lines().count(), 1, "{args:?}: one line: {err}");
        assert!(
            !err.contains("panicked") && !err.contains("backtrace"),
            "{err}"
        );
        assert!(!dir.join("out.json").exists(), "{args:?} wrote output");
    }
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name())
        .collect();
    assert_eq!(leftovers.len(), 2, "no temporary files left: {leftovers:?}");
}

#[test]
fn help_explains_units_and_examples() {
    let dir = scratch("help");
    for cmd in ["shape", "info"] {
        let out = kinshape(&[cmd, "--help"], &dir);
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(out.status.success());
        assert!(
            text.contains("kinshape ") && text.contains("rad"),
            "{cmd} help: {text}"
        );
    }
}
