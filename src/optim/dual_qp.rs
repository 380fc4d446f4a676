//! The dense dual active-set QP of Goldfarb & Idnani (1983, "A numerically
//! stable dual method for solving strictly convex quadratic programs"):
//! min ½dᵀHd + gᵀd s.t. g_i + G_i d ≥ 0, h + E d = 0, H positive definite.
//!
//! Why a dual method: it starts at the unconstrained minimum, the plain
//! damped step already factored, and adds the most broken row at a time,
//! keeping the multipliers of the working set ≥ 0. Each change of the
//! working set is one triangular solve pair with the Cholesky factor L of H
//! and a thin QR of the m active normals (O(n² + n m²)), and the objective
//! rises at every step, so no working set repeats: it ends in finitely many
//! steps, where a primal add/drop heuristic can cycle on the hundreds of
//! nearly parallel convexity rows of a fine spline.

use nalgebra::{DMatrix, DVector};

use super::constraints::Constraints;
use super::norms::norm;
use super::step::{DampedSystem, QpStep};

/// A row of the working set.
#[derive(Debug, Clone, Copy, PartialEq)]
enum WorkingRow {
    Equality(usize),
    Inequality(usize),
}

/// The working set: its rows, their normals scaled by L⁻¹ and their multipliers.
#[derive(Default)]
struct WorkingSet {
    rows: Vec<WorkingRow>,
    /// L⁻¹ nⱼ for each row j, the columns of W.
    scaled: Vec<DVector<f64>>,
    multipliers: Vec<f64>,
}

/// What adding a normal n⁺ to the working set would do.
struct Directions {
    /// L⁻¹ n⁺.
    scaled: DVector<f64>,
    /// The primal direction z = H⁻¹(I − N N*) n⁺ (the step that moves only
    /// the new row's value, keeping the working rows' values).
    primal: DVector<f64>,
    /// The dual direction r = N* n⁺ (how the working multipliers move).
    dual: DVector<f64>,
    /// zᵀn⁺ = ‖(I − W W⁺) L⁻¹n⁺‖², 0 when n⁺ depends on the working normals.
    curvature: f64,
}

impl WorkingSet {
    fn contains(&self, row: WorkingRow) -> bool {
        self.rows.contains(&row)
    }

    /// The primal and dual directions for normal n⁺, with H⁻¹ = L⁻ᵀL⁻¹:
    /// r = argmin ‖W r − L⁻¹n⁺‖ and z = L⁻ᵀ(L⁻¹n⁺ − W r).
    fn directions(&self, lower: &DMatrix<f64>, normal: &DVector<f64>) -> Option<Directions> {
        let scaled = lower.solve_lower_triangular(normal)?;
        let (dual, projected) = if self.scaled.is_empty() {
            (DVector::zeros(0), scaled.clone())
        } else {
            let w = DMatrix::from_columns(&self.scaled);
            let m = w.ncols();
            let qr = w.clone().qr();
            let mut qtw = scaled.clone();
            qr.q_tr_mul(&mut qtw);
            let dual = qr
                .r()
                .solve_upper_triangular(&qtw.rows(0, m).into_owned())?;
            let projected = &scaled - &w * &dual;
            (dual, projected)
        };
        let curvature = projected.norm_squared();
        // A normal within rounding of the working normals' span adds nothing;
        // n working normals span the whole space (a row added to them would
        // be dependent, however rounding makes it look).
        let spans = self.scaled.len() >= scaled.len();
        let curvature = if !spans && curvature > 1e-20 * scaled.norm_squared() {
            curvature
        } else {
            0.0
        };
        let primal = lower.tr_solve_lower_triangular(&projected)?;
        if !(primal.iter().all(|v| v.is_finite()) && dual.iter().all(|v| v.is_finite())) {
            return None;
        }
        Some(Directions {
            scaled,
            primal,
            dual,
            curvature,
        })
    }

    /// Move the working multipliers by −t·r.
    fn step_multipliers(&mut self, t: f64, dual: &DVector<f64>) {
        for (u, r) in self.multipliers.iter_mut().zip(dual.iter()) {
            *u -= t * r;
        }
    }

    fn push(&mut self, row: WorkingRow, scaled: DVector<f64>, multiplier: f64) {
        self.rows.push(row);
        self.scaled.push(scaled);
        self.multipliers.push(multiplier);
    }

    fn remove(&mut self, j: usize) {
        self.rows.remove(j);
        self.scaled.remove(j);
        self.multipliers.remove(j);
    }

