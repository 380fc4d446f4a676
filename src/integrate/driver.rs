//! The integration loop: steps, output sampling, event location, guards.

use super::steppers::{dopri, euler, rk4_into, Dense, Rk4Work};
use super::OdeSystem;
use crate::scalar::Scalar;

/// How to step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Method {
    /// Classic 4th-order Runge–Kutta, fixed step `dt` (s).
    Rk4 {
        /// The step, s.
        dt: f64,
    },
    /// Explicit Euler, fixed step `dt` (s).
    Euler {
        /// The step, s.
        dt: f64,
    },
    /// Dormand–Prince 5(4), adaptive, with tolerances and a step cap (s).
    Dopri {
        /// Relative tolerance.
        rtol: f64,
        /// Absolute tolerance.
        atol: f64,
        /// Longest step, s.
        max_step: f64,
    },
}

/// Which sign change of an event function counts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum EventDirection {
    /// From negative to ≥ 0.
    Rising,
    /// From positive to ≤ 0.
    Falling,
    /// Either.
    Either,
}

/// An event function g(t, y) on real parts: what locates the root.
pub type EventFn<'a> = Box<dyn Fn(f64, &[f64]) -> f64 + 'a>;

/// The same event function on the run's scalar: what gives the located
/// time its derivative parts.
pub type ExactEventFn<'a, D> = Box<dyn Fn(D, &[D]) -> D + 'a>;

/// An event g(t, y) = 0 that stops the integration.
///
/// The root is located on real parts (`function`); one Newton step on the
/// run's scalar at that root (`exact`) then gives the event time its
/// derivative parts, so a run on dual numbers differentiates through the
/// event: dt*/dp = −(∂g/∂p)/(dg/dt) at the root.
pub struct Event<'a, D> {
    /// g(t, y), on the state's real parts.
    pub function: EventFn<'a>,
    /// g(t, y) on the run's scalar; its real part equals `function`'s.
    pub exact: ExactEventFn<'a, D>,
    /// Which sign changes of g stop the run.
    pub direction: EventDirection,
}

impl<'a, D> Event<'a, D> {
    /// An event from its function on real parts and on the run's scalar.
    pub fn new(
        direction: EventDirection,
        function: impl Fn(f64, &[f64]) -> f64 + 'a,
        exact: impl Fn(D, &[D]) -> D + 'a,
    ) -> Self {
        Event {
            function: Box::new(function),
            exact: Box::new(exact),
            direction,
        }
    }

    fn crossed(&self, g0: f64, g1: f64) -> bool {
        let falling = g0 > 0.0 && g1 <= 0.0;
        let rising = g0 < 0.0 && g1 >= 0.0;
        match self.direction {
            EventDirection::Rising => rising,
            EventDirection::Falling => falling,
            EventDirection::Either => rising || falling,
        }
    }
}

/// Why the integration stopped.
#[derive(Debug, Clone, PartialEq)]
pub enum Stop {
    /// Reached the end time.
    End,
    /// The event with this index fired.
    Event(usize),
    /// A state became NaN or infinite at this time.
    NonFinite(f64),
    /// The adaptive step fell below its floor at this time.
    StepTooSmall(f64),
}

/// The result of a run.
#[derive(Debug, Clone)]
pub struct Outcome<D> {
    /// Where it stopped (time, s).
    pub t: f64,
    /// The derivative parts of the stop time (zero real part): an event's
    /// time moves with the parameters, t* = `t` + `t_shift`. Zero unless an
    /// event stopped a run on dual numbers.
    pub t_shift: D,
    /// The state where it stopped.
    pub y: Vec<D>,
    /// Why it stopped.
    pub stop: Stop,
    /// The state at each requested output time reached.
    pub samples: Vec<(f64, Vec<D>)>,
    /// Accepted steps.
    pub steps: usize,
}

/// Event times are located to this tolerance in s.
pub const EVENT_TOLERANCE: f64 = 1e-12;
const MIN_STEP: f64 = 1e-13;
/// Most steps one integration may take: fixed steps are checked against it
/// when a problem is validated (duration / dt), and the adaptive step may
/// not fall below (t_end − t0) / MAX_STEPS, so every run's time is bounded.
pub const MAX_STEPS: f64 = 1e7;

