//! The `simulate` and `reproduce` commands: outputs and bad input.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn kinshape(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_kinshape"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("binary runs")
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("kinshape-sim-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn problems() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("problems")
}

const KS1: &str = r#"{"name": "paper KS1",
 "shape": {"formula": "2.75*0.0254*exp(0.32*theta+0.2*sin(theta))", "from": 0.0, "to": 6.283185307179586},
 "plate": {"density": 633.0, "thickness": 0.0159},
 "setup": {"kind": "platform", "platform_mass": 2.5, "fv": 120.0,
           "friction": {"mu_s": 0.35, "mu_k": 0.125, "c_f": 9.0}},
 "model": "paper",
 "start": {"theta": 6.1, "omega": 0.0},
 "duration": 1.4,
 "output_rate": 100}"#;

#[test]
fn simulate_writes_trajectory_summary_and_plots() {
    let dir = scratch("ok");
    std::fs::write(dir.join("ks1.json"), KS1).unwrap();
    let out = kinshape(&["simulate", "ks1.json", "-o", "run", "--json"], &dir);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let summary: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for key in [
        "stop",
        "stop_message",
        "t_end",
        "theta_end",
        "x_end",
        "peak_a",
    ] {
        assert!(summary.get(key).is_some(), "summary lacks {key}");
    }
    assert!(
        summary["x_end"].as_f64().unwrap() > 0.5,
        "KS1 pushes the platform forward"
    );
    let csv = std::fs::read_to_string(dir.join("run/trajectory.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    assert!(header.starts_with("t,theta,x,v,a,"), "{header}");
    for col in ["phi", "omega", "kinetic", "potential", "energy_balance"] {
        assert!(header.split(',').any(|c| c == col), "missing column {col}");
    }
    assert!(!csv.contains("NaN") && !csv.contains("inf"));
    for plot in ["x.svg", "v.svg", "a.svg", "theta.svg"] {
        let svg = std::fs::read_to_string(dir.join("run").join(plot)).unwrap();
        assert!(svg.starts_with("<svg") && svg.contains("t (s)"));
    }
    // Into the same folder again: refused without --force.
    let again = kinshape(&["simulate", "ks1.json", "-o", "run"], &dir);
    assert_eq!(again.status.code(), Some(2));
    assert!(kinshape(
        &["simulate", "ks1.json", "-o", "run", "--force", "--model", "exact"],
        &dir
    )
    .status
    .success());
}

#[test]
fn shipped_paper_problems_run() {
    let dir = scratch("shipped");
    for name in ["paper_ks1", "paper_ks2", "board_back", "board_front"] {
        let path = problems().join(format!("{name}.json"));
        let out = kinshape(
            &["simulate", path.to_str().unwrap(), "-o", name, "--json"],
            &dir,
        );
        assert!(
            out.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
}

#[test]
fn bad_problems_exit_2_name_the_field_and_write_nothing() {
    let dir = scratch("bad");
    std::fs::write(dir.join("loads.csv"), "t,fv\n0,100\n0.1,120\n0.1,130\n").unwrap();
    std::fs::write(dir.join("good.csv"), "t,fv\n0,100\n0.1,120\n").unwrap();
    let edit = |from: &str, to: &str| {
        assert!(KS1.contains(from), "{from}");
        KS1.replace(from, to)
    };
    let cases: Vec<(&str, String, &str)> = vec![
        ("nonconvex", edit("2.75*0.0254*exp(0.32*theta+0.2*sin(theta))", "0.1*(1+0.3*cos(3*theta))").replace("6.1", "1.0472"), "start.theta"),
        ("outside", edit("\"theta\": 6.1", "\"theta\": 7.0"), "start.theta"),
        ("negative mass", edit("\"platform_mass\": 2.5", "\"platform_mass\": -2.5"), "setup.platform_mass"),
        ("negative friction", edit("\"mu_k\": 0.125", "\"mu_k\": -0.1"), "setup.friction.mu_k"),
        ("mu_s below mu_k", edit("\"mu_s\": 0.35", "\"mu_s\": 0.1"), "setup.friction.mu_s"),
        ("zero duration", edit("\"duration\": 1.4", "\"duration\": 0"), "duration"),
        ("unknown field", edit("\"duration\": 1.4", "\"duration\": 1.4, \"durations\": 2"), "durations"),
        ("wrong type", edit("\"platform_mass\": 2.5", "\"platform_mass\": \"heavy\""), "setup.platform_mass"),
        ("unknown model", edit("\"model\": \"paper\"", "\"model\": \"magic\""), "model"),
        ("bad formula", edit("sin(theta)", "sin(thet)"), "shape.formula"),
        ("csv not increasing", edit("\"fv\": 120.0", "\"fv\": {\"csv\": \"loads.csv\", \"force_column\": \"fv\", \"applied_mass\": 1}").replace(", \"applied_mass\": 1}", "}, \"applied_mass\": 12.2"), "loads.csv: line 4 column t"),
        ("csv missing column", edit("\"fv\": 120.0", "\"fv\": {\"csv\": \"good.csv\", \"force_column\": \"force\"}, \"applied_mass\": 12.2"), "good.csv: force: no such column"),
        ("csv missing file", edit("\"fv\": 120.0", "\"fv\": {\"csv\": \"nope.csv\", \"force_column\": \"fv\"}, \"applied_mass\": 12.2"), "nope.csv"),
        ("varying load without applied mass", edit("\"fv\": 120.0", "\"fv\": {\"csv\": \"good.csv\", \"force_column\": \"fv\"}"), "setup.applied_mass"),
        ("malformed", KS1[..200].to_string(), "line"),
    ];
    for (name, text, needle) in cases {
        std::fs::write(dir.join("p.json"), &text).unwrap();
        let out = kinshape(&["simulate", "p.json", "-o", "out"], &dir);
        let err = String::from_utf8_lossy(&out.stderr).to_string();
        assert_eq!(out.status.code(), Some(2), "{name}: {err}");
        assert!(
            err.contains(needle),
            "{name}: message should name {needle}: {err}"
        );
        assert!(
            err.contains("p.json") || err.contains(".csv"),
            "{name}: message should name the file: {err}"
        );
        assert_eq!(err.trim().lines().count(), 1, "{name}: {err}");
        assert!(!dir.join("out").exists(), "{name}: wrote output");
    }
}
