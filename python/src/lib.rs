//! `kinshape._kinshape`: the Rust side of the Python package. It is thin on
//! purpose: problems and summaries cross as the same JSON the command line
//! reads and writes (so a dict is a problem file), arrays cross as NumPy
//! arrays, and every call releases the GIL while the library works. Errors
//! become `kinshape.KinshapeError` (a `ValueError`) with the origin, field
//! path and message the command line would print; a panic is caught and
//! raised the same way, never as a Rust panic.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

use numpy::{PyArray1, PyReadonlyArray1};
use pyo3::prelude::*;

use kinshape::design::run_spec;
use kinshape::error::Error;
use kinshape::export::{export_files, ExportPaths, ExportSettings, Travel};
use kinshape::fit::{fit as fit_problem, FitProblem, Measured, Parameter};
use kinshape::optim::{Iteration, Observer};
use kinshape::output::Output;
use kinshape::plate::PlateSpec;
use kinshape::problem::{Problem, ProblemSpec};
use kinshape::shape::{build_shape, read_shape_file, shape_file_json, AnyShape, Shape, ShapeSpec};
use kinshape::trajectory::{SimOutput, TrajectoryRow};

/// kinshape's error as the Python exception `kinshape.KinshapeError`.
fn raise(py: Python<'_>, e: Error) -> PyErr {
    let (kind, origin, field, message) = match &e {
        Error::Input(i) => ("input", i.origin.clone(), i.field.clone(), e.to_string()),
        Error::Io { path, .. } => ("io", path.clone(), String::new(), e.to_string()),
        Error::Numerical(_) => ("numerical", String::new(), String::new(), e.to_string()),
    };
    let class = py
        .import("kinshape.errors")
        .and_then(|m| m.getattr("KinshapeError"));
    match class.and_then(|c| c.call1((message.clone(), origin, field, kind))) {
        Ok(value) => PyErr::from_value(value),
        Err(_) => pyo3::exceptions::PyValueError::new_err(message),
    }
}

/// Run `work` without the GIL, catching panics as internal errors.
fn detached<T: Send>(
    py: Python<'_>,
    work: impl FnOnce() -> kinshape::Result<T> + Send,
) -> PyResult<T> {
    let result = py.detach(|| {
        catch_unwind(AssertUnwindSafe(work)).unwrap_or_else(|panic| {
            let what = panic
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_else(|| "unknown".into());
            Err(Error::Numerical(format!(
                "internal error (please report): {what}"
            )))
        })
    });
    result.map_err(|e| raise(py, e))
}

/// A problem from its JSON text; `origin` names it in errors, `base` is the
/// folder its relative file names are resolved against.
fn problem_from(json: &str, base: &str, origin: &str) -> kinshape::Result<Problem> {
    let spec: ProblemSpec = kinshape::io::parse_json(json, origin)?;
    Problem::from_spec(spec, Path::new(base), origin)
}

/// Every row of a run as one flat row-major array (columns as `COLUMNS`).
fn flat_rows(rows: &[TrajectoryRow]) -> Vec<f64> {
    rows.iter().flat_map(|r| r.values()).collect()
}

/// Most angles one call evaluates (`kinshape.MAX_ARRAY_SIZE` on the Python
/// side, which refuses first): 10^7 angles make
/// an 80 MB result; more are refused before anything is allocated.
const MAX_ANGLES: usize = 10_000_000;

/// Largest |θ| accepted on a closed shape (its angle wraps), rad: the
/// command line's `info --at` bound.
const MAX_CLOSED_ANGLE: f64 = 1000.0;

/// Which value of the shape [`PyShape::evaluate`] returns.
#[derive(Clone, Copy)]
enum Quantity {
    R,
    Dr,
    Ddr,
    Psi,
}

impl Quantity {
    fn of(which: &str) -> Option<Quantity> {
        Some(match which {
            "r" => Quantity::R,
            "dr" => Quantity::Dr,
            "ddr" => Quantity::Ddr,
            "psi" => Quantity::Psi,
            _ => return None,
        })
    }
}

