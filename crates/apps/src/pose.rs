//! Pose transfer in coupled bases (Lévy 2006; the paper's eqs. 6–7, Fig. 3).

use faer::{Mat, MatRef};

use crate::error::AppsError;
use crate::pipeline::basis::mass_times;

/// Which coefficients move from the source to the target.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PoseParams {
    /// First transferred coefficient. Default 1: the constant function's
    /// coefficient ($\sqrt{A}$ × centroid) stays the target's, so the result
    /// keeps the target's position; 0 transfers it too (the paper's eq. 7 as
    /// written).
    pub first: usize,
    /// Number of transferred coefficients. Default 6 (the paper's Fig. 3).
    pub count: usize,
}

impl Default for PoseParams {
    fn default() -> Self {
        Self { first: 1, count: 6 }
    }
}

/// The target's vertices with the low frequencies of the source (eq. 7):
/// with $a = \hat\Phi_1^\top D_1 X_1$ and $b = \hat\Psi_2^\top D_2 X_2$
/// ($k\times 3$ coefficients of the embeddings in the coupled bases),
///
/// $$Z = X_2 + \sum_{i \in T} \hat\psi_i\,(a_i - b_i),\qquad T = \{\text{first}, …, \text{first}+\text{count}-1\},$$
///
/// i.e. $\sum_{i\in T} a_i\hat\psi_i + \sum_{i\notin T} b_i\hat\psi_i$ plus
/// the part of $X_2$ outside the basis, so the target's details survive.
/// `phi_1` ($n_1\times k$) and `phi_2` ($n_2\times k$) must be coupled (or,
/// for the failure case of the paper, separate eigen-) bases, each
/// $D$-orthonormal. Returns the new positions of shape 2.
///
/// # Errors
/// [`AppsError::InvalidParameter`] when the sizes disagree or the
/// transferred range exceeds $k$.
pub fn transfer_pose(
    x_1: &[[f64; 3]],
    phi_1: MatRef<'_, f64>,
    mass_1: &cqhb_laplacian::Mass,
    x_2: &[[f64; 3]],
    phi_2: MatRef<'_, f64>,
    mass_2: &cqhb_laplacian::Mass,
    params: &PoseParams,
) -> Result<Vec<[f64; 3]>, AppsError> {
    let k = phi_1.ncols();
    if phi_2.ncols() != k
        || x_1.len() != phi_1.nrows()
        || x_2.len() != phi_2.nrows()
        || mass_1.n() != x_1.len()
        || mass_2.n() != x_2.len()
        || params.first + params.count > k
    {
        return Err(AppsError::InvalidParameter {
            name: "pose transfer",
            reason: format!(
                "bases {}×{k} and {}×{}, {} and {} vertices, coefficients {}..{}",
                phi_1.nrows(),
                phi_2.nrows(),
                phi_2.ncols(),
                x_1.len(),
                x_2.len(),
                params.first,
                params.first + params.count
            ),
        });
    }
    let coords = |x: &[[f64; 3]]| Mat::from_fn(x.len(), 3, |i, c| x[i][c]);
    let (m1, m2) = (coords(x_1), coords(x_2));
    let a: Mat<f64> = phi_1.transpose() * mass_times(mass_1, m1.as_ref()).as_ref();
    let b: Mat<f64> = phi_2.transpose() * mass_times(mass_2, m2.as_ref()).as_ref();
    let range = params.first..params.first + params.count;
    let mut out = x_2.to_vec();
    for (v, p) in out.iter_mut().enumerate() {
        for i in range.clone() {
            for (c, pc) in p.iter_mut().enumerate() {
                *pc += phi_2[(v, i)] * (a[(i, c)] - b[(i, c)]);
            }
        }
    }
    Ok(out)
}
