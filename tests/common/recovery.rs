//! The recovery suite: design problems with a known answer. A true shape
//! is simulated, its motion (with or without noise) is the target, and the
//! design starts elsewhere; recovered means the designed shape, simulated
//! again, follows the noise-free truth within the tolerance (or 1.2× the
//! noise). Shared by tests/recovery_suite.rs and benches/recovery.rs.
#![allow(dead_code)]

use kinshape::design::{
    prepare, solve_prepared, DesignOutcome, DesignProblem, Prepared, TargetKind,
};
use kinshape::friction::Treatment;
use kinshape::model::ModelKind;
use kinshape::optim::{rms, LeastSquares, Silent};
use kinshape::problem::{Problem, ProblemSpec};

/// The rig a case runs on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Rig {
    /// The paper's platform rig (Fv 120 N, 2.5 kg platform).
    Platform,
    /// Rolling on the ground with a body on the axle (Fv 600 N, 60 kg).
    Ground,
}

/// Where the design starts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StartKind {
    /// The problem's shape, near the truth (a KS2-like profile).
    Plain,
    /// The KS equation's warm start from the target.
    KsWarm,
    /// A far start: a circle, or an opposite profile.
    Far,
}

/// One recovery problem.
#[derive(Debug, Clone)]
pub struct Case {
    /// A short name.
    pub name: &'static str,
    /// The true shape, a formula in theta.
    pub truth: &'static str,
    /// The start shape, a formula in theta.
    pub start: &'static str,
    /// The start's kind (KsWarm asks for the warm start).
    pub start_kind: StartKind,
    /// Range of the shape (closed when 0..2π).
    pub range: (f64, f64),
    /// Spline knots.
    pub knots: usize,
    /// The target channel's name in problem files.
    pub channel: &'static str,
    /// The RMS tolerance, in the channel's SI unit.
    pub tolerance: f64,
    /// Release angle, rad.
    pub theta0: f64,
    /// Gaussian noise added to the target, in the channel's SI unit (0: none).
    pub noise: f64,
    /// The rig.
    pub rig: Rig,
    /// The model the truth is simulated and the shape designed with.
    pub model: ModelKind,
    /// How friction's sign is treated (the truth's run and the design's).
    pub treatment: Treatment,
    /// More keys of the design's solver section, as JSON (`""`: none).
    pub solver: &'static str,
}

const TAU: f64 = std::f64::consts::TAU;
const KS2: &str = "0.127*exp(-0.71*cos(theta))";
const KS2_START: &str = "0.127*exp(-0.30*cos(theta))";

fn closed(name: &'static str, truth: &'static str, knots: usize, channel: &'static str) -> Case {
    let tolerance = match channel {
        "x" => 5e-4,
        "v" => 5e-3,
        "a" => 5e-2,
        "theta" => 1e-3,
        "omega" => 1e-2,
        _ => 0.5,
    };
    Case {
        name,
        truth,
        start: KS2_START,
        start_kind: StartKind::Plain,
        range: (0.0, TAU),
        knots,
        channel,
        tolerance,
        theta0: 4.9,
        noise: 0.0,
        rig: Rig::Platform,
        model: ModelKind::Paper,
        treatment: Treatment::Smooth,
        solver: "",
    }
}

/// Every case of the suite: channels x, v, θ, θ̈, a and ω; 16 to 128 knots;
/// closed and open shapes and a sector; the platform and the ground rig; 0
/// and 1 mm noise; plain, KS-warm and far starts; release angles away from
/// the benchmark's.
pub fn cases() -> Vec<Case> {
    let mut out = closed_shapes();
    out.extend(variants());
    out.extend(starts_users_bring());
    out
}

