//! A run's samples as physical channels, and the summary of a run.

use serde::Serialize;

use crate::error::{Error, Result};
use crate::friction::Treatment;
use crate::model::{Model, ModelKind};
use crate::problem::Problem;
use crate::scalar::Scalar;
use crate::shape::Shape;
use crate::simulate::{
    initial_state, output_times, simulate_at, Dynamics, Run, Sample, StopReason,
};
use crate::spec::design::Channel;

/// One output row (SI units; see the README for the columns).
#[derive(Debug, Clone, Copy, Serialize)]
pub struct TrajectoryRow {
    /// Time, s.
    pub t: f64,
    /// Contact angle, rad.
    pub theta: f64,
    /// Output travel (platform, or axle on the ground), m, positive in the
    /// run's frame (`Frame`: the direction of travel, or θ decreasing).
    pub x: f64,
    /// Output velocity, m/s.
    pub v: f64,
    /// dv/dt, m/s².
    pub a: f64,
    /// Eq 22's acceleration, (R sin ψ)·q̈, m/s² (paper model's own output).
    pub a_eq22: f64,
    /// Body rotation implied by the contact, φ = −(θ + ψ), rad.
    pub phi: f64,
    /// dθ/dt, rad/s.
    pub omega: f64,
    /// Rotation rate q̇ of the model's coordinate, rad/s.
    pub rate: f64,
    /// Kinetic energy, J.
    pub kinetic: f64,
    /// Potential energy, J.
    pub potential: f64,
    /// Work done by the applied loads since t = 0, J.
    pub work_applied: f64,
    /// Work done by friction since t = 0, J.
    pub work_friction: f64,
    /// (T + V) − (T + V)₀ − W_applied − W_friction, J: zero for an energy-consistent model.
    pub energy_balance: f64,
}

impl TrajectoryRow {
    /// The row's value of `channel` (x in the direction of travel, as the
    /// row holds it); `None` for d²θ/dt², which rows do not keep.
    pub fn channel(&self, channel: Channel) -> Option<f64> {
        match channel {
            Channel::X => Some(self.x),
            Channel::V => Some(self.v),
            Channel::A => Some(self.a),
            Channel::Theta => Some(self.theta),
            Channel::Omega => Some(self.omega),
            Channel::Phi => Some(self.phi),
            Channel::ThetaDdot => None,
        }
    }

    /// The channels in the order of trajectory.csv's columns.
    pub fn values(&self) -> [f64; 14] {
        [
            self.t,
            self.theta,
            self.x,
            self.v,
            self.a,
            self.a_eq22,
            self.phi,
            self.omega,
            self.rate,
            self.kinetic,
            self.potential,
            self.work_applied,
            self.work_friction,
            self.energy_balance,
        ]
    }
}

/// Which rig a run was on, as its summary names it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum SetupKind {
    /// The shape under a loaded platform.
    Platform,
    /// The shape rolling on the ground with a body on its axle.
    Ground,
}

impl std::fmt::Display for SetupKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            SetupKind::Platform => "platform",
            SetupKind::Ground => "ground",
        })
    }
}

