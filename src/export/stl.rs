//! A watertight binary STL of the plate extruded to a thickness, with the
//! axle hole. The polar outline is star-shaped about the axle, so the face
//! between outline and hole is triangulated by zipping the two rings
//! together in angle order.

use super::outline::Closure;
use super::Cut;

/// Points on the hole ring.
const HOLE_POINTS: usize = 256;

type Tri = [[f64; 3]; 3];

/// Face triangles (2D, counter-clockwise) between the outline and the hole ring.
fn face(cut: &Cut) -> Vec<[[f64; 2]; 3]> {
    let outer = &cut.cut_points;
    let r = cut.hole_radius;
    let angles: Vec<f64> = cut.outline.angles.iter().flatten().copied().collect();
    let (start, end) = (angles[0], angles[angles.len() - 1]);
    let mut tris = Vec::new();
    match cut.outline.closure {
        Closure::Sector => {
            // The curve's points and a hole arc over the same angles, zipped open.
            let curve: Vec<([f64; 2], f64)> = outer
                .iter()
                .zip(&cut.outline.angles)
                .filter_map(|(p, a)| a.map(|a| (*p, a)))
                .collect();
            let k = HOLE_POINTS.max(8);
            let arc: Vec<([f64; 2], f64)> = (0..=k)
                .map(|j| {
                    let a = start + (end - start) * j as f64 / k as f64;
                    ([r * a.cos(), r * a.sin()], a)
                })
                .collect();
            zip(&curve, &arc, false, &mut tris);
        }
        _ => {
            // Unwrapped angles from the start; a step's last point sits a full turn on.
            let mut curve: Vec<([f64; 2], f64)> = Vec::new();
            for (p, a) in outer.iter().zip(&cut.outline.angles) {
                curve.push((*p, a.unwrap_or(start)));
            }
            let k = HOLE_POINTS;
            let ring: Vec<([f64; 2], f64)> = (0..k)
                .map(|j| {
                    let a = start + std::f64::consts::TAU * (j as f64 + 0.5) / k as f64;
                    ([r * a.cos(), r * a.sin()], a)
                })
                .collect();
            zip(&curve, &ring, true, &mut tris);
        }
    }
    tris
}

/// Zip an outer and an inner chain, both in increasing angle; `cyclic`
/// closes both (the next of the last is the first, a turn on).
fn zip(
    outer: &[([f64; 2], f64)],
    inner: &[([f64; 2], f64)],
    cyclic: bool,
    tris: &mut Vec<[[f64; 2]; 3]>,
) {
    let turn = std::f64::consts::TAU;
    let (m, k) = (outer.len(), inner.len());
    let at = |chain: &[([f64; 2], f64)], i: usize| -> ([f64; 2], f64) {
        let n = chain.len();
        let (p, a) = chain[i % n];
        (p, a + turn * (i / n) as f64)
    };
    let (steps_o, steps_i) = if cyclic { (m, k) } else { (m - 1, k - 1) };
    let (mut i, mut j) = (0, 0);
    while i < steps_o || j < steps_i {
        let advance_outer =
            j >= steps_i || (i < steps_o && at(outer, i + 1).1 <= at(inner, j + 1).1);
        if advance_outer {
            tris.push([at(outer, i).0, at(outer, i + 1).0, at(inner, j).0]);
            i += 1;
        } else {
            tris.push([at(outer, i).0, at(inner, j + 1).0, at(inner, j).0]);
            j += 1;
        }
    }
}

/// Boundary loops of the face as directed edges with the material on the left.
fn boundary(tris: &[[[f64; 2]; 3]]) -> Vec<([f64; 2], [f64; 2])> {
    use std::collections::HashMap;
    let key = |p: [f64; 2]| (p[0].to_bits(), p[1].to_bits());
    type Key = ((u64, u64), (u64, u64));
    let mut count: HashMap<Key, ([f64; 2], [f64; 2])> = HashMap::new();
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
pub fn solid(cut: &Cut, thickness: f64) -> Vec<Tri> {
    let face = face(cut);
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
    out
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
