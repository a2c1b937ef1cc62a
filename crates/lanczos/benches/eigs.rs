//! `cargo bench -p cqhb-lanczos`: the k smallest eigenpairs of the
//! barycentric cotangent Laplacian of icospheres, residual ≤ 1e-10.
//! Targets (issue #4): ≤ 0.3× scipy's `eigsh` shift-invert (ARPACK +
//! SuperLU, OpenBLAS 1 thread, same W.mtx/D.mtx) for k = 50, ≤ 0.2× for
//! k = 200, in the same session on this 2-core machine.
//!
//! Measured (`examples/sweep.rs`, release, 3 rounds alternating with
//! `/work/notes/scipy_eigsh.py`, machine shared with other builds, load
//! 2.6–4.1):
//!
//! | case | cqhb | scipy, same rounds | ratio |
//! |---|---|---|---|
//! | 10,242 V, k = 50 | 0.29–0.42 s | 0.99–1.58 s | 0.23–0.37 |
//! | 40,962 V, k = 50 | 1.62–1.96 s | 5.3–7.5 s | 0.22–0.35 |
//! | 40,962 V, k = 200 | 6.8–8.2 s | 37.0–37.7 s | 0.18–0.22 |
//!
//! Against the quieter-machine scipy references of FAER-NOTES (0.93 s,
//! 6.4 s, 23.4 s) the ratios are 0.31–0.45, 0.25–0.31 and 0.29–0.35.
//! Where the time goes (`Info::profile`, 40,962 V): k = 50 — operator
//! (264 solves in 33 blocks of 8) 0.74–0.90 s, orthogonalization
//! 0.43–0.54 s, restarts 0.07–0.13 s, residuals 0.09–0.14 s,
//! factorizations 0.19–0.25 s; k = 200 — operator 1.8–2.2 s,
//! orthogonalization 3.1–3.8 s, restarts 0.9–1.1 s, residuals 0.5 s.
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
