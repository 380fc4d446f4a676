//! Files for making: DXF and SVG at 1:1 scale for cutting, STL for printing,
//! CSV of the outline. Millimetres throughout.

pub mod arrow;
mod cut;
pub mod dxf;
pub mod hub;
pub mod outline;
mod settings;
pub mod spec;
pub mod stl;
pub mod svg;

use crate::error::{field_error, Result};
use crate::shape::AnyShape;
pub use arrow::{Arrow, Travel};
pub use cut::{cut, Cut};
pub use settings::{
    default_hub_radius, ExportSettings, DEFAULT_AXLE_MM, DEFAULT_THICKNESS_MM,
    DEFAULT_TOLERANCE_MM, MAX_AXLE_MM, MAX_KERF_MM, MAX_THICKNESS_MM, MIN_WALL_MM,
};
pub use spec::ExportSpec;

/// CSV of the cut outline, x and y in mm.
pub fn outline_csv(cut: &Cut) -> String {
    let mut out = String::from("x_mm,y_mm\n");
    for p in &cut.cut_points {
        out.push_str(&format!("{:.6},{:.6}\n", p[0], p[1]));
    }
    out
}

/// The lines printed under the stencil's label. Every length is the
/// cutter's path (kerf applied), as drawn; the wall is the part's.
pub fn notes(shape: &AnyShape, cut: &Cut, s: &ExportSettings) -> Vec<String> {
    let domain = crate::shape::Shape::<f64>::domain(shape);
    let [r_lo, r_hi] = cut.path_radii;
    let hole = if cut.hole_radius > 0.0 {
        format!(
            "hole Ø {:.2} mm for a Ø {} mm axle",
            2.0 * cut.hole_radius,
            crate::error::short_number(s.axle_diameter)
        )
    } else {
        "no axle hole".to_string()
    };
    let hub = if cut.hub_radius > 0.0 {
        format!("; hub R {:.2} mm", cut.hub_radius + 0.5 * cut.kerf)
    } else {
        String::new()
    };
    let wall = if cut.hole_radius > 0.0 {
        format!("part's wall round the hole ≥ {:.2} mm; ", cut.wall)
    } else {
        String::new()
    };
    vec![
        format!(
            "cutter path (kerf {} mm applied): R {r_lo:.2}–{r_hi:.2} mm over θ {:.3}–{:.3} rad; {hole}{hub}",
            crate::error::short_number(s.kerf),
            domain.from,
            domain.to
        ),
        format!(
            "{wall}area {:.1} mm²; {} outline vertices; chord tolerance {} mm; kinshape",
            outline::polygon_area(&cut.cut_points),
            cut.cut_points.len(),
            crate::error::short_number(s.tolerance)
        ),
        "the arrow points the way of travel when the rim beside it is on the ground".to_string(),
    ]
}

/// Where each export goes (None: not made).
#[derive(Debug, Clone, Default)]
pub struct ExportPaths {
    /// The DXF file (laser and CAD).
    pub dxf: Option<std::path::PathBuf>,
    /// The SVG drawing at 1:1.
    pub svg: Option<std::path::PathBuf>,
    /// The STL plate (3D printing).
    pub stl: Option<std::path::PathBuf>,
    /// The outline as CSV (x, y mm).
    pub csv: Option<std::path::PathBuf>,
}

/// Every file asked for in `paths`, built before any is written and held
/// in an [`Output`](crate::output::Output) of loose files, with the cut
/// geometry. Errors name the setting (`tolerance`, `axle_diameter`), which
/// the command line reports as its flag.
pub fn export_files(
    shape: &AnyShape,
    settings: &ExportSettings,
    paths: &ExportPaths,
) -> Result<(crate::output::Output, Cut)> {
    if paths.dxf.is_none() && paths.svg.is_none() && paths.stl.is_none() && paths.csv.is_none() {
        return Err(field_error(
            "",
            "expected at least one output path (dxf, svg, stl or csv)",
        ));
    }
    let cut = cut(shape, settings)?;
    let notes = notes(shape, &cut, settings);
    let mut output = crate::output::Output::files();
    if let Some(p) = &paths.dxf {
        output.add_labelled("dxf", p, dxf::dxf_bytes(&cut, &settings.label)?);
    }
    if let Some(p) = &paths.svg {
        output.add_labelled("svg", p, svg::stencil(&cut, &settings.label, &notes));
    }
    if let Some(p) = &paths.stl {
        output.add_labelled(
            "stl",
            p,
            stl::stl_bytes(&stl::solid(&cut, settings.thickness)?, &settings.label),
        );
    }
    if let Some(p) = &paths.csv {
        output.add_labelled("csv", p, outline_csv(&cut));
    }
    Ok((output, cut))
}
