//! The exact one-degree-of-freedom Lagrangian model (docs/physics.md §5).
//!
//! Coordinate: the body rotation φ = −(θ + ψ(θ)) (the tangent at the contact
//! is horizontal), so φ̇ = −(1 + ψ')θ̇ = −κθ̇, and θ is carried as the state.
//! With T = ½ M(φ) φ̇², M φ̈ + ½ M'(φ) φ̇² = Q − V'(φ): the ½M' term is the one
//! ΣM = J_G θ̈ (eq 3) leaves out. Every φ-derivative is a θ-derivative over
//! dφ/dθ = −κ, so only R, R', R'' are needed.
//!
//! Velocities per unit φ̇, in travel coordinates (x forward, y up):
//! ground, the contact is the instantaneous centre: dO/dφ = (R sin ψ, −R cos ψ);
//! platform, the axle slides vertically: dO/dφ = (0, −R cos ψ), platform dx/dφ = R sin ψ.
//! The plate's centroid adds ẑ × c (c rotated with the body).

use super::contact::{contact, rotated, Contact};
use super::interface::{
    applied, DynamicLoad, Energies, Forces, Model, ModelKind, ModelParts, PlateMass,
};
use super::setup::{Moves, Rig, GRAVITY};
use crate::scalar::Scalar;

/// The exact model.
pub struct ExactModel<'a, D> {
    parts: ModelParts<'a, D>,
    /// J about the centroid (or J_O when the mass is lumped or left out).
    inertia_centre: D,
    /// Mass whose motion counts, and its centroid in the body frame.
    moving_mass: D,
    centroid: [D; 2],
    /// Mass whose weight counts.
    weighed_mass: D,
    /// Carried masses by kind, kg.
    both: D,
    horizontal: D,
    vertical: D,
    /// Carried weight pressing on the shape, kg.
    carried_weight: D,
}

/// Kinematics at θ: axle velocity per φ̇, centroid velocity per φ̇, and their θ-derivatives.
struct Motion<D> {
    c: Contact<D>,
    axle: [D; 2],
    axle_rate: [D; 2],
    centroid: [D; 2],
    centroid_rate: [D; 2],
    /// Height of the plate centroid above the axle, and its θ-derivative.
    centroid_height: D,
    centroid_height_rate: D,
}

impl<'a, D: Scalar> ExactModel<'a, D> {
    /// The exact model of these parts.
    pub fn new(parts: ModelParts<'a, D>) -> Self {
        let plate = parts.plate;
        let zero = D::zero();
        let (inertia_centre, moving_mass, centroid, weighed_mass) =
            match parts.options.plate_mass.unwrap_or(PlateMass::Centroid) {
                PlateMass::Centroid => (
                    plate.inertia_centroid(),
                    plate.mass,
                    plate.centroid,
                    plate.mass,
                ),
                PlateMass::Axle => (plate.inertia_axle, plate.mass, [zero, zero], plate.mass),
                PlateMass::None => (plate.inertia_axle, zero, [zero, zero], zero),
            };
        let (setup, values) = (parts.setup, &parts.parameters);
        let (both, wb) = values.carried(setup, Moves::Both);
        let (horizontal, wh) = values.carried(setup, Moves::Horizontal);
        let (vertical, wv) = values.carried(setup, Moves::Vertical);
        let vertical = vertical
            + if let Rig::Platform { .. } = setup.rig {
                values.applied_mass
            } else {
                zero
            };
        ExactModel {
            parts,
            inertia_centre,
            moving_mass,
            centroid,
            weighed_mass,
            both,
            horizontal,
            vertical,
            carried_weight: wb + wh + wv,
        }
    }

    fn motion(&self, theta: D) -> Motion<D> {
        let c = contact(self.parts.shape, theta);
        let (cw, cw_rate) = rotated(self.centroid, c.phi(), c.kappa);
        let ground = matches!(self.parts.setup.rig, Rig::Ground);
        let (axle, axle_rate) = if ground {
            ([c.support, -c.offset], [c.support_rate, -c.offset_rate])
        } else {
            ([D::zero(), -c.offset], [D::zero(), -c.offset_rate])
        };
        // ẑ × c in world coordinates is (−c_y, c_x); travel x is −world x on the ground.
        let sx = if ground { 1.0 } else { -1.0 };
        let centroid = [axle[0] + cw[1] * sx, axle[1] + cw[0]];
        let centroid_rate = [axle_rate[0] + cw_rate[1] * sx, axle_rate[1] + cw_rate[0]];
        Motion {
            c,
            axle,
            axle_rate,
            centroid,
            centroid_rate,
            centroid_height: cw[1],
            centroid_height_rate: cw_rate[1],
        }
    }

