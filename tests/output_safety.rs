//! Output safety (src/output/) seen from the command line: concurrent runs
//! into one folder do not mix, an interrupted run leaves nothing behind, a
//! failed write changes nothing, no command overwrites a user's files
//! without `--force`, and nothing planted where outputs go (links, FIFOs,
//! devices, stale locks, a dead run's staging folders) redirects or
//! survives a write. Unix only: they plant links and FIFOs and send signals.
#![cfg(unix)]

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

// ---- Writes that cannot be redirected (issue 22) ----

/// Run to completion, failing the test (not hanging it) after a minute: a
/// writer that opened a FIFO would block.
fn bounded(mut command: Command) -> std::process::Output {
    let mut child = command
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = std::time::Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > Duration::from_secs(60) {
            let _ = child.kill();
            panic!("kinshape did not finish within a minute (blocked on a special file?)");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.wait_with_output().unwrap()
}

fn stderr(out: &std::process::Output) -> String {
    String::from_utf8_lossy(&out.stderr).to_string()
}

/// What a path is, without following a link.
fn node(path: &Path) -> &'static str {
    use std::os::unix::fs::FileTypeExt as _;
    match std::fs::symlink_metadata(path) {
        Err(_) => "missing",
        Ok(m) if m.file_type().is_symlink() => "link",
        Ok(m) if m.is_dir() => "folder",
        Ok(m) if m.is_file() => "file",
        Ok(m) if m.file_type().is_fifo() => "fifo",
        Ok(m) if m.file_type().is_char_device() => "char device",
        Ok(_) => "other",
    }
}

/// The three writers a path can be given to, each writing `target`.
fn writers(target: &Path) -> Vec<(&'static str, Command)> {
    let t = s(target);
    vec![
        ("shape -o", kinshape(&["shape", "-o", &t])),
        (
            "simulate -o",
            kinshape(&["simulate", "problems/paper_ks1.json", "-o", &t, "--force"]),
        ),
        (
            "export --dxf",
            // --force: export refuses an existing file without it; a link or a
            // special file is refused even with it.
            kinshape(&[
                "export",
                "results/ks_equation/board_front.json",
                "--dxf",
                &t,
                "--force",
            ]),
        ),
    ]
}

/// Start time (field 22 of /proc/PID/stat) of this test process.
fn my_start_time() -> String {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap();
    let after = &stat[stat.rfind(')').unwrap() + 1..];
    after.split_whitespace().nth(19).unwrap().to_string()
}

/// The id of a process that has exited.
fn dead_pid() -> u32 {
    let mut child = Command::new("true").spawn().unwrap();
    let pid = child.id();
    child.wait().unwrap();
    pid
}