/// What a run reports.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    /// The problem's name.
    pub name: String,
    /// The equations of motion.
    pub model: ModelKind,
    /// The rig: `platform` or `ground` in summary.json.
    pub setup: SetupKind,
    /// Friction, in words.
    pub friction: String,
    /// The integrator, in words.
    pub integrator: String,
    /// The sign the rows' x, v and a carry: +1 if they count positive the
    /// way the shape rolls as θ decreases, −1 if the run went the other way
    /// and its rows were turned to it (`Frame::Travel`; a design's rows stay
    /// in its targets' frame, +1).
    pub travel_direction: f64,
    /// Why the run ended (tag).
    pub stop: &'static str,
    /// Why the run ended, in words.
    pub stop_message: String,
    /// Why the run ended, as the simulation's own type (not written: `stop`
    /// and `stop_message` are its tag and its words), for callers that act on it.
    #[serde(skip)]
    pub stopped: crate::simulate::StopReason,
    /// When it ended, s.
    pub t_end: f64,
    /// When it came to rest for good (stick–slip), s.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub t_rest: Option<f64>,
    /// Contact angle at the end, rad.
    pub theta_end: f64,
    /// Travel at the end, m.
    pub x_end: f64,
    /// Velocity at the end, m/s.
    pub v_end: f64,
    /// Largest |acceleration|, m/s², with its sign.
    pub peak_a: f64,
    /// When it was reached, s.
    pub t_peak_a: f64,
    /// Largest |velocity|, m/s, with its sign.
    pub peak_v: f64,
    /// Largest travel, m.
    pub x_max: f64,
    /// First zero crossing of the acceleration, s.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub t_first_zero_a: Option<f64>,
    /// First zero crossing of the velocity, s.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub t_first_zero_v: Option<f64>,
    /// Half the range of x after the velocity first turns, m (an oscillating shape).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub oscillation_amplitude: Option<f64>,
    /// Work of the applied loads over the run, J.
    pub work_applied_j: f64,
    /// Work of friction over the run, J.
    pub work_friction_j: f64,
    /// Kinetic energy at the end, J.
    pub kinetic_end_j: f64,
    /// Potential energy at the end minus at the start, J.
    pub potential_change_j: f64,
    /// Largest |energy balance| over the run, J.
    pub max_energy_balance_j: f64,
    /// Plate mass, kg.
    pub plate_mass_kg: f64,
    /// J_O, the plate's moment of inertia about the axle, kg·m².
    pub plate_inertia_kg_m2: f64,
    /// Integrator steps.
    pub steps: usize,
    /// Stick–slip phases.
    pub phases: usize,
    /// Notes on the reading of the results.
    pub notes: Vec<String>,
}

/// A finished simulation, as written: rows and the summary.
#[derive(Debug, Clone)]
pub struct SimOutput {
    /// One row per output sample (and the final state).
    pub rows: Vec<TrajectoryRow>,
    /// What the run reports.
    pub summary: Summary,
}

/// Which way x, v and a count positive ([`Channel::follows_travel`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Frame {
    /// The way the run actually goes: the sign of its first noticeable
    /// output velocity. For simulations, fits and reproductions, whose
    /// measured curves are recorded in the direction of travel.
    Travel,
    /// The way the shape travels as θ decreases, whatever the run does:
    /// the frame of design targets, which must not change sign with the
    /// shape being designed (and the frame of the design Jacobian).
    ThetaDecreasing,
}

/// A run of a problem before anything is written of it: the model, its
/// samples and the frame's sign. Channel values are computed on demand
/// ([`Trajectory::value`], [`Trajectory::at`]) by the same
/// [`channel_value`] the design residuals use; rows and the summary only
/// where they are written ([`Trajectory::output`]).
pub struct Trajectory<'a> {
    problem: &'a Problem,
    kind: ModelKind,
    model: Box<dyn Model<f64> + 'a>,
    plate: crate::plate::MassProperties<f64>,
    /// The run's stop, step counts and rest time (its samples are `samples`).
    run: Run<f64>,
    /// The samples, the final state last.
    samples: Vec<Sample<f64>>,
    /// +1 if x counts positive the way the shape rolls as θ decreases, −1 if not.
    direction: f64,
}

/// Simulate a problem with its own model or `kind`, x counted in `frame`.
/// A run that blows up where a load is not finite is refused, naming the load.
pub fn run(problem: &Problem, kind: Option<ModelKind>, frame: Frame) -> Result<Trajectory<'_>> {
    run_sampled_at(problem, kind, frame, &[])
}

