//! The recovery suite (tests/common/recovery.rs) timed: every case's
//! iterations, RMS against the noise-free truth, and median wall time of a
//! whole design over a few solves, by size and start class. Run with
//! `cargo bench --bench recovery`.

#[path = "../tests/common/recovery.rs"]
mod recovery;

use criterion::{criterion_group, criterion_main, Criterion};
use recovery::{cases, recover};

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn suite(_: &mut Criterion) {
    println!(
        "{:<34} {:>5} {:>10} {:>12} {:>10}  stop",
        "case", "iters", "wall ms", "RMS truth", "threshold"
    );
    let mut recovered = 0;
    let all = cases();
    for case in &all {
        let first = recover(case);
        let reps = if case.knots >= 64 { 1 } else { 3 };
        let times: Vec<f64> = (0..reps).map(|_| recover(case).seconds).collect();
        let s = &first.outcome.summary;
        recovered += usize::from(first.recovered());
        println!(
            "{:<34} {:>5} {:>10.1} {:>12.3e} {:>10.1e}  {}{}",
            case.name,
            s.iterations,
            median(times) * 1e3,
            first.rms_truth,
            first.threshold,
            s.stop,
            if first.recovered() {
                ""
            } else {
                "  NOT RECOVERED"
            }
        );
    }
    println!("recovered {recovered} of {}", all.len());
}

criterion_group!(benches, suite);
criterion_main!(benches);
