//! Riemannian geometry of the constraint sets of the coupled problem.
//!
//! The variables of the coupled problem (paper eq. 10) are matrices
//! $A_s \in \mathbb{R}^{k'_s \times k}$ with $A_s^\top A_s = I_k$, one per
//! shape: a point of a product of Stiefel manifolds
//! $\mathrm{St}(k'_1, k) \times \dots \times \mathrm{St}(k'_N, k)$
//! ([`StiefelProduct`]). Each factor is an embedded submanifold of
//! $\mathbb{R}^{k' \times k}$ with the Euclidean metric
//! $\langle \xi, \eta\rangle = \operatorname{tr}(\xi^\top\eta)$; the product
//! carries the sum of the factor metrics.

mod product;
mod stiefel;

pub use product::StiefelProduct;
pub(crate) use stiefel::qr_positive;
pub use stiefel::{ManifoldError, Retraction, Stiefel};
