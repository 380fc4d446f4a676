//! Friction (paper eqs 20, 21) and the three ways of treating its jump at v = 0.
//!
//! μ(v) = sign(v)[μ_k + (μ_s − μ_k) e^{−C_f|v|}] + μ_k v and F_f = μ(v)·N.
//!
//! Two variants that the problem schema does not offer, kept for the
//! reproduction's cross-validation (and `fit --param`), where they are
//! compared with eq 20 and have not earned a place in the schema:
//! - Stribeck with its own viscous coefficient (Armstrong-Hélouvry, Dupont
//!   and Canudas de Wit 1994): μ(v) = sign(v)[μ_k + (μ_s − μ_k) e^{−C_f|v|}] + μ_v v,
//!   eq 20 being μ_v = μ_k;
//! - rolling resistance at the contact, a torque e·N·sign(q̇) opposing the
//!   rotation with the normal load's lever arm e (the classical rolling
//!   friction of a wheel on a deforming surface; e in m).

use serde::{Deserialize, Serialize};

use crate::error::{field_error, Result};
use crate::scalar::Scalar;

/// How sign(v) is handled.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Treatment {
    /// Integrate to v = 0; from rest move only when the drive beats static friction.
    #[default]
    StickSlip,
    /// sign(v) → tanh(v/ε): smooth, for gradients.
    Smooth,
    /// The paper's fixed-step scheme with sign(0) = 0 literally (chatters, creeps).
    Paper,
}

/// Friction as written in a problem file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrictionSpec {
    /// μ_s, static.
    pub mu_s: f64,
    /// μ_k, kinetic.
    pub mu_k: f64,
    /// Stribeck decay rate, s/m.
    pub c_f: f64,
    #[serde(default)]
    /// How sign(v) is handled.
    pub treatment: Treatment,
    /// Smoothing velocity for `smooth`, m/s.
    #[serde(default = "default_eps")]
    pub eps: f64,
    /// Normal force N, newtons (default: the vertical load Fv, as the paper).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub normal_force: Option<f64>,
}

fn default_eps() -> f64 {
    0.01
}

/// Validated friction. The three coefficients of eq 20 are on a scalar
/// (`f64` as validated; a dual number when a tolerance analysis
/// differentiates a run with respect to them, [`Friction::lift`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Friction<D = f64> {
    /// μ_s, static.
    pub mu_s: D,
    /// μ_k, kinetic (and eq 20's viscous coefficient).
    pub mu_k: D,
    /// C_f, Stribeck decay rate, s/m.
    pub c_f: D,
    /// How sign(v) is handled.
    pub treatment: Treatment,
    /// Smoothing velocity for `smooth`, m/s.
    pub eps: f64,
    /// Normal force, N (None: the model's, Fv as the paper).
    pub normal_force: Option<f64>,
    /// μ_v, the viscous coefficient (1/(m/s)); None: μ_k, as eq 20.
    pub viscous: Option<f64>,
    /// e, the rolling-resistance lever arm (m); 0: none, as the paper.
    pub rolling_arm: f64,
}

impl FrictionSpec {
    /// Check μ_s ≥ μ_k ≥ 0, C_f ≥ 0, ε > 0.
    pub fn build(&self) -> Result<Friction> {
        let nonneg = |v: f64, name: &str| {
            if v.is_finite() && v >= 0.0 {
                Ok(v)
            } else {
                Err(field_error(
                    name,
                    format!("expected a finite value ≥ 0, got {v}"),
                ))
            }
        };
        let (mu_s, mu_k, c_f) = (
            nonneg(self.mu_s, "mu_s")?,
            nonneg(self.mu_k, "mu_k")?,
            nonneg(self.c_f, "c_f")?,
        );
        if mu_s < mu_k {
            return Err(field_error(
                "mu_s",
                format!("expected μ_s ≥ μ_k = {mu_k}, got {mu_s}"),
            ));
        }
        if !(self.eps.is_finite() && self.eps > 0.0) {
            return Err(field_error(
                "eps",
                format!("expected a smoothing velocity > 0 m/s, got {}", self.eps),
            ));
        }
        if let Some(n) = self.normal_force {
            nonneg(n, "normal_force")?;
        }
        Ok(Friction {
            mu_s,
            mu_k,
            c_f,
            treatment: self.treatment,
            eps: self.eps,
            normal_force: self.normal_force,
            viscous: None,
            rolling_arm: 0.0,
        })
    }
}