    /// The largest t ≤ ∞ that keeps every working inequality's multiplier
    /// u − t r ≥ 0, and the row that reaches 0 there.
    fn partial_step(&self, dual: &DVector<f64>) -> (f64, Option<usize>) {
        let mut best = (f64::INFINITY, None);
        for (j, row) in self.rows.iter().enumerate() {
            if matches!(row, WorkingRow::Inequality(_)) && dual[j] > 0.0 {
                let t = self.multipliers[j].max(0.0) / dual[j];
                if t < best.0 {
                    best = (t, Some(j));
                }
            }
        }
        best
    }
}

/// Solve the step's QP exactly by the dual active-set method, without the
/// step cap ([`capped_dual_qp`] adds it). `None` (then the caller's
/// interior-point QP decides) when the linearised rows cannot all be met,
/// the equalities depend on each other, or the rounds run out (a numerical
/// breakdown).
pub fn dual_active_set_qp(system: &DampedSystem, c: &Constraints, tol: f64) -> Option<QpStep> {
    let x = system.solve_negative(&system.gradient);
    let mut solve = DualSolve {
        lower: system.lower(),
        c,
        tol: tol.max(1e-9) * 1e-3,
        rounds_left: 4 * (x.len() + c.ineq.len()) + 8,
        x,
        set: WorkingSet::default(),
    };
    solve.add_equalities()?;
    solve.add_inequalities()?;
    solve.x.iter().all(|v| v.is_finite()).then(|| solve.step())
}

/// The dual active-set method's state: the primal point, the working set,
/// and the rounds it may still take (a bound on the work).
struct DualSolve<'a> {
    /// The Cholesky factor of the damped system.
    lower: DMatrix<f64>,
    c: &'a Constraints,
    /// A row above −tol counts as met.
    tol: f64,
    rounds_left: usize,
    x: DVector<f64>,
    set: WorkingSet,
}

impl DualSolve<'_> {
    /// Phase 1: the equalities, each by a full step; their multipliers are free.
    fn add_equalities(&mut self) -> Option<()> {
        for k in 0..self.c.eq.len() {
            let normal = self.c.eq_jac.row(k).transpose();
            let dir = self.set.directions(&self.lower, &normal)?;
            if dir.curvature == 0.0 {
                return None;
            }
            let t = -(self.c.eq[k] + normal.dot(&self.x)) / dir.curvature;
            self.x.axpy(t, &dir.primal, 1.0);
            self.set.step_multipliers(t, &dir.dual);
            self.set.push(WorkingRow::Equality(k), dir.scaled, t);
        }
        Some(())
    }

    /// Phase 2: add the most broken inequality row until none is broken
    /// (`None` when the rows cannot all be met or the rounds run out).
    fn add_inequalities(&mut self) -> Option<()> {
        loop {
            let values = self.c.linearised_all(self.x.as_slice());
            let broken = values
                .iter()
                .enumerate()
                .filter(|(i, v)| **v < -self.tol && !self.set.contains(WorkingRow::Inequality(*i)))
                .min_by(|a, b| a.1.total_cmp(b.1));
            let Some((p, _)) = broken else {
                return Some(());
            };
            self.add_row(p)?;
        }
    }

    /// Goldfarb–Idnani's step for one violated row `p`: partial steps that
    /// drop the blocking rows, then the full step that makes `p` active.
    fn add_row(&mut self, p: usize) -> Option<()> {
        let normal = self.c.ineq_jac.row(p).transpose();
        let mut added = 0.0;
        loop {
            self.rounds_left = self.rounds_left.checked_sub(1)?;
            let dir = self.set.directions(&self.lower, &normal)?;
            let value = self.c.linearised_ineq(p, self.x.as_slice());
            if value >= -self.tol {
                // Met by the partial steps already: keep it only if it carries weight.
                if added > 0.0 && dir.curvature > 0.0 {
                    self.set.push(WorkingRow::Inequality(p), dir.scaled, added);
                }
                return Some(());
            }
            let (t_partial, blocking) = self.set.partial_step(&dir.dual);
            let t_full = if dir.curvature > 0.0 {
                -value / dir.curvature
            } else {
                f64::INFINITY
            };
            let t = t_partial.min(t_full);
            if !t.is_finite() {
                return None; // the linearised rows cannot all be met
            }
            if t_full.is_finite() {
                self.x.axpy(t, &dir.primal, 1.0);
            }
            self.set.step_multipliers(t, &dir.dual);
            added += t;
            if t_full <= t_partial {
                self.set.push(WorkingRow::Inequality(p), dir.scaled, added);
                return Some(());
            }
            self.set.remove(blocking?);
        }
    }

    /// Phase 3: the step and the multipliers by row kind.
    fn step(self) -> QpStep {
        let mut eq_multipliers = vec![0.0; self.c.eq.len()];
        let mut ineq_multipliers = Vec::new();
        for (row, u) in self.set.rows.iter().zip(&self.set.multipliers) {
            match *row {
                WorkingRow::Equality(k) => eq_multipliers[k] = *u,
                WorkingRow::Inequality(i) => ineq_multipliers.push((i, u.max(0.0))),
            }
        }
        QpStep {
            d: self.x.iter().copied().collect(),
            ineq_multipliers,
            eq_multipliers,
        }
    }
}

