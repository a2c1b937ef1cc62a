//! Allocation-free kernels of the line-search methods on *flat* tangent
//! vectors: one `Vec<f64>` holding every factor column-major, factor after
//! factor ([`Layout`]). Points stay `Mat<f64>` (the [`Cost`](crate::Cost)
//! interface); all scratch is allocated once per run ([`Scratch`]).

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

pub(crate) use crate::vector::{axpy, axpy_dot, dot, dot3, scale};

/// Whether every entry is finite.
pub(crate) fn all_finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// Per-factor scratch of the projection and the retraction.
#[derive(Debug)]
pub(crate) struct Scratch {
    /// $p\times p$ per factor.
    small: Vec<Mat<f64>>,
}

impl Scratch {
    pub(crate) fn new(layout: &Layout) -> Self {
        Self {
            small: layout
                .shapes
                .iter()
                .map(|&(_, c)| Mat::zeros(c, c))
                .collect(),
        }
    }
}

/// $v \leftarrow \Pi_x(v)$ factor-wise: $V_s \leftarrow V_s - X_s\operatorname{sym}(X_s^\top V_s)$.
pub(crate) fn project(layout: &Layout, x: &[Mat<f64>], v: &mut [f64], scratch: &mut Scratch) {
    for (s, a) in x.iter().enumerate() {
        let sym = &mut scratch.small[s];
        matmul(
            sym.as_mut(),
            Accum::Replace,
            a.as_ref().transpose(),
            layout.factor(v, s),
            1.0,
            Par::Seq,
        );
        symmetrize(sym);
        matmul(
            layout.factor_mut(v, s),
            Accum::Add,
            a.as_ref(),
            sym.as_ref(),
            -1.0,
            Par::Seq,
        );
    }
}

/// $S \leftarrow (S + S^\top)/2$ for a square `s`.
fn symmetrize(s: &mut Mat<f64>) {
    let p = s.nrows();
    for j in 0..p {
        for i in 0..j {
            let m = 0.5 * (s[(i, j)] + s[(j, i)]);
            s[(i, j)] = m;
            s[(j, i)] = m;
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
            let (yj, aj) = (y.col_as_slice_mut(j), a.col_as_slice(j));
            let dj = &d[layout.offsets[s] + j * r..layout.offsets[s] + (j + 1) * r];
            for ((y, a), d) in yj.iter_mut().zip(aj).zip(dj) {
                *y = a + t * d;
                finite &= y.is_finite();
            }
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
/// with positive diagonal does not change it).
fn cholesky_qr_in_place(y: &mut Mat<f64>, l: &mut Mat<f64>) -> bool {
    for _ in 0..2 {
        matmul(
            l.as_mut(),
            Accum::Replace,
            y.as_ref().transpose(),
            y.as_ref(),
            1.0,
            Par::Seq,
        );
        let p = l.nrows();
        let (mut min_pivot, mut max_pivot) = (f64::INFINITY, 0.0_f64);
        // In-place lower Cholesky (the upper triangle is zeroed).
        for j in 0..p {
            let mut d = l[(j, j)];
            for k in 0..j {
                d -= l[(j, k)] * l[(j, k)];
            }
            if !(d > 0.0 && d.is_finite()) {
                return false;
            }
            let d = d.sqrt();
            max_pivot = max_pivot.max(d);
            min_pivot = min_pivot.min(d);
            if d < CHOLQR_MIN_PIVOT_RATIO * max_pivot {
                return false;
            }
            l[(j, j)] = d;
            let inv = 1.0 / d;
            for i in j + 1..p {
                let mut v = l[(i, j)];
                for k in 0..j {
                    v -= l[(i, k)] * l[(j, k)];
                }
                l[(i, j)] = v * inv;
                l[(j, i)] = 0.0;
            }
        }
        // Y Lᵀ⁻¹: solve L Yᵀ_new = Yᵀ.
        faer::linalg::triangular_solve::solve_lower_triangular_in_place(
            l.as_ref(),
            y.as_mut().transpose_mut(),
            Par::Seq,
        );
        if min_pivot >= ONE_PASS_PIVOT_RATIO * max_pivot {
            return true;
        }
    }
    true
}
