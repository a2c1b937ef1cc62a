//! The pencil $(A, B)$: a symmetric $A$ and a symmetric positive definite
//! $B$, diagonal or sparse.

use faer::prelude::ReborrowMut;
use faer::sparse::SparseColMatRef;
use faer::{MatMut, MatRef};

use crate::error::EigenError;
use crate::kernels::map_cols;
use crate::rows::{Row, WIDTH, axpy, gather, scatter};
use faer::traits::pulp::{Arch, Simd, WithSimd};

/// [`Pencil::diagonal_scale`] is the mean of $|a_{ii}|/b_{ii}$ unless the
/// mean exceeds this many times the median (outliers from degenerate
/// elements), and then the median.
pub const OUTLIER_FACTOR: f64 = 10.0;

/// The right-hand matrix $B$ of $A x = \lambda B x$ (a mass matrix).
#[derive(Debug, Clone, Copy)]
pub enum MassMatrix<'a> {
    /// $B = \operatorname{diag}(b)$, every $b_i > 0$ (a lumped mass).
    Diagonal(&'a [f64]),
    /// A sparse symmetric positive definite $B$ with **both triangles
    /// stored** (a consistent mass). Its pattern may differ from $A$'s.
    Sparse(SparseColMatRef<'a, usize, f64>),
}

/// A symmetric-definite pencil $(A, B)$, $n \times n$.
///
/// `a` must be symmetric with **both triangles stored** (the factorization
/// reads the lower one, products read all of it); `b` is symmetric positive
/// definite. [`Pencil::new`] checks shapes, finiteness and, for a diagonal
/// `b`, positivity; symmetry is the caller's promise (a cotangent Laplacian
/// is bitwise symmetric).
#[derive(Debug, Clone, Copy)]
pub struct Pencil<'a> {
    a: SparseColMatRef<'a, usize, f64>,
    b: MassMatrix<'a>,
}

impl<'a> Pencil<'a> {
    /// Checks and wraps $(A, B)$.
    ///
    /// # Errors
    /// [`EigenError::InvalidPencil`] for non-square or mismatched shapes,
    /// non-finite entries or a non-positive diagonal mass entry.
    pub fn new(a: SparseColMatRef<'a, usize, f64>, b: MassMatrix<'a>) -> Result<Self, EigenError> {
        let n = a.nrows();
        if a.ncols() != n {
            return Err(EigenError::InvalidPencil(format!(
                "A is {}×{}, not square",
                a.nrows(),
                a.ncols()
            )));
        }
        if let Some(j) = (0..n).find(|&j| a.val_of_col(j).iter().any(|v| !v.is_finite())) {
            return Err(EigenError::InvalidPencil(format!(
                "A has a non-finite entry in column {j}"
            )));
        }
        match b {
            MassMatrix::Diagonal(d) => {
                if d.len() != n {
                    return Err(EigenError::InvalidPencil(format!(
                        "A is {n}×{n} but the diagonal of B has length {}",
                        d.len()
                    )));
                }
                if let Some((i, v)) = d
                    .iter()
                    .enumerate()
                    .find(|(_, v)| !(v.is_finite() && **v > 0.0))
                {
                    return Err(EigenError::InvalidPencil(format!(
                        "B must be positive definite but B[{i},{i}] = {v}"
                    )));
                }
            }
            MassMatrix::Sparse(m) => {
                if m.nrows() != n || m.ncols() != n {
                    return Err(EigenError::InvalidPencil(format!(
                        "A is {n}×{n} but B is {}×{}",
                        m.nrows(),
                        m.ncols()
                    )));
                }
                if let Some(j) = (0..n).find(|&j| m.val_of_col(j).iter().any(|v| !v.is_finite())) {
                    return Err(EigenError::InvalidPencil(format!(
                        "B has a non-finite entry in column {j}"
                    )));
                }
            }
        }
        Ok(Pencil { a, b })
    }

    /// The size $n$.
    pub fn n(&self) -> usize {
        self.a.nrows()
    }