/// The QP with the step cap ‖d‖₂ ≤ Δ as well. The cap's KKT condition adds a
/// ridge μ·I to H, and ‖d(μ)‖ falls as μ grows (compare the optimality of
/// two ridges), so μ is found by a safeguarded secant on 1/‖d(μ)‖ − 1/Δ,
/// nearly linear in μ (Moré & Sorensen 1983), to within 5 % of Δ from
/// below. `None` when no ridge brings the step inside the cap (the
/// linearised rows lie beyond it) or the dual QP fails.
pub fn capped_dual_qp(
    system: &DampedSystem,
    c: &Constraints,
    tol: f64,
    max_step: f64,
) -> Option<QpStep> {
    let solve = |ridge: f64| -> Option<(QpStep, f64)> {
        let step = if ridge == 0.0 {
            dual_active_set_qp(system, c, tol)?
        } else {
            dual_active_set_qp(&system.with_ridge(ridge)?, c, tol)?
        };
        let size = norm(&step.d);
        Some((step, size))
    };
    let gap = |size: f64| 1.0 / size.max(1e-300) - 1.0 / max_step;
    let (first, size) = solve(0.0)?;
    if size <= max_step {
        return Some(first);
    }
    // Bracket: lo too long (gap < 0), hi inside the cap (gap ≥ 0).
    let scale = system.hessian.diagonal().amax().max(1e-300);
    let mut lo = Ridge {
        ridge: 0.0,
        gap: gap(size),
    };
    let mut ridge = (system.gradient.norm() / max_step).max(1e-6 * scale);
    let mut hi = loop {
        let (step, size) = solve(ridge)?;
        let at = Ridge {
            ridge,
            gap: gap(size),
        };
        if size <= max_step {
            break Inside { at, step, size };
        }
        lo = at;
        ridge *= 8.0;
        if ridge > 1e12 * scale {
            return None;
        }
    };
    for _ in 0..12 {
        if hi.size >= 0.95 * max_step {
            break;
        }
        let (a, b) = (lo.ridge, hi.at.ridge);
        let secant = a - lo.gap * (b - a) / (hi.at.gap - lo.gap);
        let ridge = secant.clamp(a + 0.05 * (b - a), b - 0.05 * (b - a));
        let (step, size) = solve(ridge)?;
        let at = Ridge {
            ridge,
            gap: gap(size),
        };
        if size <= max_step {
            hi = Inside { at, step, size };
        } else {
            lo = at;
        }
    }
    Some(hi.step)
}

/// A ridge μ tried and the gap 1/‖d(μ)‖ − 1/Δ it left.
#[derive(Clone, Copy)]
struct Ridge {
    ridge: f64,
    gap: f64,
}

/// A ridge whose step is inside the cap: the step and its length.
struct Inside {
    at: Ridge,
    step: QpStep,
    size: f64,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::optim::step::solve_qp;

    fn system(h: DMatrix<f64>, g: &[f64]) -> DampedSystem {
        let n = g.len();
        DampedSystem::new(
            &h,
            &DVector::from_column_slice(g),
            0.0,
            &DMatrix::identity(n, n),
        )
        .expect("positive definite")
    }

    fn rows(values: Vec<f64>, jac: DMatrix<f64>, n: usize) -> Constraints {
        Constraints {
            ineq: values,
            ineq_jac: jac,
            ..Constraints::none(n)
        }
    }

    /// A deterministic, well-spread sequence in (−1, 1).
    fn noise(k: usize) -> f64 {
        ((k as f64 * 0.618_033_988_75).fract() * 2.0 - 1.0) * 0.999
    }

