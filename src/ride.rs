//! The kinetic board end to end (paper Section 5): two wheels engaged one
//! after the other under measured loads, the board coasting on its rollers
//! between engagements.
//!
//! A wheel engages when its measured load rises above a threshold while the
//! board rolls; it then rolls (ground setup, board + user carried
//! horizontally, eq 30) from its start angle at the board's speed until its
//! radial edge meets the ground (the rollers take over) or its load falls
//! below the threshold, and its spring resets it. Between engagements the
//! board coasts: (m_board + m_user) v̇ = −μ(v)·N with N the board's and
//! user's weight, with the same friction law (eq 20) and its own
//! coefficients (rollers and casters roll far more freely than the paper's
//! engaged-wheel friction, which would stop the board in a quarter second).

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{field_error, Error, Result};
use crate::friction::{Friction, FrictionSpec};
use crate::integrate::{rk4_into, Rk4Work};
use crate::load::{read_two_columns, Load};
use crate::model::{CarriedMass, ModelKind, Moves, Rig, Setup, GRAVITY};
use crate::plate::{Plate, PlateSpec};
use crate::problem::Problem;
use crate::shape::{load_shape, AnyShape, ShapeSpec};
use crate::trajectory::run_problem;
use crate::trajectory::TrajectoryRow;

/// One wheel of the board.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WheelSpec {
    /// The wheel's name.
    pub name: String,
    /// Its shape.
    pub shape: ShapeSpec,
    /// The plate it is cut from.
    pub plate: PlateSpec,
    /// Column of the loads CSV pressing on this wheel, N.
    pub load_column: String,
    /// Contact angle the spring resets it to, rad.
    pub start_theta: f64,
}

/// The `ride` problem file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RideSpec {
    /// The ride's name.
    pub name: String,
    /// kg
    pub board_mass: f64,
    /// kg
    pub user_mass: f64,
    /// Friction resisting the board while a wheel drives it.
    pub friction: FrictionSpec,
    /// Rolling resistance while coasting on the rollers (default: `friction`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub coast_friction: Option<FrictionSpec>,
    /// CSV of the loads, relative to the file.
    pub loads: String,
    /// The loads CSV's column of times, s (default `t`).
    #[serde(default = "default_time")]
    pub time_column: String,
    /// The wheels, engaged in turn.
    pub wheels: Vec<WheelSpec>,
    /// A wheel engages above this load, N.
    pub engage_above: f64,
    /// Board speed at t = 0, m/s.
    pub initial_speed: f64,
    /// s
    pub duration: f64,
    /// The equations of motion (default `paper`).
    #[serde(default = "default_model")]
    pub model: ModelKind,
}

fn default_time() -> String {
    "t".into()
}

fn default_model() -> ModelKind {
    ModelKind::Paper
}

/// A validated wheel with its measured load.
pub struct Wheel {
    name: String,
    shape: AnyShape,
    plate: Plate,
    t: Vec<f64>,
    load: Vec<f64>,
    start_theta: f64,
}

impl Wheel {
    fn load_at(&self, t: f64) -> f64 {
        Load::Series {
            t: self.t.clone(),
            f: self.load.clone(),
        }
        .eval(0.0, t)
    }
}

/// One sample of the ride.
#[derive(Debug, Clone, Serialize)]
pub struct RideRow {
    /// Time, s.
    pub t: f64,
    /// Board travel, m.
    pub x: f64,
    /// Board speed, m/s.
    pub v: f64,
    /// Board acceleration, m/s².
    pub a: f64,
    /// The engaged wheel, or "coast".
    pub phase: String,
}

/// What a ride reports.
#[derive(Debug, Clone, Serialize)]
pub struct RideSummary {
    /// The ride's name.
    pub name: String,
    /// The equations of motion.
    pub model: ModelKind,
    /// Distance travelled, m.
    pub distance_m: f64,
    /// Mean speed, m/s.
    pub mean_speed_m_s: f64,
    /// Each wheel engagement, in time order.
    pub engagements: Vec<Engagement>,
}

/// One wheel engagement.
#[derive(Debug, Clone, Serialize)]
pub struct Engagement {
    /// The wheel engaged.
    pub wheel: String,
    /// When it engaged, s.
    pub t_start: f64,
    /// When it let go, s.
    pub t_end: f64,
    /// Why its run ended.
    pub stop: String,
    /// Largest board acceleration while engaged, m/s².
    pub peak_a: f64,
    /// Speed gained while engaged, m/s.
    pub speed_gain: f64,
}

/// Fastest initial speed accepted, m/s.
pub const MAX_SPEED: f64 = 100.0;

