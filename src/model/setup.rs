//! The physical setups (docs/physics.md §3): a shape on a platform rig or rolling
//! on the ground, the loads at its axle and the masses it carries.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{field_error, Result};
use crate::friction::{Friction, FrictionSpec};
use crate::load::{Load, LoadSpec};

/// The name of the carried mass that a ground setup's `axle_mass` becomes
/// (board + user): the one `fit` and `ride` look up.
pub const AXLE_MASS: &str = "axle_mass";

/// Standard gravity, m/s².
pub const GRAVITY: f64 = 9.81;

/// How a carried mass moves with the axle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Moves {
    /// With the axle in both directions (a GEMS shoe).
    Both,
    /// Horizontally only (eq 30's board and user, riding on casters).
    Horizontal,
    /// Vertically only (the rig's carrier and barbell on rails).
    Vertical,
}

/// A mass carried at the axle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CarriedMass {
    /// kg
    pub mass: f64,
    /// How it moves: with the axle horizontally, vertically, or both.
    pub moves: Moves,
    /// Whether its weight presses on the shape (false when the applied load already contains it).
    #[serde(default)]
    pub weight_on_shape: bool,
    /// Its name, for messages and for overrides (`axle_mass`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
}

/// Direction of the main load `fv`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged, expecting = "\"world\" or {\"body_angle\": rad}")]
pub enum DirectionSpec {
    /// "world": vertical, pressing down.
    World(String),
    /// Fixed in the body: the force pushes the axle along the direction at this
    /// angle in the shape's own frame (rad, from the shape's +x axis).
    Body {
        /// The direction's angle in the shape's frame, rad.
        body_angle: f64,
    },
}

/// The verification rig (Section 4): axle on vertical rails carrying the
/// applied load, the shape pushing a platform against friction.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlatformSpec {
    /// kg
    pub platform_mass: f64,
    /// Applied load Fv = m_app g, N (carrier included).
    pub fv: LoadSpec,
    /// Friction resisting the platform.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub friction: Option<FrictionSpec>,
    /// Mass moving with the carrier, kg (default Fv/g).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub applied_mass: Option<f64>,
}

/// Rolling without slip on flat ground.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GroundSpec {
    /// Load pressing through the axle, N (vertical unless `load_direction` says otherwise).
    pub fv: LoadSpec,
    /// Horizontal force at the axle, N, positive in the direction of travel.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fh: Option<LoadSpec>,
    /// Board + user, kg: moves horizontally with the axle, weight in `fv` (eq 30).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub axle_mass: Option<f64>,
    /// Further carried masses.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub carried: Vec<CarriedMass>,
    /// Friction resisting the carried mass (N = Fv unless given).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub friction: Option<FrictionSpec>,
    /// Direction of `fv`: world-vertical (default) or fixed in the body.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub load_direction: Option<DirectionSpec>,
}

/// The `setup` section of a problem file, tagged by `kind`.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum SetupSpec {
    /// The paper's verification rig.
    Platform(PlatformSpec),
    /// Rolling on flat ground.
    Ground(GroundSpec),
}

impl<'de> Deserialize<'de> for SetupSpec {
    /// By hand, so that errors inside keep their field path (serde's tagged
    /// enums buffer their content and lose it).
    fn deserialize<De: serde::Deserializer<'de>>(
        deserializer: De,
    ) -> std::result::Result<Self, De::Error> {
        use serde::de::Error as _;
        let mut map = serde_json::Map::<String, serde_json::Value>::deserialize(deserializer)?;
        let kind = match map.remove("kind") {
            Some(serde_json::Value::String(k)) => k,
            Some(other) => {
                return Err(De::Error::custom(crate::io::nested_error(
                    "kind",
                    &format!("expected \"platform\" or \"ground\", got {other}"),
                )))
            }
            None => {
                return Err(De::Error::custom(crate::io::nested_error(
                    "kind",
                    "missing: expected \"platform\" or \"ground\"",
                )))
            }
        };
        let value = serde_json::Value::Object(map);
        let nested = |e: serde_path_to_error::Error<serde_json::Error>| {
            De::Error::custom(crate::io::nested_error(
                &e.path().to_string(),
                &e.into_inner().to_string(),
            ))
        };
        match kind.as_str() {
            "platform" => serde_path_to_error::deserialize(value)
                .map(SetupSpec::Platform)
                .map_err(nested),
            "ground" => serde_path_to_error::deserialize(value)
                .map(SetupSpec::Ground)
                .map_err(nested),
            other => Err(De::Error::custom(crate::io::nested_error(
                "kind",
                &format!("expected \"platform\" or \"ground\", got \"{other}\""),
            ))),
        }
    }
}

