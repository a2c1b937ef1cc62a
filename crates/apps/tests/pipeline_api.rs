//! The pipeline as a library (`cqhb_apps::pipeline`, issue #13): `run`
//! equals its steps, concurrency changes nothing, validation happens before
//! any work and names the mesh, and the coupling methods against
//! independent truth (Procrustes on permuted copies, bands against
//! `cqhb_joint::band`, delta functions against points).

#![allow(clippy::unwrap_used)]

use std::sync::Mutex;

use cqhb_apps::AppsError;
use cqhb_apps::pipeline::{
    self, BasisParams, Correspondence, CouplingParams, FunctionCorrespondence, Link, Method,
    NamedMesh, Params, SpectralBasis, compute_bases, couple, couple_bases, subsample,
};
use cqhb_joint::{CoupleParams, Coupling, ShapeSpectrum};
use cqhb_mesh::TriMesh;
use cqhb_mesh::synthetic::{BumpyParams, bumpy_sphere, ellipsoid, icosphere};
use faer::Mat;

fn pair() -> (TriMesh, TriMesh) {
    (
        ellipsoid(2, [1.0, 0.8, 0.6]).unwrap(),
        bumpy_sphere(2, &BumpyParams::random(6, 0.3, 0.5, 3)).unwrap(),
    )
}

fn identity(n: usize) -> Vec<[u32; 2]> {
    (0..n as u32).map(|v| [v, v]).collect()
}

fn max_diff(a: &Mat<f64>, b: &Mat<f64>) -> f64 {
    assert_eq!((a.nrows(), a.ncols()), (b.nrows(), b.ncols()));
    let mut worst: f64 = 0.0;
    for j in 0..a.ncols() {
        for i in 0..a.nrows() {
            worst = worst.max((a[(i, j)] - b[(i, j)]).abs());
        }
    }
    worst
}

/// A copy of `mesh` with its vertices permuted, and the correspondence
/// `[vertex of mesh, vertex of copy]` of every vertex.
fn permuted(mesh: &TriMesh, step: usize) -> (TriMesh, Vec<[u32; 2]>) {
    let n = mesh.n_vertices();
    let perm: Vec<usize> = (0..n).map(|i| (i * step + 5) % n).collect();
    let mut inverse = vec![0; n];
    for (i, &p) in perm.iter().enumerate() {
        inverse[p] = i;
    }
    let positions = perm.iter().map(|&p| mesh.positions()[p]).collect();
    let triangles = mesh
        .triangles()
        .iter()
        .map(|t| t.map(|v| inverse[v as usize] as u32))
        .collect();
    let pairs = (0..n).map(|v| [v as u32, inverse[v] as u32]).collect();
    (TriMesh::new(positions, triangles).unwrap(), pairs)
}

/// `e` is [`AppsError::InvalidParameter`] naming the parameter `name`.
fn assert_invalid(e: &AppsError, name: &str) {
    assert!(
        matches!(e, AppsError::InvalidParameter { name: n, .. } if *n == name),
        "{e}"
    );
}

#[test]
fn run_equals_its_steps() {
    let (a, b) = pair();
    let meshes = [NamedMesh::new("a", &a), NamedMesh::new("b", &b)];
    let mut params = Params::new(6, 12);
    params.sample = Some(15);
    let links = [Link::Points(Correspondence {
        source: 0,
        target: 1,
        pairs: identity(a.n_vertices()),
    })];
    // progress names the shapes by index (small problems may not report)
    let seen = Mutex::new(Vec::new());
    let out = pipeline::run(&meshes, &links, &params, &|s, _| {
        seen.lock().unwrap().push(s);
    })
    .unwrap();
    assert!(seen.lock().unwrap().iter().all(|&s| s < 2));
    let info = &out.coupled.info;
    assert!(info.converged);
    assert_eq!(info.method, Method::Optimize);
    assert_eq!(info.optimizer.len(), 1);
    assert!(info.timings.total >= info.timings.eigensolve + info.timings.optimize * 0.99);
    // by hand: sequential eigenbases, the sampling rule, the point coupling
    let pairs = subsample(&identity(a.n_vertices()), &a, 15);
    assert_eq!(
        out.links,
        [Link::Points(Correspondence {
            source: 0,
            target: 1,
            pairs: pairs.clone()
        })]
    );
    let p = BasisParams::new(12);
    let (ba, bb) = (
        SpectralBasis::compute(&a, &p, 0).unwrap(),
        SpectralBasis::compute(&b, &p, 1).unwrap(),
    );
    let corr = Correspondence {
        source: 0,
        target: 1,
        pairs,
    };
    let c = couple_bases(&[&ba, &bb], &[corr], &CoupleParams::new(6), true).unwrap();
    for s in 0..2 {
        assert_eq!(
            max_diff(&c.coefficients[s], &out.coupled.coefficients[s]),
            0.0
        );
        assert_eq!(max_diff(&c.bases[s], &out.coupled.bases[s]), 0.0);
    }
    assert_eq!(c.info.off_diagonal_ratio, info.off_diagonal_ratio);
    assert_eq!(c.info.coupling_residual, info.coupling_residual);
}