#[test]
fn links_planted_at_the_old_temporary_names_are_not_followed() {
    let dir = scratch("planted");
    let out_dir = dir.join("out");
    std::fs::create_dir_all(&out_dir).unwrap();
    let victim = dir.join("victim.txt");
    std::fs::write(&victim, "the user's file").unwrap();
    // The next process ids, as the old writer named its temporaries.
    let last: u32 = std::fs::read_to_string("/proc/sys/kernel/ns_last_pid")
        .ok()
        .and_then(|t| t.trim().parse().ok())
        .unwrap_or(1000);
    for pid in last + 1..last + 200 {
        for name in ["summary.json", "trajectory.csv", "shape.json"] {
            let link = out_dir.join(format!(".{name}.kinshape-{pid}.tmp"));
            std::os::unix::fs::symlink(&victim, link).unwrap();
        }
    }
    let sim = bounded(kinshape(&[
        "simulate",
        "problems/paper_ks1.json",
        "-o",
        &s(&out_dir),
        "--force",
    ]));
    assert!(sim.status.success(), "{}", stderr(&sim));
    let shape = bounded(kinshape(&["shape", "-o", &s(&out_dir.join("shape.json"))]));
    assert!(shape.status.success(), "{}", stderr(&shape));
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "the user's file");
    for name in ["summary.json", "trajectory.csv", "shape.json"] {
        assert_eq!(node(&out_dir.join(name)), "file", "{name}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_output_path_that_is_a_link_is_refused_and_its_target_untouched() {
    let dir = scratch("outlink");
    let victim = dir.join("victim.txt");
    std::fs::write(&victim, "mine").unwrap();
    let user_folder = dir.join("user");
    std::fs::create_dir_all(&user_folder).unwrap();
    std::fs::write(user_folder.join("notes.txt"), "keep").unwrap();
    for (k, (what, mut command)) in writers(&dir.join("link")).into_iter().enumerate() {
        let link = dir.join("link");
        let _ = std::fs::remove_file(&link);
        // A folder output gets a link to a folder, a file output one to a file.
        let target = if k == 1 { &user_folder } else { &victim };
        std::os::unix::fs::symlink(target, &link).unwrap();
        command.current_dir(root());
        let out = bounded(command);
        assert_eq!(out.status.code(), Some(2), "{what}: {}", stderr(&out));
        assert!(
            stderr(&out).contains("symbolic link"),
            "{what}: {}",
            stderr(&out)
        );
        assert_eq!(node(&link), "link", "{what}");
        assert_eq!(std::fs::read_to_string(&victim).unwrap(), "mine", "{what}");
        let names: Vec<_> = std::fs::read_dir(&user_folder).unwrap().collect();
        assert_eq!(names.len(), 1, "{what}: the linked folder is untouched");
        assert!(leftovers(&dir).is_empty(), "{what}: {:?}", leftovers(&dir));
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_fifo_or_a_device_as_an_output_is_refused_and_stays_what_it_was() {
    let dir = scratch("special");
    let fifo = dir.join("pipe");
    assert!(Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap()
        .success());
    let device = dir.join("null");
    // A node made like /dev/null (character device 1:3); needs root.
    let made = Command::new("mknod")
        .arg(&device)
        .args(["c", "1", "3"])
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    let mut nodes = vec![(fifo, "fifo")];
    if made {
        nodes.push((device, "char device"));
    } else {
        eprintln!("SKIPPED the character-device half: mknod was refused (not root)");
    }
    for (path, kind) in &nodes {
        for (what, command) in writers(path) {
            let out = bounded(command);
            assert_eq!(
                out.status.code(),
                Some(2),
                "{what} {kind}: {}",
                stderr(&out)
            );
            let err = stderr(&out);
            assert!(
                err.contains(&s(path)) && err.contains("is a"),
                "{what}: {err}"
            );
            assert_eq!(node(path), *kind, "{what}: the node is unchanged");
        }
    }
    assert!(leftovers(&dir).is_empty(), "{:?}", leftovers(&dir));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn one_path_named_for_two_outputs_is_refused() {
    let dir = scratch("twice");
    let p = dir.join("wheel");
    let spelled_again = dir.join(".").join("wheel");
    for (a, b) in [(&p, &p), (&p, &spelled_again)] {
        let out = bounded(kinshape(&[
            "export",
            "results/ks_equation/board_front.json",
            "--dxf",
            &s(a),
            "--svg",
            &s(b),
        ]));
        assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
        let err = stderr(&out);
        assert!(
            err.contains("two outputs") && err.contains("dxf") && err.contains("svg"),
            "{err}"
        );
        assert_eq!(node(&p), "missing", "nothing was written");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_lock_is_told_apart_from_a_stale_one_by_its_process_start_time() {
    let base = scratch("locks");
    let dir = base.join("run");
    let lock = base.join(".run.kinshape-lock");
    let simulate = || {
        bounded(kinshape(&[
            "simulate",
            "problems/paper_ks1.json",
            "-o",
            &s(&dir),
            "--force",
        ]))
    };
    // Held by a live process (this test, with its true start time).
    let me = std::process::id();
    std::fs::write(&lock, format!("{me} {}", my_start_time())).unwrap();
    let out = simulate();
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("another kinshape run"),
        "{}",
        stderr(&out)
    );
    assert!(!dir.exists());
    // The same id with another start time: the id was reused, the lock is stale.
    // So are a dead process's lock, a garbled one and an old empty one.
    let dead = dead_pid();
    let old = std::time::SystemTime::now() - Duration::from_secs(60);
    for content in [
        format!("{me} 1"),
        format!("{dead} 1"),
        "garbage".into(),
        String::new(),
    ] {
        std::fs::write(&lock, &content).unwrap();
        let f = std::fs::File::options().write(true).open(&lock).unwrap();
        f.set_modified(old).unwrap();
        drop(f);
        let out = simulate();
        assert!(out.status.success(), "lock {content:?}: {}", stderr(&out));
        assert!(!lock.exists(), "lock {content:?}");
    }
    let _ = std::fs::remove_dir_all(&base);
}

#[test]
fn a_dead_runs_staging_folder_and_temporaries_are_removed_by_the_next_run() {
    let base = scratch("deadrun");
    let dead = dead_pid();
    let live = format!("{}-{}", std::process::id(), my_start_time());
    // A run killed while staging base/run: its lock and staging folder remain.
    let staging = base.join(format!(".run.kinshape-staging-{dead}-1-0123456789abcdef"));
    std::fs::create_dir_all(&staging).unwrap();
    std::fs::write(staging.join("summary.json"), "{").unwrap();
    std::fs::write(base.join(".run.kinshape-lock"), format!("{dead} 1")).unwrap();
    // A live run's staging folder for the same destination is left alone.
    let alive = base.join(format!(".run.kinshape-staging-{live}-fedcba9876543210"));
    std::fs::create_dir_all(&alive).unwrap();
    // Loose files: a dead run's temporary beside shape.json, and a live one's.
    let dead_tmp = base.join(format!(
        ".shape.json.kinshape-{dead}-1-0123456789abcdef.tmp"
    ));
    let live_tmp = base.join(format!(".shape.json.kinshape-{live}-0123456789abcdef.tmp"));
    std::fs::write(&dead_tmp, "half").unwrap();
    std::fs::write(&live_tmp, "half").unwrap();
    let out = bounded(kinshape(&[
        "simulate",
        "problems/paper_ks1.json",
        "-o",
        &s(&base.join("run")),
    ]));
    assert!(out.status.success(), "{}", stderr(&out));
    let out = bounded(kinshape(&["shape", "-o", &s(&base.join("shape.json"))]));
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(
        !staging.exists() && !dead_tmp.exists(),
        "{:?}",
        leftovers(&base)
    );
    assert!(
        alive.exists() && live_tmp.exists(),
        "a live run's files stay"
    );
    let mut left = leftovers(&base);
    left.sort();
    assert_eq!(left.len(), 2, "{left:?}");
    let _ = std::fs::remove_dir_all(&base);
}

#[test]
fn force_into_a_folder_never_follows_a_link_inside_it() {
    let base = scratch("inner");
    let user = base.join("user");
    std::fs::create_dir_all(&user).unwrap();
    std::fs::write(user.join("mine.csv"), "precious").unwrap();
    let user_file = base.join("summary.txt");
    std::fs::write(&user_file, "precious").unwrap();
    // A cohort folder whose recordings/ is a link to the user's folder.
    let cohort = base.join("cohort");
    std::fs::create_dir_all(&cohort).unwrap();
    std::os::unix::fs::symlink(&user, cohort.join("recordings")).unwrap();
    let out = bounded(kinshape(&[
        "example-data",
        "--cohort",
        "2",
        "-o",
        &s(&cohort),
        "--force",
    ]));
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(stderr(&out).contains("recordings"), "{}", stderr(&out));
    // A results folder whose summary.json is a link to the user's file.
    let run = base.join("run");
    std::fs::create_dir_all(&run).unwrap();
    std::os::unix::fs::symlink(&user_file, run.join("summary.json")).unwrap();
    let out = bounded(kinshape(&[
        "simulate",
        "problems/paper_ks1.json",
        "-o",
        &s(&run),
        "--force",
    ]));
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(stderr(&out).contains("summary.json"), "{}", stderr(&out));
    let names: Vec<_> = std::fs::read_dir(&user).unwrap().collect();
    assert_eq!(names.len(), 1, "the user's folder is untouched");
    assert_eq!(
        std::fs::read_to_string(user.join("mine.csv")).unwrap(),
        "precious"
    );
    assert_eq!(std::fs::read_to_string(&user_file).unwrap(), "precious");
    assert_eq!(
        node(&run.join("trajectory.csv")),
        "missing",
        "nothing was written"
    );
    assert!(leftovers(&run).is_empty() && leftovers(&cohort).is_empty());
    let _ = std::fs::remove_dir_all(&base);
}

#[test]
fn a_batch_row_folder_that_is_a_link_is_not_followed_by_force() {
    let base = scratch("batchlink");
    let cohort = base.join("cohort");
    let made = bounded(kinshape(&[
        "example-data",
        "--cohort",
        "1",
        "-o",
        &s(&cohort),
    ]));
    assert!(made.status.success(), "{}", stderr(&made));
    // One row only (p001-left), to keep the test fast.
    let manifest = cohort.join("manifest.csv");
    let text = std::fs::read_to_string(&manifest).unwrap();
    let first_row: Vec<&str> = text.lines().take(2).collect();
    std::fs::write(&manifest, first_row.join("\n") + "\n").unwrap();
    let row = first_row[1]
        .split(',')
        .take(2)
        .collect::<Vec<_>>()
        .join("-");
    // A batch folder whose row folder is a link to the user's folder.
    let out = base.join("out");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join(".kinshape-batch"), "").unwrap();
    let user = base.join("user");
    std::fs::create_dir_all(&user).unwrap();
    std::fs::write(user.join("shape.json"), "my own shape").unwrap();
    std::os::unix::fs::symlink(&user, out.join(&row)).unwrap();
    let run = bounded(kinshape(&[
        "batch",
        &s(&manifest),
        "--template",
        "problems/gems_cohort.json",
        "-o",
        &s(&out),
        "--force",
    ]));
    assert!(!run.status.success(), "the linked row cannot be written");
    let table = std::fs::read_to_string(out.join("cohort.csv")).unwrap_or_default();
    assert!(
        table.contains("symbolic link") || stderr(&run).contains("symbolic link"),
        "{table} {}",
        stderr(&run)
    );
    let names: Vec<_> = std::fs::read_dir(&user).unwrap().collect();
    assert_eq!(names.len(), 1, "the user's folder is untouched");
    assert_eq!(
        std::fs::read_to_string(user.join("shape.json")).unwrap(),
        "my own shape"
    );
    assert_eq!(node(&out.join(&row)), "link");
    let _ = std::fs::remove_dir_all(&base);
}

#[test]
fn sigterm_while_a_folder_is_staged_leaves_nothing_behind() {
    let base = scratch("staging-signal");
    // 300 people: 601 files staged, so signals land while files are written.
    for (k, wait_ms) in [60u64, 120, 180, 240, 300, 360, 420, 480]
        .into_iter()
        .enumerate()
    {
        let dir = base.join(format!("cohort{k}"));
        let mut child = kinshape(&["example-data", "--cohort", "300", "-o", &s(&dir)])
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
            let n = std::fs::read_dir(dir.join("recordings")).unwrap().count();
            assert_eq!(n, 600, "a finished run's folder is whole");
        } else {
            assert_eq!(status.code(), Some(130));
            assert!(!dir.exists(), "an interrupted run leaves no folder");
        }
    }
    let _ = std::fs::remove_dir_all(&base);
}
