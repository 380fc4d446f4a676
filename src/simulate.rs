//! Forward simulation: a model, a friction treatment and an integrator joined
//! into a run, with the stops a rolling shape needs (docs/physics.md §4–5).
//!
//! State: [θ, q̇, x, W_applied, W_friction] — contact angle, rotation rate,
//! output travel, work of the applied loads, work of friction.

use crate::friction::{Friction, Treatment};
use crate::integrate::{integrate, Event, EventDirection, Method, OdeSystem, Stop};
use crate::model::contact::{contact_at, Contact};
use crate::model::{DynamicLoad, Forces, Model};
use crate::scalar::Scalar;
use crate::shape::Shape;

/// Number of state variables with the work integrals.
pub const STATE: usize = 5;
/// Number of state variables of the motion alone (θ, q̇, x): what design needs.
pub const MOTION_STATE: usize = 3;
/// Below this speed (m/s) a stick–slip run counts as at rest.
const REST_SPEED: f64 = 1e-12;
/// Most stick–slip phases in one run (guards against chattering).
const MAX_PHASES: usize = 100_000;

/// The ODE of a model under a friction treatment; `direction` fixes sign(v)
/// during a stick–slip phase.
pub struct Dynamics<'a, D> {
    /// The equations of motion.
    pub model: &'a dyn Model<D>,
    /// Friction, if any, its coefficients on the run's scalar.
    pub friction: Option<Friction<D>>,
    /// sign(v) held during a stick–slip phase (None: the treatment's own).
    pub direction: Option<f64>,
    /// Integrate the work of the loads and of friction too (states 4 and 5).
    pub energy: bool,
}

impl<D: Scalar> Dynamics<'_, D> {
    /// The model's terms, rotation acceleration q̈ and the friction generalised force.
    pub fn evaluate(&self, t: D, theta: D, rate: D) -> (Forces<D>, D, D) {
        let f = self.model.forces(t, theta, rate);
        let (accel, friction) = self.solve(f.drive, f.mass, f.lever, f.normal, f.load, rate);
        (f, accel, friction)
    }

    /// q̈ and the friction generalised force. A load that depends on q̈ (the
    /// dynamic contact load) makes friction A + B q̈, and M q̈ = drive + A + B q̈
    /// is solved for q̈; without one, q̈ = (drive + friction)/M as ever.
    fn solve(
        &self,
        drive: D,
        mass: D,
        lever: D,
        normal: D,
        load: Option<DynamicLoad<D>>,
        rate: D,
    ) -> (D, D) {
        let fixed = self.friction_force(lever, normal, rate);
        let (Some(l), Some(fr)) = (load, self.friction) else {
            return ((drive + fixed) / mass, fixed);
        };
        let v = lever * rate;
        let at_rest = fixed + fr.signed_force(v, self.direction, l.contact, l.rail_arm);
        let per_accel = self.friction_force(lever, l.normal_accel, rate)
            + fr.signed_force(v, self.direction, l.contact_accel, l.rail_arm);
        let accel = (drive + at_rest) / (mass - per_accel);
        (accel, at_rest + per_accel * accel)
    }

    /// The friction generalised force −μ(v)·N·dx/dq at v = (dx/dq)·q̇.
    fn friction_force(&self, lever: D, normal: D, rate: D) -> D {
        match &self.friction {
            Some(fr) if fr.is_active() => {
                fr.generalised_force(lever * rate, self.direction, normal, lever)
            }
            _ => D::zero(),
        }
    }

    /// Rotation acceleration q̈ and the friction generalised force.
    pub fn acceleration(&self, t: D, theta: D, rate: D) -> (D, D) {
        let (_, accel, friction) = self.evaluate(t, theta, rate);
        (accel, friction)
    }
}

impl<D: Scalar> OdeSystem<D> for Dynamics<'_, D> {
    fn dim(&self) -> usize {
        if self.energy {
            STATE
        } else {
            MOTION_STATE
        }
    }

    fn rhs(&self, t: D, y: &[D], dy: &mut [D]) {
        if !self.energy {
            let m = self.model.motion_terms(t, y[0], y[1]);
            dy[0] = m.theta_rate;
            dy[1] = self
                .solve(m.drive, m.mass, m.lever, m.normal, m.load, y[1])
                .0;
            dy[2] = m.lever * y[1];
            return;
        }
        let (f, accel, friction) = self.evaluate(t, y[0], y[1]);
        dy[0] = f.theta_rate;
        dy[1] = accel;
        dy[2] = f.lever * y[1];
        if self.energy {
            dy[3] = f.applied_power;
            dy[4] = friction * y[1];
        }
    }
}

