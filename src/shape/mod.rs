//! Shapes: a polar curve R(θ) about the axle, with R', R'', R''' at any θ.
//!
//! [`Shape`] is the one seam every model uses. It is generic over the scalar
//! so that the same shape serves plain runs and dual-number gradients.

mod any;
mod curve;
mod cut;
mod file;
mod formula;
mod ks;
mod log_spline;
mod spec;

use std::path::Path;

pub use any::AnyShape;
pub use curve::{check_radius, closes_on_itself, Domain, Radius, Shape, CHECK_SAMPLES, R_RANGE};
pub use cut::{Cut, Waviness};
pub use file::{shape_file_json, shape_samples, ShapeFile, SHAPE_FORMAT, SHAPE_SAMPLES};
pub use formula::FormulaShape;
pub use ks::{KsShape, Profile};
pub use log_spline::LogSpline;
pub use spec::{build_ks_shape, KsSpec, ProfileSpec, ShapeSpec, SplineSpec};

use crate::error::Result;

// A definition may name a shape file and a shape file may hold a
// definition: the two files do not call each other; these three, which
// no file of the module uses, tie them together.

/// Build a shape from its definition. `base` is the folder relative file
/// names are resolved against; errors name the field but not the origin.
pub fn build_shape(spec: &ShapeSpec, base: &Path) -> Result<AnyShape> {
    spec::build_shape_with(spec, base, |path| Ok(read_shape_file(path)?.0))
}

/// Read a shape file: the shape and the file as stored.
pub fn read_shape_file(path: &Path) -> Result<(AnyShape, ShapeFile)> {
    file::read_shape_file_with(path, build_shape)
}

/// A shape definition as given (from a file or argument named `origin`),
/// with a `file` reference resolved and loaded.
pub fn load_shape(spec: &ShapeSpec, base: &Path, origin: &str, field: &str) -> Result<AnyShape> {
    build_shape(spec, base).map_err(|e| e.within(origin, field))
}
