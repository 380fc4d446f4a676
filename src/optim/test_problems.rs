//! Small problems with known answers, shared by the solver's tests.

use nalgebra::DMatrix;

use super::*;

/// Rosenbrock as least squares: r = (10(p₁ − p₀²), 1 − p₀); minimum (1, 1), f = 0.
struct Rosenbrock;

impl LeastSquares for Rosenbrock {
    fn dim(&self) -> usize {
        2
    }
    fn residuals(&self, p: &[f64]) -> Vec<f64> {
        vec![10.0 * (p[1] - p[0] * p[0]), 1.0 - p[0]]
    }
    fn jacobian(&self, p: &[f64]) -> (Vec<f64>, DMatrix<f64>) {
        let j = DMatrix::from_row_slice(2, 2, &[-20.0 * p[0], 10.0, -1.0, 0.0]);
        (self.residuals(p), j)
    }
}

/// Closest point to (2, 2) in the unit disc: r = p − (2, 2), g = 1 − ‖p‖² ≥ 0.
/// KKT point p* = (1, 1)/√2 with multiplier z* = (2√2 − 1)/√2 … from
/// p − c = −2 z p, i.e. z = (‖c‖ − 1)/2 = (2√2 − 1)/2.
struct DiscProjection;

impl LeastSquares for DiscProjection {
    fn dim(&self) -> usize {
        2
    }
    fn residuals(&self, p: &[f64]) -> Vec<f64> {
        vec![p[0] - 2.0, p[1] - 2.0]
    }
    fn jacobian(&self, p: &[f64]) -> (Vec<f64>, DMatrix<f64>) {
        (self.residuals(p), DMatrix::identity(2, 2))
    }
    fn constraints(&self, p: &[f64]) -> Constraints {
        Constraints {
            ineq: vec![1.0 - p[0] * p[0] - p[1] * p[1]],
            ineq_jac: DMatrix::from_row_slice(1, 2, &[-2.0 * p[0], -2.0 * p[1]]),
            eq: Vec::new(),
            eq_jac: DMatrix::zeros(0, 2),
            groups: vec![Group {
                name: "disc".into(),
                start: 0,
                len: 1,
            }],
        }
    }
}

/// Rank deficient: r = (p₀ + p₁ − 2, 2(p₀ + p₁) − 4, p₂ − 3); only p₀ + p₁ is
/// determined, and the damping must leave p₀ − p₁ where it started.
struct RankDeficient;

impl LeastSquares for RankDeficient {
    fn dim(&self) -> usize {
        3
    }
    fn residuals(&self, p: &[f64]) -> Vec<f64> {
        vec![p[0] + p[1] - 2.0, 2.0 * (p[0] + p[1]) - 4.0, p[2] - 3.0]
    }
    fn jacobian(&self, p: &[f64]) -> (Vec<f64>, DMatrix<f64>) {
        let j = DMatrix::from_row_slice(3, 3, &[1.0, 1.0, 0.0, 2.0, 2.0, 0.0, 0.0, 0.0, 1.0]);
        (self.residuals(p), j)
    }
}

/// An exponential fit with a non-zero residual at the optimum and a linear
/// equality: y = a e^{b t} at t = 0..4, with a + b = 1.2.
struct ExpFitWithEquality;

const T: [f64; 5] = [0.0, 1.0, 2.0, 3.0, 4.0];
const Y: [f64; 5] = [1.0, 0.8, 0.5, 0.45, 0.3];

impl LeastSquares for ExpFitWithEquality {
    fn dim(&self) -> usize {
        2
    }
    fn residuals(&self, p: &[f64]) -> Vec<f64> {
        T.iter()
            .zip(Y)
            .map(|(t, y)| p[0] * (p[1] * t).exp() - y)
            .collect()
    }
    fn jacobian(&self, p: &[f64]) -> (Vec<f64>, DMatrix<f64>) {
        let j = DMatrix::from_fn(5, 2, |i, k| {
            let e = (p[1] * T[i]).exp();
            if k == 0 {
                e
            } else {
                p[0] * T[i] * e
            }
        });
        (self.residuals(p), j)
    }
    fn constraints(&self, p: &[f64]) -> Constraints {
        Constraints {
            ineq: Vec::new(),
            ineq_jac: DMatrix::zeros(0, 2),
            eq: vec![p[0] + p[1] - 1.2],
            eq_jac: DMatrix::from_row_slice(1, 2, &[1.0, 1.0]),
            groups: Vec::new(),
        }
    }
}

