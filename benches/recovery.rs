//! The recovery suite (tests/common/recovery.rs) timed: every case's
//! iterations, RMS against the noise-free truth, and median wall time of a
//! whole design over a few solves, by size and start class; then, for the
//! platform-rig closed cases of [`ANCHOR_CASES`], the CasADi + IPOPT anchor
//! (benches/anchor/) on the same problems in the same run, its time beside
//! kinshape's and the ratio. Without python3, venv or casadi the anchor is
//! skipped with a notice. Run with `cargo bench --bench recovery`.

#[path = "../tests/common/recovery.rs"]
mod recovery;

use std::path::{Path, PathBuf};
use std::process::Command;

use criterion::{criterion_group, criterion_main, Criterion};
use recovery::{anchor_json, cases, recover, Case};
use serde_json::Value;

/// The cases solved by the anchor too: platform rig, closed, noise-free.
const ANCHOR_CASES: [&str; 18] = [
    "ks2 x 16",
    "ks2 x 32",
    "ks2 x 64",
    "ks2 v 16",
    "ks2 theta 16",
    "ks2 omega 16",
    "lobed x 32",
    "ks2 x 16, released at 5.3",
    "ks2 x 16 from a circle",
    "trilobe x 16 from a circle",
    "five-term x 32 (creeps directly)",
    "ks2 a 16",
    "ks2 theta_ddot 16",
    "five-term a 16 (sticks)",
    "five-term theta_ddot 16 (sticks)",
    "ks2 x 32, narrow arc (released at 5.65)",
    "ks2 x 64, narrow arc (released at 5.65)",
    "ks2 x 16 from a mirrored start",
];
/// Solves per case behind the anchor's median time to the target.
const ANCHOR_REPS: usize = 3;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// One case as kinshape solved it.
struct Timed {
    name: &'static str,
    iterations: usize,
    seconds: f64,
    recovered: bool,
}

/// Every case solved and timed, one line each.
fn suite() -> Vec<Timed> {
    println!(
        "{:<34} {:>5} {:>10} {:>12} {:>10}  stop",
        "case", "iters", "wall ms", "RMS truth", "threshold"
    );
    let all = cases();
    let mut out = Vec::new();
    for case in &all {
        let first = recover(case);
        // The median of five solves after the first (a warm-up), as the
        // anchor's is of three: one solve on this shared machine can be
        // half again as long. Cases of half a second or more are timed once.
        let reps = if first.seconds < 0.5 { 5 } else { 1 };
        let times: Vec<f64> = (0..reps).map(|_| recover(case).seconds).collect();
        let s = &first.outcome.summary;
        let seconds = median(times);
        println!(
            "{:<34} {:>5} {:>10.1} {:>12.3e} {:>10.1e}  {}{}",
            case.name,
            s.iterations,
            seconds * 1e3,
            first.rms_truth,
            first.threshold,
            s.stop,
            if first.recovered() {
                ""
            } else {
                "  NOT RECOVERED"
            }
        );
        out.push(Timed {
            name: case.name,
            iterations: s.iterations,
            seconds,
            recovered: first.recovered(),
        });
    }
    let recovered = out.iter().filter(|t| t.recovered).count();
    println!("recovered {recovered} of {}", all.len());
    out
}

/// The anchor's record of one problem (benches/anchor/anchor.py's --out).
struct AnchorRecord {
    name: String,
    seconds: Option<f64>,
    iterations: Option<u64>,
    rms_truth: f64,
    tolerance: f64,
    /// Largest disagreement of the anchor's forward model with kinshape's
    /// (at the start, and the truth's run), in the channel's unit.
    model_gap: f64,
}

