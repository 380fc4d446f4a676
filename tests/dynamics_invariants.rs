//! Forward dynamics against invariants and closed forms: energy, a circle at
//! rest, the log spiral, integrator agreement, events, and dual derivatives.

mod common;
use common::*;

use kinshape::friction::{Friction, Treatment};
use kinshape::integrate::Method;
use kinshape::load::Load;
use kinshape::model::{
    self, CarriedMass, ModelKind, ModelOptions, ModelParts, Moves, PlateMass, Rig, Setup,
};
use kinshape::plate::{uniform_properties, PlateQuadrature};
use kinshape::shape::{Domain, Radius, Shape};
use kinshape::simulate::{initial_state, simulate, Run, RunSettings, StopReason};
use kinshape::Scalar;
use num_dual::Dual64;

fn ground(fv: f64, fh: f64, carried: Vec<CarriedMass>, friction: Option<Friction>) -> Setup {
    Setup {
        rig: Rig::Ground,
        fv: Load::Constant(fv),
        fh: Some(Load::Constant(fh)),
        body_angle: None,
        carried,
        friction,
    }
}

fn platform(fv: f64, friction: Option<Friction>) -> Setup {
    Setup {
        rig: Rig::Platform {
            platform_mass: 2.5,
            applied_mass: fv / 9.81,
            applied_mass_from_fv: true,
        },
        fv: Load::Constant(fv),
        fh: None,
        body_angle: None,
        carried: Vec::new(),
        friction,
    }
}

fn smooth() -> Option<Friction> {
    Some(Friction {
        mu_s: 0.35,
        mu_k: 0.125,
        c_f: 9.0,
        treatment: Treatment::Smooth,
        eps: 0.01,
        normal_force: None,
        viscous: None,
        rolling_arm: 0.0,
    })
}

fn settings(duration: f64, method: Method) -> RunSettings {
    RunSettings {
        duration,
        output_rate: 200.0,
        method,
        stop_on_reversal: false,
        loads_vary: false,
    }
}

const DOPRI: Method = Method::Dopri {
    rtol: 1e-11,
    atol: 1e-13,
    max_step: 0.005,
};

fn run<D: Scalar>(
    kind: ModelKind,
    shape: &dyn Shape<D>,
    setup: &Setup,
    options: ModelOptions,
    theta0: f64,
    omega0: f64,
    s: &RunSettings,
) -> Run<D> {
    let plate = uniform_properties::<D>(shape, 633.0, 0.0159, &PlateQuadrature::default());
    let m = model::build(kind, ModelParts::new(shape, plate, setup, options));
    let y0 = initial_state(m.as_ref(), D::from(theta0), D::from(omega0));
    simulate(m.as_ref(), shape, setup.friction.map(|f| f.lift()), y0, s)
}

/// Max |T + V − W − (T + V)₀| over the samples, and the largest energy scale.
fn energy_drift(
    kind: ModelKind,
    shape: &dyn Shape<f64>,
    setup: &Setup,
    options: ModelOptions,
    r: &Run<f64>,
) -> (f64, f64) {
    let plate = uniform_properties::<f64>(shape, 633.0, 0.0159, &PlateQuadrature::default());
    let m = model::build(kind, ModelParts::new(shape, plate, setup, options));
    let e = |y: &[f64]| {
        let en = m.energies(y[0], y[1]);
        en.kinetic + en.potential - y[3] - y[4]
    };
    let e0 = e(&r.samples[0].y);
    let drift = r
        .samples
        .iter()
        .map(|s| (e(&s.y) - e0).abs())
        .fold(0.0, f64::max);
    let scale = r
        .samples
        .iter()
        .map(|s| m.energies(s.y[0], s.y[1]).kinetic.abs().max(s.y[3].abs()))
        .fold(0.0, f64::max);
    (drift, scale)
}

