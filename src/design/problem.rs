//! The design problem as constrained least squares: ln R at spline knots (and
//! optionally the release angle) → simulated channels − targets.
//!
//! Residuals are computed by the same generic forward model as `simulate`;
//! run on num-dual's static dual vectors ([`CHUNK`] directions per pass, passes and
//! load cases in parallel with rayon) they give the exact Jacobian.

use std::sync::Arc;

use nalgebra::{DMatrix, DVector};
use num_dual::DualSVec64;
use rayon::prelude::*;

use super::kinds::{ConstraintKind, ErrorUnit};
use crate::friction::Friction;
use crate::model::{self, Model, ModelParts, Setup};
use crate::numeric::spline::{SampledBasis, SplineBasis};
use crate::optim::{Constraints, Group, LeastSquares, Settings};
use crate::plate::{properties, MassProperties, Plate};
use crate::problem::Problem;
use crate::scalar::Scalar;
use crate::shape::{LogSpline, Shape};
use crate::simulate::{
    initial_state, output_times, simulate_at, Dynamics, Run, RunSettings, StopReason,
};
use crate::spec::design::{Channel, ConstraintSpec};
use crate::trajectory::channel_value;
use crate::uncertainty::Realisation;

/// Directions per dual pass: two passes of 8 for the common 16 knots run in
/// parallel on two cores.
pub const CHUNK: usize = 8;
type Dual = DualSVec64<CHUNK>;

/// A load case.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// The load case's name.
    pub name: String,
    /// Its weight in the objective (residuals scaled by its square root).
    pub weight: f64,
    /// The setup with the load case's overrides.
    pub setup: Setup,
    /// The problem's own load, unchanged (the one load case of a file that
    /// gives none): its designed run is the one trajectory.csv shows.
    pub problem_load: bool,
}

/// What a target compares.
#[derive(Debug, Clone)]
pub enum TargetKind {
    /// A channel at given times.
    Series {
        /// The channel compared.
        channel: Channel,
        /// Target times, s.
        times: Vec<f64>,
        /// Target values, in the channel's SI unit.
        values: Vec<f64>,
    },
    /// A channel at the end of the run (or at a time).
    Final {
        /// The channel compared.
        channel: Channel,
        /// The time, s (None: the end of the run).
        at: Option<f64>,
        /// The target value, in the channel's SI unit.
        value: f64,
    },
    /// An acceleration at given times, compared after the run's samples and
    /// the target's are both integrated (once or twice) from the release over those
    /// times ([`super::staging::Integration::BothSides`]): an integrated
    /// stage's residuals, in the unit of the channel integrated to.
    /// Integrating both sides alike makes the truth a zero of the residuals,
    /// whatever the quadrature's own error.
    Integrated {
        /// The channel compared (a or d²θ/dt²).
        channel: Channel,
        /// How many times both sides are integrated.
        order: super::integral::Order,
        /// Target times, s.
        times: Vec<f64>,
        /// Target values, in the channel's SI unit.
        values: Vec<f64>,
    },
    /// (ln R)' = Fr/Fv at angles: the static kinetic-shape target.
    Force {
        /// The angles compared, rad.
        angles: Vec<f64>,
        /// Fr/Fv wanted at each angle.
        ratio: Vec<f64>,
    },
}

/// A weighted target.
#[derive(Debug, Clone)]
pub struct Target {
    /// What is compared.
    pub kind: TargetKind,
    /// Its weight: residuals are multiplied by it.
    pub weight: f64,
}

/// One scenario's forward evaluation at a point: the shape, the plate's
/// mass properties, the model built from them and its run.
pub struct Evaluation<'a, D: Scalar> {
    /// The shape (ln R over the knots, or any shape a tolerance analysis
    /// runs, as cut).
    pub shape: &'a dyn Shape<D>,
    /// The plate's mass properties (by the problem's quadrature).
    pub plate: MassProperties<D>,
    /// The model of the scenario's setup for this shape and plate.
    pub model: Box<dyn Model<D> + 'a>,
    /// The friction the run had (the setup's, or a sample's).
    pub friction: Option<Friction<D>>,
    /// The run, sampled at the target times.
    pub run: Run<D>,
}

