//! Functional maps between two shapes' bases (Ovsjanikov et al. 2012;
//! the paper's eqs. 18–19).
//!
//! Vocabulary (pyFM's): `p2p_21[i]` is the vertex of shape 1 matched to
//! vertex `i` of shape 2; it pulls functions back from shape 1 to shape 2,
//! $(\Pi_{21} f)_i = f_{\text{p2p}_{21}(i)}$, so it defines `fmap_12`
//! ($k_2\times k_1$), the map of functions on shape 1 to functions on
//! shape 2 in bases $\Phi_1$, $\Phi_2$: $C_{12}\,\Phi_1^{+}f \approx \Phi_2^{+}(f\circ t)$.
//!
//! - [`fmap_from_p2p`]: $C_{12} = \Phi_2^\top D_2\Pi_{21}\Phi_1$.
//! - [`solve_fmap`] (eq. 18) and [`solve_diagonal_fmap`] (eq. 19): $C$ from
//!   corresponding functions.
//! - [`p2p_from_fmap`]: nearest neighbours in the spectral embedding.
//! - [`icp_refine`] and [`zoomout`]: refinements.

mod anchored;
mod from_p2p;
mod orientation;
mod p2p;
mod refine;
mod solve;

pub use anchored::{AnchoredParams, anchored_zoomout};
pub use from_p2p::fmap_from_p2p;
pub use orientation::orientation_operators;
pub use p2p::{FixedBlock, nearest_neighbors, nearest_neighbors_with, p2p_from_fmap};
pub use refine::{IcpParams, ZoomOutParams, icp_refine, zoomout};
pub use solve::{
    FmapParams, MAX_DENSE_UNKNOWNS, multiplication_operator, multiplication_operators,
    solve_diagonal_fmap, solve_fmap,
};

use faer::MatRef;

/// $\lVert\operatorname{off}(C)\rVert_F / \lVert\operatorname{diag}(C)\rVert_F$
/// of a square functional map: 0 for a diagonal map, the measure of how well
/// two bases agree under a correspondence. Invariant to the sign of each
/// basis function. (The same measure as the off/diag ratio of
/// $\hat\Phi^\top W\hat\Phi$.)
pub fn off_diagonal_ratio(c: MatRef<'_, f64>) -> f64 {
    cqhb_joint::diagnostics::matrix_off_diagonal_ratio(c)
}