#[test]
fn exact_model_conserves_energy_without_friction() {
    let all_kinds = vec![
        CarriedMass {
            mass: 3.0,
            moves: Moves::Both,
            weight_on_shape: true,
            name: None,
        },
        CarriedMass {
            mass: 20.0,
            moves: Moves::Horizontal,
            weight_on_shape: false,
            name: None,
        },
        CarriedMass {
            mass: 5.0,
            moves: Moves::Vertical,
            weight_on_shape: true,
            name: None,
        },
    ];
    let cases: Vec<(&str, kinshape::shape::AnyShape, Setup, f64)> = vec![
        (
            "KS1 ground, all carried kinds, Fh",
            ks1(),
            ground(200.0, 15.0, all_kinds.clone(), None),
            5.5,
        ),
        ("KS1 platform", ks1(), platform(120.0, None), 6.1),
        (
            "KS2 ground, closed, rolls past 2π",
            ks2(),
            ground(150.0, 0.0, all_kinds, None),
            4.0,
        ),
    ];
    for (name, shape, setup, theta0) in cases {
        let shape = &shape;
        let options = ModelOptions::default();
        let r = run::<f64>(
            ModelKind::Exact,
            shape,
            &setup,
            options,
            theta0,
            0.0,
            &settings(1.5, DOPRI),
        );
        let (drift, scale) = energy_drift(ModelKind::Exact, shape, &setup, options, &r);
        assert!(
            scale > 0.1,
            "{name}: the shape should move (scale {scale} J)"
        );
        assert!(
            drift < 1e-8 * scale,
            "{name}: energy drift {drift:e} J of {scale} J (stop: {:?})",
            r.stop
        );
    }
}

#[test]
fn closed_shape_wraps_past_its_range() {
    let setup = ground(
        150.0,
        0.0,
        vec![CarriedMass {
            mass: 5.0,
            moves: Moves::Both,
            weight_on_shape: false,
            name: None,
        }],
        None,
    );
    let r = run::<f64>(
        ModelKind::Exact,
        &ks2(),
        &setup,
        ModelOptions::default(),
        4.0,
        0.0,
        &settings(3.0, DOPRI),
    );
    assert_eq!(r.stop, StopReason::Duration);
    let theta_max = r.samples.iter().map(|s| s.y[0]).fold(f64::MIN, f64::max);
    assert!(
        theta_max > TAU,
        "KS2 rolls on past θ = 2π: max θ = {theta_max}"
    );
}

#[test]
fn a_circle_does_not_roll() {
    let circle = formula("0.1", 0.0, TAU);
    for kind in [ModelKind::Paper, ModelKind::Exact] {
        for setup in [
            ground(
                500.0,
                0.0,
                vec![CarriedMass {
                    mass: 50.0,
                    moves: Moves::Horizontal,
                    weight_on_shape: false,
                    name: None,
                }],
                None,
            ),
            platform(120.0, None),
        ] {
            let r = run::<f64>(
                kind,
                &circle,
                &setup,
                ModelOptions::default(),
                1.0,
                0.0,
                &settings(2.0, DOPRI),
            );
            for s in &r.samples {
                assert!(
                    s.y[1].abs() < 1e-14 && s.y[2].abs() < 1e-14 && (s.y[0] - 1.0).abs() < 1e-14,
                    "{kind:?}: moved {:?}",
                    s.y
                );
            }
        }
    }
}

#[test]
fn log_spiral_models_differ_only_by_the_half_m_prime_term() {
    let spiral = formula("0.08*exp(0.3*theta)", 0.0, TAU);
    let setup = platform(120.0, None);
    let plate = uniform_properties::<f64>(&spiral, 633.0, 0.0159, &PlateQuadrature::default());
    let exact_opts = ModelOptions {
        plate_mass: Some(PlateMass::None),
        ..Default::default()
    };
    let paper_opts = ModelOptions {
        carrier_inertia: true,
        ..Default::default()
    };
    let exact = model::build(
        ModelKind::Exact,
        ModelParts::new(&spiral, plate, &setup, exact_opts),
    );
    let paper = model::build(
        ModelKind::Paper,
        ModelParts::new(&spiral, plate, &setup, paper_opts),
    );
    for theta in [1.0, 2.5, 4.0, 5.5] {
        let r = Shape::<f64>::radius(&spiral, theta);
        assert!(kinshape::geometry::psi_prime(&r).abs() < 1e-14, "ψ' = 0");
        let rate = 3.0;
        assert!(
            (exact.theta_rate(theta, rate) - paper.theta_rate(theta, rate)).abs() < 1e-13,
            "φ̇ = −θ̇ on a log spiral"
        );
        let (de, me) = exact.drive_and_mass(0.0, theta, rate);
        let (dp, mp) = paper.drive_and_mass(0.0, theta, rate);
        assert!(rel(me, mp) < 1e-13, "same inertia: {me} vs {mp}");
        // d/dφ = −d/dθ here (κ = 1).
        let h = 1e-6;
        let dm_dphi = -(exact.drive_and_mass(0.0, theta + h, 0.0).1
            - exact.drive_and_mass(0.0, theta - h, 0.0).1)
            / (2.0 * h);
        assert!(
            (de - dp + 0.5 * dm_dphi * rate * rate).abs() < 1e-6 * dp.abs(),
            "θ = {theta}: exact − paper = −½M'q̇²"
        );
        let (d0, _) = exact.drive_and_mass(0.0, theta, 0.0);
        assert!(
            (d0 - paper.drive_and_mass(0.0, theta, 0.0).0).abs() < 1e-12 * d0.abs(),
            "equal at rest"
        );
    }
}

