//! A start from the kinetic-shape equation: estimate the horizontal force the
//! target motion needs, map it from time to contact angle along the target
//! path, and integrate R'/R = Fr/Fv (eq 2) from the start shape's radius at
//! the release angle.
//!
//! The force is eq 23's Fr ≈ m ẍ + F_f for the platform rig (m = m_plat), or
//! the carried and plate mass on the ground; θ(t) follows from dθ = −dx/p(θ)
//! with p the start shape's support distance.

use super::problem::{DesignProblem, TargetKind};
use crate::geometry::support_distance;
use crate::model::{Moves, Rig};
use crate::shape::Shape;
use crate::spec::design::Channel;

/// Warm-start parameters, or None without an x target to work from.
pub fn warm_start(design: &DesignProblem, p0: &[f64]) -> Option<Vec<f64>> {
    let (times, xs) = design.targets.iter().find_map(|t| match &t.kind {
        TargetKind::Series {
            channel: Channel::X,
            times,
            values,
        } if times.len() >= 5 => Some((times.clone(), values.clone())),
        _ => None,
    })?;
    let setup = &design.scenarios.first()?.setup;
    let start = design.shape(p0);
    let plate = design.plate_properties(&start);
    let mass = match setup.rig {
        Rig::Platform { platform_mass, .. } => platform_mass,
        Rig::Ground => {
            setup.carried(Moves::Horizontal).0 + setup.carried(Moves::Both).0 + plate.mass
        }
    };
    // Prepend the release (t = 0, x = 0) so the path starts at θ₀.
    let (mut t, mut x) = (vec![0.0], vec![0.0]);
    for (ti, xi) in times.iter().zip(&xs) {
        if *ti > 1e-12 {
            t.push(*ti);
            x.push(*xi);
        }
    }
    let n = t.len();
    let derivative = |y: &[f64], i: usize| {
        let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
        (y[b] - y[a]) / (t[b] - t[a])
    };
    let v: Vec<f64> = (0..n).map(|i| derivative(&x, i)).collect();
    let a: Vec<f64> = (0..n).map(|i| derivative(&v, i)).collect();
    let mut theta = vec![design.release(p0)];
    for i in 1..n {
        let p = support_distance(&Shape::<f64>::radius(&start, theta[i - 1]));
        theta.push(theta[i - 1] - (x[i] - x[i - 1]) / p);
    }
    let mut log_r = vec![Shape::<f64>::radius(&start, theta[0]).r.ln()];
    for i in 1..n {
        // Midpoint values: the load may vanish at the ends of a stance.
        let (tm, thm) = (0.5 * (t[i - 1] + t[i]), 0.5 * (theta[i - 1] + theta[i]));
        let (vm, am) = (0.5 * (v[i - 1] + v[i]), 0.5 * (a[i - 1] + a[i]));
        let fv: f64 = setup.fv.eval(thm, tm);
        let friction = setup
            .friction
            .map_or(0.0, |f| f.mu(vm, None) * f.normal_force.unwrap_or(fv));
        let ratio = if fv.abs() > 1e-9 {
            (mass * am + friction) / fv
        } else {
            0.0
        };
        log_r.push(log_r[i - 1] + ratio * (theta[i] - theta[i - 1]));
    }
    let domain = Shape::<f64>::domain(&start);
    let (lo, hi) = theta
        .iter()
        .fold((f64::MAX, f64::MIN), |(l, h), v| (l.min(*v), h.max(*v)));
    let mut p = p0.to_vec();
    for (j, knot) in design.basis.knots().iter().enumerate() {
        let turns = if domain.closed {
            [-1.0, 0.0, 1.0]
        } else {
            [0.0, 0.0, 0.0]
        };
        for k in turns {
            let angle = knot + k * std::f64::consts::TAU;
            if angle >= lo && angle <= hi {
                p[j] = interpolate(&theta, &log_r, angle);
            }
        }
    }
    p.iter().all(|v| v.is_finite()).then_some(p)
}

/// Linear interpolation along a monotone (increasing or decreasing) path.
fn interpolate(xs: &[f64], ys: &[f64], at: f64) -> f64 {
    for i in 1..xs.len() {
        let (a, b) = (xs[i - 1], xs[i]);
        if (at - a) * (at - b) <= 0.0 && a != b {
            return ys[i - 1] + (ys[i] - ys[i - 1]) * (at - a) / (b - a);
        }
    }
    ys[ys.len() - 1]
}
