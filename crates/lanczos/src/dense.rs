//! The dense generalized eigensolver for small problems.
//!
//! Diagonal $B$: $C = B^{-1/2} A B^{-1/2}$, $C = U \Lambda U^\top$,
//! $\Phi = B^{-1/2} U$. Sparse $B$: $B = L L^\top$ (dense Cholesky),
//! $C = L^{-1} A L^{-\top}$, $\Phi = L^{-\top} U$. Either way
//! $\Phi^\top B \Phi = U^\top U = I$ to rounding. Cost $O(n^3)$: about a
//! second at $n = 2000$.

use faer::linalg::triangular_solve::{
    solve_lower_triangular_in_place, solve_upper_triangular_in_place,
};
use faer::{Mat, Par, Side};

use crate::error::EigenError;
use crate::pencil::{MassMatrix, Pencil};

/// Every eigenpair of the pencil, eigenvalues ascending, eigenvectors
/// $B$-orthonormal (columns).
///
/// # Errors
/// [`EigenError::Dense`] when the dense eigensolver or the Cholesky
/// factorization of $B$ fails (a $B$ that is not positive definite).
pub fn dense_eigen(pencil: &Pencil<'_>, par: Par) -> Result<(Vec<f64>, Mat<f64>), EigenError> {
    let n = pencil.n();
    let a = pencil.a().to_dense();
    match pencil.b() {
        MassMatrix::Diagonal(d) => {
            let s: Vec<f64> = d.iter().map(|v| 1.0 / v.sqrt()).collect();
            let c = Mat::<f64>::from_fn(n, n, |i, j| {
                // Symmetrize against rounding in A.
                0.5 * (a[(i, j)] + a[(j, i)]) * s[i] * s[j]
            });
            let eig = c
                .self_adjoint_eigen(Side::Lower)
                .map_err(|e| EigenError::Dense(format!("{e:?}")))?;
            let values: Vec<f64> = (0..n).map(|i| eig.S()[i]).collect();
            let u = eig.U();
            let phi = Mat::<f64>::from_fn(n, n, |i, j| u[(i, j)] * s[i]);
            Ok((values, phi))
        }
        MassMatrix::Sparse(m) => {
            let bd = m.to_dense();
            let bs = Mat::<f64>::from_fn(n, n, |i, j| 0.5 * (bd[(i, j)] + bd[(j, i)]));
            let llt = bs
                .llt(Side::Lower)
                .map_err(|e| EigenError::Dense(format!("B is not positive definite: {e:?}")))?;
            let l = llt.L();
            // X = L⁻¹ A, then C = L⁻¹ Xᵀ = L⁻¹ A L⁻ᵀ.
            let mut x = Mat::<f64>::from_fn(n, n, |i, j| 0.5 * (a[(i, j)] + a[(j, i)]));
            solve_lower_triangular_in_place(l, x.as_mut(), par);
            let mut c = x.transpose().to_owned();
            solve_lower_triangular_in_place(l, c.as_mut(), par);
            let c = Mat::<f64>::from_fn(n, n, |i, j| 0.5 * (c[(i, j)] + c[(j, i)]));
            let eig = c
                .self_adjoint_eigen(Side::Lower)
                .map_err(|e| EigenError::Dense(format!("{e:?}")))?;
            let values: Vec<f64> = (0..n).map(|i| eig.S()[i]).collect();
            let mut phi = eig.U().to_owned();
            solve_upper_triangular_in_place(l.transpose(), phi.as_mut(), par);
            Ok((values, phi))
        }
    }
}

/// Indices of the `k` values nearest `sigma` (ties broken by the smaller
/// value), in ascending order of value.
pub(crate) fn nearest(values: &[f64], sigma: f64, k: usize) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..values.len()).collect();
    idx.sort_by(|&i, &j| {
        let di = (values[i] - sigma).abs();
        let dj = (values[j] - sigma).abs();
        di.total_cmp(&dj).then(values[i].total_cmp(&values[j]))
    });
    idx.truncate(k);
    idx.sort_by(|&i, &j| values[i].total_cmp(&values[j]).then(i.cmp(&j)));
    idx
}
