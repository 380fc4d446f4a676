//! Interpolating cubic splines, open (not-a-knot) or periodic.
//!
//! The second derivatives at the knots are a fixed linear map of the knot
//! values: a tridiagonal (open, not-a-knot ends eliminated) or cyclic
//! tridiagonal (periodic) system, factored once in f64 and solved in O(n) for
//! values of any scalar type, so a spline whose values are dual numbers is
//! differentiable in them (what inverse design needs) and a 4096-point shape
//! file costs no more per point than a 16-knot one.

use crate::error::{field_error, Result};
use crate::scalar::Scalar;

/// Largest number of knots accepted.
pub const MAX_KNOTS: usize = 4096;

/// A spline's value and first three derivatives at a point.
#[derive(Debug, Clone, Copy)]
pub struct SplinePoint<D> {
    /// S(x).
    pub value: D,
    /// S'(x).
    pub d1: D,
    /// S''(x).
    pub d2: D,
    /// S'''(x), constant on a piece.
    pub d3: D,
}

/// The knot layout of a spline and the map from knot values to second
/// derivatives; shared by every spline on the same knots.
#[derive(Debug, Clone)]
pub struct SplineBasis {
    knots: Vec<f64>,
    /// Period for a periodic spline (knots then cover [k0, k0 + period)).
    period: Option<f64>,
    /// second_derivatives = A⁻¹ B · values, A factored.
    curvature: Curvature,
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
        Ok(SplineBasis {
            knots: knots.to_vec(),
            period: None,
            curvature: Curvature::open(knots),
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
        Ok(SplineBasis {
            knots: knots.to_vec(),
            period: Some(period),
            curvature: Curvature::periodic(knots, period),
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

    /// Second derivatives at the knots for the given knot values, O(n).
    pub fn second_derivatives<D: Scalar>(&self, values: &[D]) -> Vec<D> {
        self.curvature.apply(values)
    }

    /// Interval index and its end knots for a (wrapped) abscissa.
    fn interval(&self, x: f64) -> (usize, f64, f64) {
        let n = self.knots.len();
        let i = match self.spacing {
            // The same piece the search finds: the last knot ≤ x (floor).
            Some(h) => {
                // Truncation is the floor here (guess > 0), without a libm
                // call on baseline x86-64; the loops below fix any rounding.
                let guess = (x - self.knots[0]) / h;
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
                let offset = x.re() - self.knots[0];
                if (0.0..p).contains(&offset) {
                    return x;
                }
                let turns = (offset / p).floor();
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

/// Right-hand side of S' continuity at knot i between widths hl and hr:
/// hl M_{i-1} + 2(hl+hr) M_i + hr M_{i+1} = 6[(y_{i+1}−y_i)/hr − (y_i−y_{i−1})/hl].
fn continuity_rhs<D: Scalar>(yl: D, y: D, yr: D, hl: f64, hr: f64) -> D {
    ((yr - y) * (1.0 / hr) - (y - yl) * (1.0 / hl)) * 6.0
}

/// A tridiagonal matrix factored once (Thomas algorithm, no pivoting: every
/// system here is diagonally dominant), solved for any scalar type.
#[derive(Debug, Clone)]
struct Thomas {
    sub: Vec<f64>,
    sup_scaled: Vec<f64>,
    inv_pivot: Vec<f64>,
}

impl Thomas {
    fn factor(sub: &[f64], diag: &[f64], sup: &[f64]) -> Thomas {
        let n = diag.len();
        let (mut sup_scaled, mut inv_pivot) = (vec![0.0; n], vec![0.0; n]);
        for i in 0..n {
            let pivot = diag[i]
                - if i > 0 {
                    sub[i] * sup_scaled[i - 1]
                } else {
                    0.0
                };
            inv_pivot[i] = 1.0 / pivot;
            if i + 1 < n {
                sup_scaled[i] = sup[i] * inv_pivot[i];
            }
        }
        Thomas {
            sub: sub.to_vec(),
            sup_scaled,
            inv_pivot,
        }
    }

    fn solve<D: Scalar>(&self, d: &mut [D]) {
        let n = d.len();
        for i in 0..n {
            if i > 0 {
                let prev = d[i - 1];
                d[i] -= prev * self.sub[i];
            }
            d[i] *= self.inv_pivot[i];
        }
        for i in (0..n.saturating_sub(1)).rev() {
            let next = d[i + 1];
            d[i] -= next * self.sup_scaled[i];
        }
    }
}

/// The factored system for the knots' second derivatives M.
#[derive(Debug, Clone)]
enum Curvature {
    /// Two knots: a straight piece.
    Linear,
    /// Open: the interior M_1..M_{n−2} from a tridiagonal system; with three
    /// knots natural ends (M_0 = M_2 = 0), with more not-a-knot ends, where a
    /// continuous third derivative at the second knot gives
    /// M_0 = ((h0+h1)M_1 − h0 M_2)/h1 (and likewise at the other end),
    /// substituted into the first and last interior rows, which stay
    /// diagonally dominant.
    Open {
        h: Vec<f64>,
        interior: Thomas,
        not_a_knot: bool,
    },
    /// Periodic: cyclic tridiagonal, by Sherman–Morrison on a tridiagonal
    /// factor (Numerical Recipes' `cyclic`): x = y − (v·y)/(1 + v·z) z.
    Periodic {
        h: Vec<f64>,
        core: Thomas,
        z: Vec<f64>,
        beta_over_gamma: f64,
        denominator: f64,
    },
}

impl Curvature {
    fn open(x: &[f64]) -> Curvature {
        let n = x.len();
        if n == 2 {
            return Curvature::Linear;
        }
        let h: Vec<f64> = x.windows(2).map(|w| w[1] - w[0]).collect();
        let m = n - 2;
        let (mut sub, mut diag, mut sup) = (vec![0.0; m], vec![0.0; m], vec![0.0; m]);
        for k in 0..m {
            let (hl, hr) = (h[k], h[k + 1]);
            sub[k] = hl;
            diag[k] = 2.0 * (hl + hr);
            sup[k] = hr;
        }
        let not_a_knot = n > 3;
        if not_a_knot {
            let (h0, h1) = (h[0], h[1]);
            diag[0] += h0 * (h0 + h1) / h1;
            sup[0] -= h0 * h0 / h1;
            let (p, q) = (h[n - 3], h[n - 2]);
            diag[m - 1] += q * (p + q) / p;
            sub[m - 1] -= q * q / p;
        }
        Curvature::Open {
            interior: Thomas::factor(&sub, &diag, &sup),
            h,
            not_a_knot,
        }
    }

    fn periodic(x: &[f64], period: f64) -> Curvature {
        let n = x.len();
        let h: Vec<f64> = (0..n)
            .map(|i| {
                if i + 1 < n {
                    x[i + 1] - x[i]
                } else {
                    x[0] + period - x[i]
                }
            })
            .collect();
        // Row i: h[i−1] M_{i−1} + 2(h[i−1]+h[i]) M_i + h[i] M_{i+1}, indices cyclic.
        let sub: Vec<f64> = (0..n).map(|i| h[(i + n - 1) % n]).collect();
        let sup: Vec<f64> = h.clone();
        let mut diag: Vec<f64> = (0..n).map(|i| 2.0 * (sub[i] + h[i])).collect();
        let (beta, alpha) = (sub[0], sup[n - 1]);
        let gamma = -diag[0];
        diag[0] -= gamma;
        diag[n - 1] -= alpha * beta / gamma;
        let core = Thomas::factor(&sub, &diag, &sup);
        let mut z = vec![0.0; n];
        z[0] = gamma;
        z[n - 1] = alpha;
        core.solve(&mut z);
        let beta_over_gamma = beta / gamma;
        Curvature::Periodic {
            denominator: 1.0 + z[0] + beta_over_gamma * z[n - 1],
            h,
            core,
            z,
            beta_over_gamma,
        }
    }

    fn apply<D: Scalar>(&self, y: &[D]) -> Vec<D> {
        let n = y.len();
        match self {
            Curvature::Linear => vec![D::zero(); n],
            Curvature::Open {
                h,
                interior,
                not_a_knot,
            } => {
                let mut m = vec![D::zero(); n];
                let mut d: Vec<D> = (1..n - 1)
                    .map(|i| continuity_rhs(y[i - 1], y[i], y[i + 1], h[i - 1], h[i]))
                    .collect();
                interior.solve(&mut d);
                m[1..n - 1].copy_from_slice(&d);
                if *not_a_knot {
                    let (h0, h1) = (h[0], h[1]);
                    m[0] = (m[1] * (h0 + h1) - m[2] * h0) * (1.0 / h1);
                    let (p, q) = (h[n - 3], h[n - 2]);
                    m[n - 1] = (m[n - 2] * (p + q) - m[n - 3] * q) * (1.0 / p);
                }
                m
            }
            Curvature::Periodic {
                h,
                core,
                z,
                beta_over_gamma,
                denominator,
            } => {
                let mut x: Vec<D> = (0..n)
                    .map(|i| {
                        let l = (i + n - 1) % n;
                        continuity_rhs(y[l], y[i], y[(i + 1) % n], h[l], h[i])
                    })
                    .collect();
                core.solve(&mut x);
                let fact = (x[0] + x[n - 1] * *beta_over_gamma) * (1.0 / *denominator);
                for (xi, zi) in x.iter_mut().zip(z) {
                    *xi -= fact * *zi;
                }
                x
            }
        }
    }
}

/// A cubic spline with values of scalar type `V`.
///
/// Each piece is kept as a polynomial in the offset u = x − x_i from its left
/// knot, S = c₀ + c₁u + c₂u² + c₃u³, so an evaluation is three short Horner
/// sums (this is the inner loop of every simulation of a designed shape).
#[derive(Debug, Clone)]
pub struct CubicSpline<V> {
    basis: std::sync::Arc<SplineBasis>,
    values: Vec<V>,
    /// Per piece: left knot, then c₀…c₃.
    pieces: Vec<(f64, [V; 4])>,
}

impl<V: Scalar> CubicSpline<V> {
    /// The spline through `values` at the basis' knots.
    pub fn new(basis: std::sync::Arc<SplineBasis>, values: Vec<V>) -> Self {
        let second = basis.second_derivatives(&values);
        let n = values.len();
        let count = if basis.period().is_some() {
            n
        } else {
            n.saturating_sub(1)
        };
        let pieces = (0..count)
            .map(|i| {
                let (_, x0, x1) = basis.interval(basis.knots()[i]);
                let j = (i + 1) % n;
                let h = x1 - x0;
                let (y0, y1, m0, m1) = (values[i], values[j], second[i], second[j]);
                // Taylor coefficients at x₀ of the piece through (y₀, y₁)
                // with second derivatives (m₀, m₁) at its ends.
                let c1 = (y1 - y0) * (1.0 / h) - (m0 * 2.0 + m1) * (h / 6.0);
                (x0, [y0, c1, m0 * 0.5, (m1 - m0) * (1.0 / (6.0 * h))])
            })
            .collect();
        CubicSpline {
            basis,
            values,
            pieces,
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
        let (i, _, _) = self.basis.interval(x.re());
        let (x0, c) = &self.pieces[i];
        let [c0, c1, c2, c3] = c.map(D::from);
        let u = x - *x0;
        let c3_3 = c3 * 3.0;
        SplinePoint {
            value: ((c3 * u + c2) * u + c1) * u + c0,
            d1: ((c3_3 * u) + c2 * 2.0) * u + c1,
            d2: (c3_3 * u + c2) * 2.0,
            d3: c3_3 * 2.0,
        }
    }
}

/// The spline's value, slope and curvature at fixed abscissae as linear
/// maps of the knot values: S(xᵢ) = (value · y)ᵢ, S'(xᵢ) = (d1 · y)ᵢ,
/// S''(xᵢ) = (d2 · y)ᵢ. Built once per knot layout and sample set, so
/// constraints on S, S' and S'' at many angles and their exact Jacobians
/// are matrix products.
#[derive(Debug, Clone)]
pub struct SampledBasis {
    /// Rows: abscissae; columns: knots.
    pub value: nalgebra::DMatrix<f64>,
    /// S' rows.
    pub d1: nalgebra::DMatrix<f64>,
    /// S'' rows.
    pub d2: nalgebra::DMatrix<f64>,
}

impl SampledBasis {
    /// The maps at `at` for splines on `basis` (column j: the spline
    /// through the j-th unit vector).
    pub fn new(basis: &std::sync::Arc<SplineBasis>, at: &[f64]) -> Self {
        let k = basis.knots().len();
        let mut value = nalgebra::DMatrix::zeros(at.len(), k);
        let (mut d1, mut d2) = (value.clone(), value.clone());
        for j in 0..k {
            let mut unit = vec![0.0; k];
            unit[j] = 1.0;
            let column = CubicSpline::new(basis.clone(), unit);
            for (i, &x) in at.iter().enumerate() {
                let s = column.eval(x);
                value[(i, j)] = s.value;
                d1[(i, j)] = s.d1;
                d2[(i, j)] = s.d2;
            }
        }
        SampledBasis { value, d1, d2 }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Arc;

    /// The second derivatives by a dense solve of the full system: the
    /// reference the O(n) solves must agree with.
    fn dense_second_derivatives(x: &[f64], period: Option<f64>, y: &[f64]) -> Vec<f64> {
        use nalgebra::{DMatrix, DVector};
        let n = x.len();
        let (mut a, mut b) = (DMatrix::zeros(n, n), DVector::zeros(n));
        let h = |i: usize| match period {
            Some(p) if i + 1 == n => x[0] + p - x[i],
            _ => x[i + 1] - x[i],
        };
        let rows: Vec<usize> = match period {
            Some(_) => (0..n).collect(),
            None => (1..n - 1).collect(),
        };
        for i in rows {
            let (l, r) = ((i + n - 1) % n, (i + 1) % n);
            let (hl, hr) = (h(l), h(i));
            a[(i, l)] += hl;
            a[(i, i)] += 2.0 * (hl + hr);
            a[(i, r)] += hr;
            b[i] = 6.0 * ((y[r] - y[i]) / hr - (y[i] - y[l]) / hl);
        }
        if period.is_none() {
            if n == 3 {
                a[(0, 0)] = 1.0;
                a[(2, 2)] = 1.0;
            } else {
                a[(0, 0)] = h(1);
                a[(0, 1)] = -(h(0) + h(1));
                a[(0, 2)] = h(0);
                let (p, q) = (h(n - 3), h(n - 2));
                a[(n - 1, n - 3)] = q;
                a[(n - 1, n - 2)] = -(p + q);
                a[(n - 1, n - 1)] = p;
            }
        }
        a.lu().solve(&b).unwrap().iter().copied().collect()
    }

    #[test]
    fn linear_time_solves_agree_with_a_dense_solve() {
        for n in [3usize, 4, 5, 9, 33] {
            // Uneven knots and rough values.
            let x: Vec<f64> = (0..n)
                .map(|i| i as f64 + 0.37 * ((i * 7) % 5) as f64 / 5.0)
                .collect();
            let y: Vec<f64> = (0..n).map(|i| ((i * 13) % 7) as f64 - 3.0).collect();
            let open = SplineBasis::open(&x).unwrap().second_derivatives(&y);
            let reference = dense_second_derivatives(&x, None, &y);
            for (a, b) in open.iter().zip(&reference) {
                assert!((a - b).abs() < 1e-9 * (1.0 + b.abs()), "open n = {n}");
            }
            let period = x[n - 1] - x[0] + 0.8;
            let periodic = SplineBasis::periodic(&x, period)
                .unwrap()
                .second_derivatives(&y);
            let reference = dense_second_derivatives(&x, Some(period), &y);
            for (a, b) in periodic.iter().zip(&reference) {
                assert!((a - b).abs() < 1e-9 * (1.0 + b.abs()), "periodic n = {n}");
            }
        }
    }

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

    #[test]
    fn sampled_basis_reproduces_the_spline() {
        for basis in [
            SplineBasis::periodic(&[0.0, 0.7, 1.9, 3.0, 4.4, 5.5], std::f64::consts::TAU).unwrap(),
            SplineBasis::open(&[0.0, 0.5, 1.5, 2.0, 3.5]).unwrap(),
        ] {
            let basis = Arc::new(basis);
            let n = basis.knots().len();
            let y: Vec<f64> = (0..n)
                .map(|i| (i as f64 * 1.3).sin() + 0.2 * i as f64)
                .collect();
            let at = [-0.3, 0.0, 0.35, 1.2, 2.9, 3.4, 6.1];
            let sampled = SampledBasis::new(&basis, &at);
            let spline = CubicSpline::new(basis.clone(), y.clone());
            let yv = nalgebra::DVector::from_vec(y);
            let (v, d1, d2) = (&sampled.value * &yv, &sampled.d1 * &yv, &sampled.d2 * &yv);
            for (i, &x) in at.iter().enumerate() {
                let s = spline.eval(x);
                assert!((v[i] - s.value).abs() < 1e-12, "S({x})");
                assert!((d1[i] - s.d1).abs() < 1e-12, "S'({x})");
                assert!((d2[i] - s.d2).abs() < 1e-12, "S''({x})");
            }
        }
    }
}
