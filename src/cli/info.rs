//! `kinshape info`: mass properties and geometry of a shape.

use std::path::{Path, PathBuf};

use clap::Args;

use crate::error::{Error, Result};
use crate::inspect::{inspect, ShapeInfo};
use crate::plate::{Plate, PlateSpec};
use crate::shape::{build_shape, read_shape_file, AnyShape, Shape, ShapeSpec};

/// The paper's pine plate (Section 4.3), used when no plate is given.
const DEFAULT_DENSITY: f64 = 633.0;
const DEFAULT_THICKNESS: f64 = 0.0159;

const AFTER: &str = "Examples:
  kinshape info shape.json
  kinshape info --r '2.75*0.0254*exp(0.32*theta+0.2*sin(theta))' --density 633 --thickness 0.0159 --at 0,pi,6.1 --json

Without --density/--thickness the paper's pine plate is assumed (633 kg/m³, 15.9 mm) and
the output says so. The centroid is in the shape's own frame (θ from +x), in m.
`convex` is over the defined range; a shape that is not convex cannot roll on flat ground
there. The radius of curvature bounds the cutting tool (jigsaw blade, router bit).";

/// Mass, inertia about the axle, centroid, extremes and convexity of a shape.
#[derive(Debug, Args)]
#[command(after_long_help = AFTER, after_help = "See --help for examples.")]
pub struct InfoArgs {
    /// A shape file (shape.json); or give --r
    #[arg(
        value_name = "SHAPE",
        required_unless_present = "formula",
        conflicts_with = "formula"
    )]
    shape: Option<PathBuf>,
    /// R(θ) in m as a formula in theta, instead of a file
    #[arg(long = "r", value_name = "EXPR", allow_hyphen_values = true)]
    formula: Option<String>,
    /// Start of the range of --r, rad
    #[arg(
        long,
        value_name = "RAD",
        requires = "formula",
        allow_negative_numbers = true
    )]
    from: Option<f64>,
    /// End of the range of --r, rad (default 2π)
    #[arg(
        long,
        value_name = "RAD",
        requires = "formula",
        allow_negative_numbers = true
    )]
    to: Option<f64>,
    /// Plate density, kg/m³
    #[arg(
        long,
        value_name = "KG_M3",
        requires = "thickness",
        allow_negative_numbers = true
    )]
    density: Option<f64>,
    /// Plate thickness, m
    #[arg(
        long,
        value_name = "M",
        requires = "density",
        allow_negative_numbers = true
    )]
    thickness: Option<f64>,
    /// Angles to report R, R', ψ at, rad, comma-separated (formulas like pi/2 allowed)
    #[arg(long, value_name = "RAD,RAD,...", allow_hyphen_values = true)]
    at: Option<String>,
    /// Print one JSON object instead of a table
    #[arg(long)]
    json: bool,
}

fn load(args: &InfoArgs) -> Result<AnyShape> {
    if let Some(path) = &args.shape {
        return Ok(read_shape_file(path)?.0);
    }
    let spec = ShapeSpec {
        formula: args.formula.clone(),
        from: args.from,
        to: args.to,
        ..Default::default()
    };
    build_shape(&spec, Path::new(".")).map_err(super::arguments::with_flags::<InfoArgs>)
}

/// Largest |θ| accepted by `--at` on a closed shape (its angle wraps), rad.
const MAX_AT: f64 = 1000.0;