#[test]
fn concurrency_does_not_change_the_bases() {
    let (a, b) = pair();
    let c = icosphere(2).unwrap();
    let p = BasisParams::new(10);
    let one = compute_bases(&[&a, &b, &c], &p, 1, &|_, _| {}).unwrap();
    let two = compute_bases(&[&a, &b, &c], &p, 2, &|_, _| {}).unwrap();
    for (x, y) in one.iter().zip(&two) {
        assert_eq!(x.values(), y.values());
        assert_eq!(max_diff(&x.eigen.vectors, &y.eigen.vectors), 0.0);
    }
}

#[test]
fn validation_comes_first_and_names_the_mesh() {
    let (a, b) = pair();
    let tiny = icosphere(0).unwrap(); // 12 vertices
    let points = |pairs: Vec<[u32; 2]>| {
        vec![Link::Points(Correspondence {
            source: 0,
            target: 1,
            pairs,
        })]
    };
    let fail = |meshes: &[NamedMesh<'_>], links: &[Link], params: &Params| {
        // a panicking progress callback proves no eigensolve started
        pipeline::run(meshes, links, params, &|_, _| {
            panic!("work before validation")
        })
        .unwrap_err()
    };
    let good = [NamedMesh::new("a.off", &a), NamedMesh::new("b.off", &b)];
    let params = Params::new(6, 12);
    let e = fail(
        &[
            NamedMesh::new("a.off", &a),
            NamedMesh::new("tiny.off", &tiny),
        ],
        &points(vec![[0, 0]]),
        &Params::new(6, 20),
    );
    assert!(
        matches!(e, AppsError::TooFewVertices { shape: 1, .. }),
        "{e}"
    );
    assert!(e.to_string().contains("tiny.off"), "{e}");
    let e = fail(&good, &points(vec![[0, 0]]), &Params::new(13, 12));
    assert_invalid(&e, "k_prime");
    let e = fail(&good, &points(vec![[0, 500]]), &params);
    assert!(
        matches!(
            e,
            AppsError::VertexOutOfRange {
                shape: 1,
                vertex: 500,
                ..
            }
        ),
        "{e}"
    );
    let mut sampled = params.clone();
    sampled.sample = Some(0);
    let e = fail(&good, &points(vec![[0, 0]]), &sampled);
    assert!(matches!(e, AppsError::EmptyCoupling { .. }), "{e}");
    assert!(e.to_string().contains("a.off and b.off"), "{e}");
    let f = Link::Functions(FunctionCorrespondence {
        source: 0,
        target: 1,
        functions_source: Mat::zeros(a.n_vertices(), 2),
        functions_target: Mat::zeros(10, 2),
    });
    let e = fail(&good, &[f], &params);
    assert!(
        matches!(
            e,
            AppsError::FunctionRows {
                shape: 1,
                rows: 10,
                ..
            }
        ),
        "{e}"
    );
    assert!(e.to_string().contains("b.off"), "{e}");
    let mut weighted = params.clone();
    weighted.coupling.weights = Some(vec![1.0; 5]);
    let e = fail(&good, &points(vec![[0, 0]]), &weighted);
    assert_invalid(&e, "weights");
    weighted.coupling.weights = Some(vec![1.0; 6]);
    weighted.coupling.method = Method::Procrustes;
    let e = fail(&good, &points(vec![[0, 0]]), &weighted);
    assert_invalid(&e, "weights");
    let mut banded = params.clone();
    banded.coupling.method = Method::Bands { size: 4 };
    let e = fail(&good, &points(vec![[0, 0]]), &banded);
    assert_invalid(&e, "band size");
    let mut mu = params.clone();
    mu.coupling.couple.mu = f64::NAN;
    let e = fail(&good, &points(vec![[0, 0]]), &mu);
    assert_invalid(&e, "mu");
    let e = fail(
        &good,
        &[Link::Points(Correspondence {
            source: 0,
            target: 0,
            pairs: vec![[0, 0]],
        })],
        &params,
    );
    assert_invalid(&e, "correspondence");
}

