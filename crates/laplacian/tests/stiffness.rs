//! The cotangent stiffness matrix W: hand-computed example, invariants
//! (bitwise symmetry, W·1 = 0, positive semi-definiteness, pattern size,
//! linear precision, scale invariance) and agreement with an independent
//! naive implementation on synthetic meshes.
#![allow(clippy::unwrap_used)] // Tests unwrap: a failure is the assertion.

mod common;

use common::*;
use cqhb_laplacian::{MassKind, Params, assemble};
use cqhb_mesh::TriMesh;
use cqhb_mesh::synthetic::{
    BumpyParams, bumpy_sphere, ellipsoid, grid, icosphere, jitter, jitter_tangential, torus,
    unit_square,
};

fn w_of(mesh: &TriMesh) -> faer::sparse::SparseColMat<usize, f64> {
    assemble(mesh, &Params::default()).unwrap().0.stiffness
}

/// Synthetic meshes of every kind: closed, with boundary, irregular, curved.
fn zoo() -> Vec<(&'static str, TriMesh)> {
    vec![
        ("icosphere(2)", icosphere(2).unwrap()),
        ("torus", torus(16, 9, 3.0, 1.0).unwrap()),
        ("grid", grid(7, 4, 2.0, 1.0).unwrap()),
        ("ellipsoid", ellipsoid(2, [2.0, 1.0, 0.5]).unwrap()),
        (
            "bumpy",
            bumpy_sphere(2, &BumpyParams::random(5, 0.2, 0.4, 3)).unwrap(),
        ),
        (
            "jittered sphere",
            jitter(&icosphere(2).unwrap(), 0.02, 7).unwrap(),
        ),
        (
            "jittered grid",
            jitter_tangential(&unit_square(8).unwrap(), 0.2, 11).unwrap(),
        ),
    ]
}

#[test]
fn two_unit_right_triangles_by_hand() {
    // 2 ── 3
    // │ ╲  │     faces [0, 1, 2] (right angle at 0) and [1, 3, 2] (right angle at 3);
    // 0 ── 1     every other angle is 45°: cot 45° = 1, cot 90° = 0.
    let mesh = TriMesh::new(
        vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [1.0, 1.0, 0.0],
        ],
        vec![[0, 1, 2], [1, 3, 2]],
    )
    .unwrap();
    let w = w_of(&mesh);
    #[rustfmt::skip]
    let expected = [
        [ 1.0, -0.5, -0.5,  0.0],
        [-0.5,  1.0,  0.0, -0.5],
        [-0.5,  0.0,  1.0, -0.5],
        [ 0.0, -0.5, -0.5,  1.0],
    ];
    let d = dense(&w);
    for r in 0..4 {
        for c in 0..4 {
            assert_eq!(d[(r, c)], expected[r][c], "W[{r},{c}]");
        }
    }
    // The diagonal 1–2 has weight −(cot 90° + cot 90°)/2 = 0 but is stored;
    // 0–3 is not an edge and is not stored.
    assert_eq!(w.compute_nnz(), 4 + 2 * 5);
    assert!(w.get(1, 2).is_some() && w.get(0, 3).is_none());
    // libigl's cotmatrix of this mesh is −W.

    // The masses by hand (each face has area 1/2).
    let mass = |kind| {
        let p = Params {
            mass: kind,
            ..Params::default()
        };
        dense(&assemble(&mesh, &p).unwrap().0.mass.to_sparse())
    };
    let close = |a: f64, b: f64| (a - b).abs() < 1e-16;
    // Barycentric: a third of the surrounding area.
    let d = mass(MassKind::Barycentric);
    for (i, e) in [1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0]
        .iter()
        .enumerate()
    {
        assert!(close(d[(i, i)], *e), "D[{i}] = {}", d[(i, i)]);
    }
    // Mixed Voronoi: both faces are right triangles; the right-angle corner
    // (0 in face 0, 3 in face 1) gets A/2, the others A/4: 1/4 everywhere.
    let d = mass(MassKind::Voronoi);
    for i in 0..4 {
        assert!(close(d[(i, i)], 0.25), "D[{i}] = {}", d[(i, i)]);
    }
    // Full: A/6 = 1/12 per corner on the diagonal, A/12 = 1/24 per edge
    // and face (the shared diagonal 1–2 twice).
    let d = mass(MassKind::Full);
    #[rustfmt::skip]
    let expected = [
        [2.0, 1.0, 1.0, 0.0],
        [1.0, 4.0, 2.0, 1.0],
        [1.0, 2.0, 4.0, 1.0],
        [0.0, 1.0, 1.0, 2.0],
    ];
    for r in 0..4 {
        for c in 0..4 {
            assert!(
                close(d[(r, c)], expected[r][c] / 24.0),
                "M[{r},{c}] = {}",
                d[(r, c)]
            );
        }
    }
}

