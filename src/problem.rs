//! Problem files: the JSON a user writes, validated into a [`Problem`].
//!
//! ```json
//! {"name": "paper KS1",
//!  "shape": {"formula": "2.75*0.0254*exp(0.32*theta+0.2*sin(theta))", "from": 0.0, "to": 6.283185307179586},
//!  "plate": {"density": 633.0, "thickness": 0.0159},
//!  "setup": {"kind": "platform", "platform_mass": 2.5, "fv": 120.0,
//!            "friction": {"mu_s": 0.35, "mu_k": 0.125, "c_f": 9.0}},
//!  "model": "paper",
//!  "start": {"theta": 6.1, "omega": 0.0},
//!  "duration": 1.4,
//!  "output_rate": 100}
//! ```

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::{field_error, Error, Result};
use crate::friction::Treatment;
use crate::geometry::convexity;
use crate::integrate::Method;
use crate::model::{ModelKind, ModelOptions, Setup, SetupSpec};
use crate::plate::{Plate, PlateSpec};
use crate::shape::{load_shape, AnyShape, Shape, ShapeSpec};

/// Longest duration accepted, s.
pub const MAX_DURATION: f64 = 3600.0;
/// Most output samples accepted (a 280 MB trajectory.csv; the report's
/// plots and animation are thinned to a few thousand points).
pub const MAX_SAMPLES: f64 = 1e6;
/// Largest |load| accepted, N.
pub const MAX_FORCE: f64 = 1e7;
/// Largest |start.omega| accepted, rad/s (≈ 9500 rpm).
pub const MAX_OMEGA: f64 = 1000.0;

/// Initial conditions.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StartSpec {
    /// Contact angle, rad.
    pub theta: f64,
    /// dθ/dt, rad/s.
    #[serde(default)]
    pub omega: f64,
}

/// Integrator choice.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IntegratorSpec {
    /// "dopri" (adaptive Dormand–Prince 5(4)), "rk4" or "euler" (fixed step).
    pub method: IntegratorKind,
    /// Fixed step, s (rk4, euler).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dt: Option<f64>,
    /// Relative tolerance (dopri).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rtol: Option<f64>,
    /// Absolute tolerance (dopri).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub atol: Option<f64>,
}

/// Integrator names.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum IntegratorKind {
    /// Adaptive Dormand–Prince 5(4).
    Dopri,
    /// Classic 4th-order Runge–Kutta, fixed step.
    Rk4,
    /// Explicit Euler, fixed step.
    Euler,
}

/// The file as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProblemSpec {
    /// A name for outputs and messages (default: the file it came from).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// The shape.
    pub shape: ShapeSpec,
    /// The plate it is cut from.
    pub plate: PlateSpec,
    /// The rig, loads and friction.
    pub setup: SetupSpec,
    /// The equations of motion: `exact` (default) or `paper`.
    #[serde(default = "default_model")]
    pub model: ModelKind,
    /// Options of the model (the carrier's inertia, …).
    #[serde(default)]
    pub model_options: ModelOptions,
    /// The release: θ and dθ/dt at t = 0.
    pub start: StartSpec,
    /// s
    pub duration: f64,
    /// Samples per second in the outputs.
    #[serde(default = "default_rate")]
    pub output_rate: f64,
    /// How to integrate (default: Dormand–Prince, rtol 1e-9).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub integrator: Option<IntegratorSpec>,
    /// Stop at the first reversal of the output velocity.
    #[serde(default)]
    pub stop_on_reversal: bool,
    /// Inverse design: see [`crate::spec::DesignSpec`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub design: Option<crate::spec::DesignSpec>,
    /// What the built shape's rig, load and cut may differ by: see
    /// [`crate::spec::UncertaintySpec`] (`kinshape tolerance`, robust design).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub uncertainty: Option<crate::spec::UncertaintySpec>,
    /// Settings for `kinshape export --problem` (axle, hub, kerf…, mm).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub export: Option<crate::export::ExportSpec>,
}

fn default_model() -> ModelKind {
    ModelKind::Exact
}

fn default_rate() -> f64 {
    100.0
}