impl Friction {
    /// The same friction with its coefficients on another scalar (their
    /// derivative parts zero): what a run on dual numbers takes.
    pub fn lift<E: Scalar>(&self) -> Friction<E> {
        Friction {
            mu_s: E::from(self.mu_s),
            mu_k: E::from(self.mu_k),
            c_f: E::from(self.c_f),
            treatment: self.treatment,
            eps: self.eps,
            normal_force: self.normal_force,
            viscous: self.viscous,
            rolling_arm: self.rolling_arm,
        }
    }

    /// No friction at all.
    pub fn none() -> Self {
        Friction {
            mu_s: 0.0,
            mu_k: 0.0,
            c_f: 0.0,
            treatment: Treatment::Smooth,
            eps: 1.0,
            normal_force: None,
            viscous: None,
            rolling_arm: 0.0,
        }
    }
}

impl<D: Scalar> Friction<D> {
    /// The magnitude part μ_k + (μ_s − μ_k) e^{−C_f|v|}. In a slip phase
    /// (`direction` = s) |v| is s·v where v is exactly 0 (a phase starting
    /// from rest), so the derivative parts a dual v carries there follow the
    /// phase's direction, not the sign bit of a zero; the value is the same.
    fn stribeck(&self, v: D, direction: Option<f64>) -> D {
        let speed = match direction {
            Some(s) if v.re() == 0.0 => v * s,
            _ => v.abs(),
        };
        (speed * (-self.c_f)).exp() * (self.mu_s - self.mu_k) + self.mu_k
    }

    /// sign(v) as the treatment has it: `direction` = ±1 during a slip
    /// phase, or None for the treatment's own (tanh for smooth, sign(0) = 0
    /// for paper).
    fn sign(&self, v: D, direction: Option<f64>) -> D {
        match direction {
            Some(s) => D::from(s),
            None => match self.treatment {
                Treatment::Smooth => crate::scalar::tanh(v / self.eps),
                _ => D::from(signum0(v.re())),
            },
        }
    }

    /// μ(v) (eq 20, or with its own viscous coefficient μ_v), with sign(v)
    /// fixed by `direction` during a slip phase, or else the treatment's own
    /// (tanh(v/ε) for smooth, sign(0) = 0 for paper).
    pub fn mu(&self, v: D, direction: Option<f64>) -> D {
        self.mu_with_sign(v, self.sign(v, direction), direction)
    }

    /// μ(v) for a sign(v) already worked out.
    fn mu_with_sign(&self, v: D, sign: D, direction: Option<f64>) -> D {
        let viscous = match self.viscous {
            Some(mu_v) => v * mu_v,
            None => v * self.mu_k,
        };
        sign * self.stribeck(v, direction) + viscous
    }

    /// The generalised friction force on the rotation q: −N(μ(v)·dx/dq +
    /// e·sign v), the sliding friction through the lever dx/dq and the
    /// rolling resistance torque directly.
    pub fn generalised_force(&self, v: D, direction: Option<f64>, normal: D, lever: D) -> D {
        // One sign for both terms (under smooth friction it is a tanh).
        let sign = self.sign(v, direction);
        let sliding = self.mu_with_sign(v, sign, direction) * normal * lever;
        if self.rolling_arm == 0.0 {
            -sliding
        } else {
            -(sliding + sign * normal * self.rolling_arm)
        }
    }

    /// The generalised force of a resistance that follows only the sign of
    /// the motion, −sign(v)·N·arm: the rail friction on the carrier, whose
    /// arm μ_r|dy_O/dq| the model supplies (sign as the treatment has it).
    pub fn signed_force(&self, v: D, direction: Option<f64>, normal: D, arm: D) -> D {
        -(self.sign(v, direction) * normal * arm)
    }

    /// The most resistance friction can offer at rest: N(μ_s|dx/dq| + e).
    pub fn static_limit(&self, normal: D, lever: D) -> D {
        normal.abs() * (lever.abs() * self.mu_s + self.rolling_arm)
    }

    /// Whether there is any friction.
    pub fn is_active(&self) -> bool {
        self.mu_s.re() > 0.0
            || self.mu_k.re() > 0.0
            || self.rolling_arm > 0.0
            || self.viscous.is_some_and(|v| v > 0.0)
    }
}

/// sign with sign(0) = 0, as the paper's eq 20.
pub fn signum0(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}