/// Run settings.
#[derive(Debug, Clone, Copy)]
pub struct RunSettings {
    /// s
    pub duration: f64,
    /// Samples per second.
    pub output_rate: f64,
    /// The integrator.
    pub method: Method,
    /// Stop when the output velocity first reverses.
    pub stop_on_reversal: bool,
    /// Whether the loads change with time (a stuck shape may start later).
    pub loads_vary: bool,
}

/// Why a run ended.
#[derive(Debug, Clone, PartialEq)]
pub enum StopReason {
    /// Ran for the whole duration.
    Duration,
    /// Static friction held: the drive never beat μ_s N dx/dq.
    Stuck {
        /// The drive, as a generalised force.
        drive: f64,
        /// The static limit it did not beat.
        limit: f64,
    },
    /// A corner of the radial closing edge reached the ground/platform.
    EdgeCorner {
        /// The contact angle of the edge, rad.
        edge_angle: f64,
    },
    /// The contact reached the end of the defined range.
    RangeEnd {
        /// The contact angle there, rad.
        theta: f64,
    },
    /// The contact entered a region where 1 + ψ' ≤ 0.
    NonConvex {
        /// The contact angle there, rad.
        theta: f64,
    },
    /// The output velocity reversed.
    Reversal,
    /// NaN or inf at time t.
    NonFinite {
        /// When, s.
        t: f64,
    },
    /// The adaptive step size underflowed at t.
    StepTooSmall {
        /// When, s.
        t: f64,
    },
    /// Too many stick–slip phases.
    Chatter,
}

impl StopReason {
    /// A short machine-readable tag.
    pub fn tag(&self) -> &'static str {
        match self {
            StopReason::Duration => "duration",
            StopReason::Stuck { .. } => "stuck",
            StopReason::EdgeCorner { .. } => "edge_corner",
            StopReason::RangeEnd { .. } => "range_end",
            StopReason::NonConvex { .. } => "non_convex",
            StopReason::Reversal => "velocity_reversal",
            StopReason::NonFinite { .. } => "non_finite",
            StopReason::StepTooSmall { .. } => "step_too_small",
            StopReason::Chatter => "chatter",
        }
    }

    /// A sentence for people.
    pub fn describe(&self) -> String {
        match self {
            StopReason::Duration => "ran for the whole duration".into(),
            StopReason::Stuck { drive, limit } => format!("stuck: static friction holds (drive {drive:.4} N·m < limit μ_s·N·R sin ψ = {limit:.4} N·m)"),
            StopReason::EdgeCorner { edge_angle } => format!("the corner of the radial edge at θ = {edge_angle:.4} rad reached the contact line"),
            StopReason::RangeEnd { theta } => format!("the contact reached the end of the shape's range at θ = {theta:.4} rad"),
            StopReason::NonConvex { theta } => format!("the contact entered a non-convex region (1 + ψ' ≤ 0) at θ = {theta:.4} rad; the models are not valid there"),
            StopReason::Reversal => "the output velocity reversed".into(),
            StopReason::NonFinite { t } => format!("a state became NaN or infinite at t = {t:.6} s"),
            StopReason::StepTooSmall { t } => format!("the adaptive step size underflowed at t = {t:.6} s"),
            StopReason::Chatter => format!("more than {MAX_PHASES} stick–slip phases"),
        }
    }
}

impl std::fmt::Display for StopReason {
    /// The sentence for people ([`StopReason::describe`]), as the solver's
    /// stop (`optim::SolveStop`) shows its own.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.describe())
    }
}

/// One sampled state, with the sign friction had there (None: the
/// treatment's own) and whether it was stuck.
#[derive(Debug, Clone)]
pub struct Sample<D> {
    /// Time, s.
    pub t: f64,
    /// The state: θ, the rate q̇, x, and the work integrals.
    pub y: Vec<D>,
    /// sign(v) held there (None: the treatment's own).
    pub direction: Option<f64>,
    /// Whether static friction held there.
    pub stuck: bool,
}

