//! Files for making: DXF and SVG at 1:1 scale for cutting, STL for printing,
//! CSV of the outline. Millimetres throughout.

pub mod arrow;
pub mod dxf;
pub mod hub;
pub mod outline;
pub mod spec;
pub mod stl;
pub mod svg;

use crate::error::{field_error, Result};
use crate::shape::AnyShape;
pub use arrow::{Arrow, Travel};
use outline::{min_radius_mm, offset, outline, Outline};
pub use spec::ExportSpec;

/// Widest kerf accepted, mm.
pub const MAX_KERF_MM: f64 = 10.0;
/// Largest axle hole (and hub) accepted, mm.
pub const MAX_AXLE_MM: f64 = 1000.0;
/// Thickest STL plate accepted, mm (STL stores f32 coordinates).
pub const MAX_THICKNESS_MM: f64 = 1000.0;
/// Thinnest wall accepted between the axle hole and the outline, mm.
pub const MIN_WALL_MM: f64 = 1.0;
/// The axle hole's diameter unless told otherwise, mm.
pub const DEFAULT_AXLE_MM: f64 = 8.0;
/// The chord tolerance unless told otherwise, mm.
pub const DEFAULT_TOLERANCE_MM: f64 = 0.02;
/// The STL plate's thickness when neither the user nor a problem's plate
/// gives one, mm.
pub const DEFAULT_THICKNESS_MM: f64 = 10.0;

/// What to make. [`ExportSettings::default`] holds the defaults every
/// caller (command line, Python, batch) starts from.
#[derive(Debug, Clone, PartialEq)]
pub struct ExportSettings {
    /// Axle hole diameter, mm (0: none).
    pub axle_diameter: f64,
    /// Radius of the hub a sector gets around its axle hole, mm (0: none;
    /// None: [`default_hub_radius`]). Only sectors, whose radial edges meet
    /// at the axle, need one; other outlines ignore it.
    pub hub_radius: Option<f64>,
    /// Cutting kerf, mm: the outline moves out by half, the hole in by half.
    pub kerf: f64,
    /// Largest chord deviation from the true curve, mm.
    pub tolerance: f64,
    /// Plate thickness for the STL, mm.
    pub thickness: f64,
    /// Which way the part rolls (the travel arrow).
    pub travel: Travel,
    /// A label written into the DXF, SVG and STL files.
    pub label: String,
}

impl Default for ExportSettings {
    fn default() -> Self {
        ExportSettings {
            axle_diameter: DEFAULT_AXLE_MM,
            hub_radius: None,
            kerf: 0.0,
            tolerance: DEFAULT_TOLERANCE_MM,
            thickness: DEFAULT_THICKNESS_MM,
            travel: Travel::default(),
            label: "kinshape".into(),
        }
    }
}

/// The hub a sector gets unless told otherwise: as large in radius as the
/// axle is in diameter (a boss twice the axle's size, a wall of half the
/// axle), and never a wall under [`MIN_WALL_MM`]; none without a hole.
pub fn default_hub_radius(axle_diameter: f64) -> f64 {
    if axle_diameter > 0.0 {
        axle_diameter.max(0.5 * axle_diameter + MIN_WALL_MM)
    } else {
        0.0
    }
}

/// The cut geometry: the part's outline, the path the cutter follows (kerf
/// applied), the hole, hub, wall and travel arrow.
#[derive(Debug, Clone)]
pub struct Cut {
    /// The part's outline before kerf (with its hub, if any).
    pub outline: Outline,
    /// The outline the cutter follows (kerf applied), mm.
    pub cut_points: Vec<[f64; 2]>,
    /// Radius of the axle hole the cutter follows, mm (0: no hole).
    pub hole_radius: f64,
    /// The part's hub radius, mm (0: no hub).
    pub hub_radius: f64,
    /// Area the hub adds outside the sector, mm² (not in the design's plate).
    pub hub_area: f64,
    /// The part's thinnest wall between the axle hole and the outline, mm
    /// (radial edges and hub included; with no hole, the outline's distance
    /// from the axle).
    pub wall: f64,
    /// Smallest radius of the rolling curve, part size, mm.
    pub min_radius: f64,
    /// Smallest and largest radius of the cutter's path along the rolling
    /// curve, mm (kerf applied, as every number printed on the drawings).
    pub path_radii: [f64; 2],
    /// The kerf, mm.
    pub kerf: f64,
    /// The travel arrow, on the marking layer.
    pub arrow: Arrow,
}

pub(crate) fn check_range(value: f64, name: &str, max: f64) -> Result<()> {
    if value.is_finite() && (0.0..=max).contains(&value) {
        Ok(())
    } else {
        Err(field_error(
            name,
            format!(
                "expected 0 ≤ value ≤ {max} mm, got {}",
                crate::error::short_number(value)
            ),
        ))
    }
}

/// The cutter's hole radius: the axle's less half the kerf.
fn hole_radius(s: &ExportSettings) -> Result<f64> {
    if s.axle_diameter <= 0.0 {
        return Ok(0.0);
    }
    let r = 0.5 * (s.axle_diameter - s.kerf);
    if r <= 0.0 {
        return Err(field_error(
            "kerf",
            format!(
                "a kerf of {} mm leaves no axle hole of {} mm",
                s.kerf, s.axle_diameter
            ),
        ));
    }
    Ok(r)
}

/// Validate the settings against the shape and build the cut geometry.
pub fn cut(shape: &AnyShape, s: &ExportSettings) -> Result<Cut> {
    check_range(s.kerf, "kerf", MAX_KERF_MM)?;
    check_range(s.axle_diameter, "axle_diameter", MAX_AXLE_MM)?;
    if let Some(h) = s.hub_radius {
        check_range(h, "hub_radius", MAX_AXLE_MM)?;
    }
    crate::error::positive_at_most(s.thickness, "thickness", "mm", MAX_THICKNESS_MM)?;
    let curve = outline(shape, s.tolerance)?;
    let min_radius = min_radius_mm(shape);
    let hole = hole_radius(s)?;
    let sector = hub::needs_hub(&curve);
    let hub_radius = match (sector, s.hub_radius) {
        (false, _) => 0.0,
        (true, Some(h)) => h,
        (true, None) => default_hub_radius(s.axle_diameter),
    };
    let part = if hub_radius > 0.0 {
        hub::with_hub(&curve, hub_radius, min_radius)?
    } else {
        curve.clone()
    };
    let hub_area = outline::polygon_area(&part.points) - outline::polygon_area(&curve.points);
    // The part's wall: from the part's hole (the axle's size) to its outline.
    let wall = hub::axle_distance(&part.points) - 0.5 * s.axle_diameter;
    hub::check_wall(wall, 0.5 * s.axle_diameter, hub_radius, MIN_WALL_MM, sector)?;
    let cut_points = offset(&part.points, 0.5 * s.kerf);
    let path_radii = cut_points
        .iter()
        .zip(&part.angles)
        .filter(|(_, a)| a.is_some())
        .map(|(p, _)| p[0].hypot(p[1]))
        .fold([f64::MAX, 0.0], |[lo, hi], r| [lo.min(r), hi.max(r)]);
    Ok(Cut {
        outline: part,
        cut_points,
        hole_radius: hole,
        hub_radius,
        hub_area,
        wall,
        min_radius,
        path_radii,
        kerf: s.kerf,
        arrow: arrow::arrow(shape, s.travel),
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
