//! Degenerate faces: strict mode names the face, mollification gives a
//! finite operator, faces repeating a vertex contribute nothing, skipping
//! drops collapsed faces, parameters are validated.
#![allow(clippy::unwrap_used)] // Tests unwrap: a failure is the assertion.

mod common;

use common::*;
use cqhb_laplacian::{DegeneratePolicy, LaplacianError, MassKind, Params, assemble};
use cqhb_mesh::TriMesh;
use cqhb_mesh::synthetic::{icosphere, unit_square};

fn with(policy: DegeneratePolicy) -> Params {
    Params {
        degenerate: policy,
        ..Params::default()
    }
}

/// A 4×4 unit-square grid with one extra face: vertex 25 sits on the middle
/// of the bottom boundary edge 1–2 and the sliver [1, 25, 2]... zero area.
fn square_with_collinear_face() -> (TriMesh, usize) {
    let g = unit_square(4).unwrap();
    let mut p = g.positions().to_vec();
    let (a, b) = (p[1], p[2]);
    p.push([0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1]), 0.0]);
    let mut t = g.triangles().to_vec();
    // Below the boundary edge 1–2 (orientation: 1 → 2 is traversed by the
    // grid's face, so the sliver runs 2 → 1).
    t.push([2, 1, 25]);
    let face = t.len() - 1;
    (TriMesh::new(p, t).unwrap(), face)
}

#[test]
fn strict_mode_names_the_face() {
    // A repeated vertex.
    let base = icosphere(1).unwrap();
    let mut t = base.triangles().to_vec();
    t.insert(7, [3, 3, 5]);
    let m = TriMesh::new(base.positions().to_vec(), t).unwrap();
    let e = assemble(&m, &with(DegeneratePolicy::strict())).unwrap_err();
    assert!(
        matches!(
            e,
            LaplacianError::RepeatedVertex {
                face: 7,
                vertices: [3, 3, 5]
            }
        ),
        "{e}"
    );
    assert!(e.to_string().contains("face 7"), "{e}");

    // A zero-area face.
    let (m, face) = square_with_collinear_face();
    let e = assemble(&m, &with(DegeneratePolicy::strict())).unwrap_err();
    match e {
        LaplacianError::DegenerateFace {
            face: f, quality, ..
        } => {
            assert_eq!(f, face);
            assert!(quality < 1e-12);
        }
        other => panic!("{other}"),
    }
    // Even with a zero threshold, zero area is refused.
    let zero = DegeneratePolicy::Strict { min_quality: 0.0 };
    assert!(matches!(
        assemble(&m, &with(zero)),
        Err(LaplacianError::DegenerateFace { face: f, .. }) if f == face
    ));

    // A sliver of quality ~1e-4 (angle ~0.006°) is below the default 1e-3.
    let sliver = TriMesh::new(
        vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.5, 1e-4, 0.0],
            [0.5, -0.8, 0.0],
        ],
        vec![[0, 3, 1], [0, 1, 2]],
    )
    .unwrap();
    let e = assemble(&sliver, &with(DegeneratePolicy::strict())).unwrap_err();
    assert!(
        matches!(e, LaplacianError::DegenerateFace { face: 1, .. }),
        "{e}"
    );
    // ... and accepted with a lower threshold, with finite weights.
    let lax = DegeneratePolicy::Strict { min_quality: 1e-6 };
    let (lap, info) = assemble(&sliver, &with(lax)).unwrap();
    assert!(info.degenerate.is_empty());
    assert!(lap.stiffness.val().iter().all(|v| v.is_finite()));

    // Good meshes pass.
    assert!(assemble(&icosphere(3).unwrap(), &with(DegeneratePolicy::strict())).is_ok());
}

