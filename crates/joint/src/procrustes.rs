//! The limit $\mu \to \infty$: orthogonal Procrustes (eqs. 12–13).
//!
//! Dropping the off-diagonality terms, eq. 10 becomes
//! $\min \lVert P\bar\Phi A - Q\bar\Psi B\rVert_F$ s.t. $A^\top A = B^\top B = I_k$.
//! Expanding, $\lVert P\bar\Phi A - Q\bar\Psi B\rVert_F^2 = \lVert P\bar\Phi
//! A\rVert_F^2 + \lVert Q\bar\Psi B\rVert_F^2 - 2\operatorname{tr}(A^\top \bar\Phi^\top
//! P^\top Q\bar\Psi B)$, and the paper's closed form maximizes the cross term:
//! with the SVD $\bar\Phi^\top P^\top Q\bar\Psi = S\Sigma R^\top$ (singular values
//! descending), $A = S_{:,:k}$, $B = R_{:,:k}$, and
//! $\operatorname{tr}(A^\top\bar\Phi^\top P^\top Q\bar\Psi B) = \sum_{i\le k}\sigma_i$.
//!
//! This is the exact minimizer when the first two terms do not depend on
//! $A, B$ — when $P\bar\Phi$ and $Q\bar\Psi$ have orthogonal columns of
//! equal norm, e.g. many well-spread correspondences ($l \gg k'$). With few
//! points ($l < k'$) the true minimum of the residual can be lower (a
//! column of $A$ in the null space of $P\bar\Phi$ costs nothing), which is
//! one reason the paper keeps the off-diagonality terms.

use faer::{Mat, MatRef};

use crate::coupled::{Coupling, ShapeSpectrum};
use crate::error::JointError;
use crate::init::{sides, spanning_tree};
use crate::kernels::linalg::{mul, tmul};

/// The closed-form $\mu\to\infty$ solution of [`procrustes`].
#[derive(Clone, Debug, PartialEq)]
pub struct Procrustes {
    /// $A = S_{:,:k}$, $k'_s\times k$.
    pub a: Mat<f64>,
    /// $B = R_{:,:k}$, $k'_t\times k$.
    pub b: Mat<f64>,
    /// All singular values $\sigma_1 \ge \sigma_2 \ge \dots$ of $\bar\Phi^\top P^\top Q\bar\Psi$.
    pub singular_values: Vec<f64>,
}

/// The Procrustes solution $(A, B)$ for `rows_source` $= P\bar\Phi$
/// ($l\times k'_s$) and `rows_target` $= Q\bar\Psi$ ($l\times k'_t$).
///
/// # Errors
///
/// [`JointError::InvalidParams`] unless $1 \le k \le \min(k'_s, k'_t)$ and
/// the row counts agree; [`JointError::SvdFailed`].
pub fn procrustes(
    rows_source: MatRef<'_, f64>,
    rows_target: MatRef<'_, f64>,
    k: usize,
) -> Result<Procrustes, JointError> {
    if rows_source.nrows() != rows_target.nrows() {
        return Err(JointError::InvalidParams("procrustes: row counts differ"));
    }
    if k == 0 || k > rows_source.ncols() || k > rows_target.ncols() {
        return Err(JointError::InvalidParams(
            "procrustes: need 1 <= k <= min(k'_s, k'_t)",
        ));
    }
    let cross = tmul(rows_source, rows_target);
    let svd = cross.thin_svd().map_err(|_| JointError::SvdFailed {
        context: "procrustes",
    })?;
    let a = svd.U().subcols(0, k).to_owned();
    let b = svd.V().subcols(0, k).to_owned();
    let singular_values = svd.S().column_vector().iter().copied().collect();
    Ok(Procrustes {
        a,
        b,
        singular_values,
    })
}

/// The best $B$ for a fixed $A$: $\arg\max_{B^\top B = I}
/// \operatorname{tr}(B^\top (Q\bar\Psi)^\top F)$ with `fixed` $F = P\bar\Phi A$
/// ($l\times k$), the polar factor of $(Q\bar\Psi)^\top F$ ($k'_t\times k$).
///
/// # Errors
///
/// [`JointError::InvalidParams`] on a shape mismatch or $k > k'_t$;
/// [`JointError::SvdFailed`].
pub fn procrustes_fixed(
    fixed: MatRef<'_, f64>,
    rows: MatRef<'_, f64>,
) -> Result<Mat<f64>, JointError> {
    if fixed.nrows() != rows.nrows() || fixed.ncols() > rows.ncols() {
        return Err(JointError::InvalidParams(
            "procrustes_fixed: shape mismatch",
        ));
    }
    let m = tmul(rows, fixed);
    let svd = m.thin_svd().map_err(|_| JointError::SvdFailed {
        context: "procrustes_fixed",
    })?;
    Ok(mul(svd.U(), svd.V().transpose()))
}

/// The $\mu\to\infty$ limit for $N$ shapes over a coupling graph: along the
/// breadth-first spanning tree of [`spanning_tree`], the root and its first
/// child are solved jointly by [`procrustes`], every other shape by
/// [`procrustes_fixed`] given its parent. Shapes without a coupling keep
/// $A_s = I_{k'_s\times k}$. For two shapes this is [`procrustes`]. It is
/// also the [`Init::Procrustes`](crate::Init::Procrustes) start.
///
/// # Errors
///
/// As [`procrustes`] and [`procrustes_fixed`] (shape mismatches, $k$ above
/// a $k'_s$, SVD failure).
pub fn procrustes_tree(
    shapes: &[ShapeSpectrum],
    couplings: &[Coupling],
    k: usize,
) -> Result<Vec<Mat<f64>>, JointError> {
    let mut x: Vec<Mat<f64>> = shapes
        .iter()
        .map(|s| Mat::identity(s.k_prime(), k))
        .collect();
    let tree = spanning_tree(shapes.len(), couplings);
    // Roots whose first child is Procrustes-solved jointly with them.
    let mut root_done = vec![false; shapes.len()];
    for node in &tree {
        let Some((parent, e)) = node.parent else {
            continue;
        };
        let (rows_parent, rows_child) = sides(&couplings[e], parent);
        let is_root = tree.iter().any(|n| n.shape == parent && n.parent.is_none());
        if is_root && !root_done[parent] {
            let p = procrustes(rows_parent, rows_child, k)?;
            x[parent] = p.a;
            x[node.shape] = p.b;
            root_done[parent] = true;
        } else {
            let fixed = mul(rows_parent, x[parent].as_ref());
            x[node.shape] = procrustes_fixed(fixed.as_ref(), rows_child)?;
        }
    }
    Ok(x)
}