    /// Hd + g = Gᵀz + Eᵀy, z ≥ 0, rows met, zᵢ(gᵢ + Gᵢd) = 0.
    fn assert_kkt(s: &DampedSystem, c: &Constraints, step: &QpStep, tol: f64) {
        let d = DVector::from_column_slice(&step.d);
        let mut lagrangian = &s.hessian * &d + &s.gradient;
        for &(i, z) in &step.ineq_multipliers {
            assert!(z >= 0.0);
            assert!(
                c.linearised_ineq(i, &step.d).abs() <= tol * (1.0 + z),
                "row {i} not active"
            );
            lagrangian -= c.ineq_jac.row(i).transpose() * z;
        }
        for (k, y) in step.eq_multipliers.iter().enumerate() {
            lagrangian -= c.eq_jac.row(k).transpose() * *y;
            assert!((c.eq[k] + c.eq_jac.row(k).dot(&d.transpose())).abs() <= tol);
        }
        assert!(
            lagrangian.amax() <= tol,
            "KKT residual {}",
            lagrangian.amax()
        );
        assert!(c.linearised_all(&step.d).iter().all(|v| *v >= -tol));
    }

    #[test]
    fn one_binding_bound_has_the_textbook_answer() {
        // min ½‖d‖² − 2d₁ − 2d₂ s.t. 1 − d₁ ≥ 0: d = (1, 2), z = 1.
        let s = system(DMatrix::identity(2, 2), &[-2.0, -2.0]);
        let c = rows(vec![1.0], DMatrix::from_row_slice(1, 2, &[-1.0, 0.0]), 2);
        let step = dual_active_set_qp(&s, &c, 1e-9).expect("solves");
        assert!((step.d[0] - 1.0).abs() < 1e-12 && (step.d[1] - 2.0).abs() < 1e-12);
        assert_eq!(step.ineq_multipliers.len(), 1);
        assert!((step.ineq_multipliers[0].1 - 1.0).abs() < 1e-12);
        assert_kkt(&s, &c, &step, 1e-10);
    }

    #[test]
    fn a_row_added_first_is_dropped_when_a_later_one_makes_it_slack() {
        // min ½‖d − (0, 4)‖² s.t. d₂ ≤ 1 (most broken, added first) and
        // 0.1d₁ + 0.9d₂ ≤ 0.61, whose own projection already keeps d₂ < 1:
        // the first row's multiplier would turn negative, so it is dropped.
        let s = system(DMatrix::identity(2, 2), &[0.0, -4.0]);
        let c = rows(
            vec![1.0, 0.61],
            DMatrix::from_row_slice(2, 2, &[0.0, -1.0, -0.1, -0.9]),
            2,
        );
        let step = dual_active_set_qp(&s, &c, 1e-9).expect("solves");
        let t = 2.99 / 0.82;
        assert!((step.d[0] + 0.1 * t).abs() < 1e-12, "{:?}", step.d);
        assert!((step.d[1] - (4.0 - 0.9 * t)).abs() < 1e-12, "{:?}", step.d);
        assert_eq!(step.ineq_multipliers.len(), 1);
        assert_eq!(step.ineq_multipliers[0].0, 1);
        assert!((step.ineq_multipliers[0].1 - t).abs() < 1e-12);
        assert_kkt(&s, &c, &step, 1e-10);
    }

    #[test]
    fn a_working_set_that_spans_the_space_takes_no_further_row() {
        // Two nearly parallel working normals in 2-D span the plane: a third
        // normal depends on them, though rounding in the ill-conditioned
        // projection leaves a residual (a row so added would make the working
        // set larger than the space, and its QR fail).
        let mut set = WorkingSet::default();
        let lower = DMatrix::identity(2, 2);
        set.push(
            WorkingRow::Inequality(0),
            DVector::from_vec(vec![1.0, 0.0]),
            1.0,
        );
        set.push(
            WorkingRow::Inequality(1),
            DVector::from_vec(vec![1.0, 3e-13]),
            1.0,
        );
        let dir = set
            .directions(&lower, &DVector::from_vec(vec![0.3, 0.7]))
            .expect("finite");
        assert_eq!(dir.curvature, 0.0);
        // And a solve whose last row depends on two active ones ends at its KKT point.
        let s = system(DMatrix::identity(2, 2), &[0.0, 0.0]);
        let c = rows(
            vec![-1.0, -1.0, -2.000_000_1e-3],
            DMatrix::from_row_slice(3, 2, &[1.0, 0.0, 0.0, 1.0, 1e-3, 1e-3]),
            2,
        );
        let step = dual_active_set_qp(&s, &c, 1e-9).expect("solves");
        assert_kkt(&s, &c, &step, 1e-9);
    }

