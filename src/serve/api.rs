//! What each API call does, on bodies in and JSON or bytes out: the same
//! validation, design pipeline and writers as the command line, with no
//! file paths (a problem naming a CSV or a shape file is refused: uploads
//! are bodies, downloads are responses).

use std::path::Path;

use serde::Deserialize;
use serde_json::{json, Value};

use crate::design::report::{designed_problem, scenario_series};
use crate::design::{
    build_design, choose_start, describe_error, solve_prepared, DesignOutcome, DesignProblem,
    ErrorUnit, Prepared,
};
use crate::error::{Error, Result};
use crate::export::{export_files, ExportPaths, ExportSettings};
use crate::optim::{Iteration, Observer};
use crate::problem::{Problem, ProblemSpec};
use crate::shape::{
    build_shape, shape_file_json, shape_samples, AnyShape, LogSpline, Shape, ShapeSpec,
};
use crate::trajectory::TrajectoryRow;

/// How a problem body is named in error messages (the command line names the file).
pub const PROBLEM_ORIGIN: &str = "problem";
/// How an export body is named in error messages.
pub const EXPORT_ORIGIN: &str = "export request";

/// Keys that name a file of the machine in the problem schema: a load's or
/// a target's `csv`, a shape's `file`.
const PATH_KEYS: [&str; 2] = ["csv", "file"];

/// The first field of `value` that names a file, as a field path.
fn path_field(value: &Value, at: &str) -> Option<String> {
    let join = |key: &str| {
        if at.is_empty() {
            key.to_string()
        } else {
            format!("{at}.{key}")
        }
    };
    match value {
        Value::Object(map) => map.iter().find_map(|(k, v)| {
            if PATH_KEYS.contains(&k.as_str()) {
                Some(join(k))
            } else {
                path_field(v, &join(k))
            }
        }),
        Value::Array(items) => items
            .iter()
            .enumerate()
            .find_map(|(i, v)| path_field(v, &format!("{at}[{i}]"))),
        _ => None,
    }
}

/// Parse `text` as `T` (field paths in errors), refusing any field that names a file.
fn parse_body<T: serde::de::DeserializeOwned>(text: &str, origin: &str) -> Result<T> {
    let parsed: T = crate::io::parse_json(text, origin)?;
    let value: Value = serde_json::from_str(text)
        .map_err(|e| Error::input(origin, "", format!("expected JSON: {e}")))?;
    if let Some(field) = path_field(&value, "") {
        return Err(Error::input(
            origin,
            field,
            "the designer reads no file of the machine: give the values in the body \
             (samples for a target, a constant or formula for a load, a spline for a shape)",
        ));
    }
    Ok(parsed)
}

/// A problem body validated as the command line validates a problem file,
/// with its design section as written, and within the designer's bound on
/// a run's samples.
pub fn parse_problem(text: &str) -> Result<(Problem, Option<crate::spec::DesignSpec>)> {
    let spec: ProblemSpec = parse_body(text, PROBLEM_ORIGIN)?;
    let parsed = Problem::with_design(spec, Path::new(""), PROBLEM_ORIGIN)?;
    let samples = parsed.0.duration * parsed.0.output_rate;
    if samples > MAX_RUN_SAMPLES {
        return Err(Error::input(
            PROBLEM_ORIGIN,
            "output_rate",
            format!(
                "expected at most {MAX_RUN_SAMPLES:e} samples (duration × output_rate) in the \
                 designer, got {}",
                crate::error::short_number(samples)
            ),
        ));
    }
    Ok(parsed)
}

/// Most samples of a run the designer answers with (duration ×
/// output_rate): a run's answer is some 140 bytes a sample, so 14 MB at most
/// (the command line takes 1e6).
pub const MAX_RUN_SAMPLES: f64 = 1e5;

/// The largest design the designer takes, knot·s: knots × duration (s) ×
/// load cases × starts. The work of each iteration grows with each factor
/// (recover_ks2 is 12.8; 64 knots over 31 s, or 16 knots over 0.8 s under
/// 156 load cases, are at the bound); the command line takes any.
pub const MAX_DESIGN_SIZE: f64 = 2000.0;

