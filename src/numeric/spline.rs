//! Interpolating cubic splines, open (not-a-knot) or periodic.
//!
//! The second derivatives at the knots are a fixed linear map of the knot
//! values, so that map is computed once in f64 and applied to values of any
//! scalar type: a spline whose values are dual numbers is differentiable in
//! them, which is what inverse design needs.

use nalgebra::DMatrix;

use crate::error::{field_error, Result};
use crate::scalar::Scalar;

/// Largest number of knots accepted.
pub const MAX_KNOTS: usize = 4096;

/// A spline's value and first three derivatives at a point.
#[derive(Debug, Clone, Copy)]
pub struct SplinePoint<D> {
    pub value: D,
    pub d1: D,
    pub d2: D,
    pub d3: D,
}

/// The knot layout of a spline and the map from knot values to second
/// derivatives; shared by every spline on the same knots.
#[derive(Debug, Clone)]
pub struct SplineBasis {
    knots: Vec<f64>,
    /// Period for a periodic spline (knots then cover [k0, k0 + period)).
    period: Option<f64>,
    /// second_derivatives = curvature_map · values
    curvature_map: DMatrix<f64>,
    /// The spacing, when the knots are evenly spaced (with the period's
    /// wrap for a periodic spline): then a piece is found without search.
    spacing: Option<f64>,
}

/// The common spacing of `knots` (and of the wrap to `k0 + period`), if any.
fn even_spacing(knots: &[f64], period: Option<f64>) -> Option<f64> {
    let n = knots.len();
    let h = match period {
        Some(p) => p / n as f64,
        None => (knots[n - 1] - knots[0]) / (n - 1) as f64,
    };
    let even = knots
        .iter()
        .enumerate()
        .all(|(i, k)| (k - (knots[0] + h * i as f64)).abs() <= 1e-12 * h.abs().max(1.0));
    (even && h > 0.0).then_some(h)
}

impl SplineBasis {
    /// An open spline through strictly increasing `knots` (at least 2),
    /// not-a-knot ends (natural with 3 knots, linear with 2).
    pub fn open(knots: &[f64]) -> Result<Self> {
        check_knots(knots, 2)?;
        let map = open_map(knots);
        Ok(SplineBasis {
            knots: knots.to_vec(),
            period: None,
            curvature_map: map,
            spacing: even_spacing(knots, None),
        })
    }

    /// A periodic spline through `knots` in [k0, k0 + period), at least 3.
    pub fn periodic(knots: &[f64], period: f64) -> Result<Self> {
        check_knots(knots, 3)?;
        if !(period.is_finite() && knots[knots.len() - 1] < knots[0] + period) {
            return Err(field_error(
                "theta",
                format!("periodic knots must lie within one period ({period} rad) of the first"),
            ));
        }
        let map = periodic_map(knots, period);
        Ok(SplineBasis {
            knots: knots.to_vec(),
            period: Some(period),
            curvature_map: map,
            spacing: even_spacing(knots, Some(period)),
        })
    }

    /// The knots.
    pub fn knots(&self) -> &[f64] {
        &self.knots
    }

    /// The period, if periodic.
    pub fn period(&self) -> Option<f64> {
        self.period
    }

    /// Second derivatives at the knots for the given knot values.
    pub fn second_derivatives<D: Scalar>(&self, values: &[D]) -> Vec<D> {
        let n = self.knots.len();
        (0..n)
            .map(|i| {
                let mut sum = D::zero();
                for (j, v) in values.iter().enumerate() {
                    let a = self.curvature_map[(i, j)];
                    if a != 0.0 {
                        sum += *v * a;
                    }
                }
                sum
            })
            .collect()
    }

    /// Interval index and its end knots for a (wrapped) abscissa.
    fn interval(&self, x: f64) -> (usize, f64, f64) {
        let n = self.knots.len();
        let i = match self.spacing {
            // The same piece the search finds: the last knot ≤ x (floor).
            Some(h) => {
                let guess = ((x - self.knots[0]) / h).floor();
                let mut i = if guess.is_finite() && guess > 0.0 {
                    (guess as usize).min(n - 1)
                } else {
                    0
                };
                // Rounding at a knot: settle on the search's answer.
                while i + 1 < n && self.knots[i + 1] <= x {
                    i += 1;
                }
                while i > 0 && self.knots[i] > x {
                    i -= 1;
                }
                i
            }
            None => self.knots.partition_point(|k| *k <= x).saturating_sub(1),
        };
        match self.period {
            Some(p) => (
                i,
                self.knots[i],
                if i + 1 < n {
                    self.knots[i + 1]
                } else {
                    self.knots[0] + p
                },
            ),
            None => {
                let i = i.min(n - 2);
                (i, self.knots[i], self.knots[i + 1])
            }
        }
    }

