//! The `design` section of a problem file.
//!
//! ```json
//! "design": {
//!   "knots": 16, "periodic": true,
//!   "targets": [{"channel": "x", "simulate": {"formula": "0.127*exp(-0.71*cos(theta))"},
//!                "times": {"from": 0.008333333333333333, "to": 0.8, "step": 0.008333333333333333}}],
//!   "constraints": {"r_min": 0.02, "r_max": 0.40, "convex": true, "samples": 256},
//!   "solver": {"rms_tolerance": 0.0005}
//! }
//! ```

use serde::{Deserialize, Serialize};

use crate::load::LoadSpec;
use crate::shape::{ProfileSpec, ShapeSpec};

/// Design variables, targets, constraints and solver settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DesignSpec {
    /// Number of spline knots in ln R (3..=256).
    pub knots: usize,
    /// A closed wheel (period 2π); default: closed if the start shape spans 2π and closes.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub periodic: Option<bool>,
    /// Knot range of an open shape, rad (default: the start shape's range).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub from: Option<f64>,
    /// Knot range end, rad (default: the start shape's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub to: Option<f64>,
    /// Where to start: "shape" (the problem's shape at the knots, default) or
    /// "warm_start" (from the KS equation and the target motion; the better of the two is used).
    #[serde(default)]
    pub initial: Initial,
    /// What the motion (or the force) must be.
    pub targets: Vec<TargetSpec>,
    /// Manufacturing constraints.
    #[serde(default)]
    pub constraints: ConstraintSpec,
    /// Solver settings.
    #[serde(default)]
    pub solver: SolverSpec,
    /// Also optimise the release angle start.theta.
    #[serde(default)]
    pub release_angle: bool,
    /// Load cases for robust design; the objective sums over them with weights.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub scenarios: Vec<ScenarioSpec>,
    /// Gauss–Legendre points per knot interval for the plate's J_O.
    #[serde(default = "default_points")]
    pub quadrature_points: usize,
    /// The objective over the problem's uncertain inputs (its `uncertainty`
    /// section): `nominal` (the default) designs for the problem as written.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub uncertainty: Option<super::uncertainty::RobustSpec>,
}

fn default_points() -> usize {
    4
}

/// The start of the design.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Initial {
    /// The problem's shape at the knots.
    #[default]
    Shape,
    /// The KS equation's shape from the target motion.
    WarmStart,
}

/// The channels of a run: what a target, a fit or a plot can name. The
/// one channel type; values come from `trajectory::channel_value` (on any
/// scalar: design residuals, `trajectory::Trajectory` for fits) or
/// `trajectory::TrajectoryRow::channel` (written rows). x, v and a count positive in
/// a frame ([`Channel::follows_travel`], `trajectory::Frame`): design
/// targets the way the shape rolls as θ decreases, simulations and fits the
/// way the run actually goes (`Summary::travel_direction`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Channel {
    /// Output travel, m.
    X,
    /// m/s
    V,
    /// m/s²
    A,
    /// Contact angle, rad.
    Theta,
    /// dθ/dt, rad/s.
    Omega,
    /// d²θ/dt², rad/s².
    ThetaDdot,
    /// Body rotation φ = −(θ + ψ), rad: e.g. a crutch's angle.
    Phi,
}

impl Channel {
    /// Every channel, in the schema's order.
    pub const ALL: [Channel; 7] = [
        Channel::X,
        Channel::V,
        Channel::A,
        Channel::Theta,
        Channel::Omega,
        Channel::ThetaDdot,
        Channel::Phi,
    ];

    /// The name in problem files (`"x"`, `"theta_ddot"`, …).
    pub fn name(self) -> &'static str {
        match self {
            Channel::X => "x",
            Channel::V => "v",
            Channel::A => "a",
            Channel::Theta => "theta",
            Channel::Omega => "omega",
            Channel::ThetaDdot => "theta_ddot",
            Channel::Phi => "phi",
        }
    }

    /// The channel a name in problem files means.
    pub fn from_name(name: &str) -> Option<Channel> {
        Channel::ALL.into_iter().find(|c| c.name() == name)
    }

    /// Whether the channel changes sign with the frame's direction of
    /// travel (x, v, a); angles and their rates do not.
    pub fn follows_travel(self) -> bool {
        matches!(self, Channel::X | Channel::V | Channel::A)
    }

    /// The SI unit of its values.
    pub fn unit(self) -> &'static str {
        match self {
            Channel::X => "m",
            Channel::V => "m/s",
            Channel::A => "m/s²",
            Channel::Theta | Channel::Phi => "rad",
            Channel::Omega => "rad/s",
            Channel::ThetaDdot => "rad/s²",
        }
    }

    /// A plot axis label with the unit: "x (m)", "dθ/dt (rad/s)".
    pub fn axis_label(self) -> &'static str {
        match self {
            Channel::X => "x (m)",
            Channel::V => "v (m/s)",
            Channel::A => "a (m/s²)",
            Channel::Theta => "θ (rad)",
            Channel::Omega => "dθ/dt (rad/s)",
            Channel::ThetaDdot => "d²θ/dt² (rad/s²)",
            Channel::Phi => "φ (rad)",
        }
    }
}