#[test]
fn adaptive_and_fixed_step_agree() {
    let setup = platform(120.0, smooth());
    let reference = run::<f64>(
        ModelKind::Exact,
        &ks1(),
        &setup,
        ModelOptions::default(),
        6.1,
        0.0,
        &settings(
            0.8,
            Method::Dopri {
                rtol: 1e-12,
                atol: 1e-14,
                max_step: 0.002,
            },
        ),
    );
    let adaptive = run::<f64>(
        ModelKind::Exact,
        &ks1(),
        &setup,
        ModelOptions::default(),
        6.1,
        0.0,
        &settings(
            0.8,
            Method::Dopri {
                rtol: 1e-8,
                atol: 1e-10,
                max_step: 0.005,
            },
        ),
    );
    let fixed = run::<f64>(
        ModelKind::Exact,
        &ks1(),
        &setup,
        ModelOptions::default(),
        6.1,
        0.0,
        &settings(0.8, Method::Rk4 { dt: 2e-4 }),
    );
    let x_ref = reference.end.y[2];
    assert!(x_ref > 0.3, "KS1 pushes the platform: {x_ref}");
    assert!(
        (adaptive.end.y[2] - x_ref).abs() < 1e-6,
        "adaptive {:e}",
        adaptive.end.y[2] - x_ref
    );
    assert!(
        (fixed.end.y[2] - x_ref).abs() < 1e-7,
        "rk4 {:e}",
        fixed.end.y[2] - x_ref
    );
}

#[test]
fn paper_fixed_step_converges_at_fourth_order() {
    // Friction off: tanh(v/0.01) makes the start stiff, which is a statement about friction, not the scheme.
    let setup = platform(120.0, None);
    let end = |method| {
        run::<f64>(
            ModelKind::Paper,
            &ks1(),
            &setup,
            ModelOptions::default(),
            6.1,
            0.0,
            &settings(0.6, method),
        )
        .end
        .y[2]
    };
    let reference = end(Method::Dopri {
        rtol: 1e-12,
        atol: 1e-14,
        max_step: 0.001,
    });
    let e1 = (end(Method::Rk4 { dt: 0.002 }) - reference).abs();
    let e2 = (end(Method::Rk4 { dt: 0.001 }) - reference).abs();
    let ratio = e1 / e2;
    eprintln!("paper model, x(0.6 s) error: dt 0.002 s {e1:e} m, dt 0.001 s {e2:e} m");
    assert!(e1 < 1e-5, "dt = 0.002 s is accurate to {e1:e} m");
    assert!(
        (10.0..24.0).contains(&ratio),
        "RK4 error ratio for halving dt: {ratio} (expected ≈16)"
    );
    let f1 = (end(Method::Euler { dt: 0.0004 }) - reference).abs();
    let f2 = (end(Method::Euler { dt: 0.0002 }) - reference).abs();
    assert!(
        (1.6..2.5).contains(&(f1 / f2)),
        "Euler error ratio {} (expected ≈2)",
        f1 / f2
    );
}

#[test]
fn edge_corner_event_is_located_precisely() {
    // KS1 released at 6.1 rad: the corner of the radial edge at 2π touches near θ = 1.6.
    let setup = platform(120.0, None);
    let stop = |rtol: f64| {
        run::<f64>(
            ModelKind::Exact,
            &ks1(),
            &setup,
            ModelOptions::default(),
            6.1,
            0.0,
            &settings(
                3.0,
                Method::Dopri {
                    rtol,
                    atol: rtol * 1e-2,
                    max_step: 0.005,
                },
            ),
        )
    };
    let (a, b) = (stop(1e-11), stop(1e-13));
    assert_eq!(a.stop, StopReason::EdgeCorner { edge_angle: TAU });
    assert!(
        (a.end.t - b.end.t).abs() < 1e-9,
        "event time {} vs {}",
        a.end.t,
        b.end.t
    );
    let theta = a.end.y[0];
    assert!(
        (1.4..1.8).contains(&theta),
        "corner touches near θ = 1.6, got {theta}"
    );
    let r = Shape::<f64>::radius(&ks1(), theta);
    let psi = kinshape::geometry::psi(&r);
    let corner = kinshape::geometry::support_distance(&r)
        - Shape::<f64>::radius(&ks1(), TAU).r * (theta + psi - TAU).sin();
    assert!(
        corner.abs() < 1e-9,
        "corner height at the event {corner:e} m"
    );
}

