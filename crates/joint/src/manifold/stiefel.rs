//! The Stiefel manifold $\mathrm{St}(n, p) = \{A \in \mathbb{R}^{n\times p} : A^\top A = I_p\}$.
//!
//! - **Tangent space** at $A$: $T_A = \{\xi : A^\top\xi + \xi^\top A = 0\}$.
//! - **Metric**: the Euclidean one inherited from $\mathbb{R}^{n\times p}$,
//!   $\langle\xi,\eta\rangle = \operatorname{tr}(\xi^\top\eta)$.
//! - **Orthogonal projection** onto $T_A$:
//!   $\Pi_A(G) = G - A\,\operatorname{sym}(A^\top G)$,
//!   $\operatorname{sym}(X) = (X + X^\top)/2$. Applied to a Euclidean gradient
//!   it gives the Riemannian gradient.
//! - **Retractions** $R_A(\xi)$ ([`Retraction`]): the Q factor of a QR
//!   decomposition with positive diagonal of $R$, or the polar factor
//!   $UV^\top$ of $A + \xi = U\Sigma V^\top$.
//! - **Vector transport** by projection: $\mathcal{T}_{A\to A'}(\xi) = \Pi_{A'}(\xi)$.

use faer::{Mat, MatRef};

use crate::kernels::linalg::{inner, orthonormality_error, tmul};

/// How a tangent step $A + \xi$ is mapped back onto the manifold.
///
/// Both are second-order retractions of $\mathrm{St}(n,p)$ and agree to
/// $O(\lVert\xi\rVert^2)$; they differ in cost. QR is the default: about
/// three times cheaper than the polar retraction's thin SVD at the paper's
/// sizes (`benches/couple.rs`, `retraction/*`), and the optimizer needs the
/// same number of iterations with either (tests: Brockett cost).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Retraction {
    /// $R_A(\xi) = \mathrm{qf}(A + \xi)$: the Q factor of the thin Householder
    /// QR decomposition $A + \xi = QR$, with the signs of the columns of $Q$
    /// fixed so that $r_{ii} > 0$ (the unique QR with positive diagonal, so
    /// the retraction is a smooth, well-defined map).
    #[default]
    Qr,
    /// $R_A(\xi) = UV^\top$ for the thin SVD $A + \xi = U\Sigma V^\top$: the
    /// closest point of the manifold to $A + \xi$ in the Frobenius norm.
    Polar,
}

/// Errors of the manifold operations.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ManifoldError {
    /// $\mathrm{St}(n, p)$ needs $1 \le p \le n$.
    #[error("Stiefel manifold St({rows}, {cols}) needs 1 <= cols <= rows")]
    BadDimensions {
        /// $n$.
        rows: usize,
        /// $p$.
        cols: usize,
    },
    /// A matrix did not have the shape of the manifold.
    #[error("expected a {expected_rows} x {expected_cols} matrix, got {rows} x {cols}")]
    ShapeMismatch {
        /// Expected rows.
        expected_rows: usize,
        /// Expected columns.
        expected_cols: usize,
        /// Actual rows.
        rows: usize,
        /// Actual columns.
        cols: usize,
    },
    /// The SVD of the polar retraction did not converge.
    #[error("the SVD of the polar retraction did not converge")]
    SvdFailed,
    /// The retracted point contains non-finite values.
    #[error("retraction produced non-finite values")]
    NonFinite,
}

/// The Stiefel manifold $\mathrm{St}(n, p)$ of $n \times p$ matrices with
/// orthonormal columns.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Stiefel {
    rows: usize,
    cols: usize,
}

impl Stiefel {
    /// $\mathrm{St}(n, p)$ with $n$ = `rows`, $p$ = `cols`.
    ///
    /// # Errors
    ///
    /// [`ManifoldError::BadDimensions`] unless $1 \le p \le n$.
    pub fn new(rows: usize, cols: usize) -> Result<Self, ManifoldError> {
        if cols == 0 || cols > rows {
            return Err(ManifoldError::BadDimensions { rows, cols });
        }
        Ok(Self { rows, cols })
    }

    /// $n$, the number of rows of a point.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// $p$, the number of columns of a point.
    pub fn cols(&self) -> usize {
        self.cols
    }

