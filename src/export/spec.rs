//! The `export` section of a problem file: the making settings that belong
//! with a design (its axle, hub, kerf…), all optional, in mm. The command
//! line's flags override them; [`ExportSettings::default`] fills the rest.

use serde::{Deserialize, Serialize};

use super::arrow::Travel;
use super::settings::{check_range, ExportSettings, MAX_AXLE_MM, MAX_KERF_MM, MAX_THICKNESS_MM};
use crate::error::Result;

/// Export settings as a problem file gives them (every field optional, mm).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExportSpec {
    /// Axle hole diameter, mm (0: none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub axle_diameter: Option<f64>,
    /// Hub radius round a sector's axle hole, mm (0: none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hub_radius: Option<f64>,
    /// Cutting kerf, mm.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kerf: Option<f64>,
    /// Chord tolerance, mm.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tolerance: Option<f64>,
    /// STL thickness, mm (default: the plate's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub thickness: Option<f64>,
    /// Which way the part rolls: `rising` or `falling`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub travel: Option<Travel>,
}

impl ExportSpec {
    /// Check each value's range (errors name the field: wrap them with the
    /// file and `export`).
    pub fn check(&self) -> Result<()> {
        let ranges = [
            (self.axle_diameter, "axle_diameter", MAX_AXLE_MM),
            (self.hub_radius, "hub_radius", MAX_AXLE_MM),
            (self.kerf, "kerf", MAX_KERF_MM),
        ];
        for (value, name, max) in ranges {
            if let Some(v) = value {
                check_range(v, name, max)?;
            }
        }
        if let Some(t) = self.tolerance {
            crate::error::positive_at_most(t, "tolerance", "mm", 1000.0)?;
        }
        if let Some(t) = self.thickness {
            crate::error::positive_at_most(t, "thickness", "mm", MAX_THICKNESS_MM)?;
        }
        Ok(())
    }

    /// `settings` with every value this section gives put in.
    pub fn apply(&self, mut settings: ExportSettings) -> ExportSettings {
        if let Some(v) = self.axle_diameter {
            settings.axle_diameter = v;
        }
        if let Some(v) = self.hub_radius {
            settings.hub_radius = Some(v);
        }
        if let Some(v) = self.kerf {
            settings.kerf = v;
        }
        if let Some(v) = self.tolerance {
            settings.tolerance = v;
        }
        if let Some(v) = self.thickness {
            settings.thickness = v;
        }
        if let Some(v) = self.travel {
            settings.travel = v;
        }
        settings
    }
}