/// A validated problem, ready to run.
#[derive(Debug, Clone)]
pub struct Problem {
    /// The problem's name.
    pub name: String,
    /// The shape.
    pub shape: AnyShape,
    /// The plate.
    pub plate: Plate,
    /// The rig, loads and friction.
    pub setup: Setup,
    /// The equations of motion.
    pub model: ModelKind,
    /// Options of the model.
    pub options: ModelOptions,
    /// Contact angle at release, rad.
    pub theta0: f64,
    /// dθ/dt at release, rad/s.
    pub omega0: f64,
    /// How long to run, s.
    pub duration: f64,
    /// Output samples per second.
    pub output_rate: f64,
    /// The integrator.
    pub method: Method,
    /// Stop at the first reversal of the output velocity.
    pub stop_on_reversal: bool,
    /// Folder the file was in.
    pub base: PathBuf,
    /// The file (or argument) it came from, for messages.
    pub origin: String,
    /// The rule for the plate's mass properties: the default's 512 panels
    /// × 8 points for a simulation, a design's own (knots ×
    /// `quadrature_points`) once designed, so every mass printed for one
    /// problem is the same number.
    pub quadrature: crate::plate::PlateQuadrature,
    /// The uncertain inputs, validated (None: the file has no section).
    pub uncertainty: Option<crate::uncertainty::Uncertainty>,
}

impl Problem {
    /// This problem's setup as an f64 model of `kind` for `shape` (its own or
    /// a reference shape), with the plate's mass properties.
    pub fn model_for<'a>(
        &'a self,
        shape: &'a dyn Shape<f64>,
        kind: ModelKind,
    ) -> (
        Box<dyn crate::model::Model<f64> + 'a>,
        crate::plate::MassProperties<f64>,
    ) {
        let plate = crate::plate::properties::<f64>(shape, &self.plate, &self.quadrature);
        let parts = crate::model::ModelParts::new(shape, plate, &self.setup, self.options);
        (crate::model::build(kind, parts), plate)
    }

    /// Run settings of this problem over `duration` s.
    pub fn run_settings(&self, duration: f64) -> crate::simulate::RunSettings {
        crate::simulate::RunSettings {
            duration,
            output_rate: self.output_rate,
            method: self.method,
            stop_on_reversal: self.stop_on_reversal,
            loads_vary: self.setup.varies_in_time(),
        }
    }
}

/// Read and validate a problem file (a design section, if any, is not read:
/// see [`read_problem_and_design`]).
pub fn read_problem(path: &Path) -> Result<Problem> {
    Ok(read_problem_and_design(path)?.0)
}

/// Read and validate a problem file, and hand back its design section as
/// written: `design::prepare` validates it against the problem (it needs the
/// problem's shape and loads), so that `Problem` holds validated values only.
pub fn read_problem_and_design(
    path: &Path,
) -> Result<(Problem, Option<crate::spec::design::DesignSpec>)> {
    let spec: ProblemSpec = crate::io::read_json(path)?;
    let base = path
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."));
    Problem::with_design(spec, &base, &path.display().to_string())
}

impl Problem {
    /// A parsed file validated, with its design section as written beside
    /// it (for `design::prepare`, which validates it against the problem).
    pub fn with_design(
        mut spec: ProblemSpec,
        base: &Path,
        origin: &str,
    ) -> Result<(Problem, Option<crate::spec::design::DesignSpec>)> {
        let design = spec.design.take();
        Ok((Problem::from_spec(spec, base, origin)?, design))
    }

