//! A shape as it is cut: the nominal outline moved by a fabrication error,
//! an offset normal to itself (kerf and tool error) and a smooth waviness of
//! the radius. The errors are on the run's scalar, so a run can be
//! differentiated with respect to them (a tolerance analysis's sensitivities).

use super::curve::{Domain, Radius, Shape};
use crate::scalar::Scalar;

/// A smooth radius error δR(θ) = a₀ + Σₖ aₖ cos kθ + bₖ sin kθ, m: a
/// Fourier series of period 2π, so a closed shape stays closed.
#[derive(Debug, Clone, PartialEq)]
pub struct Waviness<D> {
    /// a₀, then aₖ, bₖ for k = 1, 2, …, m.
    pub coefficients: Vec<D>,
}

impl<D: Scalar> Waviness<D> {
    /// Highest harmonic k of these coefficients.
    pub fn harmonics(&self) -> usize {
        self.coefficients.len().saturating_sub(1) / 2
    }

    /// δR and its first three θ-derivatives at θ.
    pub fn at(&self, theta: D) -> Radius<D> {
        let c = &self.coefficients;
        let zero = D::zero();
        let mut out = Radius {
            r: c.first().copied().unwrap_or(zero),
            dr: zero,
            ddr: zero,
            dddr: zero,
        };
        for k in 1..=self.harmonics() {
            let (a, b) = (c[2 * k - 1], c[2 * k]);
            let kf = k as f64;
            let (sin, cos) = (theta * kf).sin_cos();
            // a cos + b sin, and its derivatives: each one a factor k and a quarter turn.
            let even = a * cos + b * sin;
            let odd = b * cos - a * sin;
            out.r += even;
            out.dr += odd * kf;
            out.ddr -= even * (kf * kf);
            out.dddr -= odd * (kf * kf * kf);
        }
        out
    }

    /// The same series with real coefficients (for event checks).
    fn real(&self) -> Waviness<f64> {
        Waviness {
            coefficients: self.coefficients.iter().map(|c| c.re()).collect(),
        }
    }
}

/// `base` as cut: R̃(θ) = R(θ) + d·√(R² + R'²)/R + δR(θ).
///
/// Moving a curve by d along its outward normal moves its polar radius by
/// d/sin ψ = d·√(R² + R'²)/R (eq 11's ψ) to first order in d; the error is
/// O(d²/ρ) with ρ the radius of curvature, under 1e-3 of d for a 0.3 mm
/// offset on a wheel whose tightest curvature is 3 cm. R̃''' leaves out the
/// offset term's S'''' (S = ln R), which is zero inside every piece of a
/// cubic spline in ln R; only d²θ/dt² of the exact model reads R'''.
pub struct Cut<'a, D> {
    /// The nominal outline.
    pub base: &'a dyn Shape<D>,
    /// The offset along the outward normal, m (negative: material removed).
    pub offset: D,
    /// The radius error, m (None: none).
    pub waviness: Option<&'a Waviness<D>>,
}

impl<D: Scalar> Cut<'_, D> {
    /// R̃ and its derivatives from the base's R and the errors.
    fn moved(base: Radius<D>, offset: D, waviness: Option<Radius<D>>) -> Radius<D> {
        let mut out = base;
        if offset.re() != 0.0 || D::NDERIV > 0 {
            let w = offset_term(&base);
            out.r += w.r * offset;
            out.dr += w.dr * offset;
            out.ddr += w.ddr * offset;
            out.dddr += w.dddr * offset;
        }
        if let Some(e) = waviness {
            out.r += e.r;
            out.dr += e.dr;
            out.ddr += e.ddr;
            out.dddr += e.dddr;
        }
        out
    }
}

/// w = √(1 + S'²) = √(R² + R'²)/R with S = ln R, and its θ-derivatives
/// (the third without S'''').
fn offset_term<D: Scalar>(r: &Radius<D>) -> Radius<D> {
    let s1 = r.dr / r.r;
    let s2 = r.ddr / r.r - s1 * s1;
    let s3 = r.dddr / r.r - s1 * r.ddr / r.r - s1 * s2 * 2.0;
    let w = (s1 * s1 + 1.0).sqrt();
    // w' = S'S''/w; w'' = (S''² + S'S''')/w − (S'S'')²/w³.
    let u = s1 * s2;
    let du = s2 * s2 + s1 * s3;
    let dw = u / w;
    let ddw = du / w - u * u / (w * w * w);
    // w''' = (3S''S''' + S'S'''')/w − 3u·u'/w³ + 3u³/w⁵, S'''' left out.
    let w3 = w * w * w;
    let dddw = s2 * s3 * 3.0 / w - u * du * 3.0 / w3 + u * u * u * 3.0 / (w3 * w * w);
    Radius {
        r: w,
        dr: dw,
        ddr: ddw,
        dddr: dddw,
    }
}