fn settings() -> Settings {
    Settings::builder().max_iterations(100).build().unwrap()
}

#[test]
fn rosenbrock_reaches_its_minimum() {
    let out = solve(&Rosenbrock, &[-1.2, 1.0], &settings(), Silent);
    assert!(out.stop.is_converged(), "{}", out.stop);
    assert!(
        (out.p[0] - 1.0).abs() < 1e-8 && (out.p[1] - 1.0).abs() < 1e-8,
        "{:?}",
        out.p
    );
    assert!(out.iterations <= 40, "{} iterations", out.iterations);
}

#[test]
fn rosenbrock_without_acceleration_also_converges() {
    let s = Settings::builder()
        .max_iterations(200)
        .geodesic_acceleration(false)
        .build()
        .unwrap();
    let out = solve(&Rosenbrock, &[-1.2, 1.0], &s, Silent);
    assert!(out.stop.is_converged(), "{}", out.stop);
    assert!((out.p[0] - 1.0).abs() < 1e-8, "{:?}", out.p);
}

#[test]
fn constrained_problem_ends_at_its_kkt_point() {
    // From outside the disc: the elastic QP brings the iterate back, then
    // the polished active-set steps slide along the boundary to p*.
    let out = solve(&DiscProjection, &[3.0, -1.0], &settings(), Silent);
    let h = std::f64::consts::FRAC_1_SQRT_2;
    assert!(
        (out.p[0] - h).abs() < 1e-5 && (out.p[1] - h).abs() < 1e-5,
        "{:?} {}",
        out.p,
        out.stop
    );
    assert!(out.constraints.violation() < 1e-9);
    // f* = ½‖p* − (2, 2)‖² = (2 − 1/√2)².
    let f_star = (2.0 - h).powi(2);
    assert!(
        (out.objective - f_star).abs() < 1e-8,
        "{} vs {f_star}",
        out.objective
    );
}

#[test]
fn rank_deficient_problem_leaves_the_unseen_direction_alone() {
    let out = solve(&RankDeficient, &[0.0, 1.0, 0.0], &settings(), Silent);
    assert!(out.stop.is_converged(), "{}", out.stop);
    assert!((out.p[0] + out.p[1] - 2.0).abs() < 1e-8, "{:?}", out.p);
    assert!((out.p[2] - 3.0).abs() < 1e-8);
    // Minimum-norm step: p₀ − p₁ keeps its start value −1.
    assert!((out.p[0] - out.p[1] + 1.0).abs() < 1e-6, "{:?}", out.p);
}

#[test]
fn equality_constrained_fit_meets_the_equality_and_is_stationary() {
    let out = solve(&ExpFitWithEquality, &[1.0, 0.0], &settings(), Silent);
    assert!(out.stop.is_converged(), "{}", out.stop);
    assert!((out.p[0] + out.p[1] - 1.2).abs() < 1e-9, "{:?}", out.p);
    // Along the constraint (a, 1.2 − a) the objective is stationary.
    let f = |a: f64| half_norm2(&ExpFitWithEquality.residuals(&[a, 1.2 - a]));
    let h = 1e-6;
    let slope = (f(out.p[0] + h) - f(out.p[0] - h)) / (2.0 * h);
    assert!(slope.abs() < 1e-6, "slope along the constraint {slope:e}");
}

#[test]
fn target_tolerance_stops_early_and_observers_can_interrupt() {
    let s = Settings::builder().rms_tolerance(1e-2).build().unwrap();
    let out = solve(&Rosenbrock, &[-1.2, 1.0], &s, Silent);
    assert_eq!(out.stop, SolveStop::TargetReached);
    assert!(rms(&out.residuals) <= 1e-2);

    struct StopAfter(usize);
    impl Observer for StopAfter {
        fn observe(&mut self, _: &Iteration) {
            self.0 = self.0.saturating_sub(1);
        }
        fn interrupted(&mut self) -> bool {
            self.0 == 0
        }
    }
    let out = solve(&Rosenbrock, &[-1.2, 1.0], &settings(), StopAfter(2));
    assert_eq!(out.stop, SolveStop::Interrupted);
    assert_eq!(out.iterations, 2);
}

