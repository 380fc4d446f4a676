//! The θ range a run's contact swept: from its trajectory, and as bands on
//! a shape's domain for the plots and the report's outline.

use super::plots::{fold_onto, Band};
use crate::shape::Shape;
use crate::trajectory::TrajectoryRow;

/// What the legend calls the shaded θ range.
pub const SWEPT_LABEL: &str = "θ swept by the contact";

/// The contact angles a run swept, smallest and largest (rad, unwrapped).
pub fn swept(rows: &[TrajectoryRow]) -> Option<(f64, f64)> {
    let (from, to) = rows
        .iter()
        .map(|r| r.theta)
        .filter(|t| t.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), t| {
            (a.min(t), b.max(t))
        });
    (from <= to).then_some((from, to))
}

/// The swept ranges `arcs` (rad, unwrapped) as bands on `shape`'s domain.
pub fn swept_bands(shape: &dyn Shape<f64>, arcs: &[(f64, f64)]) -> Vec<Band> {
    let domain = shape.domain();
    arcs.iter()
        .flat_map(|(a, b)| fold_onto(&domain, *a, *b))
        .collect()
}