    /// The manifold dimension $np - p(p+1)/2$.
    pub fn dimension(&self) -> usize {
        self.rows * self.cols - self.cols * (self.cols + 1) / 2
    }

    /// Checks that `x` is $n \times p$.
    ///
    /// # Errors
    ///
    /// [`ManifoldError::ShapeMismatch`].
    pub fn check_shape(&self, x: MatRef<'_, f64>) -> Result<(), ManifoldError> {
        if x.nrows() != self.rows || x.ncols() != self.cols {
            return Err(ManifoldError::ShapeMismatch {
                expected_rows: self.rows,
                expected_cols: self.cols,
                rows: x.nrows(),
                cols: x.ncols(),
            });
        }
        Ok(())
    }

    /// The first $p$ columns of $I_n$, the canonical point.
    pub fn identity(&self) -> Mat<f64> {
        Mat::identity(self.rows, self.cols)
    }

    /// $\lVert A^\top A - I_p\rVert_F$: how far `a` is from the manifold.
    pub fn feasibility_error(&self, a: MatRef<'_, f64>) -> f64 {
        orthonormality_error(a)
    }

    /// Orthogonal projection onto the tangent space at $A$:
    /// $\Pi_A(G) = G - A\,\operatorname{sym}(A^\top G)$.
    ///
    /// For a Euclidean gradient $G = \nabla f(A)$ this is the Riemannian
    /// gradient $\operatorname{grad} f(A)$.
    ///
    /// # Panics
    ///
    /// If the shapes of `a` and `g` differ from the manifold's.
    pub fn project(&self, a: MatRef<'_, f64>, g: MatRef<'_, f64>) -> Mat<f64> {
        assert!(a.nrows() == self.rows && a.ncols() == self.cols);
        assert!(g.nrows() == self.rows && g.ncols() == self.cols);
        let atg = tmul(a, g);
        let p = self.cols;
        let sym = Mat::from_fn(p, p, |i, j| 0.5 * (atg[(i, j)] + atg[(j, i)]));
        let mut out = g.to_owned();
        faer::linalg::matmul::matmul(
            out.as_mut(),
            faer::Accum::Add,
            a,
            sym.as_ref(),
            -1.0,
            faer::Par::Seq,
        );
        out
    }

    /// The Riemannian metric $\langle\xi,\eta\rangle = \operatorname{tr}(\xi^\top\eta)$.
    pub fn inner(&self, xi: MatRef<'_, f64>, eta: MatRef<'_, f64>) -> f64 {
        inner(xi, eta)
    }

    /// Vector transport by projection, $\mathcal{T}_{A\to A'}(\xi) = \Pi_{A'}(\xi)$.
    pub fn transport(&self, a_new: MatRef<'_, f64>, xi: MatRef<'_, f64>) -> Mat<f64> {
        self.project(a_new, xi)
    }

    /// The retraction $R_A(t\xi)$.
    ///
    /// # Errors
    ///
    /// [`ManifoldError::SvdFailed`] (polar only) or
    /// [`ManifoldError::NonFinite`] when $A + t\xi$ has non-finite entries.
    ///
    /// # Panics
    ///
    /// If the shapes of `a` and `xi` differ from the manifold's.
    pub fn retract(
        &self,
        a: MatRef<'_, f64>,
        xi: MatRef<'_, f64>,
        t: f64,
        retraction: Retraction,
    ) -> Result<Mat<f64>, ManifoldError> {
        assert!(a.nrows() == self.rows && a.ncols() == self.cols);
        assert!(xi.nrows() == self.rows && xi.ncols() == self.cols);
        let y = Mat::from_fn(self.rows, self.cols, |i, j| a[(i, j)] + t * xi[(i, j)]);
        if !crate::kernels::linalg::all_finite(y.as_ref()) {
            return Err(ManifoldError::NonFinite);
        }
        let out = match retraction {
            Retraction::Qr => cholesky_qr2(y.as_ref()).unwrap_or_else(|| qr_positive(y.as_ref())),
            Retraction::Polar => polar(y.as_ref())?,
        };
        if !crate::kernels::linalg::all_finite(out.as_ref()) {
            return Err(ManifoldError::NonFinite);
        }
        Ok(out)
    }
}