/// [`run`], sampled at `times` too (s, increasing; those outside the run's
/// duration are left out), so that [`Trajectory::at`] reads each of them
/// exactly (the integrator's dense output) instead of interpolating
/// linearly between output samples: a fit whose time offset moves the
/// measured times then sees residuals smooth in that offset, where linear
/// interpolation puts a kink at every output time.
pub fn run_sampled_at<'p>(
    problem: &'p Problem,
    kind: Option<ModelKind>,
    frame: Frame,
    times: &[f64],
) -> Result<Trajectory<'p>> {
    let kind = kind.unwrap_or(problem.model);
    let shape: &dyn Shape<f64> = &problem.shape;
    let (model, plate) = problem.model_for(shape, kind);
    let settings = problem.run_settings(problem.duration);
    let y0 = initial_state(model.as_ref(), problem.theta0, problem.omega0);
    let mut outputs = output_times(&settings);
    if !times.is_empty() {
        let within = |t: &&f64| **t >= 0.0 && **t <= settings.duration;
        outputs.extend(times.iter().filter(within));
        outputs.sort_by(f64::total_cmp);
        outputs.dedup_by(|a, b| (*a - *b).abs() <= 1e-12);
    }
    let friction = problem.setup.friction;
    let run = simulate_at(model.as_ref(), shape, friction, y0, &settings, &outputs);
    Trajectory::new(problem, kind, (model, plate), run, frame)
}

/// A run of `problem` (its own model, its start and the work integrals in
/// the state) made elsewhere, read as a trajectory without simulating it
/// again: only its samples at the problem's output times (and the final
/// state) are kept, as [`run`] keeps them. How a design writes the run it
/// already made of the designed shape.
pub fn of_run(problem: &Problem, mut run: Run<f64>, frame: Frame) -> Result<Trajectory<'_>> {
    let grid = output_times(&problem.run_settings(problem.duration));
    run.samples
        .retain(|s| grid.binary_search_by(|t| t.total_cmp(&s.t)).is_ok());
    let parts = problem.model_for(&problem.shape, problem.model);
    Trajectory::new(problem, problem.model, parts, run, frame)
}

impl<'a> Trajectory<'a> {
    /// The trajectory of `run`, made with `model` (and its plate) for `problem`.
    fn new(
        problem: &'a Problem,
        kind: ModelKind,
        (model, plate): (Box<dyn Model<f64> + 'a>, crate::plate::MassProperties<f64>),
        mut run: Run<f64>,
        frame: Frame,
    ) -> Result<Self> {
        if matches!(
            run.stop,
            StopReason::NonFinite { .. } | StopReason::StepTooSmall { .. }
        ) {
            if let Some(e) = problem.load_fault_near(run.end.y[0], run.end.t) {
                return Err(e);
            }
        }
        // The samples move out of the run (the summary reads only its stop and counts).
        let mut samples = std::mem::take(&mut run.samples);
        if samples.last().is_none_or(|s| run.end.t > s.t + 1e-12) {
            samples.push(run.end.clone());
        }
        let mut trajectory = Trajectory {
            problem,
            kind,
            model,
            plate,
            run,
            samples,
            direction: 1.0,
        };
        if frame == Frame::Travel {
            trajectory.direction = (0..trajectory.samples.len())
                .map(|i| trajectory.value(Channel::V, i))
                .find(|v| v.abs() > 1e-9)
                .map_or(1.0, f64::signum);
        }
        Ok(trajectory)
    }
}

/// Run a problem with its own model or `kind` and make its rows and
/// summary, x in the direction of travel.
pub fn run_problem(problem: &Problem, kind: Option<ModelKind>) -> Result<SimOutput> {
    run(problem, kind, Frame::Travel)?.output()
}

impl Trajectory<'_> {
    fn dynamics(&self, direction: Option<f64>) -> Dynamics<'_, f64> {
        Dynamics {
            model: self.model.as_ref(),
            friction: self.problem.setup.friction,
            direction,
            energy: true,
        }
    }

    /// `channel` at sample `i`, in this trajectory's frame.
    pub fn value(&self, channel: Channel, i: usize) -> f64 {
        let s = &self.samples[i];
        let raw = channel_value(channel, &self.dynamics(s.direction), &self.problem.shape, s);
        if channel.follows_travel() {
            raw * self.direction
        } else {
            raw
        }
    }

    /// `channel` at time t by linear interpolation between samples; past
    /// the end (a run stopped by an edge or at rest) the last value is held.
    pub fn at(&self, t: f64, channel: Channel) -> f64 {
        let last = self.samples.len() - 1;
        let i = self.samples.partition_point(|s| s.t <= t);
        if i > last {
            return self.value(channel, last);
        }
        if i == 0 {
            return self.value(channel, 0);
        }
        let (a, b) = (&self.samples[i - 1], &self.samples[i]);
        let w = (t - a.t) / (b.t - a.t);
        let (va, vb) = (self.value(channel, i - 1), self.value(channel, i));
        va + w * (vb - va)
    }

    /// The rows of every sample, in this trajectory's frame.
    pub fn rows(&self) -> Result<Vec<TrajectoryRow>> {
        let shape: &dyn Shape<f64> = &self.problem.shape;
        let mut rows: Vec<TrajectoryRow> = self
            .samples
            .iter()
            .map(|s| row(self.model.as_ref(), shape, &self.dynamics(s.direction), s))
            .collect();
        energy_reference(&mut rows);
        if self.direction < 0.0 {
            for r in &mut rows {
                r.x = -r.x;
                r.v = -r.v;
                r.a = -r.a;
                r.a_eq22 = -r.a_eq22;
            }
        }
        if let Some(bad) = rows.iter().find(|r| !row_is_finite(r)) {
            return Err(Error::Numerical(format!(
                "non-finite output at t = {} s in {}",
                bad.t, self.problem.name
            )));
        }
        Ok(rows)
    }

    /// The rows and the summary, for writing.
    pub fn output(&self) -> Result<SimOutput> {
        let rows = self.rows()?;
        let mut summary = summarise(
            self.problem,
            self.kind,
            &self.run,
            &rows,
            self.plate.mass,
            self.plate.inertia_axle,
        );
        summary.travel_direction = self.direction;
        Ok(SimOutput { rows, summary })
    }
}

