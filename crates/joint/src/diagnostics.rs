//! Quality measures of coupled bases.
//!
//! - [`off_diagonal_ratio`]: $\lVert\operatorname{off}(M)\rVert_F /
//!   \lVert\operatorname{diag}(M)\rVert_F$ for $M = A^\top\bar\Lambda A$. Since
//!   $\hat\Phi^\top W\hat\Phi = A^\top\bar\Phi^\top W\bar\Phi A = A^\top\bar\Lambda A$,
//!   this is the paper's ratio for $\hat\Phi^\top W \hat\Phi$ (Fig. 4, Fig. 5,
//!   the dissimilarity of Fig. 9), without forming $W$. Scale-invariant.
//! - [`coupling_residual`]: $\lVert (P\bar\Phi A - Q\bar\Psi B)V\rVert_F$, and
//!   [`relative_coupling_residual`], the same divided by
//!   $\sqrt{(\lVert P\bar\Phi AV\rVert_F^2 + \lVert Q\bar\Psi BV\rVert_F^2)/2}$.
//! - [`coupled_basis`]: $\hat\Phi = \bar\Phi A$ ($n\times k$, $D$-orthonormal
//!   when $\bar\Phi$ is).

use faer::{Mat, MatRef};

use crate::coupled::{Coupling, ShapeSpectrum};
use crate::kernels::linalg::{diag_mul, mul, norm2, tmul};

/// $M = A^\top\operatorname{diag}(\lambda)A$ ($k\times k$), which equals
/// $\hat\Phi^\top W\hat\Phi$ for $\hat\Phi = \bar\Phi A$.
///
/// # Panics
///
/// If `evals.len()` differs from the rows of `a`.
pub fn lambda_matrix(evals: &[f64], a: MatRef<'_, f64>) -> Mat<f64> {
    tmul(a, diag_mul(evals, a).as_ref())
}

/// $\lVert\operatorname{off}(M)\rVert_F / \lVert\operatorname{diag}(M)\rVert_F$
/// for $M = A^\top\operatorname{diag}(\lambda)A$; $0$ for exact eigenvectors
/// and whenever $M$ has no off-diagonal mass (e.g. $k = 1$, even with a
/// zero diagonal); infinite when only the diagonal vanishes.
///
/// # Panics
///
/// If `evals.len()` differs from the rows of `a`.
pub fn off_diagonal_ratio(evals: &[f64], a: MatRef<'_, f64>) -> f64 {
    matrix_off_diagonal_ratio(lambda_matrix(evals, a).as_ref())
}

/// $\lVert\operatorname{off}(M)\rVert_F / \lVert\operatorname{diag}(M)\rVert_F$
/// of a square matrix ($0$ when it is diagonal, see [`off_diagonal_ratio`]).
pub fn matrix_off_diagonal_ratio(m: MatRef<'_, f64>) -> f64 {
    let mut off = 0.0;
    let mut diag = 0.0;
    for j in 0..m.ncols() {
        for i in 0..m.nrows() {
            let x = m[(i, j)] * m[(i, j)];
            if i == j { diag += x } else { off += x }
        }
    }
    if off == 0.0 { 0.0 } else { (off / diag).sqrt() }
}

fn weighted(e: &mut Mat<f64>, weights: Option<&[f64]>) {
    if let Some(v) = weights {
        for j in 0..e.ncols() {
            for i in 0..e.nrows() {
                e[(i, j)] *= v[j];
            }
        }
    }
}

/// $\lVert (P\bar\Phi A - Q\bar\Psi B)V\rVert_F$ with `rows_source` $= P\bar\Phi$,
/// `rows_target` $= Q\bar\Psi$ and $V = \operatorname{diag}$(`weights`)
/// (`None` is $V = I$).
///
/// # Panics
///
/// On inconsistent shapes.
pub fn coupling_residual(
    rows_source: MatRef<'_, f64>,
    a: MatRef<'_, f64>,
    rows_target: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    weights: Option<&[f64]>,
) -> f64 {
    let mut e = crate::coupled::residual(rows_source, a, rows_target, b);
    weighted(&mut e, weights);
    norm2(e.as_ref()).sqrt()
}

/// [`coupling_residual`] divided by $\sqrt{(\lVert P\bar\Phi AV\rVert_F^2 +
/// \lVert Q\bar\Psi BV\rVert_F^2)/2}$: about $\sqrt2$ for unrelated bases,
/// $0$ for perfectly coupled ones.
///
/// # Panics
///
/// On inconsistent shapes.
pub fn relative_coupling_residual(
    rows_source: MatRef<'_, f64>,
    a: MatRef<'_, f64>,
    rows_target: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    weights: Option<&[f64]>,
) -> f64 {
    let mut fa = mul(rows_source, a);
    let mut fb = mul(rows_target, b);
    weighted(&mut fa, weights);
    weighted(&mut fb, weights);
    let scale = (0.5 * (norm2(fa.as_ref()) + norm2(fb.as_ref()))).sqrt();
    // (PΦ̄A − QΨ̄B)V = PΦ̄AV − QΨ̄BV: the residual from the products at hand.
    crate::kernels::linalg::axpy(&mut fa, -1.0, fb.as_ref());
    norm2(fa.as_ref()).sqrt() / scale
}

/// [`off_diagonal_ratio`] of every shape at the point `x` (one $A_s$ per shape).
///
/// # Panics
///
/// If `x` and `shapes` disagree in number or sizes.
pub fn off_diagonal_ratios(shapes: &[ShapeSpectrum], x: &[Mat<f64>]) -> Vec<f64> {
    shapes
        .iter()
        .zip(x)
        .map(|(s, a)| off_diagonal_ratio(&s.evals, a.as_ref()))
        .collect()
}

/// [`coupling_residual`] of every coupling at the point `x` (one $A_s$ per
/// shape), with each coupling's own weights.
///
/// # Panics
///
/// If a coupling names a shape outside `x` or the sizes disagree.
pub fn coupling_residuals(couplings: &[Coupling], x: &[Mat<f64>]) -> Vec<f64> {
    couplings
        .iter()
        .map(|c| {
            coupling_residual(
                c.rows_source.as_ref(),
                x[c.source].as_ref(),
                c.rows_target.as_ref(),
                x[c.target].as_ref(),
                c.weights.as_deref(),
            )
        })
        .collect()
}

/// The coupled basis $\hat\Phi = \bar\Phi A$: `evecs` ($n\times k'$) times
/// `a` ($k'\times k$).
///
/// # Panics
///
/// If `evecs.ncols() != a.nrows()`.
pub fn coupled_basis(evecs: MatRef<'_, f64>, a: MatRef<'_, f64>) -> Mat<f64> {
    mul(evecs, a)
}
