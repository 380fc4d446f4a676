//! Phase: try one step. Add the geodesic acceleration where it helps,
//! repair the constraints' curvature by a second-order correction, evaluate,
//! and judge the step on the ℓ₁ merit against the model's prediction.

use nalgebra::{DMatrix, DVector};

use super::candidate::{Direction, Trial};
use super::constraints::Constraints;
use super::norms::{half_norm2, norm};
use super::state::{Solver, State};

/// Finite-difference step (in units of v) for the second directional derivative.
const PROBE: f64 = 0.1;

/// The step planned from a direction: v, or v + ½a with the acceleration,
/// and the model's residuals after it.
struct Planned {
    s: Vec<f64>,
    model_r: DVector<f64>,
    accelerated: bool,
}

impl Solver<'_> {
    /// Try p + s, s = v (+ ½a), and judge it on the merit function; `None`
    /// when the acceleration's probe could not be evaluated.
    pub(super) fn try_step(&mut self, state: &State, dir: &Direction) -> Option<Trial> {
        let planned = self.plan(state, dir)?;
        let (s, p, c) = self.corrected(state, dir, &planned.s);
        let at = &state.current;
        // The model judges the step as planned; the correction only repairs
        // the constraints' curvature (the usual SOC convention).
        let sv = DVector::from_column_slice(&planned.s);
        let predicted_objective =
            0.5 * planned.model_r.norm_squared() + 0.5 * sv.dot(&(&*state.second_order() * &sv));
        // A Jacobian pass gives the residuals too: when the last step was
        // taken at once (this one probably will be) and the target is not
        // predicted to be reached (no Jacobian needed then), evaluate the
        // trial as the next linearisation.
        let predicted_rms = (2.0 * predicted_objective / at.r.len().max(1) as f64).sqrt();
        let speculate = state.took_first_trial
            && (predicted_rms > 1.5 * self.settings.rms_tolerance || self.settings.noise > 0.0);
        let (r, jac) = if speculate {
            let (r, jac) = self.linearise(&p);
            (r, Some(jac))
        } else {
            (self.residuals(&p), None)
        };
        let objective = half_norm2(&r);
        let finite = objective.is_finite() && c.ineq.iter().chain(&c.eq).all(|v| v.is_finite());
        let merit = if finite {
            objective + state.penalty * c.violation()
        } else {
            f64::INFINITY
        };
        let predicted = at.objective - predicted_objective
            + state.penalty
                * (at.constraints.violation() - at.constraints.linearised_violation(&planned.s));
        let actual = state.merit() - merit;
        let ratio = if predicted > 0.0 {
            actual / predicted
        } else {
            -1.0
        };
        Some(Trial {
            size: norm(&s),
            p,
            r,
            jac,
            objective,
            ratio,
            predicted_objective,
            accelerated: planned.accelerated,
        })
    }

    /// v, with ½a added where the valley does not bend faster than the step
    /// can follow (Transtrum & Sethna's 2|a| ≤ α|v|, in the damping metric),
    /// the linearised rows stay met and the cap holds. Otherwise the plain
    /// step is tried instead of damping at once: it is often accepted
    /// (recover_ks2 at 32 knots: 14 iterations, against 15 when such
    /// steps were rejected outright).
    fn plan(&mut self, state: &State, dir: &Direction) -> Option<Planned> {
        let at = &state.current;
        let v = DVector::from_column_slice(&dir.v);
        let mut planned = Planned {
            s: dir.v.clone(),
            model_r: DVector::from_column_slice(&at.r) + &at.jacobian * &v,
            accelerated: false,
        };
        if !self.settings.geodesic_acceleration || dir.qp || dir.backtrack.is_some() {
            return Some(planned);
        }
        let (a, r_vv) = self.acceleration(state, dir)?;
        let follows = 2.0 * state.damping.norm(&a)
            <= self.settings.acceleration_ratio * state.damping.norm(&dir.v);
        let with: Vec<f64> = dir.v.iter().zip(&a).map(|(v, a)| v + 0.5 * a).collect();
        let c = &at.constraints;
        let keeps = (0..c.ineq.len()).all(|i| {
            c.linearised_ineq(i, &with) >= -self.settings.feasibility_tolerance * 1e-3
                || c.ineq[i] < 0.0
        });
        if follows && keeps && norm(&with) <= self.settings.max_step {
            planned.model_r += 0.5 * (&at.jacobian * DVector::from_column_slice(&a) + r_vv);
            planned.s = with;
            planned.accelerated = true;
        }
        Some(planned)
    }

    /// The geodesic acceleration a = −H⁻¹Jᵀr_vv along v, with r_vv from one
    /// residual evaluation; `None` if the probe is not finite.
    fn acceleration(&mut self, state: &State, dir: &Direction) -> Option<(Vec<f64>, DVector<f64>)> {
        let at = &state.current;
        let probe: Vec<f64> =
            at.p.iter()
                .zip(&dir.v)
                .map(|(p, v)| p + PROBE * v)
                .collect();
        let r_probe = self.residuals(&probe);
        if r_probe.iter().any(|x| !x.is_finite()) {
            return None;
        }
        let jv = &at.jacobian * DVector::from_column_slice(&dir.v);
        let r_vv = DVector::from_iterator(
            at.r.len(),
            (0..at.r.len()).map(|i| 2.0 / PROBE * ((r_probe[i] - at.r[i]) / PROBE - jv[i])),
        );
        let a = dir
            .system
            .solve_negative(&(at.jacobian.transpose() * &r_vv));
        Some((a.iter().copied().collect(), r_vv))
    }

    /// The point p + s and its constraint values, with the second-order
    /// correction of a QP step where it lowers the violation: the
    /// constraints are cheap next to a simulation, so the active rows are
    /// pulled back onto their linearised values before simulating (against
    /// the Maratos effect). Returns the step taken, the point and its values.
    fn corrected(
        &mut self,
        state: &State,
        dir: &Direction,
        s: &[f64],
    ) -> (Vec<f64>, Vec<f64>, Constraints) {
        let at = &state.current;
        let p: Vec<f64> = at.p.iter().zip(s).map(|(p, s)| p + s).collect();
        let c = self.constraint_values(&p);
        if dir.qp {
            if let Some(corrected) = self.second_order_correction(state, dir, s, &c) {
                let c2 = self.constraint_values(&corrected);
                if c2.violation() < c.violation() {
                    let s = corrected.iter().zip(&at.p).map(|(a, b)| a - b).collect();
                    return (s, corrected, c2);
                }
            }
        }
        (s.to_vec(), p, c)
    }

    /// p + d + d̂ with d̂ the least-norm step that moves each active row that
    /// came out below its linearisation back onto it.
    fn second_order_correction(
        &self,
        state: &State,
        dir: &Direction,
        d: &[f64],
        at: &Constraints,
    ) -> Option<Vec<f64>> {
        let tol = self.settings.feasibility_tolerance;
        let c = &state.current.constraints;
        let mut rows: Vec<(Vec<f64>, f64)> = Vec::new();
        for &(i, z) in &dir.ineq_multipliers {
            let lin = c.linearised_ineq(i, d);
            if (z > 1e-12 || lin.abs() <= tol.max(1e-12)) && at.ineq[i] < lin.min(0.0) {
                rows.push((
                    c.ineq_jac.row(i).iter().copied().collect(),
                    lin.min(0.0) - at.ineq[i],
                ));
            }
        }
        for i in 0..c.eq.len() {
            let lin = c.eq[i]
                + c.eq_jac
                    .row(i)
                    .iter()
                    .zip(d)
                    .map(|(g, x)| g * x)
                    .sum::<f64>();
            rows.push((c.eq_jac.row(i).iter().copied().collect(), lin - at.eq[i]));
        }
        if rows.is_empty() {
            return None;
        }
        let g = DMatrix::from_fn(rows.len(), d.len(), |i, j| rows[i].0[j]);
        let rhs = DVector::from_iterator(rows.len(), rows.iter().map(|r| r.1));
        let correction = g.svd(true, true).solve(&rhs, 1e-12).ok()?;
        if !correction.iter().all(|v| v.is_finite()) {
            return None;
        }
        Some(
            state
                .current
                .p
                .iter()
                .zip(d)
                .zip(correction.iter())
                .map(|((p, d), h)| p + d + h)
                .collect(),
        )
    }
}
