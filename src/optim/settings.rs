//! Solver settings: plain data with defaults, a builder, and [`Settings::validate`].

use std::fmt;

/// Settings of the Levenberg–Marquardt / SQP solver.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings {
    /// Most linearisations (Jacobian evaluations) before stopping.
    pub max_iterations: usize,
    /// Stop as soon as √(mean r²) ≤ this with the constraints met; 0 runs to
    /// first-order stationarity.
    pub rms_tolerance: f64,
    /// Stationarity: stop when the scaled gradient of the Lagrangian,
    /// ‖Jᵀr − Gᵀz‖∞ / (max_j ‖J_j‖ · ‖r‖), is below this (MINPACK's gtol).
    pub gradient_tolerance: f64,
    /// Stop when an accepted step is this small relative to ‖p‖ (MINPACK's xtol).
    pub step_tolerance: f64,
    /// Stop when the actual and predicted relative decrease of ½‖r‖² are
    /// both below this (MINPACK's ftol).
    pub objective_tolerance: f64,
    /// Longest step in the parameters' 2-norm: a cap on every step.
    pub max_step: f64,
    /// λ₀ = this × max diag(JᵀJ), the first Levenberg–Marquardt damping.
    pub initial_damping: f64,
    /// Add geodesic acceleration (Transtrum & Sethna 2012) to each step: one
    /// more residual evaluation per step, far fewer steps in curved valleys.
    pub geodesic_acceleration: bool,
    /// Keep the acceleration only while 2‖a‖/‖v‖ is below this (their α).
    pub acceleration_ratio: f64,
    /// Accept a step when actual / predicted merit decrease exceeds this.
    pub accept_ratio: f64,
    /// Constraint violation tolerated as "met".
    pub feasibility_tolerance: f64,
    /// Most damped retries of one linearisation before giving up on it.
    pub max_trials: usize,
    /// When slow progress stops the solve.
    pub stagnation: Stagnation,
    /// The residuals' noise σ, in their unit (0: none). With it the RMS
    /// tolerance does not stop the solve; it stops at the noise floor
    /// instead ([`super::status::SolveStop::NoiseFloor`]): an accepted step lowered
    /// ‖r‖² by less than σ², and the model predicts less than that from the
    /// next.
    pub noise: f64,
    /// Add the residuals' curvature Σ rᵢ∇²rᵢ, learned by a structured
    /// secant update (NL2SOL's), to the Gauss–Newton model: for problems
    /// whose residuals stay large at the solution (fits of a model to
    /// measurements it cannot match exactly), where Gauss–Newton creeps.
    pub secant: bool,
}

/// Stop after `steps` accepted steps in a row that each lower the objective
/// by less than `fraction` of it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stagnation {
    /// Slow steps in a row that stop the solve (at least 1).
    pub steps: usize,
    /// A step lowering the objective by less than this fraction is slow.
    pub fraction: f64,
}

impl From<(usize, f64)> for Stagnation {
    /// (steps, fraction).
    fn from((steps, fraction): (usize, f64)) -> Self {
        Stagnation { steps, fraction }
    }
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            max_iterations: 60,
            rms_tolerance: 0.0,
            gradient_tolerance: 1e-6,
            step_tolerance: 1e-12,
            objective_tolerance: 1e-14,
            max_step: 1.25,
            initial_damping: 1e-3,
            geodesic_acceleration: true,
            acceleration_ratio: 0.75,
            accept_ratio: 1e-4,
            feasibility_tolerance: 1e-9,
            max_trials: 12,
            stagnation: Stagnation {
                steps: 4,
                fraction: 1e-9,
            },
            noise: 0.0,
            secant: false,
        }
    }
}

/// A setting outside its range.
#[derive(Debug, Clone, PartialEq)]
pub struct SettingsError {
    /// The setting's name.
    pub field: &'static str,
    /// What was expected.
    pub expected: &'static str,
}

impl fmt::Display for SettingsError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: expected {}", self.field, self.expected)
    }
}

