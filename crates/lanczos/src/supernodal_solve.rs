//! The block solve $X \leftarrow (L D L^\top)^{-1} X$ with faer's
//! supernodal factor, right-hand sides interleaved by rows.
//!
//! faer's own solve keeps $X$ column-major: every supernode costs a
//! triangular-solve call, a product into a temporary and a scatter whose
//! row indices touch one cache line *per right-hand side*. Most supernodes
//! of a mesh Laplacian have 1–4 columns (11,442 supernodes for 40,962
//! unknowns), so those per-call costs and the strided scatter dominate:
//! the 8-column solve runs at 5–8 GFLOP/s. Here the right-hand sides are
//! gathered eight at a time into rows of a row-major buffer (one row = 64
//! bytes = one cache line; [`crate::rows`]), and each stored value
//! $l_{ij}$ of the factor costs one fused multiply-add of two such rows.
//! Each row below a supernode is loaded and stored once per group of up to
//! [`GROUP`] of the supernode's columns in the forward sweep, and read
//! once per group into as many accumulators in the backward sweep; the
//! fill-reducing permutation (and a diagonal scaling) are applied by the
//! gather and scatter. The vector width is chosen at run time by `pulp`,
//! faer's SIMD layer (safe code).
//!
//! Same arithmetic as the textbook triangular solves: forward
//! $y_i \mathrel{-}= l_{ij}\,y_j$ for $i > j$ in increasing $j$, then
//! $z = D^{-1} y$, then backward $x_j = z_j - \sum_{i>j} l_{ij} x_i$ in
//! decreasing $j$ (the sums grouped by supernode); deterministic.

use faer::MatMut;
use faer::prelude::{Reborrow, ReborrowMut};
use faer::sparse::linalg::cholesky::supernodal::SymbolicSupernodalCholesky;
use faer::traits::pulp::{Arch, Simd, WithSimd};

pub(crate) use crate::rows::WIDTH;
use crate::rows::{Row, axpy, gather, scale, scatter};

/// Columns of a supernode applied together to each row below it (4 and 8
/// are equally fast).
const GROUP: usize = 8;

/// `x` ← $P^\top (L D L^\top)^{-1} P S$ `x` ($S = \operatorname{diag}$(`scale`),
/// or $I$) for the supernodal factor given
/// by `symbolic` and `values` (faer's layout) of the matrix permuted by the
/// fill-reducing ordering, `perm` its forward array (row `i` of the
/// permuted system is row `perm[i]` of `x`; `None`: identity), in groups
/// of [`WIDTH`] columns (the last group padded with zeros). `buf` is
/// scratch, resized to $n$ rows.
pub(crate) fn solve_in_place(
    symbolic: &SymbolicSupernodalCholesky<usize>,
    values: &[f64],
    perm: Option<&[usize]>,
    scale: Option<&[f64]>,
    x: MatMut<'_, f64>,
    buf: &mut Vec<Row>,
) {
    let mut x = x;
    let n = x.nrows();
    buf.clear();
    buf.resize(n, [0.0; WIDTH]);
    let mut c0 = 0;
    while c0 < x.ncols() {
        let w = WIDTH.min(x.ncols() - c0);
        gather(x.rb().subcols(c0, w), perm, scale, buf);
        Arch::new().dispatch(Sweep {
            symbolic,
            values,
            rows: buf.as_mut_slice(),
        });
        scatter(buf, perm, x.rb_mut().subcols_mut(c0, w));
        c0 += w;
    }
}

struct Sweep<'a> {
    symbolic: &'a SymbolicSupernodalCholesky<usize>,
    values: &'a [f64],
    rows: &'a mut [Row],
}

impl WithSimd for Sweep<'_> {
    type Output = ();

    #[inline(always)]
    fn with_simd<S: Simd>(self, simd: S) -> Self::Output {
        let Sweep {
            symbolic,
            values,
            rows,
        } = self;
        let begin = symbolic.supernode_begin();
        let end = symbolic.supernode_end();
        let pat_ptr = symbolic.col_ptr_for_row_idx();
        let val_ptr = symbolic.col_ptr_for_val();
        let row_idx = symbolic.row_idx();
        let ns = symbolic.n_supernodes();
        // Supernode `s`: columns `begin[s]..end[s]` (c of them), stored as a
        // column-major (c + p) × c block at `val_ptr[s]`, the p rows below
        // the diagonal block listed in `row_idx[pat_ptr[s]..pat_ptr[s+1]]`.
        // Forward: the dense unit-lower triangle of the supernode, then the
        // rows below it (each loaded and stored once per group of up to
        // GROUP columns), then D⁻¹ on the supernode's rows.
        for s in 0..ns {
            let (start, c) = (begin[s], end[s] - begin[s]);
            let pattern = &row_idx[pat_ptr[s]..pat_ptr[s + 1]];
            let h = c + pattern.len();
            let block = &values[val_ptr[s]..val_ptr[s] + h * c];
            for j in 0..c {
                let col = &block[j * h..j * h + c];
                let xj = rows[start + j];
                for i in j + 1..c {
                    axpy(simd, &mut rows[start + i], -col[i], &xj);
                }
            }
            let mut j0 = 0;
            while j0 < c {
                let g = (c - j0).min(GROUP);
                let ys: [Row; GROUP] = std::array::from_fn(|t| {
                    if t < g {
                        rows[start + j0 + t]
                    } else {
                        [0.0; WIDTH]
                    }
                });
                let cols: [&[f64]; GROUP] = std::array::from_fn(|t| {
                    let jj = j0 + t.min(g - 1);
                    &block[jj * h + c..(jj + 1) * h]
                });
                for (q, &r) in pattern.iter().enumerate() {
                    let mut acc = rows[r];
                    for t in 0..g {
                        axpy(simd, &mut acc, -cols[t][q], &ys[t]);
                    }
                    rows[r] = acc;
                }
                j0 += g;
            }
            for j in 0..c {
                scale(simd, &mut rows[start + j], block[j * h + j].recip());
            }
        }
        // Backward with Lᵀ: the rows below the supernode (final) into up to
        // GROUP accumulators at a time, then the transposed triangle.
        for s in (0..ns).rev() {
            let (start, c) = (begin[s], end[s] - begin[s]);
            let pattern = &row_idx[pat_ptr[s]..pat_ptr[s + 1]];
            let h = c + pattern.len();
            let block = &values[val_ptr[s]..val_ptr[s] + h * c];
            let mut j0 = 0;
            while j0 < c {
                let g = (c - j0).min(GROUP);
                let cols: [&[f64]; GROUP] = std::array::from_fn(|t| {
                    let jj = j0 + t.min(g - 1);
                    &block[jj * h + c..(jj + 1) * h]
                });
                let mut accs = [[0.0; WIDTH]; GROUP];
                for (q, &r) in pattern.iter().enumerate() {
                    let xr = &rows[r];
                    for t in 0..g {
                        axpy(simd, &mut accs[t], -cols[t][q], xr);
                    }
                }
                for t in 0..g {
                    axpy(simd, &mut rows[start + j0 + t], 1.0, &accs[t]);
                }
                j0 += g;
            }
            for j in (0..c).rev() {
                let col = &block[j * h..j * h + c];
                let mut acc = rows[start + j];
                for i in j + 1..c {
                    axpy(simd, &mut acc, -col[i], &rows[start + i]);
                }
                rows[start + j] = acc;
            }
        }
    }
}