    #[test]
    fn a_corner_keeps_both_rows() {
        // min ½‖d − (3, 0)‖² s.t. d₁ + d₂ ≤ 1, d₁ − d₂ ≤ 1: the corner (1, 0), z = (1, 1).
        let s = system(DMatrix::identity(2, 2), &[-3.0, 0.0]);
        let c = rows(
            vec![1.0, 1.0, 10.0],
            DMatrix::from_row_slice(3, 2, &[-1.0, -1.0, -1.0, 1.0, 0.0, -1.0]),
            2,
        );
        let step = dual_active_set_qp(&s, &c, 1e-9).expect("solves");
        assert!((step.d[0] - 1.0).abs() < 1e-12 && step.d[1].abs() < 1e-12);
        assert_eq!(step.ineq_multipliers.len(), 2);
        assert!(step
            .ineq_multipliers
            .iter()
            .all(|m| (m.1 - 1.0).abs() < 1e-12));
        assert_kkt(&s, &c, &step, 1e-10);
    }

    #[test]
    fn matches_the_interior_point_qp_on_many_nearly_parallel_rows() {
        // 24 variables, 300 rows in a narrow fan (like fine convexity rows)
        // and one equality: the exact answer and clarabel's agree.
        let n = 24;
        let mut a = DMatrix::from_fn(n, n, |i, j| noise(7 * i + 3 * j + 1));
        a += DMatrix::identity(n, n) * 3.0;
        let h = a.transpose() * &a;
        let g: Vec<f64> = (0..n).map(|j| 4.0 * noise(j + 100)).collect();
        let m = 300;
        let jac = DMatrix::from_fn(m, n, |i, j| {
            (if j % 5 == i % 5 { 1.0 } else { 0.0 }) + 0.05 * noise(i * n + j + 500)
        });
        let values: Vec<f64> = (0..m).map(|i| 0.2 + 0.1 * noise(i + 9000)).collect();
        let mut c = rows(values, jac, n);
        c.eq = vec![0.1];
        c.eq_jac = DMatrix::from_fn(1, n, |_, j| noise(j + 7000));
        let s = system(h, &g);
        let exact = dual_active_set_qp(&s, &c, 1e-9).expect("solves");
        assert!(!exact.ineq_multipliers.is_empty(), "some rows bind");
        assert_kkt(&s, &c, &exact, 1e-8);
        let all: Vec<usize> = (0..m).collect();
        let ipm = solve_qp(&s, &c, &all, 1e9, 1e6).expect("clarabel solves");
        let gap = exact
            .d
            .iter()
            .zip(&ipm.d)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(gap < 1e-5, "exact and interior-point steps differ by {gap}");
    }

    #[test]
    fn rows_that_cannot_all_hold_give_none() {
        // d₁ ≥ 1 and d₁ ≤ 0.
        let s = system(DMatrix::identity(2, 2), &[0.0, 0.0]);
        let c = rows(
            vec![-1.0, 0.0],
            DMatrix::from_row_slice(2, 2, &[1.0, 0.0, -1.0, 0.0]),
            2,
        );
        assert!(dual_active_set_qp(&s, &c, 1e-9).is_none());
    }

    #[test]
    fn the_cap_is_met_from_below_and_agrees_with_the_cone_qp() {
        // Unconstrained step (5, 5) with d₂ ≤ 4, capped at Δ = 2.
        let s = system(
            DMatrix::from_row_slice(2, 2, &[2.0, 0.5, 0.5, 1.0]),
            &[-12.5, -7.5],
        );
        let c = rows(vec![4.0], DMatrix::from_row_slice(1, 2, &[0.0, -1.0]), 2);
        let capped = capped_dual_qp(&s, &c, 1e-9, 2.0).expect("solves");
        let size = capped.d.iter().map(|v| v * v).sum::<f64>().sqrt();
        assert!((0.95 * 2.0..=2.0).contains(&size), "step {size}");
        let cone = solve_qp(&s, &c, &[0], 2.0, 1e6).expect("clarabel solves");
        let gap = capped
            .d
            .iter()
            .zip(&cone.d)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(gap < 0.1, "capped {:?} against cone {:?}", capped.d, cone.d);
        // Within the cap the capped QP is the plain one.
        let loose = capped_dual_qp(&s, &c, 1e-9, 100.0).expect("solves");
        let plain = dual_active_set_qp(&s, &c, 1e-9).expect("solves");
        assert_eq!(loose.d, plain.d);
    }
}
