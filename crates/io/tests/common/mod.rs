//! Shared helpers of the integration tests.
#![allow(dead_code)]

use std::collections::BTreeMap;
use std::path::PathBuf;

use cqhb_lanczos::{MassMatrix, Pencil};
use cqhb_laplacian::{Laplacian, Mass, Params, assemble};
use cqhb_mesh::TriMesh;
use faer::Mat;
use faer::sparse::SparseColMat;

/// The default cotangent Laplacian of `mesh`.
pub fn laplacian(mesh: &TriMesh) -> Laplacian {
    assemble(mesh, &Params::default()).expect("assemble").0
}

/// The pencil $(W, D)$ of `lap`.
pub fn pencil(lap: &Laplacian) -> Pencil<'_> {
    let b = match &lap.mass {
        Mass::Diagonal(d) => MassMatrix::Diagonal(d),
        Mass::Full(m) => MassMatrix::Sparse(m.as_ref()),
    };
    Pencil::new(lap.stiffness.as_ref(), b).expect("pencil")
}

/// Entries of a sparse matrix keyed by (row, column).
pub fn entries(m: &SparseColMat<usize, f64>) -> BTreeMap<(usize, usize), f64> {
    let mut out = BTreeMap::new();
    for c in 0..m.ncols() {
        for (&r, &v) in m.row_idx_of_col_raw(c).iter().zip(m.val_of_col(c)) {
            out.insert((r, c), v);
        }
    }
    out
}

/// Dense copy.
pub fn dense(m: &SparseColMat<usize, f64>) -> Mat<f64> {
    let mut d = Mat::zeros(m.nrows(), m.ncols());
    for c in 0..m.ncols() {
        for (&r, &v) in m.row_idx_of_col_raw(c).iter().zip(m.val_of_col(c)) {
            d[(r, c)] = v;
        }
    }
    d
}

/// A fresh folder name under the system's temporary folder (not created).
pub fn temp_dir(tag: &str) -> PathBuf {
    std::env::temp_dir().join(format!("cqhb-io-{tag}-{}", std::process::id()))
}
