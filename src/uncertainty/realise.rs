//! A sample applied: the changes of one sample as values a run computes
//! with, on any scalar (f64 for a Monte-Carlo sample; dual numbers, seeded
//! on each change, for a run's derivatives with respect to the inputs).

use super::field::Field;
use super::sampling::Sample;
use super::section::Uncertainty;
use crate::friction::Friction;
use crate::model::setup::AXLE_MASS;
use crate::model::{Parameters, Setup};
use crate::plate::{MassProperties, Plate};
use crate::scalar::Scalar;
use crate::shape::{Cut, Shape, Waviness};

/// One input's change on the run's scalar.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Change<D> {
    /// The field changed.
    pub field: Field,
    /// The change is a fraction of the value (else in the field's unit).
    pub relative: bool,
    /// The change.
    pub value: D,
}

impl<D: Scalar> Change<D> {
    /// `value` changed.
    fn apply(&self, value: D) -> D {
        if self.relative {
            value * (self.value + 1.0)
        } else {
            value + self.value
        }
    }

    /// The factor it changes a positive value `nominal` by.
    fn factor(&self, nominal: f64) -> D {
        if self.relative {
            self.value + 1.0
        } else {
            (self.value + nominal) / nominal
        }
    }
}

/// The changes of one sample, ready to apply to a run of any load case.
#[derive(Debug, Clone, PartialEq)]
pub struct Realisation<D> {
    /// One change per scalar input.
    pub changes: Vec<Change<D>>,
    /// The cut's radius error, m.
    pub waviness: Option<Waviness<D>>,
}

impl Uncertainty {
    /// A sample as changes.
    pub fn realise(&self, sample: &Sample) -> Realisation<f64> {
        self.realise_values(&sample.changes, sample.waviness.clone())
    }

    /// Changes of the given values (one per input), on any scalar: a
    /// sample's, or zeros seeded with derivative parts.
    pub fn realise_values<D: Scalar>(
        &self,
        values: &[D],
        waviness: Option<Waviness<D>>,
    ) -> Realisation<D> {
        Realisation {
            changes: self
                .inputs
                .iter()
                .zip(values)
                .map(|(input, value)| Change {
                    field: input.field,
                    relative: input.relative,
                    value: *value,
                })
                .collect(),
            waviness,
        }
    }
}

impl Realisation<f64> {
    /// No change at all: a run of the problem as written.
    pub fn nominal() -> Self {
        Realisation {
            changes: Vec::new(),
            waviness: None,
        }
    }

    /// The same changes on another scalar (their derivative parts zero).
    pub fn lift<E: Scalar>(&self) -> Realisation<E> {
        Realisation {
            changes: self
                .changes
                .iter()
                .map(|c| Change {
                    field: c.field,
                    relative: c.relative,
                    value: E::from(c.value),
                })
                .collect(),
            waviness: self.waviness.as_ref().map(|w| Waviness {
                coefficients: w.coefficients.iter().map(|c| E::from(*c)).collect(),
            }),
        }
    }
}

impl<D: Scalar> Realisation<D> {
    fn each(&self, field: Field) -> impl Iterator<Item = &Change<D>> {
        self.changes.iter().filter(move |c| c.field == field)
    }

    /// The setup's masses and load scale with these changes: the rig's
    /// masses, the named axle mass and each carried mass of `setup` (a load
    /// case's own values are changed as the problem's are).
    pub fn parameters(&self, setup: &Setup) -> Parameters<D> {
        let mut p = Parameters::<D>::of(setup);
        for c in &self.changes {
            match c.field {
                Field::PlatformMass => p.platform_mass = c.apply(p.platform_mass),
                Field::AppliedMass => p.applied_mass = c.apply(p.applied_mass),
                Field::LoadScale => p.load_scale = c.apply(p.load_scale),
                Field::AxleMass => {
                    let named = setup
                        .carried
                        .iter()
                        .position(|m| m.name.as_deref() == Some(AXLE_MASS));
                    if let Some(k) = named {
                        p.carried[k] = c.apply(p.carried[k]);
                    }
                }
                Field::Carried(k) if k < p.carried.len() => p.carried[k] = c.apply(p.carried[k]),
                _ => {}
            }
        }
        p
    }

    /// The friction with these changes of μ_s, μ_k and C_f.
    pub fn friction(&self, friction: Option<Friction>) -> Option<Friction<D>> {
        let mut f = friction?.lift::<D>();
        for c in &self.changes {
            match c.field {
                Field::MuS => f.mu_s = c.apply(f.mu_s),
                Field::MuK => f.mu_k = c.apply(f.mu_k),
                Field::CF => f.c_f = c.apply(f.c_f),
                _ => {}
            }
        }
        Some(f)
    }