fn row(
    model: &dyn Model<f64>,
    shape: &dyn Shape<f64>,
    dynamics: &Dynamics<f64>,
    s: &Sample<f64>,
) -> TrajectoryRow {
    let (theta, rate, t) = (s.y[0], s.y[1], s.t);
    let m = Motion::at(dynamics, s);
    let e = model.energies(theta, rate);
    TrajectoryRow {
        t,
        theta,
        x: channel_value(Channel::X, dynamics, shape, s),
        v: m.v,
        a: m.a,
        a_eq22: m.a_eq22,
        phi: channel_value(Channel::Phi, dynamics, shape, s),
        omega: m.omega,
        rate,
        kinetic: e.kinetic,
        potential: e.potential,
        work_applied: s.y[3],
        work_friction: s.y[4],
        energy_balance: 0.0,
    }
}

/// Fill in the energy balance relative to the first row.
fn energy_reference(rows: &mut [TrajectoryRow]) {
    if let Some(first) = rows.first().copied() {
        let e0 = first.kinetic + first.potential;
        for r in rows {
            r.energy_balance = r.kinetic + r.potential - e0 - r.work_applied - r.work_friction;
        }
    }
}

fn row_is_finite(r: &TrajectoryRow) -> bool {
    r.values().iter().all(|v| v.is_finite())
}

/// First time at which a channel changes sign (linear interpolation), once it
/// has left the start: values under 1 % of its largest magnitude are start-up noise.
pub fn first_zero(rows: &[TrajectoryRow], channel: impl Fn(&TrajectoryRow) -> f64) -> Option<f64> {
    let largest = rows.iter().map(|r| channel(r).abs()).fold(0.0, f64::max);
    let start = rows
        .iter()
        .position(|r| channel(r).abs() > (0.01 * largest).max(1e-12))?;
    rows[start..].windows(2).find_map(|w| {
        let (a, b) = (channel(&w[0]), channel(&w[1]));
        (a != 0.0 && (a > 0.0) != (b > 0.0)).then(|| w[0].t + (w[1].t - w[0].t) * a / (a - b))
    })
}