/// The raw result of a run.
#[derive(Debug, Clone)]
pub struct Run<D> {
    /// The samples at the output times.
    pub samples: Vec<Sample<D>>,
    /// The final state.
    pub end: Sample<D>,
    /// Why it ended.
    pub stop: StopReason,
    /// Integrator steps taken.
    pub steps: usize,
    /// Stick–slip phases.
    pub phases: usize,
    /// When a stick–slip run came to rest for good, s.
    pub rest_time: Option<f64>,
}

/// The initial state from θ and dθ/dt at the start.
pub fn initial_state<D: Scalar>(model: &dyn Model<D>, theta: D, omega: D) -> Vec<D> {
    let per_rate = model.theta_rate(theta, D::one());
    vec![theta, omega / per_rate, D::zero(), D::zero(), D::zero()]
}

/// Output times k/rate up to the duration.
pub fn output_times(settings: &RunSettings) -> Vec<f64> {
    let n = (settings.duration * settings.output_rate + 1e-9).floor() as usize;
    let mut times: Vec<f64> = (0..=n).map(|k| k as f64 / settings.output_rate).collect();
    if times.last().is_some_and(|t| settings.duration - t > 1e-9) {
        times.push(settings.duration);
    }
    times
}

struct Events<'a, D> {
    shape: &'a dyn Shape<D>,
}

/// What a simulation event means: the kind an [`Event`] carries back.
#[derive(Debug, Clone, Copy, PartialEq)]
enum EventKind {
    /// The output speed reached zero in a stick–slip phase.
    SlipEnd,
    /// The contact entered a region where 1 + ψ' ≤ 0.
    NonConvex,
    /// The corner of the radial edge at this body angle reached the contact line.
    Corner {
        /// The edge's body angle, rad.
        edge: f64,
    },
    /// The contact reached an end of the shape's range.
    RangeEnd,
    /// The output velocity reversed.
    Reversal,
}

type SimEvent<'a, D> = Event<'a, D, EventKind>;

/// Height above the contact line of the corner at body angle `edge`, from
/// the contact at θ and R(edge): p − R(edge) sin(θ + ψ − edge).
fn corner_height<S: Scalar>(contact: &Contact<S>, theta: S, r_edge: S, edge: f64) -> S {
    contact.support - r_edge * (theta + contact.psi() - edge).sin()
}

impl<'a, D: Scalar> Events<'a, D> {
    /// The contact in real numbers: locating an event needs no derivatives.
    fn at(&self, theta: f64) -> Contact<f64> {
        contact_at(self.shape.radius_real(theta), theta)
    }

    /// The contact on the run's scalar: the located event's derivative parts.
    fn exact_at(&self, theta: D) -> Contact<D> {
        contact_at(self.shape.radius(theta), theta)
    }

    /// The corner at body angle `edge`: an event on real parts and on D.
    fn corner(&'a self, edge: f64) -> SimEvent<'a, D> {
        Event::new(
            EventKind::Corner { edge },
            EventDirection::Falling,
            move |_, y: &[f64]| {
                corner_height(&self.at(y[0]), y[0], self.shape.radius_real(edge).r, edge)
            },
            move |_, y: &[D]| {
                let r_edge = self.shape.radius(D::from(edge)).r;
                corner_height(&self.exact_at(y[0]), y[0], r_edge, edge)
            },
        )
    }

    /// The events that can fire in this run, in the order that breaks ties.
    fn list(
        &'a self,
        slip: Option<f64>,
        model: &'a dyn Model<D>,
        reversal: Option<f64>,
    ) -> Vec<SimEvent<'a, D>> {
        let domain = self.shape.domain();
        let speed = move |y: &[f64]| model.lever(D::from(y[0])).re() * y[1];
        let exact_speed = move |y: &[D]| model.lever(y[0]) * y[1];
        // Falling through zero of s·(output speed): the slip ends or reverses.
        let stops_moving = move |kind: EventKind, s: f64| {
            Event::new(
                kind,
                EventDirection::Falling,
                move |_, y: &[f64]| s * speed(y),
                move |_, y: &[D]| exact_speed(y) * s,
            )
        };
        let mut list = vec![Event::new(
            EventKind::NonConvex,
            EventDirection::Falling,
            move |_, y: &[f64]| self.at(y[0]).kappa,
            move |_, y: &[D]| self.exact_at(y[0]).kappa,
        )];
        if let Some(s) = slip {
            list.push(stops_moving(EventKind::SlipEnd, s));
        }
        if !domain.closed {
            list.push(self.corner(domain.to));
            list.push(self.corner(domain.from));
            list.push(Event::new(
                EventKind::RangeEnd,
                EventDirection::Falling,
                move |_, y: &[f64]| y[0] - domain.from,
                move |_, y: &[D]| y[0] - domain.from,
            ));
            list.push(Event::new(
                EventKind::RangeEnd,
                EventDirection::Falling,
                move |_, y: &[f64]| domain.to - y[0],
                move |_, y: &[D]| -y[0] + domain.to,
            ));
        }
        if let Some(s) = reversal {
            list.push(stops_moving(EventKind::Reversal, s));
        }
        list
    }
}

