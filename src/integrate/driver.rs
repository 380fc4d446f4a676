//! The integration loop: a [`Stepper`] driven to the end time, with output
//! sampling and events located on its interpolant.

use super::stepper::Method;
use super::stepper::{StepOutcome, Stepper, EVENT_TOLERANCE};
use super::system::OdeSystem;
use crate::scalar::Scalar;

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

/// An event g(t, y) = 0 that stops the integration, tagged with what it
/// means to the caller (`kind`, returned as [`Stop::Event`]).
///
/// The root is located on real parts (`function`); one Newton step on the
/// run's scalar at that root (`exact`) then gives the event time its
/// derivative parts, so a run on dual numbers differentiates through the
/// event: dt*/dp = −(∂g/∂p)/(dg/dt) at the root.
pub struct Event<'a, D, K> {
    /// What the event means to the caller.
    pub kind: K,
    /// g(t, y), on the state's real parts.
    pub function: EventFn<'a>,
    /// g(t, y) on the run's scalar; its real part equals `function`'s.
    pub exact: ExactEventFn<'a, D>,
    /// Which sign changes of g stop the run.
    pub direction: EventDirection,
}

impl<'a, D, K> Event<'a, D, K> {
    /// An event from its kind and its function on real parts and on the run's scalar.
    pub fn new(
        kind: K,
        direction: EventDirection,
        function: impl Fn(f64, &[f64]) -> f64 + 'a,
        exact: impl Fn(D, &[D]) -> D + 'a,
    ) -> Self {
        Event {
            kind,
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
pub enum Stop<K> {
    /// Reached the end time.
    End,
    /// An event of this kind fired.
    Event(K),
    /// A state became NaN or infinite at this time.
    NonFinite(f64),
    /// The adaptive step fell below its floor at this time.
    StepTooSmall(f64),
}

/// The result of an integration: where and why it stopped, and its samples.
#[derive(Debug, Clone)]
pub struct Integration<D, K> {
    /// Where it stopped (time, s).
    pub t: f64,
    /// The derivative parts of the stop time (zero real part): an event's
    /// time moves with the parameters, t* = `t` + `t_shift`. Zero unless an
    /// event stopped a run on dual numbers.
    pub t_shift: D,
    /// The state where it stopped.
    pub y: Vec<D>,
    /// Why it stopped.
    pub stop: Stop<K>,
    /// The state at each requested output time reached.
    pub samples: Vec<(f64, Vec<D>)>,
    /// Accepted steps.
    pub steps: usize,
}

fn real(y: &[impl Scalar]) -> Vec<f64> {
    y.iter().map(|v| v.re()).collect()
}

/// Integrate from (t0, y0) to t_end, sampling at `outputs` (increasing times)
/// and stopping at the first event that fires (the earliest in the step; the
/// first listed on a tie).
pub fn integrate<D: Scalar, K: Copy>(
    sys: &dyn OdeSystem<D>,
    method: Method,
    t0: f64,
    y0: Vec<D>,
    t_end: f64,
    outputs: &[f64],
    events: &[Event<D, K>],
) -> Integration<D, K> {
    let mut sampler = Sampler::new(outputs, t0, &y0);
    let mut stepper = Stepper::new(sys, method, t0, y0, t_end);
    let mut watch = Watch::new(events, t0, stepper.state());
    let stop = loop {
        // Work nobody waits for stops here (see `crate::cancel`).
        crate::cancel::check();
        match stepper.step() {
            StepOutcome::Stepped => {}
            StepOutcome::AtStop => break Stop::End,
            StepOutcome::NonFinite(t) => break Stop::NonFinite(t),
            StepOutcome::StepTooSmall(t) => break Stop::StepTooSmall(t),
        }
        let crossed = watch.crossed(&stepper);
        if !crossed && !sampler.wants(stepper.t()) {
            watch.advance();
            continue;
        }
        let fired = watch.first_root(&stepper);
        let (t_prev, h) = stepper.last_step();
        let t_stop = fired.map_or(stepper.t(), |(_, s)| t_prev + s * h);
        sampler.take_until(t_stop, &stepper);
        if let Some((index, s)) = fired {
            let (shift, y) = at_root(&events[index], &stepper, s);
            return Integration {
                t: t_stop,
                t_shift: shift * h,
                y,
                stop: Stop::Event(events[index].kind),
                samples: sampler.samples,
                steps: stepper.steps(),
            };
        }
        watch.advance();
    };
    Integration {
        t: stepper.t(),
        t_shift: D::zero(),
        steps: stepper.steps(),
        y: stepper.into_state(),
        stop,
        samples: sampler.samples,
    }
}

/// The output times and the samples taken so far.
struct Sampler<'o, D> {
    outputs: &'o [f64],
    next: usize,
    samples: Vec<(f64, Vec<D>)>,
}

impl<'o, D: Scalar> Sampler<'o, D> {
    /// Outputs from t0 on; one at t0 is the initial state.
    fn new(outputs: &'o [f64], t0: f64, y0: &[D]) -> Self {
        let mut sampler = Sampler {
            outputs,
            next: outputs.partition_point(|t| *t < t0),
            samples: Vec::new(),
        };
        if let Some(&t) = outputs.get(sampler.next) {
            if (t - t0).abs() <= EVENT_TOLERANCE {
                sampler.samples.push((t, y0.to_vec()));
                sampler.next += 1;
            }
        }
        sampler
    }

    /// Whether an output falls at or before t.
    fn wants(&self, t: f64) -> bool {
        self.outputs
            .get(self.next)
            .is_some_and(|o| *o <= t + EVENT_TOLERANCE)
    }

    /// Sample the last step at every output up to t.
    fn take_until(&mut self, t: f64, stepper: &Stepper<D>) {
        while let Some(&o) = self.outputs.get(self.next) {
            if o > t + EVENT_TOLERANCE {
                break;
            }
            self.samples.push((o, stepper.interpolate(o)));
            self.next += 1;
        }
    }
}

/// The events' values at the last step's start and end, on real parts.
struct Watch<'e, 'a, D, K> {
    events: &'e [Event<'a, D, K>],
    g_prev: Vec<f64>,
    g: Vec<f64>,
    y_real: Vec<f64>,
}

impl<'e, 'a, D: Scalar, K> Watch<'e, 'a, D, K> {
    fn new(events: &'e [Event<'a, D, K>], t0: f64, y0: &[D]) -> Self {
        let y = real(y0);
        Watch {
            events,
            g_prev: events.iter().map(|e| (e.function)(t0, &y)).collect(),
            g: Vec::with_capacity(events.len()),
            y_real: Vec::with_capacity(y0.len()),
        }
    }

