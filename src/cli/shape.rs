//! `kinshape shape`: a shape from the kinetic-shape equation.

use std::path::PathBuf;

use clap::Args;

use crate::error::{Error, Result};
use crate::output::Output;
use crate::shape::{build_ks_shape, shape_file_json, KsSpec, ProfileSpec, Shape, ShapeSpec};

const AFTER: &str =
    "The kinetic-shape equation (paper eq 2, corrected): moment balance about the contact,
Fv·R cos ψ = Fr·R sin ψ, gives R'/R = Fr/Fv, so R(θ) = R0·exp ∫ Fr/Fv dθ from θ = FROM.
Only the ratio Fr/Fv matters. Fv must not vanish or change sign on the range.

Without --fr/--fv it builds the paper's back board wheel (eqs 31–33):
  kinshape shape -o back.json
      = kinshape shape --fr '200*theta/(2*pi)+100' --fv 800 --r0 0.077 -o back.json
The paper's front wheel (eqs 34–36), a logarithmic spiral:
  kinshape shape --fr 140 --fv 800 --r0 0.077 -o front.json
A crutch tip sector with Fr/Fv = 0.30:
  kinshape shape --fr 0.3 --fv 1 --r0 0.05 --from 4.3 --to 5.2 -o tip.json";

/// Build R(θ) from force profiles Fr(θ), Fv(θ) and write shape.json.
#[derive(Debug, Args)]
#[command(after_long_help = AFTER, after_help = "See --help for the equation and examples.")]
pub struct ShapeArgs {
    /// Horizontal ground reaction wanted, N: a number or a formula in theta
    #[arg(long, value_name = "EXPR", requires = "fv", allow_hyphen_values = true)]
    fr: Option<String>,
    /// Force pressed through the axle, perpendicular to the ground, N
    #[arg(long, value_name = "EXPR", requires = "fr", allow_hyphen_values = true)]
    fv: Option<String>,
    /// Radius at θ = FROM, m
    #[arg(
        long,
        value_name = "METRES",
        default_value_t = 0.077,
        allow_negative_numbers = true
    )]
    r0: f64,
    /// Start of the range, rad
    #[arg(
        long,
        value_name = "RAD",
        default_value_t = 0.0,
        allow_negative_numbers = true
    )]
    from: f64,
    /// End of the range, rad (default 2π)
    #[arg(long, value_name = "RAD", default_value_t = std::f64::consts::TAU, allow_negative_numbers = true)]
    to: f64,
    /// Output shape file
    #[arg(short, long, value_name = "FILE", default_value = "shape.json")]
    output: PathBuf,
    /// A name stored in the file
    #[arg(long)]
    name: Option<String>,
}

/// Map an error from the shape builder (field `fv`, `r0`, …) onto the
/// argument it came from (`--fv`).
pub(crate) fn as_argument_error(e: Error) -> Error {
    match e {
        Error::Input(mut inner) if inner.origin.is_empty() => {
            let (first, rest) = inner
                .field
                .split_once('.')
                .unwrap_or((inner.field.as_str(), ""));
            inner.origin = format!("--{first}");
            inner.field = rest.to_string();
            Error::Input(inner)
        }
        other => other,
    }
}

fn profile(text: &str) -> ProfileSpec {
    match text.trim().parse::<f64>() {
        Ok(v) => ProfileSpec::Constant(v),
        Err(_) => ProfileSpec::Formula(text.to_string()),
    }
}

pub(crate) fn run(args: ShapeArgs) -> Result<()> {
    let default = args.fr.is_none();
    let (fr, fv) = match (&args.fr, &args.fv) {
        (Some(fr), Some(fv)) => (profile(fr), profile(fv)),
        _ => (
            ProfileSpec::Formula("200*theta/(2*pi)+100".into()),
            ProfileSpec::Constant(800.0),
        ),
    };
    let ks = KsSpec {
        fr,
        fv,
        r0: args.r0,
        from: args.from,
        to: args.to,
    };
    let shape = build_ks_shape(&ks).map_err(as_argument_error)?;
    let spec = ShapeSpec {
        ks: Some(ks),
        ..Default::default()
    };
    let name = args
        .name
        .clone()
        .or_else(|| default.then(|| "paper back board wheel, eqs 31-33".to_string()));
    let mut output = Output::files();
    output.add(
        &args.output,
        shape_file_json(&shape, Some(&spec), name.as_deref())?,
    );
    output.publish()?;
    if default {
        println!("No --fr/--fv given: the paper's back board wheel, Fv = 800 N, Fr = 200θ/(2π) + 100 N (eqs 31–32).");
    }
    print_table(&shape, default);
    println!("wrote {}", args.output.display());
    Ok(())
}

fn print_table(shape: &crate::shape::AnyShape, compare_eq33: bool) {
    let domain = Shape::<f64>::domain(shape);
    println!(
        "{:>10}  {:>12}  {:>12}  {:>10}{}",
        "θ (rad)",
        "R (m)",
        "R' (m/rad)",
        "ψ (rad)",
        if compare_eq33 { "   eq 33 R (m)" } else { "" }
    );
    for theta in domain.grid(9) {
        let s = crate::inspect::sample(shape, theta);
        let extra = if compare_eq33 {
            let pi = std::f64::consts::PI;
            format!(
                "  {:>12.9}",
                0.077 * ((theta * theta / 2.0 + pi * theta) / (8.0 * pi)).exp()
            )
        } else {
            String::new()
        };
        println!(
            "{:>10.4}  {:>12.9}  {:>12.6}  {:>10.6}{extra}",
            s.theta, s.r, s.dr, s.psi
        );
    }
    println!(
        "closed over a full turn: {}",
        if domain.closed {
            "yes"
        } else {
            "no (a radial edge closes it)"
        }
    );
}
