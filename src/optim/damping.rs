//! The Levenberg–Marquardt damping: λ, Nielsen's growth factor ν, and the
//! metric that λ scales (Moré's running scale times the problem's metric).

use nalgebra::{DMatrix, DVector};

/// Most that λ falls after one very good step (ratio ≈ 1). Nielsen's rule
/// caps it at 3; the curvature-aware metric damps weakly determined, rough
/// directions hard, and a faster release reaches them sooner (recover_ks2
/// at 16/32/64 knots: 5/15/12 iterations, against 5/21/24 with 3).
const MAX_DAMPING_DROP: f64 = 30.0;
/// Smallest λ kept.
const MIN_DAMPING: f64 = 1e-12;

/// λ and what it multiplies: H = JᵀJ + λ·s·M.
#[derive(Debug, Clone)]
pub(super) struct Damping {
    /// λ, dimensionless (the scale s carries the residuals' units).
    pub lambda: f64,
    /// Nielsen's ν: the factor λ grows by at the next rejected step.
    growth: f64,
    /// The problem's metric M normalised to a largest diagonal entry of 1.
    unit_metric: DMatrix<f64>,
    /// s: the running max of diag(JᵀJ) (Moré 1978), so that λ is dimensionless.
    scale: f64,
    /// s·M, what λ multiplies.
    pub metric: DMatrix<f64>,
}

impl Damping {
    /// λ₀ in the metric M (normalised).
    pub fn new(lambda: f64, unit_metric: DMatrix<f64>) -> Self {
        let n = unit_metric.nrows();
        Damping {
            lambda,
            growth: 2.0,
            unit_metric,
            scale: 0.0,
            metric: DMatrix::identity(n, n),
        }
    }

    /// Raise the scale to the largest diagonal entry of JᵀJ (it never falls).
    pub fn rescale(&mut self, gauss_newton: &DMatrix<f64>) {
        let top = (0..gauss_newton.nrows())
            .map(|i| gauss_newton[(i, i)])
            .fold(self.scale, f64::max);
        self.scale = top.max(1e-300);
        self.metric = &self.unit_metric * self.scale;
    }

    /// A rejected step: λ ← λν, ν ← 2ν (Nielsen 1999).
    pub fn reject(&mut self) {
        self.lambda *= self.growth;
        self.growth *= 2.0;
    }

    /// An accepted step with gain ratio ρ: λ ← λ·max(1/30, 1 − (2ρ − 1)³), ν ← 2.
    pub fn accept(&mut self, ratio: f64) {
        let factor = MAX_DAMPING_DROP
            .recip()
            .max(1.0 - (2.0 * ratio - 1.0).powi(3));
        self.lambda = (self.lambda * factor).max(MIN_DAMPING);
        self.growth = 2.0;
    }

    /// ‖x‖ in the normalised metric M.
    pub fn norm(&self, x: &[f64]) -> f64 {
        let x = DVector::from_column_slice(x);
        x.dot(&(&self.unit_metric * &x)).max(0.0).sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nielsen_update_grows_on_rejection_and_falls_at_most_thirtyfold() {
        let mut d = Damping::new(1.0, DMatrix::identity(2, 2));
        d.reject();
        d.reject();
        assert_eq!(d.lambda, 8.0);
        d.accept(1.0);
        assert!((d.lambda - 8.0 / 30.0).abs() < 1e-15);
        d.reject();
        assert!((d.lambda - 16.0 / 30.0).abs() < 1e-15, "ν reset to 2");
        d.accept(0.0);
        assert!(
            (d.lambda - 32.0 / 30.0).abs() < 1e-15,
            "a poor step doubles λ"
        );
    }

    #[test]
    fn the_scale_is_the_running_max_of_the_diagonal() {
        let mut d = Damping::new(1.0, DMatrix::identity(2, 2));
        d.rescale(&DMatrix::from_row_slice(2, 2, &[4.0, 0.0, 0.0, 1.0]));
        d.rescale(&DMatrix::from_row_slice(2, 2, &[2.0, 0.0, 0.0, 3.0]));
        assert_eq!(d.metric[(0, 0)], 4.0);
        assert_eq!(d.norm(&[3.0, 4.0]), 5.0);
    }
}
