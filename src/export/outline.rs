//! The cutting outline of a shape in millimetres: the polar curve sampled
//! adaptively so no chord strays more than a tolerance from it, closed by the
//! radial edge(s) of a shape that does not close, optionally offset for kerf.

use crate::error::{field_error, Result};
use crate::shape::{AnyShape, Shape};

const TAU: f64 = std::f64::consts::TAU;
/// Deepest bisection of one starting interval.
const MAX_DEPTH: usize = 24;
/// Starting intervals over the range.
const START_INTERVALS: usize = 64;
/// Most outline vertices an export may have (a 40 MB DXF).
pub const MAX_VERTICES: usize = 1_000_000;
/// The chord tolerance may not be finer than this fraction of the largest
/// radius (nor than 0.1 µm): below it the sampling only counts rounding.
pub const MIN_RELATIVE_TOLERANCE: f64 = 1e-6;

/// How the curve's two ends are joined.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Closure {
    /// R, R', R'' agree at both ends of a full turn.
    Closed,
    /// A full turn whose radii differ at the ends: a radial step joins them.
    Step,
    /// A sector of less than a turn: two radial edges meet at the axle.
    Sector,
}

/// The outline polygon (counter-clockwise, mm) and where it came from.
#[derive(Debug, Clone)]
pub struct Outline {
    /// Vertices in mm, counter-clockwise, not repeating the first.
    pub points: Vec<[f64; 2]>,
    /// Contact angle of each vertex on the curve (None off it: a sector's apex or its hub).
    pub angles: Vec<Option<f64>>,
    /// How the outline closes (a full turn or a sector's radial edges).
    pub closure: Closure,
    /// Largest chord deviation from the true curve, mm.
    pub tolerance_mm: f64,
}

/// A point of the curve in mm.
pub fn curve_point(shape: &AnyShape, theta: f64) -> [f64; 2] {
    let r = Shape::<f64>::radius(shape, theta).r * 1000.0;
    [r * theta.cos(), r * theta.sin()]
}

