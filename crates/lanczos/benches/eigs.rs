//! `cargo bench -p cqhb-lanczos`: the k smallest eigenpairs of the
//! barycentric cotangent Laplacian of icospheres (10,242 vertices with
//! k = 50; 40,962 vertices with k = 50 and k = 200; residual ≤ 1e-10) and
//! the factorization of the larger pencil.
//!
//! The comparison with scipy's `eigsh` (ARPACK + SuperLU shift-invert on
//! the same Matrix Market files and shift) is `cargo xtask bench --scipy`;
//! the targets of issue #4 (≤ 0.3× scipy's time for k = 50, ≤ 0.2× for
//! k = 200) and the results are in `docs/PERFORMANCE.md`.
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