/// Simulate `model` from `y0` (see [`initial_state`]).
pub fn simulate<D: Scalar>(
    model: &dyn Model<D>,
    shape: &dyn Shape<D>,
    friction: Option<Friction<D>>,
    y0: Vec<D>,
    settings: &RunSettings,
) -> Run<D> {
    simulate_at(
        model,
        shape,
        friction,
        y0,
        settings,
        &output_times(settings),
    )
}

/// One run: the model, the shape, friction, the settings and the output
/// times, and the state carried from one stick–slip phase to the next.
struct Phases<'r, D> {
    model: &'r dyn Model<D>,
    events: Events<'r, D>,
    friction: Option<Friction<D>>,
    stick_slip: bool,
    settings: &'r RunSettings,
    outputs: &'r [f64],
    /// The output speed's sign to watch for a reversal, once moving.
    reversal: Option<f64>,
    /// The derivative parts of the time the next phase starts at (the
    /// event or break-away that ended the last one): zero on real runs.
    shift: D,
}

/// How the next phase starts.
enum Start<D> {
    /// Slipping with this sign of friction (None: the treatment's own).
    Moving(Option<f64>),
    /// Static friction held until the loads broke it free; look again.
    BrokeFree(D),
    /// Static friction holds for the rest of the run.
    Stuck(StopReason),
}

/// Simulations started in this process, on any scalar.
static SIMULATIONS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

/// How many simulations ([`simulate_at`], on any scalar) this process has
/// started: what a test reads to see that no work is done twice.
pub fn simulations_started() -> usize {
    SIMULATIONS.load(std::sync::atomic::Ordering::Relaxed)
}

/// Simulate, sampling at the given increasing times (s): a loop over
/// stick–slip phases (one phase without stick–slip friction), each an
/// integration to the first event.
pub fn simulate_at<D: Scalar>(
    model: &dyn Model<D>,
    shape: &dyn Shape<D>,
    friction: Option<Friction<D>>,
    y0: Vec<D>,
    settings: &RunSettings,
    outputs: &[f64],
) -> Run<D> {
    SIMULATIONS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let mut phases = Phases {
        model,
        events: Events { shape },
        friction,
        stick_slip: friction.is_some_and(|f| f.is_active() && f.treatment == Treatment::StickSlip),
        settings,
        outputs,
        reversal: None,
        shift: D::zero(),
    };
    let mut run = Run {
        samples: Vec::new(),
        end: Sample {
            t: 0.0,
            y: y0,
            direction: None,
            stuck: false,
        },
        stop: StopReason::Duration,
        steps: 0,
        phases: 0,
        rest_time: None,
    };
    loop {
        let direction = match phases.start(&mut run) {
            Start::Moving(direction) => direction,
            Start::BrokeFree(shift) => {
                phases.shift = shift;
                continue;
            }
            Start::Stuck(stuck) => {
                run.stop = stuck;
                hold(&mut run, outputs, settings.duration);
                return run;
            }
        };
        if let Some(stop) = phases.integrate(&mut run, direction) {
            run.stop = stop;
            return run;
        }
    }
}

