//! Inverse dynamics: the resistance a measured curve implies, through the
//! exact model, for one shape under one geometry hypothesis (scale s on R,
//! release θ₀, the figure's x = 0 at the release).
//!
//! Without slip the travel fixes the contact angle, x(θ) = −∫_{θ₀}^{θ} p κ dθ
//! in the model's frame, the measured v and a fix q̇ = v/p and
//! q̈ = (a − (dp/dq) q̇²)/p, and the resistance's generalised force is what
//! the equation of motion lacks: Q_r = M q̈ − drive(θ, q̇). As a friction
//! coefficient along the motion, μ_eff = −Q_r sign(v)/(N p), with N = Fv (the
//! paper's normal) or the dynamic track load N_c + m_plat g.

use crate::error::Result;
use crate::fit::{with_parameters, Parameter};
use crate::model::contact::contact;
use crate::model::ModelKind;
use crate::problem::Problem;
use crate::shape::Shape;

/// Step of the travel table, rad.
const TABLE_STEP: f64 = 5e-4;
/// Below this speed (m/s) the sign of the motion, and so μ_eff, is not defined.
pub const MIN_SPEED: f64 = 0.05;

/// One measured instant read through the model.
#[derive(Debug, Clone, Copy)]
pub struct Point {
    /// Time, s.
    pub t: f64,
    /// Contact angle, rad.
    pub theta: f64,
    /// Measured speed, m/s (travel frame).
    pub v: f64,
    /// |q/p| = |R cos ψ / R sin ψ| = |dy_O/dx|: the carrier's vertical travel per unit of x.
    pub slope: f64,
    /// μ_eff with N = Fv.
    pub mu_fv: f64,
    /// μ_eff with the dynamic track load N_c + m_plat g.
    pub mu_track: f64,
}

/// A geometry hypothesis and what it implies.
#[derive(Debug, Clone)]
pub struct Implied {
    /// Shape name.
    pub case: &'static str,
    /// Scale on R.
    pub scale: f64,
    /// Release angle, rad.
    pub theta0: f64,
    /// Every measured instant with |v| ≥ [`MIN_SPEED`] inside the shape's travel.
    pub points: Vec<Point>,
}

/// Least-squares line y = a + b x: (a, b).
pub fn line_fit(x: &[f64], y: &[f64]) -> (f64, f64) {
    let n = x.len().max(1) as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxx: f64 = x.iter().map(|v| (v - mx) * (v - mx)).sum();
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let b = if sxx > 0.0 { sxy / sxx } else { 0.0 };
    (my - b * mx, b)
}

impl Implied {
    /// Mean μ_eff with N = Fv over the points with t ≤ `until`.
    pub fn mean_mu(&self, until: f64) -> f64 {
        let v: Vec<f64> = self
            .points
            .iter()
            .filter(|p| p.t <= until)
            .map(|p| p.mu_fv)
            .collect();
        v.iter().sum::<f64>() / v.len().max(1) as f64
    }

    /// μ_eff (N = Fv) against |q/p| over t ≤ `until`: (intercept, slope).
    pub fn slope_fit(&self, until: f64) -> (f64, f64) {
        let pts: Vec<&Point> = self.points.iter().filter(|p| p.t <= until).collect();
        let x: Vec<f64> = pts.iter().map(|p| p.slope).collect();
        let y: Vec<f64> = pts.iter().map(|p| p.mu_fv).collect();
        line_fit(&x, &y)
    }
}

/// Contact angle against no-slip travel from θ₀ in the direction the shape
/// rolls (σ = +1: toward smaller θ), up to a corner, a hollow or a full turn.
fn travel_table(shape: &dyn Shape<f64>, theta0: f64, sigma: f64) -> Vec<(f64, f64)> {
    let d = shape.domain();
    let mut table = vec![(0.0, theta0)];
    let (mut x, mut theta) = (0.0, theta0);
    let f = |t: f64| {
        let c = contact(shape, t);
        (c.support * c.kappa, c.kappa)
    };
    let steps = (std::f64::consts::TAU / TABLE_STEP) as usize;
    for _ in 0..steps {
        let next = theta - sigma * TABLE_STEP;
        if !d.closed && (next < d.from || next > d.to) {
            break;
        }
        let (a, ka) = f(theta);
        let (b, kb) = f(next);
        if ka <= 0.0 || kb <= 0.0 {
            break;
        }
        x += 0.5 * (a + b) * TABLE_STEP;
        theta = next;
        table.push((x, theta));
    }
    table
}

fn theta_at(table: &[(f64, f64)], x: f64) -> Option<f64> {
    let i = table.partition_point(|p| p.0 <= x);
    if i == 0 || i >= table.len() {
        return None;
    }
    let (a, b) = (table[i - 1], table[i]);
    Some(a.1 + (b.1 - a.1) * (x - a.0) / (b.0 - a.0))
}

/// A curve's value at t, linear between its samples; None outside them.
fn at_time(curve: &[(f64, f64)], t: f64) -> Option<f64> {
    let i = curve.partition_point(|p| p.0 <= t);
    if i == 0 {
        return None;
    }
    let a = curve[i - 1];
    if (a.0 - t).abs() < 1e-12 {
        return Some(a.1);
    }
    let b = *curve.get(i)?;
    Some(a.1 + (b.1 - a.1) * (t - a.0) / (b.0 - a.0))
}

/// The resistance `x`, `v`, `a` (measured, travel frame; x from the
/// release) imply for `problem`'s shape scaled by `scale` and released at
/// `theta0`, through the exact model with the dynamic contact load.
pub fn implied(
    case: &'static str,
    problem: &Problem,
    (scale, theta0): (f64, f64),
    measured: [&[(f64, f64)]; 3],
) -> Result<Implied> {
    let mut p = with_parameters(
        problem,
        &[(Parameter::Scale, scale), (Parameter::ReleaseAngle, theta0)],
    )?;
    p.options.contact_load = true;
    let shape: &dyn Shape<f64> = &p.shape;
    let (model, _) = p.model_for(shape, ModelKind::Exact);
    let sigma = model.forces(0.0, theta0, 0.0).drive.signum();
    let table = travel_table(shape, theta0, sigma);
    let [x, v, a] = measured;
    let fv = p.setup.fv.eval(theta0, 0.0);
    let mut points = Vec::new();
    for &(t, x) in x {
        let (Some(theta), Some(v), Some(a)) = (theta_at(&table, x), at_time(v, t), at_time(a, t))
        else {
            continue;
        };
        if v.abs() < MIN_SPEED {
            continue;
        }
        let c = contact(shape, theta);
        let (vm, am) = (sigma * v, sigma * a);
        let rate = vm / c.support;
        let lever_per_q = c.support_rate / -c.kappa;
        let accel = (am - lever_per_q * rate * rate) / c.support;
        let f = model.forces(t, theta, rate);
        let resist = f.mass * accel - f.drive;
        let along = -resist * vm.signum() / c.support;
        let track = f
            .load
            .map_or(f.normal, |l| f.normal + l.normal_accel * accel);
        points.push(Point {
            t,
            theta,
            v,
            slope: (c.offset / c.support).abs(),
            mu_fv: along / fv,
            mu_track: along / track,
        });
    }
    Ok(Implied {
        case,
        scale,
        theta0,
        points,
    })
}
