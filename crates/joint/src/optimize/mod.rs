//! Riemannian optimization on products of Stiefel manifolds.
//!
//! [`minimize`] runs one of three methods ([`Method`]) on a
//! [`Cost`](crate::Cost) over a [`StiefelProduct`](crate::manifold::StiefelProduct):
//!
//! - **Riemannian L-BFGS** (the generic default, [`Method::Lbfgs`]): the two-loop
//!   recursion on the last [`Params::memory`] curvature pairs
//!   $(s_i, y_i)$, all kept in the current tangent space by vector transport
//!   by projection; initial Hessian $\gamma I$ with
//!   $\gamma = \langle s, y\rangle / \langle y, y\rangle$; pairs with
//!   $\langle s, y\rangle \le \epsilon\lVert s\rVert\lVert y\rVert$ are
//!   skipped (cautious update). When the L-BFGS direction $d$ is not a
//!   descent direction ($\langle \operatorname{grad} f, d\rangle \ge 0$) or
//!   its line search fails, the memory is cleared and the iteration falls
//!   back to steepest descent.
//! - **Riemannian trust region** ([`Method::TrustRegion`]): truncated CG
//!   (Steihaug–Toint) on the exact Riemannian Hessian, preconditioned by the
//!   cost's preconditioner ([`TrustRegionParams`]). The coupled problem's
//!   default ([`CoupleParams::new`](crate::CoupleParams::new)).
//! - **Riemannian gradient descent** ([`Method::GradientDescent`]) with
//!   Armijo backtracking, for comparison. Each iteration reuses twice the
//!   previous step as the first trial.
//!
//! The line search ([`LineSearchParams`]) enforces the Armijo condition
//! $f(R_x(t d)) \le f(x) + c_1 t \langle \operatorname{grad} f(x), d\rangle$
//! and, for L-BFGS, the weak Wolfe curvature condition
//! $\langle \operatorname{grad} f(R_x(td)), \mathcal{T}(d)\rangle \ge c_2\langle
//! \operatorname{grad} f(x), d\rangle$ by bracketing and bisection
//! (the curvature test is cheap here: the gradient comes with the value).
//! **No accepted step increases the objective.**
//!
//! A cost may offer a preconditioner ([`Cost::precondition`](crate::Cost::precondition)):
//! L-BFGS then uses $H_0 = \gamma P$ with $\gamma = \langle s,y\rangle/\langle y, Py\rangle$
//! ([`Params::precondition`]); the trust region preconditions its inner CG
//! and measures its radius in the $P^{-1}$ norm.
//!
//! # Which method
//!
//! The trust region works from Hessian-vector products
//! ([`Cost::hessian_vector`](crate::Cost::hessian_vector)); a cost without
//! an exact one gets a forward difference of the gradient, one more
//! gradient evaluation per inner step. So the generic default is L-BFGS,
//! which needs only gradients. The coupled problem has an
//! exact Hessian and a preconditioner that inverts its coupling part
//! exactly; there the trust region needs 10–40 times fewer outer iterations
//! than L-BFGS and is faster per solve, by about a quarter on random
//! problems and 1.5–2.5 times on real pairs of meshes, ending at the same
//! off-diagonality ratios. It is more than twice slower on nearly
//! degenerate spectra: rotations inside a split eigenspace that the
//! coupling barely pins give Hessian eigenvalues down to
//! $(\tilde\lambda_i - \tilde\lambda_j)^2 \sim 10^{-9}$, and the inner CG
//! runs long; [`Method::Lbfgs`] is the better choice there. Preconditioned
//! L-BFGS needs a half to a third of the iterations of the unpreconditioned
//! one at about 1.5 times the cost per iteration. Gradient descent converges
//! linearly at a rate set by the same conditioning and exhausts its budget
//! on the coupled problem; it is kept as a baseline.
//!
//! # Implementation
//!
//! Points are matrices (the [`Cost`](crate::Cost) interface); tangent
//! vectors, gradients, directions and curvature pairs are *flat* `Vec<f64>`s
//! (every factor column-major, one after another), allocated once per run:
//! no iteration allocates. The QR retraction is Cholesky QR in place (one
//! pass when $X + t\xi$ is well conditioned, two when less so, Householder
//! QR when it is ill-conditioned);
//! the Wolfe test needs no transport; L-BFGS applies the preconditioner to
//! $q$ and $y$ in one call and the trust region once per inner step
//! ([`Cost::precondition_flat`](crate::Cost::precondition_flat)), and the
//! trust region's Hessian products may cache products of the point
//! ([`Cost::hessian_vector_flat`](crate::Cost::hessian_vector_flat)). The
//! vector updates of the two-loop recursion and of the truncated CG are
//! fused SIMD passes (an update and the inner product that follows it in
//! one pass over memory).

mod error;
mod info;
mod lbfgs;
mod line_search;
mod params;
mod trust_region;

pub use error::OptimizeError;
pub use info::{Info, StopReason};
pub use lbfgs::minimize;
pub use params::{LineSearchParams, Method, Params, TrustRegionParams};