/// Every `--at` angle on the shape (inside an open shape's range, within
/// ±1000 rad on a closed one) and with finite R, R', R'' there: a kink or a
/// pole is named, not printed as NaN.
fn check_angles(shape: &AnyShape, at: &[f64]) -> Result<()> {
    let domain = Shape::<f64>::domain(shape);
    for &theta in at {
        let outside = if domain.closed {
            theta.abs() > MAX_AT
        } else {
            theta < domain.from || theta > domain.to
        };
        if outside {
            let range = if domain.closed {
                format!("|θ| ≤ {MAX_AT} rad (the shape is closed)")
            } else {
                format!(
                    "an angle on the shape's range [{}, {}] rad",
                    domain.from, domain.to
                )
            };
            return Err(Error::input(
                "--at",
                "",
                format!(
                    "expected {range}, got {}",
                    crate::error::short_number(theta)
                ),
            ));
        }
        let r = Shape::<f64>::radius(shape, theta);
        let g = crate::geometry::psi(&r);
        if !(r.r.is_finite() && r.dr.is_finite() && r.ddr.is_finite() && g.is_finite()) {
            return Err(Error::input(
                "--at",
                "",
                format!("R, R' or R'' is not finite at θ = {theta} rad (a kink or a pole of the shape): choose another angle"),
            ));
        }
    }
    Ok(())
}

pub(crate) fn run(args: InfoArgs) -> Result<()> {
    let shape = load(&args)?;
    let assumed = args.density.is_none();
    let spec = PlateSpec {
        density: Some(args.density.unwrap_or(DEFAULT_DENSITY)),
        thickness: Some(args.thickness.unwrap_or(DEFAULT_THICKNESS)),
        mass: None,
        inertia: None,
        centroid: None,
    };
    let plate: Plate = spec.build().map_err(super::shape::as_argument_error)?;
    let at = match &args.at {
        Some(text) => super::arguments::parse_angle_list(text, "--at")?,
        None => Vec::new(),
    };
    check_angles(&shape, &at)?;
    let info = inspect(&shape, &plate, assumed, &at);
    if args.json {
        println!("{}", crate::io::to_json_pretty(&info)?);
    } else {
        print_info(&info);
    }
    Ok(())
}

fn print_info(i: &ShapeInfo) {
    let plate = match (i.density_kg_m3, i.thickness_m) {
        (Some(d), Some(t)) => format!(
            "{d} kg/m³ × {:.2} mm{}",
            t * 1e3,
            if i.plate_assumed {
                " (assumed: the paper's pine; set --density/--thickness)"
            } else {
                ""
            }
        ),
        _ => "given".into(),
    };
    println!(
        "range              {:.6} .. {:.6} rad ({})",
        i.from_rad,
        i.to_rad,
        if i.closed {
            "closed wheel"
        } else {
            "open: closed by radial edges"
        }
    );
    println!("plate              {plate}");
    println!("mass               {:.6} kg", i.mass_kg);
    println!("inertia about axle {:.6e} kg·m²", i.inertia_axle_kg_m2);
    println!(
        "centroid           ({:.6}, {:.6}) m",
        i.centroid_m[0], i.centroid_m[1]
    );
    println!("area               {:.6e} m²", i.area_m2);
    println!("perimeter          {:.6} m", i.perimeter_m);
    println!(
        "R min              {:.6} m at θ = {:.4} rad",
        i.r_min_m, i.theta_r_min_rad
    );
    println!(
        "R max              {:.6} m at θ = {:.4} rad",
        i.r_max_m, i.theta_r_max_rad
    );
    let ranges: Vec<String> = i
        .nonconvex_ranges_rad
        .iter()
        .map(|r| format!("{:.4}..{:.4} rad", r[0], r[1]))
        .collect();
    println!(
        "convex             {}",
        if i.convex {
            "yes".to_string()
        } else {
            format!("NO: not convex on {}", ranges.join(", "))
        }
    );
    println!(
        "min curvature rad. {:.6} m at θ = {:.4} rad",
        i.min_radius_of_curvature_m, i.theta_min_radius_of_curvature_rad
    );
    if !i.samples.is_empty() {
        println!();
        println!(
            "{:>10}  {:>12}  {:>12}  {:>10}  {:>12}  {:>12}",
            "θ (rad)", "R (m)", "R' (m/rad)", "ψ (rad)", "support (m)", "offset (m)"
        );
        for s in &i.samples {
            println!(
                "{:>10.4}  {:>12.9}  {:>12.6}  {:>10.6}  {:>12.9}  {:>12.9}",
                s.theta, s.r, s.dr, s.psi, s.support_distance, s.contact_offset
            );
        }
    }
}
