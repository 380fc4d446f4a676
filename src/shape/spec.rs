//! How a shape is written down in problem and shape files.
//!
//! Exactly one of `formula` (with optional `from`, `to`), `spline`, `ks` or
//! `file`:
//! ```json
//! {"formula": "2.75*0.0254*exp(0.32*theta+0.2*sin(theta))", "from": 0, "to": 6.283185307179586}
//! {"spline": {"theta": [0, 1, 2, 3, 4, 5], "r": [0.1, 0.11, 0.12, 0.12, 0.11, 0.1], "periodic": true}}
//! {"ks": {"fr": "200*theta/(2*pi)+100", "fv": 800, "r0": 0.077, "from": 0, "to": 6.283185307179586}}
//! {"file": "shape.json"}
//! ```

use std::path::Path;
use std::sync::Arc;

use serde::{Deserialize, Serialize};

use super::any::AnyShape;
use super::curve::check_radius;
use super::formula::FormulaShape;
use super::ks::{table_profile, KsShape, Profile};
use super::log_spline::LogSpline;
use crate::error::{field_error, Result};
use crate::expr::Expr;
use crate::numeric::spline::SplineBasis;

const TAU: f64 = std::f64::consts::TAU;

/// A shape definition.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShapeSpec {
    /// R(θ) in metres as a formula in `theta` (rad).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub formula: Option<String>,
    /// Start of the range of a formula shape, rad (default 0).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub from: Option<f64>,
    /// End of the range of a formula shape, rad (default 2π).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub to: Option<f64>,
    /// A cubic spline in ln R through (θ, R) points.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub spline: Option<SplineSpec>,
    /// The kinetic-shape equation from force profiles.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ks: Option<KsSpec>,
    /// A shape file, relative to the file that names it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub file: Option<String>,
}

/// A cubic spline in ln R through (θ, R) points.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SplineSpec {
    /// Angles, rad, strictly increasing.
    pub theta: Vec<f64>,
    /// Radii, m, all > 0.
    pub r: Vec<f64>,
    /// A closed wheel: period 2π (a last point at θ_0 + 2π repeating the first is dropped).
    #[serde(default)]
    pub periodic: bool,
}

/// The kinetic-shape equation: R'/R = Fr/Fv from R(from) = r0.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KsSpec {
    /// Horizontal ground reaction wanted, N.
    pub fr: ProfileSpec,
    /// Force pressed through the axle, N; must not vanish.
    pub fv: ProfileSpec,
    /// R at `from`, m.
    pub r0: f64,
    /// Start of the range, rad (default 0).
    #[serde(default)]
    pub from: f64,
    /// End of the range, rad (default 2π).
    #[serde(default = "full_turn")]
    pub to: f64,
}

fn full_turn() -> f64 {
    TAU
}

/// A force profile over θ: a number (N), a formula in `theta`, or a table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(
    untagged,
    expecting = "a number (N), a formula in theta, or {\"theta\": [...], \"value\": [...]}"
)]
pub enum ProfileSpec {
    /// A constant force, N.
    Constant(f64),
    /// A formula in `theta`, N.
    Formula(String),
    /// A cubic spline through a table.
    Table {
        /// Angles, rad, increasing.
        theta: Vec<f64>,
        /// Forces, N, one per angle.
        value: Vec<f64>,
    },
}

impl ProfileSpec {
    /// Parse into a profile; errors name no field (the caller knows it).
    pub fn build(&self) -> Result<Profile> {
        match self {
            ProfileSpec::Constant(c) if c.is_finite() => Ok(Profile::Constant(*c)),
            ProfileSpec::Constant(c) => Err(field_error(
                "",
                format!("expected a finite force in N, got {c}"),
            )),
            ProfileSpec::Formula(s) => Ok(Profile::Formula(Expr::parse(s, &["theta"])?)),
            ProfileSpec::Table { theta, value } => table_profile(theta, value),
        }
    }
}

impl ShapeSpec {
    fn kinds(&self) -> Vec<&'static str> {
        let mut kinds = Vec::new();
        if self.formula.is_some() {
            kinds.push("formula");
        }
        if self.spline.is_some() {
            kinds.push("spline");
        }
        if self.ks.is_some() {
            kinds.push("ks");
        }
        if self.file.is_some() {
            kinds.push("file");
        }
        kinds
    }
}

