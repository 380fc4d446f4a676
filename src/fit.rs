//! Calibration: fit model parameters (friction, masses, a load offset) to a
//! measured trajectory with the design's Gauss–Newton solver, and report each
//! value with its standard error from the Jacobian at the solution,
//! cov = σ²(JᵀJ)⁻¹ with σ² = ‖r‖²/(m − n).

use std::path::Path;

use nalgebra::DMatrix;
use serde::Serialize;

use crate::error::{field_error, Error, Result};
use crate::load::Load;
use crate::model::setup::AXLE_MASS;
use crate::model::Rig;
use crate::optim::{self, rms as residual_rms, Constraints, Group, LeastSquares, Settings};
use crate::problem::Problem;
use crate::spec::design::Channel;
use crate::spec::error_unit::ErrorUnit;
use crate::trajectory::{self, Frame};

/// A model parameter `fit` can estimate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Parameter {
    /// μ_s, eq 20.
    MuS,
    /// μ_k, eq 20.
    MuK,
    /// C_f, eq 20 (s/m).
    CF,
    /// The platform's mass (kg).
    PlatformMass,
    /// The mass moving with the rig's carrier (kg).
    AppliedMass,
    /// Board + user on the ground (kg): the carried mass named [`AXLE_MASS`].
    AxleMass,
    /// A constant added to the load Fv (N).
    FvOffset,
    /// μ_v, a viscous coefficient apart from μ_k (eq 20 has μ_v = μ_k), 1/(m/s).
    Viscous,
    /// e, the rolling-resistance lever arm at the contact (m).
    RollingArm,
    /// θ₀, the release angle (rad).
    ReleaseAngle,
    /// s, a scale on R(θ) (a formula shape cut s times as large; its plate
    /// mass and inertia follow): no-slip travel scales by s.
    Scale,
    /// μ_r, the rail friction on the axle's vertical motion,
    /// F_rail = μ_r N_c (the exact model's `rail_friction`).
    RailFriction,
    /// τ, a time offset of the measured curve: its t = 0 is τ s after the
    /// release (a measurement nuisance, not a property of the rig).
    TimeOffset,
    /// δ, an offset added to the model's x before comparing with a measured
    /// x, m (the measurement's origin; a nuisance).
    XOffset,
}

impl Parameter {
    /// Every parameter, in the order the help lists them.
    pub const ALL: [Parameter; 14] = [
        Parameter::MuS,
        Parameter::MuK,
        Parameter::CF,
        Parameter::PlatformMass,
        Parameter::AppliedMass,
        Parameter::AxleMass,
        Parameter::FvOffset,
        Parameter::Viscous,
        Parameter::RollingArm,
        Parameter::ReleaseAngle,
        Parameter::Scale,
        Parameter::RailFriction,
        Parameter::TimeOffset,
        Parameter::XOffset,
    ];

    /// The name used on the command line and in reports.
    pub fn name(self) -> &'static str {
        match self {
            Parameter::MuS => "mu_s",
            Parameter::MuK => "mu_k",
            Parameter::CF => "c_f",
            Parameter::PlatformMass => "platform_mass",
            Parameter::AppliedMass => "applied_mass",
            Parameter::AxleMass => AXLE_MASS,
            Parameter::FvOffset => "fv_offset",
            Parameter::Viscous => "mu_v",
            Parameter::RollingArm => "rolling_arm",
            Parameter::ReleaseAngle => "theta0",
            Parameter::Scale => "scale",
            Parameter::RailFriction => "mu_rail",
            Parameter::TimeOffset => "t_offset",
            Parameter::XOffset => "x_offset",
        }
    }

    /// What it is, with its unit.
    pub fn description(self) -> &'static str {
        match self {
            Parameter::MuS => "static friction coefficient",
            Parameter::MuK => "kinetic friction coefficient",
            Parameter::CF => "Stribeck decay rate, s/m",
            Parameter::PlatformMass => "platform mass, kg",
            Parameter::AppliedMass => "mass moving with the rig's carrier, kg",
            Parameter::AxleMass => "board + user mass on the ground, kg",
            Parameter::FvOffset => "constant added to the load Fv, N",
            Parameter::Viscous => "viscous friction coefficient apart from mu_k, 1/(m/s)",
            Parameter::RollingArm => "rolling-resistance lever arm at the contact, m",
            Parameter::ReleaseAngle => "release angle, rad",
            Parameter::Scale => "scale on the shape's radius R(θ)",
            Parameter::RailFriction => "rail friction coefficient on the axle's vertical motion",
            Parameter::TimeOffset => "time from release to the measurement's t = 0, s",
            Parameter::XOffset => "offset added to the model's x before comparing, m",
        }
    }

    /// A nuisance of the measurement, applied when comparing, not to the problem.
    pub fn is_measurement(self) -> bool {
        matches!(self, Parameter::TimeOffset | Parameter::XOffset)
    }

    /// Kept at or above 0 while fitting (see `FitProblem::constraints`).
    fn is_non_negative(self) -> bool {
        !matches!(
            self,
            Parameter::FvOffset | Parameter::ReleaseAngle | Parameter::Scale
        ) && !self.is_measurement()
    }

    /// A mass, kept above 1 g while fitting.
    fn is_mass(self) -> bool {
        matches!(
            self,
            Parameter::PlatformMass | Parameter::AppliedMass | Parameter::AxleMass
        )
    }
}

