//! Coupled-basis solves at the paper's sizes: k = 20, k' = 40, l = 40.
//!
//! - `couple/random/*`: unrelated random eigenvector rows (the hardest case:
//!   the optimum is a compromise far from the start);
//! - `couple/near_isometric/*`: shape 2's rows are shape 1's rotated inside
//!   degenerate eigenspaces, sign-flipped, plus 5 % noise (the paper's use case);
//! - each with L-BFGS (preconditioned and not), the trust region (the
//!   default of `CoupleParams::new`) and gradient descent (2000 iterations);
//! - `couple/real/*`: real pairs of the shared data (`$CQHB_DATA` or
//!   `../shared/data`; skipped with a message without it), k = 20, k' = 40:
//!   cat-reference ↔ lion-reference with the 55 markers (issue #16's timing
//!   problem) and horse-reference ↔ camel-reference with the 124 markers,
//!   by the trust region (the default) and L-BFGS;
//! - `cost/*`, `retraction/*` and `stiefel/project`: the building blocks.
//!
//! `cargo bench -p cqhb-joint --bench couple`. The whole `couple` call is
//! timed (setup, start and diagnostics included); `examples/count.rs` counts
//! the optimizer's work and times it alone, `examples/inner.rs` times the
//! trust region's building blocks. Measured numbers and what they decided:
//! `docs/PERFORMANCE.md`.
#![allow(missing_docs, clippy::unwrap_used, clippy::print_stderr)]

use std::hint::black_box;

mod problems;
use problems::{K, KP, gaussian, near_isometric_problem, random_problem};

use cqhb_joint::manifold::{Retraction, Stiefel};
use cqhb_joint::optimize::Method;
use cqhb_joint::{Cost, CoupleParams, CoupledProblem, Coupling, ShapeSpectrum, couple};
use cqhb_mesh::synthetic::Rng;
use criterion::{Criterion, criterion_group, criterion_main};
use faer::Mat;

fn solve(shapes: &[ShapeSpectrum], couplings: &[Coupling], params: &CoupleParams) -> f64 {
    match couple(shapes, couplings, params) {
        Ok((_, info)) => info.optimizer.final_objective,
        Err(cqhb_joint::JointError::NotConverged { info, .. }) => info.optimizer.final_objective,
        Err(e) => panic!("{e}"),
    }
}

type Maker = fn(u64) -> (Vec<ShapeSpectrum>, Vec<Coupling>);

fn bench_couple(c: &mut Criterion) {
    let mut group = c.benchmark_group("couple");
    group.sample_size(10);
    for (name, make) in [
        ("random", random_problem as Maker),
        ("near_isometric", near_isometric_problem as Maker),
    ] {
        let (shapes, couplings) = make(1);
        let mut lbfgs = CoupleParams::new(K);
        lbfgs.optimizer.method = Method::Lbfgs;
        group.bench_function(format!("{name}/lbfgs"), |b| {
            b.iter(|| solve(black_box(&shapes), &couplings, &lbfgs))
        });
        let mut plain = CoupleParams::new(K);
        plain.optimizer.method = Method::Lbfgs;
        plain.optimizer.precondition = false;
        group.bench_function(format!("{name}/lbfgs_unpreconditioned"), |b| {
            b.iter(|| solve(black_box(&shapes), &couplings, &plain))
        });
        // The default of `CoupleParams::new`.
        let tr = CoupleParams::new(K);
        group.bench_function(format!("{name}/trust_region"), |b| {
            b.iter(|| solve(black_box(&shapes), &couplings, &tr))
        });
        let mut gd = CoupleParams::new(K);
        gd.optimizer.method = Method::GradientDescent;
        group.bench_function(format!("{name}/gradient_descent_2000_iterations"), |b| {
            b.iter(|| solve(black_box(&shapes), &couplings, &gd))
        });
    }
    group.finish();
}

fn bench_real(c: &mut Criterion) {
    let Some(data) = cqhb_testdata::data_dir() else {
        eprintln!("couple/real: skipped, no shared data ($CQHB_DATA or ../shared/data)");
        return;
    };
    let mut group = c.benchmark_group("couple/real");
    group.sample_size(20);
    for (name, a, b, pairs) in [
        (
            "cat_lion_markers55",
            "cat-lion/cat-reference.obj",
            "cat-lion/lion-reference.obj",
            "cat-lion/markers-55.txt",
        ),
        (
            "horse_camel_markers124",
            "horse-camel/horse-reference.obj",
            "horse-camel/camel-reference.obj",
            "horse-camel/markers-124.txt",
        ),
    ] {
        let (shapes, couplings) = problems::real_problem(&data, a, b, pairs);
        let tr = CoupleParams::new(K);
        group.bench_function(format!("{name}/trust_region"), |b| {
            b.iter(|| solve(black_box(&shapes), &couplings, &tr))
        });
        let mut lbfgs = CoupleParams::new(K);
        lbfgs.optimizer.method = Method::Lbfgs;
        group.bench_function(format!("{name}/lbfgs"), |b| {
            b.iter(|| solve(black_box(&shapes), &couplings, &lbfgs))
        });
    }
    group.finish();
}

fn bench_parts(c: &mut Criterion) {
    let (shapes, couplings) = random_problem(2);
    let p = CoupleParams::new(K);
    let problem = CoupledProblem::with_params(&shapes, &couplings, &p).unwrap();
    let mut rng = Rng::new(3);
    let x: Vec<Mat<f64>> = (0..2)
        .map(|_| gaussian(&mut rng, KP, K).qr().compute_thin_Q())
        .collect();
    let mut g: Vec<Mat<f64>> = x.iter().map(|a| Mat::zeros(a.nrows(), a.ncols())).collect();
    c.bench_function("cost/value_and_gradient", |b| {
        b.iter(|| problem.value_and_gradient(black_box(&x), &mut g))
    });
    let mut h: Vec<Mat<f64>> = x.iter().map(|a| Mat::zeros(a.nrows(), a.ncols())).collect();
    c.bench_function("cost/hessian_vector", |b| {
        b.iter(|| problem.hessian_vector(black_box(&x), &g, &mut h))
    });
    c.bench_function("cost/precondition", |b| {
        b.iter(|| {
            let mut v = g.clone();
            problem.precondition(black_box(&x), &mut v)
        })
    });
    let m = Stiefel::new(KP, K).unwrap();
    let xi = m.project(x[0].as_ref(), gaussian(&mut rng, KP, K).as_ref());
    for (name, r) in [("qr", Retraction::Qr), ("polar", Retraction::Polar)] {
        c.bench_function(&format!("retraction/{name}"), |b| {
            b.iter(|| {
                m.retract(black_box(x[0].as_ref()), xi.as_ref(), 0.1, r)
                    .unwrap()
            })
        });
    }
    c.bench_function("stiefel/project", |b| {
        b.iter(|| m.project(black_box(x[0].as_ref()), xi.as_ref()))
    });
}

criterion_group!(benches, bench_couple, bench_real, bench_parts);
criterion_main!(benches);