/// Whether `theta` is on the shape: inside an open shape's range (it is
/// never extrapolated), within ±[`MAX_CLOSED_ANGLE`] on a closed one.
fn angle_error(domain: &kinshape::shape::Domain, theta: f64) -> Option<String> {
    let on = if !theta.is_finite() {
        false
    } else if domain.closed {
        theta.abs() <= MAX_CLOSED_ANGLE
    } else {
        (domain.from..=domain.to).contains(&theta)
    };
    if on {
        return None;
    }
    let range = if domain.closed {
        format!("|θ| ≤ {MAX_CLOSED_ANGLE} rad (the shape is closed)")
    } else {
        format!(
            "an angle on the shape's range [{}, {}] rad (an open shape is not extrapolated)",
            domain.from, domain.to
        )
    };
    Some(format!(
        "expected {range}, got {}",
        kinshape::error::short_number(theta)
    ))
}

/// A shape R(θ): a formula, a spline through points, the kinetic-shape
/// equation, or a shape file.
#[pyclass(name = "Shape", module = "kinshape._kinshape", frozen)]
struct PyShape {
    shape: AnyShape,
    spec: Option<ShapeSpec>,
    name: Option<String>,
}

#[pymethods]
impl PyShape {
    /// One of R, R', R'' (m, m/rad, m/rad²) or ψ (rad) at the angles
    /// `theta` (rad), as `which` says (`"r"`, `"dr"`, `"ddr"`, `"psi"`).
    /// `method` names the Python call in errors. Every angle is checked
    /// before any value is computed: finite, on the shape, at most
    /// [`MAX_ANGLES`]; a value that is not finite (a pole) is refused too.
    fn evaluate<'py>(
        &self,
        py: Python<'py>,
        theta: PyReadonlyArray1<'py, f64>,
        which: &str,
        method: &str,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let refuse = |message: String| Error::input(method, "theta", message);
        let quantity = Quantity::of(which)
            .ok_or_else(|| raise(py, refuse(format!("unknown quantity {which:?}"))))?;
        let theta = theta.as_slice()?;
        let shape = &self.shape;
        let out = detached(py, move || {
            if theta.len() > MAX_ANGLES {
                return Err(refuse(format!(
                    "expected at most {MAX_ANGLES} angles in one call, got {}; evaluate in chunks",
                    theta.len()
                )));
            }
            let domain = Shape::<f64>::domain(shape);
            for (i, &t) in theta.iter().enumerate() {
                if let Some(message) = angle_error(&domain, t) {
                    return Err(refuse(format!("{message} (at index {i})")));
                }
            }
            let mut out = Vec::with_capacity(theta.len());
            for (i, &t) in theta.iter().enumerate() {
                let r = Shape::<f64>::radius(shape, t);
                let value = match quantity {
                    Quantity::R => r.r,
                    Quantity::Dr => r.dr,
                    Quantity::Ddr => r.ddr,
                    Quantity::Psi => kinshape::geometry::psi(&r),
                };
                if !value.is_finite() {
                    return Err(refuse(format!(
                        "{which} is not finite at θ = {t} rad (index {i}: a kink or a pole of the shape); choose another angle"
                    )));
                }
                out.push(value);
            }
            Ok(out)
        })?;
        Ok(PyArray1::from_vec(py, out))
    }

    /// (from, to, closed): the angular range in rad and whether it closes.
    fn domain(&self) -> (f64, f64, bool) {
        let d = Shape::<f64>::domain(&self.shape);
        (d.from, d.to, d.closed)
    }

    /// What `kinshape info --json` prints, as JSON text.
    #[pyo3(signature = (density, thickness))]
    fn properties_json(&self, py: Python<'_>, density: f64, thickness: f64) -> PyResult<String> {
        let shape = self.shape.clone();
        detached(py, move || {
            let plate = PlateSpec {
                density: Some(density),
                thickness: Some(thickness),
                mass: None,
                inertia: None,
                centroid: None,
            }
            .build()
            .map_err(|e| e.within("properties", ""))?;
            kinshape::io::to_json_pretty(&kinshape::inspect::inspect(&shape, &plate, false, &[]))
        })
    }

    /// The shape file (kinshape-shape JSON) as text.
    #[pyo3(signature = (name=None))]
    fn file_json(&self, py: Python<'_>, name: Option<String>) -> PyResult<String> {
        let name = name.or_else(|| self.name.clone());
        shape_file_json(&self.shape, self.spec.as_ref(), name.as_deref()).map_err(|e| raise(py, e))
    }

    /// Write the shape file to `path` (all or nothing).
    #[pyo3(signature = (path, name=None))]
    fn save(&self, py: Python<'_>, path: PathBuf, name: Option<String>) -> PyResult<()> {
        let text = self.file_json(py, name)?;
        detached(py, move || {
            refuse_special(&path)?;
            let mut out = Output::files();
            out.add(&path, text);
            out.publish()
        })
    }

    /// Write the files for making it; returns the outline's vertex count.
    /// Settings left as None take [`ExportSettings::default`]'s values, the
    /// command line's defaults.
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (dxf, svg, stl, csv, kerf, axle_diameter, tolerance, thickness, label, hub_radius=None, travel=None, force=false))]
    fn export(
        &self,
        py: Python<'_>,
        dxf: Option<PathBuf>,
        svg: Option<PathBuf>,
        stl: Option<PathBuf>,
        csv: Option<PathBuf>,
        kerf: Option<f64>,
        axle_diameter: Option<f64>,
        tolerance: Option<f64>,
        thickness: Option<f64>,
        label: Option<String>,
        hub_radius: Option<f64>,
        travel: Option<String>,
        force: bool,
    ) -> PyResult<usize> {
        let shape = self.shape.clone();
        let label = label
            .or_else(|| self.name.clone())
            .unwrap_or_else(|| "kinshape".into());
        detached(py, move || {
            let d = ExportSettings::default();
            let travel = match travel.as_deref() {
                None => d.travel,
                Some("rising") => Travel::Rising,
                Some("falling") => Travel::Falling,
                Some(other) => {
                    return Err(Error::input(
                        "export",
                        "travel",
                        format!("expected \"rising\" or \"falling\", got {other:?}"),
                    ))
                }
            };
            let settings = ExportSettings {
                axle_diameter: axle_diameter.unwrap_or(d.axle_diameter),
                hub_radius: hub_radius.or(d.hub_radius),
                kerf: kerf.unwrap_or(d.kerf),
                tolerance: tolerance.unwrap_or(d.tolerance),
                thickness: thickness.unwrap_or(d.thickness),
                travel,
                label,
            };
            for path in [&dxf, &svg, &stl, &csv].into_iter().flatten() {
                refuse_special(path)?;
                if !force && std::fs::symlink_metadata(path).is_ok() {
                    return Err(Error::input(
                        path.display().to_string(),
                        "",
                        "exists; pass force=True to replace it, or choose another name (nothing was written)",
                    ));
                }
            }
            let paths = ExportPaths { dxf, svg, stl, csv };
            let (output, cut) =
                export_files(&shape, &settings, &paths).map_err(|e| e.within("export", ""))?;
            output.publish()?;
            Ok(cut.cut_points.len())
        })
    }
}