impl std::fmt::Display for Parameter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Parameter {
    type Err = String;

    fn from_str(s: &str) -> std::result::Result<Self, String> {
        Parameter::ALL
            .into_iter()
            .find(|p| p.name() == s)
            .ok_or_else(|| {
                format!(
                    "unknown parameter '{s}': expected one of {}",
                    Parameter::ALL.map(Parameter::name).join(", ")
                )
            })
    }
}

/// A measured channel.
#[derive(Debug, Clone)]
pub struct Measured {
    /// Sample times, s.
    pub t: Vec<f64>,
    /// Measured values, in the channel's unit.
    pub value: Vec<f64>,
    /// What was measured.
    pub channel: Channel,
}

impl Measured {
    /// Samples of one named channel: `x` (m), `v` (m/s), `a` (m/s²) or
    /// `theta` (rad); any other name is refused. Times strictly increasing.
    pub fn of_channel(t: Vec<f64>, value: Vec<f64>, channel: &str) -> Result<Measured> {
        let channel = match Channel::from_name(channel) {
            Some(c @ (Channel::X | Channel::V | Channel::A | Channel::Theta)) => c,
            _ => {
                return Err(field_error(
                    "channel",
                    format!("expected x, v, a or theta, got \"{channel}\""),
                ))
            }
        };
        if t.len() != value.len() || t.len() < 2 {
            return Err(field_error(
                "measured",
                format!(
                    "expected t and values of one length ≥ 2, got {} and {}",
                    t.len(),
                    value.len()
                ),
            ));
        }
        if let Some(i) = (0..t.len())
            .find(|&i| !(t[i].is_finite() && value[i].is_finite()) || (i > 0 && t[i] <= t[i - 1]))
        {
            return Err(field_error(
                format!("measured[{i}]"),
                "expected finite values at strictly increasing times",
            ));
        }
        Ok(Measured { t, value, channel })
    }
}

/// The calibration problem. Parameters are scaled by their start values so the
/// trust region is a relative change.
pub struct FitProblem {
    /// The problem whose parameters are fitted.
    pub problem: Problem,
    /// The parameters fitted, in order.
    pub params: Vec<Parameter>,
    /// Their values in the problem (each scales its parameter).
    pub start: Vec<f64>,
    /// The data fitted.
    pub measured: Measured,
}

impl FitProblem {
    /// Check the names and read their start values from the problem.
    pub fn new(problem: Problem, params: &[Parameter], measured: Measured) -> Result<Self> {
        if params.is_empty() {
            return Err(field_error("params", "expected at least one parameter"));
        }
        let mut start = Vec::new();
        for p in params {
            start.push(current(&problem, *p)?);
        }
        if params.contains(&Parameter::XOffset) && measured.channel != Channel::X {
            return Err(field_error(
                "params",
                "x_offset needs a measured x (an offset does not change v or a)",
            ));
        }
        let (first, last) = (
            measured.t.first().copied().unwrap_or(0.0),
            measured.t.last().copied().unwrap_or(0.0),
        );
        if first < -1e-9 || last > problem.duration + 1e-9 {
            return Err(field_error(
                "measured",
                format!(
                    "measured times {} – {} s lie outside the run, 0 – {} s (the problem's duration): trim the file or change duration",
                    crate::error::short_number(first),
                    crate::error::short_number(last),
                    problem.duration
                ),
            ));
        }
        if measured.t.len() <= params.len() {
            return Err(field_error(
                "measured",
                format!(
                    "expected more samples ({}) than parameters ({})",
                    measured.t.len(),
                    params.len()
                ),
            ));
        }
        Ok(FitProblem {
            problem,
            params: params.to_vec(),
            start,
            measured,
        })
    }

