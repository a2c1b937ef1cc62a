//! Small dense helpers on column-major [`Mat<f64>`] used throughout the crate.
//!
//! All products run with [`Par::Seq`]: the matrices of this crate are tiny
//! ($k' \times k$ with $k' \lesssim 100$) and threads only cost time
//! (`FAER-NOTES.md`).

use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, MatRef, Par};

/// Frobenius inner product $\langle X, Y\rangle = \operatorname{tr}(X^\top Y)$.
///
/// # Panics
///
/// If the shapes differ (a programmer error).
pub(crate) fn inner(x: MatRef<'_, f64>, y: MatRef<'_, f64>) -> f64 {
    assert_eq!((x.nrows(), x.ncols()), (y.nrows(), y.ncols()));
    let mut s = 0.0;
    for j in 0..x.ncols() {
        for i in 0..x.nrows() {
            s += x[(i, j)] * y[(i, j)];
        }
    }
    s
}

/// Squared Frobenius norm $\lVert X\rVert_F^2$.
pub(crate) fn norm2(x: MatRef<'_, f64>) -> f64 {
    inner(x, x)
}

/// $(\lVert X\rVert_F^2, \lVert Y\rVert_F^2)$, each summed in the order of
/// [`norm2`] (so bit for bit the same values), the two dependent chains of
/// additions interleaved. $X$ and $Y$ may differ in their number of columns.
pub(crate) fn norm2_pair(x: MatRef<'_, f64>, y: MatRef<'_, f64>) -> (f64, f64) {
    if x.nrows() != y.nrows() {
        return (norm2(x), norm2(y));
    }
    let (mut sx, mut sy) = (0.0, 0.0);
    let common = x.ncols().min(y.ncols());
    for j in 0..common {
        for i in 0..x.nrows() {
            let (a, b) = (x[(i, j)], y[(i, j)]);
            sx += a * a;
            sy += b * b;
        }
    }
    for j in common..x.ncols() {
        for i in 0..x.nrows() {
            sx += x[(i, j)] * x[(i, j)];
        }
    }
    for j in common..y.ncols() {
        for i in 0..y.nrows() {
            sy += y[(i, j)] * y[(i, j)];
        }
    }
    (sx, sy)
}

/// $Y \leftarrow Y + \alpha X$.
pub(crate) fn axpy(y: &mut Mat<f64>, alpha: f64, x: MatRef<'_, f64>) {
    assert_eq!((x.nrows(), x.ncols()), (y.nrows(), y.ncols()));
    for j in 0..x.ncols() {
        for i in 0..x.nrows() {
            y[(i, j)] += alpha * x[(i, j)];
        }
    }
}

/// $X^\top Y$ as a new matrix.
pub(crate) fn tmul(x: MatRef<'_, f64>, y: MatRef<'_, f64>) -> Mat<f64> {
    let mut out = Mat::zeros(x.ncols(), y.ncols());
    matmul(
        out.as_mut(),
        Accum::Replace,
        x.transpose(),
        y,
        1.0,
        Par::Seq,
    );
    out
}

/// $X Y$ as a new matrix.
pub(crate) fn mul(x: MatRef<'_, f64>, y: MatRef<'_, f64>) -> Mat<f64> {
    let mut out = Mat::zeros(x.nrows(), y.ncols());
    matmul(out.as_mut(), Accum::Replace, x, y, 1.0, Par::Seq);
    out
}

/// $\operatorname{diag}(d)\,X$: scales row $i$ of $X$ by $d_i$.
pub(crate) fn diag_mul(d: &[f64], x: MatRef<'_, f64>) -> Mat<f64> {
    assert_eq!(d.len(), x.nrows());
    Mat::from_fn(x.nrows(), x.ncols(), |i, j| d[i] * x[(i, j)])
}

/// Whether every entry is finite.
pub(crate) fn all_finite(x: MatRef<'_, f64>) -> bool {
    (0..x.ncols()).all(|j| (0..x.nrows()).all(|i| x[(i, j)].is_finite()))
}

/// $\lVert X^\top X - I\rVert_F$, the distance of $X$ from the Stiefel manifold.
pub(crate) fn orthonormality_error(x: MatRef<'_, f64>) -> f64 {
    let mut g = tmul(x, x);
    for i in 0..g.nrows() {
        g[(i, i)] -= 1.0;
    }
    norm2(g.as_ref()).sqrt()
}