impl<D: Scalar> Phases<'_, D> {
    /// How the next phase starts from the run's end state: the sign friction
    /// takes, or stuck (waiting for time-varying loads to break it free).
    fn start(&mut self, run: &mut Run<D>) -> Start<D> {
        let y = &run.end.y;
        let speed = self.model.lever(y[0]).re() * y[1].re();
        if self.settings.stop_on_reversal && self.reversal.is_none() && speed.abs() > REST_SPEED {
            self.reversal = Some(speed.signum());
        }
        let Some(friction) = self.friction.filter(|_| self.stick_slip) else {
            return Start::Moving(None);
        };
        match start_direction(self.model, friction, run.end.t, y, speed) {
            Ok(d) => Start::Moving(Some(d)),
            Err(stuck) if !self.settings.loads_vary => Start::Stuck(stuck),
            Err(stuck) => {
                let (outputs, duration) = (self.outputs, self.settings.duration);
                match wait_while_stuck(self.model, friction, run, outputs, duration) {
                    Some(shift) => Start::BrokeFree(shift),
                    None => Start::Stuck(stuck),
                }
            }
        }
    }

    /// Integrate one phase from the run's end state to its first event,
    /// appending its samples; the run's stop, or None when a stick–slip
    /// phase ended and the next one follows.
    fn integrate(&mut self, run: &mut Run<D>, direction: Option<f64>) -> Option<StopReason> {
        let (t, mut y) = (run.end.t, run.end.y.clone());
        let speed = self.model.lever(y[0]).re() * y[1].re();
        if self.stick_slip && speed.abs() <= REST_SPEED {
            y[1] = D::zero();
        }
        let system = Dynamics {
            model: self.model,
            friction: self.friction,
            direction,
            energy: y.len() >= STATE,
        };
        start_at_shifted_time(&system, t, &mut y, self.shift);
        let slip = if self.stick_slip { direction } else { None };
        let list = self.events.list(slip, self.model, self.reversal);
        let settings = self.settings;
        let out = integrate(
            &system,
            settings.method,
            t,
            y,
            settings.duration,
            self.outputs,
            &list,
        );
        run.steps += out.steps;
        run.phases += 1;
        self.shift = out.t_shift;
        for (ts, ys) in out.samples {
            if run.samples.last().is_none_or(|s| ts > s.t + 1e-12) {
                run.samples.push(Sample {
                    t: ts,
                    y: ys,
                    direction,
                    stuck: false,
                });
            }
        }
        run.end = Sample {
            t: out.t,
            y: out.y,
            direction,
            stuck: false,
        };
        let theta = run.end.y[0].re();
        Some(match out.stop {
            Stop::End => StopReason::Duration,
            Stop::Event(EventKind::SlipEnd) if run.phases < MAX_PHASES => return None,
            Stop::Event(EventKind::SlipEnd) => StopReason::Chatter,
            Stop::Event(EventKind::NonConvex) => StopReason::NonConvex { theta },
            Stop::Event(EventKind::Corner { edge }) => StopReason::EdgeCorner { edge_angle: edge },
            Stop::Event(EventKind::RangeEnd) => StopReason::RangeEnd { theta },
            Stop::Event(EventKind::Reversal) => StopReason::Reversal,
            Stop::NonFinite(t) => StopReason::NonFinite { t },
            Stop::StepTooSmall(t) => StopReason::StepTooSmall { t },
        })
    }
}

/// Start a phase at the real time t whose true start t + `shift` moves with
/// the parameters (`shift` has no real part): the phase's solution at t is
/// y − f(t, y)·shift to first order, so the jump of the state's
/// sensitivities at a switch, (f⁻ − f⁺)·dt*/dp, follows from the old
/// phase's state at t* (which carries f⁻·dt*/dp) and the new phase's f⁺.
fn start_at_shifted_time<D: Scalar>(system: &Dynamics<'_, D>, t: f64, y: &mut [D], shift: D) {
    if D::NDERIV == 0 {
        return;
    }
    let mut f = vec![D::zero(); y.len()];
    system.rhs(D::from(t), y, &mut f);
    for (yi, fi) in y.iter_mut().zip(&f) {
        *yi -= *fi * shift;
    }
}