#[test]
fn mollification_makes_a_zero_area_face_finite() {
    let (m, face) = square_with_collinear_face();
    let (lap, info) = assemble(&m, &Params::default()).unwrap();
    assert_eq!(info.degenerate.collapsed, vec![face]);
    assert!(info.degenerate.repeated_vertex.is_empty());
    assert!(info.mollify_delta > 0.0);
    // δ is at most ε times the mean edge length.
    assert!(info.mollify_delta <= 1e-6 * 0.3);
    let w = &lap.stiffness;
    assert!(w.val().iter().all(|v| v.is_finite()));
    assert_bitwise_symmetric(w);
    assert_null_space(w, 1e-12);
    assert_psd(w, 1e-12);
    // The mollified metric has slightly more area than the mesh (the
    // collapsed face gains O(√ε) relative to its size).
    let area = m.total_area();
    assert!(
        info.area >= area && info.area - area < 1e-4 * area,
        "{} vs {area}",
        info.area
    );
    // Away from the sliver the operator is the unmollified one to O(δ/h).
    let (clean, _) = assemble(&unit_square(4).unwrap(), &Params::default()).unwrap();
    let a = entries(&clean.stiffness);
    let b = entries(w);
    for (&(i, j), &x) in &a {
        if [i, j].iter().all(|v| ![1, 2].contains(v)) {
            assert!(
                (x - b[&(i, j)]).abs() < 1e-4,
                "({i}, {j}): {x} vs {}",
                b[&(i, j)]
            );
        }
    }
    // It also works with the intrinsic Delaunay Laplacian, which flips the
    // sliver's long edge away.
    let p = Params {
        intrinsic_delaunay: true,
        ..Params::default()
    };
    let (lap, info) = assemble(&m, &p).unwrap();
    assert!(info.flips >= 1);
    assert!(lap.stiffness.val().iter().all(|v| v.is_finite()));
    assert_psd(&lap.stiffness, 1e-12);

    // Coincident vertices (a zero-length edge) are mollified too.
    let coincident = TriMesh::new(
        vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [1.0, 0.0, 0.0],
        ],
        vec![[0, 1, 2], [1, 3, 2]],
    )
    .unwrap();
    let (lap, info) = assemble(&coincident, &Params::default()).unwrap();
    assert_eq!(info.degenerate.collapsed, vec![1]);
    assert!(lap.stiffness.val().iter().all(|v| v.is_finite()));
    assert_psd(&lap.stiffness, 1e-12);
}

#[test]
fn faces_repeating_a_vertex_contribute_nothing() {
    let base = icosphere(2).unwrap();
    let mut t = base.triangles().to_vec();
    t.push([4, 4, 9]);
    t.insert(0, [11, 11, 11]);
    let m = TriMesh::new(base.positions().to_vec(), t).unwrap();
    for kind in MassKind::ALL {
        let p = Params {
            mass: kind,
            ..Params::default()
        };
        let (a, ia) = assemble(&base, &p).unwrap();
        let (b, ib) = assemble(&m, &p).unwrap();
        assert_eq!(entries(&a.stiffness), entries(&b.stiffness));
        assert_eq!(entries(&a.mass.to_sparse()), entries(&b.mass.to_sparse()));
        assert_eq!(ib.degenerate.repeated_vertex, vec![0, m.n_triangles() - 1]);
        assert_eq!(ib.degenerate.count(), 2);
        assert_eq!(ib.n_faces_used, ia.n_faces);
        assert_eq!(ib.mollify_delta, 0.0);
    }
}

#[test]
fn skip_drops_collapsed_faces() {
    let (m, face) = square_with_collinear_face();
    let (lap, info) = assemble(&m, &with(DegeneratePolicy::skip())).unwrap();
    assert_eq!(info.degenerate.collapsed, vec![face]);
    assert_eq!(info.mollify_delta, 0.0);
    assert_eq!(info.n_faces_used, m.n_triangles() - 1);
    // Identical to the mesh without that face (vertex 25 then unused).
    let mut t = m.triangles().to_vec();
    t.remove(face);
    let without = TriMesh::new(m.positions().to_vec(), t).unwrap();
    let (ref_lap, ref_info) = assemble(&without, &Params::default()).unwrap();
    assert_eq!(entries(&lap.stiffness), entries(&ref_lap.stiffness));
    assert_eq!(info.unused_vertices, vec![25]);
    assert_eq!(ref_info.unused_vertices, vec![25]);
    assert!((info.area - 1.0).abs() < 1e-15);
}

#[test]
fn nothing_usable_and_bad_parameters_are_errors() {
    let m = TriMesh::new(vec![[0.0; 3], [1.0, 0.0, 0.0]], vec![[0, 0, 1], [1, 1, 1]]).unwrap();
    assert!(matches!(
        assemble(&m, &Params::default()),
        Err(LaplacianError::NoUsableFaces { n_faces: 2 })
    ));
    let collinear = TriMesh::new(
        vec![[0.0; 3], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]],
        vec![[0, 1, 2]],
    )
    .unwrap();
    assert!(matches!(
        assemble(&collinear, &with(DegeneratePolicy::skip())),
        Err(LaplacianError::NoUsableFaces { .. })
    ));
    let mesh = icosphere(1).unwrap();
    for bad in [
        DegeneratePolicy::Mollify { epsilon: 0.0 },
        DegeneratePolicy::Mollify { epsilon: f64::NAN },
        DegeneratePolicy::Skip { epsilon: 2.0 },
        DegeneratePolicy::Strict { min_quality: -1.0 },
    ] {
        let e = assemble(&mesh, &with(bad)).unwrap_err();
        assert!(matches!(e, LaplacianError::InvalidParameter { .. }), "{e}");
    }
    let mut p = Params::default();
    p.delaunay.tolerance = -1.0;
    assert!(matches!(
        assemble(&mesh, &p),
        Err(LaplacianError::InvalidParameter {
            parameter: "delaunay.tolerance",
            ..
        })
    ));
}
