//! A watertight binary STL of the plate extruded to a thickness, with the
//! axle hole (if any) as a closed inner boundary. The cut outline (a sector
//! with its hub included) is star-shaped about the axle, so the face between
//! outline and hole is triangulated by zipping the two rings together in
//! angle order; with no hole, by a fan from the axle.

use super::cut::Cut;
use crate::error::{field_error, Error, Result};

/// Fewest points on the hole ring (more when the chord tolerance needs them).
const HOLE_POINTS: usize = 256;
/// Points nearer the axle than this are the apex of a sector, mm.
const APEX: f64 = 1e-9;

type Tri = [[f64; 3]; 3];
type Ring = Vec<([f64; 2], f64)>;

/// Points on the hole ring of radius `r` mm whose chords stray at most
/// `tolerance` inside the circle.
pub fn hole_points(r: f64, tolerance: f64) -> usize {
    let step = 2.0 * (1.0 - (tolerance / r).min(1.0)).acos();
    HOLE_POINTS.max((std::f64::consts::TAU / step).ceil() as usize)
}

/// The outline's points with their polar angles unwrapped from the first,
/// apex points left out; an error where the angle runs back (the outline is
/// not star-shaped about the axle, and a plate cannot be zipped round it).
fn ring(points: &[[f64; 2]]) -> Result<Ring> {
    let mut out: Ring = Vec::with_capacity(points.len());
    for p in points.iter().filter(|p| p[0].hypot(p[1]) > APEX) {
        let raw = p[1].atan2(p[0]);
        let angle = match out.last() {
            None => raw,
            Some(&(_, prev)) => {
                let mut d = raw - prev.rem_euclid(std::f64::consts::TAU);
                d = (d + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
                    - std::f64::consts::PI;
                if d < -1e-9 {
                    return Err(turns_back(*p));
                }
                prev + d.max(0.0)
            }
        };
        out.push((*p, angle));
    }
    match (out.first(), out.last()) {
        (Some(first), Some(last)) if last.1 <= first.1 + std::f64::consts::TAU + 1e-9 => Ok(out),
        (_, Some(last)) => Err(turns_back(last.0)),
        _ => Err(field_error("", "the outline has no points off the axle")),
    }
}

fn turns_back(p: [f64; 2]) -> Error {
    field_error(
        "kerf",
        format!(
            "the cut outline turns back about the axle near ({:.3}, {:.3}) mm, so no plate can be made from it; a smaller kerf may help",
            p[0], p[1]
        ),
    )
}

/// Face triangles (2D, counter-clockwise) between the outline and the hole ring.
fn face(cut: &Cut) -> Result<Vec<[[f64; 2]; 3]>> {
    let outer = ring(&cut.cut_points)?;
    let mut tris = Vec::new();
    if cut.hole_radius <= 0.0 {
        // A fan from the axle, skipping the sector's apex.
        let pts = &cut.cut_points;
        for i in 0..pts.len() {
            let (a, b) = (pts[i], pts[(i + 1) % pts.len()]);
            if a[0].hypot(a[1]) > APEX && b[0].hypot(b[1]) > APEX {
                tris.push([[0.0, 0.0], a, b]);
            }
        }
        return Ok(tris);
    }
    let start = outer[0].1;
    let r = cut.hole_radius;
    let k = hole_points(r, cut.outline.tolerance_mm);
    let inner: Ring = (0..k)
        .map(|j| {
            let a = start + std::f64::consts::TAU * (j as f64 + 0.5) / k as f64;
            ([r * a.cos(), r * a.sin()], a)
        })
        .collect();
    zip(&outer, &inner, &mut tris);
    Ok(tris)
}

/// Zip an outer and an inner ring, both in increasing angle over one turn
/// (the next of the last is the first, a turn on).
fn zip(outer: &[([f64; 2], f64)], inner: &[([f64; 2], f64)], tris: &mut Vec<[[f64; 2]; 3]>) {
    let turn = std::f64::consts::TAU;
    let (m, k) = (outer.len(), inner.len());
    let at = |chain: &[([f64; 2], f64)], i: usize| -> ([f64; 2], f64) {
        let n = chain.len();
        let (p, a) = chain[i % n];
        (p, a + turn * (i / n) as f64)
    };
    let (mut i, mut j) = (0, 0);
    while i < m || j < k {
        let advance_outer = j >= k || (i < m && at(outer, i + 1).1 <= at(inner, j + 1).1);
        if advance_outer {
            tris.push([at(outer, i).0, at(outer, i + 1).0, at(inner, j).0]);
            i += 1;
        } else {
            tris.push([at(outer, i).0, at(inner, j + 1).0, at(inner, j).0]);
            j += 1;
        }
    }
}

/// Boundary loops of the face as directed edges with the material on the left,
/// in a fixed order (a BTreeMap: the same outline gives the same file, byte
/// for byte, run after run).
fn boundary(tris: &[[[f64; 2]; 3]]) -> Vec<([f64; 2], [f64; 2])> {
    use std::collections::BTreeMap;
    let key = |p: [f64; 2]| (p[0].to_bits(), p[1].to_bits());
    type Key = ((u64, u64), (u64, u64));
    let mut count: BTreeMap<Key, ([f64; 2], [f64; 2])> = BTreeMap::new();
    for t in tris {
        for e in 0..3 {
            let (a, b) = (t[e], t[(e + 1) % 3]);
            if count.remove(&(key(b), key(a))).is_none() {
                count.insert((key(a), key(b)), (a, b));
            }
        }
    }
    count.into_values().collect()
}

/// The solid's triangles (mm).
pub fn solid(cut: &Cut, thickness: f64) -> Result<Vec<Tri>> {
    let face = face(cut)?;
    let lift = |p: [f64; 2], z: f64| [p[0], p[1], z];
    let mut out = Vec::with_capacity(face.len() * 4);
    for t in &face {
        out.push([
            lift(t[0], thickness),
            lift(t[1], thickness),
            lift(t[2], thickness),
        ]);
        out.push([lift(t[0], 0.0), lift(t[2], 0.0), lift(t[1], 0.0)]);
    }
    for (a, b) in boundary(&face) {
        // Material on the left of a→b: the wall faces right, outward.
        out.push([lift(a, 0.0), lift(b, 0.0), lift(b, thickness)]);
        out.push([lift(a, 0.0), lift(b, thickness), lift(a, thickness)]);
    }
    Ok(out)
}

/// Binary STL bytes.
pub fn stl_bytes(tris: &[Tri], name: &str) -> Vec<u8> {
    let mut out = Vec::with_capacity(84 + 50 * tris.len());
    let mut header = format!("kinshape {name}").into_bytes();
    header.resize(80, b' ');
    out.extend_from_slice(&header);
    out.extend_from_slice(&(tris.len() as u32).to_le_bytes());
    for t in tris {
        let (u, v) = (
            [t[1][0] - t[0][0], t[1][1] - t[0][1], t[1][2] - t[0][2]],
            [t[2][0] - t[0][0], t[2][1] - t[0][1], t[2][2] - t[0][2]],
        );
        let n = [
            u[1] * v[2] - u[2] * v[1],
            u[2] * v[0] - u[0] * v[2],
            u[0] * v[1] - u[1] * v[0],
        ];
        let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt().max(1e-300);
        for c in n {
            out.extend_from_slice(&((c / len) as f32).to_le_bytes());
        }
        for p in t {
            for c in p {
                out.extend_from_slice(&(*c as f32).to_le_bytes());
            }
        }
        out.extend_from_slice(&0u16.to_le_bytes());
    }
    out
}
