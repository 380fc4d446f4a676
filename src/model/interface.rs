//! What every model is: the [`Model`] trait, what a model is built from
//! (parts, options, parameters) and the terms it returns; the models use it.

use serde::{Deserialize, Serialize};

use super::setup::{Moves, Rig, Setup};
use crate::plate::MassProperties;
use crate::scalar::Scalar;
use crate::shape::Shape;

/// Which model family.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ModelKind {
    /// The paper's equations, θ used as the rotation angle.
    Paper,
    /// The exact Lagrangian model.
    Exact,
}

/// Where the plate's own mass goes (its inertia J_O always counts).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PlateMass {
    /// At the true centroid, with its weight (exact).
    Centroid,
    /// Lumped at the axle, no weight (paper eq 7).
    Axle,
    /// Left out (paper eq 19).
    None,
}

/// Model options from the problem file.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelOptions {
    /// Paper model: eq 17 as printed, R(Fv cos ψ + Fr sin ψ)/(2 J_G), instead of superposition.
    #[serde(default)]
    pub eq17_literal: bool,
    /// Paper model, platform: add the carrier's vertical inertia m_app (R cos ψ)² to J.
    #[serde(default)]
    pub carrier_inertia: bool,
    /// Where the plate mass goes; default: centroid (exact), axle on ground / none on the rig (paper).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plate_mass: Option<PlateMass>,
    /// Exact model: the track's friction acts with the dynamic load
    /// N_c + m_plat g, N_c = Σ m (g + ÿ) of everything the contact carries,
    /// solved with q̈ each step; off, N = Fv (or the friction's
    /// `normal_force`), as the paper.
    #[serde(default, skip_serializing_if = "is_false")]
    pub contact_load: bool,
    /// Exact model: μ_r of a friction F_rail = μ_r N_c against the axle's
    /// vertical motion (the rig's carrier on its rails), generalised force
    /// −F_rail sign(ẏ_O) dy_O/dq; 0: none, as the paper. It takes sign(v)
    /// from the friction's treatment, so it needs a `friction` block.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub rail_friction: f64,
}

fn is_false(b: &bool) -> bool {
    !*b
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

/// The load friction acts with when it depends on the acceleration (the
/// dynamic contact load, docs/physics.md §5): each part is linear in q̈.
#[derive(Debug, Clone, Copy)]
pub struct DynamicLoad<D> {
    /// ∂N/∂q̈ of the track's normal load N (its value at q̈ = 0 is `normal`).
    pub normal_accel: D,
    /// The contact load N_c at q̈ = 0, N.
    pub contact: D,
    /// ∂N_c/∂q̈.
    pub contact_accel: D,
    /// The rail friction's arm μ_r |dy_O/dq|, m: its generalised force is
    /// −sign(v)·N_c·arm.
    pub rail_arm: D,
}

/// Kinetic and potential energy, J.
#[derive(Debug, Clone, Copy)]
pub struct Energies<D> {
    /// Kinetic energy, J.
    pub kinetic: D,
    /// Potential energy, J.
    pub potential: D,
}

/// Everything the equations of motion need at one (t, θ, q̇), computed once.
#[derive(Debug, Clone, Copy)]
pub struct Forces<D> {
    /// dθ/dt.
    pub theta_rate: D,
    /// dx/dq: output travel per rad of rotation.
    pub lever: D,
    /// d(dx/dq)/dθ.
    pub lever_rate: D,
    /// All generalised forces but friction, inertial terms included.
    pub drive: D,
    /// M(q).
    pub mass: D,
    /// Normal force friction acts with, N.
    pub normal: D,
    /// Physical power of the applied loads (exact kinematics), W.
    pub applied_power: D,
    /// The parts of the loads that depend on q̈; None: `normal` is the load.
    pub load: Option<DynamicLoad<D>>,
}

/// The terms of [`Forces`] that the motion alone needs: what every step of
/// a run without energy bookkeeping evaluates.
#[derive(Debug, Clone, Copy)]
pub struct MotionTerms<D> {
    /// dθ/dt.
    pub theta_rate: D,
    /// dx/dq.
    pub lever: D,
    /// All generalised forces but friction.
    pub drive: D,
    /// M(q).
    pub mass: D,
    /// Normal force friction acts with, N.
    pub normal: D,
    /// The parts of the loads that depend on q̈.
    pub load: Option<DynamicLoad<D>>,
}

impl<D> From<Forces<D>> for MotionTerms<D> {
    fn from(f: Forces<D>) -> Self {
        MotionTerms {
            theta_rate: f.theta_rate,
            lever: f.lever,
            drive: f.drive,
            mass: f.mass,
            normal: f.normal,
            load: f.load,
        }
    }
}

/// A forward model: M(q) q̈ = drive − μ(v)·N·dx/dq.
pub trait Model<D: Scalar>: Send + Sync {
    /// The terms of the equation of motion at (t, θ, q̇).
    fn forces(&self, t: D, theta: D, rate: D) -> Forces<D>;
    /// The terms the motion alone needs; a model may compute them more
    /// cheaply than [`Model::forces`], and must agree with it.
    fn motion_terms(&self, t: D, theta: D, rate: D) -> MotionTerms<D> {
        self.forces(t, theta, rate).into()
    }
    /// T and V.
    fn energies(&self, theta: D, rate: D) -> Energies<D>;
    /// Which family this is.
    fn kind(&self) -> ModelKind;

    /// dθ/dt given the rotation rate q̇.
    fn theta_rate(&self, theta: D, rate: D) -> D {
        self.forces(D::zero(), theta, rate).theta_rate
    }
    /// dx/dq.
    fn lever(&self, theta: D) -> D {
        self.forces(D::zero(), theta, D::zero()).lever
    }
    /// (drive, M).
    fn drive_and_mass(&self, t: D, theta: D, rate: D) -> (D, D) {
        let f = self.forces(t, theta, rate);
        (f.drive, f.mass)
    }
    /// Normal force for friction, N.
    fn normal_force(&self, t: D, theta: D) -> D {
        self.forces(t, theta, D::zero()).normal
    }
}

/// What a model is built from.
pub struct ModelParts<'a, D> {
    /// The shape.
    pub shape: &'a dyn Shape<D>,
    /// The plate's mass properties.
    pub plate: MassProperties<D>,
    /// The rig, loads, carried masses and friction.
    pub setup: &'a Setup,
    /// The setup's masses and load scale on the run's scalar: the values
    /// the model computes with (the setup's own, [`Parameters::of`], unless
    /// a tolerance analysis perturbs or differentiates them).
    pub parameters: Parameters<D>,
    /// Model options (the carrier's inertia, …).
    pub options: ModelOptions,
}