/// Refuse a design larger than [`MAX_DESIGN_SIZE`] before any work, naming
/// the factor that is furthest above its shipped problems' size.
fn check_design_size(problem: &Problem, design: &crate::spec::DesignSpec) -> Result<()> {
    // A knot count out of range gets the design's own message.
    if design.knots > crate::design::build::MAX_KNOTS {
        return Ok(());
    }
    // A robust objective runs every load case for each of its samples.
    let samples = design
        .uncertainty
        .filter(|u| u.objective != crate::spec::uncertainty::Objective::Nominal)
        .map_or(1, |u| {
            u.samples.unwrap_or(crate::design::robust::DEFAULT_SAMPLES)
        });
    let cases = design.scenarios.len().max(1) * samples;
    let starts = design.solver.starts.max(1);
    let size = design.knots as f64 * problem.duration * cases as f64 * starts as f64;
    if size <= MAX_DESIGN_SIZE {
        return Ok(());
    }
    let factors = [
        (design.knots as f64 / 16.0, "design.knots"),
        (problem.duration / 1.0, "duration"),
        (
            cases as f64 / 4.0,
            if samples > 1 {
                "design.uncertainty.samples"
            } else {
                "design.scenarios"
            },
        ),
        (starts as f64 / 4.0, "design.solver.starts"),
    ];
    let field = factors
        .iter()
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .map_or("design.knots", |f| f.1);
    Err(Error::input(
        PROBLEM_ORIGIN,
        field,
        format!(
            "expected a design of at most {MAX_DESIGN_SIZE} knot·s in the designer (knots × \
             duration × load cases × robust samples × starts), got {} knots × {} s × {cases} × {starts} = {} \
             (the command line takes it)",
            design.knots,
            crate::error::short_number(problem.duration),
            crate::error::short_number(size)
        ),
    ))
}

/// Most solver iterations a design through the API may ask for: a solve
/// holds one of the few slots, so its time is capped here (the command line
/// takes any count).
pub const MAX_ITERATIONS: usize = 1000;

/// A problem body ready to solve: every input error is found here, before
/// any solving (so the status can still be 400), and the designer's bounds
/// on the work before any work: the iterations, the design's size, then
/// (once the targets are built) their residuals.
pub fn prepare_design(text: &str) -> Result<Prepared> {
    let (problem, design) = parse_problem(text)?;
    let spec = design
        .ok_or_else(|| Error::input(PROBLEM_ORIGIN, "design", "expected a design section"))?;
    let asked = spec.solver.max_iterations;
    if asked > MAX_ITERATIONS {
        return Err(Error::input(
            PROBLEM_ORIGIN,
            "design.solver.max_iterations",
            format!("expected at most {MAX_ITERATIONS} iterations in the designer, got {asked}"),
        ));
    }
    check_design_size(&problem, &spec)?;
    let (design, p0) = build_design(&problem, &spec, PROBLEM_ORIGIN)?;
    let residuals = design.residual_count() * design.scenarios.len().max(1);
    if residuals > MAX_DESIGN_RESIDUALS {
        return Err(Error::input(
            PROBLEM_ORIGIN,
            "design.targets",
            format!(
                "expected at most {MAX_DESIGN_RESIDUALS} residuals (target samples × load cases) \
                 in the designer, got {residuals} (the command line takes them)"
            ),
        ));
    }
    let start = choose_start(&design, &spec, p0);
    Ok(Prepared {
        design,
        spec,
        start,
    })
}

/// Most residuals (target samples × load cases) of a design in the
/// designer: they size its Jacobian and the answer's target series.
pub const MAX_DESIGN_RESIDUALS: usize = 20_000;

/// One solver iteration as the progress stream sends it, with the
/// iterate's outline when its parameters are the design's own.
pub fn iteration_json(it: &Iteration, design: &DesignProblem, unit: ErrorUnit) -> Value {
    let mut v = json!({
        "iteration": it.iteration,
        "objective": it.objective,
        "rms": it.rms,
        "rms_text": describe_error(it.rms, &unit),
        "stage": match it.stage {
            crate::optim::Stage::Posed => "posed",
            crate::optim::Stage::Preliminary(_) => "integrated",
        },
        "violation": it.violation,
        "accepted": it.accepted,
        "qp": it.qp,
    });
    if let Some(outline) = outline_json(design, &it.p) {
        v["outline"] = outline;
    }
    v
}

/// The outline of the design at solver parameters `p`: its shape built as
/// the final shape is (the ln R spline on the design's knots), every
/// [`OUTLINE_STRIDE`]th of shape.json's samples (the last kept), so the
/// solution's outline is exactly those of the result's `shape.samples`.
/// `None` for parameters of another spline (the coarse stage of a knot
/// continuation has half the knots) or an outline that is not finite.
pub fn outline_json(design: &DesignProblem, p: &[f64]) -> Option<Value> {
    let knots = design.knots();
    if p.len() != knots + usize::from(design.release_angle) {
        return None;
    }
    let shape = AnyShape::Spline(LogSpline::new(design.basis.clone(), p[..knots].to_vec()));
    let samples = outline_samples(shape_samples(&shape));
    // An iterate too far out to sample (R overflowing) is not drawn: no
    // output holds a NaN or an inf.
    if !samples.iter().all(|[_, r]| r.is_finite()) {
        return None;
    }
    let domain = Shape::<f64>::domain(&shape);
    Some(json!({
        "from": domain.from,
        "to": domain.to,
        "closed": domain.closed,
        "samples": samples,
    }))
}