    /// Validate a parsed file; `origin` names it in errors. Its design
    /// section is left out (see [`Problem::with_design`]).
    pub fn from_spec(spec: ProblemSpec, base: &Path, origin: &str) -> Result<Problem> {
        let shape = load_shape(&spec.shape, base, origin, "shape")?;
        let plate = spec.plate.build().map_err(|e| e.within(origin, "plate"))?;
        if let Some(export) = &spec.export {
            export.check().map_err(|e| e.within(origin, "export"))?;
        }
        let setup = spec
            .setup
            .build(base)
            .map_err(|e| e.within(origin, "setup"))?;
        let within = |e: Error| e.within(origin, "");
        check_run(&spec).map_err(within)?;
        check_start(&shape, &spec.start).map_err(within)?;
        check_loads(&setup, &shape, spec.start.theta, spec.duration)
            .map_err(|e| e.within(origin, "setup"))?;
        if spec.model == ModelKind::Paper && setup.body_angle.is_some() {
            return Err(Error::input(
                origin,
                "setup.load_direction",
                "the paper model takes world-vertical loads only; use \"model\": \"exact\"",
            ));
        }
        let treatment = setup.friction.map(|f| f.treatment);
        let method = method(spec.integrator.as_ref(), treatment).map_err(within)?;
        check_steps(method, spec.duration).map_err(within)?;
        let nominal = crate::uncertainty::Nominal {
            setup: &setup,
            plate: &plate,
            theta0: spec.start.theta,
            base,
        };
        let uncertainty = spec
            .uncertainty
            .as_ref()
            .map(|u| u.build(&nominal))
            .transpose()
            .map_err(|e| e.within(origin, "uncertainty"))?;
        Ok(Problem {
            name: spec.name.clone().unwrap_or_else(|| origin.to_string()),
            shape,
            plate,
            setup,
            model: spec.model,
            options: spec.model_options,
            theta0: spec.start.theta,
            omega0: spec.start.omega,
            duration: spec.duration,
            output_rate: spec.output_rate,
            method,
            stop_on_reversal: spec.stop_on_reversal,
            base: base.to_path_buf(),
            origin: origin.to_string(),
            quadrature: crate::plate::PlateQuadrature::default(),
            uncertainty,
        })
    }
}

fn check_run(spec: &ProblemSpec) -> Result<()> {
    if !(spec.duration.is_finite() && spec.duration > 0.0 && spec.duration <= MAX_DURATION) {
        return Err(field_error(
            "duration",
            format!(
                "expected 0 < duration ≤ {MAX_DURATION} s, got {}",
                spec.duration
            ),
        ));
    }
    if !(spec.output_rate.is_finite() && spec.output_rate > 0.0) {
        return Err(field_error(
            "output_rate",
            format!("expected samples per second > 0, got {}", spec.output_rate),
        ));
    }
    if spec.duration * spec.output_rate > MAX_SAMPLES {
        return Err(field_error(
            "output_rate",
            format!("expected at most {MAX_SAMPLES:e} samples in all (duration × output_rate)"),
        ));
    }
    if !(spec.start.omega.is_finite() && spec.start.omega.abs() <= MAX_OMEGA) {
        return Err(field_error(
            "start.omega",
            format!(
                "expected a rate in rad/s with |ω| ≤ {MAX_OMEGA}, got {}",
                crate::error::short_number(spec.start.omega)
            ),
        ));
    }
    Ok(())
}

impl Problem {
    /// After a run stopped on a NaN state or a vanishing step at time `t`
    /// and angle `theta`: if a load is not finite near there (a NaN window
    /// too narrow for validation's grid), the bad input it is, naming the
    /// load; `None` when the loads are finite and the failure is numerical.
    /// Near is within 2 ms at `theta`, and within 2e-4 rad at `t`: an
    /// adaptive step that shrinks to nothing at a NaN region's edge stops
    /// just short of it in angle as well as in time.
    pub fn load_fault_near(&self, theta: f64, t: f64) -> Option<Error> {
        for (field, load) in loads(&self.setup) {
            let field = format!("setup.{field}");
            for k in -200..=200 {
                let at = (t + 1e-5 * k as f64).clamp(0.0, self.duration);
                for (theta, at) in [(theta, at), (theta + 1e-6 * k as f64, t)] {
                    let f: f64 = load.eval(theta, at);
                    if !f.is_finite() {
                        return Some(field_error(
                            field,
                            format!("expected a finite force in N over the run; it is {f} at t = {at:.6} s (θ = {theta:.4} rad)"),
                        ).within(&self.origin, ""));
                    }
                }
            }
        }
        None
    }
}

/// The setup's loads with their field names: Fv, and Fh when given.
fn loads(setup: &Setup) -> impl Iterator<Item = (&'static str, &crate::load::Load)> {
    std::iter::once(("fv", &setup.fv)).chain(setup.fh.as_ref().map(|f| ("fh", f)))
}