/// From the state, the sign friction opposes in the next slip phase; Err if
/// at rest and static friction holds.
fn start_direction<D: Scalar>(
    model: &dyn Model<D>,
    friction: Friction<D>,
    t: f64,
    y: &[D],
    speed: f64,
) -> Result<f64, StopReason> {
    if speed.abs() > REST_SPEED {
        return Ok(speed.signum());
    }
    let (drive, limit) = stiction(model, friction, t, y[0]);
    let (drive, limit) = (drive.re(), limit.re());
    if drive.abs() > limit {
        Ok(drive.signum())
    } else {
        Err(StopReason::Stuck {
            drive: drive.abs(),
            limit,
        })
    }
}

/// Drive at rest and the static-friction limit N(μ_s|dx/dq| + e).
fn stiction<D: Scalar>(model: &dyn Model<D>, friction: Friction<D>, t: f64, theta: D) -> (D, D) {
    let f = model.forces(D::from(t), theta, D::zero());
    let limit = friction.static_limit(f.normal, f.lever);
    // The rail's share at rest: μ_r N_c |dy_O/dq| (the dynamic part of the
    // loads is not in the break-away test: it starts from q̈ = 0).
    match f.load {
        Some(l) => (f.drive, limit + l.contact.abs() * l.rail_arm),
        None => (f.drive, limit),
    }
}

/// Hold the state while stuck under time-varying loads, until the drive
/// beats static friction (the derivative parts of that time, see
/// [`break_away_shift`]) or the run ends (None).
fn wait_while_stuck<D: Scalar>(
    model: &dyn Model<D>,
    friction: Friction<D>,
    run: &mut Run<D>,
    outputs: &[f64],
    duration: f64,
) -> Option<D> {
    let dt = 1e-3;
    let theta = run.end.y[0];
    let exact_breaks = |t: f64| {
        let (d, l) = stiction(model, friction, t, theta);
        d.abs() - l
    };
    let breaks = |t: f64| exact_breaks(t).re();
    let mut t = run.end.t;
    while t < duration {
        let t1 = (t + dt).min(duration);
        if breaks(t1) > 0.0 {
            let (mut a, mut b) = (t, t1);
            while b - a > 1e-12 {
                let m = 0.5 * (a + b);
                if breaks(m) > 0.0 {
                    b = m;
                } else {
                    a = m;
                }
            }
            push_held(run, outputs, b);
            run.end.t = b;
            run.end.y[1] = D::zero();
            return Some(break_away_shift(&exact_breaks, b));
        }
        t = t1;
    }
    None
}

/// The derivative parts of the break-away time b, where |drive| − limit
/// crosses zero: one Newton step on duals at the located root, −(∂B/∂p)/(dB/dt),
/// the slope by a fourth-order central difference on real parts.
fn break_away_shift<D: Scalar>(breaks: &dyn Fn(f64) -> D, b: f64) -> D {
    if D::NDERIV == 0 {
        return D::zero();
    }
    let value = breaks(b);
    let eta = 1e-6;
    let g = |t: f64| breaks(t).re();
    let slope =
        (g(b - 2.0 * eta) - 8.0 * g(b - eta) + 8.0 * g(b + eta) - g(b + 2.0 * eta)) / (12.0 * eta);
    if !(slope.is_finite() && slope != 0.0) {
        return D::zero();
    }
    -(value - D::from(value.re())) / slope
}

/// Fill outputs up to `until` with the current (resting) state.
fn push_held<D: Scalar>(run: &mut Run<D>, outputs: &[f64], until: f64) {
    let y = run.end.y.clone();
    for &ts in outputs
        .iter()
        .filter(|ts| **ts >= run.end.t - 1e-12 && **ts <= until + 1e-12)
    {
        if run.samples.last().is_none_or(|s| ts > s.t + 1e-12) {
            run.samples.push(Sample {
                t: ts,
                y: y.clone(),
                direction: None,
                stuck: true,
            });
        }
    }
}

fn hold<D: Scalar>(run: &mut Run<D>, outputs: &[f64], duration: f64) {
    run.rest_time = Some(run.end.t);
    push_held(run, outputs, duration);
    if let Some(last) = run.samples.last() {
        run.end.t = last.t.max(run.end.t);
    }
    run.end.stuck = true;
}
