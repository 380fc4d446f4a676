//! Forces applied at the axle: a constant, a formula in `theta` and `t`, or a
//! measured time series (e.g. a force plate at 50 Hz) interpolated linearly.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{field_error, Error, Result};
use crate::expr::Expr;
use crate::scalar::Scalar;

/// Largest number of rows read from a load CSV.
pub const MAX_ROWS: usize = 10_000_000;

/// How a load is written in a problem file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(
    untagged,
    expecting = "a number (N), a formula in theta and t, or {\"csv\": path, \"time_column\": name, \"force_column\": name}"
)]
pub enum LoadSpec {
    /// A constant force, N.
    Constant(f64),
    /// A formula in `theta` and `t`, N.
    Formula(String),
    /// A column of a CSV file, N.
    Csv(CsvLoadSpec),
}

/// A load read from a recording: a CSV file with a header row, or (by the
/// extension) a C3D file's force plates or an OpenSim `.mot`/`.sto` file's
/// ground reactions ([`crate::recording`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CsvLoadSpec {
    /// Path, relative to the problem file.
    pub csv: String,
    /// The column of times, s (default `t`).
    #[serde(default = "default_time_column")]
    pub time_column: String,
    /// The column of forces, N. In a C3D file `fv`, the vertical ground
    /// reaction; in a .mot file a column (`1_ground_force_vy`) or `fv`, all
    /// vertical columns summed.
    pub force_column: String,
    /// Multiplies every value (e.g. a sign, or N per unit).
    #[serde(default = "one")]
    pub scale: f64,
    /// Seconds subtracted from the file's times: the run's t = 0 is the file's `time_offset`.
    #[serde(default)]
    pub time_offset: f64,
    /// A C3D file's force plate, 1-based (default: every plate summed).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plate: Option<usize>,
    /// Zero-phase fourth-order Butterworth low-pass first, Hz.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lowpass_hz: Option<f64>,
    /// Resample to this rate, Hz, when the recording is faster.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rate_hz: Option<f64>,
}

impl CsvLoadSpec {
    /// What is read from the file, for telling two loads of one file apart:
    /// the columns, the plate and the processing.
    pub fn source_key(&self) -> String {
        format!(
            "{} {} {:?} {:?} {:?}",
            self.time_column, self.force_column, self.plate, self.lowpass_hz, self.rate_hz
        )
    }

    /// The processing asked for.
    pub fn processing(&self) -> crate::recording::Processing {
        crate::recording::Processing {
            lowpass_hz: self.lowpass_hz,
            rate_hz: self.rate_hz,
        }
    }
}

/// The (t s, F N) samples a load spec names in the file at `path`: a CSV's
/// two columns, a C3D file's vertical reaction (of `plate`, or every
/// plate's), a .mot file's column; low-passed and resampled as asked.
/// Errors name the file and the field (`plate`, `force_column`, …).
pub fn read_load_series(spec: &CsvLoadSpec, path: &Path) -> Result<(Vec<f64>, Vec<f64>)> {
    use crate::recording::{read_force_recording, Format, Signal};
    let origin = path.display().to_string();
    let format = Format::of(path);
    let (t, f) = match format {
        Format::Csv => {
            if spec.plate.is_some() {
                return Err(Error::input(
                    &origin,
                    "plate",
                    "a plate is chosen in a C3D recording; this is a CSV file",
                ));
            }
            read_two_columns(path, &spec.time_column, &spec.force_column)?
        }
        Format::C3d | Format::Mot => {
            let recording = read_force_recording(path)?;
            let which = match (format, spec.plate, spec.force_column.as_str()) {
                (Format::C3d, Some(k), "fv") => Signal::Plate(k),
                (_, None, "fv") => Signal::Total,
                (Format::Mot, None, column) => Signal::Column(column.to_string()),
                (Format::Mot, Some(_), _) => {
                    return Err(Error::input(&origin, "plate", "a plate is chosen in a C3D recording; this is an OpenSim file: name its force_column"))
                }
                (_, _, other) => {
                    return Err(Error::input(
                        &origin,
                        "force_column",
                        format!("'{other}': a C3D recording's force is the vertical ground reaction, force_column \"fv\" (with \"plate\" for one plate)"),
                    ))
                }
            };
            let f = recording
                .signal(&which)
                .map_err(|e| e.within(&origin, ""))?;
            (recording.t, f)
        }
    };
    spec.processing()
        .apply(t, f)
        .map_err(|e| e.within(&origin, ""))
}

fn default_time_column() -> String {
    "t".into()
}

fn one() -> f64 {
    1.0
}

/// A validated load, N.
#[derive(Debug, Clone)]
pub enum Load {
    /// A constant force, N.
    Constant(f64),
    /// Over (theta, t).
    Formula(Expr),
    /// Samples (t s, F N); held at the end values outside their span.
    Series {
        /// Times, s, increasing.
        t: Vec<f64>,
        /// Forces, N, one per time.
        f: Vec<f64>,
    },
}

impl Load {
    /// F at contact angle θ and time t.
    pub fn eval<D: Scalar>(&self, theta: D, t: D) -> D {
        match self {
            Load::Constant(c) => D::from(*c),
            Load::Formula(e) => e.eval(&[theta, t]),
            Load::Series { t: ts, f } => interpolate(ts, f, t),
        }
    }

    /// Whether the load changes with time (a stuck shape may start later).
    pub fn varies_in_time(&self) -> bool {
        match self {
            Load::Constant(_) => false,
            Load::Formula(e) => e.uses("t"),
            Load::Series { .. } => true,
        }
    }