    /// Start a parameter the problem does not store — the scale (the file's
    /// shape is scale 1) or a measurement offset (0) — at `value` instead (a
    /// fit continued from an earlier one); others start from the problem.
    pub fn start_at(mut self, which: Parameter, value: f64) -> Self {
        if which.is_measurement() || which == Parameter::Scale {
            if let Some(j) = self.params.iter().position(|p| *p == which) {
                self.start[j] = value;
            }
        }
        self
    }

    /// The problem with parameters p (in physical units); with a time
    /// offset τ > 0 it runs τ longer, so the last measured time is covered.
    pub fn apply(&self, p: &[f64]) -> Problem {
        let mut problem = self.problem.clone();
        for (param, value) in self.params.iter().zip(p) {
            set(&mut problem, *param, *value);
        }
        let tau = self.offset(p, Parameter::TimeOffset);
        if tau > 0.0 {
            problem.duration += tau;
        }
        problem
    }

    /// The value of a measurement nuisance in p (physical units), 0 if not fitted.
    pub fn offset(&self, p: &[f64], which: Parameter) -> f64 {
        self.params
            .iter()
            .position(|q| *q == which)
            .map_or(0.0, |j| p[j])
    }

    /// Physical values from the solver's q (1 at the start): each parameter
    /// scaled by its start value, a measurement offset as its start plus
    /// q − 1 in its unit (an offset's start is often 0).
    fn physical(&self, q: &[f64]) -> Vec<f64> {
        q.iter()
            .zip(&self.start)
            .zip(&self.params)
            .map(|((q, s), p)| {
                if p.is_measurement() {
                    s + (q - 1.0)
                } else {
                    q * scale(*s)
                }
            })
            .collect()
    }
}

/// `problem` with the given parameters set (physical units); an error
/// names a parameter the problem does not have (friction on a frictionless
/// problem, a platform mass on the ground, …).
pub fn with_parameters(problem: &Problem, values: &[(Parameter, f64)]) -> Result<Problem> {
    let mut out = problem.clone();
    for (param, value) in values {
        current(problem, *param)?;
        set(&mut out, *param, *value);
    }
    Ok(out)
}

fn scale(start: f64) -> f64 {
    if start.abs() > 1e-12 {
        start.abs()
    } else {
        1.0
    }
}

fn current(problem: &Problem, param: Parameter) -> Result<f64> {
    let s = &problem.setup;
    let needs = |what: &str| field_error("params", format!("{param} needs {what}"));
    let friction = |f: fn(&crate::friction::Friction) -> f64| {
        s.friction
            .as_ref()
            .map(f)
            .ok_or_else(|| needs("a problem with friction"))
    };
    match param {
        Parameter::MuS => friction(|f| f.mu_s),
        Parameter::MuK => friction(|f| f.mu_k),
        Parameter::CF => friction(|f| f.c_f),
        Parameter::PlatformMass | Parameter::AppliedMass => match s.rig {
            Rig::Platform {
                platform_mass,
                applied_mass,
                ..
            } => Ok(if param == Parameter::PlatformMass {
                platform_mass
            } else {
                applied_mass
            }),
            Rig::Ground => Err(needs("a platform setup")),
        },
        Parameter::AxleMass => s
            .carried
            .iter()
            .find(|m| m.name.as_deref() == Some(AXLE_MASS))
            .map(|m| m.mass)
            .ok_or_else(|| needs("a ground setup with axle_mass")),
        Parameter::FvOffset => match &s.fv {
            Load::Constant(_) | Load::Series { .. } => Ok(0.0),
            Load::Formula(_) => Err(needs("fv as a number or a CSV series")),
        },
        Parameter::Viscous => friction(|f| f.viscous.unwrap_or(f.mu_k)),
        // A zero start would make the scaled step absolute in metres.
        Parameter::RollingArm => friction(|f| f.rolling_arm.max(1e-4)),
        Parameter::ReleaseAngle => Ok(problem.theta0),
        Parameter::Scale => match &problem.shape {
            crate::shape::AnyShape::Formula(_) => Ok(1.0),
            _ => Err(needs("a shape given as a formula")),
        },
        Parameter::RailFriction => {
            if problem.model != crate::model::ModelKind::Exact {
                Err(needs("the exact model"))
            } else if s.friction.is_none() {
                Err(needs("a problem with friction (for its sign treatment)"))
            } else {
                // A zero start would make the scaled step absolute.
                Ok(problem.options.rail_friction.max(1e-2))
            }
        }
        Parameter::TimeOffset | Parameter::XOffset => Ok(0.0),
    }
}