/// Write the cases' problem files, run the anchor on them, read its records.
fn run_anchor(cases: &[&Case]) -> Result<Vec<AnchorRecord>, String> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = root.join("target/anchor-problems");
    std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let mut files: Vec<PathBuf> = Vec::new();
    for (i, case) in cases.iter().enumerate() {
        let json = anchor_json(case).map_err(|e| format!("{}: {e}", case.name))?;
        let file = dir.join(format!("case_{i:02}.json"));
        std::fs::write(&file, json).map_err(|e| format!("{}: {e}", file.display()))?;
        files.push(file);
    }
    let results = dir.join("results.json");
    let _ = std::fs::remove_file(&results);
    let out = Command::new("bash")
        .arg(root.join("benches/anchor/run.sh"))
        .arg(root.join("target/anchor-venv"))
        .arg(&results)
        .arg(ANCHOR_REPS.to_string())
        .args(&files)
        .output()
        .map_err(|e| format!("bash: {e}"))?;
    print!("{}", String::from_utf8_lossy(&out.stdout));
    if !out.status.success() {
        let err = String::from_utf8_lossy(&out.stderr);
        let tail: Vec<&str> = err.lines().rev().take(5).collect();
        return Err(format!(
            "benches/anchor/run.sh failed ({}): {}",
            out.status,
            tail.into_iter().rev().collect::<Vec<_>>().join(" | ")
        ));
    }
    let text =
        std::fs::read_to_string(&results).map_err(|e| format!("{}: {e}", results.display()))?;
    let value: Value =
        serde_json::from_str(&text).map_err(|e| format!("{}: {e}", results.display()))?;
    let problems = value["problems"].as_array().ok_or("results: no problems")?;
    Ok(problems.iter().map(anchor_record).collect())
}

fn anchor_record(p: &Value) -> AnchorRecord {
    let checks = &p["checks"];
    let gap = ["python_vs_rust_at_p0", "python_truth_vs_rust_truth"]
        .iter()
        .filter_map(|k| checks[*k].as_f64())
        .fold(0.0, f64::max);
    AnchorRecord {
        name: p["name"].as_str().unwrap_or("?").to_string(),
        seconds: p["t_target_median_s"].as_f64(),
        iterations: p["iterations_to_target"].as_u64(),
        rms_truth: p["rms_truth_at_target"].as_f64().unwrap_or(f64::NAN),
        tolerance: p["tolerance"].as_f64().unwrap_or(f64::NAN),
        model_gap: gap,
    }
}

/// kinshape's and the anchor's times side by side, then as a README table.
fn side_by_side(timed: &[Timed], anchor: &[AnchorRecord]) {
    println!(
        "\nside by side, same run (anchor: CasADi + IPOPT, MX graph, Gauss–Newton Hessian, adaptive μ; median of {ANCHOR_REPS} solves to the tolerance)"
    );
    println!(
        "{:<30} {:>6} {:>9} {:>6} {:>9} {:>7} {:>11} {:>9}",
        "case", "iters", "ms", "IPOPT", "IPOPT ms", "ratio", "IPOPT truth", "model Δ"
    );
    let mut table = Vec::new();
    for a in anchor {
        let Some(k) = timed.iter().find(|t| t.name == a.name) else {
            continue;
        };
        let ratio = a.seconds.map(|s| s / k.seconds);
        let fmt = |v: Option<f64>, f: &dyn Fn(f64) -> String| v.map_or("-".to_string(), f);
        let iters = a.iterations.map_or("-".to_string(), |i| i.to_string());
        let ms = match a.seconds {
            Some(s) => format!("{:.1}", s * 1e3),
            None => format!("not reached (ends at {:.3e})", a.rms_truth),
        };
        let ratio = fmt(ratio, &|r| format!("{r:.1}×"));
        println!(
            "{:<30} {:>6} {:>9.1} {:>6} {:>9} {:>7} {:>11.2e} {:>9.1e}{}",
            a.name,
            k.iterations,
            k.seconds * 1e3,
            iters,
            ms,
            ratio,
            a.rms_truth,
            a.model_gap,
            if a.rms_truth <= a.tolerance {
                ""
            } else {
                "  anchor not within tolerance"
            }
        );
        table.push(format!(
            "| {} | {} | {:.1} | {} | {} | {} |",
            a.name,
            k.iterations,
            k.seconds * 1e3,
            iters,
            ms,
            ratio
        ));
    }
    println!("\n| case | kinshape iterations | kinshape ms | IPOPT iterations | IPOPT ms | IPOPT / kinshape |");
    println!("|---|---|---|---|---|---|");
    for row in table {
        println!("{row}");
    }
}

fn bench(_: &mut Criterion) {
    let timed = suite();
    let all = cases();
    let chosen: Vec<&Case> = ANCHOR_CASES
        .iter()
        .filter_map(|name| all.iter().find(|c| c.name == *name))
        .collect();
    match run_anchor(&chosen) {
        Ok(anchor) => side_by_side(&timed, &anchor),
        Err(e) => println!("anchor: not run, no side-by-side ratio ({e})"),
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
