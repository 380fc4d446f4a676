//! `kinshape batch`: one wheel per manifest row, in parallel; `batch merge`
//! joins the tables of shards.

use std::io::IsTerminal as _;
use std::path::{Path, PathBuf};

use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};

use crate::batch::{
    merge, parse_shard, run_cohort, CohortInputs, CohortSettings, RowResult, RowStatus,
};
use crate::error::{Error, Result};
use crate::gait::StanceSettings;

const AFTER: &str =
    "A manifest is a CSV with a header: id, side and recording (a whole walk on force plates,
relative to the manifest: a CSV of t s and fv N, a C3D file or an OpenSim .mot/.sto file) are
required. A C3D row takes its steps from the file's Foot Strike/Foot Off events of its side
(left/right), each on the plate its foot loads most, or from its plate column; a .mot row from
its force_column or its side's ground_force_vy column; lowpass_hz low-passes the recording
(zero-phase 4th-order Butterworth); a C3D or .mot recording faster than 1/integrator.dt is
resampled to it. Every column is a placeholder
{{column}} in the template (optional body_mass_kg, speed_m_s and paretic (yes/no) are also shown
in index.html). Ids and sides are letters, digits, _ - . (not starting with .); at most 100000
rows; no column twice or named like a derived placeholder. The batch finds each recording's
stance phases (Fv rising through --stance-on N, falling through --stance-off N, --min-stance to
--max-stance s long, wholly inside the recording, at most the first 32 per row; the table says
which were dropped and why) and fills, besides the columns:
  {{recording}}       the recording's path
  {{scenarios}}       one load case per kept stance (the recording from the stance's start)
  {{stance_count}}    how many stances were kept
  {{first_stance_s}}  the first kept stance's start, s
  {{stance_s}}        the shortest kept stance, s (use it as the duration)
  {{target_end_s}}    stance_s − 0.02 s on a 0.02 s grid (the last target time)
Placeholders are spelled {{name}} exactly; the template is checked once, before any row runs
(every placeholder known, and filled with the first row a problem file by the schema).
With --per-step each stance is designed on its own (DIR/<id>-<side>-step<k>/).

Each row writes DIR/<id>-<side>/: shape.json, summary.json, report.html, trajectory.csv,
wheel.dxf, wheel.svg (1:1 stencil), thumb.svg, row.json and inputs.hash; a failing row (a
missing or unreadable recording, no stance found, a bad load, a failed design) writes nothing
and its error goes in the table. DIR/cohort.csv has one line per row (who: id, side, body
mass, speed, paretic; status, RMS in the target's unit, iterations, time, mass, R range,
constraints, stances, when designed; a failed row's numbers are empty; text a spreadsheet would
evaluate starts with '), DIR/index.html a table sortable by any column with a drawing of every
wheel linking its report, each person's left and right wheels overlaid with their asymmetry,
and the cohort plot (also DIR/cohort.svg: R range against body mass), and DIR/batch.json the
manifest's and template's hashes. A rerun skips a row only when its inputs (the filled problem,
the recording and every file the problem names, by content) are unchanged and every file it
wrote is still there; --force redoes them. One batch at a time runs into a folder (it holds
DIR/.kinshape-batch.lock). Rows run in parallel (rayon; set RAYON_NUM_THREADS to choose how
many). Exit code: 0 when every row succeeded, 3 when some failed (their errors are in the
table), 2 for a bad manifest or template (nothing run).

On a cluster: --shard K/N runs every N-th row from the K-th; give each shard its own -o, then
`kinshape batch merge DIR... -o OUT` joins their tables and pages (shards of one manifest,
template and stance settings only; see the README's sbatch script).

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
        let merged = merge(&args.inputs[1..], &args.output)?;
        println!(
            "merged {} rows from {} folders into {}/cohort.csv and index.html",
            merged.rows,
            merged.folders,
            args.output.display()
        );
        return Ok(());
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
    let stances = StanceSettings {
        on_n: args.stance_on,
        off_n: args.stance_off,
        min_s: args.min_stance,
        max_s: args.max_stance,
    };
    stances
        .validate()
        .map_err(|e| e.within("--stance-on/--stance-off/--min-stance/--max-stance", ""))?;
    let inputs = CohortInputs::read(manifest_path, template_path)?;
    let shard = match &args.shard {
        Some(s) => parse_shard(s).map_err(super::arguments::with_flags::<BatchArgs>)?,
        None => (0, 1),
    };
    let settings = CohortSettings {
        stances,
        per_step: args.per_step,
        force: args.force,
        shard,
    };
    let bar = ProgressBar::new(0);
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
    let run = run_cohort(&inputs, &args.output, &settings, &mut |r, done, total| {
        let line = row_line(r);
        bar.set_length(total as u64);
        bar.set_position(done as u64);
        if terminal {
            bar.println(line);
        } else {
            eprintln!("{line}");
        }
    })?;
    bar.finish_and_clear();
    let failed = run.count(RowStatus::Failed);
    println!(
        "{} rows: {} designed, {} unchanged, {} failed; wrote {}/cohort.csv and index.html",
        run.results.len(),
        run.count(RowStatus::Designed),
        run.count(RowStatus::Unchanged),
        failed,
        args.output.display()
    );
    if failed > 0 {
        std::process::exit(3);
    }
    Ok(())
}

/// One row's line on the terminal.
fn row_line(r: &RowResult) -> String {
    let detail = match (r.status, r.rms, r.iterations) {
        (RowStatus::Failed, _, _) => r.error.clone(),
        (_, Some(rms), Some(iterations)) => format!(
            "RMS {rms:.3} {}, {iterations} iterations, {:.2} s",
            r.rms_unit, r.seconds
        ),
        _ => String::new(),
    };
    format!(
        "line {:>4}  {:<24} {:<9} {detail}",
        r.line,
        r.name,
        r.status.as_str()
    )
}
