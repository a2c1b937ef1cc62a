//! The optimizers' *flat* tangent vectors: one `Vec<f64>` holding every
//! factor column-major, factor after factor ([`Layout`]), and the
//! allocation-free tangent projection and QR retraction on them. Points stay
//! `Mat<f64>` (the [`Cost`](crate::Cost) interface); all scratch is
//! allocated once per run ([`Scratch`]). The vector operations are the SIMD
//! kernels of [`super::vector`], re-exported here.

use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, MatMut, MatRef, Par};

use crate::manifold::{ManifoldError, Retraction, StiefelProduct};

/// Where each factor lives in a flat vector.
#[derive(Clone, Debug)]
pub(crate) struct Layout {
    /// `(rows, cols)` per factor.
    shapes: Vec<(usize, usize)>,
    /// Start of each factor, plus the total length at the end.
    offsets: Vec<usize>,
}

impl Layout {
    pub(crate) fn new(manifold: &StiefelProduct) -> Self {
        let shapes: Vec<(usize, usize)> = manifold
            .factors()
            .iter()
            .map(|f| (f.rows(), f.cols()))
            .collect();
        let mut offsets = Vec::with_capacity(shapes.len() + 1);
        let mut n = 0;
        for &(r, c) in &shapes {
            offsets.push(n);
            n += r * c;
        }
        offsets.push(n);
        Self { shapes, offsets }
    }

    /// Total length of a flat vector.
    pub(crate) fn len(&self) -> usize {
        self.offsets[self.offsets.len() - 1]
    }

    /// The zero vector.
    pub(crate) fn zeros(&self) -> Vec<f64> {
        vec![0.0; self.len()]
    }

    /// Factor `s` of `v` as a matrix view.
    pub(crate) fn factor<'a>(&self, v: &'a [f64], s: usize) -> MatRef<'a, f64> {
        let (r, c) = self.shapes[s];
        MatRef::from_column_major_slice(&v[self.offsets[s]..self.offsets[s + 1]], r, c)
    }

    /// Factor `s` of `v` as a mutable matrix view.
    pub(crate) fn factor_mut<'a>(&self, v: &'a mut [f64], s: usize) -> MatMut<'a, f64> {
        let (r, c) = self.shapes[s];
        MatMut::from_column_major_slice_mut(&mut v[self.offsets[s]..self.offsets[s + 1]], r, c)
    }

    /// Copies the matrices `m` into the flat `out`.
    pub(crate) fn gather(&self, m: &[Mat<f64>], out: &mut [f64]) {
        for (s, a) in m.iter().enumerate() {
            let (r, c) = self.shapes[s];
            let base = self.offsets[s];
            for j in 0..c {
                out[base + j * r..base + (j + 1) * r].copy_from_slice(a.col_as_slice(j));
            }
        }
    }

    /// Matrices of the shapes of the factors, zero.
    pub(crate) fn zero_mats(&self) -> Vec<Mat<f64>> {
        self.shapes.iter().map(|&(r, c)| Mat::zeros(r, c)).collect()
    }
}

pub(crate) use super::vector::{all_finite, axpy, axpy_dot, dot, dot3, scale};

/// Per-factor scratch of the projection and the retraction.
#[derive(Debug)]
pub(crate) struct Scratch {
    /// $p\times p$ per factor, column-major and contiguous (so that the
    /// small scalar loops index a plain slice).
    small: Vec<Vec<f64>>,
    /// $X_s^\top$ per factor ($p\times n$) of the point set by
    /// [`Scratch::set_point`], for [`project_at_point`].
    transposed: Vec<Mat<f64>>,
}

impl Scratch {
    pub(crate) fn new(layout: &Layout) -> Self {
        Self {
            small: layout
                .shapes
                .iter()
                .map(|&(_, c)| vec![0.0; c * c])
                .collect(),
            transposed: layout
                .shapes
                .iter()
                .map(|&(r, c)| Mat::zeros(c, r))
                .collect(),
        }
    }

    /// Stores $X_s^\top$ of `x` for [`project_at_point`].
    pub(crate) fn set_point(&mut self, x: &[Mat<f64>]) {
        for (t, a) in self.transposed.iter_mut().zip(x) {
            t.copy_from(a.transpose());
        }
    }
}

/// $v \leftarrow \Pi_x(v)$ factor-wise: $V_s \leftarrow V_s - X_s\operatorname{sym}(X_s^\top V_s)$.
pub(crate) fn project(layout: &Layout, x: &[Mat<f64>], v: &mut [f64], scratch: &mut Scratch) {
    project_with(
        layout,
        x,
        |s| x[s].as_ref().transpose(),
        v,
        &mut scratch.small,
    );
}

