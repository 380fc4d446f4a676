//! `from_fit`: a calibration's estimates and covariance as correlated
//! normal inputs (the `kinshape fit --json` output: each parameter's value
//! and standard error, and their correlation).

use std::collections::BTreeMap;
use std::path::Path;

use nalgebra::DMatrix;
use serde::Deserialize;

use super::{Correlated, Field, Input, Law, Nominal};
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

/// Append the calibration's parameters to `inputs` (normal, centred on the
/// estimates, each with its standard error) and return their correlation's
/// Cholesky factor.
pub(super) fn inputs(
    path: &Path,
    nominal: &Nominal,
    inputs: &mut Vec<Input>,
) -> Result<Correlated> {
    let origin = path.display().to_string();
    let fit: FitFile = crate::io::read_json(path)?;
    let start = inputs.len();
    let mut kept = Vec::new();
    for (i, name) in fit.order.iter().enumerate() {
        let Some(field) = field_of(name).map_err(|e| e.within(&origin, "order"))? else {
            continue;
        };
        let estimate = fit.params.get(name).ok_or_else(|| {
            Error::input(
                &origin,
                "params",
                format!("expected an estimate of {name}, listed in order"),
            )
        })?;
        if !(estimate.value.is_finite() && estimate.std.is_finite() && estimate.std >= 0.0) {
            return Err(Error::input(
                &origin,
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
            law: Law::Normal {
                sigma: estimate.std,
            },
            relative: false,
            nominal: value,
            shift: estimate.value - value,
            clamped: true,
        });
        kept.push(i);
    }
    if kept.is_empty() {
        return Err(Error::input(
            &origin,
            "order",
            "expected at least one fitted rig parameter",
        ));
    }
    let n = fit.order.len();
    if fit.correlation.len() != n || fit.correlation.iter().any(|row| row.len() != n) {
        return Err(Error::input(
            &origin,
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
            Error::input(&origin, "correlation", "expected a correlation matrix (symmetric, positive semi-definite, ones on the diagonal)")
        })?;
    Ok(Correlated { start, factor })
}
