//! `shape.json`: a shape's definition plus samples any program can redraw.
//!
//! ```json
//! {"format": "kinshape-shape", "version": 1,
//!  "units": {"theta": "rad", "r": "m"},
//!  "definition": {"ks": {"fr": "200*theta/(2*pi)+100", "fv": 800, "r0": 0.077}},
//!  "from": 0.0, "to": 6.283185307179586, "closed": false,
//!  "samples": [[0.0, 0.077], ...]}
//! ```
//! `definition` is any [`ShapeSpec`] except `file`; without it the shape is the
//! ln R spline through `samples` (periodic when `closed`), so files written by
//! other tools load too.

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::any::AnyShape;
use super::curve::{check_radius, Shape};
use super::spec::{log_spline_through, ShapeSpec};
use crate::error::{Error, Result};

/// The `format` tag of a shape file.
pub const SHAPE_FORMAT: &str = "kinshape-shape";
/// Number of evenly spaced samples written (every 0.25° over a full turn).
pub const SHAPE_SAMPLES: usize = 1441;

/// Units of the samples (always rad and m; written for readers).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Units {
    pub theta: String,
    pub r: String,
}

impl Default for Units {
    fn default() -> Self {
        Units {
            theta: "rad".into(),
            r: "m".into(),
        }
    }
}

/// The file as stored.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShapeFile {
    /// Always `kinshape-shape`.
    pub format: String,
    /// The format's version.
    pub version: u32,
    /// The shape's name.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// Units of the samples' θ and R (`rad`, `m`).
    #[serde(default)]
    pub units: Units,
    /// How the shape was defined, when known (rebuilt exactly on reading).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub definition: Option<ShapeSpec>,
    /// Start of the range, rad.
    pub from: f64,
    /// End of the range, rad.
    pub to: f64,
    /// Whether the shape closes on itself.
    pub closed: bool,
    /// [θ (rad), R (m)] at evenly spaced angles from `from` to `to`.
    pub samples: Vec<[f64; 2]>,
}

/// The file contents for a shape and its definition.
pub fn shape_file_json(
    shape: &AnyShape,
    definition: Option<&ShapeSpec>,
    name: Option<&str>,
) -> Result<String> {
    let domain = Shape::<f64>::domain(shape);
    let samples = shape_samples(shape);
    let file = ShapeFile {
        format: SHAPE_FORMAT.into(),
        version: 1,
        name: name.map(str::to_string),
        units: Units::default(),
        definition: definition.cloned(),
        from: domain.from,
        to: domain.to,
        closed: domain.closed,
        samples,
    };
    crate::io::to_json_pretty(&file)
}

/// A shape's `samples` as shape.json has them: [θ (rad), R (m)] at
/// [`SHAPE_SAMPLES`] evenly spaced angles over its range.
pub fn shape_samples(shape: &AnyShape) -> Vec<[f64; 2]> {
    Shape::<f64>::domain(shape)
        .grid(SHAPE_SAMPLES)
        .map(|t| [t, Shape::<f64>::radius(shape, t).r])
        .collect()
}

/// [`read_shape_file`](super::read_shape_file), with the builder of the
/// file's `definition` passed in (`build` gets the definition and the
/// file's folder): a definition may name a shape file, so the builder sits
/// above the file format.
pub(super) fn read_shape_file_with(
    path: &Path,
    build: impl FnOnce(&ShapeSpec, &Path) -> Result<AnyShape>,
) -> Result<(AnyShape, ShapeFile)> {
    let origin = path.display().to_string();
    let file: ShapeFile = crate::io::read_json(path)?;
    if file.format != SHAPE_FORMAT {
        return Err(Error::input(
            &origin,
            "format",
            format!("expected \"{SHAPE_FORMAT}\", got \"{}\"", file.format),
        ));
    }
    if file.version != 1 {
        return Err(Error::input(
            &origin,
            "version",
            format!("expected 1, got {}", file.version),
        ));
    }
    let base = path.parent().unwrap_or(Path::new("."));
    let shape = match &file.definition {
        Some(spec) if spec.file.is_some() => {
            return Err(Error::input(
                &origin,
                "definition.file",
                "a shape file's definition cannot name another file",
            ))
        }
        Some(spec) => build(spec, base).map_err(|e| e.within(&origin, "definition"))?,
        None => from_samples(&file).map_err(|e| e.within(&origin, "samples"))?,
    };
    Ok((shape, file))
}

fn from_samples(file: &ShapeFile) -> Result<AnyShape> {
    let theta: Vec<f64> = file.samples.iter().map(|s| s[0]).collect();
    let r: Vec<f64> = file.samples.iter().map(|s| s[1]).collect();
    let shape = log_spline_through(&theta, &r, file.closed)?;
    check_radius(&shape, "")?;
    Ok(shape)
}