/// Read and validate a ride file.
pub fn read_ride(path: &Path) -> Result<(RideSpec, Vec<Wheel>)> {
    let origin = path.display().to_string();
    let spec: RideSpec = crate::io::read_json(path)?;
    let base = path.parent().unwrap_or(Path::new("."));
    // The same caps as a problem file: masses, a run of at most an hour.
    for (v, name, unit, max) in [
        (
            spec.board_mass,
            "board_mass",
            "kg",
            crate::model::setup::MAX_MASS,
        ),
        (
            spec.user_mass,
            "user_mass",
            "kg",
            crate::model::setup::MAX_MASS,
        ),
        (spec.duration, "duration", "s", crate::problem::MAX_DURATION),
        (
            spec.engage_above,
            "engage_above",
            "N",
            crate::problem::MAX_FORCE,
        ),
    ] {
        crate::error::positive_at_most(v, name, unit, max).map_err(|e| e.within(&origin, ""))?;
    }
    if !(spec.initial_speed.is_finite() && (0.0..=MAX_SPEED).contains(&spec.initial_speed)) {
        return Err(Error::input(
            &origin,
            "initial_speed",
            format!(
                "expected a speed 0 – {MAX_SPEED} m/s, got {}",
                crate::error::short_number(spec.initial_speed)
            ),
        ));
    }
    spec.friction
        .build()
        .map_err(|e| e.within(&origin, "friction"))?;
    if let Some(c) = &spec.coast_friction {
        c.build().map_err(|e| e.within(&origin, "coast_friction"))?;
    }
    let mut wheels = Vec::new();
    for (i, w) in spec.wheels.iter().enumerate() {
        let field = format!("wheels[{i}]");
        let shape = load_shape(&w.shape, base, &origin, &format!("{field}.shape"))?;
        let plate = w
            .plate
            .build()
            .map_err(|e| e.within(&origin, &format!("{field}.plate")))?;
        let (t, load) =
            read_two_columns(&base.join(&spec.loads), &spec.time_column, &w.load_column)?;
        wheels.push(Wheel {
            name: w.name.clone(),
            shape,
            plate,
            t,
            load,
            start_theta: w.start_theta,
        });
    }
    if wheels.is_empty() {
        return Err(Error::input(
            &origin,
            "wheels",
            "expected at least one wheel",
        ));
    }
    check_wheels(&wheels).map_err(|e| e.within(&origin, ""))?;
    Ok((spec, wheels))
}

/// Coasting on the rollers: (m_board + m_user) v̇ = −μ(v)·N while v > 0.
struct Coast<'a> {
    friction: &'a Friction,
    normal: f64,
    mass: f64,
}

impl crate::integrate::OdeSystem<f64> for Coast<'_> {
    fn dim(&self) -> usize {
        1
    }

    fn rhs(&self, _t: f64, y: &[f64], dy: &mut [f64]) {
        dy[0] = if y[0] > 0.0 {
            -self.friction.mu(y[0], Some(1.0)) * self.normal / self.mass
        } else {
            0.0
        };
    }
}

/// One coasting step of the shared RK4 stepper: the new speed (never below
/// 0: friction stops the board, it does not push it back) and v̇ at the start.
fn coast(v: f64, dt: f64, friction: &Friction, mass: f64, work: &mut Rk4Work<f64>) -> (f64, f64) {
    use crate::integrate::OdeSystem;
    let sys = Coast {
        friction,
        normal: mass * GRAVITY,
        mass,
    };
    let mut f0 = [0.0];
    sys.rhs(0.0, &[v], &mut f0);
    rk4_into(&sys, 0.0, &[v], &f0, dt, work);
    (work.y1[0].max(0.0), f0[0])
}