/// Which rig.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Rig {
    /// The paper's rig: the shape under a platform it drives.
    Platform {
        /// The platform's mass, kg.
        platform_mass: f64,
        /// The mass pressing down through the axle, kg.
        applied_mass: f64,
        /// Whether `applied_mass` is fv/g because the file gave none, so
        /// that a load case overriding fv moves it too.
        applied_mass_from_fv: bool,
    },
    /// The shape rolling on the ground, its axle carrying the loads.
    Ground,
}

/// The overrides of one load case (a design scenario), validated.
#[derive(Debug, Clone, Default)]
pub struct LoadCase {
    /// Replaces fv.
    pub fv: Option<Load>,
    /// Replaces fh (ground only).
    pub fh: Option<Load>,
    /// Replaces the axle mass, kg (ground only).
    pub axle_mass: Option<f64>,
}

/// A validated setup.
#[derive(Debug, Clone)]
pub struct Setup {
    /// Which rig.
    pub rig: Rig,
    /// The main load through the axle, N.
    pub fv: Load,
    /// The horizontal force at the axle, N (ground only).
    pub fh: Option<Load>,
    /// Body-frame angle of a body-fixed load, rad; None for world-vertical.
    pub body_angle: Option<f64>,
    /// Masses carried at the axle.
    pub carried: Vec<CarriedMass>,
    /// Friction, if any.
    pub friction: Option<Friction>,
}

/// Heaviest mass accepted anywhere in a setup, kg.
pub const MAX_MASS: f64 = 1e4;

fn positive(v: f64, field: &str) -> Result<f64> {
    crate::error::positive_at_most(v, field, "kg", MAX_MASS)
}

fn friction(spec: &Option<FrictionSpec>) -> Result<Option<Friction>> {
    spec.as_ref()
        .map(|f| f.build().map_err(|e| e.within("", "friction")))
        .transpose()
}

impl SetupSpec {
    /// Validate; `base` resolves CSV paths. Field paths are relative to `setup`.
    pub fn build(&self, base: &Path) -> Result<Setup> {
        match self {
            SetupSpec::Platform(PlatformSpec {
                platform_mass,
                fv,
                friction: f,
                applied_mass,
            }) => {
                let fv = fv.build(base).map_err(|e| e.within("", "fv"))?;
                let applied_mass_from_fv = applied_mass.is_none();
                let applied_mass = match applied_mass {
                    Some(m) => positive(*m, "applied_mass")?,
                    None => applied_mass_of(&fv)?,
                };
                Ok(Setup {
                    rig: Rig::Platform {
                        platform_mass: positive(*platform_mass, "platform_mass")?,
                        applied_mass,
                        applied_mass_from_fv,
                    },
                    fv,
                    fh: None,
                    body_angle: None,
                    carried: Vec::new(),
                    friction: friction(f)?,
                })
            }
            SetupSpec::Ground(GroundSpec {
                fv,
                fh,
                axle_mass,
                carried,
                friction: f,
                load_direction,
            }) => {
                let mut masses = carried.clone();
                for (i, m) in masses.iter().enumerate() {
                    positive(m.mass, &format!("carried[{i}].mass"))?;
                }
                if let Some(m) = axle_mass {
                    masses.push(CarriedMass::axle(positive(*m, "axle_mass")?));
                }
                let body_angle = match load_direction {
                    None => None,
                    Some(DirectionSpec::World(s)) if s == "world" => None,
                    Some(DirectionSpec::World(s)) => {
                        return Err(field_error(
                            "load_direction",
                            format!("expected \"world\" or {{\"body_angle\": rad}}, got \"{s}\""),
                        ))
                    }
                    Some(DirectionSpec::Body { body_angle }) if body_angle.is_finite() => {
                        Some(*body_angle)
                    }
                    Some(DirectionSpec::Body { .. }) => {
                        return Err(field_error(
                            "load_direction.body_angle",
                            "expected a finite angle in rad",
                        ))
                    }
                };
                Ok(Setup {
                    rig: Rig::Ground,
                    fv: fv.build(base).map_err(|e| e.within("", "fv"))?,
                    fh: fh
                        .as_ref()
                        .map(|l| l.build(base).map_err(|e| e.within("", "fh")))
                        .transpose()?,
                    body_angle,
                    carried: masses,
                    friction: friction(f)?,
                })
            }
        }
    }
}

impl CarriedMass {
    /// A ground setup's `axle_mass` (board + user, eq 30): moves horizontally
    /// with the axle, its weight already in fv.
    fn axle(mass: f64) -> Self {
        CarriedMass {
            mass,
            moves: Moves::Horizontal,
            weight_on_shape: false,
            name: Some(AXLE_MASS.into()),
        }
    }
}

/// The applied mass a platform setup takes from a constant fv: fv/g.
fn applied_mass_of(fv: &Load) -> Result<f64> {
    fv.constant()
        .map(|f| f / GRAVITY)
        .filter(|m| *m > 0.0)
        .ok_or_else(|| {
            field_error(
                "applied_mass",
                "expected kg: needed when fv is not a positive constant",
            )
        })
}

