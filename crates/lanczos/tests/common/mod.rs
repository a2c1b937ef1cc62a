//! Shared helpers of the integration tests.
#![allow(dead_code, clippy::print_stderr, clippy::unwrap_used)]

use cqhb_lanczos::{Eigen, MassMatrix, Pencil};
use cqhb_laplacian::{Laplacian, Mass, Params as LapParams, assemble};
use cqhb_mesh::TriMesh;
use faer::Mat;

pub fn laplacian(mesh: &TriMesh) -> Laplacian {
    assemble(mesh, &LapParams::default()).unwrap().0
}

pub fn laplacian_with(mesh: &TriMesh, p: &LapParams) -> Laplacian {
    assemble(mesh, p).unwrap().0
}

pub fn pencil(lap: &Laplacian) -> Pencil<'_> {
    let b = match &lap.mass {
        Mass::Diagonal(d) => MassMatrix::Diagonal(d),
        Mass::Full(m) => MassMatrix::Sparse(m.as_ref()),
    };
    Pencil::new(lap.stiffness.as_ref(), b).unwrap()
}

/// max |ΦᵀBΦ − I|.
pub fn b_orthonormality_error(p: &Pencil<'_>, phi: &Mat<f64>) -> f64 {
    let mut bphi = Mat::<f64>::zeros(phi.nrows(), phi.ncols());
    p.apply_b(bphi.as_mut(), phi.as_ref());
    let g = phi.transpose() * &bphi;
    let mut e: f64 = 0.0;
    for i in 0..g.nrows() {
        for j in 0..g.ncols() {
            let t = if i == j { 1.0 } else { 0.0 };
            e = e.max((g[(i, j)] - t).abs());
        }
    }
    e
}

pub fn check_eigen(p: &Pencil<'_>, eig: &Eigen, tol: f64) {
    assert!(eig.values.windows(2).all(|w| w[0] <= w[1]), "not ascending");
    let res = cqhb_lanczos::backward_errors(p, &eig.values, eig.vectors.as_ref());
    let worst = res.iter().fold(0.0f64, |m, r| m.max(*r));
    assert!(worst <= tol, "backward error {worst:e} > {tol:e}");
    let orth = b_orthonormality_error(p, &eig.vectors);
    assert!(orth <= 1e-10, "B-orthonormality error {orth:e}");
}

/// Two meshes side by side (vertex indices of the second offset).
pub fn concat(a: &TriMesh, b: &TriMesh, shift: [f64; 3]) -> TriMesh {
    let mut pos = a.positions().to_vec();
    let off = pos.len() as u32;
    pos.extend(
        b.positions()
            .iter()
            .map(|p| [p[0] + shift[0], p[1] + shift[1], p[2] + shift[2]]),
    );
    let mut tri = a.triangles().to_vec();
    tri.extend(
        b.triangles()
            .iter()
            .map(|t| [t[0] + off, t[1] + off, t[2] + off]),
    );
    TriMesh::new(pos, tri).unwrap()
}