/// [`project`] at the point last given to [`Scratch::set_point`] (`x`):
/// the same operation with $X_s^\top V_s$ formed from the stored
/// transposes, which faer multiplies faster than a transposed view (by
/// about a quarter at the paper's sizes).
pub(crate) fn project_at_point(
    layout: &Layout,
    x: &[Mat<f64>],
    v: &mut [f64],
    scratch: &mut Scratch,
) {
    let Scratch {
        small, transposed, ..
    } = scratch;
    project_with(layout, x, |s| transposed[s].as_ref(), v, small);
}

/// The projection with $X_s^\top$ given by `xt` (a view of $X_s$ or a
/// stored transpose) and the $p\times p$ buffers `small`.
fn project_with<'t>(
    layout: &Layout,
    x: &[Mat<f64>],
    xt: impl Fn(usize) -> MatRef<'t, f64>,
    v: &mut [f64],
    small: &mut [Vec<f64>],
) {
    for (s, a) in x.iter().enumerate() {
        let p = a.ncols();
        let sym = &mut small[s];
        matmul(
            MatMut::from_column_major_slice_mut(sym, p, p),
            Accum::Replace,
            xt(s),
            layout.factor(v, s),
            1.0,
            Par::Seq,
        );
        symmetrize(sym, p);
        matmul(
            layout.factor_mut(v, s),
            Accum::Add,
            a.as_ref(),
            MatRef::from_column_major_slice(sym, p, p),
            -1.0,
            Par::Seq,
        );
    }
}

/// $S \leftarrow (S + S^\top)/2$ for the column-major $p\times p$ `s`.
fn symmetrize(s: &mut [f64], p: usize) {
    for j in 1..p {
        // Column j (rows 0..j) against row j of the columns before it.
        let (left, right) = s.split_at_mut(j * p);
        for (i, u) in right[..j].iter_mut().enumerate() {
            let l = &mut left[i * p + j];
            let m = 0.5 * (*u + *l);
            *u = m;
            *l = m;
        }
    }
}

/// Ratio of the smallest to the largest Cholesky pivot of $Y^\top Y$ (that
/// is, $1/\kappa(Y)$) above which one Cholesky QR pass is orthonormal to
/// rounding: its loss of orthogonality is $O(\epsilon\kappa(Y)^2)$.
const ONE_PASS_PIVOT_RATIO: f64 = 0.5;

/// Below this ratio ($\kappa(Y) > 10^6$) Cholesky QR gives up and the
/// Householder QR runs instead.
const CHOLQR_MIN_PIVOT_RATIO: f64 = 1e-6;

/// `out` $= R_x(t d)$ factor-wise, with no allocation for the QR
/// retraction in the usual case (Cholesky QR, once when $Y = X + td$ is well
/// conditioned, else twice; Householder QR when it is ill-conditioned).
#[allow(clippy::too_many_arguments)]
pub(crate) fn retract(
    layout: &Layout,
    manifold: &StiefelProduct,
    x: &[Mat<f64>],
    d: &[f64],
    t: f64,
    retraction: Retraction,
    out: &mut [Mat<f64>],
    scratch: &mut Scratch,
) -> Result<(), ManifoldError> {
    for (s, (a, y)) in x.iter().zip(out.iter_mut()).enumerate() {
        let ds = layout.factor(d, s);
        let (r, c) = layout.shapes[s];
        let mut finite = true;
        for j in 0..c {
            let dj = &d[layout.offsets[s] + j * r..layout.offsets[s] + (j + 1) * r];
            finite &= super::vector::add_scaled(y.col_as_slice_mut(j), a.col_as_slice(j), t, dj);
        }
        if !finite {
            return Err(ManifoldError::NonFinite);
        }
        match retraction {
            Retraction::Qr => {
                if !cholesky_qr_in_place(y, &mut scratch.small[s]) {
                    let q = crate::manifold::qr_positive(y.as_ref());
                    y.as_mut().copy_from(q.as_ref());
                }
            }
            Retraction::Polar => {
                let q = manifold.factors()[s].retract(a.as_ref(), ds, t, Retraction::Polar)?;
                y.as_mut().copy_from(q.as_ref());
            }
        }
        let mut finite = true;
        for j in 0..c {
            finite &= all_finite(y.col_as_slice(j));
        }
        if !finite {
            return Err(ManifoldError::NonFinite);
        }
    }
    Ok(())
}