    /// Evaluate the events at the end of the last step: did any cross?
    fn crossed(&mut self, stepper: &Stepper<D>) -> bool {
        self.y_real.clear();
        self.y_real.extend(stepper.state().iter().map(|v| v.re()));
        let (t, y) = (stepper.t(), &self.y_real);
        self.g.clear();
        self.g
            .extend(self.events.iter().map(|e| (e.function)(t, y)));
        (0..self.events.len()).any(|i| self.events[i].crossed(self.g_prev[i], self.g[i]))
    }

    /// The earliest root in the last step: (event index, fraction of the step).
    fn first_root(&self, stepper: &Stepper<D>) -> Option<(usize, f64)> {
        (0..self.events.len())
            .filter(|&i| self.events[i].crossed(self.g_prev[i], self.g[i]))
            .map(|i| (i, locate(&self.events[i], stepper, self.g_prev[i])))
            .min_by(|a, b| a.1.total_cmp(&b.1))
    }

    /// The step is taken: its end values become the next step's start values.
    fn advance(&mut self) {
        std::mem::swap(&mut self.g_prev, &mut self.g);
    }
}

/// Root of the event function inside the last step by the Illinois method on
/// the interpolant; returns the fraction of the step.
fn locate<D: Scalar, K>(event: &Event<D, K>, stepper: &Stepper<D>, g0: f64) -> f64 {
    let (t0, h) = stepper.last_step();
    let g = |s: f64| (event.function)(t0 + s * h, &real(&stepper.at_fraction(D::from(s))));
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

/// The state at the located root s (a fraction of the last step), and the
/// derivative parts of s: one Newton step on the run's scalar,
/// s* = s − g(s)/g'(s), of which only the derivative parts are kept (the
/// root's real part is `locate`'s, so real runs are unchanged). The state is
/// the interpolant at s*, so it moves with the event time: y(t*) = y(s) +
/// y'(s)·(s* − s) in dual arithmetic. g' is the slope along the interpolant
/// on real parts, by a fourth-order central difference (the interpolant is a
/// polynomial in s; its error is far below the derivative parts' own).
fn at_root<D: Scalar, K>(event: &Event<D, K>, stepper: &Stepper<D>, s: f64) -> (D, Vec<D>) {
    let y = stepper.at_fraction(D::from(s));
    if D::NDERIV == 0 {
        return (D::zero(), y);
    }
    let (t0, h) = stepper.last_step();
    let g = (event.exact)(D::from(t0 + s * h), &y);
    let real_g = |s: f64| (event.function)(t0 + s * h, &real(&stepper.at_fraction(D::from(s))));
    let eta = 1e-3;
    let slope = (real_g(s - 2.0 * eta) - 8.0 * real_g(s - eta) + 8.0 * real_g(s + eta)
        - real_g(s + 2.0 * eta))
        / (12.0 * eta);
    if !(slope.is_finite() && slope != 0.0) {
        return (D::zero(), y);
    }
    let shift = -(g - D::from(g.re())) / slope;
    (shift, stepper.at_fraction(D::from(s) + shift))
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
            let none: &[Event<f64, ()>] = &[];
            let out = integrate(
                &Oscillator,
                method,
                0.0,
                vec![1.0, 0.0],
                t_end,
                &[5.0],
                none,
            );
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
            (),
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
            assert_eq!(out.stop, Stop::Event(()));
            assert!(
                (out.t - std::f64::consts::FRAC_PI_2).abs() < 1e-9,
                "{method:?}: {}",
                out.t - std::f64::consts::FRAC_PI_2
            );
        }
    }
}
