//! `kinshape tolerance`: how far a shape as built moves from its target.

use std::path::{Path, PathBuf};

use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};

use crate::design::tolerance::write::write_tolerance;
use crate::design::tolerance::{analyse, Subject, ToleranceReport};
use crate::error::{Error, Result};
use crate::output::Output;
use crate::problem::{Problem, ProblemSpec};
use crate::spec::UncertaintySpec;

const AFTER: &str = "The problem file needs an `uncertainty` section (or --from-fit): the inputs that a
built shape's rig, load and cut may differ by, each a problem field with a distribution of its
change, uniform (half_width) or normal (sigma), in the field's unit or `relative`:

  \"uncertainty\": {\"inputs\": [
      {\"field\": \"setup.friction.mu_k\", \"distribution\": \"uniform\", \"half_width\": 0.2, \"relative\": true},
      {\"field\": \"load_scale\", \"distribution\": \"uniform\", \"half_width\": 0.23},
      {\"field\": \"cut.offset\", \"distribution\": \"uniform\", \"half_width\": 0.0003},
      {\"field\": \"cut.waviness\", \"sigma\": 0.0001, \"correlation_length\": 0.5}],
    \"samples\": 64, \"seed\": 1, \"sampling\": \"lhs\"}

Fields: setup.friction.mu_s, .mu_k, .c_f (s/m), setup.applied_mass, setup.platform_mass,
setup.axle_mass, setup.carried[k].mass (kg), start.theta (rad), plate.density (kg/m³),
plate.thickness (m), load_scale (a factor on fv, fh and every load case), cut.offset (the
outline moved along its normal, m: kerf and tool error) and cut.waviness (a smooth random
radius error: sigma m, correlation_length rad). At most 4096 samples.

The error is measured against the design section's targets (over its load cases), or, for a
problem without one, against the nominal run's own travel x. Two views:
- sensitivities: exact derivatives (dual numbers through the integrator) of the residuals and
  of the end value, each input's swing (one σ, or the half-width) carried to the RMS error and
  the end value, ranked;
- Monte Carlo: quantiles of the samples' RMS errors, the p5–p95 band of the target channel,
  failed samples (counted, never dropped) and samples that stop otherwise than the nominal run
  (a stick, a reversal, a corner): where there are any, the linear view is flagged unreliable.

Writes DIR/tolerance.json (rms_quantiles {p5, p50, p90, p95} with rms_unit, samples,
failed_samples, differently_stopped, sensitivities [{field, rms_change, end_change, rank}],
band {channel, t, p5, p50, p95}), DIR/tolerance.csv (one row per sample: its inputs and RMS),
band.svg, tornado.svg and report.html.

Time and memory: one run per sample and load case, plus one dual-number run per 8 inputs
(waviness harmonics count 2 each); memory grows with samples × target times.

Examples:
  kinshape design problems/gems_robust.json -o out/gems
  kinshape tolerance problems/gems_robust.json --shape out/gems/shape.json -o out/gems-tolerance
  kinshape tolerance problems/paper_ks1.json --from-fit ks2_fit.json -o out/ks1-band";

/// Analyse a shape under the problem's uncertain inputs.
#[derive(Debug, Args)]
#[command(after_long_help = AFTER, after_help = "See --help for the uncertainty section and outputs.")]
pub struct ToleranceArgs {
    /// Problem file with an `uncertainty` section
    problem: PathBuf,
    /// The shape to analyse (a shape.json, e.g. a design's result; default: the problem's shape)
    #[arg(long, value_name = "SHAPE.json")]
    shape: Option<PathBuf>,
    /// A calibration (`kinshape fit --json` output) whose estimates and covariance are inputs too
    #[arg(long, value_name = "FIT.json")]
    from_fit: Option<PathBuf>,
    /// Samples (overrides the section's)
    #[arg(long)]
    samples: Option<usize>,
    /// Output folder
    #[arg(short, long, value_name = "DIR", default_value = "out/tolerance")]
    output: PathBuf,
    /// Print tolerance.json on stdout
    #[arg(long)]
    json: bool,
    /// Write into an output folder that already has files
    #[arg(long)]
    force: bool,
}

/// The problem with --from-fit and --samples folded into its section.
fn load(args: &ToleranceArgs) -> Result<(Problem, Option<crate::spec::DesignSpec>, String)> {
    let origin = args.problem.display().to_string();
    let mut spec: ProblemSpec = crate::io::read_json(&args.problem)?;
    if args.from_fit.is_some() || args.samples.is_some() {
        let section = spec.uncertainty.get_or_insert_with(|| UncertaintySpec {
            inputs: Vec::new(),
            from_fit: None,
            samples: 64,
            seed: 0,
            sampling: Default::default(),
        });
        if let Some(fit) = &args.from_fit {
            let absolute = std::env::current_dir()
                .map(|d| d.join(fit))
                .map_err(|e| Error::io(fit.display(), &e))?;
            section.from_fit = Some(absolute.display().to_string());
        }
        if let Some(n) = args.samples {
            section.samples = n;
        }
    }
    let base = args
        .problem
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."));
    let (problem, design) = Problem::with_design(spec, &base, &origin)?;
    Ok((problem, design, origin))
}

pub(crate) fn run(args: ToleranceArgs) -> Result<()> {
    let (problem, design, origin) = load(&args)?;
    let shape = args
        .shape
        .as_ref()
        .map(|p| crate::shape::read_shape_file(p).map(|(shape, _)| shape))
        .transpose()?;
    let subject = Subject::new(&problem, design.as_ref(), shape, &origin)?;
    let mut output = Output::folder(&args.output, args.force)?;
    let bar = ProgressBar::new(subject.uncertainty.samples as u64);
    bar.set_style(
        ProgressStyle::with_template("{bar:30} {pos}/{len} samples {elapsed}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    if args.json {
        bar.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }
    let analysis = analyse(&subject, 0, &|| bar.inc(1))?;
    bar.finish_and_clear();
    write_tolerance(&mut output, &subject, &analysis)?;
    output.publish()?;
    if args.json {
        println!("{}", crate::io::to_json_pretty(&analysis.report)?);
        return Ok(());
    }
    print_report(&analysis.report);
    println!(
        "wrote {}/tolerance.json, tolerance.csv, band.svg, tornado.svg and report.html",
        args.output.display()
    );
    Ok(())
}

fn print_report(r: &ToleranceReport) {
    let unit = r.rms_unit;
    println!(
        "{} — as built, over {} samples ({}, seed {})",
        r.name, r.samples, r.sampling, r.seed
    );
    println!("  nominal      RMS error {}", unit.describe(r.nominal_rms));
    match &r.rms_quantiles {
        Some(q) => println!(
            "  samples      RMS error p5 {}, median {}, p90 {}, p95 {}",
            unit.describe(q.p5),
            unit.describe(q.p50),
            unit.describe(q.p90),
            unit.describe(q.p95)
        ),
        None => println!("  samples      none could be run"),
    }
    if r.failed_samples > 0 {
        let why: Vec<String> = r.failures.iter().map(|(w, n)| format!("{n} {w}")).collect();
        println!(
            "  failed       {} sample(s): {}",
            r.failed_samples,
            why.join(", ")
        );
    }
    println!(
        "  stops        {} sample(s) stopped otherwise than the nominal run ({})",
        r.differently_stopped, r.nominal_stop
    );
    let (k, end_unit) = crate::design::ErrorUnit::of(r.end_channel).shown();
    let (rms_k, rms_unit) = unit.shown();
    let mut ranked: Vec<_> = r.sensitivities.iter().collect();
    ranked.sort_by_key(|s| s.rank);
    for s in ranked {
        println!(
            "  {:>2}. {:<24} ± {:<11} moves the RMS error by {:+.3} / {:+.3} {} and {} at the end by {:+.3} {end_unit}",
            s.rank,
            s.field,
            s.swing_unit.describe(s.swing),
            s.rms_change * rms_k,
            s.rms_change_minus * rms_k,
            rms_unit,
            r.end_channel.name(),
            s.end_change * k
        );
    }
    println!(
        "  linear       √E[RMS²] {} (sampled {}); {} at the end σ {:.3} {end_unit} (sampled {:.3}){}",
        unit.describe(r.linear.rms),
        unit.describe(r.linear.rms_sampled),
        r.end_channel.name(),
        r.linear.end_std * k,
        r.linear.end_std_sampled * k,
        if r.linear.reliable { "" } else { " — unreliable: samples failed or stopped differently" }
    );
}
