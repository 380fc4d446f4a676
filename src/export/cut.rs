//! The cut geometry ([`Cut`]) built from a shape and the settings: what every
//! file format draws, so each of them imports it.

use super::arrow::{self, Arrow};
use super::hub;
use super::outline::{self, min_radius_mm, offset, outline, Outline};
use super::settings::{
    check_range, default_hub_radius, ExportSettings, MAX_AXLE_MM, MAX_KERF_MM, MAX_THICKNESS_MM,
    MIN_WALL_MM,
};
use crate::error::{field_error, Result};
use crate::shape::AnyShape;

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
