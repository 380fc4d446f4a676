//! `kinshape fit`: calibrate model parameters to a measured trajectory.

use std::path::PathBuf;

use clap::Args;

use crate::error::Error;
use crate::error::Result;
use crate::fit::{derive, fit, read_measured, FitProblem, Parameter};
use crate::problem::read_problem;

const AFTER: &str = "Fits the named parameters of the problem's model so that its trajectory matches the
measured one (least squares, the design's Gauss–Newton solver with μ ≥ 0, masses > 0 and
μ_s ≥ μ_k enforced), starting from the values in the problem file. Each value is reported with
its standard error from the Jacobian at the solution (σ²(JᵀJ)⁻¹, σ² = ‖r‖²/(m − n)).

Parameters: mu_s, mu_k, c_f (s/m), platform_mass (kg), applied_mass (kg), axle_mass (kg),
fv_offset (N, added to a constant or measured Fv), and three the problem schema does not offer
(kept for calibration studies): mu_v (a viscous coefficient apart from mu_k, 1/(m/s)),
rolling_arm (a rolling-resistance torque e·N at the contact, m), theta0 (the release angle,
rad, kept on an open shape's range), scale (a factor on a formula shape's R, 0.8–1.25),
mu_rail (the exact model's rail friction on the axle's vertical motion); and two of the
measurement, not the rig: t_offset (s from the release to the measured t = 0) and x_offset
(m added to the model's x). Each estimate says whether the data identify it (standard error
below half its value; for an offset below 0.01 s or m); --json adds the Jacobian's singular
values and the correlation matrix.

The measured CSV has a header with a time column (s) and the fitted column: x (m, the
default), v (m/s), a (m/s²) or theta (rad), with x positive in the direction of travel as
`simulate` writes it.

Examples:
  kinshape fit problems/paper_ks1.json --measured problems/data/ks1_motion.csv --params mu_s,mu_k,c_f
  kinshape fit problems/paper_ks2.json --measured run/trajectory.csv --params mu_k --json
  kinshape fit problems/paper_ks1.json --measured problems/data/ks1_motion.csv --params mu_k --derive v --filter-hz 10";

/// Fit model parameters to a measured trajectory.
#[derive(Debug, Args)]
#[command(after_long_help = AFTER, after_help = "See --help for the parameters and the CSV.")]
pub struct FitArgs {
    /// Problem file (its values are the starting point)
    problem: PathBuf,
    /// Measured trajectory CSV
    #[arg(long, value_name = "FILE")]
    measured: PathBuf,
    /// Comma-separated parameter names
    #[arg(long, value_name = "NAMES", value_delimiter = ',')]
    params: Vec<String>,
    /// Column of the CSV to fit (x, v, a or theta)
    #[arg(long, default_value = "x")]
    column: String,
    /// Time column of the CSV
    #[arg(long, default_value = "t")]
    time_column: String,
    /// Fit v or a derived from the measured positions (resampled, differentiated,
    /// zero-phase low-passed as the paper did) instead of the column itself
    #[arg(long, value_name = "v|a")]
    derive: Option<String>,
    /// Resampling rate for --derive, Hz
    #[arg(long, value_name = "HZ", default_value_t = 120.0)]
    rate_hz: f64,
    /// Low-pass cutoff for --derive, Hz (the paper: first-order Butterworth, 10 Hz)
    #[arg(long, value_name = "HZ", default_value_t = 10.0)]
    filter_hz: f64,
    /// Most Gauss–Newton iterations
    #[arg(long, default_value_t = 40)]
    max_iterations: usize,
    /// Print {"params": {NAME: {"value", "std"}}, "rms", "rms_unit", …} as JSON
    #[arg(long)]
    json: bool,
}

pub(crate) fn run(args: FitArgs) -> Result<()> {
    fit_command(args).map_err(super::arguments::with_flags::<FitArgs>)
}

fn fit_command(args: FitArgs) -> Result<()> {
    let problem = read_problem(&args.problem)?;
    let mut measured = read_measured(&args.measured, &args.time_column, &args.column)?;
    if let Some(channel) = &args.derive {
        measured = derive(&measured, channel, args.rate_hz, args.filter_hz)?;
    }
    let params = args
        .params
        .iter()
        .map(|name| {
            name.parse::<Parameter>()
                .map_err(|e| Error::input("--params", "", e))
        })
        .collect::<Result<Vec<_>>>()?;
    let fp = FitProblem::new(problem, &params, measured)?;
    let report = fit(&fp, args.max_iterations)?;
    if args.json {
        println!("{}", crate::io::to_json_pretty(&report)?);
        return Ok(());
    }
    println!(
        "fit of {} to {} samples of {}: {} after {} iterations, RMS residual {}",
        args.problem.display(),
        report.samples,
        args.measured.display(),
        report.stop_message,
        report.iterations,
        report.rms_unit.describe(report.rms),
    );
    for (name, e) in &report.params {
        let what = name.parse::<Parameter>().map_or("", |p| p.description());
        let flag = if e.identified {
            ""
        } else {
            " (not identified)"
        };
        println!(
            "  {name:<14} {:>12.6} ± {:<10.3e} {what}{flag}",
            e.value, e.std
        );
    }
    if let Some(smallest) = report.singular_values.last() {
        println!(
            "  smallest singular value of the Jacobian (relative parameters): {smallest:.2e} of the largest"
        );
    }
    Ok(())
}
