//! Right-hand sides interleaved by rows: blocks of [`WIDTH`] columns of a
//! column-major matrix gathered into rows of a row-major buffer (one row =
//! 64 bytes = one cache line), for the sparse kernels whose row indices
//! are scattered (the supernodal solve, sparse products). One indexed
//! access then touches one cache line instead of one per column, and each
//! stored value costs one SIMD fused multiply-add of a row.

use faer::prelude::{Reborrow, ReborrowMut};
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
    let w = x.ncols();
    let cols: Option<Vec<&[f64]>> = (0..w)
        .map(|j| x.col(j).try_as_col_major().map(|c| c.as_slice()))
        .collect();
    let Some(cols) = cols else {
        // Strided columns (not produced by this crate): element by element.
        for (i, row) in buf.iter_mut().enumerate() {
            let src = perm.map_or(i, |p| p[i]);
            let s = scale.map_or(1.0, |d| d[src]);
            for (j, r) in row.iter_mut().enumerate() {
                *r = if j < w { s * x[(src, j)] } else { 0.0 };
            }
        }
        return;
    };
    // Row by row: each row of `buf` (one cache line) written once.
    for (i, row) in buf.iter_mut().enumerate() {
        let src = perm.map_or(i, |p| p[i]);
        let s = scale.map_or(1.0, |d| d[src]);
        for (r, c) in row.iter_mut().zip(&cols) {
            *r = s * c[src];
        }
        row[w..].fill(0.0);
    }
}

/// Row `perm[i]` (or `i`) of `x` ← row `i` of `buf`.
pub(crate) fn scatter(buf: &[Row], perm: Option<&[usize]>, x: MatMut<'_, f64>) {
    let mut x = x;
    let w = x.ncols();
    if (0..w).any(|j| x.rb().col(j).try_as_col_major().is_none()) {
        for (i, row) in buf.iter().enumerate() {
            let dst = perm.map_or(i, |p| p[i]);
            for j in 0..w {
                x[(dst, j)] = row[j];
            }
        }
        return;
    }
    let mut cols: Vec<&mut [f64]> = x
        .rb_mut()
        .col_iter_mut()
        .filter_map(|c| c.try_as_col_major_mut().map(|c| c.as_slice_mut()))
        .collect();
    for (i, row) in buf.iter().enumerate() {
        let dst = perm.map_or(i, |p| p[i]);
        for (c, r) in cols.iter_mut().zip(row) {
            c[dst] = *r;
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
