//! What a design's constraint groups bound (and, from the file schema, what
//! unit its error is in): the enums the solver's generic groups and
//! residuals are read back through.

use serde::{Serialize, Serializer};

use crate::spec::design::ConstraintSpec;

pub use crate::spec::error_unit::ErrorUnit;

/// One constraint group of a design, with its limit as written (SI units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ConstraintKind {
    /// R ≥ r_min, m.
    RMin(f64),
    /// R ≤ r_max, m.
    RMax(f64),
    /// (R² + 2R'² − RR'')/R² ≥ margin.
    Convex(f64),
    /// Radius of curvature ≥ the tool's radius, m.
    MinCurvatureRadius(f64),
    /// Plate mass ≤ max, kg.
    MaxMass(f64),
    /// R = r at θ (an equality), both SI.
    FixedRadius {
        /// The angle, rad.
        theta: f64,
        /// The radius, m.
        r: f64,
    },
}

/// The unit a constraint's physical value and limit are reported in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ConstraintUnit {
    /// Millimetres.
    Mm,
    /// Kilograms.
    Kg,
    /// A dimensionless ratio.
    Ratio,
}

impl ConstraintUnit {
    /// As written in summary.json: "mm", "kg" or "1".
    pub fn as_str(self) -> &'static str {
        match self {
            ConstraintUnit::Mm => "mm",
            ConstraintUnit::Kg => "kg",
            ConstraintUnit::Ratio => "1",
        }
    }
}

impl Serialize for ConstraintUnit {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.as_str())
    }
}

impl ConstraintKind {
    /// The inequality groups of a validated constraint section, in the
    /// order the solver's groups are built.
    pub fn inequalities(c: &ConstraintSpec) -> Vec<ConstraintKind> {
        let mut out = Vec::new();
        out.extend(c.r_min.map(ConstraintKind::RMin));
        out.extend(c.r_max.map(ConstraintKind::RMax));
        if c.convex {
            out.push(ConstraintKind::Convex(c.convexity_margin));
        }
        out.extend(
            c.min_curvature_radius
                .map(ConstraintKind::MinCurvatureRadius),
        );
        out.extend(c.max_mass.map(ConstraintKind::MaxMass));
        out
    }

    /// The equality constraints (fixed radii), in order.
    pub fn equalities(c: &ConstraintSpec) -> Vec<ConstraintKind> {
        c.fixed_radii
            .iter()
            .map(|f| ConstraintKind::FixedRadius {
                theta: f.theta,
                r: f.r,
            })
            .collect()
    }

    /// The group's name as in problem files (`r_min`, `convex`, …);
    /// fixed radii are named by their index where reported.
    pub fn name(self) -> &'static str {
        match self {
            ConstraintKind::RMin(_) => "r_min",
            ConstraintKind::RMax(_) => "r_max",
            ConstraintKind::Convex(_) => "convex",
            ConstraintKind::MinCurvatureRadius(_) => "min_curvature_radius",
            ConstraintKind::MaxMass(_) => "max_mass",
            ConstraintKind::FixedRadius { .. } => "fixed_radius",
        }
    }

    /// What it bounds, in words.
    pub fn quantity(self) -> &'static str {
        match self {
            ConstraintKind::RMin(_) => "smallest radius",
            ConstraintKind::RMax(_) => "largest radius",
            ConstraintKind::Convex(_) => "convexity (R² + 2R'² − R R'')/R²",
            ConstraintKind::MinCurvatureRadius(_) => "radius of curvature where tightest",
            ConstraintKind::MaxMass(_) => "plate mass",
            ConstraintKind::FixedRadius { .. } => "fixed radius",
        }
    }

    /// The unit of its physical value and limit.
    pub fn unit(self) -> ConstraintUnit {
        match self {
            ConstraintKind::Convex(_) => ConstraintUnit::Ratio,
            ConstraintKind::MaxMass(_) => ConstraintUnit::Kg,
            _ => ConstraintUnit::Mm,
        }
    }

    /// Its limit, in [`ConstraintKind::unit`].
    pub fn limit(self) -> f64 {
        match self {
            ConstraintKind::RMin(r)
            | ConstraintKind::RMax(r)
            | ConstraintKind::MinCurvatureRadius(r)
            | ConstraintKind::FixedRadius { r, .. } => r * 1e3,
            ConstraintKind::Convex(margin) => margin,
            ConstraintKind::MaxMass(m) => m,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kinds_follow_the_section_in_group_order() {
        let c = ConstraintSpec {
            r_min: Some(0.02),
            max_mass: Some(1.5),
            convex: true,
            convexity_margin: 0.1,
            ..Default::default()
        };
        let kinds = ConstraintKind::inequalities(&c);
        let names: Vec<_> = kinds.iter().map(|k| k.name()).collect();
        assert_eq!(names, ["r_min", "convex", "max_mass"]);
        assert_eq!(kinds[0].limit(), 20.0);
        assert_eq!(kinds[2].unit().as_str(), "kg");
    }
}