/// An iterate's outline takes every this many of shape.json's samples
/// (0.5° apart on a full turn: under 2 px as the page draws it), so each
/// iteration's event is half the size it would be.
pub const OUTLINE_STRIDE: usize = 2;

/// Every [`OUTLINE_STRIDE`]th sample, the last always kept.
pub fn outline_samples(samples: Vec<[f64; 2]>) -> Vec<[f64; 2]> {
    let last = samples.last().copied();
    let mut out: Vec<[f64; 2]> = samples.into_iter().step_by(OUTLINE_STRIDE).collect();
    if out.last().copied() != last {
        out.extend(last);
    }
    out
}

/// How a design ended.
pub enum Designed {
    /// The result: summary, shape, plotted series.
    Done(Value),
    /// The observer asked to stop (a newer edit, or the client left).
    Cancelled,
}

/// An observer lent to a solve (a solve takes its observer by value).
struct Lent<'a, O>(&'a mut O);

impl<O: Observer> Observer for Lent<'_, O> {
    fn observe(&mut self, iteration: &Iteration) {
        self.0.observe(iteration)
    }

    fn interrupted(&mut self) -> bool {
        self.0.interrupted()
    }
}

/// Solve a prepared design under `observer`; `None` when the observer
/// stopped it (at an iteration, or as it ended: no response is built then).
pub fn solve(prepared: &Prepared, observer: &mut impl Observer) -> Result<Option<DesignOutcome>> {
    let outcome = solve_prepared(prepared, Lent(&mut *observer))?;
    let stopped = outcome.result.stop == crate::optim::SolveStop::Interrupted;
    Ok((!stopped && !observer.interrupted()).then_some(outcome))
}

/// A design's shape as shape.json has it.
fn shape_json(shape: &AnyShape, definition: &ShapeSpec, name: &str) -> Result<Value> {
    serde_json::from_str(&shape_file_json(shape, Some(definition), Some(name))?)
        .map_err(|e| Error::Numerical(format!("shape JSON: {e}")))
}

/// The response of a finished design: the summary as in summary.json, the
/// shape as in shape.json, target against achieved, and the designed run.
pub fn design_response(prepared: &Prepared, outcome: &DesignOutcome) -> Result<Value> {
    let design = &prepared.design;
    let shape = shape_json(&outcome.shape, &outcome.shape_spec, &design.problem.name)?;
    let designed = designed_problem(design, outcome);
    let run = outcome.runs.trajectory(&designed)?.output()?;
    let targets: Vec<Value> = scenario_series(design, outcome, 0)
        .into_iter()
        .map(|(channel, target, achieved)| {
            json!({
                "channel": channel.name(),
                "unit": channel.unit(),
                "label": channel.axis_label(),
                "target": target.iter().map(|p| [p.0, p.1]).collect::<Vec<_>>(),
                "achieved": achieved.iter().map(|p| [p.0, p.1]).collect::<Vec<_>>(),
            })
        })
        .collect();
    // The shape as built, when the problem has an uncertainty section: the
    // first target's p5–p95 band over the fresh samples (design frame, as
    // the targets' achieved values).
    let band = outcome
        .as_built
        .as_ref()
        .and_then(|a| a.report.band.as_ref())
        .map(|b| {
            json!({
                "channel": b.channel, "t": b.t, "p5": b.p5, "p50": b.p50, "p95": b.p95,
                "samples": outcome.as_built.as_ref().map_or(0, |a| a.report.samples),
            })
        });
    Ok(json!({
        "summary": outcome.summary,
        "shape": shape,
        "targets": targets,
        "band": band,
        "trajectory": columns(&run.rows),
        "simulation": run.summary,
    }))
}

/// The plotted channels of a run, one array per channel.
fn columns(rows: &[TrajectoryRow]) -> Value {
    let column = |f: fn(&TrajectoryRow) -> f64| rows.iter().map(f).collect::<Vec<f64>>();
    json!({
        "t": column(|r| r.t),
        "theta": column(|r| r.theta),
        "x": column(|r| r.x),
        "v": column(|r| r.v),
        "a": column(|r| r.a),
        "phi": column(|r| r.phi),
        "omega": column(|r| r.omega),
    })
}

/// `POST /api/simulate`: the problem run forward as `kinshape simulate` runs it.
pub fn simulate(text: &str) -> Result<Value> {
    let (problem, _) = parse_problem(text)?;
    let run = crate::trajectory::run_problem(&problem, None)?;
    Ok(json!({ "summary": run.summary, "trajectory": columns(&run.rows) }))
}