fn real(y: &[impl Scalar]) -> Vec<f64> {
    y.iter().map(|v| v.re()).collect()
}

struct Step<D> {
    t1: f64,
    y1: Vec<D>,
    f1: Vec<D>,
    /// The adaptive method's own interpolant; fixed steps build one on demand.
    dense: Option<Dense<D>>,
}

/// Integrate from (t0, y0) to t_end, sampling at `outputs` (increasing times)
/// and stopping at the first event that fires.
pub fn integrate<D: Scalar>(
    sys: &dyn OdeSystem<D>,
    method: Method,
    t0: f64,
    y0: Vec<D>,
    t_end: f64,
    outputs: &[f64],
    events: &[Event<D>],
) -> Outcome<D> {
    let n = sys.dim();
    let mut f0 = vec![D::zero(); n];
    sys.rhs(D::from(t0), &y0, &mut f0);
    let mut out = Outcome {
        t: t0,
        t_shift: D::zero(),
        y: y0,
        stop: Stop::End,
        samples: Vec::new(),
        steps: 0,
    };
    let mut next_output = outputs.partition_point(|t| *t < t0);
    if outputs
        .get(next_output)
        .is_some_and(|t| (*t - t0).abs() <= EVENT_TOLERANCE)
    {
        out.samples.push((outputs[next_output], out.y.clone()));
        next_output += 1;
    }
    let mut g_prev: Vec<f64> = events
        .iter()
        .map(|e| (e.function)(t0, &real(&out.y)))
        .collect();
    let mut h = initial_step(method, t0, t_end);
    let mut k = 0usize;
    // Fixed steps run without allocating: RK4's stages live in `work`, and
    // the buffers of the state a step replaces are handed back to it.
    let mut work = Rk4Work::default();
    let mut y1_real: Vec<f64> = Vec::with_capacity(n);
    let mut g1: Vec<f64> = Vec::with_capacity(events.len());
    while out.t < t_end - EVENT_TOLERANCE {
        let step = match method {
            Method::Rk4 { dt } | Method::Euler { dt } => {
                k += 1;
                let t1 = (t0 + dt * k as f64).min(t_end);
                let t1 = if t_end - t1 < 1e-9 * dt { t_end } else { t1 };
                let hh = t1 - out.t;
                let (y1, f1) = if matches!(method, Method::Rk4 { .. }) {
                    rk4_into(sys, D::from(out.t), &out.y, &f0, hh, &mut work);
                    (std::mem::take(&mut work.y1), std::mem::take(&mut work.f1))
                } else {
                    euler(sys, D::from(out.t), &out.y, &f0, hh)
                };
                Step {
                    t1,
                    y1,
                    f1,
                    dense: None,
                }
            }
            Method::Dopri {
                rtol,
                atol,
                max_step,
            } => match adaptive_step(
                sys,
                &out,
                &f0,
                &mut h,
                (t_end, MIN_STEP.max((t_end - t0) / MAX_STEPS)),
                rtol,
                atol,
                max_step,
            ) {
                Some(step) => step,
                None => {
                    out.stop = Stop::StepTooSmall(out.t);
                    return out;
                }
            },
        };
        if step
            .y1
            .iter()
            .chain(step.f1.iter())
            .any(|v| !v.re().is_finite())
        {
            out.stop = Stop::NonFinite(step.t1);
            return out;
        }
        out.steps += 1;
        let hh = step.t1 - out.t;
        y1_real.clear();
        y1_real.extend(step.y1.iter().map(|v| v.re()));
        g1.clear();
        g1.extend(events.iter().map(|e| (e.function)(step.t1, &y1_real)));
        let crossed: Vec<usize> = (0..events.len())
            .filter(|&i| events[i].crossed(g_prev[i], g1[i]))
            .collect();
        let wants_output =
            next_output < outputs.len() && outputs[next_output] <= step.t1 + EVENT_TOLERANCE;
        if crossed.is_empty() && !wants_output {
            out.t = step.t1;
            work.y1 = std::mem::replace(&mut out.y, step.y1);
            work.f1 = std::mem::replace(&mut f0, step.f1);
            std::mem::swap(&mut g_prev, &mut g1);
            continue;
        }
        // Only now build the interpolant (cubic Hermite for fixed steps).
        let dense = step.dense.unwrap_or_else(|| Dense::Hermite {
            y0: out.y.clone(),
            f0: f0.clone(),
            y1: step.y1.clone(),
            f1: step.f1.clone(),
        });
        let fired = crossed
            .iter()
            .map(|&i| (i, locate(&events[i], &dense, out.t, hh, g_prev[i])))
            .min_by(|a, b| a.1.total_cmp(&b.1));
        let t_stop = fired.map_or(step.t1, |(_, s)| out.t + s * hh);
        while next_output < outputs.len() && outputs[next_output] <= t_stop + EVENT_TOLERANCE {
            let s = ((outputs[next_output] - out.t) / hh).clamp(0.0, 1.0);
            let y = if s == 1.0 {
                step.y1.clone()
            } else {
                dense.at(D::from(s), hh)
            };
            out.samples.push((outputs[next_output], y));
            next_output += 1;
        }
        if let Some((index, s)) = fired {
            let (shift, y) = at_root(&events[index], &dense, out.t, hh, s);
            out.y = y;
            out.t_shift = shift * hh;
            out.t = t_stop;
            out.stop = Stop::Event(index);
            return out;
        }
        out.t = step.t1;
        work.y1 = std::mem::replace(&mut out.y, step.y1);
        work.f1 = std::mem::replace(&mut f0, step.f1);
        std::mem::swap(&mut g_prev, &mut g1);
    }
    out
}