#[test]
fn bitwise_symmetric_null_space_and_pattern_size() {
    for (name, mesh) in zoo() {
        let (lap, info) = assemble(&mesh, &Params::default()).unwrap();
        let w = &lap.stiffness;
        assert_bitwise_symmetric(w);
        assert_null_space(w, 1e-12);
        let e = n_edges(&mesh);
        assert_eq!(w.compute_nnz(), mesh.n_vertices() + 2 * e, "{name}");
        assert_eq!(info.nnz, w.compute_nnz(), "{name}");
        assert_eq!(info.n, mesh.n_vertices());
        assert!(info.degenerate.is_empty(), "{name}: {:?}", info.degenerate);
        assert_eq!(info.mollify_delta, 0.0);
        assert!(info.assembly_seconds >= 0.0);
        // Every diagonal entry is stored, rows sorted.
        for c in 0..w.ncols() {
            let rows = w.row_idx_of_col_raw(c);
            assert!(rows.windows(2).all(|p| p[0] < p[1]));
            assert!(rows.binary_search(&c).is_ok());
        }
    }
}

#[test]
fn positive_semi_definite_on_small_meshes() {
    for (name, mesh) in zoo() {
        let w = w_of(&mesh);
        let ev = eigenvalues(&dense(&w));
        let scale = max_abs(&w);
        assert!(ev[0] >= -1e-12 * scale, "{name}: λ_min = {:e}", ev[0]);
        // Connected meshes: exactly one zero eigenvalue.
        assert!(ev[1] > 1e-8 * scale, "{name}: λ_2 = {:e}", ev[1]);
    }
}

#[test]
fn linear_precision_on_flat_grids() {
    // W x = 0 at interior vertices for x linear in the coordinates, on any
    // planar triangulation: on a regular grid and on a tangentially jittered
    // one (which stays in the plane z = 0).
    let regular = grid(9, 6, 2.0, 1.3).unwrap();
    let jittered = jitter_tangential(&regular, 0.1, 5).unwrap();
    assert!(jittered.positions().iter().all(|p| p[2] == 0.0));
    // No triangle folded over (linear precision needs a planar embedding).
    assert!((0..jittered.n_triangles()).all(|t| jittered.triangle_cross(t)[2] > 0.0));
    assert_ne!(jittered.positions(), regular.positions());
    for mesh in [regular, jittered] {
        let w = w_of(&mesh);
        let topo = cqhb_mesh::topology::Topology::new(&mesh);
        let mut boundary = vec![false; mesh.n_vertices()];
        for [a, b] in topo.boundary_edges() {
            boundary[a as usize] = true;
            boundary[b as usize] = true;
        }
        let x: Vec<f64> = mesh
            .positions()
            .iter()
            .map(|p| 0.7 * p[0] - 1.9 * p[1] + 0.3)
            .collect();
        let y = mul(&w, &x);
        let scale = max_abs(&w) * x.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let mut interior = 0;
        for (i, v) in y.iter().enumerate() {
            if !boundary[i] {
                interior += 1;
                assert!(v.abs() <= 1e-12 * scale, "(W x)_{i} = {v:e}");
            }
        }
        assert!(interior > 20);
        // The Dirichlet energy of a linear function is area · |∇f|².
        let energy: f64 = x.iter().zip(&y).map(|(a, b)| a * b).sum();
        let exact = mesh.total_area() * (0.7f64 * 0.7 + 1.9 * 1.9);
        assert!(
            (energy - exact).abs() <= 1e-12 * exact,
            "{energy} vs {exact}"
        );
    }
}

