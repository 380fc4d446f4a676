//! The norms the solver's phases share: a leaf, so that the loop and its
//! phases all import it and none imports another for them.

use nalgebra::DMatrix;

/// ½‖r‖².
pub fn half_norm2(r: &[f64]) -> f64 {
    0.5 * r.iter().map(|v| v * v).sum::<f64>()
}

/// The singular values of `m`, largest first, divided by the largest (all 0
/// for a zero matrix): how well each direction is determined.
pub fn relative_singular_values(m: &DMatrix<f64>) -> Vec<f64> {
    let mut s: Vec<f64> = m
        .clone()
        .svd(false, false)
        .singular_values
        .iter()
        .copied()
        .collect();
    s.sort_by(|a, b| b.total_cmp(a));
    let top = s.first().copied().unwrap_or(0.0);
    s.iter()
        .map(|v| if top > 0.0 { v / top } else { 0.0 })
        .collect()
}

/// √(mean r²), 0 for no residuals.
pub fn rms(r: &[f64]) -> f64 {
    if r.is_empty() {
        0.0
    } else {
        (2.0 * half_norm2(r) / r.len() as f64).sqrt()
    }
}

/// The Euclidean norm of a step.
pub(super) fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}
