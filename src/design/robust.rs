//! Robust design: the objective taken over samples of the problem's
//! uncertain inputs instead of the problem as written.
//!
//! The samples are drawn once and fixed through the solve (common random
//! numbers), so the objective is a smooth function of the shape wherever
//! the measure's weights do not switch. Each sample's loss is its squared
//! residual L_s = ½‖r_s‖² over every load case; the objective is Σ w_s L_s
//! with weights from the measure (OpenTURNS' otrobopt names the family):
//! - `mean`: w_s = 1/N, the samples' mean squared residual;
//! - `quantile` at level α: CVaR_α, the mean of the worst (1 − α)N losses
//!   (Rockafellar and Uryasev 2000: min over t of t + E[(L − t)₊]/(1 − α),
//!   whose minimiser puts weight 1/((1 − α)N) on the tail and a fraction
//!   on the sample at its edge);
//! - `worst`: the largest loss (the tail of one sample).
//!
//! The weights are found from the losses' real parts at each point and held
//! while differentiating: by Danskin's theorem that is the exact gradient of
//! the measure wherever the tail does not change. Residuals are the
//! samples' blocks times √(N w_s), so ½‖r‖² is N times the measure and the
//! Gauss–Newton machinery applies unchanged, and the RMS of the residual
//! vector is the measure's RMS √(Σ w_s ‖r_s‖²/n), n residuals a sample: the
//! solver's `rms_tolerance` applies to it.

use crate::error::{field_error, Result};
use crate::problem::Problem;
use crate::spec::error_unit::ErrorUnit;
use crate::spec::uncertainty::{Objective, RobustSpec};
use crate::uncertainty::Realisation;

/// Default samples of a robust objective.
pub const DEFAULT_SAMPLES: usize = 32;
/// Default level of the quantile objective.
pub const DEFAULT_LEVEL: f64 = 0.9;
/// A robust solve's stagnation stop unless the file sets one: 2 accepted
/// steps in a row each lowering the measure by under 0.1 %. The measure
/// itself is a sample's estimate, good to about 1/√N (18 % for 32
/// samples): decreases far below that are not worth a run of every sample.
pub const STAGNATION: crate::optim::Stagnation = crate::optim::Stagnation {
    steps: 2,
    fraction: 1e-3,
};
/// Most samples × load cases a robust objective runs per evaluation.
pub const MAX_RUNS: usize = 4096;

/// A validated robust objective.
#[derive(Debug, Clone)]
pub struct Robust {
    /// The measure.
    pub objective: Objective,
    /// CVaR's level α (`quantile`).
    pub level: f64,
    /// The fixed samples, applied.
    pub samples: Vec<Realisation<f64>>,
}

/// The section's robust objective, None for `nominal` (or no section):
/// the problem as written, results unchanged.
pub fn robust(
    problem: &Problem,
    spec: Option<&RobustSpec>,
    cases: usize,
) -> Result<Option<Robust>> {
    let Some(spec) = spec else {
        return Ok(None);
    };
    if spec.objective == Objective::Nominal {
        return Ok(None);
    }
    let uncertainty = problem.uncertainty.as_ref().ok_or_else(|| {
        field_error(
            "objective",
            format!(
                "the {} objective needs the problem's uncertainty section (inputs with distributions)",
                spec.objective.name()
            ),
        )
    })?;
    let level = spec.level.unwrap_or(DEFAULT_LEVEL);
    if spec.level.is_some() && spec.objective != Objective::Quantile {
        return Err(field_error(
            "level",
            "only the quantile objective takes a level",
        ));
    }
    if !(level.is_finite() && (0.0..1.0).contains(&level)) {
        return Err(field_error(
            "level",
            format!(
                "expected 0 ≤ level < 1, got {}",
                crate::error::short_number(level)
            ),
        ));
    }
    let n = spec.samples.unwrap_or(DEFAULT_SAMPLES);
    if n < 2 || n * cases.max(1) > MAX_RUNS {
        return Err(field_error(
            "samples",
            format!(
                "expected 2 or more samples, at most {MAX_RUNS} runs per evaluation in all (samples × {cases} load case(s)), got {n}"
            ),
        ));
    }
    // Set 2 of the section's samples: the robust objective's own, apart
    // from the analysis' (set 0) and the design report's fresh check (set 1).
    let samples = uncertainty
        .draw_n(n, 2)
        .iter()
        .map(|s| uncertainty.realise(s))
        .collect();
    Ok(Some(Robust {
        objective: spec.objective,
        level,
        samples,
    }))
}

/// What a robust design reports of its objective (summary.json `robust`).
#[derive(Debug, Clone, serde::Serialize)]
pub struct RobustReport {
    /// `mean`, `quantile` or `worst`.
    pub objective: &'static str,
    /// The measure, in words.
    pub measure: String,
    /// CVaR's level (`quantile` only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub level: Option<f64>,
    /// Samples the objective was taken over (fixed through the solve).
    pub samples: usize,
    /// Runs per objective evaluation (samples × load cases).
    pub runs_per_evaluation: usize,
    /// The measure's RMS error at the result, in the summary's `rms_unit`:
    /// what `rms` is for a robust design, and what the tolerance is met by.
    pub rms: f64,
    /// The RMS error of the problem as written (no input changed) at the result.
    pub nominal_rms: f64,
}