impl<D: Scalar> Shape<D> for Cut<'_, D> {
    fn domain(&self) -> Domain {
        self.base.domain()
    }

    fn radius(&self, theta: D) -> Radius<D> {
        let theta = self.domain().wrap(theta);
        let base = self.base.radius(theta);
        Self::moved(base, self.offset, self.waviness.map(|w| w.at(theta)))
    }

    fn radius_real(&self, theta: f64) -> Radius<f64> {
        let theta = self.domain().wrap(theta);
        let base = self.base.radius_real(theta);
        let waviness = self.waviness.map(|w| w.real().at(theta));
        Cut::<f64>::moved(base, self.offset.re(), waviness)
    }

    fn breakpoints(&self) -> Vec<f64> {
        self.base.breakpoints()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shape::FormulaShape;
    use num_dual::Dual64;

    fn formula(text: &str) -> FormulaShape {
        let e = crate::expr::Expr::parse(text, &["theta"]).unwrap();
        FormulaShape::new(e, 0.0, std::f64::consts::TAU)
    }

    #[test]
    fn an_offset_circle_is_a_larger_circle() {
        let circle = formula("0.05");
        let cut = Cut::<f64> {
            base: &circle,
            offset: 3e-4,
            waviness: None,
        };
        for theta in [0.0, 1.0, 4.0] {
            let r = cut.radius(theta);
            assert!((r.r - 0.0503).abs() < 1e-15 && r.dr.abs() < 1e-15 && r.ddr.abs() < 1e-15);
        }
    }

    #[test]
    fn a_log_spiral_offset_moves_the_radius_by_d_over_sin_psi() {
        // R = a e^{kθ}: sin ψ = 1/√(1 + k²) everywhere, so R̃ = R + d√(1 + k²).
        let k: f64 = 0.3;
        let spiral = formula("0.04*exp(0.3*theta)");
        let d: f64 = -2e-4;
        let cut = Cut::<f64> {
            base: &spiral,
            offset: d,
            waviness: None,
        };
        for theta in [0.5, 2.0, 5.0] {
            let r0 = 0.04 * (k * theta).exp();
            let r = Shape::<f64>::radius(&cut, theta);
            assert!((r.r - (r0 + d * (1.0 + k * k).sqrt())).abs() < 1e-15);
            assert!((r.dr - k * r0).abs() < 1e-15, "w' = 0 on a spiral");
        }
    }

    #[test]
    fn the_derivatives_are_the_derivatives_of_the_radius() {
        // R̃', R̃'' against central differences of R̃ and R̃' (R̃''' leaves
        // out S'''', which this formula's S has, so it is not compared).
        let shape = formula("0.05*exp(0.2*sin(theta)+0.1*cos(2*theta))");
        let waviness = Waviness::<f64> {
            coefficients: vec![1e-4, 2e-4, -1e-4, 5e-5, 3e-5],
        };
        let cut = Cut::<f64> {
            base: &shape,
            offset: 5e-4,
            waviness: Some(&waviness),
        };
        let h = 1e-5;
        for theta in [0.3, 2.2, 4.1] {
            let (a, b, c) = (
                cut.radius(theta - h),
                cut.radius(theta),
                cut.radius(theta + h),
            );
            assert!(((c.r - a.r) / (2.0 * h) - b.dr).abs() < 1e-9);
            assert!(((c.dr - a.dr) / (2.0 * h) - b.ddr).abs() < 1e-9);
            let real = cut.radius_real(theta);
            assert_eq!(real.r, b.r);
        }
    }

    #[test]
    fn the_offset_carries_its_derivative() {
        let shape = formula("0.05*exp(0.2*sin(theta))");
        let d = Dual64::from(1e-4).derivative();
        let cut = Cut {
            base: &shape,
            offset: d,
            waviness: None,
        };
        let theta = Dual64::from(1.3);
        let r = cut.radius(theta);
        let base = Shape::<f64>::radius(&shape, 1.3);
        let w = (base.r * base.r + base.dr * base.dr).sqrt() / base.r;
        assert!((r.r.eps - w).abs() < 1e-14);
    }
}