/// R(θ) scaled by s: the formula wrapped as s·(formula) on the same range.
fn scaled(shape: &crate::shape::AnyShape, s: f64) -> Option<crate::shape::AnyShape> {
    let crate::shape::AnyShape::Formula(f) = shape else {
        return None;
    };
    let d = crate::shape::Shape::<f64>::domain(f);
    let expr = crate::expr::Expr::parse(&format!("{s}*({})", f.source()), &["theta"]).ok()?;
    Some(crate::shape::AnyShape::Formula(
        crate::shape::FormulaShape::new(expr, d.from, d.to),
    ))
}

fn set(problem: &mut Problem, param: Parameter, value: f64) {
    let s = &mut problem.setup;
    match param {
        Parameter::MuS
        | Parameter::MuK
        | Parameter::CF
        | Parameter::Viscous
        | Parameter::RollingArm => {
            if let Some(f) = s.friction.as_mut() {
                match param {
                    Parameter::MuS => f.mu_s = value,
                    Parameter::MuK => f.mu_k = value,
                    Parameter::Viscous => f.viscous = Some(value),
                    Parameter::RollingArm => f.rolling_arm = value,
                    _ => f.c_f = value,
                }
            }
        }
        Parameter::ReleaseAngle => problem.theta0 = value,
        // A scale that does not print as a number (NaN) leaves the shape, and
        // the solver's constraint keeps s > 0.
        Parameter::Scale => {
            if let Some(shape) = scaled(&problem.shape, value) {
                problem.shape = shape;
            }
        }
        Parameter::RailFriction => problem.options.rail_friction = value,
        Parameter::TimeOffset | Parameter::XOffset => {}
        Parameter::PlatformMass | Parameter::AppliedMass => {
            if let Rig::Platform {
                platform_mass,
                applied_mass,
                applied_mass_from_fv,
            } = &mut s.rig
            {
                if param == Parameter::PlatformMass {
                    *platform_mass = value;
                } else {
                    *applied_mass = value;
                    *applied_mass_from_fv = false;
                }
            }
        }
        Parameter::AxleMass => {
            if let Some(m) = s
                .carried
                .iter_mut()
                .find(|m| m.name.as_deref() == Some(AXLE_MASS))
            {
                m.mass = value;
            }
        }
        // `apply` starts from the original problem, so the offset is added once.
        Parameter::FvOffset => {
            s.fv = match &s.fv {
                Load::Constant(c) => Load::Constant(c + value),
                Load::Series { t, f } => Load::Series {
                    t: t.clone(),
                    f: f.iter().map(|v| v + value).collect(),
                },
                other => other.clone(),
            };
        }
    }
}

impl LeastSquares for FitProblem {
    fn dim(&self) -> usize {
        self.params.len()
    }

    /// Model minus measured at each measured time t: the model at t + τ,
    /// plus δ on x (τ, δ the measurement offsets, 0 unless fitted).
    fn residuals(&self, q: &[f64]) -> Vec<f64> {
        let p = self.physical(q);
        let problem = self.apply(&p);
        let nan = || vec![f64::NAN; self.measured.t.len()];
        let (tau, delta) = (
            self.offset(&p, Parameter::TimeOffset),
            self.offset(&p, Parameter::XOffset),
        );
        // Sampled at the measured times themselves: read between output
        // samples, the residuals would kink in τ at every output time.
        let at: Vec<f64> = self.measured.t.iter().map(|t| t + tau).collect();
        let Ok(run) = trajectory::run_sampled_at(&problem, None, Frame::Travel, &at) else {
            return nan();
        };
        // Only the measured channel at the measured times: no rows, no summary.
        let channel = self.measured.channel;
        self.measured
            .t
            .iter()
            .zip(&self.measured.value)
            .map(|(t, v)| run.at(*t + tau, channel) + delta - v)
            .collect()
    }