/// Procrustes (μ → ∞) on permuted copies of a sphere, coupled along a path
/// of three: the eigenbases differ by rotations inside the repeated
/// eigenspaces, and every coupling residual vanishes in the limit.
#[test]
fn procrustes_aligns_permuted_copies_along_the_graph() {
    let ico = icosphere(2).unwrap();
    let (c1, p01) = permuted(&ico, 37);
    let (c2, p02) = permuted(&ico, 53);
    // shape 1 ↔ shape 2 through shape 0
    let mut to2 = vec![0u32; ico.n_vertices()];
    for p in &p02 {
        to2[p[0] as usize] = p[1];
    }
    let p12: Vec<[u32; 2]> = p01.iter().map(|p| [p[1], to2[p[0] as usize]]).collect();
    let meshes = [
        NamedMesh::new("ico", &ico),
        NamedMesh::new("copy 1", &c1),
        NamedMesh::new("copy 2", &c2),
    ];
    let links = [
        Link::Points(Correspondence {
            source: 0,
            target: 1,
            pairs: p01,
        }),
        Link::Points(Correspondence {
            source: 1,
            target: 2,
            pairs: p12,
        }),
    ];
    let mut params = Params::new(9, 16); // 16 = 1 + 3 + 5 + 7: whole eigenspaces
    params.sample = Some(40);
    params.coupling.method = Method::Procrustes;
    let out = pipeline::run(&meshes, &links, &params, &|_, _| {}).unwrap();
    let info = &out.coupled.info;
    assert!(info.optimizer.is_empty());
    for e in 0..2 {
        let (before, after) = (info.initial_coupling_residual[e], info.coupling_residual[e]);
        assert!(
            before > 1e-3,
            "coupling {e}: the eigenbases agree already ({before})"
        );
        assert!(after < 1e-8, "coupling {e}: {before} → {after}");
    }
    for a in &out.coupled.coefficients {
        let g = a.transpose() * a;
        assert!(max_diff(&g, &Mat::identity(9, 9)) < 1e-10, "AᵀA = I");
    }
}

/// Bands through the pipeline equal `cqhb_joint::band::couple_bands` on
/// coupling rows picked by hand.
#[test]
fn bands_equal_the_joint_crates_band_split() {
    let (a, b) = pair();
    let p = BasisParams::new(12);
    let (ba, bb) = (
        SpectralBasis::compute(&a, &p, 0).unwrap(),
        SpectralBasis::compute(&b, &p, 1).unwrap(),
    );
    let pts: Vec<usize> = (0..20).map(|r| r * 8).collect();
    let pairs: Vec<[u32; 2]> = pts.iter().map(|&v| [v as u32, v as u32]).collect();
    let mut params = CouplingParams::new(6);
    params.method = Method::Bands { size: 3 };
    params.weights = Some(vec![1.0, 0.9, 0.8, 0.7, 0.6, 0.5]);
    let links = [Link::Points(Correspondence {
        source: 0,
        target: 1,
        pairs,
    })];
    let c = couple(&[&ba, &bb], &links, &params).unwrap();
    let mut coupling =
        Coupling::from_correspondences(0, 1, ba.vectors(), &pts, bb.vectors(), &pts).unwrap();
    coupling.weights = params.weights.clone();
    let shapes = [
        ShapeSpectrum::new(ba.values().to_vec()),
        ShapeSpectrum::new(bb.values().to_vec()),
    ];
    let (x, runs) =
        cqhb_joint::band::couple_bands(&shapes, &[coupling], 3, &CoupleParams::new(6)).unwrap();
    assert_eq!(c.info.optimizer.len(), runs.len());
    for (a, xs) in c.coefficients.iter().zip(&x) {
        assert_eq!(max_diff(a, xs), 0.0);
        assert_eq!(a.nrows(), 12);
    }
}

/// Delta functions e_v / d_v couple exactly like the points v.
#[test]
fn delta_functions_equal_point_coupling() {
    let (a, b) = pair();
    let p = BasisParams::new(12);
    let (ba, bb) = (
        SpectralBasis::compute(&a, &p, 0).unwrap(),
        SpectralBasis::compute(&b, &p, 1).unwrap(),
    );
    let pairs: Vec<[u32; 2]> = (0..20).map(|r| [r * 8, r * 8 + 1]).collect();
    let deltas = |basis: &SpectralBasis, side: usize| {
        let d = basis.laplacian.mass.diagonal().unwrap();
        let mut f = Mat::zeros(basis.n(), pairs.len());
        for (r, q) in pairs.iter().enumerate() {
            let v = q[side] as usize;
            f[(v, r)] = 1.0 / d[v];
        }
        f
    };
    let params = CouplingParams::new(6);
    let by_points = couple(
        &[&ba, &bb],
        &[Link::Points(Correspondence {
            source: 0,
            target: 1,
            pairs: pairs.clone(),
        })],
        &params,
    )
    .unwrap();
    let by_functions = couple(
        &[&ba, &bb],
        &[Link::Functions(FunctionCorrespondence {
            source: 0,
            target: 1,
            functions_source: deltas(&ba, 0),
            functions_target: deltas(&bb, 1),
        })],
        &params,
    )
    .unwrap();
    for s in 0..2 {
        let d = max_diff(&by_points.coefficients[s], &by_functions.coefficients[s]);
        assert!(d < 1e-6, "shape {s}: {d}");
    }
}