impl<D: Scalar> Evaluation<'_, D> {
    /// Whether the run is one the model could roll to its end (not into a
    /// hollow, a NaN, a vanishing step or endless stick–slip).
    pub fn rolls(&self) -> bool {
        !matches!(
            self.run.stop,
            StopReason::NonConvex { .. }
                | StopReason::NonFinite { .. }
                | StopReason::StepTooSmall { .. }
                | StopReason::Chatter
        )
    }

    /// `channel` at time `t` (one of the target times the run was sampled
    /// at; a time past the run's end reads its end), or at the end (None).
    pub fn channel_at(&self, channel: Channel, t: Option<f64>) -> D {
        let run = &self.run;
        let sample = match t {
            None => &run.end,
            Some(t) => {
                let i = run.samples.partition_point(|s| s.t < t - 1e-9);
                run.samples
                    .get(i)
                    .filter(|s| (s.t - t).abs() < 1e-9)
                    .unwrap_or(&run.end)
            }
        };
        let dynamics = Dynamics {
            model: self.model.as_ref(),
            friction: self.friction,
            direction: None,
            energy: true,
        };
        channel_value(channel, &dynamics, self.shape, sample)
    }
}

/// The assembled design problem.
#[derive(Clone)]
pub struct DesignProblem {
    /// The problem the design starts from (its setup, plate and start shape).
    pub problem: Problem,
    /// The spline basis of ln R over the knots.
    pub basis: Arc<SplineBasis>,
    /// The load cases (one, `nominal`, when the file gives none).
    pub scenarios: Vec<Scenario>,
    /// The targets.
    pub targets: Vec<Target>,
    /// Sorted union of all series target times, s.
    pub times: Vec<f64>,
    /// How long each simulation runs, s: to the last target time (the problem's duration when a target is at the end of the run).
    pub duration: f64,
    /// Angles where the shape constraints are enforced, rad.
    pub constraint_angles: Vec<f64>,
    /// The constraints as written (validated).
    pub constraints: ConstraintSpec,
    /// The inequality groups, in the order of the solver's
    /// [`Group`]s: what each group bounds is read from here, never from
    /// the group's display name.
    pub constraint_kinds: Vec<ConstraintKind>,
    /// Whether the release angle is a design variable (the last parameter).
    pub release_angle: bool,
    /// Whether any target needs a simulation.
    pub dynamic: bool,
    /// Weight of the outline's bending in the solver's damping metric
    /// (`solver.smoothing` × knots²).
    pub smoothing: f64,
    /// The solver's settings, validated when the design was built.
    pub settings: Settings,
    /// Starts to solve from (`solver.starts`).
    pub starts: usize,
    /// S, S', S'' at the constraint angles as linear maps of the knot values.
    pub sampled: Arc<SampledBasis>,
    /// S at the fixed radii's angles.
    pub fixed: Arc<SampledBasis>,
    /// A robust objective over the problem's uncertain inputs (None: the
    /// problem as written).
    pub robust: Option<super::robust::Robust>,
}

impl DesignProblem {
    /// The unit the RMS target error is in: one channel's SI unit when every
    /// target is that channel at weight 1 (load cases' weights average it),
    /// Fr/Fv for static force targets, otherwise [`ErrorUnit::Weighted`].
    pub fn error_unit(&self) -> ErrorUnit {
        let mut units = self.targets.iter().map(|t| {
            let unit = match &t.kind {
                TargetKind::Series { channel, .. } | TargetKind::Final { channel, .. } => {
                    ErrorUnit::of(*channel)
                }
                TargetKind::Integrated { channel, order, .. } => {
                    ErrorUnit::of(order.channel(*channel))
                }
                TargetKind::Force { .. } => ErrorUnit::ForceRatio,
            };
            (t.weight == 1.0).then_some(unit)
        });
        let Some(Some(first)) = units.next() else {
            return ErrorUnit::Weighted;
        };
        if units.all(|u| u == Some(first)) {
            first
        } else {
            ErrorUnit::Weighted
        }
    }

    /// Number of knots.
    pub fn knots(&self) -> usize {
        self.basis.knots().len()
    }

    /// The shape for parameters p (ln R at the knots, then the release angle).
    pub fn shape<D: Scalar>(&self, p: &[D]) -> LogSpline<D> {
        LogSpline::new(self.basis.clone(), p[..self.knots()].to_vec())
    }