    /// $A$.
    pub fn a(&self) -> SparseColMatRef<'a, usize, f64> {
        self.a
    }

    /// $B$.
    pub fn b(&self) -> MassMatrix<'a> {
        self.b
    }

    /// $\lVert A \rVert_1$ (maximum absolute column sum; equals
    /// $\lVert A\rVert_\infty$ for a symmetric $A$).
    pub fn norm1_a(&self) -> f64 {
        norm1(self.a)
    }

    /// $\lVert B \rVert_1$.
    pub fn norm1_b(&self) -> f64 {
        match self.b {
            MassMatrix::Diagonal(d) => d.iter().fold(0.0, |m, v| f64::max(m, v.abs())),
            MassMatrix::Sparse(m) => norm1(m),
        }
    }

    /// A scale of the spectrum from the ratios $r_i = |a_{ii}| / b_{ii}$
    /// (for a cotangent Laplacian their mean is about half of
    /// $\lambda_{\max}$); used by [`Shift::Auto`](crate::Shift::Auto) and
    /// for the gap tolerances. It is the mean of the $r_i$ unless that
    /// exceeds [`OUTLIER_FACTOR`] times their median, and then the median.
    ///
    /// Why: on a well-shaped mesh mean and median agree within a small
    /// factor, and the mean (the historical value) is kept bit for bit; a
    /// few near-degenerate triangles (zero area, a huge $a_{ii}$ over a tiny
    /// $b_{ii}$) can inflate the mean by orders of magnitude (issue #15: 194
    /// zero-area faces of a level-4 icosphere, mean $1.9\cdot10^7$, median
    /// 744), which pushes the automatic shift so far below the wanted
    /// eigenvalues that their relative gaps vanish and nothing converges.
    /// The median ignores such outliers. Falls back to $1$ if the result is
    /// not positive and finite.
    pub fn diagonal_scale(&self) -> f64 {
        let n = self.n();
        if n == 0 {
            return 1.0;
        }
        let mut sum = 0.0;
        let mut ratios = Vec::with_capacity(n);
        for j in 0..n {
            let ajj = diag_entry(self.a, j);
            let bjj = match self.b {
                MassMatrix::Diagonal(d) => d[j],
                MassMatrix::Sparse(m) => diag_entry(m, j),
            };
            let r = if bjj > 0.0 { ajj.abs() / bjj } else { 0.0 };
            if bjj > 0.0 {
                sum += r;
            }
            ratios.push(r);
        }
        let mean = sum / n as f64;
        let mid = n / 2;
        let (_, median, _) = ratios.select_nth_unstable_by(mid, f64::total_cmp);
        let median = *median;
        let s = if mean > OUTLIER_FACTOR * median && median > 0.0 && median.is_finite() {
            median
        } else {
            mean
        };
        if s.is_finite() && s > 0.0 { s } else { 1.0 }
    }

    /// `out` ← $A x$.
    pub fn apply_a(&self, out: MatMut<'_, f64>, x: MatRef<'_, f64>) {
        spmm(out, self.a, x, 0.0, None);
    }

    /// `out` ← $B x$.
    pub fn apply_b(&self, out: MatMut<'_, f64>, x: MatRef<'_, f64>) {
        match self.b {
            MassMatrix::Diagonal(d) => map_cols(x, out, |x, o| {
                for ((o, d), x) in o.iter_mut().zip(d).zip(x) {
                    *o = d * x;
                }
            }),
            MassMatrix::Sparse(m) => spmm(out, m, x, 0.0, None),
        }
    }

    /// `out` ← $(A - \sigma B) x$.
    pub fn apply_shifted(&self, out: MatMut<'_, f64>, x: MatRef<'_, f64>, sigma: f64) {
        match self.b {
            MassMatrix::Diagonal(d) => spmm(out, self.a, x, -sigma, Some(d)),
            MassMatrix::Sparse(m) => {
                let mut out = out;
                spmm(out.rb_mut(), self.a, x, 0.0, None);
                let mut tmp = faer::Mat::<f64>::zeros(x.nrows(), x.ncols());
                spmm(tmp.as_mut(), m, x, 0.0, None);
                for j in 0..x.ncols() {
                    for i in 0..x.nrows() {
                        out[(i, j)] -= sigma * tmp[(i, j)];
                    }
                }
            }
        }
    }
}