/// A shape from a shape definition (the `shape` section of a problem) as JSON.
#[pyfunction]
fn shape_from_spec(py: Python<'_>, spec_json: String, base: String) -> PyResult<PyShape> {
    detached(py, move || {
        let spec: ShapeSpec = kinshape::io::parse_json(&spec_json, "shape")?;
        let shape = build_shape(&spec, Path::new(&base)).map_err(|e| e.within("shape", ""))?;
        Ok(PyShape {
            shape,
            spec: Some(spec),
            name: None,
        })
    })
}

/// A shape file.
#[pyfunction]
fn shape_load(py: Python<'_>, path: PathBuf) -> PyResult<PyShape> {
    detached(py, move || {
        let (shape, file) = read_shape_file(&path)?;
        Ok(PyShape {
            shape,
            spec: file.definition,
            name: file.name,
        })
    })
}

/// The trajectory's column names, in the order of the flat rows.
#[pyfunction]
fn columns() -> Vec<String> {
    kinshape::report::write::COLUMNS
        .split(',')
        .map(str::to_string)
        .collect()
}

fn run(problem: &Problem, model: Option<&str>) -> kinshape::Result<SimOutput> {
    let kind = match model {
        None => None,
        Some("paper") => Some(kinshape::model::ModelKind::Paper),
        Some("exact") => Some(kinshape::model::ModelKind::Exact),
        Some(other) => {
            return Err(Error::input(
                "model",
                "",
                format!("expected \"paper\" or \"exact\", got \"{other}\""),
            ))
        }
    };
    kinshape::trajectory::run_problem(problem, kind)
}