    /// The release angle for parameters p.
    pub fn release<D: Scalar>(&self, p: &[D]) -> D {
        if self.release_angle {
            p[self.knots()]
        } else {
            D::from(self.problem.theta0)
        }
    }

    fn settings(&self) -> RunSettings {
        RunSettings {
            duration: self.duration,
            output_rate: self.problem.output_rate,
            method: self.problem.method,
            stop_on_reversal: false,
            loads_vary: self.problem.setup.varies_in_time(),
        }
    }

    /// The plate's mass properties and the model of `setup` for `shape`,
    /// with a sample's changes of the masses, loads and plate (none:
    /// [`Realisation::nominal`]).
    fn model<'a, D: Scalar>(
        &self,
        setup: &'a Setup,
        shape: &'a dyn Shape<D>,
        inputs: &Realisation<D>,
    ) -> (MassProperties<D>, Box<dyn Model<D> + 'a>) {
        let plate = inputs.plate(self.plate_of(shape), &self.problem.plate);
        let parts = ModelParts {
            shape,
            plate,
            setup,
            parameters: inputs.parameters(setup),
            options: self.problem.options,
        };
        (plate, model::build(self.problem.model, parts))
    }

    /// One scenario's forward evaluation at parameters p for `shape`
    /// (`self.shape(p)`), as the problem is written: the plate's mass
    /// properties, the model and its run sampled at the target times.
    pub fn evaluate<'a, D: Scalar>(
        &self,
        setup: &'a Setup,
        shape: &'a LogSpline<D>,
        p: &[D],
    ) -> Evaluation<'a, D> {
        let nominal = Realisation::nominal().lift();
        self.evaluate_realised(setup, shape, self.release(p), &nominal)
    }

    /// One scenario's forward evaluation of `shape` released at `release`
    /// (`self.shape(p)` and `self.release(p)` in a design) under a sample's
    /// changes: the plate's mass properties, the model and its run sampled
    /// at the target times, each built once. The cut's errors are the
    /// caller's to apply to the shape (`Realisation::waviness`).
    pub fn evaluate_realised<'a, D: Scalar>(
        &self,
        setup: &'a Setup,
        shape: &'a dyn Shape<D>,
        release: D,
        inputs: &Realisation<D>,
    ) -> Evaluation<'a, D> {
        let (plate, model) = self.model(setup, shape, inputs);
        let friction = inputs.friction(setup.friction);
        let mut y0 = initial_state(
            model.as_ref(),
            inputs.release(release),
            D::from(self.problem.omega0),
        );
        y0.truncate(crate::simulate::MOTION_STATE);
        let run = simulate_at(
            model.as_ref(),
            shape,
            friction,
            y0,
            &self.settings(),
            &self.times,
        );
        Evaluation {
            shape,
            plate,
            model,
            friction,
            run,
        }
    }

    /// The designed shape's run of one load case, made once after the
    /// solve: the full state (the work integrals too), sampled at the
    /// problem's output times and at the target times, so the swept arcs
    /// and trajectory.csv read this one run
    /// ([`DesignedRuns`](super::designed::DesignedRuns)).
    pub fn designed_run(&self, setup: &Setup, p: &[f64]) -> Run<f64> {
        let shape = self.shape(p);
        let (_, model) = self.model(setup, &shape, &Realisation::nominal());
        let y0 = initial_state(model.as_ref(), self.release(p), self.problem.omega0);
        let settings = self.settings();
        let outputs = with_times(output_times(&settings), &self.times);
        simulate_at(
            model.as_ref(),
            &shape,
            setup.friction,
            y0,
            &settings,
            &outputs,
        )
    }

    /// The plate's mass properties for a shape, by the problem's quadrature
    /// (the one every reported mass uses).
    pub fn plate_properties<D: Scalar>(&self, shape: &LogSpline<D>) -> MassProperties<D> {
        self.plate_of(shape)
    }

    /// The plate's mass properties for any shape (one a tolerance analysis
    /// runs, as cut), by the problem's quadrature.
    pub fn plate_of<D: Scalar>(&self, shape: &dyn Shape<D>) -> MassProperties<D> {
        properties::<D>(shape, &self.problem.plate, &self.problem.quadrature)
    }

    /// Residuals of one scenario (series and final targets), unweighted by the scenario.
    pub(crate) fn scenario_residuals<D: Scalar>(&self, setup: &Setup, p: &[D]) -> Vec<D> {
        if !self.dynamic {
            return Vec::new();
        }
        let shape = self.shape(p);
        let evaluation = self.evaluate(setup, &shape, p);
        self.target_residuals(&evaluation)
    }

    /// The series and final targets' residuals from one evaluation.
    pub fn target_residuals<D: Scalar>(&self, evaluation: &Evaluation<D>) -> Vec<D> {
        if !evaluation.rolls() {
            // Not a shape the model can roll: no residuals, so the solver rejects the step.
            return vec![D::from(f64::NAN); self.residual_count()];
        }
        // The run's channel minus the target at each of the target's times.
        let differences = |channel: Channel, times: &[f64], values: &[f64]| -> Vec<D> {
            times
                .iter()
                .zip(values)
                .map(|(t, v)| evaluation.channel_at(channel, Some(*t)) - *v)
                .collect()
        };
        let mut out = Vec::new();
        for target in &self.targets {
            let w = target.weight;
            match &target.kind {
                TargetKind::Series {
                    channel,
                    times,
                    values,
                } => {
                    let r = differences(*channel, times, values);
                    out.extend(r.into_iter().map(|r| r * w));
                }
                TargetKind::Integrated {
                    channel,
                    order,
                    times,
                    values,
                } => {
                    let rate = differences(*channel, times, values);
                    // The integral is linear: ∫(run − target) = ∫run − ∫target.
                    let integral = order
                        .integrate(times, &rate)
                        .unwrap_or_else(|| vec![D::from(f64::NAN); times.len()]);
                    out.extend(integral.into_iter().map(|r| r * w));
                }
                TargetKind::Final { channel, at, value } => {
                    out.push((evaluation.channel_at(*channel, *at) - *value) * w);
                }
                TargetKind::Force { .. } => {}
            }
        }
        out
    }

    /// One load case's run of `shape` released at `release` under a
    /// sample's changes, the cut's errors applied to the shape, and `f` of
    /// its evaluation ([`Self::evaluate_realised`]).
    pub fn with_realised<D: Scalar, R>(
        &self,
        setup: &Setup,
        shape: &dyn Shape<D>,
        release: D,
        inputs: &Realisation<D>,
        f: impl FnOnce(&Evaluation<D>) -> R,
    ) -> R {
        inputs.with_cut(shape, |cut| {
            f(&self.evaluate_realised(setup, cut, release, inputs))
        })
    }

    /// One load case's residuals, read from the solver's residuals `all`
    /// (every case's block times √weight, then the static ones): its block
    /// unweighted, then the static residuals. No simulation.
    pub fn case_residuals(&self, all: &[f64], case: usize) -> Vec<f64> {
        let n = self.residual_count();
        let scale = self.scenarios.get(case).map_or(1.0, |s| s.weight.sqrt());
        let block = all.get(case * n..(case + 1) * n).unwrap_or(&[]);
        let mut r: Vec<f64> = block.iter().map(|v| v / scale).collect();
        r.extend_from_slice(all.get(self.scenarios.len() * n..).unwrap_or(&[]));
        r
    }

    /// Number of residuals one scenario contributes.
    pub fn residual_count(&self) -> usize {
        self.targets
            .iter()
            .map(|t| match &t.kind {
                TargetKind::Series { times, .. } | TargetKind::Integrated { times, .. } => {
                    times.len()
                }
                TargetKind::Final { .. } => 1,
                TargetKind::Force { .. } => 0,
            })
            .sum()
    }

    /// Static (force-profile) residuals: (ln R)' − Fr/Fv.
    pub(crate) fn force_residuals<D: Scalar>(&self, p: &[D]) -> Vec<D> {
        let shape = self.shape(p);
        let mut out = Vec::new();
        for target in &self.targets {
            if let TargetKind::Force { angles, ratio } = &target.kind {
                for (a, g) in angles.iter().zip(ratio) {
                    let r = Shape::<D>::radius(&shape, D::from(*a));
                    out.push((r.dr / r.r - *g) * target.weight);
                }
            }
        }
        out
    }

    /// All residuals for scalar parameters, scenarios weighted by √weight
    /// (every sample's, each times √ its weight, for a robust objective).
    pub fn residuals_generic<D: Scalar>(&self, p: &[D]) -> Vec<D> {
        if let Some(robust) = &self.robust {
            return self.robust_residuals(robust, p);
        }
        let per: Vec<Vec<D>> = self
            .scenarios
            .par_iter()
            .panic_fuse() // a cancelled solve (`crate::cancel`) skips the cases left
            .map(|s| {
                self.scenario_residuals(&s.setup, p)
                    .into_iter()
                    .map(|r| r * s.weight.sqrt())
                    .collect()
            })
            .collect();
        let mut out: Vec<D> = per.into_iter().flatten().collect();
        out.extend(self.force_residuals(p));
        out
    }

    /// The robust objective's residuals: each sample's block (every load
    /// case, times √weight) times √(N w_s), the weights from the samples'
    /// losses at p ([`super::robust`]); then the static residuals.
    fn robust_residuals<D: Scalar>(&self, robust: &super::robust::Robust, p: &[D]) -> Vec<D> {
        let cases = self.scenarios.len();
        let shape = self.shape(p);
        let release = self.release(p);
        let blocks: Vec<Vec<D>> = (0..robust.samples.len() * cases)
            .into_par_iter()
            .panic_fuse() // a cancelled solve (`crate::cancel`) skips the samples left
            .map(|k| {
                let (sample, case) = (&robust.samples[k / cases], &self.scenarios[k % cases]);
                let inputs = sample.lift::<D>();
                let w = case.weight.sqrt();
                self.with_realised(&case.setup, &shape, release, &inputs, |e| {
                    self.target_residuals(e)
                        .into_iter()
                        .map(|r| r * w)
                        .collect()
                })
            })
            .collect();
        let losses: Vec<f64> = blocks
            .chunks(cases)
            .map(|b| 0.5 * b.iter().flatten().map(|r| r.re() * r.re()).sum::<f64>())
            .collect();
        let weights = robust.weights(&losses);
        let n = weights.len() as f64;
        let mut out: Vec<D> = Vec::with_capacity(blocks.iter().map(Vec::len).sum());
        for (sample, w) in blocks.chunks(cases).zip(&weights) {
            let scale = (w * n).sqrt();
            out.extend(sample.iter().flatten().map(|r| *r * scale));
        }
        out.extend(self.force_residuals(p));
        out
    }

    /// This design for the problem as written (its robust objective left
    /// out): what the report's per-case errors and curves are of.
    pub fn nominal(&self) -> DesignProblem {
        DesignProblem {
            robust: None,
            ..self.clone()
        }
    }

    /// Constraint values (g ≥ 0, h = 0), with their exact Jacobian rows when
    /// `jacobian` is set. Every shape constraint is a function of S = ln R,
    /// S' and S'' at the constraint angles, and those are linear in the knot
    /// values ([`SampledBasis`]), so the rows are matrix products; only the
    /// plate mass (a quadrature of R) goes through dual numbers.
    fn shape_constraints(&self, p: &[f64], jacobian: bool) -> Constraints {
        let (k, n) = (self.knots(), p.len());
        let y = DVector::from_column_slice(&p[..k]);
        let b = &self.sampled;
        let (s0, s1, s2) = (&b.value * &y, &b.d1 * &y, &b.d2 * &y);
        let mut ineq = Vec::new();
        let mut rows: Vec<f64> = Vec::new();
        let mut groups = Vec::new();
        // One block: its values and, per row, the coefficients on
        // (value, d1, d2) rows of the sampled basis.
        let mut block = |kind: ConstraintKind, f: &dyn Fn(usize) -> (f64, [f64; 3])| {
            groups.push(Group {
                name: kind.name().to_string(),
                start: ineq.len(),
                len: s0.len(),
            });
            for i in 0..s0.len() {
                let (g, [a0, a1, a2]) = f(i);
                ineq.push(g);
                if jacobian {
                    rows.extend((0..n).map(|j| {
                        if j < k {
                            a0 * b.value[(i, j)] + a1 * b.d1[(i, j)] + a2 * b.d2[(i, j)]
                        } else {
                            0.0
                        }
                    }));
                }
            }
        };
        let mut max_mass = None;
        for &kind in &self.constraint_kinds {
            match kind {
                ConstraintKind::RMin(r_min) => {
                    block(kind, &|i| (s0[i] - r_min.ln(), [1.0, 0.0, 0.0]));
                }
                ConstraintKind::RMax(r_max) => {
                    block(kind, &|i| (-s0[i] + r_max.ln(), [-1.0, 0.0, 0.0]));
                }
                // (R² + 2R'² − R R'')/R² = 1 + S'² − S''.
                ConstraintKind::Convex(margin) => block(kind, &|i| {
                    (
                        s1[i] * s1[i] + 1.0 - s2[i] - margin,
                        [0.0, 2.0 * s1[i], -1.0],
                    )
                }),
                // ρ ≥ tool ⟺ (1 + S'²)^{3/2} − (tool/R)(1 + S'² − S'') ≥ 0.
                ConstraintKind::MinCurvatureRadius(tool) => block(kind, &|i| {
                    let w = 1.0 + s1[i] * s1[i];
                    let over_r = tool * (-s0[i]).exp();
                    let bend = w - s2[i];
                    let dw = 2.0 * s1[i];
                    (
                        w * w.sqrt() - bend * over_r,
                        [bend * over_r, 1.5 * w.sqrt() * dw - dw * over_r, over_r],
                    )
                }),
                // The one group not over angles: it goes after the matrix.
                ConstraintKind::MaxMass(m) => max_mass = Some((kind, m)),
                ConstraintKind::FixedRadius { .. } => {}
            }
        }
        let mut ineq_jac = if jacobian {
            DMatrix::from_row_slice(ineq.len(), n, &rows)
        } else {
            DMatrix::zeros(0, n)
        };
        if let Some((kind, max_mass)) = max_mass {
            groups.push(Group {
                name: kind.name().to_string(),
                start: ineq.len(),
                len: 1,
            });
            let (value, row) = self.mass_margin(p, max_mass, jacobian);
            ineq.push(value);
            if let Some(row) = row {
                let last = ineq_jac.nrows();
                ineq_jac = ineq_jac.insert_row(last, 0.0);
                ineq_jac.row_mut(last).copy_from(&row.row(0));
            }
        }
        let (eq, eq_jac) = self.fixed_radius_rows(&y, n, jacobian);
        Constraints {
            ineq,
            ineq_jac,
            eq,
            eq_jac,
            groups,
        }
    }

    /// The plate mass margin (max − m)/max, with its Jacobian row (through
    /// dual numbers: the mass is a quadrature of R) when asked.
    fn mass_margin(&self, p: &[f64], max_mass: f64, jacobian: bool) -> (f64, Option<DMatrix<f64>>) {
        if jacobian {
            let mass = |q: &[Dual]| {
                vec![(-self.plate_properties(&self.shape(q)).mass + max_mass) / max_mass]
            };
            let (value, row) = self.differentiate(p, mass);
            (value[0], Some(row))
        } else {
            let m = self.plate_properties(&self.shape(p)).mass;
            ((-m + max_mass) / max_mass, None)
        }
    }

    /// The fixed radii as equalities ln R(θᵢ) − ln rᵢ = 0 (linear in the
    /// knot values), with their rows when asked.
    fn fixed_radius_rows(
        &self,
        y: &DVector<f64>,
        n: usize,
        jacobian: bool,
    ) -> (Vec<f64>, DMatrix<f64>) {
        let f = &self.fixed;
        let fixed = &self.constraints.fixed_radii;
        let eq = (&f.value * y)
            .iter()
            .zip(fixed)
            .map(|(s, fixed)| s - fixed.r.ln())
            .collect();
        let eq_jac = if jacobian {
            let mut eq_jac = DMatrix::zeros(fixed.len(), n);
            eq_jac.columns_mut(0, self.knots()).copy_from(&f.value);
            eq_jac
        } else {
            DMatrix::zeros(0, n)
        };
        (eq, eq_jac)
    }

    /// Seeded dual parameters for the chunk starting at `start`.
    fn seeded(&self, p: &[f64], start: usize) -> Vec<Dual> {
        p.iter()
            .enumerate()
            .map(|(j, v)| {
                let d = Dual::from_re(*v);
                if j >= start && j < start + CHUNK {
                    d.derivative(j - start)
                } else {
                    d
                }
            })
            .collect()
    }

    /// Values and Jacobian of a vector function, by dual passes over parameter chunks.
    fn differentiate(
        &self,
        p: &[f64],
        f: impl Fn(&[Dual]) -> Vec<Dual> + Sync,
    ) -> (Vec<f64>, DMatrix<f64>) {
        let n = p.len();
        let starts: Vec<usize> = (0..n).step_by(CHUNK).collect();
        let passes: Vec<Vec<Dual>> = starts
            .par_iter()
            .panic_fuse() // a cancelled solve (`crate::cancel`) skips the passes left
            .map(|&s| f(&self.seeded(p, s)))
            .collect();
        let m = passes.first().map_or(0, Vec::len);
        let values = passes
            .first()
            .map(|v| v.iter().map(|d| d.re).collect())
            .unwrap_or_default();
        let mut jac = DMatrix::zeros(m, n);
        for (pass, &start) in passes.iter().zip(&starts) {
            for (i, d) in pass.iter().enumerate() {
                let eps = d.eps.unwrap_generic(nalgebra::Const::<CHUNK>, nalgebra::U1);
                for k in 0..CHUNK.min(n - start) {
                    jac[(i, start + k)] = eps[k];
                }
            }
        }
        (values, jac)
    }
}