impl std::error::Error for SettingsError {}

impl Settings {
    /// A builder starting from the defaults.
    pub fn builder() -> SettingsBuilder {
        SettingsBuilder(Settings::default())
    }

    /// Check every setting's range.
    pub fn validate(&self) -> Result<(), SettingsError> {
        let positive = |v: f64| v.is_finite() && v > 0.0;
        let non_negative = |v: f64| v.is_finite() && v >= 0.0;
        let checks: [(bool, &'static str, &'static str); 12] = [
            (self.max_iterations >= 1, "max_iterations", "at least 1"),
            (
                non_negative(self.rms_tolerance),
                "rms_tolerance",
                "a finite number ≥ 0",
            ),
            (
                non_negative(self.gradient_tolerance),
                "gradient_tolerance",
                "a finite number ≥ 0",
            ),
            (
                non_negative(self.step_tolerance),
                "step_tolerance",
                "a finite number ≥ 0",
            ),
            (
                non_negative(self.objective_tolerance),
                "objective_tolerance",
                "a finite number ≥ 0",
            ),
            (positive(self.max_step), "max_step", "a finite number > 0"),
            (
                positive(self.initial_damping),
                "initial_damping",
                "a finite number > 0",
            ),
            (
                positive(self.acceleration_ratio),
                "acceleration_ratio",
                "a finite number > 0",
            ),
            (
                self.accept_ratio.is_finite() && (0.0..1.0).contains(&self.accept_ratio),
                "accept_ratio",
                "a number in [0, 1)",
            ),
            (
                non_negative(self.feasibility_tolerance),
                "feasibility_tolerance",
                "a finite number ≥ 0",
            ),
            (self.max_trials >= 1, "max_trials", "at least 1"),
            (non_negative(self.noise), "noise", "a finite number ≥ 0"),
        ];
        for (ok, field, expected) in checks {
            if !ok {
                return Err(SettingsError { field, expected });
            }
        }
        if self.stagnation.steps == 0 || !non_negative(self.stagnation.fraction) {
            return Err(SettingsError {
                field: "stagnation",
                expected: "at least 1 step and a finite fraction ≥ 0",
            });
        }
        Ok(())
    }
}

/// Builds [`Settings`] from the defaults, checked by [`SettingsBuilder::build`].
#[derive(Debug, Clone, Copy)]
pub struct SettingsBuilder(Settings);

macro_rules! setters {
    ($($name:ident: $ty:ty),* $(,)?) => {
        impl SettingsBuilder {
            $(
                #[doc = concat!("Set `", stringify!($name), "`.")]
                pub fn $name(mut self, value: $ty) -> Self {
                    self.0.$name = value;
                    self
                }
            )*
        }
    };
}

setters!(
    max_iterations: usize,
    rms_tolerance: f64,
    gradient_tolerance: f64,
    step_tolerance: f64,
    objective_tolerance: f64,
    max_step: f64,
    initial_damping: f64,
    geodesic_acceleration: bool,
    acceleration_ratio: f64,
    accept_ratio: f64,
    feasibility_tolerance: f64,
    max_trials: usize,
    noise: f64,
    secant: bool,
);

impl SettingsBuilder {
    /// Set `stagnation` (a [`Stagnation`] or its (steps, fraction)).
    pub fn stagnation(mut self, value: impl Into<Stagnation>) -> Self {
        self.0.stagnation = value.into();
        self
    }
}

impl SettingsBuilder {
    /// The settings, if every one is in range.
    pub fn build(self) -> Result<Settings, SettingsError> {
        self.0.validate().map(|()| self.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_validate_and_bad_values_name_the_field() {
        assert!(Settings::default().validate().is_ok());
        let e = Settings::builder().max_step(-1.0).build().unwrap_err();
        assert_eq!(e.field, "max_step");
        let e = Settings::builder()
            .rms_tolerance(f64::NAN)
            .build()
            .unwrap_err();
        assert_eq!(e.field, "rms_tolerance");
    }
}
