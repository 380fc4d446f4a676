//! `from_fit`: a calibration's estimates and covariance as correlated
//! normal inputs (the `kinshape fit --json` output: each parameter's value
//! and standard error, and their correlation).

use std::collections::BTreeMap;
use std::path::Path;

use nalgebra::DMatrix;
use serde::Deserialize;

use super::distribution::Law;
use super::field::Field;
use super::section::{Correlated, Input, Nominal};
use crate::error::{field_error, Error, Result};

/// The parts of a fit report read here.
#[derive(Deserialize)]
struct FitFile {
    params: BTreeMap<String, Estimate>,
    correlation: Vec<Vec<f64>>,
    order: Vec<String>,
}

#[derive(Deserialize)]
struct Estimate {
    value: f64,
    std: f64,
}

/// The uncertain field a fitted parameter is, None for a measurement's
/// nuisance (a time or x offset of the recording: not a property of the
/// built rig, so not carried to another run).
fn field_of(name: &str) -> Result<Option<Field>> {
    Ok(Some(match name {
        "mu_s" => Field::MuS,
        "mu_k" => Field::MuK,
        "c_f" => Field::CF,
        "platform_mass" => Field::PlatformMass,
        "applied_mass" => Field::AppliedMass,
        "axle_mass" => Field::AxleMass,
        "theta0" => Field::StartTheta,
        "t_offset" | "x_offset" => return Ok(None),
        other => {
            return Err(field_error(
                "",
                format!(
                    "the fit's parameter {other} is not an uncertain input kinshape can carry (mu_s, mu_k, c_f, platform_mass, applied_mass, axle_mass, theta0; t_offset and x_offset are left out)"
                ),
            ))
        }
    }))
}

/// A calibration's parameters: names (as `fit` calls them), estimates
/// with standard errors in that order, and their correlation.
pub struct Calibration<'a> {
    /// Parameter names, in the order of `estimates` and `correlation`.
    pub order: &'a [String],
    /// (value, standard error) of each.
    pub estimates: Vec<(f64, f64)>,
    /// Their correlation matrix.
    pub correlation: &'a [Vec<f64>],
}

/// Append the calibration in `path` to `inputs` (see [`calibrated`]).
pub(super) fn inputs(
    path: &Path,
    nominal: &Nominal,
    inputs: &mut Vec<Input>,
) -> Result<Correlated> {
    let origin = path.display().to_string();
    let fit: FitFile = crate::io::read_json(path)?;
    let estimates = fit
        .order
        .iter()
        .map(|name| {
            fit.params
                .get(name)
                .map(|e| (e.value, e.std))
                .ok_or_else(|| {
                    Error::input(
                        &origin,
                        "params",
                        format!("expected an estimate of {name}, listed in order"),
                    )
                })
        })
        .collect::<Result<Vec<_>>>()?;
    let calibration = Calibration {
        order: &fit.order,
        estimates,
        correlation: &fit.correlation,
    };
    calibrated(&calibration, nominal, inputs).map_err(|e| e.within(&origin, ""))
}

/// Append a calibration's parameters to `inputs` (normal, centred on the
/// estimates, each with its standard error, moved onto their physical edge
/// where they reach past it) and return their correlation's Cholesky factor.
pub(super) fn calibrated(
    fit: &Calibration,
    nominal: &Nominal,
    inputs: &mut Vec<Input>,
) -> Result<Correlated> {
    let start = inputs.len();
    let mut kept = Vec::new();
    for (i, name) in fit.order.iter().enumerate() {
        let Some(field) = field_of(name).map_err(|e| e.within("", "order"))? else {
            continue;
        };
        let (estimate, std) = fit
            .estimates
            .get(i)
            .copied()
            .unwrap_or((f64::NAN, f64::NAN));
        if !(estimate.is_finite() && std.is_finite() && std >= 0.0) {
            return Err(field_error(
                format!("params.{name}"),
                "expected a finite value and standard error ≥ 0",
            ));
        }
        if inputs.iter().any(|x| x.field == field) {
            return Err(field_error(
                "",
                format!("{field} is both an input and a fitted parameter: give it once"),
            ));
        }
        let value = field
            .nominal(nominal.setup, nominal.plate, nominal.theta0)
            .map_err(|e| e.within("", ""))?;
        inputs.push(Input {
            field,
            source: format!("from_fit ({name})"),
            law: Law::Normal { sigma: std },
            relative: false,
            nominal: value,
            shift: estimate - value,
            clamped: true,
        });
        kept.push(i);
    }
    if kept.is_empty() {
        return Err(field_error(
            "order",
            "expected at least one fitted rig parameter",
        ));
    }
    let n = fit.order.len();
    if fit.correlation.len() != n || fit.correlation.iter().any(|row| row.len() != n) {
        return Err(field_error(
            "correlation",
            format!("expected a {n} × {n} matrix (one row per parameter in order)"),
        ));
    }
    let corr = DMatrix::from_fn(kept.len(), kept.len(), |a, b| {
        fit.correlation[kept[a]][kept[b]]
    });
    // A correlation the data leave singular (|ρ| = 1) is nudged to positive
    // definite: the sampled inputs stay on the estimate's line.
    let factor = (0..6)
        .find_map(|k| {
            let ridge = if k == 0 { 0.0 } else { 10f64.powi(k - 13) };
            let m = &corr + DMatrix::identity(kept.len(), kept.len()) * ridge;
            m.cholesky().map(|c| c.l())
        })
        .ok_or_else(|| {
            field_error("correlation", "expected a correlation matrix (symmetric, positive semi-definite, ones on the diagonal)")
        })?;
    Ok(Correlated { start, factor })
}