/// The stored diagonal entry $m_{jj}$ (0 when absent).
fn diag_entry(m: SparseColMatRef<'_, usize, f64>, j: usize) -> f64 {
    m.row_idx_of_col_raw(j)
        .iter()
        .zip(m.val_of_col(j))
        .filter(|(r, _)| **r == j)
        .map(|(_, v)| *v)
        .sum()
}

/// $\lVert M \rVert_1$.
pub(crate) fn norm1(m: SparseColMatRef<'_, usize, f64>) -> f64 {
    (0..m.ncols()).fold(0.0, |acc, j| {
        acc.max(m.val_of_col(j).iter().map(|v| v.abs()).sum())
    })
}

/// `out` ← $M x$ + `diag_coef` · diag(`d`) $x$ for a symmetric $M$ with both
/// triangles stored, computed row-wise through the columns
/// ($(Mx)_i = \sum_j m_{ji} x_j$) so that each output entry is written once.
fn spmm(
    out: MatMut<'_, f64>,
    m: SparseColMatRef<'_, usize, f64>,
    x: MatRef<'_, f64>,
    diag_coef: f64,
    d: Option<&[f64]>,
) {
    if x.ncols() >= 3 {
        spmm_rows(out, m, x, diag_coef, d);
        return;
    }
    let n = m.ncols();
    map_cols(x, out, |xc, oc| {
        for (i, o) in oc.iter_mut().enumerate().take(n) {
            let rows = m.row_idx_of_col_raw(i);
            let vals = m.val_of_col(i);
            let mut s = 0.0;
            for (r, v) in rows.iter().zip(vals) {
                s += v * xc[*r];
            }
            if let Some(d) = d {
                s += diag_coef * d[i] * xc[i];
            }
            *o = s;
        }
    });
}

/// [`spmm`] on right-hand sides interleaved by rows of eight
/// ([`crate::rows`]): one SIMD row update per stored value instead of one
/// strided access per column. Same sums in the same order per entry.
fn spmm_rows(
    out: MatMut<'_, f64>,
    m: SparseColMatRef<'_, usize, f64>,
    x: MatRef<'_, f64>,
    diag_coef: f64,
    d: Option<&[f64]>,
) {
    let mut out = out;
    let n = m.ncols();
    let mut xr: Vec<Row> = vec![[0.0; WIDTH]; n];
    let mut yr: Vec<Row> = vec![[0.0; WIDTH]; n];
    let mut c0 = 0;
    while c0 < x.ncols() {
        let w = WIDTH.min(x.ncols() - c0);
        gather(x.subcols(c0, w), None, None, &mut xr);
        Arch::new().dispatch(RowProduct {
            m,
            x: &xr,
            y: &mut yr,
            diag_coef,
            d,
        });
        scatter(&yr, None, out.rb_mut().subcols_mut(c0, w));
        c0 += w;
    }
}

struct RowProduct<'a> {
    m: SparseColMatRef<'a, usize, f64>,
    x: &'a [Row],
    y: &'a mut [Row],
    diag_coef: f64,
    d: Option<&'a [f64]>,
}

impl WithSimd for RowProduct<'_> {
    type Output = ();

    #[inline(always)]
    fn with_simd<S: Simd>(self, simd: S) -> Self::Output {
        let RowProduct {
            m,
            x,
            y,
            diag_coef,
            d,
        } = self;
        for (i, yi) in y.iter_mut().enumerate() {
            let mut acc = [0.0; WIDTH];
            for (&r, &v) in m.row_idx_of_col_raw(i).iter().zip(m.val_of_col(i)) {
                axpy(simd, &mut acc, v, &x[r]);
            }
            if let Some(d) = d {
                axpy(simd, &mut acc, diag_coef * d[i], &x[i]);
            }
            *yi = acc;
        }
    }
}