/// Closed wheels recovered as they are: KS2 on every channel and knot count,
/// and shapes unlike it (lobed, shifted, five-term ones that creep or stick).
fn closed_shapes() -> Vec<Case> {
    vec![
        closed("ks2 x 16", KS2, 16, "x"),
        closed("ks2 x 32", KS2, 32, "x"),
        closed("ks2 x 64", KS2, 64, "x"),
        closed("ks2 x 128", KS2, 128, "x"),
        closed("ks2 v 16", KS2, 16, "v"),
        closed("ks2 theta 16", KS2, 16, "theta"),
        closed("ks2 omega 16", KS2, 16, "omega"),
        closed("ks2 theta_ddot 16", KS2, 16, "theta_ddot"),
        closed("ks2 a 16", KS2, 16, "a"),
        closed("ks2 a 32", KS2, 32, "a"),
        closed(
            "lobed x 32",
            "0.127*exp(-0.5*cos(theta)+0.15*sin(2*theta))",
            32,
            "x",
        ),
        closed("shifted x 32", "0.10*exp(-0.6*cos(theta-0.5))", 32, "x"),
        closed(
            "two-lobe x 32",
            "0.14*exp(-0.4*cos(theta)-0.15*cos(2*theta))",
            32,
            "x",
        ),
        closed("rotated x 64", "0.127*exp(-0.71*cos(theta+0.4))", 64, "x"),
        // Creeps at 11 mm for 60 iterations when solved at 32 knots directly
        // (recovered at 16 and 64): the knot continuation's case.
        closed(
            "five-term x 32 (creeps directly)",
            "0.115*exp(-0.559*cos(theta)-0.2*sin(theta)-0.038*cos(2*theta)-0.022*sin(2*theta)+0.029*cos(3*theta))",
            32,
            "x",
        ),
        // Shapes no earlier case resembles, on which the wheel sticks within
        // one sample (the acceleration falls from ~7 m/s² to 0): the cases
        // the jump-free stage and the fallback integration are for.
        closed(
            "five-term a 16 (sticks)",
            "0.118*exp(-0.339*cos(theta)+0.085*sin(theta)+0.010*cos(2*theta)+0.023*sin(2*theta)+0.016*cos(3*theta))",
            16,
            "a",
        ),
        // The wheel creeps on static friction for 0.6 s, then breaks away:
        // 4.6 mm after 27 iterations directly; the horizon continuation's case.
        closed(
            "five-term x 16 (creeps, then breaks away)",
            "0.110*exp(-0.478*cos(theta)-0.374*sin(theta)+0.082*cos(2*theta)-0.061*sin(2*theta)-0.030*cos(3*theta))",
            16,
            "x",
        ),
        closed(
            "five-term theta_ddot 16 (sticks)",
            "0.110*exp(-0.339*cos(theta)-0.062*sin(theta)-0.009*cos(2*theta)+0.038*sin(2*theta)+0.012*cos(3*theta))",
            16,
            "theta_ddot",
        ),
    ]
}

/// The same problems changed one way each: a far start, noise, another
/// release angle, a KS warm start, open shapes and a sector, the ground rig.
fn variants() -> Vec<Case> {
    let mut out = vec![
        Case {
            theta0: 1.75,
            start: "0.12+0*theta",
            start_kind: StartKind::Far,
            ..closed(
                "trilobe x 16 from a circle",
                "0.12*exp(0.09*cos(3*theta))",
                16,
                "x",
            )
        },
        Case {
            noise: 1e-3,
            ..closed("ks2 x 16, 1 mm noise", KS2, 16, "x")
        },
        Case {
            noise: 1e-3,
            ..closed("ks2 x 64, 1 mm noise", KS2, 64, "x")
        },
        Case {
            theta0: 5.3,
            ..closed("ks2 x 16, released at 5.3", KS2, 16, "x")
        },
        Case {
            theta0: 4.5,
            ..closed("ks2 x 32, released at 4.5", KS2, 32, "x")
        },
        Case {
            start: "0.10+0*theta",
            start_kind: StartKind::Far,
            ..closed("ks2 x 16 from a circle", KS2, 16, "x")
        },
        Case {
            start_kind: StartKind::KsWarm,
            ..closed("ks2 x 16, KS warm start", KS2, 16, "x")
        },
    ];
    // Open shapes, 12 knots, on x and θ: a spiral of 5.5 rad released near
    // its end; a sector of 2 rad, whose contact runs to its edge, so every
    // knot but the last is shaped by the motion.
    let open = [
        (
            ["open spiral x 12", "open spiral theta 12"],
            "0.05*exp(0.25*theta+0.03*sin(theta))",
            "0.05*exp(0.12*theta)",
            5.5,
            5.3,
        ),
        (
            ["sector x 12", "sector theta 12"],
            "0.08*exp(0.4*theta)",
            "0.08*exp(0.3*theta)",
            2.0,
            1.8,
        ),
    ];
    for (names, truth, start, end, theta0) in open {
        for (name, channel) in names.into_iter().zip(["x", "theta"]) {
            out.push(Case {
                truth,
                start,
                range: (0.0, end),
                theta0,
                ..closed(name, KS2, 12, channel)
            });
        }
    }
    out.push(Case {
        rig: Rig::Ground,
        ..closed("ks2 on the ground x 16", KS2, 16, "x")
    });
    out.push(Case {
        rig: Rig::Ground,
        ..closed("ks2 on the ground theta 32", KS2, 32, "theta")
    });
    out
}

