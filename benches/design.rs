//! The recover_ks2 benchmark (../shared/bench/recover_ks2.md): one forward
//! simulation, one full 16-parameter Jacobian, and the whole solve.

use std::hint::black_box;
use std::path::Path;

use criterion::{criterion_group, criterion_main, Criterion};
use kinshape::design::{build_design, run_design, DesignProblem};
use kinshape::optim::LeastSquares;
use kinshape::problem::read_problem;

fn bench_problem() -> (DesignProblem, kinshape::design::DesignSpec, Vec<f64>) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/bench_recover_ks2.json");
    let problem = read_problem(&path).expect("benchmark problem loads");
    let spec = problem.spec.design.clone().expect("has a design section");
    let (design, p0) = build_design(&problem, &spec, "bench").expect("builds");
    (design, spec, p0)
}

fn recover_ks2(c: &mut Criterion) {
    let (design, spec, p0) = bench_problem();
    let outcome = run_design(
        &design,
        &spec,
        p0.clone(),
        "bench",
        (None, None),
        kinshape::optim::Silent,
    )
    .expect("solves");
    let s = &outcome.summary;
    println!(
        "recover_ks2: converged {} ({}), RMS {:.4} mm, {} iterations, {} forward sims, {} Jacobians, constraints ok {}",
        s.converged, s.stop_reason, s.rms_error * 1e3, s.iterations, s.forward_sims, s.jacobians, s.constraints_ok
    );
    println!("anchors (../shared/bench/recover_ks2.md): CasADi + IPOPT Gauss-Newton 0.27 s to RMS < 0.5 mm (0.0011 mm); SciPy SLSQP 7.9 s; target ≤ 27 ms");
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
    group.bench_function("whole solve to RMS < 0.5 mm", |b| {
        b.iter(|| {
            run_design(
                &design,
                &spec,
                p0.clone(),
                "bench",
                (None, None),
                kinshape::optim::Silent,
            )
            .expect("solves")
            .summary
            .rms_error
        })
    });
    group.finish();
}

criterion_group!(benches, recover_ks2);
criterion_main!(benches);
