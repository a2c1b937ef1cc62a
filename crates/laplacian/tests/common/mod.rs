//! Shared test support: an independent naive reference Laplacian, dense
//! conversions and comparisons.
#![allow(dead_code)]

use std::collections::BTreeMap;

use cqhb_mesh::TriMesh;
use faer::Mat;
use faer::sparse::SparseColMat;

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

/// The naive reference stiffness, written independently of the crate:
/// angles by `atan2(|u × v|, u · v)` per corner, cotangent as `1 / tan`,
/// triplets accumulated in a `BTreeMap`. Faces repeating a vertex are skipped.
pub fn reference_stiffness(mesh: &TriMesh) -> BTreeMap<(usize, usize), f64> {
    let p = mesh.positions();
    let mut w: BTreeMap<(usize, usize), f64> = BTreeMap::new();
    for v in 0..mesh.n_vertices() {
        w.insert((v, v), 0.0);
    }
    for t in mesh.triangles() {
        let t = t.map(|v| v as usize);
        if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] {
            continue;
        }
        for k in 0..3 {
            let (o, i, j) = (t[k], t[(k + 1) % 3], t[(k + 2) % 3]);
            let u = sub(p[i], p[o]);
            let v = sub(p[j], p[o]);
            let angle = norm(cross(u, v)).atan2(dot(u, v));
            let cot = 1.0 / angle.tan();
            let wij = -0.5 * cot;
            *w.entry((i, j)).or_insert(0.0) += wij;
            *w.entry((j, i)).or_insert(0.0) += wij;
            *w.entry((i, i)).or_insert(0.0) -= wij;
            *w.entry((j, j)).or_insert(0.0) -= wij;
        }
    }
    w
}

/// The naive barycentric mass: a third of each face's area (Heron's formula
/// from the three side lengths, independent of the crate's cross product).
pub fn reference_barycentric(mesh: &TriMesh) -> Vec<f64> {
    let p = mesh.positions();
    let mut d = vec![0.0; mesh.n_vertices()];
    for t in mesh.triangles() {
        let t = t.map(|v| v as usize);
        if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] {
            continue;
        }
        let a = norm(sub(p[t[1]], p[t[2]]));
        let b = norm(sub(p[t[2]], p[t[0]]));
        let c = norm(sub(p[t[0]], p[t[1]]));
        let s = 0.5 * (a + b + c);
        let area = (s * (s - a) * (s - b) * (s - c)).max(0.0).sqrt();
        for &v in &t {
            d[v] += area / 3.0;
        }
    }
    d
}

/// Compares two sparse matrices given as maps entrywise: every key of either
/// must be in the other (a missing key counts as 0) and
/// `|a − b| ≤ tol · max(|a_ii|, |a_jj|, tiny)`, a tolerance relative to the
/// local scale of the operator (entries that cancel to ~0 are compared with
/// the scale of their row, not with themselves). Returns the worst ratio.
pub fn compare_local(
    a: &BTreeMap<(usize, usize), f64>,
    b: &BTreeMap<(usize, usize), f64>,
    tol: f64,
) -> f64 {
    let diag =
        |m: &BTreeMap<(usize, usize), f64>, i: usize| m.get(&(i, i)).copied().unwrap_or(0.0).abs();
    let mut worst: f64 = 0.0;
    for (&(i, j), &x) in a.iter().chain(b.iter()) {
        let va = a.get(&(i, j)).copied().unwrap_or(0.0);
        let vb = b.get(&(i, j)).copied().unwrap_or(0.0);
        let scale = diag(a, i).max(diag(a, j)).max(1e-300);
        let ratio = (va - vb).abs() / scale;
        assert!(
            ratio <= tol,
            "entry ({i}, {j}): {va} vs {vb} (scale {scale}, ratio {ratio:e}); x = {x}"
        );
        worst = worst.max(ratio);
    }
    worst
}

