//! The recover_ks2 benchmark (docs/benchmark_recover_ks2.md): one forward
//! simulation, one full 16-parameter Jacobian, the whole solve, and the
//! side-by-side ratio against the CasADi + IPOPT anchor timed in the same
//! run (`bash benches/anchor/recover_ks2.sh`, the benchmark's reference
//! script; skipped with a notice when python3 or casadi cannot be had).

use std::hint::black_box;
use std::path::Path;
use std::process::Command;
use std::time::Instant;

use criterion::{criterion_group, criterion_main, Criterion};
use kinshape::design::{build_design, run_design, DesignOutcome, DesignProblem};
use kinshape::optim::{LeastSquares, Silent};
use kinshape::problem::read_problem_and_design;

fn bench_problem(file: &str) -> (DesignProblem, Vec<f64>) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("problems")
        .join(file);
    let (problem, design) = read_problem_and_design(&path).expect("benchmark problem loads");
    let spec = design.expect("has a design section");
    let (design, p0) = build_design(&problem, &spec, "bench").expect("builds");
    (design, p0)
}

fn solve(design: &DesignProblem, p0: &[f64]) -> DesignOutcome {
    run_design(design, p0.to_vec(), "bench", Default::default(), Silent).expect("solves")
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// The anchor's median time to RMS < 0.5 mm, from its one-line output.
fn anchor_seconds() -> Option<f64> {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("benches/anchor/recover_ks2.sh");
    if !script.exists() {
        println!(
            "anchor: {} not found, no side-by-side ratio",
            script.display()
        );
        return None;
    }
    let venv = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/anchor-venv");
    let out = Command::new("bash")
        .arg(&script)
        .arg(&venv)
        .arg("5")
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .ok()?;
    let line = String::from_utf8_lossy(&out.stdout).to_string();
    println!("anchor: {}", line.trim());
    line.split_whitespace()
        .find_map(|w| w.strip_prefix("t_target_s="))
        .and_then(|v| v.parse().ok())
}

/// Whole solves of one problem: median wall time and the work split of one.
fn side_by_side(name: &str, file: &str, reps: usize) -> f64 {
    let (design, p0) = bench_problem(file);
    let warm = solve(&design, &p0);
    let times: Vec<f64> = (0..reps)
        .map(|_| {
            let clock = Instant::now();
            black_box(solve(&design, &p0));
            clock.elapsed().as_secs_f64()
        })
        .collect();
    let t = median(times);
    let s = &warm.summary;
    let w = &warm.result.work;
    let other = (s.wall_s - w.residual_s - w.jacobian_s - w.linear_s - w.constraint_s).max(0.0);
    println!(
        "{name}: {} — RMS {:.4} mm, {} iterations, {} simulations, {} Jacobians, {} QPs; median {:.1} ms over {reps} solves",
        s.stop_message,
        s.rms * 1e3,
        s.iterations,
        s.forward_sims,
        s.jacobians,
        s.qps,
        t * 1e3
    );
    println!(
        "  split of one solve: Jacobians {:.1} ms, simulations {:.1} ms, QPs and linear solves {:.1} ms (active-set QPs {:.1} ms), constraints {:.1} ms, other {:.1} ms",
        w.jacobian_s * 1e3,
        w.residual_s * 1e3,
        w.linear_s * 1e3,
        w.active_set_s * 1e3,
        w.constraint_s * 1e3,
        other * 1e3
    );
    t
}

fn recover_ks2(c: &mut Criterion) {
    let ours = side_by_side("recover_ks2 (16 knots)", "bench_recover_ks2.json", 15);
    match anchor_seconds() {
        Some(anchor) => println!(
            "side by side, same run: kinshape {:.1} ms, CasADi + IPOPT {:.1} ms → {:.1}× faster (goal ≥ 10×)",
            ours * 1e3,
            anchor * 1e3,
            anchor / ours
        ),
        None => println!("side by side: anchor not run; kinshape {:.1} ms", ours * 1e3),
    }
    for (name, file) in [
        ("recover_ks2 (32 knots)", "bench_recover_ks2_32.json"),
        ("recover_ks2 (64 knots)", "bench_recover_ks2_64.json"),
        (
            "recover_ks2 to its own stop",
            "bench_recover_ks2_stationary.json",
        ),
        ("recover_spiral", "bench_recover_spiral.json"),
        ("recover_trilobe", "bench_recover_trilobe.json"),
    ] {
        if Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("problems")
            .join(file)
            .exists()
        {
            side_by_side(name, file, 3);
        }
    }
    let (design, p0) = bench_problem("bench_recover_ks2.json");
    let mut group = c.benchmark_group("recover_ks2");
    group.sample_size(20);
    group.bench_function("forward simulation (f64, 960 RK4 steps)", |b| {
        b.iter(|| design.residuals(black_box(&p0)))
    });
    group.bench_function("16-parameter Jacobian (dual numbers)", |b| {
        b.iter(|| design.jacobian(black_box(&p0)))
    });
    group.bench_function("constraints + Jacobian (256 angles)", |b| {
        b.iter(|| design.constraints(black_box(&p0)))
    });
    group.finish();
    let mut group = c.benchmark_group("recovery");
    group.sample_size(10);
    for (name, file) in [
        ("recover_spiral whole solve", "bench_recover_spiral.json"),
        ("recover_trilobe whole solve", "bench_recover_trilobe.json"),
    ] {
        let (design, p0) = bench_problem(file);
        group.bench_function(name, |b| b.iter(|| solve(&design, &p0).summary.rms));
    }
    group.finish();
}

criterion_group!(benches, recover_ks2);
criterion_main!(benches);
