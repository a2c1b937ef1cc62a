//! The mass matrix D: total area for every kind, the mixed Voronoi rule on
//! hand-computed triangles, the consistent mass's structure, and W − σD.
#![allow(clippy::unwrap_used)] // Tests unwrap: a failure is the assertion.

mod common;

use common::*;
use cqhb_laplacian::{Mass, MassKind, Params, assemble};
use cqhb_mesh::TriMesh;
use cqhb_mesh::synthetic::{ellipsoid, grid, icosphere, jitter, jitter_tangential, torus};

fn params(mass: MassKind) -> Params {
    Params {
        mass,
        ..Params::default()
    }
}

fn meshes() -> Vec<TriMesh> {
    vec![
        icosphere(3).unwrap(),
        torus(20, 7, 2.0, 0.6).unwrap(),
        grid(6, 9, 1.0, 3.0).unwrap(),
        ellipsoid(2, [3.0, 1.0, 0.3]).unwrap(),
        jitter(&icosphere(2).unwrap(), 0.03, 1).unwrap(),
        jitter_tangential(&grid(10, 10, 1.0, 1.0).unwrap(), 0.3, 2).unwrap(),
    ]
}

#[test]
fn every_kind_sums_to_the_total_area() {
    for mesh in meshes() {
        let area = mesh.total_area();
        for kind in MassKind::ALL {
            let (lap, info) = assemble(&mesh, &params(kind)).unwrap();
            assert!((lap.mass.total() - area).abs() <= 1e-12 * area, "{kind}");
            assert!((info.area - area).abs() <= 1e-12 * area, "{kind}");
            assert_eq!(info.mass_kind, kind);
            assert_eq!(lap.mass.is_diagonal(), kind != MassKind::Full);
            let d = lap.mass.lumped();
            assert!(d.iter().all(|&x| x > 0.0), "{kind}: a non-positive mass");
        }
    }
}

#[test]
fn barycentric_is_a_third_of_the_surrounding_area() {
    let mesh = jitter(&icosphere(2).unwrap(), 0.03, 4).unwrap();
    let (lap, _) = assemble(&mesh, &Params::default()).unwrap();
    let areas = mesh.face_areas();
    let mut expected = vec![0.0; mesh.n_vertices()];
    for (t, tri) in mesh.triangles().iter().enumerate() {
        for &v in tri {
            expected[v as usize] += areas[t] / 3.0;
        }
    }
    for (a, b) in lap.mass.diagonal().unwrap().iter().zip(&expected) {
        assert!((a - b).abs() <= 1e-14 * b);
    }
}