    /// M and dM/dθ.
    fn mass(&self, m: &Motion<D>) -> (D, D) {
        let dot = |a: [D; 2], b: [D; 2]| a[0] * b[0] + a[1] * b[1];
        let platform = match self.parts.setup.rig {
            Rig::Platform { .. } => self.parts.parameters.platform_mass,
            Rig::Ground => D::zero(),
        };
        let (p, dp) = (m.c.support, m.c.support_rate);
        let (ax, ay) = (m.axle, m.axle_rate);
        let mass = self.inertia_centre
            + self.moving_mass * dot(m.centroid, m.centroid)
            + dot(ax, ax) * self.both
            + ax[0] * ax[0] * self.horizontal
            + ax[1] * ax[1] * self.vertical
            + p * p * platform;
        let rate = (self.moving_mass * dot(m.centroid, m.centroid_rate)
            + dot(ax, ay) * self.both
            + ax[0] * ay[0] * self.horizontal
            + ax[1] * ay[1] * self.vertical
            + p * dp * platform)
            * 2.0;
        (mass, rate)
    }

    /// V and dV/dθ: plate weight at its centroid, carried weight at the axle
    /// (whose height is the support distance p).
    fn potential(&self, m: &Motion<D>) -> (D, D) {
        let (p, dp) = (m.c.support, m.c.support_rate);
        let v = (self.weighed_mass * (p + m.centroid_height) + p * self.carried_weight) * GRAVITY;
        let dv = (self.weighed_mass * (dp + m.centroid_height_rate) + dp * self.carried_weight)
            * GRAVITY;
        (v, dv)
    }

    /// Generalised force of the applied loads, Q = F·dO/dφ.
    fn applied_force(&self, t: D, theta: D, m: &Motion<D>) -> D {
        let (fh, fv) = applied(&self.parts, t, theta);
        let force = match self.parts.setup.body_angle {
            // The load pushes the axle along a body-fixed direction; world angle β + φ, travel x flipped.
            Some(beta) => {
                let (s, c) = (m.c.phi() + beta).sin_cos();
                [-(fv * c) + fh, fv * s]
            }
            None => [fh, -fv],
        };
        force[0] * m.axle[0] + force[1] * m.axle[1]
    }

    /// The contact load N_c = Fv + W g + Σ m ÿ (vertical momentum of the
    /// carrier, carried masses and plate; the rail's own vertical reaction
    /// left out), as N_c at q̈ = 0 and ∂N_c/∂q̈, with the rail friction's
    /// arm; None when neither `contact_load` nor `rail_friction` is on. With
    /// a height's rate a per unit φ̇, ÿ = a q̈ + (da/dθ)/(dφ/dθ) q̇².
    fn dynamic_load(&self, fv: D, m: &Motion<D>, rate: D) -> Option<DynamicLoad<D>> {
        let options = self.parts.options;
        if !options.contact_load && options.rail_friction == 0.0 {
            return None;
        }
        let to_phi = -m.c.kappa;
        let vertical = self.vertical + self.both;
        let weight = fv + (self.weighed_mass + self.carried_weight) * GRAVITY;
        let curvature =
            (m.axle_rate[1] * vertical + m.centroid_rate[1] * self.moving_mass) / to_phi;
        let contact_accel = m.axle[1] * vertical + m.centroid[1] * self.moving_mass;
        Some(DynamicLoad {
            normal_accel: if options.contact_load {
                contact_accel
            } else {
                D::zero()
            },
            contact: weight + curvature * rate * rate,
            contact_accel,
            // |dy_O/dφ| = |R cos ψ| on either rig.
            rail_arm: m.axle[1].abs() * options.rail_friction,
        })
    }

    /// The platform's weight on the track, N (0 on the ground).
    fn platform_weight(&self) -> D {
        match self.parts.setup.rig {
            Rig::Platform { .. } => self.parts.parameters.platform_mass * GRAVITY,
            Rig::Ground => D::zero(),
        }
    }
}

impl<D: Scalar> Model<D> for ExactModel<'_, D> {
    fn forces(&self, t: D, theta: D, rate: D) -> Forces<D> {
        let m = self.motion(theta);
        let (mass, mass_theta) = self.mass(&m);
        let (_, potential_theta) = self.potential(&m);
        let to_phi = -m.c.kappa;
        let applied = self.applied_force(t, theta, &m);
        let drive = applied - potential_theta / to_phi - mass_theta / to_phi * rate * rate * 0.5;
        let fv = self.parts.setup.fv.eval(theta, t) * self.parts.parameters.load_scale;
        let load = self.dynamic_load(fv, &m, rate);
        let normal = match (load, self.parts.setup.friction.and_then(|f| f.normal_force)) {
            (Some(l), _) if self.parts.options.contact_load => l.contact + self.platform_weight(),
            (_, Some(n)) => D::from(n),
            _ => fv,
        };
        Forces {
            theta_rate: rate / to_phi,
            lever: m.c.support,
            lever_rate: m.c.support_rate,
            drive,
            mass,
            normal,
            applied_power: applied * rate,
            load,
        }
    }

    fn energies(&self, theta: D, rate: D) -> Energies<D> {
        let m = self.motion(theta);
        let (mass, _) = self.mass(&m);
        Energies {
            kinetic: mass * rate * rate * 0.5,
            potential: self.potential(&m).0,
        }
    }

    fn kind(&self) -> ModelKind {
        ModelKind::Exact
    }
}
