//! Regression tests of issue #15: a default shift robust to degenerate
//! faces, many components with `k` past the multiplicity of zero, and
//! failures that say what to try.
#![allow(clippy::unwrap_used, clippy::print_stderr)]

mod common;

use cqhb_lanczos::{Params, solve};
use cqhb_laplacian::Mass;
use cqhb_mesh::TriMesh;
use cqhb_mesh::synthetic::icosphere;

/// The level-4 icosphere with 97 vertex-disjoint edges collapsed (the
/// second vertex moved onto the first), which leaves exactly the 194
/// triangles of those edges with zero area.
fn collapsed_icosphere() -> TriMesh {
    let mesh = icosphere(4).unwrap();
    let mut pos = mesh.positions().to_vec();
    let mut used = vec![false; pos.len()];
    let mut collapsed = 0;
    for t in mesh.triangles() {
        if collapsed == 97 {
            break;
        }
        // Every third triangle, its first edge, if neither end is used and
        // no neighbour triangle would lose more than one edge.
        let (u, v) = (t[0] as usize, t[1] as usize);
        let touches = mesh
            .triangles()
            .iter()
            .filter(|s| s.contains(&t[0]) || s.contains(&t[1]))
            .any(|s| s.iter().any(|&w| used[w as usize]));
        if used[u] || used[v] || touches {
            continue;
        }
        used[u] = true;
        used[v] = true;
        pos[v] = pos[u];
        collapsed += 1;
    }
    assert_eq!(collapsed, 97);
    let out = mesh.with_positions(pos).unwrap();
    let zero = out.face_areas().iter().filter(|a| **a == 0.0).count();
    assert_eq!(zero, 194);
    out
}

/// Issue #15, item 1: the zero-area faces inflate the mean of
/// $a_{ii}/b_{ii}$ to about $2\cdot10^7$ (median 744); the automatic shift
/// follows the median, and the default solve converges.
#[test]
fn degenerate_faces_keep_the_default_shift_near_zero() {
    let mesh = collapsed_icosphere();
    let lap = common::laplacian(&mesh);
    let p = common::pencil(&lap);
    let s = p.diagonal_scale();
    assert!(s > 100.0 && s < 2000.0, "scale {s}");
    let eig = solve(&p, &Params::with_k(10)).unwrap();
    common::check_eigen(&p, &eig, 1e-10);
    assert!(eig.values[0].abs() < 1e-8, "{:?}", eig.values);
    // The same values as an explicit shift of −1 (which always worked).
    let mut q = Params::with_k(10);
    q.shift = cqhb_lanczos::Shift::Value(-1.0);
    let ref_eig = solve(&p, &q).unwrap();
    for (a, b) in eig.values.iter().zip(&ref_eig.values) {
        assert!((a - b).abs() <= 1e-8 * (1.0 + b.abs()), "{a} vs {b}");
    }
}

/// On a well-shaped mesh the scale is still the plain mean, bit for bit.
#[test]
fn ordinary_mesh_scale_is_the_mean() {
    let mesh = icosphere(4).unwrap();
    let lap = common::laplacian(&mesh);
    let p = common::pencil(&lap);
    let Mass::Diagonal(d) = &lap.mass else {
        panic!("lumped mass expected")
    };
    let w = lap.stiffness.as_ref();
    let mut sum = 0.0;
    for (j, dj) in d.iter().enumerate() {
        let col = w.col_range(j);
        let rows = &w.symbolic().row_idx()[col.clone()];
        let vals = &w.val()[col];
        let ajj = rows
            .iter()
            .zip(vals)
            .find(|(r, _)| **r == j)
            .map_or(0.0, |(_, v)| *v);
        sum += ajj.abs() / dj;
    }
    assert_eq!(
        p.diagonal_scale().to_bits(),
        (sum / d.len() as f64).to_bits()
    );
}

/// Issue #15, item 3: a failed solve says what to try.
#[test]
fn no_convergence_suggests_what_to_try() {
    let mesh = icosphere(4).unwrap();
    let lap = common::laplacian(&mesh);
    let p = common::pencil(&lap);
    let mut q = Params::with_k(20);
    q.max_restarts = 1;
    let err = solve(&p, &q).unwrap_err().to_string();
    assert!(
        err.contains("--sigma") && err.contains("max_basis"),
        "{err}"
    );
}

/// `count` disjoint copies of `mesh`, 3 apart along x.
fn copies(mesh: &TriMesh, count: usize) -> TriMesh {
    let n = mesh.n_vertices() as u32;
    let mut pos = Vec::new();
    let mut tris = Vec::new();
    for c in 0..count {
        pos.extend(
            mesh.positions()
                .iter()
                .map(|p| [p[0] + 3.0 * c as f64, p[1], p[2]]),
        );
        tris.extend(mesh.triangles().iter().map(|t| t.map(|v| v + c as u32 * n)));
    }
    TriMesh::new(pos, tris).unwrap()
}

/// Issue #15, item 6: 61 spheres, `k = 66` failed ("98 of 66 eigenpairs
/// converged"): past the 61 zeros the wanted values are 5 of the 183
/// copies of one sphere's first non-zero eigenvalue, more copies than the
/// basis can lock. The count just below that cluster proves nothing is
/// missing; the values are the single sphere's.
#[test]
fn a_wanted_cluster_with_more_copies_than_the_basis_holds() {
    let one = icosphere(1).unwrap();
    let lap1 = common::laplacian(&one);
    let single = solve(&common::pencil(&lap1), &Params::with_k(4)).unwrap();
    let lambda_1 = single.values[1];
    let mesh = copies(&one, 61);
    let lap = common::laplacian(&mesh);
    let p = common::pencil(&lap);
    for k in [64, 66, 100] {
        let eig = solve(&p, &Params::with_k(k)).unwrap();
        let res = cqhb_lanczos::backward_errors(&p, &eig.values, eig.vectors.as_ref());
        assert!(res.iter().all(|r| *r <= 1e-9), "k {k}: {res:?}");
        // 183 copies deflated against each other: orthonormal to ~1e-10
        let orth = common::b_orthonormality_error(&p, &eig.vectors);
        assert!(orth <= 1e-9, "k {k}: B-orthonormality error {orth:e}");
        assert_eq!(eig.values.len(), k);
        for (i, v) in eig.values.iter().enumerate() {
            let want = if i < 61 { 0.0 } else { lambda_1 };
            assert!(
                (v - want).abs() < 1e-8 * lambda_1,
                "k {k}: λ_{i} = {v}, want {want}"
            );
        }
        let last = eig.info.inertia_checks.last().unwrap();
        assert_eq!((last.expected, last.found), (61, 61), "k {k}");
    }
}
