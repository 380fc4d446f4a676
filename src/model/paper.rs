//! The paper's equations, literally (eqs 7, 12, 16, 17, 19, 22, 30).
//!
//! θ (the contact angle) is used as the rotation angle, q = −θ, and the
//! centroid is taken at the axle. Ground: J_G = J_O + m R² (eq 7) plus the
//! carried masses (eq 30 for board and user: (m_board + m_user)(R sin ψ)²);
//! q̈ = R(Fv cos ψ + Fh sin ψ)/J_G (eqs 12 and 16 superposed; eq 17 as
//! printed halves this). Platform: J = J_O + m_plat (R sin ψ)² (eq 19),
//! q̈ = Fv R[cos ψ − μ sin ψ]/J (eq 22's numerator over J). The output moves
//! by the kinematic relation v = R sin ψ · q̇, not by integrating eq 22.

use super::contact::contact;
use super::interface::{
    applied, Energies, Forces, Model, ModelKind, ModelParts, MotionTerms, PlateMass,
};
use super::setup::{Moves, Rig};
use crate::geometry::arc_rate;
use crate::scalar::Scalar;

/// The paper model.
pub struct PaperModel<'a, D> {
    parts: ModelParts<'a, D>,
}

impl<'a, D: Scalar> PaperModel<'a, D> {
    /// The paper's model of these parts.
    pub fn new(parts: ModelParts<'a, D>) -> Self {
        PaperModel { parts }
    }

    /// J(θ) of eq 7/30 (ground) or eq 19 (platform), from R, the support
    /// distance R sin ψ and the contact offset R cos ψ.
    fn inertia(&self, r: D, support: D, offset: D) -> D {
        let (setup, values) = (self.parts.setup, &self.parts.parameters);
        let j_o = self.parts.plate.inertia_axle;
        let (r2, p2, o2) = (r * r, support * support, offset * offset);
        match setup.rig {
            Rig::Ground => {
                let plate = match self.parts.options.plate_mass.unwrap_or(PlateMass::Axle) {
                    PlateMass::None => D::zero(),
                    _ => self.parts.plate.mass,
                };
                let (both, _) = values.carried(setup, Moves::Both);
                let (horizontal, _) = values.carried(setup, Moves::Horizontal);
                let (vertical, _) = values.carried(setup, Moves::Vertical);
                j_o + (plate + both) * r2 + p2 * horizontal + o2 * vertical
            }
            Rig::Platform { .. } => {
                let carrier = if self.parts.options.carrier_inertia {
                    o2 * values.applied_mass
                } else {
                    D::zero()
                };
                let plate = match self.parts.options.plate_mass.unwrap_or(PlateMass::None) {
                    PlateMass::None => D::zero(),
                    _ => self.parts.plate.mass * o2,
                };
                j_o + p2 * values.platform_mass + carrier + plate
            }
        }
    }
}

impl<D: Scalar> Model<D> for PaperModel<'_, D> {
    fn forces(&self, t: D, theta: D, rate: D) -> Forces<D> {
        let c = contact(self.parts.shape, theta);
        let setup = self.parts.setup;
        let (fh, fv) = applied(&self.parts, t, theta);
        // Moments about the contact: Fv R cos ψ (eq 12) and Fh R sin ψ (eq 16).
        let moment = fv * c.offset + fh * c.support;
        let drive = if self.parts.options.eq17_literal {
            moment * 0.5
        } else {
            moment
        };
        // True power F·dO/dt, with the physical rotation rate κ q̇ implied by θ̇.
        let applied_power = match setup.rig {
            Rig::Ground => moment * c.kappa * rate,
            Rig::Platform { .. } => fv * c.offset * c.kappa * rate,
        };
        Forces {
            theta_rate: -rate,
            lever: c.support,
            lever_rate: c.support_rate,
            drive,
            mass: self.inertia(c.radius.r, c.support, c.offset),
            normal: setup
                .friction
                .and_then(|f| f.normal_force)
                .map_or(fv, D::from),
            applied_power,
            load: None,
        }
    }

    /// The same terms as [`Model::forces`] without κ, the lever rate and the
    /// power: R sin ψ and R cos ψ from R and R' alone.
    fn motion_terms(&self, t: D, theta: D, rate: D) -> MotionTerms<D> {
        let radius = self.parts.shape.radius(theta);
        let (a, b) = (radius.r, radius.dr);
        // As contact_at computes them, so both paths agree to the bit.
        let s = arc_rate(&radius);
        let (support, offset) = (a * a / s, a * b / s);
        let setup = self.parts.setup;
        let (fh, fv) = applied(&self.parts, t, theta);
        let moment = fv * offset + fh * support;
        MotionTerms {
            theta_rate: -rate,
            lever: support,
            drive: if self.parts.options.eq17_literal {
                moment * 0.5
            } else {
                moment
            },
            mass: self.inertia(a, support, offset),
            normal: setup
                .friction
                .and_then(|f| f.normal_force)
                .map_or(fv, D::from),
            load: None,
        }
    }

    fn energies(&self, theta: D, rate: D) -> Energies<D> {
        // The paper's own energy: ½ J θ̇², no potential (its loads are forces).
        let c = contact(self.parts.shape, theta);
        Energies {
            kinetic: self.inertia(c.radius.r, c.support, c.offset) * rate * rate * 0.5,
            potential: D::zero(),
        }
    }

    fn kind(&self) -> ModelKind {
        ModelKind::Paper
    }
}
