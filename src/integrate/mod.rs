//! Ordinary differential equations, with no knowledge of kinetic shapes:
//! fixed-step RK4 and explicit Euler, adaptive Dormand–Prince 5(4) with dense
//! output ([`Stepper`]), and a driver over it with output sampling and event
//! location ([`integrate`]). Generic over the scalar so a
//! whole run can be carried out on dual numbers; step-size and event
//! decisions are made on the real parts.

mod driver;
mod stepper;
mod steppers;
mod system;

pub use driver::{integrate, Event, EventDirection, Integration, Stop};
pub use stepper::{Method, StepOutcome, Stepper, EVENT_TOLERANCE, MAX_STEPS};
pub use steppers::{rk4_into, Rk4Work};
pub use system::OdeSystem;
