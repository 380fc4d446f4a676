//! Composite Gauss–Legendre quadrature.

use crate::scalar::Scalar;

/// Nodes and weights of the n-point Gauss–Legendre rule on [-1, 1].
#[derive(Debug, Clone)]
pub struct GaussLegendre {
    nodes: Vec<f64>,
    weights: Vec<f64>,
}

impl GaussLegendre {
    /// The n-point rule, nodes found by Newton's method on P_n (exact to
    /// rounding for any n used here).
    pub fn new(n: usize) -> Self {
        let n = n.max(1);
        let mut nodes = vec![0.0; n];
        let mut weights = vec![0.0; n];
        for i in 0..n.div_ceil(2) {
            let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
            let mut derivative = 1.0;
            for _ in 0..100 {
                let (p, dp) = legendre(n, x);
                derivative = dp;
                let step = p / dp;
                x -= step;
                if step.abs() < 1e-16 {
                    break;
                }
            }
            let (_, dp) = legendre(n, x);
            derivative = if dp != 0.0 { dp } else { derivative };
            let w = 2.0 / ((1.0 - x * x) * derivative * derivative);
            nodes[i] = -x;
            nodes[n - 1 - i] = x;
            weights[i] = w;
            weights[n - 1 - i] = w;
        }
        GaussLegendre { nodes, weights }
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// Always false: a rule has at least one point.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// (node, weight) pairs mapped onto [a, b].
    pub fn on(&self, a: f64, b: f64) -> impl Iterator<Item = (f64, f64)> + '_ {
        let half = 0.5 * (b - a);
        let mid = 0.5 * (a + b);
        self.nodes
            .iter()
            .zip(&self.weights)
            .map(move |(x, w)| (mid + half * x, half * w))
    }

    /// ∫_a^b f with the limits themselves scalars (so the result is
    /// differentiable in them too).
    pub fn integrate<D: Scalar>(&self, a: D, b: D, mut f: impl FnMut(D) -> D) -> D {
        let half = (b - a) * 0.5;
        let mid = (a + b) * 0.5;
        let mut sum = D::zero();
        for (x, w) in self.nodes.iter().zip(&self.weights) {
            sum += f(mid + half * *x) * *w;
        }
        sum * half
    }
}

/// P_n(x) and P_n'(x) by the three-term recurrence.
fn legendre(n: usize, x: f64) -> (f64, f64) {
    let (mut p0, mut p1) = (1.0, x);
    if n == 0 {
        return (1.0, 0.0);
    }
    for k in 2..=n {
        let k = k as f64;
        let p2 = ((2.0 * k - 1.0) * x * p1 - (k - 1.0) * p0) / k;
        p0 = p1;
        p1 = p2;
    }
    let dp = n as f64 * (x * p1 - p0) / (x * x - 1.0);
    (p1, dp)
}

/// Panel edges over [from, to]: `panels` equal panels, split further at every
/// breakpoint strictly inside (where an integrand's derivatives jump).
pub fn panel_edges(from: f64, to: f64, panels: usize, breakpoints: &[f64]) -> Vec<f64> {
    let panels = panels.max(1);
    let mut edges: Vec<f64> = (0..=panels)
        .map(|k| from + (to - from) * k as f64 / panels as f64)
        .collect();
    let span = to - from;
    edges.extend(
        breakpoints
            .iter()
            .copied()
            .filter(|b| *b > from + 1e-12 * span && *b < to - 1e-12 * span),
    );
    edges.sort_by(|a, b| a.total_cmp(b));
    edges.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * span.abs().max(1.0));
    edges
}

/// Composite rule: ∫_from^to f over the given panel edges.
pub fn composite<D: Scalar>(rule: &GaussLegendre, edges: &[f64], mut f: impl FnMut(D) -> D) -> D {
    let mut sum = D::zero();
    for pair in edges.windows(2) {
        for (x, w) in rule.on(pair[0], pair[1]) {
            sum += f(D::from(x)) * w;
        }
    }
    sum
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_for_polynomials_up_to_degree_2n_minus_1() {
        for n in 1..12 {
            let rule = GaussLegendre::new(n);
            for degree in 0..(2 * n) {
                let got: f64 = rule
                    .on(0.0, 2.0)
                    .map(|(x, w)| w * x.powi(degree as i32))
                    .sum();
                let exact = 2f64.powi(degree as i32 + 1) / (degree as f64 + 1.0);
                assert!(
                    (got - exact).abs() < 1e-12 * exact.max(1.0),
                    "n={n} degree={degree}"
                );
            }
        }
    }
}
