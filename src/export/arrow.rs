//! The travel mark: an arrow along the rim, just inside the outline, that
//! points the way the contact runs round the rim as the part rolls. At the
//! contact that is the direction of travel (a point of the rim moving
//! counter-clockwise in the part's frame sits at the bottom moving forward),
//! whichever face of the plate is up, so the part cannot be mounted the
//! wrong way round.

use crate::shape::{AnyShape, Shape};

/// Which way the part rolls.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Travel {
    /// The contact angle rises, from the range's start to its end: for a
    /// shape designed from θ_i to θ_f (the default).
    #[default]
    Rising,
    /// The contact angle falls (such as KS1 on the paper's rig).
    Falling,
}

/// The arrow: its shaft (a polyline, ending at the tip) and its head (one
/// barb, the tip, the other barb), mm.
#[derive(Debug, Clone, PartialEq)]
pub struct Arrow {
    /// The shaft, from tail to tip.
    pub shaft: Vec<[f64; 2]>,
    /// Barb, tip, barb.
    pub head: [[f64; 2]; 3],
}

/// Points on the shaft.
const SHAFT_POINTS: usize = 24;
/// The arrow's share of a sector's angular range.
const SECTOR_SHARE: f64 = 0.4;
/// The arrow's angular length on a full turn, rad.
const TURN_SPAN: f64 = 0.8;

/// The arrow for a shape, set in from the rim by a fifth of the radius (at
/// most 8 mm), over the middle of its range, pointing the way of `travel`.
pub fn arrow(shape: &AnyShape, travel: Travel) -> Arrow {
    let domain = Shape::<f64>::domain(shape);
    let mid = 0.5 * (domain.from + domain.to);
    let span = (SECTOR_SHARE * domain.span()).min(TURN_SPAN);
    let (a, b) = match travel {
        Travel::Rising => (mid - 0.5 * span, mid + 0.5 * span),
        Travel::Falling => (mid + 0.5 * span, mid - 0.5 * span),
    };
    let at = |t: f64| {
        let rim = Shape::<f64>::radius(shape, t).r * 1000.0;
        let r = rim - (0.2 * rim).min(8.0);
        [r * t.cos(), r * t.sin()]
    };
    let shaft: Vec<[f64; 2]> = (0..=SHAFT_POINTS)
        .map(|k| at(a + (b - a) * k as f64 / SHAFT_POINTS as f64))
        .collect();
    let tip = shaft[SHAFT_POINTS];
    let before = shaft[SHAFT_POINTS - 1];
    let (dx, dy) = (tip[0] - before[0], tip[1] - before[1]);
    let len = dx.hypot(dy).max(1e-12);
    let (ux, uy) = (dx / len, dy / len);
    let rim = tip[0].hypot(tip[1]);
    let barb = (0.06 * rim).clamp(1.0, 4.0);
    // Barbs 25° either side of the way back from the tip.
    let (c, s) = (25f64.to_radians().cos(), 25f64.to_radians().sin());
    let side = |sign: f64| {
        let (bx, by) = (-ux * c - sign * uy * s, -uy * c + sign * ux * s);
        [tip[0] + barb * bx, tip[1] + barb * by]
    };
    Arrow {
        shaft,
        head: [side(1.0), tip, side(-1.0)],
    }
}