/// [`build_shape`](super::build_shape), with the reader of a `file`
/// reference passed in (`read_file` gets the file's path): a shape file
/// holds a definition, so the file format is built on this, not under it.
pub(super) fn build_shape_with(
    spec: &ShapeSpec,
    base: &Path,
    read_file: impl FnOnce(&Path) -> Result<AnyShape>,
) -> Result<AnyShape> {
    let kinds = spec.kinds();
    if kinds.len() != 1 {
        return Err(field_error(
            "",
            format!(
                "expected exactly one of formula, spline, ks, file; found {}",
                if kinds.is_empty() {
                    "none".to_string()
                } else {
                    kinds.join(", ")
                }
            ),
        ));
    }
    if (spec.from.is_some() || spec.to.is_some()) && spec.formula.is_none() {
        return Err(field_error(
            "from",
            "from/to go with formula (a spline or ks sets its own range)",
        ));
    }
    let shape = match (&spec.spline, &spec.ks, &spec.file) {
        (Some(spline), _, _) => spline_shape(spline).map_err(|e| e.within("", "spline"))?,
        (_, Some(ks), _) => ks_shape(ks).map_err(|e| e.within("", "ks"))?,
        (_, _, Some(file)) => return read_file(&base.join(file)),
        _ => formula_shape(spec)?,
    };
    check_radius(&shape, kinds[0])?;
    Ok(shape)
}

/// A KS shape (eqs 22–24) from its definition alone: its errors name the
/// definition's own fields (`fv`, `r0`, …), for callers such as the command
/// line whose arguments are those fields, not a `ks` section.
pub fn build_ks_shape(spec: &KsSpec) -> Result<AnyShape> {
    let shape = ks_shape(spec)?;
    check_radius(&shape, "")?;
    Ok(shape)
}

fn formula_shape(spec: &ShapeSpec) -> Result<AnyShape> {
    let (from, to) = (spec.from.unwrap_or(0.0), spec.to.unwrap_or(TAU));
    check_range(from, to)?;
    let expr = Expr::parse(spec.formula.as_deref().unwrap_or_default(), &["theta"])
        .map_err(|e| e.within("", "formula"))?;
    Ok(AnyShape::Formula(FormulaShape::new(expr, from, to)))
}

fn check_range(from: f64, to: f64) -> Result<()> {
    for (value, name) in [(from, "from"), (to, "to")] {
        if !(value.is_finite() && value.abs() <= 1000.0) {
            return Err(field_error(
                name,
                format!(
                    "expected a finite angle in rad with |θ| ≤ 1000, got {}",
                    crate::error::short_number(value)
                ),
            ));
        }
    }
    if from >= to {
        return Err(field_error(
            "to",
            format!("expected to > from, got from = {from} rad, to = {to} rad"),
        ));
    }
    if to - from > TAU + 1e-9 {
        return Err(field_error(
            "to",
            format!("expected a range of at most 2π rad, got {} rad", to - from),
        ));
    }
    Ok(())
}

fn spline_shape(spec: &SplineSpec) -> Result<AnyShape> {
    if spec.theta.len() != spec.r.len() {
        return Err(field_error(
            "r",
            format!(
                "expected as many radii as angles ({}), got {}",
                spec.theta.len(),
                spec.r.len()
            ),
        ));
    }
    log_spline_through(&spec.theta, &spec.r, spec.periodic)
}

/// The ln R spline through (θ, R) points; periodic with period 2π (a last
/// point at θ₀ + 2π repeating the first is dropped) or open.
pub(crate) fn log_spline_through(theta: &[f64], r: &[f64], periodic: bool) -> Result<AnyShape> {
    if let Some(i) = r.iter().position(|v| !(v.is_finite() && *v > 0.0)) {
        return Err(field_error(
            format!("r[{i}]"),
            format!("expected a radius > 0 m, got {}", r[i]),
        ));
    }
    if let (Some(first), Some(last)) = (theta.first(), theta.last()) {
        if last - first > TAU + 1e-9 {
            return Err(field_error(
                "theta",
                "expected the angles to span at most 2π rad",
            ));
        }
    }
    let mut n = theta.len();
    let basis = if periodic {
        if n > 1 && (theta[n - 1] - theta[0] - TAU).abs() < 1e-9 {
            n -= 1;
        }
        SplineBasis::periodic(&theta[..n], TAU)?
    } else {
        SplineBasis::open(theta)?
    };
    Ok(AnyShape::Spline(LogSpline::new(
        Arc::new(basis),
        r[..n].iter().map(|v| v.ln()).collect(),
    )))
}

fn ks_shape(spec: &KsSpec) -> Result<AnyShape> {
    check_range(spec.from, spec.to)?;
    let fr = spec.fr.build().map_err(|e| e.within("", "fr"))?;
    let fv = spec.fv.build().map_err(|e| e.within("", "fv"))?;
    for (name, p) in [("fr", &spec.fr), ("fv", &spec.fv)] {
        if let ProfileSpec::Table { theta, .. } = p {
            if theta.first().is_some_and(|t| *t > spec.from + 1e-12)
                || theta.last().is_some_and(|t| *t < spec.to - 1e-12)
            {
                return Err(field_error(
                    format!("{name}.theta"),
                    format!(
                        "expected the table to cover [{}, {}] rad",
                        spec.from, spec.to
                    ),
                ));
            }
        }
    }
    Ok(AnyShape::Ks(KsShape::new(
        fr, fv, spec.r0, spec.from, spec.to,
    )?))
}