/// Evenly spaced times from `from` to `to` (both included) every `step` s.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimesSpec {
    /// First time, s.
    pub from: f64,
    /// Last time, s.
    pub to: f64,
    /// Spacing, s.
    pub step: f64,
}

/// Samples of a target channel.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SamplesSpec {
    /// Times, s.
    pub t: Vec<f64>,
    /// Values, in the channel's SI unit.
    pub value: Vec<f64>,
}

/// A target channel from a CSV file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CsvTargetSpec {
    /// Path, relative to the problem file.
    pub csv: String,
    /// Column of times, s (default `t`).
    #[serde(default = "default_time")]
    pub time_column: String,
    /// Column of values, in the channel's SI unit.
    pub value_column: String,
}

fn default_time() -> String {
    "t".into()
}

/// A static force target: the shape whose KS reaction is Fr under Fv.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ForceProfileSpec {
    /// Horizontal reaction wanted, N.
    pub fr: ProfileSpec,
    /// Force pressed through the axle, N.
    pub fv: ProfileSpec,
    /// Angles compared, evenly over the knot range.
    #[serde(default = "default_force_samples")]
    pub samples: usize,
}

fn default_force_samples() -> usize {
    256
}

/// One target, weighted. Exactly one source: `samples`, `csv`, `formula`
/// (in t, with `times`), `simulate` (a reference shape under the same setup,
/// with `times`), `final_value`, or `force_profile`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TargetSpec {
    /// The channel compared (default x).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub channel: Option<Channel>,
    /// Multiplies the target's residuals (default 1).
    #[serde(default = "one")]
    pub weight: f64,
    /// Values at given times.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub samples: Option<SamplesSpec>,
    /// Values from a CSV file.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub csv: Option<CsvTargetSpec>,
    /// A formula in t, at `times`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub formula: Option<String>,
    /// A reference shape simulated under the same setup, at `times`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub simulate: Option<ShapeSpec>,
    /// The times of a `formula` or `simulate` target.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub times: Option<TimesSpec>,
    /// The channel's value at the end of the run (or at `at` s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub final_value: Option<f64>,
    /// When `final_value` applies, s (default: the end of the run).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub at: Option<f64>,
    /// A static force target.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub force_profile: Option<ForceProfileSpec>,
}

fn one() -> f64 {
    1.0
}

/// A radius the shape must have at an angle (a hub, a roller seat).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FixedRadius {
    /// The angle, rad.
    pub theta: f64,
    /// The radius there, m.
    pub r: f64,
}

/// Manufacturing constraints, enforced at `samples` angles.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConstraintSpec {
    /// Smallest radius (hub), m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub r_min: Option<f64>,
    /// Largest radius (envelope), m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub r_max: Option<f64>,
    /// Convex everywhere (required to roll on flat ground).
    #[serde(default = "yes")]
    pub convex: bool,
    /// Required (R² + 2R'² − R R'')/R² at the samples, so that the shape stays
    /// convex between them too.
    #[serde(default = "default_margin")]
    pub convexity_margin: f64,
    /// Cutting tool radius, m: the radius of curvature must not be smaller.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_curvature_radius: Option<f64>,
    /// kg
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_mass: Option<f64>,
    /// Radii the shape must have at given angles.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub fixed_radii: Vec<FixedRadius>,
    /// Angles the constraints are enforced at (default 256).
    #[serde(default = "default_samples")]
    pub samples: usize,
}

fn yes() -> bool {
    true
}

fn default_margin() -> f64 {
    0.1
}

fn default_samples() -> usize {
    256
}

impl Default for ConstraintSpec {
    fn default() -> Self {
        ConstraintSpec {
            r_min: None,
            r_max: None,
            convex: true,
            convexity_margin: 0.1,
            min_curvature_radius: None,
            max_mass: None,
            fixed_radii: Vec::new(),
            samples: 256,
        }
    }
}