/// Simulate: (summary JSON, flat rows). `report` names a report.html to write.
#[pyfunction]
#[pyo3(signature = (problem_json, base, origin, model=None, report=None))]
fn simulate<'py>(
    py: Python<'py>,
    problem_json: String,
    base: String,
    origin: String,
    model: Option<String>,
    report: Option<PathBuf>,
) -> PyResult<(String, Bound<'py, PyArray1<f64>>)> {
    let (summary, rows) = detached(py, move || {
        let problem = problem_from(&problem_json, &base, &origin)?;
        let out = run(&problem, model.as_deref())?;
        if let Some(path) = report {
            refuse_special(&path)?;
            let load = kinshape::report::write::ReactionLoad::of(
                &problem.setup.fv,
                problem.theta0,
                problem.duration,
            );
            let mut files = Output::files();
            kinshape::report::write::write_simulation(&mut files, &out, &problem.shape, &load)?;
            publish_one(&mut files, "report.html", &path)?;
        }
        Ok((
            kinshape::io::to_json_pretty(&out.summary)?,
            flat_rows(&out.rows),
        ))
    })?;
    Ok((summary, PyArray1::from_vec(py, rows)))
}

/// A tolerance analysis, as `kinshape tolerance`: (tolerance.json's text,
/// each sample's RMS error, NaN where its run could not be made).
/// `shape` is a shape the analysis runs instead of the problem's;
/// `report` names a report.html to write.
#[pyfunction]
#[pyo3(signature = (problem_json, base, origin, shape=None, report=None))]
fn tolerance<'py>(
    py: Python<'py>,
    problem_json: String,
    base: String,
    origin: String,
    shape: Option<PyRef<'py, PyShape>>,
    report: Option<PathBuf>,
) -> PyResult<(String, Bound<'py, PyArray1<f64>>)> {
    let shape = shape.map(|s| s.shape.clone());
    let (text, rms) = detached(py, move || {
        let spec: ProblemSpec = kinshape::io::parse_json(&problem_json, &origin)?;
        let (problem, design) = Problem::with_design(spec, Path::new(&base), &origin)?;
        let subject =
            kinshape::design::tolerance::Subject::new(&problem, design.as_ref(), shape, &origin)?;
        let analysis = kinshape::design::tolerance::analyse(&subject, 0, &|| {})?;
        if let Some(path) = report {
            refuse_special(&path)?;
            let mut files = Output::files();
            kinshape::design::tolerance::write::write_tolerance(&mut files, &subject, &analysis)?;
            publish_one(&mut files, "report.html", &path)?;
        }
        let rms: Vec<f64> = analysis
            .results
            .iter()
            .map(|r| r.rms.unwrap_or(f64::NAN))
            .collect();
        Ok((kinshape::io::to_json_pretty(&analysis.report)?, rms))
    })?;
    Ok((text, PyArray1::from_vec(py, rms)))
}

/// Write one file of a command's set to `path`.
fn publish_one(files: &mut Output, name: &str, path: &Path) -> kinshape::Result<()> {
    let bytes = files
        .take(name)
        .ok_or_else(|| Error::Numerical(format!("no {name} was made")))?;
    let mut out = Output::files();
    out.add(path, bytes);
    out.publish()
}

/// The text of a JSON file (a problem), read as the command line reads one
/// (a regular file within the size cap) and checked to be JSON, so syntax
/// errors carry the file, line and column.
#[pyfunction]
fn read_json(py: Python<'_>, path: PathBuf) -> PyResult<String> {
    detached(py, move || {
        let text = kinshape::io::read_text(&path)?;
        kinshape::io::parse_json::<serde_json::Value>(&text, &path.display().to_string())?;
        Ok(text)
    })
}

/// Refuse an output path that exists and is neither a regular file nor a
/// symbolic link (a device, FIFO or socket would be renamed over). The
/// library's writer enforces this when it publishes; checking here too
/// names the path before any work.
fn refuse_special(path: &Path) -> kinshape::Result<()> {
    match std::fs::symlink_metadata(path) {
        Ok(m) if !(m.is_file() || m.is_symlink() || m.is_dir()) => Err(Error::input(
            path.display().to_string(),
            "",
            "exists and is not a regular file (a device, FIFO or socket); choose another path (nothing was written)",
        )),
        _ => Ok(()),
    }
}

/// The export settings every caller starts from (mm), as JSON:
/// [`ExportSettings::default`], with the hub's default rule in words.
#[pyfunction]
fn export_defaults() -> String {
    let d = ExportSettings::default();
    serde_json::json!({
        "axle_diameter": d.axle_diameter,
        "hub_radius": null,
        "kerf": d.kerf,
        "tolerance": d.tolerance,
        "thickness": d.thickness,
        "travel": d.travel,
    })
    .to_string()
}

