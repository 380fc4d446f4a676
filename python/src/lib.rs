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

use kinshape::design::{prepare, solve_prepared};
use kinshape::error::Error;
use kinshape::export::{export_files, ExportPaths, ExportSettings};
use kinshape::fit::{fit as fit_problem, FitProblem, Measured, Parameter};
use kinshape::optim::{Iteration, Observer};
use kinshape::output::Output;
use kinshape::plate::PlateSpec;
use kinshape::problem::{Problem, ProblemSpec};
use kinshape::shape::{build_shape, read_shape_file, shape_file_json, AnyShape, Shape, ShapeSpec};
use kinshape::trajectory::{Row, SimOutput};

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
fn flat_rows(rows: &[Row]) -> Vec<f64> {
    rows.iter().flat_map(|r| r.values()).collect()
}

/// R, R', R'' and ψ at a set of angles, as NumPy arrays.
type Evaluated<'py> = (
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
);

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
    /// R, R', R'' (m, m/rad, m/rad²) and ψ (rad) at the angles `theta` (rad).
    fn evaluate<'py>(
        &self,
        py: Python<'py>,
        theta: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Evaluated<'py>> {
        let theta = theta.as_slice()?.to_vec();
        let mut out = [Vec::new(), Vec::new(), Vec::new(), Vec::new()];
        for t in theta {
            let r = Shape::<f64>::radius(&self.shape, t);
            out[0].push(r.r);
            out[1].push(r.dr);
            out[2].push(r.ddr);
            out[3].push(kinshape::geometry::psi(&r));
        }
        let [r, dr, ddr, psi] = out;
        Ok((
            PyArray1::from_vec(py, r),
            PyArray1::from_vec(py, dr),
            PyArray1::from_vec(py, ddr),
            PyArray1::from_vec(py, psi),
        ))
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
            let mut out = Output::files();
            out.add(&path, text);
            out.publish()
        })
    }

    /// Write the files for making it; returns the outline's vertex count.
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (dxf, svg, stl, csv, kerf, axle_diameter, tolerance, thickness, label))]
    fn export(
        &self,
        py: Python<'_>,
        dxf: Option<PathBuf>,
        svg: Option<PathBuf>,
        stl: Option<PathBuf>,
        csv: Option<PathBuf>,
        kerf: f64,
        axle_diameter: f64,
        tolerance: f64,
        thickness: f64,
        label: Option<String>,
    ) -> PyResult<usize> {
        let shape = self.shape.clone();
        let label = label
            .or_else(|| self.name.clone())
            .unwrap_or_else(|| "kinshape".into());
        detached(py, move || {
            let settings = ExportSettings {
                axle_diameter,
                kerf,
                tolerance,
                thickness,
                label,
            };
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

/// Write one file of a command's set to `path`.
fn publish_one(files: &mut Output, name: &str, path: &Path) -> kinshape::Result<()> {
    let bytes = files
        .take(name)
        .ok_or_else(|| Error::Numerical(format!("no {name} was made")))?;
    let mut out = Output::files();
    out.add(path, bytes);
    out.publish()
}

/// Watches a design from Python: calls `on_iteration(dict)` and checks for
/// Ctrl-C (KeyboardInterrupt) between iterations, holding the GIL only then.
struct PythonObserver {
    callback: Option<Py<PyAny>>,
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
                    info.set_item("rms", it.rms)?;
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
) -> PyResult<(String, PyShape, String, Bound<'py, PyArray1<f64>>, Vec<u8>)> {
    let mut observer = PythonObserver {
        callback: on_iteration,
        failure: None,
        stop: AtomicBool::new(false),
    };
    let observer_ref = &mut observer;
    let result = detached(py, move || {
        let spec: ProblemSpec = kinshape::io::parse_json(&problem_json, &origin)?;
        let (problem, design) = Problem::with_design(spec, Path::new(&base), &origin)?;
        let prepared = prepare(&problem, design, &origin)?;
        let outcome = solve_prepared(&prepared, ObserverRef(observer_ref))?;
        let design = &prepared.design;
        let mut files = Output::files();
        let run = kinshape::design::report::write_design(&mut files, &prepared, &outcome)?;
        let html = files.take("report.html").unwrap_or_default();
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
        ))
    });
    if let Some(e) = observer.failure.take() {
        return Err(e);
    }
    let (summary, shape, run_summary, rows, html) = result?;
    Ok((
        summary,
        shape,
        run_summary,
        PyArray1::from_vec(py, rows),
        html,
    ))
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

/// Fit parameters to a measured channel: the report as JSON.
#[pyfunction]
#[pyo3(signature = (problem_json, base, origin, t, values, channel, params, max_iterations=60))]
#[allow(clippy::too_many_arguments)]
fn fit(
    py: Python<'_>,
    problem_json: String,
    base: String,
    origin: String,
    t: PyReadonlyArray1<'_, f64>,
    values: PyReadonlyArray1<'_, f64>,
    channel: String,
    params: Vec<String>,
    max_iterations: usize,
) -> PyResult<String> {
    let (t, values) = (t.as_slice()?.to_vec(), values.as_slice()?.to_vec());
    detached(py, move || {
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
        kinshape::io::to_json_pretty(&fit_problem(&fp, max_iterations)?)
    })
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
    Ok(())
}
