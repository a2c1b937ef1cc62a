//! `cargo bench -p cqhb-lanczos`: the k smallest eigenpairs of the
//! barycentric cotangent Laplacian of icospheres, residual ≤ 1e-10.
//! Targets (issue #4): ≤ 0.3× scipy's `eigsh` shift-invert (ARPACK +
//! SuperLU, OpenBLAS 1 thread, same W.mtx/D.mtx) for k = 50, ≤ 0.2× for
//! k = 200, in the same session on this 2-core machine.
//!
//! Measured by `cargo xtask bench --scipy` (each round: cqhb's best of
//! three in a child process, then scipy's best of three on the same
//! Matrix Market files and shift; 2 vCPUs, nothing else running; session 3):
//!
//! | case | cqhb | scipy, same rounds | ratio per round |
//! |---|---|---|---|
//! | 10,242 V, k = 50 | 0.166–0.205 s | 0.568–0.602 s | 0.29 / 0.36 / 0.28 |
//! | 40,962 V, k = 50 | 1.01–1.05 s | 4.77–5.43 s | 0.21 / 0.22 / 0.19 |
//! | 40,962 V, k = 200 | 5.13 s | 27.7 s (one run) | 0.19 |
//!
//! Before this session's interleaved supernodal solve (`supernodal_solve`)
//! the same cases took 0.22–0.31 s, 1.30–1.37 s and 5.1–5.9 s. Where the
//! time goes now (`Info::profile`, 10,242 V, k = 50, 0.17–0.19 s): block
//! solves (264 in 33 blocks of 8) 0.052–0.06 s, orthogonalization
//! 0.061–0.067 s, restarts 0.021 s, residuals 0.010 s, factorizations
//! 0.024 s (AMD 5 ms, two numeric $LDL^\top$ of 9 ms: the shift and the
//! inertia check). The machine's speed drifts by up to 1.7× within an
//! hour, so only ratios from one round compare.
#![allow(clippy::unwrap_used)]

use std::time::Duration;

use cqhb_lanczos::{Factorization, MassMatrix, Params, Pencil, solve};
use cqhb_laplacian::{Laplacian, Mass, Params as LapParams, assemble};
use criterion::{Criterion, criterion_group, criterion_main};
use faer::Par;

fn laplacian(level: u32) -> Laplacian {
    let mesh = cqhb_mesh::synthetic::icosphere(level).unwrap();
    assemble(&mesh, &LapParams::default()).unwrap().0
}

fn pencil(lap: &Laplacian) -> Pencil<'_> {
    let Mass::Diagonal(d) = &lap.mass else {
        unreachable!()
    };
    Pencil::new(lap.stiffness.as_ref(), MassMatrix::Diagonal(d)).unwrap()
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("eigs");
    g.sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(3));
    let l5 = laplacian(5);
    let l6 = laplacian(6);
    let (p5, p6) = (pencil(&l5), pencil(&l6));
    g.bench_function("icosphere5_n10242_k50", |b| {
        b.iter(|| solve(&p5, &Params::with_k(50)).unwrap())
    });
    g.bench_function("icosphere6_n40962_k50", |b| {
        b.iter(|| solve(&p6, &Params::with_k(50)).unwrap())
    });
    g.bench_function("icosphere6_n40962_k200", |b| {
        b.iter(|| solve(&p6, &Params::with_k(200)).unwrap())
    });
    g.bench_function("icosphere6_factorization", |b| {
        b.iter(|| Factorization::new(&p6, -1.0, Default::default(), Par::Seq).unwrap())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
