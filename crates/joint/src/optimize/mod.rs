//! Riemannian optimization on products of Stiefel manifolds.
//!
//! [`minimize`] runs one of two first-order methods ([`Method`]) on a
//! [`Cost`](crate::Cost) over a [`StiefelProduct`](crate::manifold::StiefelProduct):
//!
//! - **Riemannian L-BFGS** (default, [`Method::Lbfgs`]): the two-loop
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
//!   cost's preconditioner ([`TrustRegionParams`]).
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
//! A cost may offer a preconditioner ([`Cost::precondition`](crate::Cost::precondition));
//! L-BFGS then uses $H_0 = \gamma P$ with $\gamma = \langle s,y\rangle/\langle y, Py\rangle$
//! ([`Params::precondition`]).
//!
//! # Why L-BFGS is the default
//!
//! Measured with `benches/couple.rs` (coupled problem, eq. 11, $k = 20$,
//! $k' = 40$, $l = 40$, unrelated random rows, 2 shared cores): preconditioned
//! L-BFGS 44 ms to the default tolerance, unpreconditioned L-BFGS 73 ms,
//! gradient descent 287 ms for its 2000-iteration budget *without* reaching
//! it (its convergence is linear with the rate set by the condition number
//! of the Riemannian Hessian, which the eigenvalue gaps
//! $(\tilde\lambda_i - \tilde\lambda_j)^2$ and the rank-deficient coupling
//! make large). On the Brockett test cost L-BFGS needs several times fewer
//! iterations than gradient descent (`tests/optimize.rs`).
//!
//! # Trust region against L-BFGS (why L-BFGS stays the default)
//!
//! `examples/methods.rs` and `examples/pair.rs`, best of 3 on 2 loaded
//! shared cores (timings ±30 %), after the CholQR2 retraction
//! ([`Retraction::Qr`](crate::manifold::Retraction::Qr)):
//!
//! | problem ($k=20$, $k'=40$) | L-BFGS (preconditioned) | trust region (preconditioned) |
//! |---|---|---|
//! | random, $l = 40$, seeds 1/2 | 204/243 it, 37/43 ms | 19/22 it, 474/852 Hessian products, 38/55 ms |
//! | near-isometric (splits $10^{-4}$, 5 % noise), seeds 1/2 | 2000 it (budget), 341/325 ms | 59/92 it, 17 000/31 500 products, 1.2/2.0 s |
//! | cat-reference ↔ cat-01, 40 points | 868 it, 0.22 s | 21 it, 2326 products, 0.21 s |
//! | cat-reference ↔ lion-reference, 55 markers | 746 it, 0.18 s | 18 it, 1115 products, 0.10 s |
//!
//! The trust region needs 10–40× fewer outer iterations and reaches a
//! slightly lower objective, but one inner step (Hessian product ≈ 22 µs,
//! preconditioner ≈ 30 µs, two projections) costs about as much as an
//! L-BFGS iteration, and on nearly degenerate spectra the Hessian has
//! eigenvalues down to $(\tilde\lambda_i-\tilde\lambda_j)^2 \sim 10^{-9}$
//! (rotations inside a split eigenspace that the noisy coupling barely
//! pins), so the inner CG runs hundreds of steps per outer iteration. Both
//! reach the same coupled bases (off/diagonal ratios equal to 3 digits).
//! Neither meets 10 ms on the random problem; unpreconditioned L-BFGS
//! (405–804 it, 48–87 ms) is the better choice on near-isometric inputs
//! (1325 it, 145 ms, seed 1).

mod error;
mod flat;
mod info;
mod lbfgs;
mod line_search;
mod params;
mod trust_region;

pub use error::OptimizeError;
pub use info::{Info, StopReason};
pub use lbfgs::minimize;
pub use params::{LineSearchParams, Method, Params, TrustRegionParams};