    /// Central differences: a handful of parameters, and friction's sign makes
    /// the trajectory only piecewise smooth in them.
    fn jacobian(&self, q: &[f64]) -> (Vec<f64>, DMatrix<f64>) {
        let r = self.residuals(q);
        let mut jac = DMatrix::zeros(r.len(), q.len());
        for j in 0..q.len() {
            let h = 1e-5 * q[j].abs().max(1e-3);
            let (mut up, mut down) = (q.to_vec(), q.to_vec());
            up[j] += h;
            down[j] -= h;
            let (ru, rd) = (self.residuals(&up), self.residuals(&down));
            for i in 0..r.len() {
                jac[(i, j)] = (ru[i] - rd[i]) / (2.0 * h);
            }
        }
        (r, jac)
    }

    /// Friction coefficients and masses stay physical: p ≥ 0 (masses > 0),
    /// μ_s ≥ μ_k, a scale within [`SCALE_BOUNDS`], and a release angle on an open shape's
    /// range; the measurement offsets are free.
    fn constraints(&self, q: &[f64]) -> Constraints {
        let n = q.len();
        let mut c = Constraints::none(n);
        let mut rows = Vec::new();
        for (j, param) in self.params.iter().enumerate() {
            let k = scale(self.start[j]);
            let mut up = vec![0.0; n];
            up[j] = k;
            if *param == Parameter::ReleaseAngle {
                // On the shape's range, unless it is closed (θ wraps).
                let d = crate::shape::Shape::<f64>::domain(&self.problem.shape);
                if !d.closed {
                    let mut down = vec![0.0; n];
                    down[j] = -k;
                    rows.push((q[j] * k - d.from, up));
                    rows.push((d.to - q[j] * k, down));
                }
            } else if *param == Parameter::Scale {
                let mut down = vec![0.0; n];
                down[j] = -k;
                rows.push((q[j] * k - SCALE_BOUNDS.0, up));
                rows.push((SCALE_BOUNDS.1 - q[j] * k, down));
            } else if param.is_non_negative() {
                let floor = if param.is_mass() { 1e-3 } else { 0.0 };
                rows.push((q[j] * k - floor, up));
            }
        }
        if let (Some(s), Some(k)) = (
            self.params.iter().position(|p| *p == Parameter::MuS),
            self.params.iter().position(|p| *p == Parameter::MuK),
        ) {
            let mut g = vec![0.0; n];
            g[s] = scale(self.start[s]);
            g[k] = -scale(self.start[k]);
            rows.push((q[s] * scale(self.start[s]) - q[k] * scale(self.start[k]), g));
        }
        c.ineq = rows.iter().map(|r| r.0).collect();
        c.ineq_jac = DMatrix::from_fn(rows.len(), n, |i, j| rows[i].1[j]);
        c.groups = vec![Group {
            name: "physical".into(),
            start: 0,
            len: rows.len(),
        }];
        c
    }
}

/// The scale on R a fit may reach: a cut shape within 25 % of the file's
/// size (a larger error is not a scale but another shape, and its mass and
/// inertia would be another rig's).
pub const SCALE_BOUNDS: (f64, f64) = (0.8, 1.25);

/// A fitted parameter.
#[derive(Debug, Clone, Serialize)]
pub struct Estimate {
    /// The fitted value, in the parameter's unit.
    pub value: f64,
    /// Its standard error, same unit.
    pub std: f64,
    /// Identified by the data: a standard error below half the value (and
    /// a finite one; for a measurement offset, below 0.01 s or m).
    pub identified: bool,
}

/// A standard error below this fraction of the value counts as identified.
pub const IDENTIFIED_RELATIVE_STD: f64 = 0.5;

/// A measurement offset counts as identified when its standard error is
/// below this (s for τ, m for δ): an offset near 0 has no relative scale.
pub const IDENTIFIED_OFFSET_STD: f64 = 0.01;

/// Whether the data identify a parameter: a finite, positive standard
/// error below half the value (below [`IDENTIFIED_OFFSET_STD`] for an offset).
fn identified(param: Parameter, value: f64, std: f64) -> bool {
    let bound = if param.is_measurement() {
        IDENTIFIED_OFFSET_STD
    } else {
        IDENTIFIED_RELATIVE_STD * value.abs()
    };
    std.is_finite() && std > 0.0 && std < bound
}

