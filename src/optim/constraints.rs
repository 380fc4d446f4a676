//! Constraint values and their Jacobians at one point.

use nalgebra::DMatrix;

/// A named block of inequality rows, for reporting which constraint binds.
#[derive(Debug, Clone, PartialEq)]
pub struct Group {
    /// What the rows constrain (`r_min`, `convex`, …).
    pub name: String,
    /// First row of the block in [`Constraints::ineq`].
    pub start: usize,
    /// Number of rows.
    pub len: usize,
}

impl Group {
    /// Whether inequality row `row` belongs to this group.
    pub fn contains(&self, row: usize) -> bool {
        row >= self.start && row < self.start + self.len
    }
}

/// g(p) ≥ 0 and h(p) = 0 at one point, with their Jacobians.
#[derive(Debug, Clone)]
pub struct Constraints {
    /// Inequality values g(p); met where ≥ 0.
    pub ineq: Vec<f64>,
    /// ∂g/∂p, one row per inequality.
    pub ineq_jac: DMatrix<f64>,
    /// Equality values h(p); met where 0.
    pub eq: Vec<f64>,
    /// ∂h/∂p, one row per equality.
    pub eq_jac: DMatrix<f64>,
    /// Named blocks of inequality rows.
    pub groups: Vec<Group>,
}

impl Constraints {
    /// No constraints at all, for `n` parameters.
    pub fn none(n: usize) -> Self {
        Constraints {
            ineq: Vec::new(),
            ineq_jac: DMatrix::zeros(0, n),
            eq: Vec::new(),
            eq_jac: DMatrix::zeros(0, n),
            groups: Vec::new(),
        }
    }

    /// Total violation Σ max(0, −g) + Σ |h| (the ℓ₁ merit's constraint term).
    pub fn violation(&self) -> f64 {
        self.ineq.iter().map(|g| (-g).max(0.0)).sum::<f64>()
            + self.eq.iter().map(|h| h.abs()).sum::<f64>()
    }

    /// Violation of the linearisation g + G d, h + E d after a step d.
    pub fn linearised_violation(&self, d: &[f64]) -> f64 {
        let ineq: f64 = self.linearised_all(d).iter().map(|v| (-v).max(0.0)).sum();
        let eq: f64 = (0..self.eq.len())
            .map(|i| (self.eq[i] + dot_row(&self.eq_jac, i, d)).abs())
            .sum();
        ineq + eq
    }

    /// g + G d for every inequality row at once (one pass over the
    /// column-major Jacobian, where row by row would stride through it).
    pub fn linearised_all(&self, d: &[f64]) -> Vec<f64> {
        let mut out = self.ineq.clone();
        if !out.is_empty() {
            let mut v = nalgebra::DVectorViewMut::from_slice(&mut out, self.ineq.len());
            v.gemv(
                1.0,
                &self.ineq_jac,
                &nalgebra::DVector::from_column_slice(d),
                1.0,
            );
        }
        out
    }

    /// g_i + G_i d.
    pub fn linearised_ineq(&self, i: usize, d: &[f64]) -> f64 {
        self.ineq[i] + dot_row(&self.ineq_jac, i, d)
    }

    /// The group inequality row `row` belongs to.
    pub fn group_of(&self, row: usize) -> &str {
        self.groups
            .iter()
            .find(|g| g.contains(row))
            .map_or("constraint", |g| g.name.as_str())
    }
}

fn dot_row(m: &DMatrix<f64>, i: usize, d: &[f64]) -> f64 {
    m.row(i).iter().zip(d).map(|(g, x)| g * x).sum()
}
