//! The integrator as a stepper: one accepted step at a time up to a stop
//! time, with the interpolant over the last step (the shape of diffsol's
//! `OdeSolverMethod`: `step`, `interpolate`, a stop time). Step-size
//! decisions are made on real parts.

use super::steppers::{dopri, dopri_at, euler, hermite_at, rk4_into, Rk4Work};
use super::system::OdeSystem;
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

/// Event times are located to this tolerance in s; a stepper this close to
/// its stop time has reached it.
pub const EVENT_TOLERANCE: f64 = 1e-12;
const MIN_STEP: f64 = 1e-13;
/// Most steps one integration may take: fixed steps are checked against it
/// when a problem is validated (duration / dt), and the adaptive step may
/// not fall below (t_end − t0) / MAX_STEPS, so every run's time is bounded.
pub const MAX_STEPS: f64 = 1e7;

/// What one call of [`Stepper::step`] did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StepOutcome {
    /// A step was accepted; the state is at [`Stepper::t`].
    Stepped,
    /// The stepper was already at its stop time: nothing was done.
    AtStop,
    /// The step's state or slope became NaN or infinite at this time; the
    /// step was not taken.
    NonFinite(f64),
    /// The adaptive step fell below its floor at this time.
    StepTooSmall(f64),
}

/// One method stepping one system from (t0, y0) to a stop time.
pub struct Stepper<'s, D> {
    sys: &'s dyn OdeSystem<D>,
    method: Method,
    /// Fixed steps land on the multiples of dt: t_k = (grid + k)·dt.
    grid: f64,
    stop: f64,
    min_step: f64,
    t: f64,
    y: Vec<D>,
    f: Vec<D>,
    /// The last step's start.
    t_prev: f64,
    y_prev: Vec<D>,
    f_prev: Vec<D>,
    /// The adaptive method's interpolant over the last step; fixed steps
    /// interpolate by cubic Hermite from the ends.
    rcont: Option<[Vec<D>; 5]>,
    /// The adaptive step to try next.
    h: f64,
    /// Fixed steps taken: t_k = (grid + k)·dt, so the grid does not drift.
    k: usize,
    /// RK4's stages, and the buffer the next step's state is written into.
    work: Rk4Work<D>,
    steps: usize,
}

impl<'s, D: Scalar> Stepper<'s, D> {
    /// A stepper at (t0, y0) that steps up to `stop`.
    ///
    /// Fixed steps land on the multiples of dt whatever t0 is (the first
    /// step runs to the next one): a run restarted at an event then steps on
    /// the same grid as one that was not, so the grid does not move with the
    /// event's time, and a run on dual numbers differentiates the same
    /// computation that its real parts are.
    pub fn new(sys: &'s dyn OdeSystem<D>, method: Method, t0: f64, y0: Vec<D>, stop: f64) -> Self {
        let mut f = vec![D::zero(); sys.dim()];
        sys.rhs(D::from(t0), &y0, &mut f);
        let grid = match method {
            Method::Rk4 { dt } | Method::Euler { dt } => (t0 / dt + 1e-9).floor(),
            Method::Dopri { .. } => 0.0,
        };
        Stepper {
            sys,
            method,
            grid,
            stop,
            min_step: MIN_STEP.max((stop - t0) / MAX_STEPS),
            t: t0,
            y: y0,
            f,
            t_prev: t0,
            y_prev: Vec::new(),
            f_prev: Vec::new(),
            rcont: None,
            h: initial_step(method, t0, stop),
            k: 0,
            work: Rk4Work::default(),
            steps: 0,
        }
    }

    /// The current time, s.
    pub fn t(&self) -> f64 {
        self.t
    }

    /// The current state.
    pub fn state(&self) -> &[D] {
        &self.y
    }

    /// The state, giving up the stepper.
    pub fn into_state(self) -> Vec<D> {
        self.y
    }

    /// Accepted steps.
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// The time the stepper steps up to, s.
    pub fn stop_time(&self) -> f64 {
        self.stop
    }

    /// The last step: its start (s) and length (s).
    pub fn last_step(&self) -> (f64, f64) {
        (self.t_prev, self.t - self.t_prev)
    }

