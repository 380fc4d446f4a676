//! The design Jacobian from dual numbers against finite differences.

use std::path::Path;

use kinshape::design::build_design;
use kinshape::optim::LeastSquares;
use kinshape::problem::read_problem_and_design;

fn bench() -> (kinshape::design::DesignProblem, Vec<f64>) {
    let (problem, design) = read_problem_and_design(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/bench_recover_ks2.json"),
    )
    .unwrap();
    let spec = design.unwrap();
    build_design(&problem, &spec, "bench").unwrap()
}

fn check(design: &kinshape::design::DesignProblem, p: &[f64]) {
    let (r, jac) = design.jacobian(p);
    let plain = design.residuals(p);
    for (a, b) in r.iter().zip(&plain) {
        assert!((a - b).abs() < 1e-14, "dual value equals f64 value");
    }
    let h = 1e-6;
    for j in 0..p.len() {
        let mut up = p.to_vec();
        up[j] += h;
        let mut down = p.to_vec();
        down[j] -= h;
        let (ru, rd) = (design.residuals(&up), design.residuals(&down));
        let scale = jac.column(j).iter().map(|v| v.abs()).fold(1e-6, f64::max);
        for i in 0..r.len() {
            let fd = (ru[i] - rd[i]) / (2.0 * h);
            assert!(
                (fd - jac[(i, j)]).abs() < 1e-6 * scale + 1e-9,
                "∂r{i}/∂p{j}: dual {} vs FD {fd}",
                jac[(i, j)]
            );
        }
    }
    let c = design.constraints(p);
    for j in 0..p.len() {
        let mut up = p.to_vec();
        up[j] += h;
        let mut down = p.to_vec();
        down[j] -= h;
        let (cu, cd) = (design.constraints(&up), design.constraints(&down));
        for i in 0..c.ineq.len() {
            let fd = (cu.ineq[i] - cd.ineq[i]) / (2.0 * h);
            assert!(
                (fd - c.ineq_jac[(i, j)]).abs() < 1e-6 * fd.abs().max(1.0),
                "constraint {i} ({}), p{j}",
                c.group_of(i)
            );
        }
    }
}

#[test]
fn benchmark_jacobian_matches_finite_differences() {
    let (design, p0) = bench();
    check(&design, &p0);
    let wobbled: Vec<f64> = p0
        .iter()
        .enumerate()
        .map(|(j, v)| v + 0.05 * (j as f64 * 1.3).sin())
        .collect();
    check(&design, &wobbled);
}

/// A perfect circle on the exact model: ψ = atan2(R, R') at R' = 0 has a
/// derivative (−∂R'/R), which num-dual's atan2 (through R/R') gave as NaN,
/// so a circle start ended at iteration 0.
#[test]
fn a_circle_on_the_exact_model_has_a_finite_jacobian() {
    let (mut problem, design) = read_problem_and_design(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/bench_recover_ks2.json"),
    )
    .unwrap();
    problem.model = kinshape::model::ModelKind::Exact;
    let (design, p0) = build_design(&problem, &design.unwrap(), "circle").unwrap();
    let circle = vec![0.1f64.ln(); p0.len()];
    let (_, jac) = design.jacobian(&circle);
    assert!(jac.iter().all(|v| v.is_finite()));
    assert!(
        jac.iter().any(|v| *v != 0.0),
        "the motion depends on the shape"
    );
    check(&design, &circle);
}

/// Every constraint kind (bounds, convexity, tool radius, plate mass, fixed
/// radii) and the release angle as a variable: exact rows against central
/// differences, and the values without the Jacobian equal to those with it.
#[test]
fn every_constraint_row_matches_finite_differences() {
    let (problem, design) = read_problem_and_design(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/bench_recover_ks2.json"),
    )
    .unwrap();
    let mut spec = design.unwrap();
    spec.release_angle = true;
    spec.constraints.min_curvature_radius = Some(0.01);
    spec.constraints.max_mass = Some(0.5);
    spec.constraints.fixed_radii = vec![
        kinshape::spec::design::FixedRadius { theta: 0.3, r: 0.1 },
        kinshape::spec::design::FixedRadius { theta: 4.0, r: 0.2 },
    ];
    let (design, p0) = build_design(&problem, &spec, "bench").unwrap();
    let p: Vec<f64> = p0
        .iter()
        .enumerate()
        .map(|(j, v)| v + 0.04 * (j as f64 * 0.7).cos())
        .collect();
    let c = design.constraints(&p);
    let plain = design.constraint_values(&p);
    assert_eq!(c.ineq, plain.ineq);
    assert_eq!(c.eq, plain.eq);
    assert!(c.groups.iter().any(|g| g.name == "max_mass"));
    assert!(c.groups.iter().any(|g| g.name == "min_curvature_radius"));
    assert_eq!(c.eq.len(), 2);
    let h = 1e-6;
    for j in 0..p.len() {
        let (mut up, mut down) = (p.clone(), p.clone());
        up[j] += h;
        down[j] -= h;
        let (cu, cd) = (
            design.constraint_values(&up),
            design.constraint_values(&down),
        );
        for i in 0..c.ineq.len() {
            let fd = (cu.ineq[i] - cd.ineq[i]) / (2.0 * h);
            assert!(
                (fd - c.ineq_jac[(i, j)]).abs() < 1e-6 * fd.abs().max(1.0),
                "constraint {i} ({}), p{j}: {} vs FD {fd}",
                c.group_of(i),
                c.ineq_jac[(i, j)]
            );
        }
        for i in 0..c.eq.len() {
            let fd = (cu.eq[i] - cd.eq[i]) / (2.0 * h);
            assert!(
                (fd - c.eq_jac[(i, j)]).abs() < 1e-7,
                "fixed radius {i}, p{j}"
            );
        }
    }
    // A fixed radius is ln R there: the spline through the knots.
    let shape = design.shape(&p);
    let r = kinshape::shape::Shape::<f64>::radius(&shape, 4.0).r;
    assert!((c.eq[1] - (r.ln() - 0.2f64.ln())).abs() < 1e-12);
}

/// One plate mass: the max_mass margin's, the design's plate properties and
/// the designed problem's model (what trajectory and report print) are one
/// quadrature's number; each solver group has its constraint kind.
#[test]
fn every_mass_of_a_design_is_one_number() {
    let (problem, design) = read_problem_and_design(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/bench_recover_ks2.json"),
    )
    .unwrap();
    let mut spec = design.unwrap();
    let max_mass = 0.5;
    spec.constraints.max_mass = Some(max_mass);
    let (design, p0) = build_design(&problem, &spec, "bench").unwrap();
    let p: Vec<f64> = p0.iter().map(|v| v + 0.05).collect();
    let c = design.constraint_values(&p);
    assert_eq!(c.groups.len(), design.constraint_kinds.len());
    for (g, k) in c.groups.iter().zip(&design.constraint_kinds) {
        assert_eq!(g.name, k.name());
    }
    let group = c.groups.iter().find(|g| g.name == "max_mass").unwrap();
    let margin_mass = max_mass * (1.0 - c.ineq[group.start]);
    let shape = design.shape(&p);
    let mass = design.plate_properties(&shape).mass;
    let (_, plate) = design.problem.model_for(&shape, design.problem.model);
    assert!(
        (margin_mass - mass).abs() < 1e-12,
        "{margin_mass} vs {mass}"
    );
    assert_eq!(plate.mass, mass);
    // Moved shape, heavier plate: the check can fail.
    assert!(mass > 0.0 && mass.is_finite());
}