fn engage(
    spec: &RideSpec,
    wheel: &Wheel,
    t0: f64,
    v0: f64,
    until: f64,
) -> Result<Vec<TrajectoryRow>> {
    let shift: Vec<f64> = wheel.t.iter().map(|t| t - t0).collect();
    let setup = Setup {
        rig: Rig::Ground,
        fv: Load::Series {
            t: shift,
            f: wheel.load.clone(),
        },
        fh: None,
        body_angle: None,
        carried: vec![CarriedMass {
            mass: spec.board_mass + spec.user_mass,
            moves: Moves::Horizontal,
            weight_on_shape: false,
            name: Some(crate::model::setup::AXLE_MASS.into()),
        }],
        friction: Some(spec.friction.build()?),
    };
    let r = crate::shape::Shape::<f64>::radius(&wheel.shape, wheel.start_theta);
    let lever = crate::geometry::support_distance(&r);
    // v = lever·q̇; θ̇ = −q̇ (paper) or −q̇/κ (exact).
    let per_rate = if spec.model == ModelKind::Exact {
        crate::geometry::convexity(&r)
    } else {
        1.0
    };
    let omega0 = -v0 / (lever * per_rate);
    let duration = (until - t0).max(1e-3);
    let problem = Problem {
        name: wheel.name.clone(),
        shape: wheel.shape.clone(),
        plate: wheel.plate,
        setup,
        model: spec.model,
        options: Default::default(),
        theta0: wheel.start_theta,
        omega0,
        duration,
        output_rate: 100.0,
        method: crate::integrate::Method::Dopri {
            rtol: 1e-9,
            atol: 1e-12,
            max_step: 0.005,
        },
        stop_on_reversal: false,
        base: std::path::PathBuf::from("."),
        origin: format!("wheel {}", wheel.name),
        quadrature: Default::default(),
        uncertainty: None,
    };
    Ok(run_problem(&problem, None)?.rows)
}

/// Simulate the ride.
pub fn ride(spec: &RideSpec, wheels: &[Wheel]) -> Result<(Vec<RideRow>, RideSummary)> {
    let friction = spec
        .coast_friction
        .as_ref()
        .unwrap_or(&spec.friction)
        .build()?;
    let mass = spec.board_mass + spec.user_mass;
    let dt = 0.01;
    let mut coast_work = Rk4Work::default();
    let (mut t, mut x, mut v) = (0.0, 0.0, spec.initial_speed);
    let mut rows = vec![RideRow {
        t,
        x,
        v,
        a: 0.0,
        phase: "coast".into(),
    }];
    let mut engagements = Vec::new();
    // A wheel may engage again only after its load has fallen below the threshold.
    let mut armed: Vec<bool> = wheels
        .iter()
        .map(|w| w.load_at(0.0) <= spec.engage_above)
        .collect();
    while t < spec.duration - 1e-9 {
        let ready = (0..wheels.len())
            .filter(|&i| armed[i] && wheels[i].load_at(t) > spec.engage_above)
            .max_by(|a, b| wheels[*a].load_at(t).total_cmp(&wheels[*b].load_at(t)));
        if let (Some(i), true) = (ready, v > 1e-4) {
            let w = &wheels[i];
            let mut until = t;
            while until < spec.duration && w.load_at(until) > spec.engage_above {
                until += dt;
            }
            let phase = engage(spec, w, t, v, until.min(spec.duration))?;
            let (x0, v_start, t_start) = (x, v, t);
            let mut peak: f64 = 0.0;
            for r in phase.iter().skip(1) {
                peak = peak.max(r.a.abs());
                rows.push(RideRow {
                    t: t_start + r.t,
                    x: x0 + r.x,
                    v: r.v,
                    a: r.a,
                    phase: w.name.clone(),
                });
            }
            if let Some(last) = phase.last() {
                t = t_start + last.t.max(dt);
                x = x0 + last.x;
                v = last.v.max(0.0);
            }
            armed[i] = false;
            engagements.push(Engagement {
                wheel: w.name.clone(),
                t_start,
                t_end: t,
                stop: "rollers or unloaded".into(),
                peak_a: peak,
                speed_gain: v - v_start,
            });
            continue;
        }
        let (v1, a) = coast(v, dt, &friction, mass, &mut coast_work);
        x += 0.5 * (v + v1) * dt;
        v = v1;
        t += dt;
        for (k, w) in wheels.iter().enumerate() {
            if w.load_at(t) <= spec.engage_above {
                armed[k] = true;
            }
        }
        rows.push(RideRow {
            t,
            x,
            v,
            a,
            phase: "coast".into(),
        });
    }
    if rows
        .iter()
        .any(|r| !(r.x.is_finite() && r.v.is_finite() && r.a.is_finite()))
    {
        return Err(Error::Numerical("non-finite state in the ride".into()));
    }
    let distance = rows.last().map_or(0.0, |r| r.x);
    let summary = RideSummary {
        name: spec.name.clone(),
        model: spec.model,
        distance_m: distance,
        mean_speed_m_s: distance / t.max(1e-9),
        engagements,
    };
    Ok((rows, summary))
}

/// Refuse a wheel whose start angle is off its shape.
pub fn check_wheels(wheels: &[Wheel]) -> Result<()> {
    for w in wheels {
        let d = crate::shape::Shape::<f64>::domain(&w.shape);
        if !d.contains(w.start_theta) {
            return Err(field_error(
                format!("wheels.{}.start_theta", w.name),
                format!("expected an angle on [{}, {}] rad", d.from, d.to),
            ));
        }
    }
    Ok(())
}
