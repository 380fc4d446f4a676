//! What an export makes ([`ExportSettings`]) and the limits and defaults of
//! its settings: the leaf the cut geometry and the file specification share.

use super::arrow::Travel;
use crate::error::{field_error, Result};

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