impl Problem {
    /// Check another setup's loads (a design scenario's) as the problem's
    /// own were checked; errors name `fv` or `fh`.
    pub fn check_setup_loads(&self, setup: &Setup) -> Result<()> {
        check_loads(setup, &self.shape, self.theta0, self.duration)
    }
}

/// Loads must be finite over the whole run: at the start angle for every
/// time, and over the shape's range at the start and the end. Errors name
/// `fv` or `fh`.
fn check_loads(setup: &Setup, shape: &AnyShape, theta0: f64, duration: f64) -> Result<()> {
    let domain = Shape::<f64>::domain(shape);
    for (field, load) in loads(setup) {
        let times = (0..=2000).map(|k| (theta0, duration * k as f64 / 2000.0));
        let angles = domain.grid(512).flat_map(|a| [(a, 0.0), (a, duration)]);
        for (theta, t) in times.chain(angles) {
            let f: f64 = load.eval(theta, t);
            if !(f.is_finite() && f.abs() <= MAX_FORCE) {
                return Err(field_error(field, format!("expected a finite force with |F| ≤ {MAX_FORCE:e} N over the run; it is {} at θ = {theta:.4} rad, t = {t:.4} s", crate::error::short_number(f))));
            }
        }
    }
    Ok(())
}

fn check_start(shape: &AnyShape, start: &StartSpec) -> Result<()> {
    let domain = Shape::<f64>::domain(shape);
    if !(start.theta.is_finite() && domain.contains(start.theta)) {
        return Err(field_error(
            "start.theta",
            format!(
                "expected an angle on the shape's range [{}, {}] rad, got {}",
                domain.from, domain.to, start.theta
            ),
        ));
    }
    let k = convexity(&Shape::<f64>::radius(shape, start.theta));
    if k <= 0.0 {
        return Err(field_error("start.theta", format!("the shape is not convex at θ = {} rad (1 + ψ' = {k:.4}): it cannot rest on flat ground there", start.theta)));
    }
    Ok(())
}

/// A fixed step must not make more than `MAX_STEPS` steps over the run.
fn check_steps(method: Method, duration: f64) -> Result<()> {
    let max = crate::integrate::MAX_STEPS;
    match method {
        Method::Rk4 { dt } | Method::Euler { dt } if duration / dt > max => Err(field_error(
            "integrator.dt",
            format!(
                "expected at most {max:e} steps (duration / dt); dt = {} s over {duration} s makes {:.1e}",
                crate::error::short_number(dt),
                duration / dt
            ),
        )),
        _ => Ok(()),
    }
}

/// The integrator: as asked, or fixed-step RK4 at the paper's 0.002 s for the
/// paper's friction scheme, adaptive Dormand–Prince otherwise.
fn method(spec: Option<&IntegratorSpec>, treatment: Option<Treatment>) -> Result<Method> {
    let positive = |v: f64, name: &str| {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(field_error(
                format!("integrator.{name}"),
                format!("expected a value > 0, got {v}"),
            ))
        }
    };
    // Tolerances below double precision's reach only shrink the step.
    let at_least = |v: f64, floor: f64, name: &str| {
        if v >= floor {
            Ok(v)
        } else {
            Err(field_error(
                format!("integrator.{name}"),
                format!("expected a value ≥ {floor:e} (below it only the step shrinks), got {v:e}"),
            ))
        }
    };
    let paper_dt = 0.002;
    Ok(match spec {
        None if treatment == Some(Treatment::Paper) => Method::Rk4 { dt: paper_dt },
        None => Method::Dopri {
            rtol: 1e-10,
            atol: 1e-12,
            max_step: 0.005,
        },
        Some(s) => match s.method {
            IntegratorKind::Rk4 => Method::Rk4 {
                dt: positive(s.dt.unwrap_or(paper_dt), "dt")?,
            },
            IntegratorKind::Euler => Method::Euler {
                dt: positive(s.dt.unwrap_or(paper_dt), "dt")?,
            },
            IntegratorKind::Dopri => Method::Dopri {
                rtol: at_least(positive(s.rtol.unwrap_or(1e-10), "rtol")?, 1e-14, "rtol")?,
                atol: at_least(positive(s.atol.unwrap_or(1e-12), "atol")?, 1e-16, "atol")?,
                max_step: 0.005,
            },
        },
    })
}