/// Write `bytes` to `path` through the library's output writer (whole or
/// not at all, the same rules for existing files and folders as the
/// command line's).
#[pyfunction]
fn write_file(py: Python<'_>, path: PathBuf, bytes: Vec<u8>) -> PyResult<()> {
    detached(py, move || {
        refuse_special(&path)?;
        let mut out = Output::files();
        out.add(&path, bytes);
        out.publish()
    })
}

/// Watches a design from Python: calls `on_iteration(dict)` and checks for
/// Ctrl-C (KeyboardInterrupt) between iterations, holding the GIL only then.
struct PythonObserver {
    callback: Option<Py<PyAny>>,
    /// The design's RMS unit for each stage; the callback's `rms` is given
    /// in what the command line prints for it (mm for m, …). `None` before
    /// the design is prepared (weighted, factor 1).
    units: Option<kinshape::design::StageUnits>,
    failure: Option<PyErr>,
    stop: AtomicBool,
}

impl Observer for PythonObserver {
    fn observe(&mut self, it: &Iteration) {
        Python::attach(|py| {
            if let Some(cb) = &self.callback {
                let info = pyo3::types::PyDict::new(py);
                let filled = (|| -> PyResult<()> {
                    info.set_item("iteration", it.iteration)?;
                    info.set_item("objective", it.objective)?;
                    // As the command line prints it (ErrorUnit::describe).
                    let (factor, unit) = self
                        .units
                        .map_or((1.0, "weighted"), |u| u.of(it.stage).shown());
                    let stage = match it.stage {
                        kinshape::optim::Stage::Posed => "posed",
                        kinshape::optim::Stage::Preliminary(_) => "integrated",
                    };
                    info.set_item("rms", it.rms * factor)?;
                    info.set_item("rms_unit", unit)?;
                    info.set_item("stage", stage)?;
                    info.set_item("trials", it.trials)?;
                    info.set_item("step", it.step)?;
                    info.set_item("damping", it.damping)?;
                    info.set_item("violation", it.violation)?;
                    info.set_item("accepted", it.accepted)?;
                    info.set_item("accelerated", it.accelerated)?;
                    info.set_item("qp", it.qp)
                })();
                if let Err(e) = filled {
                    self.failure.get_or_insert(e);
                    self.stop.store(true, Ordering::Relaxed);
                    return;
                }
                if let Err(e) = cb.call1(py, (info,)) {
                    self.failure.get_or_insert(e);
                    self.stop.store(true, Ordering::Relaxed);
                }
            }
            if let Err(e) = py.check_signals() {
                self.failure.get_or_insert(e);
                self.stop.store(true, Ordering::Relaxed);
            }
        });
    }

    fn interrupted(&mut self) -> bool {
        self.stop.load(Ordering::Relaxed)
    }
}

/// Design: (summary JSON, shape, designed run's summary JSON, its flat rows,
/// report.html bytes).
#[pyfunction]
#[pyo3(signature = (problem_json, base, origin, on_iteration=None))]
#[allow(clippy::type_complexity)]
fn design<'py>(
    py: Python<'py>,
    problem_json: String,
    base: String,
    origin: String,
    on_iteration: Option<Py<PyAny>>,
) -> PyResult<(
    String,
    PyShape,
    String,
    Bound<'py, PyArray1<f64>>,
    Vec<u8>,
    String,
)> {
    let mut observer = PythonObserver {
        callback: on_iteration,
        units: None,
        failure: None,
        stop: AtomicBool::new(false),
    };
    let observer_ref = &mut observer;
    let result = detached(py, move || {
        let spec: ProblemSpec = kinshape::io::parse_json(&problem_json, &origin)?;
        let (problem, design) = Problem::with_design(spec, Path::new(&base), &origin)?;
        let mut files = Output::files();
        let observe = move |prepared: &kinshape::design::Prepared| {
            // Moved into the closure's body (not reborrowed): it outlives the closure.
            let observer = observer_ref;
            observer.units = Some(prepared.design.stage_units());
            ObserverRef(observer)
        };
        let designed = run_spec(&problem, design, &origin, observe, &mut files)?;
        let (design, outcome) = (&designed.prepared.design, &designed.outcome);
        let run = &designed.trajectory;
        let html = files.take("report.html").unwrap_or_default();
        let targets = target_json(design, outcome);
        Ok((
            kinshape::io::to_json_pretty(&outcome.summary)?,
            PyShape {
                shape: outcome.shape.clone(),
                spec: Some(outcome.shape_spec.clone()),
                name: Some(design.problem.name.clone()),
            },
            kinshape::io::to_json_pretty(&run.summary)?,
            flat_rows(&run.rows),
            html,
            targets,
        ))
    });
    if let Some(e) = observer.failure.take() {
        return Err(e);
    }
    let (summary, shape, run_summary, rows, html, targets) = result?;
    Ok((
        summary,
        shape,
        run_summary,
        PyArray1::from_vec(py, rows),
        html,
        targets,
    ))
}