#[test]
fn scale_invariance_of_w_and_s_squared_of_d() {
    let base = jitter(&icosphere(2).unwrap(), 0.01, 3).unwrap();
    let (l0, i0) = assemble(&base, &Params::default()).unwrap();
    let e0 = entries(&l0.stiffness);
    let d0 = l0.mass.diagonal().unwrap().to_vec();
    for s in [1e-8, 1e-3, 3.7, 1e8] {
        let (l, i) = assemble(&scaled(&base, s), &Params::default()).unwrap();
        compare_local(&e0, &entries(&l.stiffness), 1e-13);
        for (a, b) in d0.iter().zip(l.mass.diagonal().unwrap()) {
            assert!(
                (b / (s * s) - a).abs() <= 1e-13 * a,
                "D: {a} vs {b} at s = {s}"
            );
        }
        assert!((i.area / (s * s) - i0.area).abs() <= 1e-13 * i0.area);
    }
}

#[test]
fn agrees_with_the_naive_reference_on_synthetic_meshes() {
    for (name, mesh) in zoo() {
        let (lap, _) = assemble(&mesh, &Params::default()).unwrap();
        let worst = compare_local(&reference_stiffness(&mesh), &entries(&lap.stiffness), 1e-10);
        assert!(worst < 1e-10, "{name}");
        let d = lap.mass.diagonal().unwrap();
        for (a, b) in d.iter().zip(reference_barycentric(&mesh)) {
            assert!((a - b).abs() <= 1e-12 * b, "{name}: D {a} vs {b}");
        }
    }
}

#[test]
fn non_manifold_edges_sum_all_their_triangles_and_boundary_edges_take_one() {
    // Three triangles on edge 0–1 (a "book"), each with apex angle 90°
    // opposite the edge... at apex heights chosen for known cotangents.
    let mesh = TriMesh::new(
        vec![
            [0.0, 0.0, 0.0],
            [2.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],  // cot at apex = 0
            [1.0, 0.0, 2.0],  // apex angle: vectors (−1,0,−2),(1,0,−2): cot = 3/4
            [1.0, -0.5, 0.0], // vectors (−1,.5,0),(1,.5,0): cot = (−1+.25)/1 = −3/4
        ],
        vec![[0, 1, 2], [1, 0, 3], [0, 1, 4]],
    )
    .unwrap();
    let w = w_of(&mesh);
    let w01 = *w.get(0, 1).unwrap();
    assert!((w01 - (-0.5 * (0.0 + 0.75 - 0.75))).abs() < 1e-15, "{w01}");
    // Edge 0–2 is a boundary edge of face 0 only: its single cotangent, at
    // corner 1 (45°), gives −1/2.
    assert!((w.get(0, 2).unwrap() + 0.5).abs() < 1e-15);
    assert_bitwise_symmetric(&w);
    assert_null_space(&w, 1e-14);
    compare_local(&reference_stiffness(&mesh), &entries(&w), 1e-13);
}

#[test]
fn unreferenced_vertices_get_empty_rows_and_are_reported() {
    let base = icosphere(1).unwrap();
    let mut p = base.positions().to_vec();
    p.push([5.0, 5.0, 5.0]);
    let mesh = TriMesh::new(p, base.triangles().to_vec()).unwrap();
    let (lap, info) = assemble(&mesh, &Params::default()).unwrap();
    let last = mesh.n_vertices() - 1;
    assert_eq!(info.unused_vertices, vec![last as u32]);
    assert_eq!(lap.stiffness.row_idx_of_col_raw(last), &[last]);
    assert_eq!(lap.stiffness.val_of_col(last), &[0.0]);
    assert_eq!(lap.mass.diagonal().unwrap()[last], 0.0);
}
