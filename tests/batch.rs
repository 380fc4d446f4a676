//! `kinshape batch` end to end on a small synthetic cohort: every row
//! designed, resume, a failing row, sharding + merge, per-step designs, and
//! bad manifests refused with the row and column named.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).to_path_buf()
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("kinshape-batch-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn kinshape(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_kinshape"))
        .args(args)
        .current_dir(root())
        .output()
        .unwrap()
}

fn s(p: &Path) -> String {
    p.to_string_lossy().to_string()
}

/// A synthetic cohort of `n` people in `dir/cohort`.
fn cohort(dir: &Path, n: usize) -> PathBuf {
    let c = dir.join("cohort");
    let out = kinshape(&["example-data", "--cohort", &n.to_string(), "-o", &s(&c)]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    c.join("manifest.csv")
}

fn batch(manifest: &Path, out: &Path, extra: &[&str]) -> Output {
    let mut args = vec![
        "batch".to_string(),
        s(manifest),
        "--template".into(),
        "problems/gems_cohort.json".into(),
        "-o".into(),
        s(out),
    ];
    args.extend(extra.iter().map(|a| a.to_string()));
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    kinshape(&refs)
}

/// cohort.csv's rows as column → cell maps (the library's own CSV splitter).
fn rows_of(dir: &Path) -> Vec<std::collections::HashMap<String, String>> {
    let text = std::fs::read_to_string(dir.join("cohort.csv")).unwrap();
    let mut lines = text.lines();
    let header = kinshape::report::cohort::split_csv(lines.next().unwrap());
    lines
        .map(|l| {
            header
                .iter()
                .cloned()
                .zip(kinshape::report::cohort::split_csv(l))
                .collect()
        })
        .collect()
}

/// cohort.csv's rows as (name, status, rms cell), without times.
fn table(dir: &Path) -> Vec<(String, String, String)> {
    rows_of(dir)
        .into_iter()
        .map(|c| (c["name"].clone(), c["status"].clone(), c["rms"].clone()))
        .collect()
}

#[test]
fn a_cohort_is_designed_resumed_and_a_changed_row_redone() {
    let dir = scratch("resume");
    let manifest = cohort(&dir, 2);
    let out = dir.join("out");
    let first = batch(&manifest, &out, &[]);
    assert_eq!(
        first.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&first.stderr)
    );
    let rows = table(&out);
    assert_eq!(rows.len(), 4);
    for (name, status, rms) in &rows {
        assert_eq!(status, "designed", "{name}");
        assert!(rms.parse::<f64>().unwrap() < 0.5, "{name}: RMS {rms} mm");
        for f in [
            "shape.json",
            "report.html",
            "wheel.dxf",
            "wheel.svg",
            "thumb.svg",
            "summary.json",
        ] {
            assert!(out.join(name).join(f).is_file(), "{name}/{f}");
        }
    }
    let index = std::fs::read_to_string(out.join("index.html")).unwrap();
    assert_eq!(index.matches("thumb.svg").count(), 4);
    // The cohort view: a sortable table with body mass, side and speed;
    // each person's left and right overlaid with their asymmetry; the plot.
    for needle in [
        "class=\"sortable\"",
        "<script>",
        "body mass (kg)",
        "speed (m/s)",
        "paretic",
    ] {
        assert!(index.contains(needle), "{needle}");
    }
    assert_eq!(index.matches("asymmetry ").count(), 2, "two people");
    assert!(index.contains("id=\"cohort-plot\""));
    let plot = std::fs::read_to_string(out.join("cohort.svg")).unwrap();
    assert_eq!(plot.matches("class=\"left\"").count(), 2);
    assert_eq!(plot.matches("class=\"right\"").count(), 2);
    let first = rows_of(&out);
    for r in &first {
        assert_eq!(r["rms_unit"], "mm");
        assert!(
            r["designed_at"].ends_with('Z') && r["body_mass_kg"].parse::<f64>().is_ok(),
            "{r:?}"
        );
    }
    // Unchanged inputs: nothing is redone, and when each was designed is kept.
    let again = batch(&manifest, &out, &[]);
    assert!(again.status.success());
    assert!(
        table(&out).iter().all(|(_, st, _)| st == "unchanged"),
        "{:?}",
        table(&out)
    );
    let kept: Vec<String> = rows_of(&out)
        .iter()
        .map(|r| r["designed_at"].clone())
        .collect();
    let made: Vec<String> = first.iter().map(|r| r["designed_at"].clone()).collect();
    assert_eq!(kept, made);
    // One recording changes: only its row is designed again; --force redoes all.
    let rec = dir.join("cohort/recordings/p001-left.csv");
    let text = std::fs::read_to_string(&rec).unwrap();
    std::fs::write(&rec, text.replacen(",0.0\n", ",1.0\n", 1)).unwrap();
    batch(&manifest, &out, &[]);
    let statuses: Vec<String> = table(&out).into_iter().map(|r| r.1).collect();
    assert_eq!(
        statuses,
        ["designed", "unchanged", "unchanged", "unchanged"]
    );
    batch(&manifest, &out, &["--force"]);
    assert!(table(&out).iter().all(|(_, st, _)| st == "designed"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_failing_row_is_recorded_and_the_others_go_on() {
    let dir = scratch("failing");
    let manifest = cohort(&dir, 2);
    // No steps at all in one recording; not a CSV in another.
    std::fs::write(
        dir.join("cohort/recordings/p001-right.csv"),
        "t,fv\n0,0\n1,0\n2,0\n",
    )
    .unwrap();
    std::fs::write(
        dir.join("cohort/recordings/p002-left.csv"),
        "not a csv at all",
    )
    .unwrap();
    let out = dir.join("out");
    let run = batch(&manifest, &out, &[]);
    assert_eq!(run.status.code(), Some(3), "exit 3: some rows failed");
    let rows = table(&out);
    assert_eq!(
        rows.iter().filter(|r| r.1 == "failed").count(),
        2,
        "{rows:?}"
    );
    assert!(!out.join("p001-right").exists() && !out.join("p002-left").exists());
    let csv = std::fs::read_to_string(out.join("cohort.csv")).unwrap();
    assert!(
        csv.contains("line 3 column recording") && csv.contains("no stance phase"),
        "{csv}"
    );
    assert!(csv.contains("line 4 column recording"), "{csv}");
    assert!(out.join("p001-left/report.html").is_file());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn three_shards_merged_equal_the_unsharded_run() {
    let dir = scratch("shards");
    let manifest = cohort(&dir, 2);
    let whole = dir.join("whole");
    assert!(batch(&manifest, &whole, &[]).status.success());
    let mut shards = Vec::new();
    for k in 0..3 {
        let d = dir.join(format!("s{k}"));
        let r = batch(&manifest, &d, &["--shard", &format!("{k}/3")]);
        assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
        shards.push(s(&d));
    }
    let merged = dir.join("merged");
    let mut args = vec!["batch", "merge"];
    args.extend(shards.iter().map(String::as_str));
    let m = s(&merged);
    args.extend(["-o", &m]);
    let r = kinshape(&args);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    assert_eq!(table(&merged), table(&whole));
    let index = std::fs::read_to_string(merged.join("index.html")).unwrap();
    assert!(
        index.contains("../s1/"),
        "links point into the shard folders"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn per_step_designs_one_wheel_per_stance() {
    let dir = scratch("steps");
    let manifest = cohort(&dir, 1);
    let out = dir.join("out");
    assert!(batch(&manifest, &out, &["--per-step"]).status.success());
    let rows = table(&out);
    assert_eq!(rows.len(), 8, "4 steps on each side: {rows:?}");
    assert!(rows.iter().any(|r| r.0 == "p001-right-step4"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_manifests_and_templates_are_refused_naming_the_line_and_column() {
    let dir = scratch("bad");
    let manifest = cohort(&dir, 1);
    let good = std::fs::read_to_string(&manifest).unwrap();
    let cases: Vec<(&str, String, &str)> = vec![
        (
            "missing column",
            good.replace("recording", "file"),
            "recording: missing column",
        ),
        (
            "duplicate",
            format!("{good}{}", good.lines().nth(1).unwrap()),
            "line 4 column id",
        ),
        (
            "unsafe id",
            good.replacen("p001", "../x", 1),
            "line 2 column id",
        ),
    ];
    for (name, text, needle) in cases {
        let m = dir.join("cohort/bad.csv");
        std::fs::write(&m, text).unwrap();
        let out = dir.join(format!("out-{}", name.replace(' ', "-")));
        let r = batch(&m, &out, &[]);
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{name}: {err}");
        assert!(
            err.contains(needle) && err.trim().lines().count() == 1,
            "{name}: {err}"
        );
        assert!(!out.exists(), "{name}: nothing written");
    }
    // An unknown placeholder in the template.
    let template = dir.join("t.json");
    std::fs::write(
        &template,
        std::fs::read_to_string(root().join("problems/gems_cohort.json"))
            .unwrap()
            .replace("{{speed_m_s}}", "{{speed}}"),
    )
    .unwrap();
    let r = kinshape(&[
        "batch",
        &s(&manifest),
        "--template",
        &s(&template),
        "-o",
        &s(&dir.join("o")),
    ]);
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(2), "{err}");
    assert!(
        err.contains("{{speed}}") && err.contains("unknown placeholder"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// A manifest of `rows` rows (ids r0, r1, …), all on one recording, then `tail` comment-free junk lines.
fn big_manifest(cohort_manifest: &Path, rows: usize, tail: usize) -> PathBuf {
    let recording = "recordings/p001-left.csv";
    let mut text = String::from("id,side,recording\n");
    for i in 0..rows {
        text.push_str(&format!("r{i},left,{recording}\n"));
    }
    for _ in 0..tail {
        text.push_str("x,y,z\n");
    }
    let path = cohort_manifest.with_file_name(format!("big-{rows}.csv"));
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn a_manifest_at_the_row_cap_is_validated_and_one_over_it_refused_unread() {
    let dir = scratch("cap");
    let cap = kinshape::batch::MAX_ROWS;
    let small = cohort(&dir, 1);
    let at_cap = kinshape::batch::read_manifest(&big_manifest(&small, cap, 0)).unwrap();
    assert_eq!(at_cap.rows.len(), cap);
    // One row over, followed by a million more lines: refused at the first line past the cap.
    let over = big_manifest(&small, cap + 1, 1_000_000);
    let err = kinshape::batch::read_manifest(&over)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains(&format!("line {}", cap + 2)) && err.contains("more than"),
        "{err}"
    );
    // Duplicates are found by folder name, ignoring case, naming both lines.
    let m = dir.join("cohort/dup.csv");
    std::fs::write(
        &m,
        "id,side,recording\nP1,left,recordings/p001-left.csv\np1,LEFT,recordings/p001-left.csv\n",
    )
    .unwrap();
    let err = kinshape::batch::read_manifest(&m).unwrap_err().to_string();
    assert!(
        err.contains("line 3 column id") && err.contains("line 2"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// A walk of `steps` half-sine stances (0.6 s, peak 800 N, one every 1 s) at 1 kHz.
fn long_walk(steps: usize) -> String {
    let mut text = String::from("t,fv\n");
    let total = steps as f64 + 1.0;
    for i in 0..=(total * 1000.0) as usize {
        let t = i as f64 / 1000.0;
        let phase = t - 0.5 - (t - 0.5).floor();
        let on = t >= 0.5 && t < 0.5 + steps as f64 && phase <= 0.6;
        let f = if on {
            800.0 * (std::f64::consts::PI * phase / 0.6).sin()
        } else {
            0.0
        };
        text.push_str(&format!("{t:.3},{f:.3}\n"));
    }
    text
}

#[test]
fn a_long_recording_is_read_once_and_designs_over_at_most_the_stance_cap() {
    let dir = scratch("long");
    let manifest = cohort(&dir, 1);
    let walk = long_walk(400);
    assert!(walk.len() > 5_000_000, "{} bytes", walk.len());
    std::fs::write(dir.join("cohort/recordings/p001-left.csv"), walk).unwrap();
    let m = kinshape::batch::read_manifest(&manifest).unwrap();
    let template = std::fs::read_to_string(root().join("problems/gems_cohort.json")).unwrap();
    let settings = kinshape::gait::StanceSettings::default();
    let jobs = kinshape::batch::jobs(
        &m.rows[0],
        &m,
        &template,
        &root().join("problems"),
        &settings,
        false,
    )
    .unwrap();
    assert_eq!(jobs.len(), 1);
    let cap = kinshape::batch::MAX_STANCES;
    assert_eq!(jobs[0].stances.len(), cap);
    assert!(
        jobs[0]
            .described
            .contains(&format!("beyond the first {cap} stances")),
        "{}",
        jobs[0].described
    );
    // Its problem builds with one load case per kept stance, each holding
    // only its own samples (about 0.6 s at 1 kHz, not the 401 s recording).
    let spec: kinshape::problem::ProblemSpec =
        kinshape::io::parse_json(&jobs[0].problem_json, "row").unwrap();
    let (problem, design) =
        kinshape::problem::Problem::with_design(spec, &root().join("problems"), "row").unwrap();
    let prepared = kinshape::design::prepare(&problem, design, "row").unwrap();
    assert_eq!(prepared.design.scenarios.len(), cap);
    for s in &prepared.design.scenarios {
        let kinshape::load::Load::Series { t, .. } = &s.setup.fv else {
            panic!("a series load")
        };
        assert!(t.len() < 1000, "{} samples", t.len());
    }
    let per_step = kinshape::batch::jobs(
        &m.rows[0],
        &m,
        &template,
        &root().join("problems"),
        &settings,
        true,
    )
    .unwrap();
    assert_eq!(per_step.len(), cap);
    let _ = std::fs::remove_dir_all(&dir);
}

/// Run a batch with `template` text (written to dir/t.json) on `manifest`.
fn batch_with(dir: &Path, manifest: &Path, template: &str, out: &Path) -> Output {
    let t = dir.join("t.json");
    std::fs::write(&t, template).unwrap();
    kinshape(&["batch", &s(manifest), "--template", &s(&t), "-o", &s(out)])
}

#[test]
fn a_bad_template_is_refused_once_before_any_row_naming_the_template() {
    let dir = scratch("template");
    let manifest = cohort(&dir, 1);
    let good = std::fs::read_to_string(root().join("problems/gems_cohort.json")).unwrap();
    let cases: Vec<(&str, String, &str)> = vec![
        ("not JSON", good.replacen('{', "", 1), "t.json"),
        (
            "unknown field",
            good.replacen("\"model\"", "\"modle\": 1, \"model\"", 1),
            "modle",
        ),
        (
            "spaced placeholder",
            good.replace("{{stance_s}}", "{{ stance_s }}"),
            "{{ stance_s }}",
        ),
        (
            "unclosed placeholder",
            good.replace("{{stance_s}}", "{{stance_s"),
            "never closed",
        ),
    ];
    for (name, text, needle) in cases {
        let out = dir.join(format!("o-{}", name.replace(' ', "-")));
        let r = batch_with(&dir, &manifest, &text, &out);
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{name}: {err}");
        assert!(
            err.contains("t.json") && err.contains(needle) && err.trim().lines().count() == 1,
            "{name}: {err}"
        );
        assert!(!out.exists(), "{name}: nothing run or written");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn ids_and_columns_that_would_collide_or_overflow_are_refused() {
    let dir = scratch("ids");
    let manifest = cohort(&dir, 1);
    let good = std::fs::read_to_string(&manifest).unwrap();
    let long = "p".repeat(200);
    let cases: Vec<(&str, String, &str)> = vec![
        (
            "hidden name",
            good.replacen("p001,left", ".kinshape,batch", 1),
            "line 2 column id",
        ),
        (
            "over-long folder name",
            good.replacen("p001", &long, 1),
            "bytes",
        ),
        (
            "per-step suffix",
            good.replacen("p001,left", "p001,left-step1", 1),
            "per-step",
        ),
        (
            "duplicate column",
            good.replacen("ramp_s", "speed_m_s", 1),
            "appears twice",
        ),
        (
            "shadowing column",
            good.replacen("ramp_s", "stance_s", 1),
            "shadows",
        ),
    ];
    for (name, text, needle) in cases {
        let m = dir.join("cohort/bad.csv");
        std::fs::write(&m, text).unwrap();
        let out = dir.join(format!("o-{}", name.replace(' ', "-")));
        let r = batch(&m, &out, &[]);
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{name}: {err}");
        assert!(err.contains(needle), "{name}: {err}");
        assert!(!out.exists(), "{name}: nothing written");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn every_load_a_design_meets_is_validated_with_its_field_path() {
    let dir = scratch("loads");
    // A design's scenario: a load over the force cap in the second case.
    let mut p: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(root().join("problems/gems_wheel.json")).unwrap(),
    )
    .unwrap();
    p["design"]["scenarios"][1]["fv"] = serde_json::json!("1e9 + 0*t");
    let file = root()
        .join("problems")
        .join(format!("bad-scenario-{}.json", std::process::id()));
    std::fs::write(&file, p.to_string()).unwrap();
    let out = dir.join("o");
    let r = kinshape(&["design", &s(&file), "-o", &s(&out)]);
    let _ = std::fs::remove_file(&file);
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(2), "{err}");
    assert!(
        err.contains("design.scenarios[1].fv") && err.contains("1e7"),
        "{err}"
    );
    // A batch: a spike in the second stance fails the row, naming the case and the stance.
    let manifest = cohort(&dir, 1);
    let rec = dir.join("cohort/recordings/p001-left.csv");
    let text = std::fs::read_to_string(&rec).unwrap();
    let m = kinshape::batch::read_manifest(&manifest).unwrap();
    let template = std::fs::read_to_string(root().join("problems/gems_cohort.json")).unwrap();
    let jobs = kinshape::batch::jobs(
        &m.rows[0],
        &m,
        &template,
        &root().join("problems"),
        &kinshape::gait::StanceSettings::default(),
        false,
    )
    .unwrap();
    let second = jobs[0].stances[1];
    let mid = 0.5 * (second.start_s + second.end_s);
    let spiked: String = text
        .lines()
        .map(|l| match l.split_once(',') {
            Some((t, _)) if t.parse::<f64>().is_ok_and(|t| (t - mid).abs() < 0.006) => {
                format!("{t},1e9")
            }
            _ => l.to_string(),
        })
        .collect::<Vec<_>>()
        .join("\n");
    std::fs::write(&rec, spiked).unwrap();
    let one = dir.join("cohort/one.csv");
    let all = std::fs::read_to_string(&manifest).unwrap();
    std::fs::write(&one, all.lines().take(2).collect::<Vec<_>>().join("\n")).unwrap();
    let out = dir.join("b");
    let r = batch(&one, &out, &[]);
    assert_eq!(
        r.status.code(),
        Some(3),
        "{}",
        String::from_utf8_lossy(&r.stderr)
    );
    let row = &rows_of(&out)[0];
    assert!(
        row["error"].contains("design.scenarios[1].fv")
            && row["error"].contains("manifest line 2")
            && row["error"].contains(&format!("{:.2}", second.start_s)),
        "{}",
        row["error"]
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn merge_checks_what_it_reads_and_writes_cells_no_spreadsheet_evaluates() {
    let dir = scratch("merge");
    let manifest = cohort(&dir, 1);
    // An id a spreadsheet would read as a formula, and one missing recording (a row failure).
    let text = std::fs::read_to_string(&manifest).unwrap();
    let text = text.replacen("p001,left", "-1,left", 1).replacen(
        "recordings/p001-right.csv",
        "recordings/nobody.csv",
        1,
    );
    std::fs::write(&manifest, text).unwrap();
    let (s0, s1) = (dir.join("s0"), dir.join("s1"));
    let r = batch(&manifest, &s0, &["--shard", "0/2"]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let r = batch(&manifest, &s1, &["--shard", "1/2"]);
    assert_eq!(
        r.status.code(),
        Some(3),
        "a missing recording fails its row only"
    );
    let row = &rows_of(&s1)[0];
    assert!(
        row["status"] == "failed" && row["error"].contains("line 3 column recording"),
        "{row:?}"
    );
    assert_eq!(row["rms"], "", "a failed row's numbers are empty");
    let csv = std::fs::read_to_string(s0.join("cohort.csv")).unwrap();
    assert!(
        csv.lines().nth(1).unwrap().starts_with("2,'-1-left,"),
        "{csv}"
    );
    let merge = |out: &Path| kinshape(&["batch", "merge", &s(&s0), &s(&s1), "-o", &s(out)]);
    let good = dir.join("merged");
    let r = merge(&good);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let index = std::fs::read_to_string(good.join("index.html")).unwrap();
    assert!(
        index.contains("href=\"../s0/-1-left/report.html\""),
        "{index}"
    );
    assert!(
        !index.contains("href=\"/") && !index.contains("src=\"/"),
        "links are relative, not absolute: {index}"
    );
    // A crafted shard: a link scheme, a traversal, a formula in an error cell.
    let table = s1.join("cohort.csv");
    let original = std::fs::read_to_string(&table).unwrap();
    for (name, bad) in [
        ("javascript", "javascript:alert(1)"),
        ("traversal", "../../../x"),
    ] {
        std::fs::write(&table, original.replacen("p001-right", bad, 1)).unwrap();
        let r = merge(&dir.join(format!("m-{name}")));
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{name}: {err}");
        assert!(err.contains("column name"), "{name}: {err}");
    }
    let cells: Vec<String> = kinshape::report::cohort::split_csv(original.lines().nth(1).unwrap());
    let header = kinshape::report::cohort::split_csv(original.lines().next().unwrap());
    let error_at = header.iter().position(|c| c == "error").unwrap();
    let mut crafted = cells.clone();
    crafted[error_at] = "=HYPERLINK(\"http://x\")".into();
    let line: Vec<String> = crafted
        .iter()
        .map(|c| kinshape::report::cohort::text_cell(c))
        .collect();
    let raw = line.join(",").replacen("'=", "=", 1);
    std::fs::write(
        &table,
        format!("{}\n{raw}\n", original.lines().next().unwrap()),
    )
    .unwrap();
    let formula = dir.join("m-formula");
    assert!(merge(&formula).status.success());
    let merged = std::fs::read_to_string(formula.join("cohort.csv")).unwrap();
    assert!(
        merged.contains("'=HYPERLINK") && !merged.contains(",=HYPERLINK"),
        "{merged}"
    );
    // A shard of another manifest.
    std::fs::write(&table, &original).unwrap();
    let other = dir.join("cohort/other.csv");
    std::fs::write(&other, std::fs::read_to_string(&manifest).unwrap() + "\n").unwrap();
    let s2 = dir.join("s2");
    batch(&other, &s2, &["--shard", "1/2"]);
    let r = kinshape(&[
        "batch",
        "merge",
        &s(&s0),
        &s(&s2),
        "-o",
        &s(&dir.join("m-other")),
    ]);
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(2), "{err}");
    assert!(err.contains("another manifest"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn resume_checks_the_disk_and_a_held_folder_is_refused() {
    let dir = scratch("disk");
    let manifest = cohort(&dir, 1);
    let out = dir.join("out");
    assert!(batch(&manifest, &out, &[]).status.success());
    // A row whose folder lost a file is designed again; the other is unchanged.
    std::fs::remove_file(out.join("p001-left/shape.json")).unwrap();
    assert!(batch(&manifest, &out, &[]).status.success());
    let statuses: Vec<String> = table(&out).into_iter().map(|r| r.1).collect();
    assert_eq!(statuses, ["designed", "unchanged"]);
    assert!(out.join("p001-left/shape.json").is_file());
    // Another batch holds the folder: refused before anything runs.
    let lock = kinshape::batch::BatchLock::take(&out).unwrap();
    let r = batch(&manifest, &out, &["--force"]);
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(2), "{err}");
    assert!(err.contains("another kinshape batch"), "{err}");
    drop(lock);
    // A file the filled template names is hashed by content.
    let m = kinshape::batch::read_manifest(&manifest).unwrap();
    let template = r#"{"shape": {"file": "start.json"}, "name": "{{id}}", "x": {{scenarios}}}"#;
    std::fs::write(dir.join("start.json"), "one").unwrap();
    let settings = kinshape::gait::StanceSettings::default();
    let hash = || {
        kinshape::batch::jobs(&m.rows[0], &m, template, &dir, &settings, false).unwrap()[0]
            .hash
            .clone()
    };
    let before = hash();
    std::fs::write(dir.join("start.json"), "two").unwrap();
    assert_ne!(hash(), before);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_row_folder_that_is_a_link_is_never_followed() {
    let dir = scratch("link");
    let manifest = cohort(&dir, 1);
    let out = dir.join("out");
    let user = dir.join("user");
    std::fs::create_dir_all(&user).unwrap();
    std::fs::write(user.join("thesis.txt"), "mine").unwrap();
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join(".kinshape-batch"), "").unwrap();
    std::os::unix::fs::symlink(&user, out.join("p001-left")).unwrap();
    let r = batch(&manifest, &out, &["--force"]);
    assert_eq!(
        r.status.code(),
        Some(3),
        "{}",
        String::from_utf8_lossy(&r.stderr)
    );
    let rows = rows_of(&out);
    assert!(rows[0]["error"].contains("symbolic link"), "{:?}", rows[0]);
    assert_eq!(rows[1]["status"], "designed");
    let left: Vec<_> = std::fs::read_dir(&user).unwrap().collect();
    assert_eq!(left.len(), 1, "the user's folder is untouched");
    assert_eq!(
        std::fs::read_to_string(user.join("thesis.txt")).unwrap(),
        "mine"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn every_mass_a_design_prints_is_the_same_number() {
    // The plate mass in summary.json, its max_mass constraint's value,
    // simulation.json and cohort.csv: one number, to 1e-12 kg.
    let dir = scratch("mass");
    let manifest = cohort(&dir, 1);
    let template = std::fs::read_to_string(root().join("problems/gems_cohort.json"))
        .unwrap()
        .replace(
            "\"min_curvature_radius\": 0.003,",
            "\"min_curvature_radius\": 0.003, \"max_mass\": 1.0,",
        );
    assert!(template.contains("max_mass"));
    let out = dir.join("out");
    let run = batch_with(&dir, &manifest, &template, &out);
    assert_eq!(
        run.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let rows = rows_of(&out);
    assert!(!rows.is_empty());
    let json = |name: &str, file: &str| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(out.join(name).join(file)).unwrap()).unwrap()
    };
    for row in &rows {
        let name = &row["name"];
        assert_eq!(row["status"], "designed", "{name}");
        let csv: f64 = row["mass_kg"].parse().unwrap();
        let summary = json(name, "summary.json");
        let reported = summary["plate_mass_kg"].as_f64().unwrap();
        let constraint = summary["constraints"]
            .as_array()
            .unwrap()
            .iter()
            .find(|c| c["name"] == "max_mass")
            .expect("a max_mass row")["value"]
            .as_f64()
            .unwrap();
        let simulated = json(name, "simulation.json")["plate_mass_kg"]
            .as_f64()
            .unwrap();
        assert!(reported > 0.01 && reported < 1.0, "{name}: {reported} kg");
        for (what, m) in [
            ("cohort.csv", csv),
            ("the max_mass constraint", constraint),
            ("simulation.json", simulated),
        ] {
            assert!(
                (m - reported).abs() <= 1e-12,
                "{name}: {what} {m} kg, summary.json {reported} kg"
            );
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_cell_that_must_be_a_number_fails_its_row_naming_the_line_and_column() {
    let dir = scratch("numbers");
    let manifest = cohort(&dir, 1);
    let text = std::fs::read_to_string(&manifest).unwrap();
    let bad = text.replacen(",85,", ",<script>alert(1)</script>,", 1);
    assert_ne!(bad, text, "the cohort's first row has 85 kg");
    std::fs::write(&manifest, bad).unwrap();
    let out = dir.join("out");
    let run = batch(&manifest, &out, &[]);
    assert_eq!(
        run.status.code(),
        Some(3),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let rows = rows_of(&out);
    assert_eq!(rows[0]["status"], "failed");
    let error = &rows[0]["error"];
    assert!(
        error.contains(
            "line 2 column body_mass_kg: expected a number (kg), got '<script>alert(1)</script>'"
        ),
        "{error}"
    );
    assert_eq!(rows[1]["status"], "designed", "{}", rows[1]["error"]);
    // A column the template uses as a number (outside any string) is checked too.
    let template = dir.join("template.json");
    let own = std::fs::read_to_string(root().join("problems/gems_cohort.json"))
        .unwrap()
        .replace("\"mass\": 1.2", "\"mass\": {{ramp_s}}");
    std::fs::write(&template, own).unwrap();
    // The second row only: the template is checked with the first row's cells.
    let text = std::fs::read_to_string(&manifest).unwrap();
    let (head, last) = text.trim_end().rsplit_once('\n').unwrap();
    let text = format!("{head}\n{}\n", last.replace(",0.08,", ",soon,"));
    std::fs::write(&manifest, text).unwrap();
    let run = kinshape(&[
        "batch",
        &s(&manifest),
        "--template",
        &s(&template),
        "-o",
        &s(&dir.join("out2")),
    ]);
    assert_eq!(run.status.code(), Some(3));
    let rows = rows_of(&dir.join("out2"));
    assert!(
        rows[1]["error"].contains("line 3 column ramp_s: expected a number, got 'soon'"),
        "{}",
        rows[1]["error"]
    );
    let _ = std::fs::remove_dir_all(&dir);
}
