//! Lab recordings in `kinshape batch`: the synthetic cohort as CSV, C3D and
//! OpenSim .mot files gives one cohort table; malformed C3D and .mot files
//! fail their rows (file, parameter or column, what was expected), write
//! nothing, and the batch goes on.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use kinshape::recording::c3d_write::{c3d_bytes, level_plate, C3dSpec, Channel, Event};
use kinshape::recording::{EventKind, Side};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).to_path_buf()
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("kinshape-rec-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Run the binary, killed (and the test failed) after two minutes: no input may hang it.
fn kinshape(args: &[&str]) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_kinshape"))
        .args(args)
        .current_dir(root())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let clock = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if clock.elapsed() > Duration::from_secs(120) {
            let _ = child.kill();
            panic!("kinshape {args:?} still running after 120 s");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    child.wait_with_output().unwrap()
}

fn s(p: &Path) -> String {
    p.to_string_lossy().to_string()
}

fn batch(manifest: &Path, out: &Path) -> Output {
    kinshape(&[
        "batch",
        &s(manifest),
        "--template",
        "problems/gems_cohort.json",
        "-o",
        &s(out),
    ])
}

/// cohort.csv's rows as column → cell maps.
fn rows_of(dir: &Path) -> Vec<HashMap<String, String>> {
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

#[test]
fn csv_c3d_and_mot_recordings_of_one_cohort_give_the_same_table() {
    let dir = scratch("formats");
    let mut tables = Vec::new();
    for format in ["csv", "c3d", "mot"] {
        let data = dir.join(format);
        let out = kinshape(&[
            "example-data",
            "--cohort",
            "2",
            "--format",
            format,
            "-o",
            &s(&data),
        ]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let run = batch(
            &data.join("manifest.csv"),
            &dir.join(format!("out-{format}")),
        );
        assert_eq!(
            run.status.code(),
            Some(0),
            "{format}: {}",
            String::from_utf8_lossy(&run.stderr)
        );
        tables.push((format, rows_of(&dir.join(format!("out-{format}")))));
    }
    let (_, csv) = &tables[0];
    assert_eq!(csv.len(), 4);
    for (format, rows) in &tables[1..] {
        assert_eq!(rows.len(), csv.len(), "{format}");
        for (a, b) in csv.iter().zip(rows) {
            for (column, x) in a {
                if matches!(column.as_str(), "seconds" | "designed_at") {
                    continue;
                }
                let y = &b[column];
                match (x.parse::<f64>(), y.parse::<f64>()) {
                    // f32 samples in a C3D file: the recording's 0.1 N resolution is kept.
                    (Ok(u), Ok(v)) => assert!(
                        (u - v).abs() <= 1e-6 * u.abs().max(1.0),
                        "{format} {}: {column} {x} vs {y}",
                        a["name"]
                    ),
                    _ => assert_eq!(x, y, "{format} {}: {column}", a["name"]),
                }
            }
        }
    }
    // The C3D rows took their sides from the file's events, each stance on its foot's plate.
    let note = std::fs::read_to_string(dir.join("out-c3d/p001-right/row.json")).unwrap();
    let row: serde_json::Value = serde_json::from_str(&note).unwrap();
    assert_eq!(row["recording"]["sides_from"], "gait events");
    assert_eq!(
        row["recording"]["signals"],
        serde_json::json!(["plate 2", "plate 2", "plate 2", "plate 2"])
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// A two-plate walk, the left foot on plate 1 and the right on plate 2, with events.
fn walk_spec() -> C3dSpec {
    let n = 400;
    let step = |k: usize, at: usize| {
        let x = k as f64 - at as f64;
        if (0.0..60.0).contains(&x) {
            800.0 * (std::f64::consts::PI * x / 60.0).sin()
        } else {
            0.0
        }
    };
    let mut channels = Vec::new();
    for p in 0..2 {
        for (j, name) in ["Fx", "Fy", "Fz", "Mx", "My", "Mz"].iter().enumerate() {
            channels.push(Channel {
                label: format!("{name}{}", p + 1),
                unit: if j < 3 { "N" } else { "Nmm" }.into(),
                scale: 0.5,
                offset: 0,
                values: (0..n)
                    .map(|k| {
                        if j == 2 {
                            step(k, 30 + 55 * p) + step(k, 140 + 55 * p)
                        } else {
                            0.0
                        }
                    })
                    .collect(),
            });
        }
    }
    let mut events = Vec::new();
    for (p, side) in [Side::Left, Side::Right].into_iter().enumerate() {
        for at in [30 + 55 * p, 140 + 55 * p] {
            events.push(Event {
                time_s: at as f64 / 100.0,
                side: Some(side),
                kind: EventKind::FootStrike,
            });
            events.push(Event {
                time_s: (at + 60) as f64 / 100.0,
                side: Some(side),
                kind: EventKind::FootOff,
            });
        }
    }
    C3dSpec {
        frame_rate: 100.0,
        per_frame: 1,
        gen_scale: 1.0,
        channels,
        plates: vec![
            level_plate([1, 2, 3, 4, 5, 6], (0.0, 500.0), (0.0, 1600.0)),
            level_plate([7, 8, 9, 10, 11, 12], (500.0, 1000.0), (0.0, 1600.0)),
        ],
        events,
    }
}

/// A copy of a good file's bytes with one parameter record renamed
/// (`len group NAME` → `len group OTHER`), so the parameter is missing.
fn renamed(bytes: &[u8], from: &[u8], to: &[u8]) -> Vec<u8> {
    let mut b = bytes.to_vec();
    let at = b.windows(from.len()).position(|w| w == from).unwrap();
    b[at..at + to.len()].copy_from_slice(to);
    b
}

fn mot(columns: &[&str], rows: &[Vec<&str>], n_rows: usize) -> String {
    let mut text = format!(
        "walk\nversion=1\nnRows={n_rows}\nnColumns={}\ninDegrees=no\nendheader\ntime\t{}\n",
        columns.len() + 1,
        columns.join("\t")
    );
    for r in rows {
        text += &r.join("\t");
        text.push('\n');
    }
    text
}

/// A malformed file: its name, bytes, the row's side and plate cell, and
/// the words its row's error must hold.
type Case<'a> = (&'a str, Vec<u8>, &'a str, &'a str, Vec<&'a str>);

/// The walk's C3D file as `change` leaves its spec.
fn walk_with(change: impl Fn(&mut C3dSpec)) -> Vec<u8> {
    let mut spec = walk_spec();
    change(&mut spec);
    c3d_bytes(&spec)
}

/// Malformed C3D files, made from `good` (the walk's file) or the walk's spec.
fn c3d_cases(good: &[u8]) -> Vec<Case<'static>> {
    let mut truncated = good.to_vec();
    truncated.truncate(truncated.len() - 2048);
    // (file, bytes, side, plate cell, what the error must name)
    vec![
        (
            "missing-plate.c3d",
            good.to_vec(),
            "left",
            "3",
            vec!["column plate", "no force plate 3", "expected 1–2"],
        ),
        (
            "no-scale.c3d",
            renamed(good, b"\x05\x02SCALE", b"\x05\x02SCALX"),
            "left",
            "",
            vec![
                "no-scale.c3d",
                "ANALOG:SCALE",
                "channel 3 'Fz1' has no scale",
            ],
        ),
        (
            "truncated.c3d",
            truncated,
            "left",
            "",
            vec![
                "truncated.c3d",
                "data",
                "truncated",
                "expected the whole recording",
            ],
        ),
        (
            "nan.c3d",
            walk_with(|s| s.channels[2].values[50] = f64::NAN),
            "left",
            "",
            vec!["nan.c3d", "channel 3 'Fz1'", "invalid sample"],
        ),
        (
            "unit.c3d",
            walk_with(|s| s.channels[8].unit = "furlong".into()),
            "right",
            "",
            vec!["unit.c3d", "ANALOG:UNITS", "'furlong'", "N, kN or lbf"],
        ),
        (
            "context.c3d",
            walk_with(|s| s.events[2].side = None),
            "left",
            "",
            vec!["context.c3d", "EVENT:CONTEXTS", "expected Left or Right"],
        ),
        (
            "no-plates.c3d",
            walk_with(|s| s.plates.clear()),
            "left",
            "",
            vec!["no-plates.c3d", "FORCE_PLATFORM:USED", "no force plate"],
        ),
        (
            "no-channel.c3d",
            renamed(good, b"\x07\x03CHANNEL", b"\x07\x03CHANNEX"),
            "left",
            "",
            vec!["no-channel.c3d", "FORCE_PLATFORM:CHANNEL", "missing"],
        ),
        (
            "bad-channel.c3d",
            walk_with(|s| s.plates[1].channels[2] = 40),
            "right",
            "",
            vec![
                "bad-channel.c3d",
                "FORCE_PLATFORM:CHANNEL",
                "analog channel 40",
                "expected 1–12",
            ],
        ),
        (
            "not.c3d",
            b"t,fv\n0,1\n".repeat(100),
            "left",
            "",
            vec!["not.c3d", "header", "not a C3D file"],
        ),
    ]
}

/// Malformed OpenSim .mot files.
fn mot_cases() -> Vec<Case<'static>> {
    let ok_rows: Vec<Vec<&str>> = vec![
        vec!["0", "0", "0"],
        vec!["0.01", "0", "0"],
        vec!["0.02", "0", "0"],
    ];
    // (file, bytes, side, plate cell, what the error must name)
    vec![
        (
            "no-end.mot",
            b"walk\nnRows=3\nnColumns=4\ntime\tground_force_vy\n".to_vec(),
            "right",
            "",
            vec!["no-end.mot", "endheader"],
        ),
        (
            "short.mot",
            mot(&["ground_force_vx", "ground_force_vy"], &ok_rows, 5).into_bytes(),
            "right",
            "",
            vec!["short.mot", "nRows", "truncated"],
        ),
        (
            "nan.mot",
            mot(
                &["ground_force_vx", "ground_force_vy"],
                &[vec!["0", "0", "0"], vec!["0.01", "0", "nan"]],
                2,
            )
            .into_bytes(),
            "right",
            "",
            vec!["nan.mot", "column ground_force_vy", "finite number"],
        ),
        (
            "sides.mot",
            mot(&["r_ground_force_vy", "x_ground_force_vy"], &ok_rows, 3).into_bytes(),
            "left",
            "",
            vec![
                "line",
                "column force_column",
                "sides.mot",
                "r_ground_force_vy, x_ground_force_vy",
            ],
        ),
    ]
}

/// Write `good` and every case's file under `dir`/rec and a manifest of
/// them in `dir`: the good row first, then case i as row `bad{i}`.
fn write_cohort(dir: &Path, good: &[u8], cases: &[Case]) {
    let rec = dir.join("rec");
    std::fs::create_dir_all(&rec).unwrap();
    let mut manifest = String::from("id,side,recording,plate,body_mass_kg,speed_m_s,ramp_s\n");
    std::fs::write(rec.join("good.c3d"), good).unwrap();
    manifest += "good,left,rec/good.c3d,,75,0.25,0.08\n";
    for (i, (file, bytes, side, plate, _)) in cases.iter().enumerate() {
        std::fs::write(rec.join(file), bytes).unwrap();
        manifest += &format!("bad{i},{side},rec/{file},{plate},75,0.25,0.08\n");
    }
    std::fs::write(dir.join("manifest.csv"), manifest).unwrap();
}

/// The good row designed; each case's row failed, its error naming its
/// line and the case's words, and no folder written for it.
fn check_rows(out: &Path, cases: &[Case]) {
    let rows = rows_of(out);
    assert_eq!(rows.len(), cases.len() + 1);
    assert_eq!(rows[0]["status"], "designed", "{}", rows[0]["error"]);
    for (row, (file, _, _, _, words)) in rows[1..].iter().zip(cases) {
        assert_eq!(row["status"], "failed", "{file}");
        let error = &row["error"];
        eprintln!("{file}: {error}");
        assert!(
            error.contains(&format!("line {}", row["line"])),
            "{file}: {error}"
        );
        for w in words {
            assert!(error.contains(w), "{file}: '{w}' not in: {error}");
        }
        assert!(
            !out.join(&row["name"]).exists(),
            "{file}: a failing row wrote its folder"
        );
    }
}

#[test]
fn malformed_c3d_and_mot_files_fail_their_rows_and_the_batch_goes_on() {
    let dir = scratch("malformed");
    let good = c3d_bytes(&walk_spec());
    let mut cases = c3d_cases(&good);
    cases.extend(mot_cases());
    write_cohort(&dir, &good, &cases);
    let out = dir.join("out");
    let run = batch(&dir.join("manifest.csv"), &out);
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(3), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    check_rows(&out, &cases);
    let _ = std::fs::remove_dir_all(&dir);
}