/// Solver settings. Omitted fields take [`SolverSpec::default`]'s values,
/// which take the solver's own defaults ([`crate::optim::Settings`]) where
/// the two share a setting.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SolverSpec {
    /// Most linearisations before stopping (default 60).
    pub max_iterations: usize,
    /// Converged when the RMS target error (in the targets' units) is below
    /// this (default 1e-4).
    pub rms_tolerance: f64,
    /// Longest step on the ln R knot values (2-norm): a cap on every step.
    /// 1.25 by default: recover_ks2 at 16, 32 and 64 knots reaches 0.5 mm
    /// in ≤ 9 iterations for every cap from 1.2 to 1.6 (README, benchmarks).
    /// Older files call it `initial_radius`.
    #[serde(alias = "initial_radius")]
    pub max_step: f64,
    /// How much harder the solver damps steps that bend the outline than
    /// steps that move it evenly, in units of knots²: the damping metric is
    /// I + smoothing·n²·(mean ∇S''ᵀ∇S'', normalised). 0 damps all knots
    /// alike. It shapes the path, not the answer: the damping vanishes as
    /// the solver converges.
    pub smoothing: f64,
    /// Solves from this many starts (in parallel): the chosen start, then
    /// deterministic smooth perturbations of it (ln R ± 0.1 cos(mθ + φ),
    /// m = 1, 2, 3). The best feasible result is kept; 1 is a single solve.
    pub starts: usize,
    /// Stop once the objective has stopped improving: this many accepted
    /// steps in a row, each lowering ½‖r‖² by less than this fraction
    /// (default 4 steps below 1e-9, the solver's own). The designer in the
    /// browser stops sooner (2 steps below 1e-2): a dragged point is an
    /// exploration.
    #[serde(skip_serializing_if = "StagnationSpec::is_default")]
    pub stagnation: StagnationSpec,
    /// The targets' noise σ (a standard deviation, in the targets' unit; 0:
    /// none). With it the solve does not stop at `rms_tolerance` (under
    /// noise, the first iterate within 1.1σ is no better an estimate than
    /// its neighbours) but goes on while a step still lowers ‖r‖² by more
    /// than σ², what fitting one more degree of freedom of pure noise
    /// would: stop `noise_floor`.
    #[serde(skip_serializing_if = "is_zero")]
    pub noise: f64,
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

/// When a solve counts as stalled: `steps` accepted steps in a row, each
/// lowering the objective by less than `relative_decrease` of it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StagnationSpec {
    /// Accepted steps in a row (≥ 1).
    pub steps: usize,
    /// The relative decrease of ½‖r‖² below which a step counts (≥ 0).
    pub relative_decrease: f64,
}

impl Default for StagnationSpec {
    fn default() -> Self {
        let crate::optim::Stagnation { steps, fraction } =
            crate::optim::Settings::default().stagnation;
        StagnationSpec {
            steps,
            relative_decrease: fraction,
        }
    }
}

impl StagnationSpec {
    /// The solver's own default (left out when a problem is written).
    pub fn is_default(&self) -> bool {
        *self == StagnationSpec::default()
    }
}

impl Default for SolverSpec {
    fn default() -> Self {
        let solver = crate::optim::Settings::default();
        SolverSpec {
            max_iterations: solver.max_iterations,
            rms_tolerance: 1e-4,
            max_step: solver.max_step,
            smoothing: 1.0,
            starts: 1,
            stagnation: StagnationSpec::default(),
            noise: 0.0,
        }
    }
}

/// The solver's settings for a design, validated where they are built.
impl TryFrom<&SolverSpec> for crate::optim::Settings {
    type Error = crate::optim::SettingsError;

    fn try_from(spec: &SolverSpec) -> Result<Self, Self::Error> {
        crate::optim::Settings::builder()
            .max_iterations(spec.max_iterations)
            .rms_tolerance(spec.rms_tolerance)
            .max_step(spec.max_step)
            .stagnation((spec.stagnation.steps, spec.stagnation.relative_decrease))
            .noise(spec.noise)
            .build()
    }
}

/// A load case for robust design: overrides of the setup.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioSpec {
    /// The load case's name.
    pub name: String,
    /// Its weight in the objective (default 1).
    #[serde(default = "one")]
    pub weight: f64,
    /// Replaces the setup's fv, N.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fv: Option<LoadSpec>,
    /// Replaces the ground setup's fh, N.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fh: Option<LoadSpec>,
    /// Replaces the ground setup's axle_mass (board + user), kg.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub axle_mass: Option<f64>,
}