impl Setup {
    /// This setup under a load case's overrides. A platform takes only fv
    /// (its applied mass follows fv when the file gave none); a ground setup
    /// takes fv, fh and the axle mass. Field paths are relative to the case.
    pub fn with_load_case(&self, case: &LoadCase) -> Result<Setup> {
        let mut setup = self.clone();
        if let Some(fv) = &case.fv {
            setup.fv = fv.clone();
        }
        match &mut setup.rig {
            Rig::Platform {
                applied_mass,
                applied_mass_from_fv,
                ..
            } => {
                if case.fh.is_some() || case.axle_mass.is_some() {
                    return Err(field_error("", "a platform setup takes only fv"));
                }
                if *applied_mass_from_fv && case.fv.is_some() {
                    *applied_mass = applied_mass_of(&setup.fv)?;
                }
            }
            Rig::Ground => {
                if let Some(fh) = &case.fh {
                    setup.fh = Some(fh.clone());
                }
                if let Some(m) = case.axle_mass {
                    let mass = positive(m, "axle_mass")?;
                    match setup
                        .carried
                        .iter_mut()
                        .find(|c| c.name.as_deref() == Some(AXLE_MASS))
                    {
                        Some(axle) => axle.mass = mass,
                        None => setup.carried.push(CarriedMass::axle(mass)),
                    }
                }
            }
        }
        Ok(setup)
    }

    /// Whether any load changes with time.
    pub fn varies_in_time(&self) -> bool {
        self.fv.varies_in_time() || self.fh.as_ref().is_some_and(Load::varies_in_time)
    }

    /// Total carried mass of one kind, and the part whose weight acts on the shape.
    pub fn carried(&self, moves: Moves) -> (f64, f64) {
        self.carried
            .iter()
            .filter(|m| m.moves == moves)
            .fold((0.0, 0.0), |(all, w), m| {
                (
                    all + m.mass,
                    w + if m.weight_on_shape { m.mass } else { 0.0 },
                )
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn platform(applied_mass: Option<f64>) -> Setup {
        SetupSpec::Platform(PlatformSpec {
            platform_mass: 2.0,
            fv: LoadSpec::Constant(589.0),
            friction: None,
            applied_mass,
        })
        .build(Path::new("."))
        .expect("valid")
    }

    fn applied(setup: &Setup) -> f64 {
        match setup.rig {
            Rig::Platform { applied_mass, .. } => applied_mass,
            Rig::Ground => panic!("a platform"),
        }
    }

    #[test]
    fn a_platform_load_case_moves_an_applied_mass_taken_from_fv_only() {
        let heavier = LoadCase {
            fv: Some(Load::Constant(932.0)),
            ..LoadCase::default()
        };
        let from_fv = platform(None).with_load_case(&heavier).unwrap();
        assert!((applied(&from_fv) - 932.0 / GRAVITY).abs() < 1e-12);
        assert_eq!(from_fv.fv.constant(), Some(932.0));
        let given = platform(Some(50.0)).with_load_case(&heavier).unwrap();
        assert_eq!(applied(&given), 50.0);
        let sideways = LoadCase {
            fh: Some(Load::Constant(10.0)),
            ..LoadCase::default()
        };
        let e = platform(None).with_load_case(&sideways).unwrap_err();
        assert!(
            e.to_string().contains("a platform setup takes only fv"),
            "{e}"
        );
    }

    #[test]
    fn a_ground_load_case_replaces_the_axle_mass_or_adds_it() {
        let spec = |axle_mass| {
            SetupSpec::Ground(GroundSpec {
                fv: LoadSpec::Constant(800.0),
                fh: None,
                axle_mass,
                carried: Vec::new(),
                friction: None,
                load_direction: None,
            })
            .build(Path::new("."))
            .expect("valid")
        };
        let case = LoadCase {
            fh: Some(Load::Constant(-20.0)),
            axle_mass: Some(95.0),
            ..LoadCase::default()
        };
        for start in [Some(60.0), None] {
            let s = spec(start).with_load_case(&case).unwrap();
            let axle: Vec<f64> = s
                .carried
                .iter()
                .filter(|m| m.name.as_deref() == Some(AXLE_MASS))
                .map(|m| m.mass)
                .collect();
            assert_eq!(axle, vec![95.0]);
            assert_eq!(s.fh.as_ref().and_then(Load::constant), Some(-20.0));
            assert_eq!(s.fv.constant(), Some(800.0));
        }
        let e = spec(None)
            .with_load_case(&LoadCase {
                axle_mass: Some(-1.0),
                ..LoadCase::default()
            })
            .unwrap_err();
        assert!(e.to_string().contains("axle_mass"), "{e}");
    }
}
