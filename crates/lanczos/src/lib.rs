//! Sparse symmetric-definite generalized eigensolver for cqhb:
//! $A x = \lambda B x$ with $A$ symmetric and $B$ symmetric positive
//! definite (diagonal or sparse), for the $k$ eigenpairs nearest a shift
//! $\sigma$ — by default the $k$ smallest of a Laplacian pencil $(W, D)$
//! (§2 of Kovnatsky et al., *Coupled quasi-harmonic bases*, 2013).
//!
//! # Method
//!
//! - **Shift-invert.** $T = (A - \sigma B)^{-1} B$ is self-adjoint in the
//!   $B$ inner product with eigenvalues $\theta = 1/(\lambda - \sigma)$; the
//!   eigenvalues nearest $\sigma$ are the $\theta$ largest in modulus.
//!   $A - \sigma B = P L D L^\top P^\top$ is factored once by faer's sparse
//!   supernodal $LDL^\top$ with an AMD ordering ([`Factorization`]); the
//!   symbolic part is reusable across shifts and meshes of one connectivity
//!   ([`Factorization::refactor`]). A graph nested dissection is available
//!   behind the `nested-dissection` feature; it loses to AMD on real
//!   meshes (see [`Ordering`]). The block solves run over faer's
//!   supernodal factor with the right-hand sides interleaved by rows of
//!   eight ([`Factorization::solve_in_place`]), which on mesh factors is
//!   1.4–2× faster than faer's column-major solve.
//! - **Block Krylov–Schur** (block Lanczos with thick restart), full
//!   $B$-reorthogonalization by BLAS-3 classical Gram–Schmidt (repeated
//!   until a pass removes little) and SVQB with rank-deficiency handling,
//!   locking of converged pairs. A Gram–Schmidt update is skipped for a
//!   segment of the basis whose coefficients are all below $10^{-12}$
//!   relative: the recurrence keeps the active basis orthogonal to nearly
//!   rounding level, so the updates run mostly against the locked vectors,
//!   and the result stays $B$-orthonormal to about $10^{-12}$.
//!   [`Info::profile`] reports where the time went. Blocks find all copies
//!   of a repeated eigenvalue up to the block size; more are caught by the
//!   inertia check. Why our own solver rather than faer's
//!   `partial_self_adjoint_eigen` (single-vector Krylov–Schur): on the
//!   symmetric icosphere faer's solver reported all pairs converged while
//!   missing copies of repeated eigenvalues, and on a slightly jittered
//!   sphere it did not finish in minutes where this one takes seconds;
//!   its tolerance is also absolute in units of $\theta$, not a backward
//!   error.
//! - **Convergence** is declared on the true residual, as the normwise
//!   backward error
//!   $$\eta(\lambda, \phi) = \frac{\lVert A\phi - \lambda B\phi\rVert_2}{(\lVert A\rVert_1 + |\lambda|\,\lVert B\rVert_1)\,\lVert\phi\rVert_2} \le \texttt{tolerance}$$
//!   (default $10^{-10}$), computed for every candidate before it is locked.
//! - **Inertia check** ([`inertia`]). Sylvester's law: the number of negative
//!   pivots of $LDL^\top(A - s B)$ is the number of eigenvalues below $s$.
//!   After convergence a shift $s$ in the gap after the last eigenvalue
//!   found counts them; a shortfall restarts the iteration from a fresh
//!   random block, deflated against everything found; a persistent one is
//!   [`EigenError::MissingEigenvalues`].
//! - **Small problems** ($n \le$ [`Params::dense_threshold`], or $3k > n$)
//!   use a dense solver ([`dense_eigen`]).
//! - **Large $k$** ($k >$ [`Params::slice_threshold`]) uses spectrum slicing
//!   ([`slicing`](crate#slicing)).
//!
//! # Conventions
//!
//! - Eigenvalues come back **ascending**; eigenvectors are the columns of
//!   an $n \times k$ matrix with $\Phi^\top B \Phi = I$.
//! - $A$ and a sparse $B$ are stored with **both triangles**.
//! - Deterministic: the start block is seeded ([`Params::seed`]) with a
//!   local SplitMix64; with [`Par::Seq`](faer::Par::Seq) two runs give
//!   identical bits.
//!
//! # Choice of $\sigma$
//!
//! [`Shift::Auto`] sets $\sigma = -10^{-4} s$, $s$ the mean of
//! $a_{ii}/b_{ii}$ (for a cotangent Laplacian $\approx \lambda_{\max}/2$).
//! Below $0$, so that $W - \sigma D$ is positive definite for a positive
//! semi-definite $W$ (even a disconnected one) and the $k$ smallest
//! eigenvalues come back; small, because convergence of $\lambda_j$ depends
//! on the relative gaps of $1/(\lambda_j - \sigma)$, which are best when
//! $|\sigma| \ll \lambda_j$; scale-covariant, so units do not matter. The
//! price, a condition number $\sim 10^4$ of $W - \sigma D$, is harmless.
//!
//! # Slicing
//!
//! See the `slicing` module docs: consecutive intervals, each with its own
//! shift and numeric factorization, proved complete by inertia counts at
//! the shared interval ends.
//!
//! # Example
//!
//! ```
//! use cqhb_lanczos::{MassMatrix, Params, Pencil, solve};
//! use faer::sparse::{SparseColMat, Triplet};
//! // A path graph Laplacian with unit masses: eigenvalues 2 − 2cos(πj/n).
//! let n = 50;
//! let mut t = Vec::new();
//! for i in 0..n {
//!     let deg = if i == 0 || i == n - 1 { 1.0 } else { 2.0 };
//!     t.push(Triplet::new(i, i, deg));
//!     if i + 1 < n {
//!         t.push(Triplet::new(i, i + 1, -1.0));
//!         t.push(Triplet::new(i + 1, i, -1.0));
//!     }
//! }
//! let a = SparseColMat::<usize, f64>::try_new_from_triplets(n, n, &t)?;
//! let b = vec![1.0; n];
//! let pencil = Pencil::new(a.as_ref(), MassMatrix::Diagonal(&b))?;
//! let eig = solve(&pencil, &Params::with_k(3))?;
//! let exact = |j: f64| 2.0 - 2.0 * (std::f64::consts::PI * j / n as f64).cos();
//! for j in 0..3 {
//!     assert!((eig.values[j] - exact(j as f64)).abs() < 1e-12);
//! }
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! # Files
//!
//! This crate computes; it writes no files. The `.npy` arrays and the
//! `eigs.json` report of `cqhb eigs` are written by `cqhb-io`
//! (`cqhb_io::eigs_dir`, `cqhb_io::npy`).
//!
//! # Features
//!
//! - `nested-dissection` (off): the `ordering` module and
//!   `Ordering::NestedDissection`, a multilevel nested-dissection ordering
//!   kept for experiments.
#![deny(missing_docs)]