    /// The release angle with the change of `start.theta`.
    pub fn release(&self, theta0: D) -> D {
        self.each(Field::StartTheta).fold(theta0, |t, c| c.apply(t))
    }

    /// The plate's mass properties with its density and thickness changed:
    /// mass and inertia scale with ρt (eqs 6, 9), the centroid does not.
    pub fn plate(&self, properties: MassProperties<D>, plate: &Plate) -> MassProperties<D> {
        let Plate::Uniform { density, thickness } = *plate else {
            return properties;
        };
        let mut scale: Option<D> = None;
        for c in &self.changes {
            let factor = match c.field {
                Field::PlateDensity => c.factor(density),
                Field::PlateThickness => c.factor(thickness),
                _ => continue,
            };
            scale = Some(scale.map_or(factor, |s| s * factor));
        }
        match scale {
            None => properties,
            Some(s) => MassProperties {
                mass: properties.mass * s,
                inertia_axle: properties.inertia_axle * s,
                centroid: properties.centroid,
            },
        }
    }

    /// The cut's offset along the outline's normal, m, if it is uncertain.
    pub fn offset(&self) -> Option<D> {
        self.each(Field::CutOffset)
            .map(|c| c.value)
            .reduce(|a, b| a + b)
    }

    /// Whether the shape is cut as drawn (no offset, no waviness).
    pub fn cuts_as_drawn(&self) -> bool {
        self.offset().is_none() && self.waviness.is_none()
    }

    /// `f` of `shape` as cut with these errors ([`Cut`]; the shape itself
    /// when it is cut as drawn).
    pub fn with_cut<R>(&self, shape: &dyn Shape<D>, f: impl FnOnce(&dyn Shape<D>) -> R) -> R {
        if self.cuts_as_drawn() {
            return f(shape);
        }
        let cut = Cut {
            base: shape,
            offset: self.offset().unwrap_or_else(D::zero),
            waviness: self.waviness.as_ref(),
        };
        f(&cut)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{CarriedMass, Moves, Rig};

    fn ground() -> Setup {
        Setup {
            rig: Rig::Ground,
            fv: crate::load::Load::Constant(700.0),
            fh: None,
            body_angle: None,
            carried: vec![
                CarriedMass {
                    mass: 1.2,
                    moves: Moves::Both,
                    weight_on_shape: false,
                    name: None,
                },
                CarriedMass {
                    mass: 70.0,
                    moves: Moves::Horizontal,
                    weight_on_shape: false,
                    name: Some(AXLE_MASS.into()),
                },
            ],
            friction: None,
        }
    }

    #[test]
    fn changes_reach_the_masses_they_name_and_nothing_else() {
        let r = Realisation {
            changes: vec![
                Change {
                    field: Field::AxleMass,
                    relative: true,
                    value: 0.1,
                },
                Change {
                    field: Field::Carried(0),
                    relative: false,
                    value: -0.2,
                },
                Change {
                    field: Field::LoadScale,
                    relative: false,
                    value: 0.25,
                },
            ],
            waviness: None,
        };
        let p = r.parameters(&ground());
        assert_eq!(p.carried, vec![1.0, 77.0]);
        assert_eq!(p.load_scale, 1.25);
        assert_eq!(
            Realisation::nominal().parameters(&ground()),
            Parameters::of(&ground())
        );
    }

    #[test]
    fn density_and_thickness_scale_mass_and_inertia() {
        let plate = Plate::Uniform {
            density: 1000.0,
            thickness: 0.01,
        };
        let props = MassProperties::<f64> {
            mass: 2.0,
            inertia_axle: 0.5,
            centroid: [0.01, 0.0],
        };
        let r = Realisation {
            changes: vec![
                Change {
                    field: Field::PlateDensity,
                    relative: false,
                    value: 100.0,
                },
                Change {
                    field: Field::PlateThickness,
                    relative: true,
                    value: -0.5,
                },
            ],
            waviness: None,
        };
        let out = r.plate(props, &plate);
        assert!((out.mass - 2.0 * 1.1 * 0.5).abs() < 1e-15);
        assert!((out.inertia_axle - 0.5 * 1.1 * 0.5).abs() < 1e-15);
        assert_eq!(out.centroid, props.centroid);
    }
}
