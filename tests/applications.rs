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
            assert_eq!(s["converged"], true, "{problem}: {}", s["stop_message"]);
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

/// The y pixel coordinates of every data curve (stroke width 2) in one SVG plot.
fn curve_heights(svg: &roxmltree::Node) -> Vec<f64> {
    svg.descendants()
        .filter(|n| n.has_tag_name("polyline") && n.attribute("stroke-width") == Some("2"))
        .filter_map(|n| n.attribute("points"))
        .flat_map(|pts| {
            pts.split_whitespace()
                .filter_map(|p| p.split_once(',').and_then(|(_, y)| y.parse::<f64>().ok()))
                .collect::<Vec<_>>()
        })
        .collect()
}

#[test]
fn every_plot_in_a_report_draws_a_curve_that_varies_and_the_swept_arc_is_shown() {
    let dir = scratch("plots");
    let design = dir.join("design");
    let sim = dir.join("simulate");
    run(&["design", "-o", &design.to_string_lossy()]);
    run(&[
        "simulate",
        "problems/paper_ks1.json",
        "-o",
        &sim.to_string_lossy(),
    ]);
    for folder in [&design, &sim] {
        let html = std::fs::read_to_string(folder.join("report.html")).unwrap();
        // Every figure is an inline <svg>: parse each one on its own.
        let mut plots = 0;
        for piece in html.split("<svg").skip(1) {
            let end = piece.find("</svg>").expect("closed svg") + "</svg>".len();
            let svg = format!("<svg{}", &piece[..end]);
            let doc = roxmltree::Document::parse(&svg).unwrap();
            let heights = curve_heights(&doc.root_element());
            let (lo, hi) = heights
                .iter()
                .fold((f64::MAX, f64::MIN), |(a, b), y| (a.min(*y), b.max(*y)));
            let title = doc
                .descendants()
                .find(|n| n.has_tag_name("text"))
                .and_then(|n| n.text())
                .unwrap_or("")
                .to_string();
            assert!(
                hi - lo > 20.0,
                "{}: plot '{title}' is a flat line ({lo}..{hi} px)",
                folder.display()
            );
            plots += 1;
        }
        assert!(plots >= 5, "{}: {plots} plots", folder.display());
        // The animation draws the arc the contact swept over the wheel.
        assert!(
            html.contains("const SWEPT = [[") && html.contains("the contact swept"),
            "{}: no swept arc in the drawing",
            folder.display()
        );
        // The R(θ) plot shades the same range and says so; R is in mm.
        let radius = std::fs::read_to_string(folder.join("radius.svg")).unwrap();
        assert!(
            radius.contains("θ swept by the contact"),
            "radius.svg legend"
        );
        assert!(radius.contains("R (mm)"), "radius.svg in mm");
        // The summary table gives every dimensional number with its unit.
        // (On a design's page it is the solver detail folded below the plots.)
        let from = html.find("<table class=\"summary\">").unwrap();
        let table = &html[from..from + html[from..].find("</table>").unwrap()];
        for unit in [" s<", " m<", " mm"] {
            assert!(
                table.contains(unit) || unit == " mm" && folder == &sim,
                "{}: the summary shows no value in '{unit}'",
                folder.display()
            );
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}