/// The file formats `POST /api/export` writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Format {
    /// DXF R2000 in mm (laser cutters, CAD).
    Dxf,
    /// A 1:1 SVG stencil.
    Svg,
    /// The plate extruded, binary STL.
    Stl,
    /// The outline's x, y in mm.
    Csv,
}

impl Format {
    /// The file extension, also the name of the file in the export.
    pub fn extension(self) -> &'static str {
        match self {
            Format::Dxf => "dxf",
            Format::Svg => "svg",
            Format::Stl => "stl",
            Format::Csv => "csv",
        }
    }

    /// The response's content type.
    pub fn content_type(self) -> &'static str {
        match self {
            Format::Dxf => "application/dxf",
            Format::Svg => "image/svg+xml",
            Format::Stl => "model/stl",
            Format::Csv => "text/csv; charset=utf-8",
        }
    }

    fn paths(self) -> ExportPaths {
        let name = Some(std::path::PathBuf::from(format!(
            "part.{}",
            self.extension()
        )));
        let mut paths = ExportPaths::default();
        match self {
            Format::Dxf => paths.dxf = name,
            Format::Svg => paths.svg = name,
            Format::Stl => paths.stl = name,
            Format::Csv => paths.csv = name,
        }
        paths
    }
}

/// The body of `POST /api/export`; lengths in mm, defaults as `kinshape export`'s.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExportRequest {
    /// The shape's definition (as in a problem file or shape.json's `definition`).
    pub shape: ShapeSpec,
    /// Which file.
    pub format: Format,
    /// Axle hole diameter, mm (0 for none).
    #[serde(default = "default_axle")]
    pub axle_diameter: f64,
    /// Cutting kerf, mm.
    #[serde(default)]
    pub kerf: f64,
    /// Largest chord deviation, mm.
    #[serde(default = "default_tolerance")]
    pub tolerance: f64,
    /// STL plate thickness, mm.
    #[serde(default = "default_thickness")]
    pub thickness: f64,
    /// Text on the drawing (default "kinshape designer").
    #[serde(default)]
    pub label: Option<String>,
}

fn default_axle() -> f64 {
    8.0
}

fn default_tolerance() -> f64 {
    0.02
}

fn default_thickness() -> f64 {
    10.0
}

/// `POST /api/export`: the file's bytes, written by the same writers as `kinshape export`.
pub fn export(text: &str) -> Result<(Format, Vec<u8>)> {
    let request: ExportRequest = parse_body(text, EXPORT_ORIGIN)?;
    let shape =
        build_shape(&request.shape, Path::new("")).map_err(|e| e.within(EXPORT_ORIGIN, "shape"))?;
    let settings = ExportSettings {
        axle_diameter: request.axle_diameter,
        kerf: request.kerf,
        tolerance: request.tolerance,
        thickness: request.thickness,
        label: request
            .label
            .clone()
            .unwrap_or_else(|| "kinshape designer".into()),
        ..ExportSettings::default()
    };
    let paths = request.format.paths();
    let (mut output, _) =
        export_files(&shape, &settings, &paths).map_err(|e| e.within(EXPORT_ORIGIN, ""))?;
    let name = format!("part.{}", request.format.extension());
    let bytes = output
        .take(&name)
        .ok_or_else(|| Error::Numerical(format!("the export made no {name}")))?;
    Ok((request.format, bytes))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_outline_keeps_every_other_sample_and_the_last() {
        let samples = |n: usize| (0..n).map(|i| [i as f64, 1.0]).collect::<Vec<_>>();
        let ts = |v: Vec<[f64; 2]>| v.iter().map(|s| s[0]).collect::<Vec<_>>();
        assert_eq!(ts(outline_samples(samples(5))), [0.0, 2.0, 4.0]);
        assert_eq!(ts(outline_samples(samples(6))), [0.0, 2.0, 4.0, 5.0]);
        assert_eq!(outline_samples(samples(1441)).len(), 721);
        assert!(outline_samples(Vec::new()).is_empty());
    }

    #[test]
    fn a_path_anywhere_is_found_with_its_field() {
        let v: Value = serde_json::from_str(
            r#"{"setup": {"fv": 1}, "design": {"targets": [{"x": 1}, {"csv": {"csv": "a.csv"}}]}}"#,
        )
        .unwrap();
        assert_eq!(path_field(&v, "").as_deref(), Some("design.targets[1].csv"));
        let v: Value = serde_json::from_str(r#"{"shape": {"formula": "0.1"}}"#).unwrap();
        assert_eq!(path_field(&v, ""), None);
    }
}
