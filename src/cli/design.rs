//! `kinshape design`: a shape that makes a target motion.

use std::path::{Path, PathBuf};

use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};

use crate::design::{describe_error, run_spec, DesignSummary, ErrorUnit, Prepared};
use crate::error::Result;
use crate::optim::Stage;
use crate::output::Output;
use crate::problem::{read_problem_and_design, Problem, ProblemSpec};
use crate::spec::design::DesignSpec;

const AFTER: &str =
    "The problem file is a simulate problem with a `design` section (see the README): design
variables are ln R at spline knots (periodic for closed wheels, open for spirals ending in a
radial edge) and optionally the release angle; targets are trajectory channels (x m, v m/s,
a m/s², theta rad, omega rad/s, theta_ddot rad/s²) as samples, a CSV, a formula in t, or the
motion of a reference shape, final values, or a static force profile Fr(θ) under Fv(θ);
constraints are r_min, r_max, convexity, the cutting tool's radius, max mass and fixed radii.

The forward model runs on dual numbers for an exact Jacobian; the solver is Levenberg–Marquardt
with geodesic acceleration. Where a constraint is within reach of a step, the step solves a QP
over the linearised constraints (an exact dual active-set method; clarabel's interior-point
solver only where that fails). x is positive in the direction the shape travels as θ
decreases.

summary.json (and --json) says why the solver stopped as `stop`, a code (target_reached,
stationary, small_step, stagnated, no_descent, insensitive, max_iterations, interrupted,
failed), and `stop_message`, the same in words: the two keys simulate, fit and batch use too.

Writes DIR/shape.json (usable by info, simulate and export), DIR/trajectory.csv,
DIR/summary.json, and plots of target against achieved.

Without a file it runs the built-in example, a GEMS-like shoe wheel (problems/gems_default.json).

Examples:
  kinshape design                                   # the built-in example → out/design
  kinshape design problems/bench_recover_ks2.json -o out/bench";

/// The built-in default problem.
pub const DEFAULT_PROBLEM: &str = include_str!("../../problems/gems_default.json");

/// Design a shape for a target motion.
#[derive(Debug, Args)]
#[command(after_long_help = AFTER, after_help = "See --help for targets, constraints and outputs.")]
pub struct DesignArgs {
    /// Problem file with a `design` section (default: the built-in example)
    problem: Option<PathBuf>,
    /// Output folder
    #[arg(short, long, value_name = "DIR", default_value = "out/design")]
    output: PathBuf,
    /// Print the summary as JSON
    #[arg(long)]
    json: bool,
    /// Write into an output folder that already has files
    #[arg(long)]
    force: bool,
}

/// The problem, its design section as written, and where it came from.
fn load(args: &DesignArgs) -> Result<(Problem, Option<DesignSpec>, String)> {
    match &args.problem {
        Some(path) => {
            let (problem, design) = read_problem_and_design(path)?;
            Ok((problem, design, path.display().to_string()))
        }
        None => {
            let origin = "built-in example (problems/gems_default.json)";
            let spec: ProblemSpec = crate::io::parse_json(DEFAULT_PROBLEM, origin)?;
            let (problem, design) = Problem::with_design(spec, Path::new("problems"), origin)?;
            Ok((problem, design, origin.to_string()))
        }
    }
}

pub(crate) fn run(args: DesignArgs) -> Result<()> {
    let (problem, design, origin) = load(&args)?;
    let mut output = Output::folder(&args.output, args.force)?;
    let bar = ProgressBar::new(0);
    bar.set_style(
        ProgressStyle::with_template("{bar:30} {pos}/{len} iterations {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    if args.json {
        bar.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }
    let quiet = args.json;
    let observe = |prepared: &Prepared| {
        bar.set_length(prepared.spec.solver.max_iterations as u64);
        let units = prepared.design.stage_units();
        let bar = &bar;
        move |it: &crate::optim::Iteration| {
            bar.set_position(it.iteration as u64);
            if !quiet {
                let line = iteration_line(it, &units.of(it.stage));
                if bar.is_hidden() {
                    eprintln!("{line}");
                } else {
                    bar.println(line);
                }
            }
        }
    };
    let designed = run_spec(&problem, design, &origin, observe, &mut output)?;
    bar.finish_and_clear();
    output.publish()?;
    let s = &designed.outcome.summary;
    if args.json {
        println!("{}", crate::io::to_json_pretty(s)?);
        return Ok(());
    }
    print_summary(s);
    println!(
        "wrote {}/shape.json, trajectory.csv, summary.json and plots",
        args.output.display()
    );
    Ok(())
}

/// One iteration's progress line; the integrated stage's lines say so (their
/// error is of the integrated targets, in `unit`).
fn iteration_line(it: &crate::optim::Iteration, unit: &ErrorUnit) -> String {
    let what = match it.stage {
        Stage::Posed => "RMS error",
        Stage::Preliminary(_) => "RMS error (integrated targets)",
    };
    format!(
        "iter {:>3}  objective {:.4e}  {what} {}  step {:.3e}  damping {:.2e}  violation {:.2e}{}{}{}",
        it.iteration, it.objective, describe_error(it.rms, unit), it.step, it.damping, it.violation,
        if it.accelerated { "  accelerated" } else { "" },
        if it.qp { "  QP" } else { "" },
        if it.accepted { "" } else { "  (no step accepted)" }
    )
}

/// The summary as the terminal shows it: the stop, the start, the result,
/// each constraint, load case and start, and what the targets shaped.
fn print_summary(s: &DesignSummary) {
    println!("{}: {}", s.name, s.stop_message);
    println!(
        "  start       {} (objective at the problem's shape {:.4e}{}; started at {:.4e})",
        s.start,
        s.objective_initial,
        s.objective_warm_start
            .map_or(String::new(), |w| format!(", at the warm start {w:.4e}")),
        s.objective_start
    );
    println!(
        "  result      objective {:.4e}, RMS error {}, {} iterations, {} forward sims, {} Jacobians, {:.3} s",
        s.objective_final,
        describe_error(s.rms_error, &s.rms_unit),
        s.iterations,
        s.forward_sims,
        s.jacobians,
        s.wall_s
    );
    for c in &s.constraints {
        println!(
            "  constraint  {} {}{} (margin {:.3e})",
            c.describe(),
            if c.ok { "ok" } else { "VIOLATED" },
            if c.binding { ", binding" } else { "" },
            c.worst
        );
    }
    for sc in &s.scenarios {
        println!(
            "  scenario    {:<22} weight {:.3}, RMS error {}",
            sc.name,
            sc.weight,
            describe_error(sc.rms_error, &s.rms_unit)
        );
    }
    for st in &s.starts {
        println!(
            "  from        {:<40} {:<15} RMS error {} in {} iterations{}{}",
            st.label,
            st.stop,
            describe_error(st.rms_error, &s.rms_unit),
            st.iterations,
            if st.feasible { "" } else { ", infeasible" },
            if st.kept { "  ← kept" } else { "" }
        );
    }
    let d = &s.determined;
    for w in &d.swept {
        println!(
            "  shaped      {}: the contact swept θ = {:.3} to {:.3} rad; {} of {} knots shaped by the targets",
            w.scenario,
            w.from,
            w.to,
            d.knots_shaped.len(),
            d.knots_shaped.len() + d.knots_free.len()
        );
    }
    if !d.knots_free.is_empty() || d.undetermined_directions > 0 {
        println!("  free        {}", d.held_by);
    }
}