/// An open spiral steep enough to roll under stick–slip (S' = 0.45 > μ_s).
const STEEP_SPIRAL: &str = "0.03*exp(0.45*theta)";

/// Cases of the kinds issue 35 names: a narrow contact arc (released where
/// the contact sweeps 0.72 rad, so few knots are shaped), starts a user
/// brings on both models (a circle, KS2's start mirrored, starts that
/// static friction holds at the release), an `a` target from a circle,
/// and a noisy `a` target on an open spiral.
fn starts_users_bring() -> Vec<Case> {
    let exact = |c: Case| Case {
        model: ModelKind::Exact,
        ..c
    };
    let sticking = |c: Case| Case {
        treatment: Treatment::StickSlip,
        ..c
    };
    let circle = |c: Case| Case {
        start: "0.10+0*theta",
        start_kind: StartKind::Far,
        ..c
    };
    let mirrored = |c: Case| Case {
        start: "0.127*exp(0.30*cos(theta))",
        start_kind: StartKind::Far,
        ..c
    };
    let spiral = |c: Case| Case {
        truth: STEEP_SPIRAL,
        start: "0.03*exp(0.30*theta)",
        range: (0.0, 5.0),
        theta0: 4.8,
        ..c
    };
    let noisy_spiral = |name| Case {
        truth: "0.03*exp(0.45*theta+0.03*sin(theta))",
        start: "0.03*exp(0.38*theta)",
        range: (0.0, 5.0),
        theta0: 4.8,
        noise: 0.2,
        tolerance: 0.22,
        ..closed(name, KS2, 32, "a")
    };
    let narrow = |name, knots| Case {
        theta0: 5.65,
        ..closed(name, KS2, knots, "x")
    };
    vec![
        narrow("ks2 x 32, narrow arc (released at 5.65)", 32),
        narrow("ks2 x 64, narrow arc (released at 5.65)", 64),
        exact(circle(closed(
            "ks2 x 16 from a circle, exact",
            KS2,
            16,
            "x",
        ))),
        mirrored(closed("ks2 x 16 from a mirrored start", KS2, 16, "x")),
        exact(mirrored(closed(
            "ks2 x 16 from a mirrored start, exact",
            KS2,
            16,
            "x",
        ))),
        sticking(circle(closed(
            "ks2 x 16 from a circle, stick-slip",
            KS2,
            16,
            "x",
        ))),
        exact(sticking(circle(closed(
            "ks2 x 16 from a circle, stick-slip, exact",
            KS2,
            16,
            "x",
        )))),
        sticking(spiral(closed(
            "spiral x 12 from a start held at the release",
            KS2,
            12,
            "x",
        ))),
        exact(sticking(spiral(closed(
            "spiral x 12 from a start held at the release, exact",
            KS2,
            12,
            "x",
        )))),
        circle(closed("ks2 a 16 from a circle", KS2, 16, "a")),
        noisy_spiral("open spiral a 32, 0.2 m/s² noise"),
        Case {
            solver: "\"noise\": 0.2",
            ..noisy_spiral("open spiral a 32, 0.2 m/s² noise, noise stop")
        },
    ]
}

