//! `kinshape simulate`: run a problem file forward in time.

use std::path::PathBuf;

use clap::Args;

use crate::error::Result;
use crate::model::ModelKind;
use crate::output::Output;
use crate::problem::read_problem;
use crate::report::write::{write_simulation, ReactionLoad};
use crate::simulate::StopReason;
use crate::trajectory::run_problem;

const AFTER: &str =
    "Writes DIR/trajectory.csv (t s, theta rad, x m, v m/s, a m/s², a_eq22 m/s², phi rad,
omega rad/s, rate rad/s, kinetic J, potential J, work_applied J, work_friction J, energy_balance J),
DIR/summary.json, and x.svg, v.svg, a.svg, theta.svg.

θ is the contact angle; x is the platform's travel (platform rig) or the axle's horizontal
travel (ground), from 0 and positive in the direction the shape rolls as θ decreases.

Models: `paper` is the paper's equations literally (θ as the rotation angle, eqs 7, 12, 16,
19, 22, 30); `exact` is the Lagrangian model with φ̇ = −(1+ψ')θ̇, the ½M'q̇² term and the true
centroid. The run stops at the duration, or when the contact reaches a hollow (non-convex),
a corner of an open shape's radial edge touches down, or static friction holds; summary.json
(and --json) names the stop as `stop`, a code (duration, edge_corner, non_convex, stuck, …),
and `stop_message`, in words: the keys design, fit and batch use too.

Examples:
  kinshape simulate problems/paper_ks1.json -o out/ks1
  kinshape simulate problems/paper_ks1.json --model exact -o out/ks1-exact --json";

/// Simulate a problem file (see the README for the format).
#[derive(Debug, Args)]
#[command(after_long_help = AFTER, after_help = "See --help for outputs, models and examples.")]
pub struct SimulateArgs {
    /// Problem file (JSON)
    problem: PathBuf,
    /// Output folder
    #[arg(short, long, value_name = "DIR", default_value = "out/simulate")]
    output: PathBuf,
    /// Override the problem's model
    #[arg(long, value_enum)]
    model: Option<ModelArg>,
    /// Print the summary as JSON
    #[arg(long)]
    json: bool,
    /// Write into an output folder that already has files
    #[arg(long)]
    force: bool,
}

/// Model names on the command line.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub enum ModelArg {
    Paper,
    Exact,
}

impl From<ModelArg> for ModelKind {
    fn from(m: ModelArg) -> Self {
        match m {
            ModelArg::Paper => ModelKind::Paper,
            ModelArg::Exact => ModelKind::Exact,
        }
    }
}

pub(crate) fn run(args: SimulateArgs) -> Result<()> {
    let problem = read_problem(&args.problem)?;
    let mut output = Output::folder(&args.output, args.force)?;
    let out = run_problem(&problem, args.model.map(Into::into))?;
    let load = ReactionLoad::of(&problem.setup.fv, problem.theta0, problem.duration);
    write_simulation(&mut output, &out, &problem.shape, &load)?;
    output.publish()?;
    let s = &out.summary;
    if args.json {
        println!("{}", crate::io::to_json_pretty(s)?);
        return Ok(());
    }
    println!("{} ({:?} model, {} setup)", s.name, s.model, s.setup);
    println!("  friction     {}", s.friction);
    println!("  integrator   {}", s.integrator);
    // The words of a stop that carries its own time already give it.
    match s.stopped {
        StopReason::NonFinite { .. } | StopReason::StepTooSmall { .. } => {
            println!("  stopped      {}", s.stop_message)
        }
        _ => println!("  stopped      {} at t = {:.4} s", s.stop_message, s.t_end),
    }
    if let Some(t) = s.t_rest {
        println!("  at rest      since t = {t:.4} s");
    }
    println!(
        "  travel       x = {:.4} m, θ = {:.4} rad, v = {:.4} m/s at the end",
        s.x_end, s.theta_end, s.v_end
    );
    println!(
        "  peaks        |a| = {:.4} m/s² at t = {:.4} s, |v| = {:.4} m/s, x max = {:.4} m",
        s.peak_a.abs(),
        s.t_peak_a,
        s.peak_v.abs(),
        s.x_max
    );
    if let Some(t) = s.t_first_zero_a {
        println!("  first a = 0  t = {t:.4} s");
    }
    if let Some(t) = s.t_first_zero_v {
        println!(
            "  first v = 0  t = {t:.4} s (amplitude after it {:.4} m)",
            s.oscillation_amplitude.unwrap_or(0.0)
        );
    }
    println!("  energy       applied work {:.4} J, friction work {:.4} J, kinetic at end {:.4} J, ΔV {:.4} J, worst balance {:.2e} J", s.work_applied_j, s.work_friction_j, s.kinetic_end_j, s.potential_change_j, s.max_energy_balance_j);
    for note in &s.notes {
        println!("  note: {note}");
    }
    println!(
        "wrote {}/trajectory.csv, summary.json, report.html and plots (x, v, a, theta, radius, force)",
        args.output.display()
    );
    Ok(())
}
