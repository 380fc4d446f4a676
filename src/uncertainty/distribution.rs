//! The distribution of an input's change ([`Law`]) and the normal quantile:
//! what the inputs hold and the sampling maps the unit cube through.

use statrs::distribution::{ContinuousCDF, Normal};

/// The distribution of one input's change.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Law {
    /// Uniform over ± `half_width`.
    Uniform {
        /// Half the range.
        half_width: f64,
    },
    /// Normal with standard deviation `sigma` about 0.
    Normal {
        /// The standard deviation.
        sigma: f64,
    },
}

impl Law {
    /// The change at probability `u` ∈ (0, 1) of the distribution.
    pub fn quantile(self, u: f64) -> f64 {
        match self {
            Law::Uniform { half_width } => half_width * (2.0 * u - 1.0),
            Law::Normal { sigma } => sigma * standard_normal_quantile(u),
        }
    }

    /// The standard deviation of the change.
    pub fn std(self) -> f64 {
        match self {
            Law::Uniform { half_width } => half_width / 3f64.sqrt(),
            Law::Normal { sigma } => sigma,
        }
    }

    /// The change a sensitivity is quoted for: one σ, or the half-width.
    pub fn swing(self) -> f64 {
        match self {
            Law::Uniform { half_width } => half_width,
            Law::Normal { sigma } => sigma,
        }
    }
}

/// The standard normal distribution's quantile at u ∈ (0, 1).
pub fn standard_normal_quantile(u: f64) -> f64 {
    let normal = Normal::new(0.0, 1.0).expect("a valid distribution");
    normal.inverse_cdf(u.clamp(1e-15, 1.0 - 1e-15))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_normal_quantile_is_the_inverse_of_the_cdf() {
        assert!(standard_normal_quantile(0.5).abs() < 1e-15);
        assert!((standard_normal_quantile(0.975) - 1.959_963_984_540_054).abs() < 1e-12);
        assert!((standard_normal_quantile(0.05) + 1.644_853_626_951_472_2).abs() < 1e-12);
    }
}
