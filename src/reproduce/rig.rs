//! The rig as built: what the shapes' geometry and release alone fix, with
//! no friction law at all (docs/physics.md §5–6).
//!
//! Without slip the platform moves p = R sin ψ per radian of body rotation,
//! and the body turns κ = 1 + ψ' per radian of contact angle, so the travel
//! between two contact angles is X = ∫ p κ dθ (equal to the arc rolled less
//! the change in the contact's offset R cos ψ). A shape scaled by s on R has
//! the same ψ, κ and corner angles, so its travel is s·X: an end point fixes
//! s·X(θ₀), never s and θ₀ apart.

use crate::model::contact::contact;
use crate::model::ModelKind;
use crate::problem::Problem;
use crate::shape::Shape;

/// Panels of the Simpson rule for a travel integral (even).
const PANELS: usize = 4000;
/// Step of the scans for a corner or an equilibrium, rad.
const SCAN_STEP: f64 = 1e-3;
/// Bisection steps after a scan brackets a root.
const BISECTIONS: usize = 60;

/// No-slip platform travel between contact angles `from` and `to`, m:
/// |∫ p κ dθ| (Simpson's rule, 4000 panels).
pub fn no_slip_travel(shape: &dyn Shape<f64>, from: f64, to: f64) -> f64 {
    let f = |theta: f64| {
        let c = contact(shape, theta);
        c.support * c.kappa
    };
    let h = (to - from) / PANELS as f64;
    let inner: f64 = (1..PANELS)
        .map(|k| f(from + h * k as f64) * if k % 2 == 1 { 4.0 } else { 2.0 })
        .sum();
    ((f(from) + f(to) + inner) * h / 3.0).abs()
}

/// Height above the contact line of the corner at body angle `edge` when
/// the contact is at θ: p − R(edge) sin(θ + ψ − edge), m (negative: the
/// corner would be below the platform).
pub fn corner_height(shape: &dyn Shape<f64>, theta: f64, edge: f64) -> f64 {
    let c = contact(shape, theta);
    c.support - shape.radius(edge).r * (theta + c.psi() - edge).sin()
}

