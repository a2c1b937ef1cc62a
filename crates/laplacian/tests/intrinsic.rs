//! The intrinsic Delaunay Laplacian: identical to the cotangent Laplacian on
//! Delaunay meshes, no positive interior off-diagonal after flips on bad
//! meshes, invariants kept, errors on non-manifold input.
#![allow(clippy::unwrap_used)] // Tests unwrap: a failure is the assertion.

mod common;

use common::*;
use cqhb_laplacian::{LaplacianError, MassKind, Params, assemble};
use cqhb_mesh::TriMesh;
use cqhb_mesh::synthetic::{ellipsoid, grid, icosphere, jitter_tangential, unit_square};

fn intrinsic(mass: MassKind) -> Params {
    Params {
        mass,
        intrinsic_delaunay: true,
        ..Params::default()
    }
}

/// Interior edges (two triangle sides) of a mesh, as a set of `(i, j)`, i < j.
fn interior_edges(mesh: &TriMesh) -> std::collections::BTreeSet<(usize, usize)> {
    let topo = cqhb_mesh::topology::Topology::new(mesh);
    topo.edges()
        .iter()
        .zip(topo.edge_face_counts())
        .filter(|&(_, &c)| c == 2)
        .map(|(e, _)| (e[0] as usize, e[1] as usize))
        .collect()
}

/// A planar grid sheared so that every cell is a parallelogram split along
/// its *long* diagonal: the two angles opposite each diagonal are obtuse,
/// so every diagonal is non-Delaunay.
fn sheared_grid(n: usize) -> TriMesh {
    let g = grid(n, n, 1.0, 1.0).unwrap();
    mapped(&g, |p| [p[0] + 0.8 * p[1], 0.6 * p[1], 0.0])
}

#[test]
fn equals_the_cotangent_laplacian_on_delaunay_meshes() {
    for mesh in [
        icosphere(3).unwrap(),
        unit_square(12).unwrap(),
        grid(5, 7, 1.0, 2.0).unwrap(),
    ] {
        for kind in MassKind::ALL {
            let plain = Params {
                mass: kind,
                ..Params::default()
            };
            let (a, ia) = assemble(&mesh, &plain).unwrap();
            let (b, ib) = assemble(&mesh, &intrinsic(kind)).unwrap();
            assert_eq!(ib.flips, 0);
            assert!(ib.intrinsic_delaunay && !ia.intrinsic_delaunay);
            // Entrywise: same pattern, same bits.
            assert_eq!(entries(&a.stiffness), entries(&b.stiffness));
            assert_eq!(entries(&a.mass.to_sparse()), entries(&b.mass.to_sparse()));
        }
    }
}

#[test]
fn flips_remove_every_negative_interior_weight_on_a_sheared_grid() {
    let mesh = sheared_grid(8);
    let (plain, _) = assemble(&mesh, &Params::default()).unwrap();
    let interior = interior_edges(&mesh);
    // Before: positive off-diagonals (negative cotangent weights) on the diagonals.
    let before = entries(&plain.stiffness)
        .iter()
        .filter(|&(&(i, j), &v)| i < j && v > 0.0 && interior.contains(&(i, j)))
        .count();
    assert!(before >= 64, "{before}");

    let (lap, info) = assemble(&mesh, &intrinsic(MassKind::Barycentric)).unwrap();
    assert!(info.flips >= 64, "{} flips", info.flips);
    assert_eq!(info.non_delaunay_edges, 0);
    let w = entries(&lap.stiffness);
    let topo = cqhb_mesh::topology::Topology::new(&mesh);
    let boundary: std::collections::BTreeSet<(usize, usize)> = topo
        .boundary_edges()
        .iter()
        .map(|e| (e[0] as usize, e[1] as usize))
        .collect();
    for (&(i, j), &v) in &w {
        if i < j && !boundary.contains(&(i, j)) {
            assert!(v <= 0.0, "interior w[{i},{j}] = {v}");
        }
    }
    assert_bitwise_symmetric(&lap.stiffness);
    assert_null_space(&lap.stiffness, 1e-12);
    assert_psd(&lap.stiffness, 1e-12);
    // Same surface: same area, and on a flat domain still linear precision.
    assert!((info.area - mesh.total_area()).abs() < 1e-12 * info.area);
    let x: Vec<f64> = mesh
        .positions()
        .iter()
        .map(|p| 2.0 * p[0] - p[1] + 1.0)
        .collect();
    let y = mul(&lap.stiffness, &x);
    let mut on_boundary = vec![false; mesh.n_vertices()];
    for [a, b] in topo.boundary_edges() {
        on_boundary[a as usize] = true;
        on_boundary[b as usize] = true;
    }
    for (i, v) in y.iter().enumerate() {
        if !on_boundary[i] {
            assert!(
                v.abs() < 1e-12 * max_abs(&lap.stiffness) * 3.0,
                "(W x)_{i} = {v:e}"
            );
        }
    }
    // The Dirichlet energy of a linear function is unchanged (area · |∇f|²).
    let energy: f64 = x.iter().zip(&y).map(|(a, b)| a * b).sum();
    let exact = mesh.total_area() * 5.0;
    assert!(
        (energy - exact).abs() < 1e-12 * exact,
        "{energy} vs {exact}"
    );
}

