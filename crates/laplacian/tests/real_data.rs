//! Real meshes of the shared data (skipped with a message when absent):
//! agreement with the naive reference, invariants, and how the special
//! cases (boundary, non-manifold edges, duplicate faces) are handled.
#![allow(clippy::unwrap_used)] // Tests unwrap: a failure is the assertion.

mod common;

use common::*;
use cqhb_laplacian::{DegeneratePolicy, LaplacianError, MassKind, Params, assemble};

/// Meshes and what they exercise.
const MESHES: &[(&str, &str)] = &[
    ("tosca-iso/cat0.off", "closed"),
    ("cat-lion/cat-reference.obj", "closed"),
    ("misc/camel_b.obj", "with boundary"),
    (
        "horse-camel/camel-reference.obj",
        "non-manifold edges, duplicate faces",
    ),
    ("misc/decimated-knight.off", "coarse"),
];

#[test]
fn agrees_with_the_naive_reference_on_real_meshes() {
    let dir = cqhb_testdata::data_or_skip!();
    for &(rel, what) in MESHES {
        let mesh = load(&dir, rel);
        let (lap, info) = assemble(&mesh, &Params::default()).unwrap();
        // No collapsed face in these meshes, so nothing is mollified and
        // the operator is the plain cotangent Laplacian.
        assert!(
            info.degenerate.collapsed.is_empty(),
            "{rel}: {:?}",
            info.degenerate
        );
        assert_eq!(info.mollify_delta, 0.0);
        let worst = compare_local(&reference_stiffness(&mesh), &entries(&lap.stiffness), 1e-10);
        eprintln!(
            "{rel} ({what}): n = {}, worst local difference {worst:.1e}",
            info.n
        );
        assert_bitwise_symmetric(&lap.stiffness);
        assert_null_space(&lap.stiffness, 1e-12);
        for (a, b) in lap
            .mass
            .diagonal()
            .unwrap()
            .iter()
            .zip(reference_barycentric(&mesh))
        {
            assert!((a - b).abs() <= 1e-9 * b.max(1e-300), "{rel}: {a} vs {b}");
        }
        for kind in MassKind::ALL {
            let p = Params {
                mass: kind,
                ..Params::default()
            };
            let (l, _) = assemble(&mesh, &p).unwrap();
            let area = mesh.total_area();
            assert!(
                (l.mass.total() - area).abs() <= 1e-12 * area,
                "{rel} {kind}"
            );
        }
    }
}

#[test]
fn pattern_size_on_manifold_real_meshes() {
    let dir = cqhb_testdata::data_or_skip!();
    for rel in ["tosca-iso/cat0.off", "misc/camel_b.obj"] {
        let mesh = load(&dir, rel);
        let (_, info) = assemble(&mesh, &Params::default()).unwrap();
        assert_eq!(info.nnz, mesh.n_vertices() + 2 * n_edges(&mesh), "{rel}");
    }
}

#[test]
fn intrinsic_delaunay_on_real_meshes() {
    let dir = cqhb_testdata::data_or_skip!();
    let p = Params {
        intrinsic_delaunay: true,
        ..Params::default()
    };
    for rel in [
        "tosca-iso/cat0.off",
        "cat-lion/cat-reference.obj",
        "misc/camel_b.obj",
    ] {
        let mesh = load(&dir, rel);
        let (lap, info) = assemble(&mesh, &p).unwrap();
        eprintln!("{rel}: {} flips", info.flips);
        assert_eq!(info.non_delaunay_edges, 0);
        assert_bitwise_symmetric(&lap.stiffness);
        assert_null_space(&lap.stiffness, 1e-12);
        let area = mesh.total_area();
        assert!((info.area - area).abs() <= 1e-10 * area);
        let topo = cqhb_mesh::topology::Topology::new(&mesh);
        if topo.boundary_edges().is_empty() {
            for (&(i, j), &v) in &entries(&lap.stiffness) {
                assert!(i == j || v <= 0.0, "{rel}: w[{i},{j}] = {v}");
            }
        }
    }
    // Non-manifold edges: an error naming one.
    let camel = load(&dir, "horse-camel/camel-reference.obj");
    match assemble(&camel, &p) {
        Err(LaplacianError::NonManifoldEdge { edge, faces }) => {
            let topo = cqhb_mesh::topology::Topology::new(&camel);
            assert!(topo.nonmanifold_edges().contains(&edge));
            assert!(faces >= 3);
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn strict_mode_on_real_meshes() {
    let dir = cqhb_testdata::data_or_skip!();
    for &(rel, _) in MESHES {
        let mesh = load(&dir, rel);
        let report = cqhb_mesh::validate::validate(&mesh);
        let r = assemble(
            &mesh,
            &Params {
                degenerate: DegeneratePolicy::strict(),
                ..Params::default()
            },
        );
        // Strict refuses exactly what `validate` flags as zero-area or
        // near-degenerate, naming the first such face.
        let mut bad: Vec<usize> = report
            .zero_area_faces
            .iter()
            .chain(&report.near_degenerate_faces)
            .copied()
            .collect();
        bad.sort_unstable();
        match (r, bad.first()) {
            (Ok(_), None) => {}
            (Err(LaplacianError::DegenerateFace { face, .. }), Some(&f))
            | (Err(LaplacianError::RepeatedVertex { face, .. }), Some(&f)) => {
                assert_eq!(face, f, "{rel}")
            }
            (r, b) => panic!("{rel}: {:?} vs first flagged {b:?}", r.map(|_| ())),
        }
    }
}