/// $Y \leftarrow \mathrm{qf}(Y)$ by Cholesky QR: $Y^\top Y = LL^\top$,
/// $Y \leftarrow YL^{-\top}$, repeated once when the first pass was not
/// well conditioned. `false` (with `y` unchanged only if the first pass
/// failed) when $Y$ is too ill-conditioned; the caller then uses Householder
/// QR on the *current* `y` (the same Q factor: a triangular transformation
/// with positive diagonal does not change it). `l` is $p\times p$
/// column-major scratch.
fn cholesky_qr_in_place(y: &mut Mat<f64>, l: &mut [f64]) -> bool {
    let p = y.ncols();
    for _ in 0..2 {
        matmul(
            MatMut::from_column_major_slice_mut(l, p, p),
            Accum::Replace,
            y.as_ref().transpose(),
            y.as_ref(),
            1.0,
            Par::Seq,
        );
        let Some((min_pivot, max_pivot)) = cholesky_in_place(l, p) else {
            return false;
        };
        // Y Lᵀ⁻¹: solve L Yᵀ_new = Yᵀ.
        faer::linalg::triangular_solve::solve_lower_triangular_in_place(
            MatRef::from_column_major_slice(l, p, p),
            y.as_mut().transpose_mut(),
            Par::Seq,
        );
        if min_pivot >= ONE_PASS_PIVOT_RATIO * max_pivot {
            return true;
        }
    }
    true
}

/// In-place lower Cholesky factor $L$ of the column-major $p\times p$ `l`
/// (its lower triangle is read; the upper triangle is zeroed), column by
/// column with the trailing update on contiguous column slices (the same
/// operations in the same order as the textbook row-oriented loop, so the
/// same rounding). Returns the smallest and largest pivot, or `None` when a
/// pivot is not positive and finite or falls below
/// [`CHOLQR_MIN_PIVOT_RATIO`] times the largest one so far.
fn cholesky_in_place(l: &mut [f64], p: usize) -> Option<(f64, f64)> {
    let (mut min_pivot, mut max_pivot) = (f64::INFINITY, 0.0_f64);
    for j in 0..p {
        let (head, tail) = l.split_at_mut((j + 1) * p);
        let col = &mut head[j * p..];
        let d = col[j];
        if !(d > 0.0 && d.is_finite()) {
            return None;
        }
        let d = d.sqrt();
        max_pivot = max_pivot.max(d);
        min_pivot = min_pivot.min(d);
        if d < CHOLQR_MIN_PIVOT_RATIO * max_pivot {
            return None;
        }
        col[..j].fill(0.0);
        col[j] = d;
        let inv = 1.0 / d;
        for v in &mut col[j + 1..] {
            *v *= inv;
        }
        for (c, next) in (j + 1..p).zip(tail.chunks_exact_mut(p)) {
            let lcj = col[c];
            for (v, lij) in next[c..].iter_mut().zip(&col[c..]) {
                *v -= lij * lcj;
            }
        }
    }
    Some((min_pivot, max_pivot))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::manifold::Stiefel;

    /// [`project_at_point`] with the stored transposes equals [`project`],
    /// and the result is tangent ($\operatorname{sym}(X^\top V) = 0$).
    #[test]
    fn projection_at_point_matches_projection() {
        let manifold = StiefelProduct::new(vec![
            Stiefel::new(9, 4).expect("shape"),
            Stiefel::new(5, 4).expect("shape"),
        ]);
        let layout = Layout::new(&manifold);
        let x: Vec<Mat<f64>> = [9, 5]
            .iter()
            .map(|&n| {
                let a = Mat::<f64>::from_fn(n, 4, |i, j| ((i * 4 + j) as f64 * 0.7).sin());
                a.qr().compute_thin_Q()
            })
            .collect();
        let v: Vec<f64> = (0..layout.len()).map(|i| (i as f64 * 0.31).cos()).collect();
        let mut scratch = Scratch::new(&layout);
        let mut expect = v.clone();
        project(&layout, &x, &mut expect, &mut scratch);
        scratch.set_point(&x);
        let mut got = v;
        project_at_point(&layout, &x, &mut got, &mut scratch);
        for (a, b) in got.iter().zip(&expect) {
            assert!((a - b).abs() <= 1e-14, "{a} vs {b}");
        }
        for (s, a) in x.iter().enumerate() {
            let xtv = a.transpose() * layout.factor(&got, s);
            for i in 0..4 {
                for j in 0..4 {
                    assert!((xtv[(i, j)] + xtv[(j, i)]).abs() <= 1e-13);
                }
            }
        }
    }
}
