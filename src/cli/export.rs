//! `kinshape export`: DXF, SVG, STL and CSV for making a shape.

use std::path::{Path, PathBuf};

use clap::Args;

use crate::error::{Error, Result};
use crate::export::{export_files, Cut, ExportPaths, ExportSettings, Travel, MIN_WALL_MM};
use crate::shape::read_shape_file;

const AFTER: &str = r#"All lengths in mm. The outline is the polar curve sampled so that no chord strays more
than --tolerance from it, closed by the radial edge(s) of a shape that does not close over a
turn. --kerf moves the outline out and the axle hole in by half the kerf, so the part comes out
at its true size; every radius printed on the drawings is the cutter's path (kerf applied).

Hub: a sector (a range of less than a turn, like a crutch tip) has two radial edges that meet
at the axle, where the hole would cut through the outline. It gets a hub: a boss of radius
--hub-radius round the hole, joined to the outline (the radial edges stop at the hub, its arc
runs round the rest of the turn), inside the smallest rolling radius so the rolling edge is
unchanged. The default radius is the axle's diameter (a boss twice the axle's size) and at
least the hole's radius + 1 mm. The part's wall round the hole, radial edges included, must be
at least 1 mm, or export refuses and says what the wall would be.

Travel: an arrow along the rim (MARK layer, blue on the SVG) points the way the part travels
when the rim beside it is on the ground, whichever face is up: by default the way the contact
angle rises (from the range's start to its end); --travel falling for a shape that rolls back.

DXF: R2000, $INSUNITS = 4 (mm), $MEASUREMENT = 1 (metric); layer CUT holds the closed
LWPOLYLINE outline (hub included) and the axle CIRCLE; layer MARK the centre cross, the travel
arrow and the label. SVG: a 1:1 stencil (width, height and viewBox in mm) with a 50 mm scale
bar: print it at 100 %. STL: binary, the plate extruded to its thickness with the axle hole
through it, watertight. CSV: x_mm,y_mm of the cutter's outline.

--problem FILE: the STL is as thick as the problem's plate, and the problem's optional
`export` section gives defaults for the flags (mm): {"export": {"axle_diameter": 8,
"hub_radius": 10, "kerf": 0.2, "tolerance": 0.02, "thickness": 10, "travel": "rising"}}.
Flags given on the command line win.

Existing files are not replaced without --force; every file is written, or none.

Examples:
  kinshape export out/design/shape.json --dxf wheel.dxf --svg wheel.svg --axle-diameter 8 --kerf 0.2
  kinshape export out/design/shape.json --stl wheel.stl --problem problem.json
  kinshape export tip.json --dxf tip.dxf --svg tip.svg --stl tip.stl --hub-radius 10
  kinshape export shape.json --stl wheel.stl --thickness 10 --label 'GEMS wheel, 10 mm Delrin'"#;

/// The direction of travel, as a flag value.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
enum TravelFlag {
    /// The contact angle rises (from the range's start to its end)
    Rising,
    /// The contact angle falls
    Falling,
}

/// Write files for cutting or printing a shape.
#[derive(Debug, Args)]
#[command(after_long_help = AFTER, after_help = "See --help for the hub, units, layers and examples.")]
pub struct ExportArgs {
    /// Shape file (shape.json, as `shape` or `design` writes it)
    shape: PathBuf,
    /// DXF for a laser cutter or CAD: R2000, mm; layers CUT (outline, hole) and MARK (centre, travel arrow, label)
    #[arg(long, value_name = "FILE")]
    dxf: Option<PathBuf>,
    /// SVG stencil at 1:1 (width, height and viewBox in mm): print at 100 %
    #[arg(long, value_name = "FILE")]
    svg: Option<PathBuf>,
    /// STL plate for 3D printing (binary, mm), --thickness mm thick, with the axle hole through it
    #[arg(long, value_name = "FILE")]
    stl: Option<PathBuf>,
    /// CSV of the cutter's outline: x_mm,y_mm
    #[arg(long, value_name = "FILE")]
    csv: Option<PathBuf>,
    /// Axle hole diameter, mm (0 for none) [default: 8]
    #[arg(long, value_name = "MM", allow_negative_numbers = true)]
    axle_diameter: Option<f64>,
    /// Radius of the hub round the axle hole of a sector (radial edges meeting at the axle), mm; 0 for none [default: the axle's diameter, at least hole radius + 1 mm]
    #[arg(long, value_name = "MM", allow_negative_numbers = true)]
    hub_radius: Option<f64>,
    /// Cutting kerf, mm (laser ≈ 0.1–0.3, jigsaw ≈ 1.5): outline out, hole in by half [default: 0]
    #[arg(long, value_name = "MM", allow_negative_numbers = true)]
    kerf: Option<f64>,
    /// Largest chord deviation from the true curve, mm [default: 0.02]
    #[arg(long, value_name = "MM", allow_negative_numbers = true)]
    tolerance: Option<f64>,
    /// STL plate thickness, mm [default: the --problem's export section's or plate's, else 10]
    #[arg(long, value_name = "MM", allow_negative_numbers = true)]
    thickness: Option<f64>,
    /// Problem file: its plate's thickness (m) sets the STL's, its `export` section (mm) the defaults of these flags
    #[arg(long, value_name = "FILE")]
    problem: Option<PathBuf>,
    /// Which way the part rolls, for the travel arrow [default: rising]
    #[arg(long, value_enum)]
    travel: Option<TravelFlag>,
    /// Text on the drawing (default: the shape's name)
    #[arg(long)]
    label: Option<String>,
    /// Replace files that exist
    #[arg(long)]
    force: bool,
}

/// The settings: the flags', else the problem's `export` section's, else
/// (thickness) its plate's, else the defaults; and where the thickness came
/// from, for the summary line.
fn settings(args: &ExportArgs, label: String) -> Result<(ExportSettings, String)> {
    let mut s = ExportSettings {
        label,
        ..ExportSettings::default()
    };
    let mut thickness_from = "the default".to_string();
    if let Some(path) = &args.problem {
        let origin = path.display().to_string();
        let spec: crate::problem::ProblemSpec = crate::io::read_json(path)?;
        match spec.plate.build().map_err(|e| e.within(&origin, "plate"))? {
            crate::plate::Plate::Uniform { thickness, .. } => {
                s.thickness = thickness * 1000.0;
                thickness_from = format!("{origin}'s plate");
            }
            crate::plate::Plate::Given { .. } => {
                thickness_from = format!(
                    "the default: {origin}'s plate gives mass and inertia, not a thickness"
                );
            }
        }
        if let Some(export) = &spec.export {
            export.check().map_err(|e| e.within(&origin, "export"))?;
            if export.thickness.is_some() {
                thickness_from = format!("{origin}'s export section");
            }
            s = export.apply(s);
        }
        if s.thickness > crate::export::MAX_THICKNESS_MM {
            return Err(Error::input(
                &origin,
                "plate.thickness",
                format!(
                    "a {} mm plate is thicker than an STL may be ({} mm); give --thickness",
                    s.thickness,
                    crate::export::MAX_THICKNESS_MM
                ),
            ));
        }
    }
    if let Some(t) = args.thickness {
        s.thickness = t;
        thickness_from = "--thickness".into();
    }
    s.axle_diameter = args.axle_diameter.unwrap_or(s.axle_diameter);
    s.hub_radius = args.hub_radius.or(s.hub_radius);
    s.kerf = args.kerf.unwrap_or(s.kerf);
    s.tolerance = args.tolerance.unwrap_or(s.tolerance);
    if let Some(t) = args.travel {
        s.travel = match t {
            TravelFlag::Rising => Travel::Rising,
            TravelFlag::Falling => Travel::Falling,
        };
    }
    Ok((s, thickness_from))
}

/// Refuse, before any work, to replace a file without `--force`.
fn refuse_existing(paths: &ExportPaths, force: bool) -> Result<()> {
    let all = [&paths.dxf, &paths.svg, &paths.stl, &paths.csv];
    for path in all.into_iter().flatten() {
        if !force && Path::new(path).exists() {
            return Err(Error::input(
                path.display().to_string(),
                "",
                "exists; pass --force to replace it, or choose another name (nothing was written)",
            ));
        }
    }
    Ok(())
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
    refuse_existing(&paths, args.force)?;
    let (shape, file) = read_shape_file(&args.shape)?;
    let label = args
        .label
        .clone()
        .or(file.name)
        .unwrap_or_else(|| args.shape.display().to_string());
    let (settings, thickness_from) = settings(&args, label)?;
    let (output, cut) = export_files(&shape, &settings, &paths).map_err(|e| match e {
        // Flags name themselves; anything else is about the shape file.
        Error::Input(mut i) if i.field.is_empty() => {
            i.origin = args.shape.display().to_string();
            Error::Input(i)
        }
        other => super::arguments::with_flags::<ExportArgs>(other),
    })?;
    let written: Vec<String> = output.names().map(|p| p.display().to_string()).collect();
    output.publish()?;
    for path in written {
        println!("wrote {path}");
    }
    print_summary(&cut, &settings);
    if paths.stl.is_some() {
        println!(
            "STL plate {} mm thick (from {thickness_from})",
            settings.thickness
        );
    }
    Ok(())
}

/// What was cut, in the cutter's numbers (kerf applied) and the part's wall.
fn print_summary(cut: &Cut, s: &ExportSettings) {
    let [lo, hi] = cut.path_radii;
    println!(
        "outline: {} vertices, chord deviation ≤ {} mm; cutter path (kerf {} mm) R {lo:.2}–{hi:.2} mm",
        cut.cut_points.len(),
        s.tolerance,
        s.kerf
    );
    if cut.hole_radius > 0.0 {
        println!(
            "axle hole: cut Ø {:.2} mm for a Ø {} mm axle; part's wall round it ≥ {:.2} mm (at least {MIN_WALL_MM} mm)",
            2.0 * cut.hole_radius,
            s.axle_diameter,
            cut.wall
        );
    } else {
        println!("axle hole: none");
    }
    if cut.hub_radius > 0.0 {
        println!(
            "hub: radius {:.2} mm (cut at {:.2} mm), adds {:.1} mm² outside the sector",
            cut.hub_radius,
            cut.hub_radius + 0.5 * cut.kerf,
            cut.hub_area
        );
    }
}
