//! The functional map of a point-to-point map.

use cqhb_laplacian::Mass;
use faer::{Mat, MatRef};

use crate::error::AppsError;
use crate::pipeline::basis::mass_times;

/// `fmap_12` $= C_{12} = \Phi_2^\top D_2\,\Pi_{21}\,\Phi_1$ ($k_2\times k_1$):
/// the coefficients in the basis $\Phi_2$ ($D_2$-orthonormal, $n_2\times k_2$)
/// of the pull-backs of the basis functions $\Phi_1$ ($n_1\times k_1$) by
/// `p2p_21` (length $n_2$). For $D_2$-orthonormal $\Phi_2$,
/// $\Phi_2^\top D_2$ is the $D_2$-orthogonal projection, eq. 18's
/// $C$ of the paper for a known point-to-point map.
///
/// # Errors
/// [`AppsError::InvalidParameter`] when the sizes disagree;
/// [`AppsError::VertexOutOfRange`] when an entry of `p2p_21` is not a vertex
/// of shape 1 (named as coupling 0, pair = the vertex of shape 2).
pub fn fmap_from_p2p(
    phi_1: MatRef<'_, f64>,
    phi_2: MatRef<'_, f64>,
    mass_2: &Mass,
    p2p_21: &[usize],
) -> Result<Mat<f64>, AppsError> {
    let (n1, n2) = (phi_1.nrows(), phi_2.nrows());
    if p2p_21.len() != n2 || mass_2.n() != n2 {
        return Err(AppsError::InvalidParameter {
            name: "p2p_21",
            reason: format!(
                "has {} entries and the mass of shape 2 {} rows; shape 2 has {n2} vertices",
                p2p_21.len(),
                mass_2.n()
            ),
        });
    }
    if let Some((i, &v)) = p2p_21.iter().enumerate().find(|(_, v)| **v >= n1) {
        return Err(AppsError::VertexOutOfRange {
            coupling: 0,
            pair: i,
            shape: 1,
            vertex: v,
            n_vertices: n1,
        });
    }
    let pulled = Mat::from_fn(n2, phi_1.ncols(), |i, j| phi_1[(p2p_21[i], j)]);
    let projected = mass_times(mass_2, pulled.as_ref());
    Ok(phi_2.transpose() * projected.as_ref())
}