/// R = a exp(b θ + c sin θ) with c a scalar (possibly dual) parameter.
struct Wobbly<D> {
    c: D,
}

impl<D: Scalar> Shape<D> for Wobbly<D> {
    fn domain(&self) -> Domain {
        Domain {
            from: 0.0,
            to: TAU,
            closed: false,
        }
    }
    fn radius(&self, theta: D) -> Radius<D> {
        let (s, co) = theta.sin_cos();
        let g = self.c * s + theta * 0.32;
        let (g1, g2, g3) = (self.c * co + 0.32, -(self.c * s), -(self.c * co));
        let r = g.exp() * 0.06985;
        Radius {
            r,
            dr: r * g1,
            ddr: r * (g2 + g1 * g1),
            dddr: r * (g3 + g1 * g2 * 3.0 + g1 * g1 * g1),
        }
    }
}

#[test]
fn dual_derivatives_of_travel_match_finite_differences() {
    let s = settings(0.5, Method::Rk4 { dt: 1e-3 });
    let setups = [
        ("platform", platform(120.0, smooth()), 6.1),
        (
            "ground",
            ground(
                300.0,
                0.0,
                vec![CarriedMass {
                    mass: 40.0,
                    moves: Moves::Horizontal,
                    weight_on_shape: false,
                    name: None,
                }],
                smooth(),
            ),
            5.0,
        ),
    ];
    for (name, setup, theta0) in &setups {
        for kind in [ModelKind::Paper, ModelKind::Exact] {
            let c = 0.2;
            let dual = run::<Dual64>(
                kind,
                &Wobbly {
                    c: Dual64::from_re(c).derivative(),
                },
                setup,
                ModelOptions::default(),
                *theta0,
                0.0,
                &s,
            );
            let x = |c: f64| {
                run::<f64>(
                    kind,
                    &Wobbly { c },
                    setup,
                    ModelOptions::default(),
                    *theta0,
                    0.0,
                    &s,
                )
                .end
                .y[2]
            };
            let h = 1e-6;
            let fd = (x(c + h) - x(c - h)) / (2.0 * h);
            let ad = dual.end.y[2].eps;
            assert!(
                (dual.end.y[2].re - x(c)).abs() < 1e-13,
                "{name} {kind:?}: dual value = f64 value"
            );
            assert!(
                (ad - fd).abs() < 1e-6 * fd.abs().max(1e-3),
                "{name} {kind:?}: dx/dc dual {ad} vs FD {fd}"
            );
        }
    }
}

#[test]
fn stick_slip_stays_put_below_static_friction() {
    // KS2 at 3.6 rad: |cot ψ| = 0.71 |sin 3.6| = 0.31 < μ_s = 0.35.
    let friction = Some(Friction {
        mu_s: 0.35,
        mu_k: 0.125,
        c_f: 9.0,
        treatment: Treatment::StickSlip,
        eps: 0.01,
        normal_force: None,
        viscous: None,
        rolling_arm: 0.0,
    });
    let r = run::<f64>(
        ModelKind::Paper,
        &ks2(),
        &platform(120.0, friction),
        ModelOptions::default(),
        3.6,
        0.0,
        &settings(1.0, DOPRI),
    );
    assert!(matches!(r.stop, StopReason::Stuck { .. }), "{:?}", r.stop);
    assert!(r.samples.iter().all(|s| s.y[2] == 0.0));
    // Released at 4.9 it moves, swings back through θ = 2π and stops or reverses.
    let r = run::<f64>(
        ModelKind::Paper,
        &ks2(),
        &platform(120.0, friction),
        ModelOptions::default(),
        4.9,
        0.0,
        &settings(2.0, DOPRI),
    );
    assert!(r.phases >= 2, "stick–slip phases: {}", r.phases);
    let x_max = r.samples.iter().map(|s| s.y[2].abs()).fold(0.0, f64::max);
    assert!(x_max > 0.1);
}

