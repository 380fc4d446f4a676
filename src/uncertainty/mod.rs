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

mod distribution;
mod field;
mod fit;
mod limits;
mod realise;
mod sampling;
mod section;
mod waviness;

pub use distribution::Law;
pub use field::{Field, FieldUnit};
pub use fit::Calibration;
pub use limits::{MAX_CUT_ERROR, MAX_SAMPLES};
pub use realise::{Change, Realisation};
pub use sampling::Sample;
pub use section::{Correlated, Input, Nominal, Uncertainty};
pub use waviness::WavinessLaw;

use crate::error::{field_error, Error, Result};
use crate::spec::uncertainty::{DistributionKind, InputSpec, Sampling, UncertaintySpec};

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
