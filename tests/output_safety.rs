//! Output safety (src/output.rs) seen from the command line: concurrent runs
//! into one folder do not mix, an interrupted run leaves nothing behind, a
//! failed write changes nothing, and no command overwrites a user's files
//! without `--force`.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Duration;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).to_path_buf()
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("kinshape-output-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn kinshape(args: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_kinshape"));
    c.args(args).current_dir(root());
    c
}

/// Files whose names say they are kinshape's temporaries, staging folders or locks.
fn leftovers(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .map(|r| {
            r.filter_map(|e| e.ok())
                .map(|e| e.file_name().to_string_lossy().to_string())
                .filter(|n| n.contains(".kinshape"))
                .collect()
        })
        .unwrap_or_default()
}

fn s(p: &Path) -> String {
    p.to_string_lossy().to_string()
}

#[test]
fn two_runs_started_together_into_one_new_folder_never_mix() {
    let base = scratch("race");
    for trial in 0..6 {
        let dir = base.join(format!("run{trial}"));
        let a = kinshape(&["simulate", "problems/paper_ks1.json", "-o", &s(&dir)])
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let b = kinshape(&["simulate", "problems/paper_ks2.json", "-o", &s(&dir)])
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let (a, b) = (a.wait_with_output().unwrap(), b.wait_with_output().unwrap());
        let codes = [a.status.code(), b.status.code()];
        assert!(
            codes.contains(&Some(0)) && codes.contains(&Some(2)),
            "trial {trial}: exactly one run writes, the other is refused: {codes:?} {} {}",
            String::from_utf8_lossy(&a.stderr),
            String::from_utf8_lossy(&b.stderr)
        );
        // The summary and the trajectory belong to the same run.
        let summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap())
                .unwrap();
        let csv = std::fs::read_to_string(dir.join("trajectory.csv")).unwrap();
        let last = csv.lines().last().unwrap();
        let x_last: f64 = last.split(',').nth(2).unwrap().parse().unwrap();
        let x_end = summary["x_end"].as_f64().unwrap();
        assert!(
            (x_last - x_end).abs() < 1e-9 * x_end.abs().max(1.0),
            "trial {trial}: trajectory ends at x = {x_last}, summary says {x_end}"
        );
        assert!(leftovers(&base).is_empty(), "{:?}", leftovers(&base));
    }
    let _ = std::fs::remove_dir_all(&base);
}

#[test]
fn sigterm_during_a_design_leaves_no_temporaries_and_no_partial_folder() {
    let base = scratch("signal");
    for (k, wait_ms) in [150u64, 600, 1500].into_iter().enumerate() {
        let dir = base.join(format!("wheel{k}"));
        let mut child = kinshape(&["design", "problems/gems_wheel.json", "-o", &s(&dir)])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(Duration::from_millis(wait_ms));
        let _ = Command::new("kill")
            .args(["-TERM", &child.id().to_string()])
            .status();
        let status = child.wait().unwrap();
        assert!(leftovers(&base).is_empty(), "{:?}", leftovers(&base));
        if status.success() {
            // Finished before the signal: then the folder is complete.
            for f in [
                "shape.json",
                "summary.json",
                "trajectory.csv",
                "report.html",
            ] {
                assert!(dir.join(f).is_file(), "{f}");
            }
        } else {
            assert_eq!(status.code(), Some(130), "the handler exits 130");
            assert!(!dir.exists(), "an interrupted run leaves no folder");
        }
    }
    let _ = std::fs::remove_dir_all(&base);
}

#[test]
fn a_write_that_cannot_complete_changes_nothing() {
    let dir = scratch("clash");
    std::fs::create_dir_all(dir.join("summary.json")).unwrap();
    std::fs::write(dir.join("trajectory.csv"), "mine").unwrap();
    let out = kinshape(&[
        "simulate",
        "problems/paper_ks1.json",
        "-o",
        &s(&dir),
        "--force",
    ])
    .output()
    .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("summary.json") && err.contains("is a folder"),
        "{err}"
    );
    assert_eq!(
        std::fs::read_to_string(dir.join("trajectory.csv")).unwrap(),
        "mine"
    );
    assert!(leftovers(&dir).is_empty(), "{:?}", leftovers(&dir));

    // export: a second file into a missing folder stops the first one too.
    let ok = dir.join("ok.dxf");
    let out = kinshape(&[
        "export",
        "results/ks_equation/board_front.json",
        "--dxf",
        &s(&ok),
        "--svg",
        &s(&dir.join("missing/dir/x.svg")),
    ])
    .output()
    .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("does not exist"));
    assert!(!ok.exists() && !dir.join("missing").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn example_data_does_not_overwrite_a_users_files_without_force() {
    let dir = scratch("examples");
    std::fs::write(dir.join("gems_stance.csv"), "my own recording").unwrap();
    let out = kinshape(&["example-data", "-o", &s(&dir)])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--force"));
    assert_eq!(
        std::fs::read_to_string(dir.join("gems_stance.csv")).unwrap(),
        "my own recording"
    );
    let out = kinshape(&["example-data", "-o", &s(&dir), "--force"])
        .output()
        .unwrap();
    assert!(out.status.success());
    assert!(std::fs::read_to_string(dir.join("gems_stance.csv"))
        .unwrap()
        .starts_with("t,"));
    // A new folder that fails (missing problems folder) is not left behind empty.
    let fresh = dir.join("fresh");
    let out = kinshape(&["example-data", "-o", &s(&fresh), "--problems", "nowhere"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(!fresh.exists());
    let _ = std::fs::remove_dir_all(&dir);
}