#[test]
fn settings_made_by_struct_update_are_validated_by_solve() {
    // A derived copy (as the staged and continued solves make) bypasses the
    // builder; solve checks it before the first step.
    let bad = Settings {
        max_step: f64::NAN,
        ..settings()
    };
    let out = solve(&Rosenbrock, &[-1.2, 1.0], &bad, Silent);
    assert_eq!(out.iterations, 0);
    match out.stop {
        SolveStop::Failed(why) => assert!(why.contains("max_step"), "{why}"),
        other => panic!("expected a settings failure, got {other}"),
    }
}

/// r = sin(3p): from p = 0.4 the Gauss–Newton step, −tan(1.2)/3 = −0.86,
/// lands where |r| is larger (0.98 against 0.93); half of it lands near the
/// root. The first trial is rejected and the second is that half, at the
/// same λ: the step is halved before the damping grows.
struct Sine;

impl LeastSquares for Sine {
    fn dim(&self) -> usize {
        1
    }
    fn residuals(&self, p: &[f64]) -> Vec<f64> {
        vec![(3.0 * p[0]).sin()]
    }
    fn jacobian(&self, p: &[f64]) -> (Vec<f64>, DMatrix<f64>) {
        (
            self.residuals(p),
            DMatrix::from_element(1, 1, 3.0 * (3.0 * p[0]).cos()),
        )
    }
}

#[test]
fn a_rejected_first_step_is_halved_before_the_damping_grows() {
    let s = Settings::builder()
        .initial_damping(1e-12)
        .geodesic_acceleration(false)
        .build()
        .unwrap();
    let out = solve(&Sine, &[0.4], &s, Silent);
    assert!(out.stop.is_converged(), "{}", out.stop);
    assert!(out.p[0].abs() < 1e-8, "the root at 0: {}", out.p[0]);
    let first = &out.history[0];
    assert_eq!(first.trials, 2, "the full step, then half of it");
    let gauss_newton = (1.2f64).tan() / 3.0;
    assert!(
        (first.step - 0.5 * gauss_newton).abs() < 1e-6,
        "{}",
        first.step
    );
    assert!(first.damping <= 1e-12, "λ not raised: {}", first.damping);
}

/// A residual that stays large at its minimum: r = (1 + x²/2, 0.1(x − 1)),
/// minimum near x = 0.0099 with r ≈ (1, −0.1). There JᵀJ = x² + 0.01 while
/// f'' ≈ 1.01: Gauss–Newton leaves out r₁·r₁'' = 1, its steps overshoot by
/// ~100×, and the damping can only creep toward the minimum.
struct LargeResidual;

impl LeastSquares for LargeResidual {
    fn dim(&self) -> usize {
        1
    }
    fn residuals(&self, p: &[f64]) -> Vec<f64> {
        vec![1.0 + 0.5 * p[0] * p[0], 0.1 * (p[0] - 1.0)]
    }
    fn jacobian(&self, p: &[f64]) -> (Vec<f64>, DMatrix<f64>) {
        let j = DMatrix::from_row_slice(2, 1, &[p[0], 0.1]);
        (self.residuals(p), j)
    }
}

#[test]
fn the_secant_term_ends_a_large_residual_creep() {
    let with = |secant: bool| {
        let s = Settings::builder()
            .max_iterations(300)
            .rms_tolerance(0.0)
            .geodesic_acceleration(false)
            .secant(secant)
            .build()
            .unwrap();
        solve(&LargeResidual, &[1.0], &s, Silent)
    };
    let (plain, secant) = (with(false), with(true));
    assert!(secant.stop.is_converged(), "{}", secant.stop);
    // f'(x) = x(1 + x²/2) + 0.01(x − 1) = 0.
    let x = secant.p[0];
    assert!(
        (x * (1.0 + 0.5 * x * x) + 0.01 * (x - 1.0)).abs() < 1e-9,
        "{x}"
    );
    // Gauss–Newton alone stalls short of first order (13 iterations here,
    // stagnated); with the secant term, 5 to first-order optimality.
    assert!(!plain.stop.is_converged(), "{}", plain.stop);
    assert!(
        secant.iterations <= 8 && secant.iterations < plain.iterations,
        "secant {} against Gauss–Newton's {} iterations",
        secant.iterations,
        plain.iterations
    );
}
