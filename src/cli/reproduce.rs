//! `kinshape reproduce`: the paper's cases under both model families.

use std::path::PathBuf;

use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};

use crate::error::Result;
use crate::output::Output;
use crate::reproduce::report::write_reproduction;
use crate::reproduce::rig_report::rig_study;
use crate::reproduce::{cross, cross_cases, run_all, variants, Curves};

const AFTER: &str =
    "Runs problems/paper_ks1.json, paper_ks2.json, board_back.json and board_front.json under
several readings of the paper (its equations literally, with the carrier's inertia, with its
own friction stepping, other release angles and the printed eq 29; the exact Lagrangian model),
compares each with the paper's reported numbers and its digitised Figures 8 and 14, and writes
DIR/README.md (tables and conclusions), overlay plots, and DIR/<case>/<reading>/ with
trajectory.csv and summary.json.

Cross-validation: friction is calibrated on the measured travel of KS1 and predicts KS2, and
the reverse, under the paper model (with the carrier's inertia) and the exact model, for eq 20,
Stribeck with its own viscous coefficient, eq 20 with a rolling-resistance torque, and eq 20
with the release angle unknown; the paper's coefficients are the baseline. Each fit comes with
standard errors, singular values and correlations (DIR/cross_validation.json), and the
section says which parameters the data identify and what limits the prediction.

The rig as built: no-slip travel to KS1's corner against release and scale, KS2's
equilibrium against its measured swing, the resistance each measured curve implies (inverse
dynamics through the exact model, plotted against speed and |q/p|), and one declared model
(exact, track friction with the dynamic contact load, rail friction, each shape's scale,
release and measurement offsets unknown) calibrated on each shape and predicting the other
(DIR/rig_cross_validation.json).

Example:
  kinshape reproduce -o results/reproduction --force";

/// Reproduce the paper's cases and compare with its figures.
#[derive(Debug, Args)]
#[command(after_long_help = AFTER, after_help = "See --help for what it runs and writes.")]
pub struct ReproduceArgs {
    /// Output folder
    #[arg(
        short,
        long,
        value_name = "DIR",
        default_value = "results/reproduction"
    )]
    output: PathBuf,
    /// Folder with the paper's problem files
    #[arg(long, value_name = "DIR", default_value = "problems")]
    problems: PathBuf,
    /// Folder with the digitised figures (fig8_ks1.csv, fig8_ks2.csv, fig14_board.csv)
    #[arg(long, value_name = "DIR", default_value = "problems/paper_data")]
    data: PathBuf,
    /// Write into an output folder that already has files
    #[arg(long)]
    force: bool,
}

pub(crate) fn run(args: ReproduceArgs) -> Result<()> {
    let count = variants(&args.problems)?.len() + 1;
    let mut output = Output::folder(&args.output, args.force)?;
    let bar = ProgressBar::new(count as u64);
    bar.set_style(
        ProgressStyle::with_template("{bar:30} {pos}/{len} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let outcomes = run_all(&args.problems, &args.data, &|label| {
        bar.set_message(label.to_string());
        bar.inc(1);
    })?;
    bar.set_message("cross-validation: 16 calibrations");
    let (ks1, ks2) = cross_cases(&args.problems, &args.data)?;
    let cv = cross::cross_validate(&ks1, &ks2)?;
    bar.set_message("the rig as built: geometry, inverse dynamics, the declared model");
    let figures = [
        Curves::read(&args.data.join("fig8_ks1.csv"))?,
        Curves::read(&args.data.join("fig8_ks2.csv"))?,
    ];
    let rig = rig_study(&ks1, &ks2, [&figures[0], &figures[1]])?;
    bar.inc(1);
    bar.finish_and_clear();
    write_reproduction(
        &mut output,
        &args.data,
        &outcomes,
        (&cv, [&ks1, &ks2]),
        &rig,
    )?;
    output.publish()?;
    for o in &outcomes {
        let s = &o.output.summary;
        println!(
            "{:<12} {:<22} {:<16} t_end {:>6.3} s  x_end {:>7.3} m  peak |a| {:>6.2} m/s²",
            o.variant.case,
            o.variant.slug,
            s.stop,
            s.t_end,
            s.x_end,
            s.peak_a.abs()
        );
    }
    if let Some(best) = cv.best() {
        println!(
            "cross-validation: {} calibrations; best {} → {} ({}, {}): RMS x {:.3} m, v {:.3} m/s",
            cv.rows.len(),
            best.from,
            best.to,
            best.reading.label(),
            best.law.slug(),
            best.predicted.rms_x,
            best.predicted.rms_v
        );
    }
    println!(
        "wrote {}/README.md, {} runs and the cross-validation",
        args.output.display(),
        outcomes.len()
    );
    Ok(())
}