/// What `fit --json` prints.
#[derive(Debug, Clone, Serialize)]
pub struct FitReport {
    /// The estimates by parameter name.
    pub params: std::collections::BTreeMap<String, Estimate>,
    /// RMS of the residuals, in `rms_unit`.
    pub rms: f64,
    /// The measured channel's SI unit (`m` for x), as design's `rms_unit`.
    pub rms_unit: ErrorUnit,
    /// Target reached or first-order stationary, with the constraints met.
    pub converged: bool,
    /// Why the solver stopped: a code (`target_reached`, `stationary`,
    /// `small_step`, …, as in design's and simulate's `stop`).
    pub stop: String,
    /// Why the solver stopped, in words.
    pub stop_message: String,
    /// Solver iterations.
    pub iterations: usize,
    /// Measured samples fitted.
    pub samples: usize,
    /// Singular values of the Jacobian in relative parameters (each scaled
    /// by its start value), divided by the largest: a value near 0 names a
    /// combination the data do not determine.
    pub singular_values: Vec<f64>,
    /// Correlation of the estimates, in the order of `order`.
    pub correlation: Vec<Vec<f64>>,
    /// Parameter names in the order of `correlation`'s rows.
    pub order: Vec<String>,
    /// Model − measured at each measured time, at the fitted values (not
    /// printed: the fitted curve of a drawing is the measurement plus these).
    #[serde(skip)]
    pub residuals: Vec<f64>,
}

/// The model of ½‖r‖² a fit's steps come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Curvature {
    /// JᵀJ: right where the model can follow its data to the noise.
    GaussNewton,
    /// JᵀJ and the residuals' curvature Σ rᵢ∇²rᵢ by a structured secant
    /// ([`optim::Settings::secant`]): for a model that cannot match its
    /// measurements, whose residuals stay large and where Gauss–Newton
    /// alone creeps (the declared rig's calibrations on the paper's curves:
    /// at their cap of 100 still creeping; with it, KS1 ends at first
    /// order with ½‖r‖² 6× lower and KS2 at a negligible step 2× lower).
    Secant,
}

/// Fit and report, Gauss–Newton's model ([`fit_with`]).
pub fn fit(fp: &FitProblem, max_iterations: usize) -> Result<FitReport> {
    fit_with(fp, max_iterations, Curvature::GaussNewton)
}

/// Fit with the model `curvature` and report.
pub fn fit_with(fp: &FitProblem, max_iterations: usize, curvature: Curvature) -> Result<FitReport> {
    let q0 = vec![1.0; fp.dim()];
    // Central differences: the Jacobian is good to ~1e-8, so the curvature
    // probe for the geodesic acceleration is not worth a run.
    let settings = Settings::builder()
        .max_iterations(max_iterations)
        .rms_tolerance(0.0)
        .max_step(0.3)
        .geodesic_acceleration(false)
        .stagnation((3, 1e-10))
        .secant(curvature == Curvature::Secant)
        .build()
        .map_err(|e| Error::input("", "iterations", format!("expected {}", e.expected)))?;
    let result = optim::solve(fp, &q0, &settings, optim::Silent);
    if result.residuals.iter().any(|r| !r.is_finite()) {
        return Err(Error::Numerical(
            "the model could not be run at the fitted parameters".into(),
        ));
    }
    let (_, jac) = fp.jacobian(&result.p);
    let (m, n) = (result.residuals.len(), fp.dim());
    let sigma2 = result.residuals.iter().map(|r| r * r).sum::<f64>() / (m - n).max(1) as f64;
    let info = jac.transpose() * &jac;
    let cov = info.clone().try_inverse().unwrap_or_else(|| {
        info.pseudo_inverse(1e-14)
            .unwrap_or_else(|_| DMatrix::zeros(n, n))
    }) * sigma2;
    // A coefficient at its bound of 0 may sit a rounding below it (the
    // solver's feasibility tolerance): reported as 0, not −0.000000.
    let p: Vec<f64> = fp
        .physical(&result.p)
        .into_iter()
        .zip(&fp.params)
        .map(|(v, param)| {
            if param.is_non_negative() {
                v.max(0.0)
            } else {
                v
            }
        })
        .collect();
    let params = fp
        .params
        .iter()
        .enumerate()
        .map(|(j, param)| {
            let std = cov[(j, j)].max(0.0).sqrt() * scale(fp.start[j]);
            (
                param.name().to_string(),
                Estimate {
                    value: p[j],
                    std,
                    identified: identified(*param, p[j], std),
                },
            )
        })
        .collect();
    let singular_values = optim::relative_singular_values(&jac);
    let correlation = (0..n)
        .map(|i| {
            (0..n)
                .map(|j| {
                    let d = (cov[(i, i)] * cov[(j, j)]).sqrt();
                    if d > 0.0 && d.is_finite() {
                        (cov[(i, j)] / d).clamp(-1.0, 1.0)
                    } else {
                        0.0
                    }
                })
                .collect()
        })
        .collect();
    let (stop, stop_message) = (result.stop.tag().to_string(), result.stop.to_string());
    let converged = result.converged(settings.feasibility_tolerance);
    Ok(FitReport {
        params,
        rms: residual_rms(&result.residuals),
        rms_unit: ErrorUnit::of(fp.measured.channel),
        converged,
        stop,
        stop_message,
        iterations: result.iterations,
        samples: m,
        singular_values,
        correlation,
        order: fp.params.iter().map(|p| p.name().to_string()).collect(),
        residuals: result.residuals.clone(),
    })
}