impl RobustReport {
    /// What the design was made for, as the terminal and the report both
    /// say it: the measure, its samples, its RMS and the problem as
    /// written's, in `unit` (the summary's `rms_unit`).
    pub fn describe(&self, unit: ErrorUnit) -> String {
        format!(
            "{} over {} samples of the uncertain inputs: RMS {} (the problem as written: {})",
            self.measure,
            self.samples,
            unit.describe(self.rms),
            unit.describe(self.nominal_rms)
        )
    }
}

impl Robust {
    /// Each sample's weight for losses `losses` (real parts): sums to 1.
    /// A NaN loss (a sample the model cannot roll) makes every weight NaN,
    /// so the point is rejected as a failed nominal run would be.
    pub fn weights(&self, losses: &[f64]) -> Vec<f64> {
        let n = losses.len();
        if losses.iter().any(|l| !l.is_finite()) {
            return vec![f64::NAN; n];
        }
        let tail = match self.objective {
            Objective::Nominal | Objective::Mean => return vec![1.0 / n as f64; n],
            Objective::Quantile => ((1.0 - self.level) * n as f64).max(1.0),
            Objective::Worst => 1.0,
        };
        cvar_weights(losses, tail)
    }

    /// The report of this objective at a result whose robust RMS is `rms`
    /// and nominal RMS `nominal_rms`, over `cases` load cases.
    pub fn report(&self, rms: f64, nominal_rms: f64, cases: usize) -> RobustReport {
        RobustReport {
            objective: self.objective.name(),
            measure: self.describe(),
            level: (self.objective == Objective::Quantile).then_some(self.level),
            samples: self.samples.len(),
            runs_per_evaluation: self.samples.len() * cases,
            rms,
            nominal_rms,
        }
    }

    /// The measure's name and level, in words.
    pub fn describe(&self) -> String {
        match self.objective {
            Objective::Quantile => format!(
                "CVaR at {} % (the mean of the worst {} % of the samples' squared errors)",
                self.level * 100.0,
                ((1.0 - self.level) * 100.0).round()
            ),
            Objective::Worst => "the worst sample's squared error".into(),
            _ => "the samples' mean squared error".into(),
        }
    }
}

/// Weights of the discrete CVaR with a tail of `tail` samples (1 ≤ tail ≤
/// n): 1/tail on the ⌊tail⌋ largest losses, the remainder on the next,
/// ties broken by index so the weights are a function of the losses.
fn cvar_weights(losses: &[f64], tail: f64) -> Vec<f64> {
    let n = losses.len();
    let tail = tail.min(n as f64);
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|a, b| losses[*b].total_cmp(&losses[*a]).then(a.cmp(b)));
    let mut w = vec![0.0; n];
    let mut left = tail;
    for i in order {
        if left <= 0.0 {
            break;
        }
        let share = left.min(1.0);
        w[i] = share / tail;
        left -= share;
    }
    w
}

#[cfg(test)]
mod tests {
    use super::*;

    fn robust(objective: Objective, level: f64) -> Robust {
        Robust {
            objective,
            level,
            samples: Vec::new(),
        }
    }

    #[test]
    fn cvar_weights_average_the_tail() {
        let losses = [1.0, 5.0, 3.0, 4.0, 2.0];
        // Tail of 2.5 samples: 5 and 4 whole, half of 3; mean of that tail.
        let w = cvar_weights(&losses, 2.5);
        assert_eq!(w, vec![0.0, 0.4, 0.2, 0.4, 0.0]);
        let cvar: f64 = w.iter().zip(losses).map(|(w, l)| w * l).sum();
        assert!((cvar - (5.0 + 4.0 + 1.5) / 2.5).abs() < 1e-15);
        // CVaR as Rockafellar–Uryasev's minimum over t of t + E[(L − t)+]/(1 − α).
        let alpha = 0.5;
        let ru = |t: f64| {
            t + losses.iter().map(|l| (l - t).max(0.0)).sum::<f64>() / (5.0 * (1.0 - alpha))
        };
        let best = (0..=400)
            .map(|k| ru(k as f64 / 80.0))
            .fold(f64::MAX, f64::min);
        assert!((best - cvar).abs() < 1e-12, "{best} {cvar}");
        assert_eq!(robust(Objective::Quantile, 0.5).weights(&losses), w);
    }

    #[test]
    fn the_measures_weigh_as_named() {
        let losses = [1.0, 5.0, 3.0, 4.0];
        assert_eq!(robust(Objective::Mean, 0.9).weights(&losses), vec![0.25; 4]);
        assert_eq!(
            robust(Objective::Worst, 0.9).weights(&losses),
            vec![0.0, 1.0, 0.0, 0.0]
        );
        // Level 0.9 of 4 samples: a tail of 0.4 sample is rounded up to one.
        assert_eq!(
            robust(Objective::Quantile, 0.9).weights(&losses),
            vec![0.0, 1.0, 0.0, 0.0]
        );
        assert!(robust(Objective::Mean, 0.9).weights(&[1.0, f64::NAN])[0].is_nan());
    }
}
