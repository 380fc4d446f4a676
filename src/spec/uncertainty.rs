//! The `uncertainty` section of a problem file, and the design's robust
//! objective (`design.uncertainty`).
//!
//! ```json
//! "uncertainty": {
//!   "inputs": [
//!     {"field": "setup.friction.mu_k", "distribution": "uniform", "half_width": 0.2, "relative": true},
//!     {"field": "load_scale", "distribution": "normal", "sigma": 0.1},
//!     {"field": "cut.offset", "distribution": "uniform", "half_width": 0.0003},
//!     {"field": "cut.waviness", "sigma": 0.0002, "correlation_length": 0.5}
//!   ],
//!   "samples": 64, "seed": 1, "sampling": "lhs"
//! }
//! ```

use serde::{Deserialize, Serialize};

/// The uncertain inputs of a problem and how they are sampled.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UncertaintySpec {
    /// The inputs, each a problem field with a distribution.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub inputs: Vec<InputSpec>,
    /// A calibration (`kinshape fit --json` output) whose estimates and
    /// covariance are taken as correlated normal inputs, path relative to
    /// the problem file.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub from_fit: Option<String>,
    /// Monte-Carlo samples (default 64).
    #[serde(default = "default_samples")]
    pub samples: usize,
    /// Seed of the sampling (default 0): the same seed, the same samples.
    #[serde(default)]
    pub seed: u64,
    /// How the samples fill the inputs' ranges (default Latin hypercube).
    #[serde(default)]
    pub sampling: Sampling,
}

fn default_samples() -> usize {
    64
}

/// How samples are drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Sampling {
    /// Latin hypercube: each input's range cut into `samples` equal-probability
    /// strata, one sample in each, the strata paired at random.
    #[default]
    Lhs,
    /// An Owen-scrambled Sobol sequence (low discrepancy; at most 256 dimensions).
    Sobol,
}

/// The shape of an input's distribution.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DistributionKind {
    /// Uniform over nominal ± `half_width`.
    Uniform,
    /// Normal about the nominal with standard deviation `sigma`.
    Normal,
}

/// One uncertain input as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InputSpec {
    /// The problem field (`setup.friction.mu_k`, `setup.carried[0].mass`,
    /// `start.theta`, `plate.thickness`, `load_scale`, `cut.offset`,
    /// `cut.waviness`, …).
    pub field: String,
    /// `uniform` or `normal` (`cut.waviness` is a normal random field and takes none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub distribution: Option<DistributionKind>,
    /// Half the uniform range, in the field's unit (or a fraction of its
    /// nominal value when `relative`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub half_width: Option<f64>,
    /// The standard deviation, in the field's unit (or a fraction of its
    /// nominal value when `relative`); for `cut.waviness`, of the radius error, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sigma: Option<f64>,
    /// Widths as fractions of the nominal value.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub relative: bool,
    /// `cut.waviness` only: the angle over which the radius error stays
    /// correlated, rad.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub correlation_length: Option<f64>,
}

/// What a design minimises when the problem has uncertain inputs
/// (`design.uncertainty`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobustSpec {
    /// `nominal` (default), `mean`, `quantile` or `worst`.
    #[serde(default)]
    pub objective: Objective,
    /// The quantile objective's level α: the mean of the worst 1 − α of the
    /// samples' squared errors (CVaR_α). Default 0.9.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub level: Option<f64>,
    /// Samples the objective is taken over, fixed through the solve
    /// (default 32).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub samples: Option<usize>,
}

/// A robust design's objective over the optimisation's samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Objective {
    /// The problem as written, the samples unused (results unchanged).
    #[default]
    Nominal,
    /// The samples' mean squared residual.
    Mean,
    /// CVaR at `level` of the samples' squared residuals: the mean of the worst tail.
    Quantile,
    /// The largest squared residual over the samples (minimax).
    Worst,
}

impl Objective {
    /// The name in problem files.
    pub fn name(self) -> &'static str {
        match self {
            Objective::Nominal => "nominal",
            Objective::Mean => "mean",
            Objective::Quantile => "quantile",
            Objective::Worst => "worst",
        }
    }
}
