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
use crate::spec::uncertainty::{Objective, RobustSpec};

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

With an `uncertainty` section in the problem (see `kinshape tolerance --help`), every design
reports its shape as built (summary.json `as_built`: the RMS error's quantiles over a fresh
sample set and the three inputs that matter most, as_built.svg), and `design.uncertainty`
chooses what is designed for: {\"objective\": \"nominal\"} (default: the problem as written),
\"mean\" (the samples' mean squared error), \"quantile\" with \"level\" (CVaR: the mean of the
worst 1 − level of the samples) or \"worst\"; \"samples\" (default 32) are drawn once and fixed
through the solve. --objective overrides it.

Without a file it runs the built-in example, a GEMS-like shoe wheel (problems/gems_default.json).

Examples:
  kinshape design                                   # the built-in example → out/design
  kinshape design problems/bench_recover_ks2.json -o out/bench
  kinshape design problems/gems_robust.json -o out/gems-robust        # designed for the range
  kinshape design problems/gems_robust.json --objective nominal -o out/gems-nominal";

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
    /// Override the design's objective over the problem's uncertain inputs
    /// (design.uncertainty.objective): nominal designs for the problem as
    /// written, mean / quantile / worst over samples of its uncertainty section
    #[arg(long, value_enum)]
    objective: Option<ObjectiveArg>,
    /// Write into an output folder that already has files
    #[arg(long)]
    force: bool,
}

/// Objective names on the command line.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub enum ObjectiveArg {
    Nominal,
    Mean,
    Quantile,
    Worst,
}

impl From<ObjectiveArg> for Objective {
    fn from(o: ObjectiveArg) -> Self {
        match o {
            ObjectiveArg::Nominal => Objective::Nominal,
            ObjectiveArg::Mean => Objective::Mean,
            ObjectiveArg::Quantile => Objective::Quantile,
            ObjectiveArg::Worst => Objective::Worst,
        }
    }
}

/// The design section with --objective applied.
fn with_objective(
    design: Option<DesignSpec>,
    objective: Option<ObjectiveArg>,
) -> Option<DesignSpec> {
    let (Some(mut design), Some(objective)) = (design.clone(), objective) else {
        return design;
    };
    let robust = design.uncertainty.get_or_insert(RobustSpec {
        objective: Objective::Nominal,
        level: None,
        samples: None,
    });
    robust.objective = objective.into();
    if robust.objective != Objective::Quantile {
        robust.level = None;
    }
    Some(design)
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
    let design = with_objective(design, args.objective);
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

/// The shape as built: the fresh samples' RMS quantiles and the inputs that matter.
fn print_as_built(a: &crate::design::tolerance::AsBuilt) {
    let unit = &a.rms_unit;
    match a.quantiles_text() {
        Some(text) => println!(
            "  as built    over {} fresh samples: {text} ({} failed, {} stopped otherwise)",
            a.samples, a.failed_samples, a.differently_stopped
        ),
        None => println!(
            "  as built    none of {} fresh samples could be run",
            a.samples
        ),
    }
    for s in &a.strongest {
        println!(
            "  input       {} ± {} moves the RMS error by {}",
            s.field,
            s.swing_unit.describe(s.swing),
            describe_error(s.largest_change(), unit)
        );
    }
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
        describe_error(s.rms, &s.rms_unit),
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
            describe_error(sc.rms, &s.rms_unit)
        );
    }
    for st in &s.starts {
        println!(
            "  from        {:<40} {:<15} RMS error {} in {} iterations{}{}",
            st.label,
            st.stop,
            describe_error(st.rms, &s.rms_unit),
            st.iterations,
            if st.feasible { "" } else { ", infeasible" },
            if st.kept { "  ← kept" } else { "" }
        );
    }
    if let Some(r) = &s.robust {
        println!("  robust      {}", r.describe(s.rms_unit));
    }
    if let Some(a) = &s.as_built {
        print_as_built(a);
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
