//! What a design's constraint groups bound and what unit its error is in:
//! the enums the solver's generic groups and residuals are read back through.

use serde::{Serialize, Serializer};

use crate::spec::design::{Channel, ConstraintSpec};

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

/// The unit of a design's RMS target error.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ErrorUnit {
    /// Travel, m.
    Metre,
    /// Speed, m/s.
    MetrePerSecond,
    /// Acceleration, m/s².
    MetrePerSecond2,
    /// An angle, rad.
    Radian,
    /// Angular speed, rad/s.
    RadianPerSecond,
    /// Angular acceleration, rad/s².
    RadianPerSecond2,
    /// The static force ratio Fr/Fv.
    ForceRatio,
    /// Targets of several units or weights: each residual in its SI unit
    /// times its weight.
    Weighted,
}

impl ErrorUnit {
    /// A channel's SI unit.
    pub fn of(channel: Channel) -> ErrorUnit {
        match channel {
            Channel::X => ErrorUnit::Metre,
            Channel::V => ErrorUnit::MetrePerSecond,
            Channel::A => ErrorUnit::MetrePerSecond2,
            Channel::Theta | Channel::Phi => ErrorUnit::Radian,
            Channel::Omega => ErrorUnit::RadianPerSecond,
            Channel::ThetaDdot => ErrorUnit::RadianPerSecond2,
        }
    }

    /// As written in summary.json's `rms_unit`.
    pub fn as_str(self) -> &'static str {
        match self {
            ErrorUnit::Metre => "m",
            ErrorUnit::MetrePerSecond => "m/s",
            ErrorUnit::MetrePerSecond2 => "m/s²",
            ErrorUnit::Radian => "rad",
            ErrorUnit::RadianPerSecond => "rad/s",
            ErrorUnit::RadianPerSecond2 => "rad/s²",
            ErrorUnit::ForceRatio => "Fr/Fv",
            ErrorUnit::Weighted => "weighted",
        }
    }

    /// An error in a table's unit (cohort.csv): mm, mm/s and mm/s² for
    /// travel, the SI unit otherwise (rad stays rad).
    pub fn in_table(self, value: f64) -> (f64, &'static str) {
        match self {
            ErrorUnit::Metre => (1000.0 * value, "mm"),
            ErrorUnit::MetrePerSecond => (1000.0 * value, "mm/s"),
            ErrorUnit::MetrePerSecond2 => (1000.0 * value, "mm/s²"),
            other => (value, other.as_str()),
        }
    }

    /// An error in this unit as a person reads it: mm for travel, degrees
    /// beside radians, the SI unit otherwise.
    pub fn describe(self, value: f64) -> String {
        match self {
            ErrorUnit::Metre => format!("{:.3} mm", value * 1000.0),
            ErrorUnit::MetrePerSecond => format!("{:.2} mm/s", value * 1000.0),
            ErrorUnit::MetrePerSecond2 => format!("{:.2} mm/s²", value * 1000.0),
            ErrorUnit::Radian => {
                format!("{:.2} mrad ({:.3}°)", value * 1000.0, value.to_degrees())
            }
            ErrorUnit::RadianPerSecond | ErrorUnit::RadianPerSecond2 | ErrorUnit::ForceRatio => {
                format!("{value:.4e} {}", self.as_str())
            }
            ErrorUnit::Weighted => {
                format!("{value:.4e} (weighted: each target in its SI unit times its weight)")
            }
        }
    }
}

impl std::fmt::Display for ErrorUnit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl Serialize for ErrorUnit {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.as_str())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn channels_sharing_a_unit_share_an_error_unit() {
        assert_eq!(ErrorUnit::of(Channel::Theta), ErrorUnit::of(Channel::Phi));
        assert_ne!(ErrorUnit::of(Channel::X), ErrorUnit::of(Channel::V));
        for c in Channel::ALL {
            assert_eq!(ErrorUnit::of(c).as_str(), c.unit());
        }
    }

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