/// Most points a derived channel is resampled to.
pub const MAX_DERIVED_SAMPLES: f64 = 1e6;

/// Velocity or acceleration from measured positions, processed as the paper
/// did: resampled to `rate_hz`, differentiated, low-passed with a zero-phase
/// first-order Butterworth at `cutoff_hz`, differentiated again for a.
pub fn derive(
    measured: &Measured,
    channel: &str,
    rate_hz: f64,
    cutoff_hz: f64,
) -> Result<Measured> {
    if !(rate_hz.is_finite() && rate_hz > 0.0) {
        return Err(field_error(
            "rate_hz",
            format!(
                "expected a resampling rate > 0 Hz, got {}",
                crate::error::short_number(rate_hz)
            ),
        ));
    }
    let span =
        measured.t.last().copied().unwrap_or(0.0) - measured.t.first().copied().unwrap_or(0.0);
    if span * rate_hz > MAX_DERIVED_SAMPLES {
        return Err(field_error(
            "rate_hz",
            format!(
                "expected at most {MAX_DERIVED_SAMPLES:e} resampled points over the {span:.3} s measured; {} Hz makes {:.1e}",
                crate::error::short_number(rate_hz),
                span * rate_hz
            ),
        ));
    }
    if !(cutoff_hz.is_finite() && cutoff_hz > 0.0 && cutoff_hz < rate_hz / 2.0) {
        return Err(field_error(
            "filter_hz",
            format!(
                "expected 0 < cutoff < rate/2 = {} Hz, got {}",
                crate::error::short_number(rate_hz / 2.0),
                crate::error::short_number(cutoff_hz)
            ),
        ));
    }
    let dt = 1.0 / rate_hz;
    let (t, x) = crate::signal::resample(&measured.t, &measured.value, dt);
    let v =
        crate::signal::filtfilt_lowpass(&crate::signal::differentiate(&x, dt), cutoff_hz, rate_hz);
    let (value, channel) = match channel {
        "v" => (v, Channel::V),
        "a" => (crate::signal::differentiate(&v, dt), Channel::A),
        other => {
            return Err(field_error(
                "derive",
                format!("expected v or a, got {other}"),
            ))
        }
    };
    Ok(Measured { t, value, channel })
}

/// Read a measured channel from a CSV; rows where either cell is blank (a
/// curve not drawn, a marker lost) are skipped.
pub fn read_measured(path: &Path, time_column: &str, column: &str) -> Result<Measured> {
    let text = crate::io::read_text(path)?;
    let (t, value) = crate::load::parse_two_columns(
        &text,
        &path.display().to_string(),
        time_column,
        column,
        true,
    )?;
    // The column is compared with the run's x unless it names v, a or theta.
    let channel = match Channel::from_name(column) {
        Some(c @ (Channel::V | Channel::A | Channel::Theta)) => c,
        _ => Channel::X,
    };
    Ok(Measured { t, value, channel })
}
