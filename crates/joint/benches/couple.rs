//! Coupled-basis solves at the paper's sizes: k = 20, k' = 40, l = 40.
//!
//! - `couple/random/*`: unrelated random eigenvector rows (the hardest case:
//!   the optimum is a compromise far from the start);
//! - `couple/near_isometric/*`: shape 2's rows are shape 1's rotated inside
//!   degenerate eigenspaces, sign-flipped, plus 5 % noise (the paper's use case);
//! - `cost/*` and `retraction/*`: the building blocks.
//!
//! Measured (2 shared, loaded cores; see the tables in `optimize`'s
//! module docs): `couple/random/lbfgs` 21–30 ms (202 iterations, was
//! 37–49 ms), `couple/random/lbfgs_unpreconditioned` 24–27 ms,
//! `couple/random/trust_region` 30 ms, `couple/near_isometric/lbfgs`
//! 148–155 ms (2000-iteration budget, was 341 ms); `cost/value_and_gradient`
//! 15–18 µs, `cost/precondition` 23–25 µs, `retraction/qr` 17–20 µs
//! (the allocating `Stiefel::retract`; the optimizer's in-place one is
//! 4–5 µs per factor). `examples/profile.rs` prints iterations and ms per
//! solve for these problems and the real-data pairs.
//!
//! After the SIMD kernels and reused buffers (see `optimize`'s docs):
//! random seed 1 12.9 ms best of 4 × 40 solves back to back with 14.2 ms
//! before (same 203 iterations); criterion `couple/random/lbfgs` read
//! 20.1 ms with the 2 cores at load 5 (14.6 ms quiet before), so not
//! comparable. The 10 ms target is not met.
//!
//! After the SIMD retraction and finiteness checks: the optimizer alone
//! (`examples/count.rs`) 12.31 → 11.84 ms on random seed 1 and
//! 14.70 → 14.18 ms on seed 2, best of 5 × 20 back to back on loaded
//! cores (same 203/242 iterations, 2 preconditioner right-hand sides per
//! iteration); the machine was never quiet enough for a comparable
//! criterion number. One preconditioner application per iteration (via
//! P D in place of P y) was tried and dropped: 278/286 iterations.
//!
//! The trust region with the flat, allocation-free inner solver (one
//! preconditioner application, two projections and one cached-point Hessian
//! product per inner step) and the retuned inner rule (κ = 0.2, θ = 0.25,
//! initial radius 3) is now `CoupleParams::new`'s method and what
//! `couple/*/trust_region` measures: the optimizer alone (`examples/count.rs`,
//! best of 4 × 10 alternating with L-BFGS on loaded cores) 9.8 ms on random
//! seed 1 (22 outer, 276 Hessian products, ≈ 34 µs per inner step) and
//! 11.4 ms on seed 2 (23 / 329), against L-BFGS's 12.3 / 14.2 ms
//! (`couple/*/lbfgs`, now pinned to `Method::Lbfgs`). Near-isometric
//! inputs are the exception: 290 ms against L-BFGS's 121–127 ms.
//! Criterion (full `couple`, setup and diagnostics included, loaded cores,
//! run back to back): `couple/random/trust_region` 11.0–12.1 ms (median
//! 11.6), `couple/random/lbfgs` 13.2–14.2 ms (median 13.6).
//!
//! Session 4 (the inner step rebuilt around faer's plain products, aligned
//! preconditioner cores, `CoupledProblem::new` 394 → 138 µs, AVX-512 through
//! pulp; see `optimize`'s module docs): the optimizer alone 9.63 → 8.24 ms
//! on seed 1 and 11.38 → 9.69 ms on seed 2 (best of 8 × 20, alternating with
//! the session's start, same 276/329 products); `examples/inner.rs`
//! (`CQHB_FULL=1`) times the whole `couple` call against the optimizer
//! alone.
#![allow(missing_docs, clippy::unwrap_used)]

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

criterion_group!(benches, bench_couple, bench_parts);
criterion_main!(benches);
