//! The problem fields an uncertain input may name, and their nominal values.

use crate::error::{field_error, Result};
use crate::model::setup::AXLE_MASS;
use crate::model::{Rig, Setup};
use crate::plate::Plate;

/// A problem field that can be uncertain.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Field {
    /// `setup.friction.mu_s`, μ_s (eq 20).
    MuS,
    /// `setup.friction.mu_k`, μ_k (eq 20).
    MuK,
    /// `setup.friction.c_f`, C_f (eq 20), s/m.
    CF,
    /// `setup.applied_mass`: the mass moving with the rig's carrier, kg.
    AppliedMass,
    /// `setup.platform_mass`, kg.
    PlatformMass,
    /// `setup.axle_mass`: board + user on the ground, kg.
    AxleMass,
    /// `setup.carried[k].mass`, kg.
    Carried(usize),
    /// `start.theta`: the release angle, rad.
    StartTheta,
    /// `plate.density`, kg/m³.
    PlateDensity,
    /// `plate.thickness`, m.
    PlateThickness,
    /// `load_scale`: a factor on fv, fh and every load case's loads.
    LoadScale,
    /// `cut.offset`: the outline moved along its normal, m (kerf, tool error).
    CutOffset,
    /// `cut.waviness`: a smooth random radius error, m.
    CutWaviness,
}

/// The names every field is written with (`setup.carried[k].mass` aside).
const NAMED: [(&str, Field); 12] = [
    ("setup.friction.mu_s", Field::MuS),
    ("setup.friction.mu_k", Field::MuK),
    ("setup.friction.c_f", Field::CF),
    ("setup.applied_mass", Field::AppliedMass),
    ("setup.platform_mass", Field::PlatformMass),
    ("setup.axle_mass", Field::AxleMass),
    ("start.theta", Field::StartTheta),
    ("plate.density", Field::PlateDensity),
    ("plate.thickness", Field::PlateThickness),
    ("load_scale", Field::LoadScale),
    ("cut.offset", Field::CutOffset),
    ("cut.waviness", Field::CutWaviness),
];

impl Field {
    /// The field a name means; an error lists the names there are.
    pub fn parse(name: &str) -> Result<Field> {
        if let Some((_, f)) = NAMED.iter().find(|(n, _)| *n == name) {
            return Ok(*f);
        }
        if let Some(k) = name
            .strip_prefix("setup.carried[")
            .and_then(|rest| rest.strip_suffix("].mass"))
            .and_then(|k| k.parse::<usize>().ok())
        {
            return Ok(Field::Carried(k));
        }
        let names: Vec<&str> = NAMED.iter().map(|(n, _)| *n).collect();
        Err(field_error(
            "field",
            format!(
                "unknown field \"{name}\": expected one of {}, or setup.carried[k].mass",
                names.join(", ")
            ),
        ))
    }

    /// The name in problem files.
    pub fn name(self) -> String {
        match self {
            Field::Carried(k) => format!("setup.carried[{k}].mass"),
            f => NAMED
                .iter()
                .find(|(_, g)| *g == f)
                .map_or_else(String::new, |(n, _)| n.to_string()),
        }
    }

    /// The SI unit of its values ("1" for ratios).
    pub fn unit(self) -> FieldUnit {
        match self {
            Field::MuS | Field::MuK | Field::LoadScale => FieldUnit::Ratio,
            Field::CF => FieldUnit::SecondPerMetre,
            Field::AppliedMass | Field::PlatformMass | Field::AxleMass | Field::Carried(_) => {
                FieldUnit::Kilogram
            }
            Field::StartTheta => FieldUnit::Radian,
            Field::PlateDensity => FieldUnit::KilogramPerCubicMetre,
            Field::PlateThickness | Field::CutOffset | Field::CutWaviness => FieldUnit::Metre,
        }
    }

