//! Cost of evaluating shapes (R, R', R'', R''') and plate integrals, plain and on duals.

use criterion::{criterion_group, criterion_main, Criterion};
use kinshape::expr::Expr;
use kinshape::plate::{uniform_properties, PlateQuadrature};
use kinshape::shape::{FormulaShape, KsShape, Profile, Shape};
use num_dual::DualSVec64;
use std::hint::black_box;

fn shapes(c: &mut Criterion) {
    let tau = std::f64::consts::TAU;
    let ks1 = FormulaShape::new(
        Expr::parse("2.75*0.0254*exp(0.32*theta+0.2*sin(theta))", &["theta"]).unwrap(),
        0.0,
        tau,
    );
    let fr = Profile::Formula(Expr::parse("200*theta/(2*pi)+100", &["theta"]).unwrap());
    let back = KsShape::new(fr, Profile::Constant(800.0), 0.077, 0.0, tau).unwrap();
    c.bench_function("formula KS1 radius f64", |b| {
        b.iter(|| Shape::<f64>::radius(&ks1, black_box(2.3)).dddr)
    });
    c.bench_function("formula KS1 radius dual16", |b| {
        b.iter(|| {
            Shape::<DualSVec64<16>>::radius(&ks1, DualSVec64::from_re(black_box(2.3)).derivative(3))
                .dddr
        })
    });
    c.bench_function("ks back wheel radius f64", |b| {
        b.iter(|| Shape::<f64>::radius(&back, black_box(2.3)).dddr)
    });
    c.bench_function("plate properties KS1", |b| {
        b.iter(|| {
            uniform_properties::<f64>(&ks1, 633.0, 0.0159, &PlateQuadrature::default()).inertia_axle
        })
    });
}

criterion_group!(benches, shapes);
criterion_main!(benches);
