//! Backward errors of approximate eigenpairs.

use faer::{Mat, MatRef};

use crate::pencil::Pencil;

/// The normwise backward error of $(\lambda, \phi)$:
/// $\eta = \lVert r \rVert_2 / ((\lVert A\rVert_1 + |\lambda| \lVert B\rVert_1)\lVert\phi\rVert_2)$
/// given $r = A\phi - \lambda B\phi$.
pub(crate) fn backward_error(r: &[f64], phi: &[f64], lambda: f64, norm_a: f64, norm_b: f64) -> f64 {
    let rn = r.iter().map(|x| x * x).sum::<f64>().sqrt();
    let pn = phi.iter().map(|x| x * x).sum::<f64>().sqrt();
    let denom = (norm_a + lambda.abs() * norm_b) * pn;
    if denom > 0.0 { rn / denom } else { rn }
}

fn col(m: MatRef<'_, f64>, j: usize) -> Vec<f64> {
    (0..m.nrows()).map(|i| m[(i, j)]).collect()
}

/// Backward errors from the pencil itself: $r = A\phi - \lambda B\phi$.
pub fn backward_errors(pencil: &Pencil<'_>, values: &[f64], vectors: MatRef<'_, f64>) -> Vec<f64> {
    let (na, nb) = (pencil.norm1_a(), pencil.norm1_b());
    let mut ax = Mat::<f64>::zeros(vectors.nrows(), vectors.ncols());
    let mut bx = Mat::<f64>::zeros(vectors.nrows(), vectors.ncols());
    pencil.apply_a(ax.as_mut(), vectors);
    pencil.apply_b(bx.as_mut(), vectors);
    (0..vectors.ncols())
        .map(|j| {
            let r: Vec<f64> = (0..vectors.nrows())
                .map(|i| ax[(i, j)] - values[j] * bx[(i, j)])
                .collect();
            backward_error(&r, &col(vectors, j), values[j], na, nb)
        })
        .collect()
}