    /// Map x into the base period (periodic), unchanged otherwise.
    pub fn wrap<D: Scalar>(&self, x: D) -> D {
        match self.period {
            Some(p) => {
                let turns = ((x.re() - self.knots[0]) / p).floor();
                if turns == 0.0 {
                    x
                } else {
                    x - p * turns
                }
            }
            None => x,
        }
    }
}

fn check_knots(knots: &[f64], min: usize) -> Result<()> {
    if knots.len() < min {
        return Err(field_error(
            "theta",
            format!("expected at least {min} points, got {}", knots.len()),
        ));
    }
    if knots.len() > MAX_KNOTS {
        return Err(field_error(
            "theta",
            format!("expected at most {MAX_KNOTS} points, got {}", knots.len()),
        ));
    }
    if let Some(i) = knots.iter().position(|k| !k.is_finite()) {
        return Err(field_error(
            format!("theta[{i}]"),
            "expected a finite angle in rad",
        ));
    }
    if let Some(i) = (1..knots.len()).find(|&i| knots[i] <= knots[i - 1]) {
        return Err(field_error(
            format!("theta[{i}]"),
            "expected angles in strictly increasing order",
        ));
    }
    Ok(())
}

/// Continuity of S' at knot i between intervals of widths hl (left) and hr:
/// hl M_{i-1} + 2(hl+hr) M_i + hr M_{i+1} = 6[(y_{i+1}-y_i)/hr − (y_i−y_{i−1})/hl].
fn continuity_row(
    a: &mut DMatrix<f64>,
    b: &mut DMatrix<f64>,
    row: usize,
    idx: [usize; 3],
    hl: f64,
    hr: f64,
) {
    let [l, c, r] = idx;
    a[(row, l)] += hl;
    a[(row, c)] += 2.0 * (hl + hr);
    a[(row, r)] += hr;
    b[(row, r)] += 6.0 / hr;
    b[(row, c)] -= 6.0 / hr + 6.0 / hl;
    b[(row, l)] += 6.0 / hl;
}

fn solve_map(a: DMatrix<f64>, b: DMatrix<f64>) -> DMatrix<f64> {
    a.lu()
        .solve(&b)
        .unwrap_or_else(|| DMatrix::zeros(b.nrows(), b.ncols()))
}

fn open_map(x: &[f64]) -> DMatrix<f64> {
    let n = x.len();
    let (mut a, mut b) = (DMatrix::zeros(n, n), DMatrix::zeros(n, n));
    if n == 2 {
        return DMatrix::zeros(2, 2);
    }
    let h: Vec<f64> = x.windows(2).map(|w| w[1] - w[0]).collect();
    for i in 1..n - 1 {
        continuity_row(&mut a, &mut b, i, [i - 1, i, i + 1], h[i - 1], h[i]);
    }
    if n == 3 {
        a[(0, 0)] = 1.0;
        a[(n - 1, n - 1)] = 1.0;
    } else {
        // Not-a-knot: S''' continuous at the second and the second-last knot.
        a[(0, 0)] = h[1];
        a[(0, 1)] = -(h[0] + h[1]);
        a[(0, 2)] = h[0];
        let (p, q) = (h[n - 3], h[n - 2]);
        a[(n - 1, n - 3)] = q;
        a[(n - 1, n - 2)] = -(p + q);
        a[(n - 1, n - 1)] = p;
    }
    solve_map(a, b)
}

fn periodic_map(x: &[f64], period: f64) -> DMatrix<f64> {
    let n = x.len();
    let (mut a, mut b) = (DMatrix::zeros(n, n), DMatrix::zeros(n, n));
    let h: Vec<f64> = (0..n)
        .map(|i| {
            if i + 1 < n {
                x[i + 1] - x[i]
            } else {
                x[0] + period - x[i]
            }
        })
        .collect();
    for i in 0..n {
        let left = (i + n - 1) % n;
        continuity_row(&mut a, &mut b, i, [left, i, (i + 1) % n], h[left], h[i]);
    }
    solve_map(a, b)
}

