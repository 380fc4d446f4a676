//! Files for making: DXF and SVG at 1:1 scale for cutting, STL for printing,
//! CSV of the outline. Millimetres throughout.

pub mod dxf;
pub mod outline;
pub mod stl;
pub mod svg;

use crate::error::{field_error, Result};
use crate::shape::AnyShape;
use outline::{min_radius_mm, offset, outline, Outline};

/// Widest kerf accepted, mm.
pub const MAX_KERF_MM: f64 = 10.0;
/// Largest axle hole accepted, mm.
pub const MAX_AXLE_MM: f64 = 1000.0;
/// Thickest STL plate accepted, mm (STL stores f32 coordinates).
pub const MAX_THICKNESS_MM: f64 = 1000.0;

/// What to make.
#[derive(Debug, Clone)]
pub struct ExportSettings {
    /// Axle hole diameter, mm (0: none).
    pub axle_diameter: f64,
    /// Cutting kerf, mm: the outline moves out by half, the hole in by half.
    pub kerf: f64,
    /// Largest chord deviation from the true curve, mm.
    pub tolerance: f64,
    /// Plate thickness for the STL, mm.
    pub thickness: f64,
    /// A label written into the DXF, SVG and STL files.
    pub label: String,
}

/// The cut geometry: outline (with kerf), hole radius (with kerf), and the
/// outline before kerf (for reports and tests).
#[derive(Debug, Clone)]
pub struct Cut {
    /// The outline before kerf.
    pub outline: Outline,
    /// The outline the cutter follows (kerf applied), mm.
    pub cut_points: Vec<[f64; 2]>,
    /// Radius of the axle hole the cutter follows, mm (0: no hole).
    pub hole_radius: f64,
    /// Smallest radius of the outline, mm.
    pub min_radius: f64,
}

/// Validate the settings against the shape and build the cut geometry.
pub fn cut(shape: &AnyShape, s: &ExportSettings) -> Result<Cut> {
    for (value, name, max) in [
        (s.kerf, "kerf", MAX_KERF_MM),
        (s.axle_diameter, "axle_diameter", MAX_AXLE_MM),
    ] {
        if !(value.is_finite() && (0.0..=max).contains(&value)) {
            return Err(field_error(
                name,
                format!(
                    "expected 0 ≤ value ≤ {max} mm, got {}",
                    crate::error::short_number(value)
                ),
            ));
        }
    }
    crate::error::positive_at_most(s.thickness, "thickness", "mm", MAX_THICKNESS_MM)?;
    let outline = outline(shape, s.tolerance)?;
    let min_radius = min_radius_mm(shape);
    let hole_radius = if s.axle_diameter > 0.0 {
        0.5 * (s.axle_diameter - s.kerf)
    } else {
        0.0
    };
    if s.axle_diameter > 0.0 && hole_radius <= 0.0 {
        return Err(field_error(
            "kerf",
            format!(
                "a kerf of {} mm leaves no axle hole of {} mm",
                s.kerf, s.axle_diameter
            ),
        ));
    }
    if hole_radius + 1.0 > min_radius {
        return Err(field_error("axle_diameter", format!("an axle hole of {} mm needs R ≥ {:.2} mm everywhere (1 mm wall); the shape's smallest radius is {min_radius:.2} mm", s.axle_diameter, hole_radius + 1.0)));
    }
    let cut_points = offset(&outline.points, 0.5 * s.kerf);
    Ok(Cut {
        outline,
        cut_points,
        hole_radius,
        min_radius,
    })
}

/// CSV of the cut outline, x and y in mm.
pub fn outline_csv(cut: &Cut) -> String {
    let mut out = String::from("x_mm,y_mm\n");
    for p in &cut.cut_points {
        out.push_str(&format!("{:.6},{:.6}\n", p[0], p[1]));
    }
    out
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
    if paths.stl.is_some() && cut.hole_radius <= 0.0 {
        return Err(field_error(
            "axle_diameter",
            "the STL needs an axle hole (> 0 mm)",
        ));
    }
    let domain = crate::shape::Shape::<f64>::domain(shape);
    let r_max = cut
        .cut_points
        .iter()
        .map(|p| p[0].hypot(p[1]))
        .fold(0.0, f64::max);
    let notes = vec![
        format!(
            "R {:.2}–{r_max:.2} mm over θ {:.3}–{:.3} rad; axle Ø {} mm; kerf {} mm; chord tolerance {} mm",
            cut.min_radius, domain.from, domain.to, settings.axle_diameter, settings.kerf, settings.tolerance
        ),
        format!(
            "area {:.1} mm²; {} outline vertices; kinshape",
            outline::polygon_area(&cut.cut_points),
            cut.cut_points.len()
        ),
    ];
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
            stl::stl_bytes(&stl::solid(&cut, settings.thickness), &settings.label),
        );
    }
    if let Some(p) = &paths.csv {
        output.add_labelled("csv", p, outline_csv(&cut));
    }
    Ok((output, cut))
}