fn describe_friction(problem: &Problem) -> String {
    match problem.setup.friction {
        None => "none".into(),
        Some(f) => {
            let how = match f.treatment {
                Treatment::StickSlip => "stick-slip".to_string(),
                Treatment::Smooth => format!("smooth (tanh(v/{} m/s))", f.eps),
                Treatment::Paper => "paper (sign(0) = 0, fixed step)".into(),
            };
            format!(
                "μ_s = {}, μ_k = {}, C_f = {} s/m, {how}",
                f.mu_s, f.mu_k, f.c_f
            )
        }
    }
}

fn describe_method(m: crate::integrate::Method) -> String {
    match m {
        crate::integrate::Method::Rk4 { dt } => format!("RK4, dt = {dt} s"),
        crate::integrate::Method::Euler { dt } => format!("explicit Euler, dt = {dt} s"),
        crate::integrate::Method::Dopri { rtol, atol, .. } => {
            format!("Dormand-Prince 5(4), rtol = {rtol:e}, atol = {atol:e}")
        }
    }
}

fn summarise(
    problem: &Problem,
    kind: ModelKind,
    run: &Run<f64>,
    rows: &[TrajectoryRow],
    mass: f64,
    inertia: f64,
) -> Summary {
    let last = rows
        .last()
        .copied()
        .expect("a run has at least its initial row");
    let first = rows[0];
    let peak = rows
        .iter()
        .max_by(|a, b| a.a.abs().total_cmp(&b.a.abs()))
        .copied()
        .unwrap_or(last);
    let t_zero_v = first_zero(rows, |r| r.v);
    let amplitude = t_zero_v.map(|t0| {
        let after: Vec<f64> = rows
            .iter()
            .filter(|r| r.t >= t0 - 1e-12)
            .map(|r| r.x)
            .collect();
        let hi = after.iter().copied().fold(f64::MIN, f64::max);
        let lo = after.iter().copied().fold(f64::MAX, f64::min);
        0.5 * (hi - lo)
    });
    let mut notes = Vec::new();
    if problem
        .setup
        .friction
        .is_some_and(|f| f.treatment == Treatment::Paper)
    {
        notes.push("friction treatment 'paper': sign(0) = 0 with fixed steps, as the paper; the first step has no friction and the run chatters and creeps near stiction. Kept only to reproduce the paper.".into());
    }
    if kind == ModelKind::Paper {
        notes.push(format!(
            "paper model: θ is used as the rotation angle and the ½M'q̇² term is left out, so energy is not conserved: kinetic energy at the end {:.4} J against {:.4} J of work by the applied loads and {:.4} J by friction.",
            last.kinetic, last.work_applied, last.work_friction
        ));
    }
    if let crate::simulate::StopReason::Stuck { .. } = run.stop {
        notes.push("stick-slip friction: the shape stayed at rest where static friction held; 'smooth' or 'paper' friction would let it creep.".into());
    }
    Summary {
        name: problem.name.clone(),
        model: kind,
        setup: match problem.setup.rig {
            crate::model::Rig::Platform { .. } => SetupKind::Platform,
            crate::model::Rig::Ground => SetupKind::Ground,
        },
        friction: describe_friction(problem),
        integrator: describe_method(problem.method),
        travel_direction: 1.0,
        stop: run.stop.tag(),
        stop_message: run.stop.describe(),
        stopped: run.stop.clone(),
        t_end: last.t,
        t_rest: run.rest_time,
        theta_end: last.theta,
        x_end: last.x,
        v_end: last.v,
        peak_a: peak.a,
        t_peak_a: peak.t,
        peak_v: rows
            .iter()
            .map(|r| r.v)
            .fold(0.0, |m: f64, v| if v.abs() > m.abs() { v } else { m }),
        x_max: rows.iter().map(|r| r.x).fold(f64::MIN, f64::max),
        t_first_zero_a: first_zero(rows, |r| r.a),
        t_first_zero_v: t_zero_v,
        oscillation_amplitude: amplitude,
        work_applied_j: last.work_applied,
        work_friction_j: last.work_friction,
        kinetic_end_j: last.kinetic,
        potential_change_j: last.potential - first.potential,
        max_energy_balance_j: rows
            .iter()
            .map(|r| r.energy_balance.abs())
            .fold(0.0, f64::max),
        plate_mass_kg: mass,
        plate_inertia_kg_m2: inertia,
        steps: run.steps,
        phases: run.phases,
        notes,
    }
}