/// A cubic spline with values of scalar type `V`.
#[derive(Debug, Clone)]
pub struct CubicSpline<V> {
    basis: std::sync::Arc<SplineBasis>,
    values: Vec<V>,
    second: Vec<V>,
}

impl<V: Scalar> CubicSpline<V> {
    /// The spline through `values` at the basis' knots.
    pub fn new(basis: std::sync::Arc<SplineBasis>, values: Vec<V>) -> Self {
        let second = basis.second_derivatives(&values);
        CubicSpline {
            basis,
            values,
            second,
        }
    }

    /// The basis (knots, period).
    pub fn basis(&self) -> &SplineBasis {
        &self.basis
    }

    /// Knot values.
    pub fn values(&self) -> &[V] {
        &self.values
    }

    /// Value and derivatives at x (any scalar convertible from V).
    pub fn eval<D: Scalar + From<V>>(&self, x: D) -> SplinePoint<D> {
        let x = self.basis.wrap(x);
        let (i, x0, x1) = self.basis.interval(x.re());
        let j = (i + 1) % self.values.len();
        let h = x1 - x0;
        let (y0, y1) = (D::from(self.values[i]), D::from(self.values[j]));
        let (m0, m1) = (D::from(self.second[i]), D::from(self.second[j]));
        let a = (D::from(x1) - x) / h;
        let b = (x - x0) / h;
        let one = D::one();
        let value = a * y0 + b * y1 + ((a * a * a - a) * m0 + (b * b * b - b) * m1) * (h * h / 6.0);
        let d1 = (y1 - y0) / h - (a * a * 3.0 - one) * m0 * (h / 6.0)
            + (b * b * 3.0 - one) * m1 * (h / 6.0);
        let d2 = a * m0 + b * m1;
        let d3 = (m1 - m0) / h;
        SplinePoint { value, d1, d2, d3 }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Arc;

    #[test]
    fn open_spline_reproduces_cubics() {
        let x: Vec<f64> = vec![0.0, 0.3, 1.0, 1.4, 2.2, 3.0];
        let f = |t: f64| 1.0 - 2.0 * t + 0.5 * t * t - 0.3 * t * t * t;
        let s = CubicSpline::new(
            Arc::new(SplineBasis::open(&x).unwrap()),
            x.iter().map(|t| f(*t)).collect(),
        );
        for t in [0.1f64, 0.77, 1.9, 2.9] {
            let p = s.eval(t);
            assert!((p.value - f(t)).abs() < 1e-12);
            assert!((p.d3 + 1.8).abs() < 1e-10);
        }
    }

    #[test]
    fn even_knots_find_the_same_piece_as_the_search() {
        let period = 2.0 * std::f64::consts::PI;
        let x: Vec<f64> = (0..16).map(|i| period * i as f64 / 16.0).collect();
        let even = SplineBasis::periodic(&x, period).unwrap();
        assert!(even.spacing.is_some());
        let mut searched = even.clone();
        searched.spacing = None;
        let open = SplineBasis::open(&x).unwrap();
        let mut open_searched = open.clone();
        open_searched.spacing = None;
        for k in 0..2000 {
            let t = -0.5 + 7.5 * k as f64 / 1999.0;
            let t = if k % 7 == 0 { x[k % 16] } else { t };
            let w = even.wrap(t);
            assert_eq!(even.interval(w), searched.interval(w), "{t}");
            assert_eq!(open.interval(t), open_searched.interval(t), "{t}");
        }
        let uneven = SplineBasis::open(&[0.0, 0.3, 1.0, 1.4]).unwrap();
        assert!(uneven.spacing.is_none());
    }

    #[test]
    fn periodic_spline_of_cosine() {
        let n = 64;
        let period = 2.0 * std::f64::consts::PI;
        let x: Vec<f64> = (0..n).map(|i| period * i as f64 / n as f64).collect();
        let s = CubicSpline::new(
            Arc::new(SplineBasis::periodic(&x, period).unwrap()),
            x.iter().map(|t| t.cos()).collect(),
        );
        for t in [0.05f64, 1.0, 3.3, 6.2, 7.0, -1.0] {
            let p = s.eval(t);
            assert!((p.value - t.cos()).abs() < 1e-6, "{t}");
            assert!((p.d1 + t.sin()).abs() < 1e-4, "{t}");
        }
    }
}