/// Whether the stored pattern is structurally and bitwise symmetric.
pub fn assert_bitwise_symmetric(m: &SparseColMat<usize, f64>) {
    let e = entries(m);
    for (&(i, j), &v) in &e {
        let t = e
            .get(&(j, i))
            .unwrap_or_else(|| panic!("({j}, {i}) missing"));
        assert_eq!(
            v.to_bits(),
            t.to_bits(),
            "W[{i},{j}] = {v} but W[{j},{i}] = {t}"
        );
    }
}

/// Largest absolute entry.
pub fn max_abs(m: &SparseColMat<usize, f64>) -> f64 {
    m.val().iter().fold(0.0f64, |a, v| a.max(v.abs()))
}

/// `m x` for a sparse matrix.
pub fn mul(m: &SparseColMat<usize, f64>, x: &[f64]) -> Vec<f64> {
    let mut y = vec![0.0; m.nrows()];
    for (c, &xc) in x.iter().enumerate().take(m.ncols()) {
        for (&r, &v) in m.row_idx_of_col_raw(c).iter().zip(m.val_of_col(c)) {
            y[r] += v * xc;
        }
    }
    y
}

/// Asserts `W 1 = 0` to `tol · max|w|`.
pub fn assert_null_space(m: &SparseColMat<usize, f64>, tol: f64) {
    let y = mul(m, &vec![1.0; m.ncols()]);
    let scale = max_abs(m);
    for (i, v) in y.iter().enumerate() {
        assert!(
            v.abs() <= tol * scale,
            "(W 1)_{i} = {v:e}, ‖W‖max = {scale}"
        );
    }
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

/// Ascending eigenvalues of a symmetric dense matrix.
pub fn eigenvalues(m: &Mat<f64>) -> Vec<f64> {
    m.self_adjoint_eigenvalues(faer::Side::Lower)
        .expect("dense eigenvalues")
}

/// Asserts all eigenvalues of `W` are `≥ −tol · max|w|`.
pub fn assert_psd(m: &SparseColMat<usize, f64>, tol: f64) {
    let ev = eigenvalues(&dense(m));
    let scale = max_abs(m);
    assert!(
        ev[0] >= -tol * scale,
        "smallest eigenvalue {:e} (scale {scale})",
        ev[0]
    );
}

/// Ascending generalized eigenvalues of `W φ = λ diag(d) φ` (all `d > 0`):
/// the eigenvalues of `D^{-1/2} W D^{-1/2}`.
pub fn generalized_eigenvalues(w: &SparseColMat<usize, f64>, d: &[f64]) -> Vec<f64> {
    let mut a = dense(w);
    let s: Vec<f64> = d.iter().map(|x| 1.0 / x.sqrt()).collect();
    for c in 0..a.ncols() {
        for r in 0..a.nrows() {
            a[(r, c)] *= s[r] * s[c];
        }
    }
    eigenvalues(&a)
}

/// Loads a mesh of the shared data, relative to the data folder.
pub fn load(dir: &std::path::Path, rel: &str) -> TriMesh {
    cqhb_mesh::read_path(dir.join(rel), None).unwrap_or_else(|e| panic!("{rel}: {e}"))
}

/// Unique undirected edges of a mesh (of faces with distinct vertices).
pub fn n_edges(mesh: &TriMesh) -> usize {
    cqhb_mesh::topology::Topology::new(mesh).edges().len()
}

/// A mesh scaled uniformly by `s`.
pub fn scaled(mesh: &TriMesh, s: f64) -> TriMesh {
    mesh.with_positions(mesh.positions().iter().map(|p| p.map(|x| x * s)).collect())
        .unwrap()
}

/// A mesh with every vertex mapped by `f`.
pub fn mapped(mesh: &TriMesh, f: impl Fn([f64; 3]) -> [f64; 3]) -> TriMesh {
    mesh.with_positions(mesh.positions().iter().map(|&p| f(p)).collect())
        .unwrap()
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}
