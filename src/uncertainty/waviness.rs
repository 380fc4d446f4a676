//! `cut.waviness`: a smooth random radius error, a normal random field on
//! the angle with a squared-exponential correlation.
//!
//! On the circle the kernel σ² Σₙ exp(−(Δ + 2πn)²/(2ℓ²)) has the Fourier
//! series ∝ 1 + 2 Σₖ exp(−k²ℓ²/2) cos kΔ, so the field is
//! δR(θ) = a₀ + Σₖ aₖ cos kθ + bₖ sin kθ with independent normal
//! coefficients, Var a₀ ∝ 1 and Var aₖ = Var bₖ ∝ exp(−k²ℓ²/2), scaled so
//! that Var δR(θ) = σ² at every angle. The series stops where the
//! harmonics' variance falls below 1e-6 of the mean's.

use super::limits::MAX_CUT_ERROR;
use crate::error::{field_error, Result};
use crate::spec::uncertainty::InputSpec;

/// Shortest correlation length accepted, rad (106 harmonics).
pub const MIN_CORRELATION_LENGTH: f64 = 0.05;

/// The validated waviness: σ, ℓ and each coefficient's variance.
#[derive(Debug, Clone, PartialEq)]
pub struct WavinessLaw {
    /// Standard deviation of the radius error at any angle, m.
    pub sigma: f64,
    /// Correlation length, rad.
    pub correlation_length: f64,
    /// Variance of a₀, a₁, b₁, a₂, b₂, …, m².
    pub variances: Vec<f64>,
}

impl WavinessLaw {
    /// Validate `cut.waviness`: σ in m (0 < σ ≤ 1 cm), a correlation length
    /// ≥ `MIN_CORRELATION_LENGTH`, no other distribution.
    pub fn build(spec: &InputSpec) -> Result<WavinessLaw> {
        if spec.distribution.is_some() || spec.half_width.is_some() || spec.relative {
            return Err(field_error(
                "distribution",
                "cut.waviness is a normal random field: give only sigma (m) and correlation_length (rad)",
            ));
        }
        let sigma = spec.sigma.ok_or_else(|| {
            field_error("sigma", "expected the radius error's standard deviation, m")
        })?;
        if !(sigma.is_finite() && sigma > 0.0 && sigma <= MAX_CUT_ERROR) {
            return Err(field_error(
                "sigma",
                format!(
                    "expected 0 < σ ≤ {} m, got {}",
                    MAX_CUT_ERROR,
                    crate::error::short_number(sigma)
                ),
            ));
        }
        let length = spec.correlation_length.ok_or_else(|| {
            field_error("correlation_length", "expected the correlation length, rad")
        })?;
        if !(length.is_finite() && length >= MIN_CORRELATION_LENGTH) {
            return Err(field_error(
                "correlation_length",
                format!(
                    "expected a correlation length ≥ {MIN_CORRELATION_LENGTH} rad, got {}",
                    crate::error::short_number(length)
                ),
            ));
        }
        Ok(WavinessLaw {
            sigma,
            correlation_length: length,
            variances: variances(sigma, length),
        })
    }

    /// Highest harmonic.
    pub fn harmonics(&self) -> usize {
        (self.variances.len() - 1) / 2
    }
}

/// The coefficients' variances for σ and ℓ (a₀'s, then aₖ's and bₖ's,
/// equal), so that Var a₀ + Σₖ Var aₖ = σ².
fn variances(sigma: f64, length: f64) -> Vec<f64> {
    let cut: f64 = 1e-6;
    let harmonics = ((-2.0 * cut.ln()).sqrt() / length).ceil().max(1.0) as usize;
    let weight = |k: usize| (-((k * k) as f64) * length * length / 2.0).exp();
    let total: f64 = 1.0 + 2.0 * (1..=harmonics).map(weight).sum::<f64>();
    let mut out = vec![sigma * sigma / total];
    for k in 1..=harmonics {
        let v = sigma * sigma * 2.0 * weight(k) / total;
        out.extend([v, v]);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_variances_sum_to_sigma_squared_and_fall_with_the_harmonic() {
        let v = variances(2e-4, 0.5);
        // Var δR(θ) = Var a₀ + Σₖ (Var aₖ cos² kθ + Var bₖ sin² kθ) = Var a₀ + Σₖ Var aₖ.
        let at_a_point: f64 = v[0] + v[1..].iter().step_by(2).sum::<f64>();
        assert!((at_a_point - 4e-8).abs() < 1e-20);
        // Var a_k ∝ 2 exp(−k²ℓ²/2): the ratio of harmonics 2 and 1.
        let ratio = v[3] / v[1];
        assert!((ratio - (-(4.0 - 1.0) * 0.25 / 2.0f64).exp()).abs() < 1e-12);
        // ℓ = 0.5 rad: 5.26/0.5 → 11 harmonics.
        assert_eq!(v.len(), 1 + 2 * 11);
    }
}