/// Distance from p to the segment a–b.
pub fn segment_distance(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len2 = dx * dx + dy * dy;
    let t = if len2 > 0.0 {
        (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    ((p[0] - a[0] - t * dx).powi(2) + (p[1] - a[1] - t * dy).powi(2)).sqrt()
}

/// Largest distance of the curve between θa and θb from their chord (checked at 7 interior points).
pub fn chord_deviation(shape: &AnyShape, a: f64, b: f64) -> f64 {
    let (pa, pb) = (curve_point(shape, a), curve_point(shape, b));
    (1..8)
        .map(|k| segment_distance(curve_point(shape, a + (b - a) * k as f64 / 8.0), pa, pb))
        .fold(0.0, f64::max)
}

fn refine(
    shape: &AnyShape,
    (a, b): (f64, f64),
    tolerance: f64,
    depth: usize,
    out: &mut Vec<f64>,
) -> Result<()> {
    if out.len() >= MAX_VERTICES {
        return Err(field_error(
            "tolerance",
            format!("the outline needs more than {MAX_VERTICES} vertices at a chord tolerance of {tolerance} mm; choose a larger one"),
        ));
    }
    if depth < MAX_DEPTH && chord_deviation(shape, a, b) > tolerance {
        let m = 0.5 * (a + b);
        refine(shape, (a, m), tolerance, depth + 1, out)?;
        refine(shape, (m, b), tolerance, depth + 1, out)
    } else {
        out.push(b);
        Ok(())
    }
}

/// The outline with chord deviation ≤ `tolerance_mm`.
pub fn outline(shape: &AnyShape, tolerance_mm: f64) -> Result<Outline> {
    if !(tolerance_mm.is_finite() && tolerance_mm > 0.0) {
        return Err(field_error(
            "tolerance",
            format!("expected a chord tolerance > 0 mm, got {tolerance_mm}"),
        ));
    }
    let domain = Shape::<f64>::domain(shape);
    let closure = if domain.closed {
        Closure::Closed
    } else if (domain.span() - TAU).abs() < 1e-9 {
        Closure::Step
    } else {
        Closure::Sector
    };
    let r_max = domain
        .grid(4096)
        .map(|t| Shape::<f64>::radius(shape, t).r * 1000.0)
        .fold(0.0, f64::max);
    let floor = (MIN_RELATIVE_TOLERANCE * r_max).max(1e-4);
    if tolerance_mm < floor {
        return Err(field_error(
            "tolerance",
            format!(
                "expected a chord tolerance ≥ {floor:.2e} mm (10⁻⁶ of the largest radius, {r_max:.1} mm), got {}",
                crate::error::short_number(tolerance_mm)
            ),
        ));
    }
    let mut angles = vec![domain.from];
    for k in 0..START_INTERVALS {
        let a = domain.from + domain.span() * k as f64 / START_INTERVALS as f64;
        let b = domain.from + domain.span() * (k + 1) as f64 / START_INTERVALS as f64;
        refine(shape, (a, b), tolerance_mm, 0, &mut angles)?;
    }
    if closure == Closure::Closed {
        angles.pop();
    }
    let mut points: Vec<[f64; 2]> = angles.iter().map(|t| curve_point(shape, *t)).collect();
    if let Some(i) = points
        .iter()
        .position(|p| !(p[0].is_finite() && p[1].is_finite()))
    {
        return Err(field_error(
            "",
            format!(
                "the outline is not finite at θ = {:.6} rad (R = {} m): the shape has a pole or a gap there and cannot be cut",
                angles[i],
                Shape::<f64>::radius(shape, angles[i]).r
            ),
        ));
    }
    let mut tags: Vec<Option<f64>> = angles.into_iter().map(Some).collect();
    if closure == Closure::Sector {
        points.push([0.0, 0.0]);
        tags.push(None);
    }
    Ok(Outline {
        points,
        angles: tags,
        closure,
        tolerance_mm,
    })
}

/// Signed area (mm²) of a polygon, positive counter-clockwise.
pub fn polygon_area(points: &[[f64; 2]]) -> f64 {
    let n = points.len();
    0.5 * (0..n)
        .map(|i| {
            let (a, b) = (points[i], points[(i + 1) % n]);
            a[0] * b[1] - b[0] * a[1]
        })
        .sum::<f64>()
}

/// The polygon offset outward by `d` mm (mitred, with the mitre capped at 4d).
pub fn offset(points: &[[f64; 2]], d: f64) -> Vec<[f64; 2]> {
    if d == 0.0 {
        return points.to_vec();
    }
    let n = points.len();
    let normal = |a: [f64; 2], b: [f64; 2]| {
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let len = (dx * dx + dy * dy).sqrt().max(1e-300);
        [dy / len, -dx / len]
    };
    (0..n)
        .map(|i| {
            let (prev, p, next) = (points[(i + n - 1) % n], points[i], points[(i + 1) % n]);
            let (n1, n2) = (normal(prev, p), normal(p, next));
            let (sx, sy) = (n1[0] + n2[0], n1[1] + n2[1]);
            let cos = 1.0 + n1[0] * n2[0] + n1[1] * n2[1];
            let scale = if cos > 1e-9 {
                (d / cos).min(4.0 * d / (sx * sx + sy * sy).sqrt().max(1e-9))
            } else {
                0.0
            };
            [p[0] + sx * scale, p[1] + sy * scale]
        })
        .collect()
}

/// Smallest radius of the curve, mm (on a fine grid).
pub fn min_radius_mm(shape: &AnyShape) -> f64 {
    Shape::<f64>::domain(shape)
        .grid(4096)
        .map(|t| Shape::<f64>::radius(shape, t).r * 1000.0)
        .fold(f64::MAX, f64::min)
}
