//! Right-hand sides interleaved by rows: blocks of [`WIDTH`] columns of a
//! column-major matrix gathered into rows of a row-major buffer (one row =
//! 64 bytes = one cache line), for the sparse kernels whose row indices
//! are scattered (the supernodal solve, sparse products). One indexed
//! access then touches one cache line instead of one per column, and each
//! stored value costs one SIMD fused multiply-add of a row.

use faer::prelude::ReborrowMut;
use faer::traits::pulp::Simd;
use faer::{MatMut, MatRef};

/// Columns per row of the interleaved buffer.
pub(crate) const WIDTH: usize = 8;

/// One row of the interleaved buffer.
pub(crate) type Row = [f64; WIDTH];

/// Row `i` of `buf` ← row `perm[i]` (or `i`) of `x`, times
/// `scale[perm[i]]` when given (at most [`WIDTH`] columns; the rest of
/// each row zeroed).
pub(crate) fn gather(
    x: MatRef<'_, f64>,
    perm: Option<&[usize]>,
    scale: Option<&[f64]>,
    buf: &mut [Row],
) {
    for j in 0..x.ncols() {
        let col = x.col(j);
        match (perm, scale) {
            (Some(p), Some(d)) => {
                for (row, &src) in buf.iter_mut().zip(p) {
                    row[j] = d[src] * col[src];
                }
            }
            (Some(p), None) => {
                for (row, &src) in buf.iter_mut().zip(p) {
                    row[j] = col[src];
                }
            }
            (None, Some(d)) => {
                for (i, row) in buf.iter_mut().enumerate() {
                    row[j] = d[i] * col[i];
                }
            }
            (None, None) => {
                for (i, row) in buf.iter_mut().enumerate() {
                    row[j] = col[i];
                }
            }
        }
    }
    for row in buf.iter_mut() {
        row[x.ncols()..].fill(0.0);
    }
}

/// Row `perm[i]` (or `i`) of `x` ← row `i` of `buf`.
pub(crate) fn scatter(buf: &[Row], perm: Option<&[usize]>, x: MatMut<'_, f64>) {
    let mut x = x;
    for j in 0..x.ncols() {
        let mut col = x.rb_mut().col_mut(j);
        match perm {
            Some(p) => {
                for (row, &dst) in buf.iter().zip(p) {
                    col[dst] = row[j];
                }
            }
            None => {
                for (i, row) in buf.iter().enumerate() {
                    col[i] = row[j];
                }
            }
        }
    }
}

/// `y` ← `y` + a `x` on one row.
#[inline(always)]
pub(crate) fn axpy<S: Simd>(simd: S, y: &mut Row, a: f64, x: &Row) {
    let (yv, yt) = S::as_mut_simd_f64s(y);
    let (xv, xt) = S::as_simd_f64s(x);
    let av = simd.splat_f64s(a);
    for (y, x) in yv.iter_mut().zip(xv) {
        *y = simd.mul_add_f64s(av, *x, *y);
    }
    for (y, x) in yt.iter_mut().zip(xt) {
        *y = a.mul_add(*x, *y);
    }
}

/// `y` ← a `y` on one row.
#[inline(always)]
pub(crate) fn scale<S: Simd>(simd: S, y: &mut Row, a: f64) {
    let (yv, yt) = S::as_mut_simd_f64s(y);
    let av = simd.splat_f64s(a);
    for y in yv.iter_mut() {
        *y = simd.mul_f64s(av, *y);
    }
    for y in yt.iter_mut() {
        *y *= a;
    }
}
