//! `kinshape export`: DXF, SVG, STL and CSV for making a shape.

use std::path::PathBuf;

use clap::Args;

use crate::error::{Error, Result};
use crate::export::{export_files, ExportPaths, ExportSettings};
use crate::shape::read_shape_file;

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
    let paths = ExportPaths {
        dxf: args.dxf.clone(),
        svg: args.svg.clone(),
        stl: args.stl.clone(),
        csv: args.csv.clone(),
    };
    if paths.dxf.is_none() && paths.svg.is_none() && paths.stl.is_none() && paths.csv.is_none() {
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
        label,
    };
    let (output, cut) = export_files(&shape, &settings, &paths).map_err(|e| match e {
        // Flags name themselves; anything else is about the shape file.
        Error::Input(mut i) if i.field.is_empty() => {
            i.origin = args.shape.display().to_string();
            Error::Input(i)
        }
        Error::Input(mut i) => {
            i.origin = super::flag(&std::mem::take(&mut i.field));
            Error::Input(i)
        }
        other => other,
    })?;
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
