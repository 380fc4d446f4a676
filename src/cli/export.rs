//! `kinshape export`: DXF, SVG, STL and CSV for making a shape.

use std::path::PathBuf;

use clap::Args;

use crate::error::{Error, Result};
use crate::export::{
    cut, dxf::dxf_bytes, outline::polygon_area, outline_csv, stl, svg::stencil, ExportSettings,
};
use crate::output::Output;
use crate::shape::{read_shape_file, Shape};

const AFTER: &str =
    "All lengths in mm. The outline is the polar curve sampled so that no chord strays more
than --tolerance from it, closed by the radial edge of a shape that does not close over a turn.
--kerf moves the outline out and the axle hole in by half the kerf, so the part comes out at
its true size.

DXF: R2000, $INSUNITS = 4 (mm); layer CUT holds the closed LWPOLYLINE outline and the axle
CIRCLE; layer MARK the centre cross and the label. SVG: a 1:1 stencil (width, height and
viewBox in mm) with a 50 mm scale bar: print it at 100 %. STL: the plate extruded to
--thickness with the axle hole, watertight. CSV: x_mm,y_mm of the outline.

Examples:
  kinshape export out/design/shape.json --dxf wheel.dxf --svg wheel.svg --axle-diameter 8 --kerf 0.2
  kinshape export shape.json --stl wheel.stl --thickness 10 --label 'GEMS wheel, 10 mm Delrin'";

/// Write files for cutting or printing a shape.
#[derive(Debug, Args)]
#[command(after_long_help = AFTER, after_help = "See --help for units, layers and examples.")]
pub struct ExportArgs {
    /// Shape file (shape.json)
    shape: PathBuf,
    #[arg(long, value_name = "FILE")]
    dxf: Option<PathBuf>,
    #[arg(long, value_name = "FILE")]
    svg: Option<PathBuf>,
    #[arg(long, value_name = "FILE")]
    stl: Option<PathBuf>,
    #[arg(long, value_name = "FILE")]
    csv: Option<PathBuf>,
    /// Axle hole diameter, mm (0 for none)
    #[arg(
        long,
        value_name = "MM",
        default_value_t = 8.0,
        allow_negative_numbers = true
    )]
    axle_diameter: f64,
    /// Cutting kerf, mm (laser ≈ 0.1–0.3, jigsaw ≈ 1.5)
    #[arg(
        long,
        value_name = "MM",
        default_value_t = 0.0,
        allow_negative_numbers = true
    )]
    kerf: f64,
    /// Largest chord deviation from the true curve, mm
    #[arg(
        long,
        value_name = "MM",
        default_value_t = 0.02,
        allow_negative_numbers = true
    )]
    tolerance: f64,
    /// Plate thickness for the STL, mm
    #[arg(
        long,
        value_name = "MM",
        default_value_t = 10.0,
        allow_negative_numbers = true
    )]
    thickness: f64,
    /// Text on the drawing (default: the shape's name)
    #[arg(long)]
    label: Option<String>,
}

pub(crate) fn run(args: ExportArgs) -> Result<()> {
    if args.dxf.is_none() && args.svg.is_none() && args.stl.is_none() && args.csv.is_none() {
        return Err(Error::input(
            "kinshape export",
            "",
            "expected at least one of --dxf, --svg, --stl, --csv",
        ));
    }
    let (shape, file) = read_shape_file(&args.shape)?;
    let label = args
        .label
        .clone()
        .or(file.name)
        .unwrap_or_else(|| args.shape.display().to_string());
    let settings = ExportSettings {
        axle_diameter: args.axle_diameter,
        kerf: args.kerf,
        tolerance: args.tolerance,
        thickness: args.thickness,
        label: label.clone(),
    };
    let cut = cut(&shape, &settings).map_err(|e| e.within("kinshape export", ""))?;
    if args.stl.is_some() && cut.hole_radius <= 0.0 {
        return Err(Error::input(
            "--axle-diameter",
            "",
            "the STL needs an axle hole (> 0 mm)",
        ));
    }
    let domain = Shape::<f64>::domain(&shape);
    let notes = vec![
        format!("R {:.2}–{:.2} mm over θ {:.3}–{:.3} rad; axle Ø {} mm; kerf {} mm; chord tolerance {} mm", cut.min_radius, cut.cut_points.iter().map(|p| p[0].hypot(p[1])).fold(0.0, f64::max), domain.from, domain.to, args.axle_diameter, args.kerf, args.tolerance),
        format!("area {:.1} mm²; {} outline vertices; kinshape", polygon_area(&cut.cut_points), cut.cut_points.len()),
    ];
    // Build everything before writing anything.
    let mut output = Output::files();
    if let Some(p) = &args.dxf {
        output.add(p, dxf_bytes(&cut, &label)?);
    }
    if let Some(p) = &args.svg {
        output.add(p, stencil(&cut, &label, &notes));
    }
    if let Some(p) = &args.stl {
        output.add(p, stl::stl_bytes(&stl::solid(&cut, args.thickness), &label));
    }
    if let Some(p) = &args.csv {
        output.add(p, outline_csv(&cut));
    }
    let written: Vec<String> = output.names().map(|p| p.display().to_string()).collect();
    output.publish()?;
    for path in written {
        println!("wrote {path}");
    }
    println!(
        "outline: {} vertices, chord deviation ≤ {} mm, R min {:.2} mm, axle hole Ø {:.2} mm",
        cut.cut_points.len(),
        args.tolerance,
        cut.min_radius,
        2.0 * cut.hole_radius
    );
    Ok(())
}
