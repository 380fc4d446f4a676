//! Cohort throughput: a 40-row synthetic cohort (20 people × 2 sides, four
//! steps each) designed with `kinshape batch`'s library path on a rayon pool
//! of 1 and of 2 threads; prints rows per second, the speed-up and the time
//! 1000 rows would take. `cargo bench --bench cohort`.

use std::path::Path;
use std::time::Instant;

use kinshape::batch::{jobs, read_manifest, run_job};
use kinshape::gait::StanceSettings;
use kinshape::output::Output;
use rayon::prelude::*;

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let work = root.join("target/bench-cohort");
    let _ = std::fs::remove_dir_all(&work);
    let mut out = Output::folder(&work.join("cohort"), false).unwrap();
    kinshape::examples::write_cohort(&mut out, 20, kinshape::recording::Format::Csv).unwrap();
    out.publish().unwrap();
    let manifest = read_manifest(&work.join("cohort/manifest.csv")).unwrap();
    let template = std::fs::read_to_string(root.join("problems/gems_cohort.json")).unwrap();
    let settings = StanceSettings::default();
    let base = root.join("problems");
    let all: Vec<_> = manifest
        .rows
        .iter()
        .flat_map(|r| jobs(r, &manifest, &template, &base, &settings, false).unwrap())
        .collect();
    let mut rates = Vec::new();
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let dir = work.join(format!("out-{threads}"));
        let clock = Instant::now();
        let results: Vec<_> = pool.install(|| {
            all.par_iter()
                .map(|job| run_job(job, &base, &dir, true))
                .collect()
        });
        let seconds = clock.elapsed().as_secs_f64();
        assert!(results
            .iter()
            .all(|r| r.status == kinshape::batch::RowStatus::Designed));
        let rate = all.len() as f64 / seconds;
        println!(
            "cohort: {} rows on {threads} thread(s): {seconds:.2} s, {rate:.2} rows/s",
            all.len()
        );
        rates.push(rate);
    }
    println!(
        "cohort: speed-up on 2 threads {:.2}×; 1000 rows ≈ {:.0} s on 2 threads ({:.0} s on 1)",
        rates[1] / rates[0],
        1000.0 / rates[1],
        1000.0 / rates[0]
    );
}