mod block_lanczos;
mod dense;
mod error;
pub mod inertia;
mod info;
mod kernels;
mod operator;
#[cfg(feature = "nested-dissection")]
pub mod ordering;
mod params;
mod pencil;
mod residual;
mod rng;
mod rows;
mod shift_invert;
mod slicing;
mod solve;
mod supernodal_solve;

pub use dense::dense_eigen;
pub use error::EigenError;
pub use inertia::{Inertia, count_below};
pub use info::{InertiaCheck, Info, Method, Profile};
pub use operator::{Operator, PencilOperator};
#[cfg(feature = "nested-dissection")]
pub use ordering::{NestedDissectionParams, SeparatorMethod, nested_dissection};
pub use params::{
    AUTO_SHIFT_FACTOR, DEFAULT_BLOCK_SIZE, DEFAULT_DENSE_THRESHOLD, DEFAULT_K,
    DEFAULT_MAX_RESTARTS, DEFAULT_SLICE_SIZE, DEFAULT_SLICE_THRESHOLD, DEFAULT_TOLERANCE,
    MAX_AUTO_BLOCK_SIZE, Params, Progress, Shift,
};
pub use pencil::{MassMatrix, OUTLIER_FACTOR, Pencil};
pub use residual::backward_errors;
pub use shift_invert::{Factorization, Ordering};
pub use solve::{Eigen, resolve_shift, solve, solve_with_progress};
