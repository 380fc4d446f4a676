//! The shipped application problems run from a clean clone with one command
//! each, and say what the README says of them.

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).to_path_buf()
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("kinshape-apps-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn run(args: &[&str]) -> serde_json::Value {
    let out = Command::new(env!("CARGO_BIN_EXE_kinshape"))
        .args(args)
        .arg("--json")
        .current_dir(root())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn board_ride_engages_both_wheels_and_the_back_one_boosts_more() {
    let dir = scratch("ride");
    let s = run(&[
        "ride",
        "problems/board_ride.json",
        "-o",
        dir.to_str().unwrap(),
    ]);
    let e = s["engagements"].as_array().unwrap();
    let peak = |w: &str| {
        e.iter()
            .filter(|x| x["wheel"] == w)
            .map(|x| x["peak_a"].as_f64().unwrap())
            .fold(0.0, f64::max)
    };
    assert!(
        peak("back") > 0.0 && peak("front") > 0.0,
        "both wheels engage"
    );
    assert!(peak("back") > peak("front"));
    assert!(s["distance_m"].as_f64().unwrap() > 1.0);
}

#[test]
fn crutch_tip_and_board_back_designs_keep_their_constraints() {
    for (problem, must_converge) in [
        ("problems/crutch_tip.json", false),
        ("problems/board_back_design.json", true),
    ] {
        let dir = scratch(
            problem
                .trim_start_matches("problems/")
                .trim_end_matches(".json"),
        );
        let s = run(&["design", problem, "-o", dir.to_str().unwrap()]);
        assert_eq!(s["constraints_ok"], true, "{problem}");
        if must_converge {
            assert_eq!(s["converged"], true, "{problem}: {}", s["stop_reason"]);
        }
        assert!(dir.join("report.html").exists() && dir.join("shape.json").exists());
    }
}

#[test]
fn example_data_is_reproducible() {
    let dir = scratch("data");
    let out = Command::new(env!("CARGO_BIN_EXE_kinshape"))
        .args(["example-data", "-o", dir.to_str().unwrap()])
        .current_dir(root())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for f in ["wii_board.csv", "gems_stance.csv", "ks1_motion.csv"] {
        let made = std::fs::read_to_string(dir.join(f)).unwrap();
        let shipped = std::fs::read_to_string(root().join("problems/data").join(f)).unwrap();
        assert_eq!(made, shipped, "{f} is regenerated exactly");
    }
}

/// The y values drawn by an SVG line plot: the numeric tick labels' range
/// is what a reader sees, so a flat line shows as one repeated label.
fn tick_labels(svg: &str) -> Vec<String> {
    let doc = roxmltree::Document::parse(svg).unwrap();
    doc.descendants()
        .filter(|n| n.has_tag_name("text"))
        .filter_map(|n| n.text())
        .map(|t| t.trim().to_string())
        .filter(|t| t.parse::<f64>().is_ok())
        .collect()
}

#[test]
fn the_built_in_designs_reaction_plot_is_not_a_flat_line() {
    // Its stance load is zero at t = 0; the plot must use a load it reaches.
    let dir = scratch("reaction");
    let dir_s = dir.to_string_lossy().to_string();
    run(&["design", "-o", &dir_s]);
    let svg = std::fs::read_to_string(dir.join("force.svg")).unwrap();
    assert!(
        svg.contains("at the peak load Fv = "),
        "title names the load"
    );
    let mut labels = tick_labels(&svg);
    labels.sort();
    labels.dedup();
    // Both axes carry several distinct labels: the y axis is not one value repeated.
    assert!(labels.len() >= 8, "tick labels {labels:?}");
    let _ = std::fs::remove_dir_all(&dir);
}