#[test]
fn rolling_resistance_adds_its_arm_to_the_static_limit() {
    // KS2 at 3.6 rad on the rig: at rest the drive is Fv·|R cos ψ| and
    // friction can hold Fv(μ_s R sin ψ + e). With μ_s = 0.25 the shape rolls
    // without an arm; an arm just above (|R cos ψ| − μ_s R sin ψ) holds it.
    let theta: f64 = 3.6;
    let r = 5.0 * 0.0254 * (0.71 * (1.0 - theta.cos())).exp();
    let dr = r * 0.71 * theta.sin();
    let s = (r * r + dr * dr).sqrt();
    let arm = ((r * dr).abs() - 0.25 * r * r) / s;
    assert!(arm > 0.0);
    let with_arm = |e: f64| {
        Some(Friction {
            mu_s: 0.25,
            mu_k: 0.1,
            c_f: 9.0,
            treatment: Treatment::StickSlip,
            eps: 0.01,
            normal_force: None,
            viscous: None,
            rolling_arm: e,
        })
    };
    let go = |e: f64| {
        run::<f64>(
            ModelKind::Paper,
            &ks2(),
            &platform(120.0, with_arm(e)),
            ModelOptions::default(),
            theta,
            0.0,
            &settings(0.5, DOPRI),
        )
    };
    assert!(!matches!(go(0.0).stop, StopReason::Stuck { .. }));
    assert!(!matches!(go(0.98 * arm).stop, StopReason::Stuck { .. }));
    assert!(matches!(go(1.02 * arm).stop, StopReason::Stuck { .. }));
}

#[test]
fn rolling_resistance_and_viscous_friction_keep_the_energy_balance() {
    // The exact model's books balance with any resistance: T + V − W_load −
    // W_friction stays constant. Both additions resist more at every speed,
    // so along the path the shape is slower and it travels less in the time.
    let shape = ks1();
    let base = smooth().unwrap();
    let mut travel = Vec::new();
    for f in [
        base,
        Friction {
            rolling_arm: 0.004,
            ..base
        },
        Friction {
            viscous: Some(0.5),
            ..base
        },
    ] {
        let setup = platform(120.0, Some(f));
        let options = ModelOptions::default();
        let r = run::<f64>(
            ModelKind::Exact,
            &shape,
            &setup,
            options,
            6.1,
            0.0,
            &settings(0.6, DOPRI),
        );
        let (drift, scale) = energy_drift(ModelKind::Exact, &shape, &setup, options, &r);
        assert!(drift < 1e-7 * scale, "{f:?}: drift {drift:e} of {scale} J");
        travel.push(r.samples.last().unwrap().y[2].abs());
    }
    assert!(travel[1] < travel[0] && travel[2] < travel[0], "{travel:?}");
}

#[test]
fn dynamic_contact_load_and_rail_friction_keep_the_energy_balance() {
    // Each path of resistance is a generalised force solved with q̈: the
    // books still balance, T + V − W_load − W_friction constant. The rail
    // resists on top of the track, so the shape travels less in the time.
    let shape = ks1();
    let setup = platform(120.0, smooth());
    let no_track = Friction {
        mu_s: 0.0,
        mu_k: 0.0,
        c_f: 0.0,
        ..smooth().unwrap()
    };
    let rail_only = platform(120.0, Some(no_track));
    let load = ModelOptions {
        contact_load: true,
        ..ModelOptions::default()
    };
    let rail = ModelOptions {
        rail_friction: 0.3,
        ..ModelOptions::default()
    };
    let both = ModelOptions {
        contact_load: true,
        rail_friction: 0.3,
        ..ModelOptions::default()
    };
    let mut travel = Vec::new();
    for (setup, options) in [
        (&setup, load),
        (&setup, both),
        (&setup, rail),
        (&rail_only, rail),
    ] {
        let r = run::<f64>(
            ModelKind::Exact,
            &shape,
            setup,
            options,
            6.1,
            0.0,
            &settings(0.6, DOPRI),
        );
        let (drift, scale) = energy_drift(ModelKind::Exact, &shape, setup, options, &r);
        assert!(
            drift < 1e-7 * scale,
            "{options:?}: drift {drift:e} of {scale} J"
        );
        let end = r.samples.last().unwrap();
        assert!(end.y[4] < 0.0, "{options:?}: friction did no work");
        travel.push(end.y[2].abs());
    }
    assert!(travel[1] < travel[0], "{travel:?}");
}