    /// The value if constant.
    pub fn constant(&self) -> Option<f64> {
        match self {
            Load::Constant(c) => Some(*c),
            _ => None,
        }
    }
}

fn interpolate<D: Scalar>(ts: &[f64], f: &[f64], t: D) -> D {
    let x = t.re();
    if x <= ts[0] {
        return D::from(f[0]);
    }
    if x >= ts[ts.len() - 1] {
        return D::from(f[f.len() - 1]);
    }
    let i = ts.partition_point(|v| *v <= x) - 1;
    let w = (t - ts[i]) / (ts[i + 1] - ts[i]);
    w * (f[i + 1] - f[i]) + f[i]
}

impl LoadSpec {
    /// Validate; `base` resolves CSV paths. Errors name no origin.
    pub fn build(&self, base: &Path) -> Result<Load> {
        match self {
            LoadSpec::Constant(c) if c.is_finite() => Ok(Load::Constant(*c)),
            LoadSpec::Constant(c) => Err(field_error(
                "",
                format!("expected a finite force in N, got {c}"),
            )),
            LoadSpec::Formula(s) => Ok(Load::Formula(Expr::parse(s, &["theta", "t"])?)),
            LoadSpec::Csv(c) => read_series(c, base),
        }
    }
}

fn read_series(spec: &CsvLoadSpec, base: &Path) -> Result<Load> {
    let path = base.join(&spec.csv);
    let (t, f) =
        read_load_series(spec, &path).map_err(|e| e.within(&path.display().to_string(), ""))?;
    if !spec.scale.is_finite() {
        return Err(field_error("scale", "expected a finite number"));
    }
    if !spec.time_offset.is_finite() {
        return Err(field_error("time_offset", "expected a finite time in s"));
    }
    Ok(Load::Series {
        t: t.iter().map(|v| v - spec.time_offset).collect(),
        f: f.iter().map(|v| v * spec.scale).collect(),
    })
}

/// Two named numeric columns of a CSV with a header row; the first must be
/// strictly increasing. Errors name the file's line (1-based) and column.
pub fn read_two_columns(path: &Path, x_name: &str, y_name: &str) -> Result<(Vec<f64>, Vec<f64>)> {
    let text = crate::io::read_text(path)?;
    parse_two_columns(&text, &path.display().to_string(), x_name, y_name, false)
}

/// [`read_two_columns`] on text read from `origin`; with `skip_blank`, rows
/// where either of the two cells is empty (a curve not drawn, a marker lost)
/// are left out instead of refused.
pub fn parse_two_columns(
    text: &str,
    origin: &str,
    x_name: &str,
    y_name: &str,
    skip_blank: bool,
) -> Result<(Vec<f64>, Vec<f64>)> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty() && !l.starts_with('#'));
    let (_, header) = lines.next().ok_or_else(|| {
        Error::input(
            origin,
            "",
            "expected a header row and at least two data rows; the file is empty",
        )
    })?;
    let names: Vec<&str> = header
        .split(',')
        .map(|s| s.trim().trim_matches('"'))
        .collect();
    let find = |name: &str| {
        names.iter().position(|n| *n == name).ok_or_else(|| {
            Error::input(
                origin,
                name,
                format!("no such column; the header has {}", names.join(", ")),
            )
        })
    };
    let (xi, yi) = (find(x_name)?, find(y_name)?);
    let (mut xs, mut ys) = (Vec::new(), Vec::new());
    for (row, line) in lines {
        if xs.len() >= MAX_ROWS {
            return Err(Error::input(
                origin,
                "",
                format!("more than {MAX_ROWS} rows"),
            ));
        }
        let cells: Vec<&str> = line.split(',').collect();
        let blank = |i: usize| cells.get(i).is_none_or(|c| c.trim().is_empty());
        if skip_blank && (blank(xi) || blank(yi)) {
            continue;
        }
        let cell = |i: usize, name: &str| -> Result<f64> {
            let text = cells.get(i).map(|s| s.trim()).unwrap_or("");
            text.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    Error::input(
                        origin,
                        format!("line {} column {name}", row + 1),
                        format!("expected a finite number, got '{text}'"),
                    )
                })
        };
        let (x, y) = (cell(xi, x_name)?, cell(yi, y_name)?);
        if xs.last().is_some_and(|p| x <= *p) {
            return Err(Error::input(
                origin,
                format!("line {} column {x_name}", row + 1),
                "expected strictly increasing values",
            ));
        }
        xs.push(x);
        ys.push(y);
    }
    if xs.len() < 2 {
        return Err(Error::input(
            origin,
            "",
            format!("expected at least two data rows, got {}", xs.len()),
        ));
    }
    Ok((xs, ys))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_time_offset_moves_the_runs_zero_to_that_time_of_the_file() {
        let dir = std::env::temp_dir().join(format!("kinshape-load-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("f.csv"), "t,fv\n0,0\n1,100\n2,300\n").unwrap();
        let spec = LoadSpec::Csv(CsvLoadSpec {
            csv: "f.csv".into(),
            time_column: "t".into(),
            force_column: "fv".into(),
            scale: 2.0,
            time_offset: 1.0,
            plate: None,
            lowpass_hz: None,
            rate_hz: None,
        });
        let load = spec.build(&dir).unwrap();
        // The run's t = 0.5 s is the file's 1.5 s: (100 + 300)/2 × 2.
        let f: f64 = load.eval(0.0, 0.5);
        assert!((f - 400.0).abs() < 1e-12, "{f}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