#[test]
fn mixed_voronoi_on_hand_computed_triangles() {
    // Obtuse at vertex 2: (0,0), (4,0), (1,1), area 2 → [A/4, A/4, A/2].
    let obtuse = TriMesh::new(
        vec![[0.0, 0.0, 0.0], [4.0, 0.0, 0.0], [1.0, 1.0, 0.0]],
        vec![[0, 1, 2]],
    )
    .unwrap();
    let (lap, _) = assemble(&obtuse, &params(MassKind::Voronoi)).unwrap();
    assert_eq!(lap.mass.diagonal().unwrap(), &[0.5, 0.5, 1.0]);
    // Acute: (0,0), (2,0), (1,2). The circumcentre is (1, 3/4); the Voronoi
    // region of the apex is the quadrilateral (1,2), (0.5,1), (1,0.75),
    // (1.5,1) of area 0.625 (shoelace), the base corners get 0.6875 each.
    let acute = TriMesh::new(
        vec![[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [1.0, 2.0, 0.0]],
        vec![[0, 1, 2]],
    )
    .unwrap();
    let (lap, _) = assemble(&acute, &params(MassKind::Voronoi)).unwrap();
    let d = lap.mass.diagonal().unwrap();
    for (a, b) in d.iter().zip([0.6875, 0.6875, 0.625]) {
        assert!((a - b).abs() < 1e-15, "{d:?}");
    }
    // Two triangles: the obtuse one and its mirror image glued along 0–1.
    let kite = TriMesh::new(
        vec![
            [0.0, 0.0, 0.0],
            [4.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [1.0, -1.0, 0.0],
        ],
        vec![[0, 1, 2], [1, 0, 3]],
    )
    .unwrap();
    let (lap, _) = assemble(&kite, &params(MassKind::Voronoi)).unwrap();
    assert_eq!(lap.mass.diagonal().unwrap(), &[1.0, 1.0, 1.0, 1.0]);
    // On an acute mesh (icosphere), barycentric and Voronoi differ, but
    // not by much.
    let s = icosphere(2).unwrap();
    let b = assemble(&s, &Params::default()).unwrap().0.mass.lumped();
    let v = assemble(&s, &params(MassKind::Voronoi))
        .unwrap()
        .0
        .mass
        .lumped();
    let rel = b
        .iter()
        .zip(&v)
        .map(|(x, y)| (x - y).abs() / x)
        .fold(0.0f64, f64::max);
    assert!(rel > 1e-6 && rel < 0.2, "{rel}");
}

#[test]
fn full_mass_structure() {
    let mesh = jitter(&icosphere(2).unwrap(), 0.02, 9).unwrap();
    let (lap, _) = assemble(&mesh, &params(MassKind::Full)).unwrap();
    let Mass::Full(m) = &lap.mass else {
        panic!("full mass expected")
    };
    // Exactly the pattern of W, bitwise symmetric, PSD (indeed positive definite).
    assert_eq!(m.symbolic().col_ptr(), lap.stiffness.symbolic().col_ptr());
    assert_eq!(m.symbolic().row_idx(), lap.stiffness.symbolic().row_idx());
    assert_bitwise_symmetric(m);
    let ev = eigenvalues(&dense(m));
    assert!(ev[0] > 0.0, "{}", ev[0]);
    // Row sums are the barycentric masses.
    let bary = assemble(&mesh, &Params::default()).unwrap().0.mass.lumped();
    for (a, b) in lap.mass.lumped().iter().zip(&bary) {
        assert!((a - b).abs() <= 1e-14 * b);
    }
    // By hand on one triangle of area 1/2: A/6 = 1/12 and A/12 = 1/24.
    let t = TriMesh::new(
        vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
        vec![[0, 1, 2]],
    )
    .unwrap();
    let (lap, _) = assemble(&t, &params(MassKind::Full)).unwrap();
    let d = dense(&lap.mass.to_sparse());
    for r in 0..3 {
        for c in 0..3 {
            let e = if r == c { 1.0 / 12.0 } else { 1.0 / 24.0 };
            assert!((d[(r, c)] - e).abs() < 1e-17);
        }
    }
    // Mass::apply agrees with the dense product.
    let x = [1.0, -2.0, 0.5];
    let y = lap.mass.apply(&x);
    for r in 0..3 {
        let e: f64 = (0..3).map(|c| d[(r, c)] * x[c]).sum();
        assert!((y[r] - e).abs() < 1e-16);
    }
}

#[test]
fn shifted_is_w_minus_sigma_d_in_the_pattern_of_w() {
    let mesh = icosphere(2).unwrap();
    for kind in MassKind::ALL {
        let (lap, _) = assemble(&mesh, &params(kind)).unwrap();
        let sigma = -0.25;
        let s = lap.shifted(sigma).unwrap();
        assert_eq!(s.symbolic().row_idx(), lap.stiffness.symbolic().row_idx());
        let (ws, ds, ss) = (
            dense(&lap.stiffness),
            dense(&lap.mass.to_sparse()),
            dense(&s),
        );
        for r in 0..lap.n() {
            for c in 0..lap.n() {
                let e = ws[(r, c)] - sigma * ds[(r, c)];
                assert!((ss[(r, c)] - e).abs() < 1e-15, "{kind} ({r}, {c})");
            }
        }
        // W − σD with σ < 0 is positive definite on a closed connected mesh.
        assert!(eigenvalues(&ss)[0] > 0.0);
    }
}
