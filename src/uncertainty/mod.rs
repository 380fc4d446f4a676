//! Uncertain inputs: what a built shape's rig, load and cut may differ by,
//! sampled, and applied to a run (the `uncertainty` section of a problem
//! file, validated against the problem).
//!
//! An input names a problem field ([`Field`]) and a distribution of its
//! *change* from the value in the file: uniform over ± a half-width or
//! normal with a standard deviation, in the field's unit or as a fraction
//! of its value (`relative`). A calibration's estimates and covariance
//! (`from_fit`) give correlated normal inputs. A sample is one change per
//! input (and, for `cut.waviness`, the coefficients of one random radius
//! error); a [`Realisation`] applies it to a setup, a plate, a release and
//! a shape, on any scalar, so the same code runs the Monte-Carlo samples
//! and differentiates a run with respect to every input.

mod field;
mod fit;
mod realise;
mod sampling;
mod waviness;

pub use field::{Field, FieldUnit};
pub use fit::Calibration;
pub use realise::{Change, Realisation};
pub use sampling::Sample;
pub use waviness::WavinessLaw;

use std::path::Path;

use crate::error::{field_error, Error, Result};
use crate::model::Setup;
use crate::plate::Plate;
use crate::spec::uncertainty::{DistributionKind, InputSpec, Sampling, UncertaintySpec};

/// Most samples a section may ask for (a tolerance analysis runs one
/// simulation per sample and load case; robust design as many per iteration).
pub const MAX_SAMPLES: usize = 4096;
/// Largest cut error accepted (an offset's half-width or σ, a waviness'
/// σ), m: larger is another shape, not a cut error.
pub const MAX_CUT_ERROR: f64 = 0.01;

/// The distribution of one input's change.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Law {
    /// Uniform over ± `half_width`.
    Uniform {
        /// Half the range.
        half_width: f64,
    },
    /// Normal with standard deviation `sigma` about 0.
    Normal {
        /// The standard deviation.
        sigma: f64,
    },
}

impl Law {
    /// The change at probability `u` ∈ (0, 1) of the distribution.
    pub fn quantile(self, u: f64) -> f64 {
        match self {
            Law::Uniform { half_width } => half_width * (2.0 * u - 1.0),
            Law::Normal { sigma } => sigma * sampling::standard_normal_quantile(u),
        }
    }

    /// The standard deviation of the change.
    pub fn std(self) -> f64 {
        match self {
            Law::Uniform { half_width } => half_width / 3f64.sqrt(),
            Law::Normal { sigma } => sigma,
        }
    }

    /// The change a sensitivity is quoted for: one σ, or the half-width.
    pub fn swing(self) -> f64 {
        match self {
            Law::Uniform { half_width } => half_width,
            Law::Normal { sigma } => sigma,
        }
    }
}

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

impl UncertaintySpec {
    /// Validate against the problem; errors name the field inside the
    /// section (`inputs[1].half_width`).
    pub fn build(&self, nominal: &Nominal) -> Result<Uncertainty> {
        if !(2..=MAX_SAMPLES).contains(&self.samples) {
            return Err(field_error(
                "samples",
                format!("expected 2 to {MAX_SAMPLES} samples, got {}", self.samples),
            ));
        }
        let mut inputs = Vec::new();
        let mut waviness = None;
        for (i, spec) in self.inputs.iter().enumerate() {
            let at = |e: Error| e.within("", &format!("inputs[{i}]"));
            let field = Field::parse(&spec.field).map_err(at)?;
            if inputs.iter().any(|x: &Input| x.field == field)
                || (field == Field::CutWaviness && waviness.is_some())
            {
                return Err(at(field_error(
                    "field",
                    format!("{field} is already an uncertain input: give each field once"),
                )));
            }
            if field == Field::CutWaviness {
                waviness = Some(WavinessLaw::build(spec).map_err(at)?);
                continue;
            }
            inputs.push(input(spec, field, i, nominal).map_err(at)?);
        }
        let correlated = match &self.from_fit {
            Some(path) => Some(
                fit::inputs(&nominal.base.join(path), nominal, &mut inputs)
                    .map_err(|e| e.within("", "from_fit"))?,
            ),
            None => None,
        };
        if inputs.is_empty() && waviness.is_none() {
            return Err(field_error(
                "inputs",
                "expected at least one uncertain input (or from_fit)",
            ));
        }
        let section = Uncertainty {
            inputs,
            waviness,
            correlated,
            samples: self.samples,
            seed: self.seed,
            sampling: self.sampling,
        };
        section.check_dimensions()?;
        section.check_domain(nominal)?;
        Ok(section)
    }
}

impl Uncertainty {
    /// A calibration's parameters alone as the uncertainty of a problem
    /// (`nominal`), `samples` Latin-hypercube samples from `seed`.
    pub fn of_calibration(
        calibration: &Calibration,
        nominal: &Nominal,
        samples: usize,
        seed: u64,
    ) -> Result<Uncertainty> {
        let mut inputs = Vec::new();
        let correlated = fit::calibrated(calibration, nominal, &mut inputs)?;
        Ok(Uncertainty {
            inputs,
            waviness: None,
            correlated: Some(correlated),
            samples,
            seed,
            sampling: Sampling::Lhs,
        })
    }
}