impl<'a, D: Scalar> ModelParts<'a, D> {
    /// The parts of a model of `setup` with the setup's own masses and loads.
    pub fn new(
        shape: &'a dyn Shape<D>,
        plate: MassProperties<D>,
        setup: &'a Setup,
        options: ModelOptions,
    ) -> Self {
        ModelParts {
            shape,
            plate,
            setup,
            parameters: Parameters::of(setup),
            options,
        }
    }
}

/// The scalar parameters of a setup that a model computes with, on the
/// run's scalar (docs/physics.md §3): the rig's masses, every carried mass
/// and a factor on the applied loads. The setup's own values lifted
/// ([`Parameters::of`]) reproduce the setup exactly; a tolerance analysis
/// perturbs them per sample, or seeds their derivative parts to
/// differentiate a run with respect to them.
#[derive(Debug, Clone, PartialEq)]
pub struct Parameters<D> {
    /// The platform's mass, kg (platform rig; 0 on the ground).
    pub platform_mass: D,
    /// The mass moving with the rig's carrier, kg (platform rig; 0 on the ground).
    pub applied_mass: D,
    /// Each carried mass, kg, in the order of [`Setup::carried`].
    pub carried: Vec<D>,
    /// A factor on every applied load (fv and fh): 1 as written.
    pub load_scale: D,
}

impl<D: Scalar> Parameters<D> {
    /// The setup's own values.
    pub fn of(setup: &Setup) -> Self {
        let (platform_mass, applied_mass) = match setup.rig {
            Rig::Platform {
                platform_mass,
                applied_mass,
                ..
            } => (platform_mass, applied_mass),
            Rig::Ground => (0.0, 0.0),
        };
        Parameters {
            platform_mass: D::from(platform_mass),
            applied_mass: D::from(applied_mass),
            carried: setup.carried.iter().map(|m| D::from(m.mass)).collect(),
            load_scale: D::one(),
        }
    }

    /// Total carried mass of one kind, and the part whose weight acts on
    /// the shape, kg: [`Setup::carried`] with these masses.
    pub fn carried(&self, setup: &Setup, moves: Moves) -> (D, D) {
        setup
            .carried
            .iter()
            .zip(&self.carried)
            .filter(|(m, _)| m.moves == moves)
            .fold((D::zero(), D::zero()), |(all, w), (m, mass)| {
                (
                    all + *mass,
                    w + if m.weight_on_shape { *mass } else { D::zero() },
                )
            })
    }
}

/// Applied force along travel and down, N, at (θ, t): (Fh, Fv), each
/// times the parameters' load scale.
pub(crate) fn applied<D: Scalar>(parts: &ModelParts<'_, D>, t: D, theta: D) -> (D, D) {
    let (setup, scale) = (parts.setup, parts.parameters.load_scale);
    let fv = setup.fv.eval(theta, t) * scale;
    let fh = setup
        .fh
        .as_ref()
        .map_or(D::zero(), |l| l.eval(theta, t) * scale);
    (fh, fv)
}
