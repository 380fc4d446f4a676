//! The `kinshape` command line: argument parsing and printing only; the work
//! is done by the library modules each command calls.

mod arguments;
mod batch;
mod design;
mod examples;
mod export;
mod fit;
mod info;
mod reproduce;
mod ride;
mod serve;
mod shape;
mod simulate;
mod tolerance;

use clap::{Parser, Subcommand};

use crate::error::Result;

const ABOUT: &str =
    "Design kinetic shapes: wheel, cam and foot profiles R(θ) that, pressed onto flat ground \
through their axle, react with a chosen force or roll with a chosen motion.";

const LONG_ABOUT: &str =
    "Design kinetic shapes: wheel, cam and foot profiles R(θ) that, pressed onto flat ground \
through their axle, react with a chosen force or roll with a chosen motion.

Units everywhere: SI. Angles in rad (θ is the contact angle, measured from the shape's +x axis),
lengths in m, forces in N, masses in kg, densities in kg/m³.

Formulas use `theta` (and `t` where a time is meant), + - * / ^, parentheses, pi, e and
sin cos tan asin acos atan atan2 sinh cosh tanh exp ln log10 sqrt abs pow min max.
`-theta^2` means −(θ²).

Start here:
  kinshape design                                   # design the built-in GEMS-like shoe wheel → out/design/
  kinshape export out/design/shape.json --dxf wheel.dxf --svg wheel.svg   # files to cut it
  kinshape shape                                    # the paper's back board wheel (eqs 31–33) → shape.json
  kinshape info shape.json                          # its mass, inertia, extremes, convexity
  kinshape simulate problems/paper_ks1.json -o out/ks1   # roll it: trajectory, summary, report.html
  kinshape reproduce -o results/reproduction --force     # the paper's cases against its figures
  kinshape example-data --cohort 40 -o cohort           # a synthetic cohort of force-plate walks
  kinshape batch cohort/manifest.csv --template problems/gems_cohort.json -o out/cohort   # a wheel each

From Python: pip install ./python, then `import kinshape` (see the README).";

/// Top-level arguments.
#[derive(Debug, Parser)]
#[command(name = "kinshape", version, about = ABOUT, long_about = LONG_ABOUT)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    Shape(shape::ShapeArgs),
    Info(info::InfoArgs),
    Simulate(simulate::SimulateArgs),
    Reproduce(reproduce::ReproduceArgs),
    Design(design::DesignArgs),
    Tolerance(tolerance::ToleranceArgs),
    Export(export::ExportArgs),
    Fit(fit::FitArgs),
    /// Write the synthetic example measurement files (problems/data/)
    ExampleData(examples::ExampleArgs),
    Ride(ride::RideArgs),
    Batch(batch::BatchArgs),
    Serve(serve::ServeArgs),
}

/// Parse the arguments, run the command, and return the exit code.
pub fn main() -> i32 {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) if e.use_stderr() => {
            eprintln!("{}", clap_one_line(&e.render().to_string()));
            return 2;
        }
        Err(e) => {
            // --help and --version: clap's own text on stdout.
            let _ = e.print();
            return 0;
        }
    };
    // SIGINT/SIGTERM/SIGHUP: delete this run's temporaries and locks (see
    // `output`), then exit 130; nothing half-written stays behind.
    let _ = ctrlc::set_handler(|| {
        let _held = crate::output::remove_temporaries();
        eprintln!("interrupted: nothing was written");
        std::process::exit(130);
    });
    match run(cli) {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("error: {}", one_line(&e.to_string()));
            e.exit_code()
        }
    }
}

/// A clap error as one line: the error, clap's tip if it has one, and the
/// usage line, with `--help` named for the rest.
fn clap_one_line(rendered: &str) -> String {
    let mut error = String::new();
    let mut tip = String::new();
    let mut usage = String::new();
    let mut in_error = false;
    for line in rendered.lines().map(str::trim) {
        if let Some(rest) = line.strip_prefix("error:") {
            error = rest.trim().to_string();
            in_error = error.ends_with(':');
        } else if in_error && !line.is_empty() {
            // "the following required arguments were not provided:" lists them below.
            error.push(' ');
            error.push_str(line);
        } else if line.is_empty() {
            in_error = false;
        } else if let Some(rest) = line.strip_prefix("tip:") {
            if tip.is_empty() {
                tip = rest.trim().to_string();
            }
        } else if let Some(rest) = line.strip_prefix("Usage:") {
            usage = rest.trim().to_string();
        }
    }
    let mut out = format!("error: {}", one_line(&error));
    if !tip.is_empty() {
        out.push_str(&format!(" ({tip})"));
    }
    if !usage.is_empty() {
        out.push_str(&format!("; usage: {usage}"));
    }
    out.push_str("; more with --help");
    out
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Shape(args) => shape::run(args),
        Command::Tolerance(args) => tolerance::run(args),
        Command::Info(args) => info::run(args),
        Command::Simulate(args) => simulate::run(args),
        Command::Reproduce(args) => reproduce::run(args),
        Command::Design(args) => design::run(args),
        Command::Export(args) => export::run(args),
        Command::Fit(args) => fit::run(args),
        Command::ExampleData(args) => examples::run(args),
        Command::Ride(args) => ride::run(args),
        Command::Batch(args) => batch::run(args),
        Command::Serve(args) => serve::run(args),
    }
}

fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}