#[test]
fn contact_load_on_a_circle_is_the_static_weight() {
    // A centred circle keeps its axle at one height: ÿ_O = 0, so the
    // contact carries Fv and the plate's weight, and the track that plus the
    // platform's, at any speed; the load does not depend on q̈.
    let a = 0.1;
    let shape = formula(&format!("{a}"), 0.0, std::f64::consts::TAU);
    let setup = platform(120.0, smooth());
    let plate = uniform_properties::<f64>(&shape, 633.0, 0.0159, &PlateQuadrature::default());
    let m = model::build(
        ModelKind::Exact,
        ModelParts::new(
            &shape,
            plate,
            &setup,
            ModelOptions {
                contact_load: true,
                ..ModelOptions::default()
            },
        ),
    );
    for (theta, rate) in [(0.3, 0.0), (2.0, 3.0), (5.0, -7.0)] {
        let f = m.forces(0.0, theta, rate);
        let l = f.load.expect("a dynamic load");
        let weight = 120.0 + plate.mass * 9.81;
        assert!(rel(l.contact, weight) < 1e-12, "{} vs {weight}", l.contact);
        assert!(l.contact_accel.abs() < 1e-12 && l.normal_accel.abs() < 1e-12);
        assert!(rel(f.normal, weight + 2.5 * 9.81) < 1e-12);
        assert_eq!(l.rail_arm, 0.0);
    }
    // Off by default: no dynamic load at all, N = Fv.
    let off = model::build(
        ModelKind::Exact,
        ModelParts::new(&shape, plate, &setup, ModelOptions::default()),
    );
    let f = off.forces(0.0, 1.0, 2.0);
    assert!(f.load.is_none() && f.normal == 120.0);
}

#[test]
fn dynamic_contact_load_is_the_vertical_momentum_balance() {
    // With the plate's mass at the axle, everything the contact carries
    // moves with the axle's height y_O = p(θ): N_c = Fv + m g + (m_app + m) ÿ_O.
    // ÿ_O by central differences of p along the run against the model's
    // N₀ + N₁ q̈ with q̈ solved: an independent route to the same load.
    let shape = ks1();
    let setup = platform(120.0, smooth());
    let options = ModelOptions {
        contact_load: true,
        plate_mass: Some(PlateMass::Axle),
        ..ModelOptions::default()
    };
    let plate = uniform_properties::<f64>(&shape, 633.0, 0.0159, &PlateQuadrature::default());
    let m = model::build(
        ModelKind::Exact,
        ModelParts::new(&shape, plate, &setup, options),
    );
    let r = run::<f64>(
        ModelKind::Exact,
        &shape,
        &setup,
        options,
        6.1,
        0.0,
        &settings(0.6, DOPRI),
    );
    let dynamics = kinshape::simulate::Dynamics {
        model: m.as_ref(),
        friction: setup.friction,
        direction: None,
        energy: false,
    };
    let height = |k: usize| kinshape::model::contact::contact(&shape, r.samples[k].y[0]).support;
    let dt = r.samples[1].t - r.samples[0].t;
    let carried = 120.0 / 9.81 + plate.mass;
    let mut largest: f64 = 0.0;
    for k in 1..r.samples.len() - 1 {
        let y = &r.samples[k].y;
        let (accel, _) = dynamics.acceleration(r.samples[k].t, y[0], y[1]);
        let l = m.forces(r.samples[k].t, y[0], y[1]).load.unwrap();
        let model_load = l.contact + l.contact_accel * accel;
        let y_dd = (height(k + 1) - 2.0 * height(k) + height(k - 1)) / (dt * dt);
        let balance = 120.0 + plate.mass * 9.81 + carried * y_dd;
        largest = largest.max((carried * y_dd).abs());
        // Not in the first 50 ms: smooth friction's tanh(v/ε) switches on
        // within a few ms of release, faster than differences at 5 ms follow.
        assert!(
            r.samples[k].t < 0.05 || (model_load - balance).abs() < 3e-4 * balance,
            "t {}: {model_load} vs {balance}",
            r.samples[k].t
        );
    }
    // The check has teeth: the axle's acceleration moves the load by more
    // than the tolerance.
    assert!(largest > 1.0, "{largest}");
}
