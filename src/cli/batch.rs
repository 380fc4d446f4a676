//! `kinshape batch`: one wheel per manifest row, in parallel; `batch merge`
//! joins the tables of shards.

use std::io::IsTerminal as _;
use std::path::{Path, PathBuf};

use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;

use crate::batch::{
    check_template, jobs, parse_shard, read_manifest, run_job, RowResult, RowStatus, MARKER,
};
use crate::error::{Error, Result};
use crate::gait::StanceSettings;
use crate::output::Output;
use crate::report::cohort::{index_html, table_csv};

const AFTER: &str =
    "A manifest is a CSV with a header: id, side and recording (a CSV of t s and fv N, a whole
walk on a force plate, relative to the manifest) are required; every column is a placeholder
{{column}} in the template. The batch finds each recording's stance phases (Fv rising through
--stance-on N, falling through --stance-off N, --min-stance to --max-stance s long, wholly inside
the recording; the table says which were dropped and why) and fills, besides the columns:
  {{recording}}       the recording's path
  {{scenarios}}       one load case per kept stance (the recording from the stance's start)
  {{stance_count}}    how many stances were kept
  {{first_stance_s}}  the first kept stance's start, s
  {{stance_s}}        the shortest kept stance, s (use it as the duration)
  {{target_end_s}}    stance_s − 0.02 s on a 0.02 s grid (the last target time)
With --per-step each stance is designed on its own (DIR/<id>-<side>-step<k>/).

Each row writes DIR/<id>-<side>/: shape.json, summary.json, report.html, trajectory.csv,
wheel.dxf, wheel.svg (1:1 stencil), thumb.svg, row.json and inputs.hash; a failing row writes
nothing and its error goes in the table. DIR/cohort.csv has one line per row (status, RMS mm,
iterations, time, mass, R range, constraints, stances) and DIR/index.html a table with a drawing
of every wheel linking its report. A rerun skips rows whose inputs (the filled problem and the
recording's bytes) are unchanged; --force redoes them. Rows run in parallel (rayon; set
RAYON_NUM_THREADS to choose how many). Exit code: 0 when every row succeeded, 3 when some
failed (their errors are in the table), 2 for a bad manifest or template (nothing run).

On a cluster: --shard K/N runs every N-th row from the K-th; give each shard its own -o, then
`kinshape batch merge DIR... -o OUT` joins their tables and pages (see the README's sbatch script).

Examples:
  kinshape example-data --cohort 40 -o cohort
  kinshape batch cohort/manifest.csv --template problems/gems_cohort.json -o out/cohort
  kinshape batch cohort/manifest.csv --template problems/gems_cohort.json -o out/s0 --shard 0/3
  kinshape batch merge out/s0 out/s1 out/s2 -o out/merged";

/// Design one wheel per person and side from a manifest of force-plate recordings.
#[derive(Debug, Args)]
#[command(after_long_help = AFTER, after_help = "See --help for the manifest, the placeholders and the outputs.")]
pub struct BatchArgs {
    /// MANIFEST.csv; or `merge` then the batch folders to join
    #[arg(required = true, num_args = 1.., value_name = "MANIFEST.csv | merge DIR...")]
    inputs: Vec<PathBuf>,
    /// The problem template, a problem file with {{placeholders}}
    #[arg(long, value_name = "PROBLEM.json")]
    template: Option<PathBuf>,
    /// Output folder
    #[arg(short, long, value_name = "DIR", default_value = "out/batch")]
    output: PathBuf,
    /// Redo every row, even those whose inputs are unchanged
    #[arg(long)]
    force: bool,
    /// Only every N-th row starting at the K-th (0-based): K/N
    #[arg(long, value_name = "K/N")]
    shard: Option<String>,
    /// One design per stance phase instead of one over all of a row's stances
    #[arg(long)]
    per_step: bool,
    /// Fv rising through this starts a stance, N
    #[arg(long, value_name = "N", default_value_t = 50.0)]
    stance_on: f64,
    /// Fv falling through this ends a stance, N
    #[arg(long, value_name = "N", default_value_t = 20.0)]
    stance_off: f64,
    /// Shortest stance kept, s
    #[arg(long, value_name = "S", default_value_t = 0.3)]
    min_stance: f64,
    /// Longest stance kept, s
    #[arg(long, value_name = "S", default_value_t = 1.5)]
    max_stance: f64,
}

pub(crate) fn run(args: BatchArgs) -> Result<()> {
    if args.inputs.first().is_some_and(|p| p == Path::new("merge")) {
        return merge(&args.inputs[1..], &args.output);
    }
    let [manifest_path] = args.inputs.as_slice() else {
        return Err(Error::input(
            "kinshape batch",
            "",
            "expected one MANIFEST.csv (or `merge DIR...`)",
        ));
    };
    let template_path = args.template.as_ref().ok_or_else(|| {
        Error::input(
            "--template",
            "",
            "expected the problem template PROBLEM.json",
        )
    })?;
    let settings = StanceSettings {
        on_n: args.stance_on,
        off_n: args.stance_off,
        min_s: args.min_stance,
        max_s: args.max_stance,
    };
    settings
        .validate()
        .map_err(|e| e.within("--stance-on/--stance-off/--min-stance/--max-stance", ""))?;
    let manifest = read_manifest(manifest_path)?;
    let template = crate::io::read_text(template_path)?;
    check_template(&template, &template_path.display().to_string(), &manifest)?;
    let (k, n) = match &args.shard {
        Some(s) => parse_shard(s).map_err(|e| super::with_flags(e, &["shard"]))?,
        None => (0, 1),
    };
    prepare_folder(&args.output)?;
    let base = template_path
        .parent()
        .unwrap_or(Path::new("."))
        .to_path_buf();
    let rows: Vec<_> = manifest
        .rows
        .iter()
        .enumerate()
        .filter(|(i, _)| i % n == k)
        .map(|(_, r)| r)
        .collect();
    let bar = ProgressBar::new(rows.len() as u64);
    let terminal = std::io::stderr().is_terminal();
    if terminal {
        bar.set_style(
            ProgressStyle::with_template(
                "{bar:30} {pos}/{len} rows, {elapsed} elapsed, ETA {eta} {msg}",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
    } else {
        bar.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }
    // Rows are streamed in chunks: only one chunk's problems are held.
    let chunk = 4 * rayon::current_num_threads().max(1);
    let mut results: Vec<RowResult> = Vec::with_capacity(rows.len());
    for part in rows.chunks(chunk) {
        let done: Vec<Vec<RowResult>> = part
            .par_iter()
            .map(
                |row| match jobs(row, &manifest, &template, &settings, args.per_step) {
                    Ok(list) => list
                        .iter()
                        .map(|job| run_job(job, &base, &args.output, args.force))
                        .collect(),
                    Err(e) => vec![RowResult::failed(
                        row.line,
                        row.key(),
                        String::new(),
                        e.to_string(),
                        0.0,
                    )],
                },
            )
            .collect();
        for r in done.into_iter().flatten() {
            let line = format!(
                "line {:>4}  {:<24} {:<9} {}",
                r.line,
                r.name,
                r.status,
                if r.status == RowStatus::Failed {
                    r.error.clone()
                } else {
                    format!(
                        "RMS {:.3} {}, {} iterations, {:.2} s",
                        r.rms.unwrap_or(f64::NAN),
                        r.rms_unit,
                        r.iterations.unwrap_or(0),
                        r.seconds
                    )
                }
            );
            if terminal {
                bar.println(line);
            } else {
                eprintln!("{line}");
            }
            results.push(r);
        }
        bar.inc(part.len() as u64);
    }
    bar.finish_and_clear();
    let mut out = Output::files();
    out.add(args.output.join("cohort.csv"), table_csv(&results));
    out.add(
        args.output.join("index.html"),
        index_html(
            &format!("kinshape batch: {}", manifest_path.display()),
            &results,
            &|r| r.name.clone(),
        ),
    );
    out.publish()?;
    let failed = results
        .iter()
        .filter(|r| r.status == RowStatus::Failed)
        .count();
    println!(
        "{} rows: {} designed, {} unchanged, {} failed; wrote {}/cohort.csv and index.html",
        results.len(),
        results
            .iter()
            .filter(|r| r.status == RowStatus::Designed)
            .count(),
        results
            .iter()
            .filter(|r| r.status == RowStatus::Unchanged)
            .count(),
        failed,
        args.output.display()
    );
    if failed > 0 {
        std::process::exit(3);
    }
    Ok(())
}

/// A batch folder may be resumed; any other folder that holds files is refused.
fn prepare_folder(dir: &Path) -> Result<()> {
    if dir.exists() && crate::output::is_busy(dir)? && !dir.join(MARKER).exists() {
        return Err(Error::input(
            dir.display().to_string(),
            "",
            "output folder holds files that are not a kinshape batch's; choose another with -o",
        ));
    }
    let mut out = Output::files();
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir.display(), &e))?;
    out.add(
        dir.join(MARKER),
        "a kinshape batch folder: reruns resume into it\n",
    );
    out.publish()
}

/// `to` relative to the folder `from` (both made absolute).
fn relative(from: &Path, to: &Path) -> PathBuf {
    let abs = |p: &Path| std::fs::canonicalize(p).unwrap_or_else(|_| p.to_path_buf());
    let (from, to) = (abs(from), abs(to));
    let common = from
        .components()
        .zip(to.components())
        .take_while(|(a, b)| a == b)
        .count();
    let mut out = PathBuf::new();
    for _ in from.components().skip(common) {
        out.push("..");
    }
    for c in to.components().skip(common) {
        out.push(c);
    }
    out
}

/// Join the cohort tables of several batch folders into `out`.
fn merge(dirs: &[PathBuf], out: &Path) -> Result<()> {
    if dirs.is_empty() {
        return Err(Error::input(
            "kinshape batch merge",
            "",
            "expected the batch folders to join",
        ));
    }
    let mut all: Vec<(RowResult, PathBuf)> = Vec::new();
    for dir in dirs {
        for r in crate::batch::read_table(&dir.join("cohort.csv"))? {
            all.push((r, dir.clone()));
        }
    }
    all.sort_by(|a, b| a.0.line.cmp(&b.0.line).then(a.0.name.cmp(&b.0.name)));
    if let Some(w) = all.windows(2).find(|w| w[0].0.name == w[1].0.name) {
        return Err(Error::input(
            w[1].1.join("cohort.csv").display().to_string(),
            w[1].0.name.clone(),
            format!("also in {}: shards must not overlap", w[0].1.display()),
        ));
    }
    let mut output = Output::folder(out, true)?;
    let results: Vec<RowResult> = all.iter().map(|(r, _)| r.clone()).collect();
    output.add("cohort.csv", table_csv(&results));
    let links: Vec<(String, String)> = all
        .iter()
        .map(|(r, d)| {
            (
                r.name.clone(),
                relative(out, &d.join(&r.name)).display().to_string(),
            )
        })
        .collect();
    let page = index_html("kinshape batch (merged)", &results, &|r| {
        links
            .iter()
            .find(|(n, _)| *n == r.name)
            .map(|(_, l)| l.clone())
            .unwrap_or_default()
    });
    output.add("index.html", page);
    output.publish()?;
    println!(
        "merged {} rows from {} folders into {}/cohort.csv and index.html",
        results.len(),
        dirs.len(),
        out.display()
    );
    Ok(())
}