    /// The field's value in the problem (the offset's is 0, the load
    /// scale's 1; the waviness has none), or an error when the problem has
    /// no such field (friction on a frictionless problem, a platform mass on
    /// the ground, a density on a plate given by its mass).
    pub fn nominal(self, setup: &Setup, plate: &Plate, theta0: f64) -> Result<f64> {
        let needs = |what: &str| field_error("field", format!("{} needs {what}", self.name()));
        let friction = |f: fn(&crate::friction::Friction) -> f64| {
            setup
                .friction
                .as_ref()
                .map(f)
                .ok_or_else(|| needs("a problem with friction (setup.friction)"))
        };
        let platform = |platform: bool| match setup.rig {
            Rig::Platform {
                platform_mass,
                applied_mass,
                ..
            } => Ok(if platform {
                platform_mass
            } else {
                applied_mass
            }),
            Rig::Ground => Err(needs("a platform setup")),
        };
        let uniform = |density: bool| match plate {
            Plate::Uniform {
                density: d,
                thickness,
            } => Ok(if density { *d } else { *thickness }),
            Plate::Given { .. } => Err(needs("a plate given by density and thickness")),
        };
        match self {
            Field::MuS => friction(|f| f.mu_s),
            Field::MuK => friction(|f| f.mu_k),
            Field::CF => friction(|f| f.c_f),
            Field::PlatformMass => platform(true),
            Field::AppliedMass => platform(false),
            Field::AxleMass => setup
                .carried
                .iter()
                .find(|m| m.name.as_deref() == Some(AXLE_MASS))
                .map(|m| m.mass)
                .ok_or_else(|| needs("a ground setup with axle_mass")),
            Field::Carried(k) => setup.carried.get(k).map(|m| m.mass).ok_or_else(|| {
                needs(&format!(
                    "setup.carried to have an entry {k} (it has {})",
                    setup.carried.len()
                ))
            }),
            Field::StartTheta => Ok(theta0),
            Field::PlateDensity => uniform(true),
            Field::PlateThickness => uniform(false),
            Field::LoadScale => Ok(1.0),
            Field::CutOffset | Field::CutWaviness => Ok(0.0),
        }
    }

    /// Whether a value of this field is physical: coefficients ≥ 0, masses,
    /// the plate's density and thickness and the load scale > 0. The
    /// release angle, the offset and the waviness take any value (a run
    /// that cannot be made from them fails and is counted as failed).
    pub fn admits(self, value: f64) -> std::result::Result<(), &'static str> {
        let ok = match self {
            Field::MuS | Field::MuK | Field::CF => value >= 0.0,
            Field::AppliedMass
            | Field::PlatformMass
            | Field::AxleMass
            | Field::Carried(_)
            | Field::PlateDensity
            | Field::PlateThickness
            | Field::LoadScale => value > 0.0,
            Field::StartTheta | Field::CutOffset | Field::CutWaviness => true,
        };
        if !value.is_finite() {
            Err("a finite value")
        } else if ok {
            Ok(())
        } else if matches!(self, Field::MuS | Field::MuK | Field::CF) {
            Err("a value ≥ 0")
        } else {
            Err("a value > 0")
        }
    }
}

impl Field {
    /// The nearest physical value to `value` (see [`Field::admits`]): 0
    /// for a coefficient below it, a gram or a micrometre above 0 for a
    /// mass, a plate dimension or a load scale.
    pub fn clamp(self, value: f64) -> f64 {
        match self {
            Field::MuS | Field::MuK | Field::CF => value.max(0.0),
            Field::AppliedMass | Field::PlatformMass | Field::AxleMass | Field::Carried(_) => {
                value.max(1e-3)
            }
            Field::PlateDensity | Field::PlateThickness | Field::LoadScale => value.max(1e-6),
            Field::StartTheta | Field::CutOffset | Field::CutWaviness => value,
        }
    }
}

impl std::fmt::Display for Field {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_parse_back_to_their_fields() {
        for (name, field) in NAMED {
            assert_eq!(Field::parse(name).unwrap(), field);
            assert_eq!(field.name(), name);
        }
        assert_eq!(
            Field::parse("setup.carried[3].mass").unwrap(),
            Field::Carried(3)
        );
        assert_eq!(Field::Carried(3).name(), "setup.carried[3].mass");
        let e = Field::parse("setup.friction.mu").unwrap_err().to_string();
        assert!(
            e.contains("unknown field \"setup.friction.mu\"") && e.contains("cut.offset"),
            "{e}"
        );
        assert!(Field::parse("setup.carried[x].mass").is_err());
    }
}

/// The unit of an uncertain input's value (SI).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FieldUnit {
    /// A ratio (friction coefficients, the load scale): `1`.
    Ratio,
    /// Stribeck's decay rate C_f, s/m.
    SecondPerMetre,
    /// A mass, kg.
    Kilogram,
    /// An angle, rad.
    Radian,
    /// A density, kg/m³.
    KilogramPerCubicMetre,
    /// A length, m.
    Metre,
}

impl FieldUnit {
    /// As written in files and column names.
    pub fn as_str(self) -> &'static str {
        match self {
            FieldUnit::Ratio => "1",
            FieldUnit::SecondPerMetre => "s/m",
            FieldUnit::Kilogram => "kg",
            FieldUnit::Radian => "rad",
            FieldUnit::KilogramPerCubicMetre => "kg/m³",
            FieldUnit::Metre => "m",
        }
    }
}

impl std::fmt::Display for FieldUnit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}