/// One scalar input validated: its field's value in the problem, its law
/// with a non-negative finite width (relative widths below 1).
fn input(spec: &InputSpec, field: Field, index: usize, nominal: &Nominal) -> Result<Input> {
    let value = field
        .nominal(nominal.setup, nominal.plate, nominal.theta0)
        .map_err(|e| e.within("", ""))?;
    if spec.correlation_length.is_some() {
        return Err(field_error(
            "correlation_length",
            "only cut.waviness takes a correlation length",
        ));
    }
    let law = law(spec)?;
    if spec.relative && value == 0.0 {
        return Err(field_error(
            "relative",
            format!(
                "{field} is 0 in the problem: give its width in {} instead",
                field.unit()
            ),
        ));
    }
    if field == Field::CutOffset && law.swing() > MAX_CUT_ERROR {
        return Err(field_error(
            law_width_name(law),
            format!(
                "expected a cut offset of at most {MAX_CUT_ERROR} m, got {}",
                crate::error::short_number(law.swing())
            ),
        ));
    }
    Ok(Input {
        field,
        source: format!("inputs[{index}]"),
        law,
        relative: spec.relative,
        nominal: value,
        shift: 0.0,
        clamped: false,
    })
}

/// The distribution as written: `uniform` with a half-width or `normal`
/// with a σ (and not the other's width), each finite and ≥ 0, below 1
/// when relative.
fn law(spec: &InputSpec) -> Result<Law> {
    let width = |v: Option<f64>, name: &str| -> Result<f64> {
        let v =
            v.ok_or_else(|| field_error(name, format!("expected {name} for this distribution")))?;
        if !(v.is_finite() && v >= 0.0) {
            return Err(field_error(
                name,
                format!(
                    "expected a width ≥ 0, got {}",
                    crate::error::short_number(v)
                ),
            ));
        }
        if spec.relative && v >= 1.0 {
            return Err(field_error(
                name,
                format!("expected a relative width below 1 (a fraction of the value), got {v}"),
            ));
        }
        Ok(v)
    };
    let law = match spec.distribution {
        Some(DistributionKind::Uniform) => Law::Uniform {
            half_width: width(spec.half_width, "half_width")?,
        },
        Some(DistributionKind::Normal) => Law::Normal {
            sigma: width(spec.sigma, "sigma")?,
        },
        None => {
            return Err(field_error(
                "distribution",
                "expected \"uniform\" (with half_width) or \"normal\" (with sigma)",
            ))
        }
    };
    let other = match law {
        Law::Uniform { .. } => ("sigma", spec.sigma.is_some()),
        Law::Normal { .. } => ("half_width", spec.half_width.is_some()),
    };
    if other.1 {
        return Err(field_error(
            other.0,
            format!("a {} distribution does not take {}", law_name(law), other.0),
        ));
    }
    Ok(law)
}

fn law_name(law: Law) -> &'static str {
    match law {
        Law::Uniform { .. } => "uniform",
        Law::Normal { .. } => "normal",
    }
}

fn law_width_name(law: Law) -> &'static str {
    match law {
        Law::Uniform { .. } => "half_width",
        Law::Normal { .. } => "sigma",
    }
}

impl Uncertainty {
    /// Dimensions of a sample: one per scalar input, one per waviness coefficient.
    pub fn dimensions(&self) -> usize {
        self.inputs.len() + self.waviness.as_ref().map_or(0, |w| w.variances.len())
    }

    fn check_dimensions(&self) -> Result<()> {
        let max = sobol_burley::NUM_DIMENSIONS as usize;
        if self.sampling == Sampling::Sobol && self.dimensions() > max {
            return Err(field_error(
                "sampling",
                format!(
                    "Sobol sampling takes at most {max} dimensions; these inputs have {} (the waviness counts 2 per harmonic): use \"lhs\" or a longer correlation length",
                    self.dimensions()
                ),
            ));
        }
        Ok(())
    }

    /// Every uniform input's range, and every sample, within the fields'
    /// physical domain (μ ≥ 0, masses > 0, μ_k ≤ μ_s, …): an error names
    /// the input, the sample and the value.
    fn check_domain(&self, nominal: &Nominal) -> Result<()> {
        for input in &self.inputs {
            if let Law::Uniform { half_width } = input.law {
                for change in [-half_width, half_width] {
                    let value = input.value(change + input.shift);
                    if let Err(expected) = input.field.admits(value) {
                        return Err(Error::input("", &input.source, format!("the range of {} reaches {} at its {} end; expected {expected}: narrow half_width", input.field, crate::error::short_number(value), if change < 0.0 { "lower" } else { "upper" })));
                    }
                }
            }
        }
        for (i, sample) in self.draw(0).iter().enumerate() {
            self.check_sample(i, sample, nominal)?;
        }
        Ok(())
    }

    fn check_sample(&self, i: usize, sample: &Sample, nominal: &Nominal) -> Result<()> {
        for (input, change) in self.inputs.iter().zip(&sample.changes) {
            let value = input.value(*change);
            if let Err(expected) = input.field.admits(value) {
                return Err(Error::input(
                    "",
                    &input.source,
                    format!(
                        "sample {i} gives {} = {}; expected {expected}: narrow the distribution",
                        input.field,
                        crate::error::short_number(value)
                    ),
                ));
            }
        }
        let friction = self.realise(sample).friction(nominal.setup.friction);
        if let Some(f) = friction {
            if f.mu_k > f.mu_s {
                let source = self
                    .inputs
                    .iter()
                    .find(|x| matches!(x.field, Field::MuK | Field::MuS))
                    .map_or("inputs", |x| x.source.as_str());
                return Err(Error::input(
                    "",
                    source,
                    format!(
                        "sample {i} gives μ_k = {} > μ_s = {}; expected μ_k ≤ μ_s at every sample: narrow the ranges, or make both uncertain",
                        crate::error::short_number(f.mu_k),
                        crate::error::short_number(f.mu_s)
                    ),
                ));
            }
        }
        Ok(())
    }
}
