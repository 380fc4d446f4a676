//! The hub: a sector's two radial edges meet at the axle, so an axle hole
//! there would cut through the outline (the part would have a notch, not a
//! hole). A boss of radius `hub` around the axle, joined to the outline,
//! gives the hole a wall: the apex is replaced by the radial edges stopping
//! at the hub's radius and the hub's arc round the rest of the turn. The hub
//! lies inside the smallest rolling radius, so it never meets the ground and
//! the rolling edge is unchanged (it adds area the design's plate model does
//! not count: see `Cut::hub_area`).
//!
//! Also here: the wall the axle hole would have, the smallest distance from
//! the hole's circle to the outline polygon, radial edges included.

use super::outline::{segment_distance, Closure, Outline};
use crate::error::{field_error, Result};

const TAU: f64 = std::f64::consts::TAU;
/// Fewest segments on the hub's arc.
const MIN_ARC_SEGMENTS: usize = 8;

/// Smallest distance from the axle (the origin) to the closed polygon, mm.
pub fn axle_distance(points: &[[f64; 2]]) -> f64 {
    let n = points.len();
    (0..n)
        .map(|i| segment_distance([0.0, 0.0], points[i], points[(i + 1) % n]))
        .fold(f64::MAX, f64::min)
}

/// Whether the outline's radial edges meet at the axle (a sector's apex).
pub fn needs_hub(outline: &Outline) -> bool {
    outline.closure == Closure::Sector
}

/// Points on the arc of radius `r` from angle `a` to `b` (b > a), both ends
/// included. The vertices sit just outside the circle so that every chord
/// touches it at its middle: the polygon never comes nearer the axle than
/// `r` (the wall is exact), and strays at most `tolerance` outside it.
pub fn arc(r: f64, a: f64, b: f64, tolerance: f64) -> Vec<[f64; 2]> {
    // A chord of angle Δ with vertices at r/cos(Δ/2) strays r/cos(Δ/2) − r ≤ tolerance.
    let step = 2.0 * (r / (r + tolerance)).acos();
    let n = (((b - a) / step).ceil() as usize).max(MIN_ARC_SEGMENTS);
    let vertex = r / (0.5 * (b - a) / n as f64).cos();
    (0..=n)
        .map(|k| {
            let t = a + (b - a) * k as f64 / n as f64;
            [vertex * t.cos(), vertex * t.sin()]
        })
        .collect()
}

/// The sector's outline with its apex replaced by a hub of radius `hub` mm:
/// the radial edges stop at the hub and its arc runs round the rest of the
/// turn. `rolling_min` is the curve's smallest radius: the hub must stay
/// inside it, or it would change the rolling edge.
pub fn with_hub(outline: &Outline, hub: f64, rolling_min: f64) -> Result<Outline> {
    if hub >= rolling_min {
        return Err(field_error(
            "hub_radius",
            format!(
                "a hub of radius {hub:.2} mm reaches the rolling edge (the shape's smallest radius is {rolling_min:.2} mm); choose a smaller hub or axle"
            ),
        ));
    }
    let curve: Vec<(usize, f64)> = outline
        .angles
        .iter()
        .enumerate()
        .filter_map(|(i, a)| a.map(|a| (i, a)))
        .collect();
    let (Some(&(_, from)), Some(&(_, to))) = (curve.first(), curve.last()) else {
        return Err(field_error("", "the outline has no curve to join a hub to"));
    };
    let mut points: Vec<[f64; 2]> = curve.iter().map(|(i, _)| outline.points[*i]).collect();
    let mut angles: Vec<Option<f64>> = curve.iter().map(|(_, a)| Some(*a)).collect();
    for p in arc(hub, to, from + TAU, outline.tolerance_mm) {
        points.push(p);
        angles.push(None);
    }
    Ok(Outline {
        points,
        angles,
        closure: outline.closure,
        tolerance_mm: outline.tolerance_mm,
    })
}

/// Refuse a hole whose wall (hole circle to outline) is under `min_wall` mm,
/// saying what the wall would be and what would mend it.
pub fn check_wall(
    wall: f64,
    hole_radius: f64,
    hub: f64,
    min_wall: f64,
    sector: bool,
) -> Result<()> {
    if hole_radius <= 0.0 || wall >= min_wall {
        return Ok(());
    }
    let diameter = 2.0 * hole_radius;
    if sector && hub <= 0.0 {
        return Err(field_error(
            "hub_radius",
            format!(
                "the shape's radial edges meet at the axle, so a Ø {diameter:.2} mm hole would leave a wall of {wall:.2} mm (it cuts through the outline); give a hub of radius ≥ {:.2} mm or no hole (axle diameter 0)",
                hole_radius + min_wall
            ),
        ));
    }
    let (field, mend) = if sector {
        (
            "hub_radius",
            format!("a hub of radius ≥ {:.2} mm", hole_radius + min_wall),
        )
    } else {
        ("axle_diameter", "a smaller axle".to_string())
    };
    Err(field_error(
        field,
        format!(
            "a Ø {diameter:.2} mm axle hole leaves a wall of {wall:.2} mm to the outline (at least {min_wall} mm needed); choose {mend}"
        ),
    ))
}