/// Each series target against every load case's achieved values, as JSON:
/// `[{"channel", "unit", "t", "target", "achieved": [{"case", "value"}]}]`
/// (SI; non-finite values, which a failed case may hold, as null).
fn target_json(
    design: &kinshape::design::DesignProblem,
    outcome: &kinshape::design::DesignOutcome,
) -> String {
    let finite = |v: f64| v.is_finite().then_some(v);
    let curves = kinshape::design::report::target_curves(design, outcome);
    let list: Vec<serde_json::Value> = curves
        .iter()
        .map(|c| {
            serde_json::json!({
                "channel": c.channel.name(),
                "unit": c.channel.unit(),
                "t": c.target.iter().map(|p| p.0).collect::<Vec<_>>(),
                "target": c.target.iter().map(|p| finite(p.1)).collect::<Vec<_>>(),
                "achieved": c.achieved.iter().map(|(case, points)| serde_json::json!({
                    "case": case,
                    "value": points.iter().map(|p| finite(p.1)).collect::<Vec<_>>(),
                })).collect::<Vec<_>>(),
            })
        })
        .collect();
    serde_json::Value::Array(list).to_string()
}

/// Forwards to a borrowed observer (the solve takes its observer by value).
struct ObserverRef<'a>(&'a mut PythonObserver);

impl Observer for ObserverRef<'_> {
    fn observe(&mut self, it: &Iteration) {
        self.0.observe(it)
    }
    fn interrupted(&mut self) -> bool {
        self.0.interrupted()
    }
}

/// Fit parameters to a measured channel: the report as JSON, and the
/// residuals (model − measured) at the measured times.
#[pyfunction]
#[pyo3(signature = (problem_json, base, origin, t, values, channel, params, max_iterations=60))]
#[allow(clippy::too_many_arguments)]
fn fit<'py>(
    py: Python<'py>,
    problem_json: String,
    base: String,
    origin: String,
    t: PyReadonlyArray1<'py, f64>,
    values: PyReadonlyArray1<'py, f64>,
    channel: String,
    params: Vec<String>,
    max_iterations: usize,
) -> PyResult<(String, Bound<'py, PyArray1<f64>>)> {
    let (t, values) = (t.as_slice()?.to_vec(), values.as_slice()?.to_vec());
    let (report, residuals) = detached(py, move || {
        let problem = problem_from(&problem_json, &base, &origin)?;
        let params = params
            .iter()
            .map(|p| {
                p.parse::<Parameter>()
                    .map_err(|e| Error::input("params", "", e))
            })
            .collect::<kinshape::Result<Vec<_>>>()?;
        let measured = Measured::of_channel(t, values, &channel)?;
        let fp = FitProblem::new(problem, &params, measured)?;
        let report = fit_problem(&fp, max_iterations)?;
        Ok((kinshape::io::to_json_pretty(&report)?, report.residuals))
    })?;
    Ok((report, PyArray1::from_vec(py, residuals)))
}

#[pymodule]
fn _kinshape(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyShape>()?;
    m.add_function(wrap_pyfunction!(shape_from_spec, m)?)?;
    m.add_function(wrap_pyfunction!(shape_load, m)?)?;
    m.add_function(wrap_pyfunction!(columns, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(design, m)?)?;
    m.add_function(wrap_pyfunction!(fit, m)?)?;
    m.add_function(wrap_pyfunction!(tolerance, m)?)?;
    m.add_function(wrap_pyfunction!(write_file, m)?)?;
    m.add_function(wrap_pyfunction!(read_json, m)?)?;
    m.add_function(wrap_pyfunction!(export_defaults, m)?)?;
    Ok(())
}