/// The problem file of a case, as text (the target simulated from the truth).
pub fn problem_json(case: &Case) -> String {
    let setup = match case.rig {
        Rig::Platform => {
            r#"{"kind": "platform", "platform_mass": 2.5, "fv": 120.0,
            "friction": {"mu_s": 0.35, "mu_k": 0.125, "c_f": 9.0, "treatment": "smooth", "eps": 0.01}}"#
        }
        Rig::Ground => {
            r#"{"kind": "ground", "fv": 600.0, "axle_mass": 60.0,
            "friction": {"mu_s": 0.6, "mu_k": 0.4, "c_f": 9.0, "treatment": "smooth", "eps": 0.01}}"#
        }
    };
    let periodic = case.range.1 - case.range.0 > TAU - 1e-9;
    let initial = if case.start_kind == StartKind::KsWarm {
        "warm_start"
    } else {
        "shape"
    };
    format!(
        r#"{{
  "name": "recovery: {name}",
  "shape": {{"formula": "{start}", "from": {from}, "to": {to}}},
  "plate": {{"density": 633.0, "thickness": 0.0159}},
  "setup": {setup},
  "model": {model},
  "start": {{"theta": {theta0}, "omega": 0.0}},
  "duration": 0.8,
  "output_rate": 120,
  "integrator": {{"method": "rk4", "dt": 0.0008333333333333334}},
  "design": {{
    "knots": {knots},
    "periodic": {periodic},
    "initial": "{initial}",
    "targets": [{{"channel": "{channel}",
                 "simulate": {{"formula": "{truth}", "from": {from}, "to": {to}}},
                 "times": {{"from": 0.008333333333333333, "to": 0.8, "step": 0.008333333333333333}}}}],
    "constraints": {{"r_min": 0.02, "r_max": 0.4, "convex": true, "samples": 256}},
    "solver": {{"rms_tolerance": {tolerance}, "max_iterations": 60{solver}}}
  }}
}}"#,
        name = case.name,
        start = case.start,
        truth = case.truth,
        from = case.range.0,
        to = case.range.1,
        theta0 = case.theta0,
        knots = case.knots,
        channel = case.channel,
        tolerance = case.tolerance,
        model = serde_json::to_string(&case.model).expect("a model kind serialises"),
        solver = if case.solver.is_empty() {
            String::new()
        } else {
            format!(", {}", case.solver)
        },
    )
    .replace(
        "\"treatment\": \"smooth\"",
        &format!(
            "\"treatment\": {}",
            serde_json::to_string(&case.treatment).expect("a treatment serialises")
        ),
    )
}

/// What one recovery came to.
pub struct Recovery {
    /// The design's own outcome (against the target it was given).
    pub outcome: DesignOutcome,
    /// RMS of the designed motion against the noise-free truth.
    pub rms_truth: f64,
    /// What recovered means for this case: the tolerance, or 1.2× the noise.
    pub threshold: f64,
    /// Seconds of the solve.
    pub seconds: f64,
}

impl Recovery {
    /// Whether the truth was recovered.
    pub fn recovered(&self) -> bool {
        self.rms_truth <= self.threshold && self.outcome.summary.constraints_ok
    }
}

