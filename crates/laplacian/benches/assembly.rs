//! Assembly of W + D on icospheres of 40,962 (level 6) and 163,842 (level 7)
//! vertices, for each mass kind and for the intrinsic Delaunay Laplacian,
//! against a baseline that assembles W from triplets with faer's
//! `try_new_from_triplets` (sorting) from the same cotangents.
//!
//! Run with `cargo bench -p cqhb-laplacian`; results, and libigl's
//! `cotmatrix + massmatrix` on the same meshes for reference, are in
//! `docs/PERFORMANCE.md`.

use std::hint::black_box;
use std::time::Duration;

use cqhb_laplacian::cotan::FaceGeometry;
use cqhb_laplacian::{MassKind, Params, assemble};
use cqhb_mesh::TriMesh;
use cqhb_mesh::synthetic::{icosphere, jitter_tangential};
use criterion::{Criterion, criterion_group, criterion_main};
use faer::sparse::{SparseColMat, Triplet};

/// W from triplets: the straightforward alternative to the crate's direct
/// CSC scatter (12 triplets per face, duplicates summed by faer).
fn stiffness_from_triplets(mesh: &TriMesh) -> SparseColMat<usize, f64> {
    let p = mesh.positions();
    let mut trip = Vec::with_capacity(12 * mesh.n_triangles());
    for t in mesh.triangles() {
        let g = FaceGeometry::from_positions(t.map(|v| p[v as usize]));
        for k in 0..3 {
            let (i, j) = (t[(k + 1) % 3] as usize, t[(k + 2) % 3] as usize);
            let w = -0.5 * g.cot[k];
            trip.push(Triplet::new(i, j, w));
            trip.push(Triplet::new(j, i, w));
            trip.push(Triplet::new(i, i, -w));
            trip.push(Triplet::new(j, j, -w));
        }
    }
    let n = mesh.n_vertices();
    SparseColMat::try_new_from_triplets(n, n, &trip).unwrap_or_else(|e| panic!("{e:?}"))
}

fn bench_level(c: &mut Criterion, level: u32) {
    let mesh = icosphere(level).unwrap_or_else(|e| panic!("{e}"));
    let name = format!("icosphere{level}_{}v", mesh.n_vertices());
    let mut group = c.benchmark_group(&name);
    group.warm_up_time(Duration::from_secs(1));
    group.measurement_time(Duration::from_secs(if level >= 7 { 6 } else { 3 }));
    if level >= 7 {
        group.sample_size(30);
    }
    for kind in MassKind::ALL {
        let params = Params {
            mass: kind,
            ..Params::default()
        };
        group.bench_function(format!("W+D {kind}"), |b| {
            b.iter(|| assemble(black_box(&mesh), &params).unwrap_or_else(|e| panic!("{e}")))
        });
    }
    let intrinsic = Params {
        intrinsic_delaunay: true,
        ..Params::default()
    };
    group.bench_function("W+D intrinsic Delaunay (0 flips)", |b| {
        b.iter(|| assemble(black_box(&mesh), &intrinsic).unwrap_or_else(|e| panic!("{e}")))
    });
    let jittered = jitter_tangential(&mesh, 0.3, 1).unwrap_or_else(|e| panic!("{e}"));
    let flips = assemble(&jittered, &intrinsic)
        .unwrap_or_else(|e| panic!("{e}"))
        .1
        .flips;
    group.bench_function(
        format!("W+D intrinsic Delaunay, jittered ({flips} flips)"),
        |b| b.iter(|| assemble(black_box(&jittered), &intrinsic).unwrap_or_else(|e| panic!("{e}"))),
    );
    group.bench_function("baseline: W only, faer triplets", |b| {
        b.iter(|| stiffness_from_triplets(black_box(&mesh)))
    });
    group.finish();
}

fn assembly(c: &mut Criterion) {
    bench_level(c, 6);
    bench_level(c, 7);
}

criterion_group!(benches, assembly);
criterion_main!(benches);