#[test]
fn no_positive_off_diagonal_on_closed_bad_meshes() {
    let bad = [
        ("flat ellipsoid", ellipsoid(3, [3.0, 1.0, 0.2]).unwrap()),
        (
            "jittered sphere",
            jitter_tangential(&icosphere(3).unwrap(), 0.3, 4).unwrap(),
        ),
    ];
    for (name, mesh) in bad {
        let (plain, _) = assemble(&mesh, &Params::default()).unwrap();
        let positive_before = entries(&plain.stiffness)
            .iter()
            .filter(|&(&(i, j), &v)| i != j && v > 0.0)
            .count();
        assert!(positive_before > 0, "{name}: already Delaunay");
        for kind in MassKind::ALL {
            let (lap, info) = assemble(&mesh, &intrinsic(kind)).unwrap();
            assert!(info.flips > 0, "{name}");
            assert_eq!(info.non_delaunay_edges, 0);
            for (&(i, j), &v) in &entries(&lap.stiffness) {
                assert!(i == j || v <= 0.0, "{name}: w[{i},{j}] = {v}");
            }
            assert_bitwise_symmetric(&lap.stiffness);
            assert_null_space(&lap.stiffness, 1e-12);
            assert_psd(&lap.stiffness, 1e-12);
            let area = mesh.total_area();
            assert!(
                (lap.mass.total() - area).abs() < 1e-12 * area,
                "{name} {kind}"
            );
            // Flipped edges join vertices that were not adjacent.
            assert!(info.nnz >= mesh.n_vertices() + 2 * n_edges(&mesh) - 2 * info.flips);
        }
    }
}

#[test]
fn a_skinny_fan_flips() {
    // A closed fan around a hub at the origin whose rim alternates between
    // radius 1 and radius 0.3 (a star): the spokes to the outer rim vertices
    // have two obtuse opposite angles (about 148° each), badly non-Delaunay.
    let k = 16;
    let mut p = vec![[0.0, 0.0, 0.0]];
    for i in 0..k {
        let a = 2.0 * std::f64::consts::PI * i as f64 / k as f64;
        let r = if i % 2 == 0 { 1.0 } else { 0.3 };
        p.push([r * a.cos(), r * a.sin(), 0.0]);
    }
    let faces: Vec<[u32; 3]> = (0..k as u32)
        .map(|i| [0, 1 + i, 1 + (i + 1) % k as u32])
        .collect();
    let mesh = TriMesh::new(p, faces).unwrap();
    let (plain, _) = assemble(&mesh, &Params::default()).unwrap();
    let spokes_positive = (1..=k)
        .filter(|&v| *plain.stiffness.get(0, v).unwrap() > 0.0)
        .count();
    assert!(spokes_positive > 0);
    let (lap, info) = assemble(&mesh, &intrinsic(MassKind::Barycentric)).unwrap();
    assert!(info.flips > 0);
    assert_eq!(info.non_delaunay_edges, 0);
    // Boundary edges (the rim) keep their single cotangent; every other
    // off-diagonal entry is ≤ 0.
    let rim = |i: usize, j: usize| i > 0 && j > 0 && ((i % k) + 1 == j || (j % k) + 1 == i);
    for (&(i, j), &v) in &entries(&lap.stiffness) {
        if i != j && !rim(i, j) {
            assert!(v <= 0.0, "w[{i},{j}] = {v}");
        }
    }
    assert_null_space(&lap.stiffness, 1e-12);
    assert_psd(&lap.stiffness, 1e-12);
    assert!((info.area - mesh.total_area()).abs() < 1e-13);
    // Linear precision on this flat domain.
    let x: Vec<f64> = mesh.positions().iter().map(|p| p[0] + 3.0 * p[1]).collect();
    let y = mul(&lap.stiffness, &x);
    assert!(y[0].abs() < 1e-12 * max_abs(&lap.stiffness), "{}", y[0]);
}

#[test]
fn non_manifold_and_misoriented_input_is_an_error_naming_the_edge() {
    let p = vec![
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
        [1.0, 1.0, 1.0],
    ];
    let book = TriMesh::new(p.clone(), vec![[0, 1, 2], [1, 0, 3], [0, 1, 4]]).unwrap();
    let e = assemble(&book, &intrinsic(MassKind::Barycentric)).unwrap_err();
    assert!(
        matches!(
            e,
            LaplacianError::NonManifoldEdge {
                edge: [0, 1],
                faces: 3
            }
        ),
        "{e}"
    );
    assert!(e.to_string().contains("0–1"), "{e}");
    // The plain Laplacian handles it.
    assert!(assemble(&book, &Params::default()).is_ok());
    let misoriented = TriMesh::new(p, vec![[0, 1, 2], [0, 1, 3]]).unwrap();
    let e = assemble(&misoriented, &intrinsic(MassKind::Barycentric)).unwrap_err();
    assert!(
        matches!(e, LaplacianError::InconsistentOrientation { edge: [0, 1] }),
        "{e}"
    );
}