/// Deterministic Gaussian noise (Box–Muller on a 64-bit LCG).
fn noise(n: usize, sigma: f64) -> Vec<f64> {
    let mut state: u64 = 0x2545_f491_4f6c_dd1d;
    let mut uniform = || {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        ((state >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    };
    (0..n)
        .map(|_| {
            let (u, v) = (uniform(), uniform());
            sigma * (-2.0 * u.ln()).sqrt() * (TAU * v).cos()
        })
        .collect()
}

fn add_noise(design: &mut DesignProblem, sigma: f64) {
    for target in &mut design.targets {
        if let TargetKind::Series { values, .. } = &mut target.kind {
            let errors = noise(values.len(), sigma);
            for (v, e) in values.iter_mut().zip(errors) {
                *v += e;
            }
        }
    }
}

/// A case's problem file parsed, built and prepared for solving (no noise).
pub fn prepared(case: &Case) -> Prepared {
    let dir = std::env::temp_dir();
    let spec: ProblemSpec = kinshape::io::parse_json(&problem_json(case), case.name).unwrap();
    let (problem, design) = Problem::with_design(spec, &dir, case.name).unwrap();
    prepare(&problem, design, case.name).unwrap()
}

/// Build, perturb by the case's noise, solve, and judge against the truth.
pub fn recover(case: &Case) -> Recovery {
    let mut prepared = prepared(case);
    let clean = prepared.design.clone();
    if case.noise > 0.0 {
        add_noise(&mut prepared.design, case.noise);
    }
    let clock = std::time::Instant::now();
    let outcome = solve_prepared(&prepared, Silent).unwrap();
    let seconds = clock.elapsed().as_secs_f64();
    let rms_truth = rms(&clean.residuals(&outcome.p));
    let threshold = case.tolerance.max(1.2 * case.noise);
    Recovery {
        outcome,
        rms_truth,
        threshold,
        seconds,
    }
}

/// A case as the CasADi + IPOPT anchor (benches/anchor/anchor.py) reads
/// it: every constant of the built design, the start point and the target
/// values (noise included) exactly as kinshape's solve gets them, the
/// noise-free truth, and kinshape's own run at the start and its J_O there,
/// so the anchor can check its forward model against this one. Err names
/// what the anchor cannot solve (it takes periodic platform-rig designs with
/// smooth friction, a constant Fv, RK4 and a uniform plate).
pub fn anchor_json(case: &Case) -> Result<String, String> {
    use kinshape::integrate::Method;
    use kinshape::load::Load;
    use kinshape::model::Rig as SetupRig;
    use kinshape::plate::Plate;

    let dir = std::env::temp_dir();
    let spec: ProblemSpec =
        kinshape::io::parse_json(&problem_json(case), case.name).map_err(|e| e.to_string())?;
    let (problem, design) =
        Problem::with_design(spec, &dir, case.name).map_err(|e| e.to_string())?;
    let mut prepared = prepare(&problem, design, case.name).map_err(|e| e.to_string())?;
    let clean = prepared.design.clone();
    if case.noise > 0.0 {
        add_noise(&mut prepared.design, case.noise);
    }
    let d = &prepared.design;
    let p0 = &prepared.start.p;
    let series = |design: &DesignProblem| match design.targets.as_slice() {
        [t] => match &t.kind {
            TargetKind::Series {
                channel,
                times,
                values,
            } if t.weight == 1.0 => Ok((channel.name(), times.clone(), values.clone())),
            _ => Err("expected one series target of weight 1".to_string()),
        },
        _ => Err("expected one target".to_string()),
    };
    let (channel, times, values) = series(d)?;
    let (_, _, truth_values) = series(&clean)?;
    let setup = &d.problem.setup;
    let platform_mass = match setup.rig {
        SetupRig::Platform { platform_mass, .. } if d.basis.period().is_some() => platform_mass,
        _ => return Err("expected a periodic design on the platform rig".into()),
    };
    let Load::Constant(fv) = setup.fv else {
        return Err("expected a constant fv".into());
    };
    let friction = setup
        .friction
        .filter(|f| f.treatment == kinshape::friction::Treatment::Smooth)
        .ok_or("expected smooth friction")?;
    let paper = d.problem.model == kinshape::model::ModelKind::Paper
        && d.problem.options == kinshape::model::ModelOptions::default();
    if !paper || d.release_angle || setup.fh.is_some() || !setup.carried.is_empty() {
        return Err("expected the paper model with its default options, a fixed release angle and no fh or carried masses".into());
    }
    let Method::Rk4 { dt } = d.problem.method else {
        return Err("expected the rk4 integrator".into());
    };
    let Plate::Uniform { density, thickness } = d.problem.plate else {
        return Err("expected a uniform plate".into());
    };
    let at_p0: Vec<f64> = clean
        .residuals(p0)
        .iter()
        .zip(&truth_values)
        .map(|(r, v)| r + v)
        .collect();
    let c = &d.constraints;
    let json = serde_json::json!({
        "name": case.name,
        "periodic": true,
        "knots": d.basis.knots(),
        "theta0": d.problem.theta0,
        "omega0": d.problem.omega0,
        "duration": d.duration,
        "dt": dt,
        "channel": channel,
        "times": times,
        "values": values,
        "truth_values": truth_values,
        "truth": {"formula": case.truth, "from": case.range.0, "to": case.range.1},
        "p0": p0,
        "constraints": {
            "r_min": c.r_min, "r_max": c.r_max, "convex": c.convex,
            "convexity_margin": c.convexity_margin, "samples": c.samples,
        },
        "plate": {"density": density, "thickness": thickness},
        "quadrature_points": prepared.spec.quadrature_points,
        "rig": {
            "fv": fv, "platform_mass": platform_mass,
            "friction": {
                "mu_s": friction.mu_s, "mu_k": friction.mu_k,
                "c_f": friction.c_f, "eps": friction.eps,
            },
        },
        "rms_tolerance": case.tolerance,
        "check": {
            "values_at_p0": at_p0,
            "j_o_at_p0": d.plate_properties(&d.shape(p0)).inertia_axle,
        },
    });
    Ok(serde_json::to_string_pretty(&json).expect("a JSON value serialises"))
}