/// Linear interpolation of a channel of a run at t (None outside the run).
pub fn sample(rows: &[TrajectoryRow], t: f64, channel: Channel) -> Option<f64> {
    let channel = |r: &TrajectoryRow| r.channel(channel).unwrap_or(0.0);
    let i = rows.partition_point(|r| r.t <= t);
    if i == 0 || i > rows.len() || (i == rows.len() && t > rows[rows.len() - 1].t + 1e-9) {
        return (i == rows.len() && (t - rows[i - 1].t).abs() < 1e-9)
            .then(|| channel(&rows[i - 1]));
    }
    if i == rows.len() {
        return Some(channel(&rows[i - 1]));
    }
    let (a, b) = (&rows[i - 1], &rows[i]);
    let w = (t - a.t) / (b.t - a.t);
    Some(channel(a) + w * (channel(b) - channel(a)))
}

/// The value of `channel` at a sample of a run, on any scalar (dual numbers
/// for the design Jacobian): x, θ and φ from the state, v, a, dθ/dt and
/// d²θ/dt² from the dynamics there (a stuck sample has no acceleration).
pub fn channel_value<D: Scalar>(
    channel: Channel,
    dynamics: &Dynamics<D>,
    shape: &dyn Shape<D>,
    s: &Sample<D>,
) -> D {
    let (theta, rate) = (s.y[0], s.y[1]);
    match channel {
        Channel::X => s.y[2],
        Channel::Theta => theta,
        Channel::Phi => crate::model::contact::contact(shape, theta).phi(),
        Channel::V => Motion::at(dynamics, s).v,
        Channel::Omega => Motion::at(dynamics, s).omega,
        Channel::A => Motion::at(dynamics, s).a,
        Channel::ThetaDdot => {
            let m = Motion::at(dynamics, s);
            theta_ddot(dynamics.model, shape, theta, rate, m.accel, m.omega)
        }
    }
}

/// The rates at a sample, from one evaluation of the dynamics: what
/// [`channel_value`] and the written rows both read (a stuck sample has no
/// acceleration).
struct Motion<D> {
    /// v = (dx/dq)·q̇, m/s.
    v: D,
    /// a = d(dx/dq)/dθ·θ̇·q̇ + (dx/dq)·q̈, m/s².
    a: D,
    /// Eq 22's acceleration (dx/dq)·q̈, m/s².
    a_eq22: D,
    /// dθ/dt, rad/s.
    omega: D,
    /// q̈, rad/s².
    accel: D,
}

impl<D: Scalar> Motion<D> {
    fn at(dynamics: &Dynamics<D>, s: &Sample<D>) -> Self {
        let rate = s.y[1];
        let (f, accel, _) = dynamics.evaluate(D::from(s.t), s.y[0], rate);
        let accel = if s.stuck { D::zero() } else { accel };
        Motion {
            v: f.lever * rate,
            a: f.lever_rate * f.theta_rate * rate + f.lever * accel,
            a_eq22: f.lever * accel,
            omega: f.theta_rate,
            accel,
        }
    }
}

/// d²θ/dt²: −q̈ for the paper model; for the exact model θ̇ = −q̇/κ, so
/// θ̈ = −q̈/κ + q̇ κ' θ̇/κ² with κ' = ψ''.
fn theta_ddot<D: Scalar>(
    model: &dyn Model<D>,
    shape: &dyn Shape<D>,
    theta: D,
    rate: D,
    accel: D,
    theta_rate: D,
) -> D {
    match model.kind() {
        ModelKind::Paper => -accel,
        ModelKind::Exact => {
            let r = shape.radius(theta);
            let kappa = crate::geometry::convexity(&r);
            -accel / kappa + rate * crate::geometry::psi_second(&r) * theta_rate / (kappa * kappa)
        }
    }
}