/// Ratio of the smallest to the largest Cholesky pivot below which
/// [`cholesky_qr2`] gives up ($\kappa(Y) > 10^6$; CholQR2 is accurate to
/// rounding for $\kappa(Y) \lesssim \epsilon^{-1/2} \approx 10^8$).
const CHOLQR_MIN_PIVOT_RATIO: f64 = 1e-6;

/// $\mathrm{qf}(Y)$ by Cholesky QR applied twice (CholQR2): $Y^\top Y =
/// LL^\top$, $Q_1 = YL^{-\top}$, then once more on $Q_1$. The product of
/// the two upper-triangular factors has a positive diagonal, so this is the
/// same $Q$ as [`qr_positive`] in exact arithmetic, and orthonormal to
/// rounding for well-conditioned $Y$ — always the case for a retraction,
/// where $Y = A + \xi$ with $\xi$ tangent has $Y^\top Y = I + \xi^\top\xi$,
/// all singular values $\ge 1$. About ten times faster than faer's
/// Householder QR at $40\times 20$ (`benches/couple.rs`, `retraction/qr`).
/// `None` when $Y$ is too ill-conditioned (the caller falls back to
/// Householder QR).
pub(crate) fn cholesky_qr2(y: MatRef<'_, f64>) -> Option<Mat<f64>> {
    let (n, p) = (y.nrows(), y.ncols());
    // Column-major copy: column j is q[j * n..(j + 1) * n].
    let mut q: Vec<f64> = Vec::with_capacity(n * p);
    for j in 0..p {
        q.extend((0..n).map(|i| y[(i, j)]));
    }
    let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
    let mut l = vec![0.0; p * p]; // row-major lower factor
    for _ in 0..2 {
        // Gram matrix (lower triangle) into `l`, by a vectorized product.
        let g = {
            let qm = MatRef::from_column_major_slice(&q, n, p);
            tmul(qm, qm)
        };
        for j in 0..p {
            for i in j..p {
                l[i * p + j] = g[(i, j)];
            }
        }
        let mut max_pivot = 0.0_f64;
        for j in 0..p {
            let d = l[j * p + j] - dot(&l[j * p..j * p + j], &l[j * p..j * p + j]);
            if !(d > 0.0 && d.is_finite()) {
                return None;
            }
            let d = d.sqrt();
            max_pivot = max_pivot.max(d);
            if d < CHOLQR_MIN_PIVOT_RATIO * max_pivot {
                return None;
            }
            l[j * p + j] = d;
            for i in j + 1..p {
                let v = l[i * p + j] - dot(&l[i * p..i * p + j], &l[j * p..j * p + j]);
                l[i * p + j] = v / d;
            }
        }
        // Q Lᵀ = Y, column by column: q_j = (y_j − Σ_{i<j} L_ji q_i) / L_jj.
        for j in 0..p {
            let (done, rest) = q.split_at_mut(j * n);
            let qj = &mut rest[..n];
            for i in 0..j {
                let c = l[j * p + i];
                for (x, y) in qj.iter_mut().zip(&done[i * n..(i + 1) * n]) {
                    *x -= c * y;
                }
            }
            let inv = 1.0 / l[j * p + j];
            for x in qj.iter_mut() {
                *x *= inv;
            }
        }
    }
    Some(Mat::from_fn(n, p, |i, j| q[j * n + i]))
}

/// $\mathrm{qf}(Y)$: the thin Q factor of $Y = QR$ with $r_{ii} \ge 0$.
pub(crate) fn qr_positive(y: MatRef<'_, f64>) -> Mat<f64> {
    let qr = y.qr();
    let mut q = qr.compute_thin_Q();
    let r = qr.thin_R();
    for j in 0..q.ncols() {
        if r[(j, j)] < 0.0 {
            for i in 0..q.nrows() {
                q[(i, j)] = -q[(i, j)];
            }
        }
    }
    q
}

/// The polar factor $UV^\top$ of $Y = U\Sigma V^\top$.
pub(crate) fn polar(y: MatRef<'_, f64>) -> Result<Mat<f64>, ManifoldError> {
    let svd = y.thin_svd().map_err(|_| ManifoldError::SvdFailed)?;
    Ok(crate::kernels::linalg::mul(svd.U(), svd.V().transpose()))
}