    /// Take one step (the last one ends exactly at the stop time).
    pub fn step(&mut self) -> StepOutcome {
        if self.t >= self.stop - EVENT_TOLERANCE {
            return StepOutcome::AtStop;
        }
        let (t1, y1, f1, rcont) = match self.method {
            Method::Rk4 { dt } | Method::Euler { dt } => {
                let (t1, y1, f1) = self.fixed_step(dt);
                (t1, y1, f1, None)
            }
            Method::Dopri {
                rtol,
                atol,
                max_step,
            } => match self.adaptive_step(rtol, atol, max_step) {
                Some((t1, y1, f1, rcont)) => (t1, y1, f1, Some(rcont)),
                None => return StepOutcome::StepTooSmall(self.t),
            },
        };
        if y1.iter().chain(f1.iter()).any(|v| !v.re().is_finite()) {
            return StepOutcome::NonFinite(t1);
        }
        // The replaced buffers go back to the work space: fixed steps run
        // without allocating.
        self.t_prev = self.t;
        self.t = t1;
        std::mem::swap(&mut self.y_prev, &mut self.y);
        self.work.y1 = std::mem::replace(&mut self.y, y1);
        std::mem::swap(&mut self.f_prev, &mut self.f);
        self.work.f1 = std::mem::replace(&mut self.f, f1);
        self.rcont = rcont;
        self.steps += 1;
        StepOutcome::Stepped
    }

    /// The state at time t inside the last step (clamped to it).
    pub fn interpolate(&self, t: f64) -> Vec<D> {
        let (t0, h) = self.last_step();
        let s = ((t - t0) / h).clamp(0.0, 1.0);
        if s == 1.0 {
            self.y.clone()
        } else {
            self.at_fraction(D::from(s))
        }
    }

    /// The interpolant at a fraction s of the last step, s on the run's
    /// scalar (so an event time's derivative parts carry into the state).
    pub fn at_fraction(&self, s: D) -> Vec<D> {
        let (_, h) = self.last_step();
        match &self.rcont {
            Some(rcont) => dopri_at(rcont, s),
            None => hermite_at([&self.y_prev, &self.f_prev, &self.y, &self.f], s, h),
        }
    }

    /// One fixed step to (grid + k)·dt (or the stop time): (t1, y1, f(t1, y1)).
    fn fixed_step(&mut self, dt: f64) -> (f64, Vec<D>, Vec<D>) {
        self.k += 1;
        let t1 = (dt * (self.grid + self.k as f64)).min(self.stop);
        let t1 = if self.stop - t1 < 1e-9 * dt {
            self.stop
        } else {
            t1
        };
        let h = t1 - self.t;
        let (y1, f1) = if matches!(self.method, Method::Rk4 { .. }) {
            rk4_into(
                self.sys,
                D::from(self.t),
                &self.y,
                &self.f,
                h,
                &mut self.work,
            );
            (
                std::mem::take(&mut self.work.y1),
                std::mem::take(&mut self.work.f1),
            )
        } else {
            euler(self.sys, D::from(self.t), &self.y, &self.f, h)
        };
        (t1, y1, f1)
    }

    /// One accepted Dormand–Prince step, retried with smaller steps until the
    /// error estimate passes; None when the step falls below its floor.
    #[allow(clippy::type_complexity)]
    fn adaptive_step(
        &mut self,
        rtol: f64,
        atol: f64,
        max_step: f64,
    ) -> Option<(f64, Vec<D>, Vec<D>, [Vec<D>; 5])> {
        let (t, stop, min_step) = (self.t, self.stop, self.min_step);
        loop {
            let hh = self.h.min(max_step).min(stop - t);
            if hh < min_step && hh < stop - t {
                return None;
            }
            let attempt = dopri(self.sys, D::from(t), &self.y, &self.f, hh, rtol, atol);
            let factor = if attempt.error == 0.0 {
                5.0
            } else {
                (0.9 * attempt.error.powf(-0.2)).clamp(0.2, 5.0)
            };
            if attempt.error.is_finite() && attempt.error <= 1.0 {
                self.h = hh * factor;
                let t1 = if stop - (t + hh) < min_step {
                    stop
                } else {
                    t + hh
                };
                return Some((t1, attempt.y1, attempt.f1, attempt.rcont));
            }
            self.h = hh
                * if attempt.error.is_finite() {
                    factor.min(0.9)
                } else {
                    0.25
                };
        }
    }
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