impl LeastSquares for DesignProblem {
    fn dim(&self) -> usize {
        self.knots() + usize::from(self.release_angle)
    }

    fn residuals(&self, p: &[f64]) -> Vec<f64> {
        self.residuals_generic(p)
    }

    fn jacobian(&self, p: &[f64]) -> (Vec<f64>, DMatrix<f64>) {
        self.differentiate(p, |q| self.residuals_generic(q))
    }

    /// Damp rough steps harder: M = I + w·mean over the constraint angles of
    /// ∇S''ᵀ∇S'' (S = ln R, linear in the knot values), so a step that
    /// bends the outline costs more damping than one that moves it evenly.
    /// The residuals see only the arc the contact visits; this keeps the
    /// rest, and the wiggles that the Jacobian's small singular values
    /// allow, from swinging into the convexity constraint.
    fn damping_metric(&self) -> Option<DMatrix<f64>> {
        let n = self.dim();
        let k = self.knots();
        let weight = self.smoothing;
        let mut m = DMatrix::identity(n, n);
        if weight == 0.0 || !self.dynamic {
            return Some(m);
        }
        // Mean of ∇S''ᵀ∇S'' over the constraint angles.
        let d2 = &self.sampled.d2;
        let mut rough = d2.transpose() * d2;
        let angles = &self.constraint_angles;
        rough /= angles.len().max(1) as f64;
        let top = rough.diagonal().max().max(1e-300);
        for i in 0..k {
            for j in 0..k {
                m[(i, j)] += weight * rough[(i, j)] / top;
            }
        }
        Some(m)
    }

    fn constraint_values(&self, p: &[f64]) -> Constraints {
        self.shape_constraints(p, false)
    }

    fn constraints(&self, p: &[f64]) -> Constraints {
        self.shape_constraints(p, true)
    }
}

/// The output times `grid` with the target times `targets` that are not
/// on it, in order: the grid's own values are kept exactly (trajectory.csv
/// picks its rows by them).
fn with_times(mut grid: Vec<f64>, targets: &[f64]) -> Vec<f64> {
    let on_grid = |t: f64| {
        let i = grid.partition_point(|g| *g < t - 1e-12);
        grid.get(i).is_some_and(|g| (g - t).abs() <= 1e-12)
    };
    let extra: Vec<f64> = targets.iter().copied().filter(|t| !on_grid(*t)).collect();
    grid.extend(extra);
    grid.sort_by(f64::total_cmp);
    grid
}

/// Whether a plate is given directly (its mass then does not change with the shape).
pub fn plate_is_given(plate: &Plate) -> bool {
    matches!(plate, Plate::Given { .. })
}
