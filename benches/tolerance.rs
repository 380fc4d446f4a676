//! Will it work as built? The tolerance analysis of recover_ks2 with 256
//! samples (target: under 1 s on 2 cores), and a robust design with 32
//! samples against the nominal design of the same problem timed in the
//! same run (target: within 40× its time).

use std::hint::black_box;
use std::path::Path;
use std::time::Instant;

use criterion::{criterion_group, criterion_main, Criterion};
use kinshape::design::tolerance::{analyse, Subject};
use kinshape::design::{prepare, solve_prepared, Prepared};
use kinshape::problem::{Problem, ProblemSpec};
use serde_json::Value;

fn problems() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("problems")
}

fn problem(
    file: &str,
    edit: impl FnOnce(&mut Value),
) -> (Problem, Option<kinshape::spec::DesignSpec>) {
    let dir = problems();
    let path = dir.join(file);
    let mut v: Value =
        serde_json::from_str(&std::fs::read_to_string(&path).expect("reads")).expect("json");
    edit(&mut v);
    let spec: ProblemSpec = serde_json::from_value(v).expect("a problem");
    let base = path.parent().expect("a folder").to_path_buf();
    Problem::with_design(spec, &base, file).expect("valid")
}

fn prepared(file: &str, objective: &str) -> Prepared {
    let (p, d) = problem(file, |v| {
        v["design"]["uncertainty"]["objective"] = objective.into()
    });
    prepare(&p, d, file).expect("prepares")
}

fn median_seconds(reps: usize, mut f: impl FnMut()) -> f64 {
    let mut t: Vec<f64> = (0..reps)
        .map(|_| {
            let clock = Instant::now();
            f();
            clock.elapsed().as_secs_f64()
        })
        .collect();
    t.sort_by(f64::total_cmp);
    t[t.len() / 2]
}

fn tolerance_recover_ks2(c: &mut Criterion) {
    let (p, d) = problem("robust/bench_recover_ks2.json", |v| {
        v["uncertainty"]["samples"] = 256.into();
    });
    let subject = Subject::new(&p, d.as_ref(), None, "bench").expect("a subject");
    let t = median_seconds(5, || {
        black_box(analyse(&subject, 0, &|| {}).expect("runs"));
    });
    println!(
        "tolerance recover_ks2, 256 samples ({} inputs): median {:.3} s over 5 runs on {} threads (target < 1 s: {})",
        subject.uncertainty.inputs.len(),
        t,
        rayon::current_num_threads(),
        if t < 1.0 { "met" } else { "NOT met" }
    );
    let mut group = c.benchmark_group("tolerance");
    group.sample_size(10);
    group.bench_function("recover_ks2_256_samples", |b| {
        b.iter(|| black_box(analyse(&subject, 0, &|| {}).expect("runs")))
    });
    group.finish();
}

fn robust_against_nominal(c: &mut Criterion) {
    let nominal = prepared("gems_robust.json", "nominal");
    let robust = prepared("gems_robust.json", "mean");
    let solve = |p: &Prepared| solve_prepared(p, kinshape::optim::Silent).expect("solves");
    let (tn, tr) = (
        median_seconds(5, || {
            black_box(solve(&nominal));
        }),
        median_seconds(3, || {
            black_box(solve(&robust));
        }),
    );
    let (n, r) = (solve(&nominal).summary, solve(&robust).summary);
    println!(
        "gems_robust: nominal design {:.3} s ({} iterations), robust mean over 32 samples {:.3} s ({} iterations): {:.1}× (target ≤ 40×: {}); as built p90 {:.2} mm against {:.2} mm",
        tn,
        n.iterations,
        tr,
        r.iterations,
        tr / tn,
        if tr / tn <= 40.0 { "met" } else { "NOT met" },
        r.as_built.and_then(|a| a.rms_quantiles).map_or(f64::NAN, |q| q.p90 * 1e3),
        n.as_built.and_then(|a| a.rms_quantiles).map_or(f64::NAN, |q| q.p90 * 1e3),
    );
    let mut group = c.benchmark_group("robust");
    group.sample_size(10);
    group.bench_function("gems_nominal", |b| b.iter(|| black_box(solve(&nominal))));
    group.finish();
}

criterion_group!(benches, tolerance_recover_ks2, robust_against_nominal);
criterion_main!(benches);