fn initial_step(method: Method, t0: f64, t_end: f64) -> f64 {
    match method {
        Method::Rk4 { dt } | Method::Euler { dt } => dt,
        Method::Dopri { max_step, .. } => {
            let h = max_step.min((t_end - t0) / 100.0).min(1e-3);
            if h > MIN_STEP * 10.0 {
                h
            } else {
                MIN_STEP * 10.0
            }
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn adaptive_step<D: Scalar>(
    sys: &dyn OdeSystem<D>,
    at: &Outcome<D>,
    f0: &[D],
    h: &mut f64,
    (t_end, min_step): (f64, f64),
    rtol: f64,
    atol: f64,
    max_step: f64,
) -> Option<Step<D>> {
    loop {
        let hh = h.min(max_step).min(t_end - at.t);
        if hh < min_step && hh < t_end - at.t {
            return None;
        }
        let attempt = dopri(sys, D::from(at.t), &at.y, f0, hh, rtol, atol);
        let factor = if attempt.error == 0.0 {
            5.0
        } else {
            (0.9 * attempt.error.powf(-0.2)).clamp(0.2, 5.0)
        };
        if attempt.error.is_finite() && attempt.error <= 1.0 {
            *h = hh * factor;
            let t1 = if t_end - (at.t + hh) < min_step {
                t_end
            } else {
                at.t + hh
            };
            return Some(Step {
                t1,
                y1: attempt.y1,
                f1: attempt.f1,
                dense: Some(attempt.dense),
            });
        }
        *h = hh
            * if attempt.error.is_finite() {
                factor.min(0.9)
            } else {
                0.25
            };
    }
}

/// Root of the event function inside the step by the Illinois method on the
/// interpolant; returns the fraction of the step.
fn locate<D: Scalar>(event: &Event<D>, dense: &Dense<D>, t0: f64, h: f64, g0: f64) -> f64 {
    let g = |s: f64| (event.function)(t0 + s * h, &real(&dense.at(D::from(s), h)));
    let (mut a, mut b) = (0.0, 1.0);
    let (mut ga, mut gb) = (g0, g(1.0));
    let mut side = 0;
    for _ in 0..200 {
        if (b - a) * h <= EVENT_TOLERANCE {
            break;
        }
        let mut s = if gb != ga {
            b - gb * (b - a) / (gb - ga)
        } else {
            0.5 * (a + b)
        };
        if !(s > a && s < b) {
            s = 0.5 * (a + b);
        }
        let gs = g(s);
        if (gs > 0.0) == (ga > 0.0) && gs != 0.0 {
            a = s;
            ga = gs;
            if side == -1 {
                gb *= 0.5;
            }
            side = -1;
        } else {
            b = s;
            gb = gs;
            if side == 1 {
                ga *= 0.5;
            }
            side = 1;
        }
    }
    b
}

/// The state at the located root s (a fraction of the step), and the
/// derivative parts of s: one Newton step on the run's scalar,
/// s* = s − g(s)/g'(s), of which only the derivative parts are kept (the
/// root's real part is `locate`'s, so real runs are unchanged). The state is
/// the interpolant at s*, so it moves with the event time: y(t*) = y(s) +
/// y'(s)·(s* − s) in dual arithmetic. g' is the slope along the interpolant
/// on real parts, by a fourth-order central difference (the interpolant is a
/// polynomial in s; its error is far below the derivative parts' own).
fn at_root<D: Scalar>(event: &Event<D>, dense: &Dense<D>, t0: f64, h: f64, s: f64) -> (D, Vec<D>) {
    let y = dense.at(D::from(s), h);
    if D::NDERIV == 0 {
        return (D::zero(), y);
    }
    let g = (event.exact)(D::from(t0 + s * h), &y);
    let real_g = |s: f64| (event.function)(t0 + s * h, &real(&dense.at(D::from(s), h)));
    let eta = 1e-3;
    let slope = (real_g(s - 2.0 * eta) - 8.0 * real_g(s - eta) + 8.0 * real_g(s + eta)
        - real_g(s + 2.0 * eta))
        / (12.0 * eta);
    if !(slope.is_finite() && slope != 0.0) {
        return (D::zero(), y);
    }
    let shift = -(g - D::from(g.re())) / slope;
    (shift, dense.at(D::from(s) + shift, h))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// y'' = −y as (y, y').
    struct Oscillator;
    impl OdeSystem<f64> for Oscillator {
        fn dim(&self) -> usize {
            2
        }
        fn rhs(&self, _t: f64, y: &[f64], dy: &mut [f64]) {
            dy[0] = y[1];
            dy[1] = -y[0];
        }
    }

    #[test]
    fn oscillator_all_methods() {
        let t_end = 10.0;
        for (method, tol) in [
            (
                Method::Dopri {
                    rtol: 1e-10,
                    atol: 1e-12,
                    max_step: 1.0,
                },
                1e-8,
            ),
            (Method::Rk4 { dt: 1e-3 }, 1e-10),
            (Method::Euler { dt: 1e-5 }, 1e-3),
        ] {
            let out = integrate(&Oscillator, method, 0.0, vec![1.0, 0.0], t_end, &[5.0], &[]);
            assert_eq!(out.stop, Stop::End);
            assert!((out.t - t_end).abs() < 1e-12);
            assert!(
                (out.y[0] - t_end.cos()).abs() < tol,
                "{method:?}: {}",
                out.y[0] - t_end.cos()
            );
            let (ts, ys) = &out.samples[0];
            assert_eq!(*ts, 5.0);
            assert!(
                (ys[0] - 5f64.cos()).abs() < tol * 10.0,
                "{method:?} dense output"
            );
        }
    }

    #[test]
    fn event_located_to_tolerance() {
        // y = cos t first reaches 0 at π/2, falling.
        let events = [Event::new(
            EventDirection::Falling,
            |_t, y: &[f64]| y[0],
            |_t, y: &[f64]| y[0],
        )];
        for method in [
            Method::Dopri {
                rtol: 1e-12,
                atol: 1e-14,
                max_step: 0.5,
            },
            Method::Rk4 { dt: 1e-3 },
        ] {
            let out = integrate(&Oscillator, method, 0.0, vec![1.0, 0.0], 10.0, &[], &events);
            assert_eq!(out.stop, Stop::Event(0));
            assert!(
                (out.t - std::f64::consts::FRAC_PI_2).abs() < 1e-9,
                "{method:?}: {}",
                out.t - std::f64::consts::FRAC_PI_2
            );
        }
    }
}
