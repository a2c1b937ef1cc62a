//! Thick restart (Krylov–Schur): Rayleigh–Ritz on the projected matrix and
//! the in-place update of the basis $V \leftarrow V Y_p$.

use faer::linalg::matmul::matmul;
use faer::prelude::{Reborrow, ReborrowMut};
use faer::{Accum, Mat, MatMut, MatRef, Par, Side};

/// Rows per chunk of the in-place product (the scratch is `ROW_CHUNK × p`).
const ROW_CHUNK: usize = 2048;

/// Ritz values of the symmetric part of `h` ordered by decreasing modulus
/// (ties by decreasing value), with the matching eigenvectors as columns.
pub(crate) fn ritz(h: MatRef<'_, f64>) -> Option<(Vec<f64>, Mat<f64>)> {
    let m = h.nrows();
    let hs = Mat::<f64>::from_fn(m, m, |i, j| 0.5 * (h[(i, j)] + h[(j, i)]));
    let eig = hs.self_adjoint_eigen(Side::Lower).ok()?;
    let theta: Vec<f64> = (0..m).map(|i| eig.S()[i]).collect();
    let mut order: Vec<usize> = (0..m).collect();
    order.sort_by(|&i, &j| {
        theta[j]
            .abs()
            .total_cmp(&theta[i].abs())
            .then(theta[j].total_cmp(&theta[i]))
    });
    let u = eig.U();
    let y = Mat::<f64>::from_fn(m, m, |i, j| u[(i, order[j])]);
    Some((order.iter().map(|&i| theta[i]).collect(), y))
}

/// `v[:, 0..p]` ← `v` · `y` for `v` of `m` columns and `y` of shape `m × p`,
/// `p ≤ m`, in place, by row chunks (each chunk a BLAS-3 product).
pub(crate) fn multiply_in_place(v: MatMut<'_, f64>, y: MatRef<'_, f64>, par: Par) {
    let mut tmp = Mat::<f64>::zeros(ROW_CHUNK.min(v.nrows()).max(1), y.ncols());
    multiply_in_place_with(v, y, tmp.as_mut(), par);
}

/// [`multiply_in_place`] with caller-provided scratch: chunks of
/// `tmp.nrows()` rows, `tmp` having at least `y.ncols()` columns.
pub(crate) fn multiply_in_place_with(
    v: MatMut<'_, f64>,
    y: MatRef<'_, f64>,
    tmp: MatMut<'_, f64>,
    par: Par,
) {
    let mut v = v;
    let (n, p) = (v.nrows(), y.ncols());
    let chunk = tmp.nrows().max(1);
    let mut tmp = tmp.subcols_mut(0, p);
    let mut r0 = 0;
    while r0 < n {
        let rows = chunk.min(n - r0);
        let mut t = tmp.rb_mut().subrows_mut(0, rows);
        matmul(
            t.rb_mut(),
            Accum::Replace,
            v.rb().subrows(r0, rows),
            y,
            1.0,
            par,
        );
        v.rb_mut()
            .subrows_mut(r0, rows)
            .subcols_mut(0, p)
            .copy_from(t.rb());
        r0 += rows;
    }
}
