//! The validated section's types: its inputs, a calibration's correlation,
//! [`Uncertainty`] itself and what it is validated against ([`Nominal`]);
//! the sampling, the realisation and the calibration each work on them.

use std::path::Path;

use super::distribution::Law;
use super::field::Field;
use super::waviness::WavinessLaw;
use crate::model::Setup;
use crate::plate::Plate;
use crate::spec::uncertainty::Sampling;

/// One validated scalar input.
#[derive(Debug, Clone, PartialEq)]
pub struct Input {
    /// The field it changes.
    pub field: Field,
    /// Where the section gives it, for messages (`inputs[2]`, `from_fit`).
    pub source: String,
    /// The distribution of its change.
    pub law: Law,
    /// Whether the change is a fraction of the value (else in the field's unit).
    pub relative: bool,
    /// The field's value in the problem.
    pub nominal: f64,
    /// Where the distribution is centred, as a change from `nominal`: 0,
    /// or a calibration's estimate minus the problem's value.
    pub shift: f64,
    /// Whether a sample outside the field's physical domain is moved onto
    /// its edge (a calibration's normal approximation, whose estimate may sit
    /// on a bound the fit kept, e.g. μ_k = 0) rather than refused (a
    /// distribution the file gives, whose range must stay physical).
    pub clamped: bool,
}

impl Input {
    /// The field's value after `change`.
    pub fn value(&self, change: f64) -> f64 {
        if self.relative {
            self.nominal * (1.0 + change)
        } else {
            self.nominal + change
        }
    }
}

/// A calibration's inputs: they are the last `len` of [`Uncertainty::inputs`],
/// jointly normal with this correlation.
#[derive(Debug, Clone, PartialEq)]
pub struct Correlated {
    /// Index of the first of them.
    pub start: usize,
    /// The lower Cholesky factor of their correlation matrix.
    pub factor: nalgebra::DMatrix<f64>,
}

/// The validated `uncertainty` section.
#[derive(Debug, Clone, PartialEq)]
pub struct Uncertainty {
    /// The scalar inputs: those written, then a calibration's.
    pub inputs: Vec<Input>,
    /// The random radius error of the cut, if any.
    pub waviness: Option<WavinessLaw>,
    /// The calibration's correlation, if any.
    pub correlated: Option<Correlated>,
    /// Monte-Carlo samples.
    pub samples: usize,
    /// Seed of the sampling.
    pub seed: u64,
    /// Latin hypercube or Sobol.
    pub sampling: Sampling,
}

/// What a section is validated against: the problem's own setup, plate,
/// release and shape range.
pub struct Nominal<'a> {
    /// The setup.
    pub setup: &'a Setup,
    /// The plate.
    pub plate: &'a Plate,
    /// The release angle, rad.
    pub theta0: f64,
    /// The folder the problem file is in (a calibration's path is relative to it).
    pub base: &'a Path,
}

impl Uncertainty {
    /// Dimensions of a sample: one per scalar input, one per waviness coefficient.
    pub fn dimensions(&self) -> usize {
        self.inputs.len() + self.waviness.as_ref().map_or(0, |w| w.variances.len())
    }
}