/// First root of `g` scanning from `start` in steps of `step` (signed), up
/// to `span` rad, refined by bisection.
fn first_root(g: &dyn Fn(f64) -> f64, start: f64, step: f64, span: f64) -> Option<f64> {
    let (mut a, mut ga) = (start, g(start));
    let steps = (span / step.abs()).ceil() as usize;
    for _ in 0..steps {
        let b = a + step;
        let gb = g(b);
        if ga == 0.0 {
            return Some(a);
        }
        if ga * gb < 0.0 {
            let (mut lo, mut hi) = (a, b);
            for _ in 0..BISECTIONS {
                let mid = 0.5 * (lo + hi);
                if g(mid) * ga > 0.0 {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            return Some(0.5 * (lo + hi));
        }
        (a, ga) = (b, gb);
    }
    None
}

/// The contact angle at which an open shape, rolling from `theta0` toward
/// smaller θ, first puts a corner of its radial edge on the line (either
/// corner, the edge's ends at θ_f and θ_i).
pub fn corner_contact(shape: &dyn Shape<f64>, theta0: f64) -> Option<f64> {
    let d = shape.domain();
    let lowest =
        |theta: f64| corner_height(shape, theta, d.to).min(corner_height(shape, theta, d.from));
    // Released on the corner itself (θ₀ = θ_f), the corner lifts as it rolls.
    let start = if lowest(theta0).abs() < 1e-9 {
        theta0 - 0.5 * SCAN_STEP
    } else {
        theta0
    };
    first_root(&lowest, start, -SCAN_STEP, start - d.from)
}

/// Static drive of the exact model at contact angle θ, at rest (N·m per rad
/// of rotation): positive rolls toward smaller θ.
pub fn static_drive(problem: &Problem, theta: f64) -> f64 {
    let (model, _) = problem.model_for(&problem.shape, ModelKind::Exact);
    model.forces(0.0, theta, 0.0).drive
}

/// The equilibrium the exact model rolls toward from rest at `theta0`: the
/// first zero of the static drive in the direction it pushes.
pub fn equilibrium(problem: &Problem, theta0: f64) -> Option<f64> {
    let (model, _) = problem.model_for(&problem.shape, ModelKind::Exact);
    let drive = |theta: f64| model.forces(0.0, theta, 0.0).drive;
    let step = -SCAN_STEP * drive(theta0).signum();
    first_root(&drive, theta0, step, std::f64::consts::TAU)
}

/// The release angle θ₀ in (`lo`, `hi`) whose no-slip travel to `target`
/// (a contact angle) is `travel` m, if one is bracketed (bisection).
pub fn release_for_travel(
    shape: &dyn Shape<f64>,
    target: f64,
    travel: f64,
    (lo, hi): (f64, f64),
) -> Option<f64> {
    let g = |theta0: f64| no_slip_travel(shape, theta0, target) - travel;
    let (mut a, mut b) = (lo, hi);
    let ga = g(a);
    if ga * g(b) > 0.0 {
        return None;
    }
    for _ in 0..BISECTIONS {
        let mid = 0.5 * (a + b);
        if g(mid) * ga > 0.0 {
            a = mid;
        } else {
            b = mid;
        }
    }
    Some(0.5 * (a + b))
}

/// Local extrema of a sampled curve (t, x): (t, x) where the slope changes
/// sign, skipping flats.
pub fn turning_points(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    let mut last_slope = 0.0;
    for w in points.windows(2) {
        let slope = (w[1].1 - w[0].1).signum();
        if slope != 0.0 {
            if last_slope != 0.0 && slope != last_slope {
                out.push(w[0]);
            }
            last_slope = slope;
        }
    }
    out
}

/// KS1's geometry read against its measured end point.
#[derive(Debug, Clone)]
pub struct Ks1Geometry {
    /// Release angles tried, rad, each with the contact angle at the corner
    /// and the no-slip travel there, m.
    pub travel: Vec<(f64, f64, f64)>,
    /// Measured end point, m (the mean curve's last sample).
    pub measured_end: f64,
    /// d(travel)/dθ₀ at the shipped release, m per rad.
    pub travel_per_rad: f64,
    /// Height of the corner above the platform with the contact at π/4
    /// (the text's "rolled to π/4"), m.
    pub corner_at_quarter_pi: f64,
}

impl Ks1Geometry {
    /// The scale on R each release needs for the measured end point.
    pub fn scale_for(&self, travel: f64) -> f64 {
        self.measured_end / travel
    }
}

/// KS1: travel to the corner from each release in `releases`.
pub fn ks1_geometry(problem: &Problem, releases: &[f64], measured_end: f64) -> Ks1Geometry {
    let shape: &dyn Shape<f64> = &problem.shape;
    let travel: Vec<(f64, f64, f64)> = releases
        .iter()
        .filter_map(|&t0| {
            let c = corner_contact(shape, t0)?;
            Some((t0, c, no_slip_travel(shape, t0, c)))
        })
        .collect();
    let h = 0.01;
    let at = |t0: f64| corner_contact(shape, t0).map_or(f64::NAN, |c| no_slip_travel(shape, t0, c));
    let travel_per_rad = (at(problem.theta0 + h) - at(problem.theta0 - h)) / (2.0 * h);
    let d = shape.domain();
    let quarter = std::f64::consts::FRAC_PI_4;
    Ks1Geometry {
        travel,
        measured_end,
        travel_per_rad,
        corner_at_quarter_pi: corner_height(shape, quarter, d.to)
            .min(corner_height(shape, quarter, d.from)),
    }
}

/// KS2's release read against its measured turning points.
#[derive(Debug, Clone)]
pub struct Ks2Geometry {
    /// The shipped release, rad.
    pub theta0: f64,
    /// The exact model's equilibrium contact angle, rad.
    pub equilibrium: f64,
    /// No-slip travel from the release to the equilibrium, m.
    pub travel_to_equilibrium: f64,
    /// The measured curve's turning points (t, x), x relative to the figure's origin.
    pub turning_points: Vec<(f64, f64)>,
    /// The measured mean at t = 0, m, and its speed there, m/s.
    pub start: (f64, f64),
    /// Midpoint of the first two turning points, m: the equilibrium the
    /// measured swing centres on (Coulomb friction shifts it by its band).
    pub measured_equilibrium: f64,
    /// The release that puts the equilibrium at the measured midpoint, rad.
    pub release_for_measured: Option<f64>,
}

/// KS2: where release at the shipped θ₀ reaches, against the measured swing.
pub fn ks2_geometry(
    problem: &Problem,
    measured: &[(f64, f64)],
    measured_v: &[(f64, f64)],
) -> Option<Ks2Geometry> {
    let shape: &dyn Shape<f64> = &problem.shape;
    let theta0 = problem.theta0;
    let equilibrium = equilibrium(problem, theta0)?;
    let turning = turning_points(measured);
    let measured_equilibrium = match turning.as_slice() {
        [a, b, ..] => 0.5 * (a.1 + b.1),
        _ => f64::NAN,
    };
    let bracket = if equilibrium > theta0 {
        (equilibrium - std::f64::consts::PI, equilibrium)
    } else {
        (equilibrium, equilibrium + std::f64::consts::PI)
    };
    Some(Ks2Geometry {
        theta0,
        equilibrium,
        travel_to_equilibrium: no_slip_travel(shape, theta0, equilibrium),
        start: (
            measured.first().map_or(f64::NAN, |p| p.1),
            measured_v.first().map_or(f64::NAN, |p| p.1),
        ),
        turning_points: turning,
        measured_equilibrium,
        release_for_measured: release_for_travel(shape, equilibrium, measured_equilibrium, bracket),
    })
}
