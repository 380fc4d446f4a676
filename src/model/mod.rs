//! Forward models of a shape under load: the paper's equations literally, and
//! an exact one-degree-of-freedom Lagrangian model (docs/physics.md §5).
//!
//! Both are written as M(q) q̈ = drive(t, q, q̇) − μ(v)·N·dx/dq, with q the body
//! rotation (positive when the shape rolls toward smaller θ and pushes the
//! output forward) and x the output travel, v = (dx/dq)·q̇. The integrator
//! and the friction treatment are kept outside the models.

pub mod contact;
mod exact;
mod interface;
mod paper;
pub mod setup;

pub use exact::ExactModel;
pub use interface::{
    DynamicLoad, Energies, Forces, Model, ModelKind, ModelOptions, ModelParts, MotionTerms,
    Parameters, PlateMass,
};
pub use paper::PaperModel;
pub use setup::{
    CarriedMass, DirectionSpec, GroundSpec, LoadCase, Moves, PlatformSpec, Rig, Setup, SetupSpec,
    GRAVITY,
};

use crate::scalar::Scalar;

/// Build a model of the given kind.
pub fn build<'a, D: Scalar + 'a>(
    kind: ModelKind,
    parts: ModelParts<'a, D>,
) -> Box<dyn Model<D> + 'a> {
    match kind {
        ModelKind::Paper => Box::new(PaperModel::new(parts)),
        ModelKind::Exact => Box::new(ExactModel::new(parts)),
    }
}
