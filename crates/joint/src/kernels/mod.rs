//! The numerical machinery under the paper's objects: allocation-free
//! kernels on flat vectors and small dense matrices. Nothing here knows
//! about Laplacians, shapes or couplings; the coupled objective, its
//! Hessian and its preconditioner ([`crate::coupled`]) and the optimizers
//! ([`crate::optimize`]) call these kernels.
//!
//! - [`vector`]: SIMD kernels on contiguous `f64` slices (dot products,
//!   $y \leftarrow y + \alpha x$ and its fused forms, entrywise products, a
//!   register-blocked small matrix product) and [`vector::Aligned`] storage.
//! - [`spd`]: batched inversion of the $k$ small symmetric positive definite
//!   matrices of the Woodbury preconditioner, one matrix per SIMD lane.
//! - [`flat`]: the flat layout of tangent vectors on a product of Stiefel
//!   manifolds and the optimizers' allocation-free tangent projection and
//!   retraction on it.
//! - [`linalg`]: small dense helpers on column-major [`faer::Mat`]
//!   (Frobenius products and norms, $X^\top Y$, $XY$); plain loops and faer
//!   products, no SIMD of our own.
//! - [`scratch`]: work buffers reused across the `&self` calls of a
//!   [`Cost`](crate::Cost).
//!
//! # Contract
//!
//! - **Shapes.** Matrices are column-major. A flat vector holds the factors
//!   of a product manifold one after another, each column-major
//!   ([`flat::Layout`]); a slice kernel takes slices of equal length and
//!   panics otherwise (a programmer error). Sizes are those of the coupled
//!   problem: $k \lesssim 50$, $k' \lesssim 100$, flat vectors of a few
//!   thousand entries.
//! - **Alignment.** None is required: every slice kernel handles any start
//!   and any length (a SIMD body and a scalar tail). [`vector::Aligned`]
//!   gives 64-byte alignment where it pays: the preconditioner's cores,
//!   read whole at every application.
//! - **Determinism.** A SIMD kernel's order of operations depends only on
//!   the lengths and on the instruction set found at run time, never on
//!   timing; everything is single-threaded ([`faer::Par::Seq`]). Results
//!   are bit-for-bit reproducible on one machine; across machines with
//!   different SIMD widths they agree to rounding. Callers rely on this:
//!   the trust region's Hessian-product counts change with the last bits
//!   of the preconditioner, so a change to a kernel's order of operations
//!   is a change of behaviour.
//!
//! # What is SIMD and why
//!
//! The crate is compiled for the baseline x86-64 target, where plain loops
//! run two lanes wide (SSE2), while faer's products dispatch at run time to
//! AVX2 or AVX-512. The kernels of [`vector`] and [`spd`] dispatch the same
//! way, through `pulp` (faer's SIMD layer; AVX-512 with the workspace's
//! `x86-v4` feature, else AVX2 with FMA), with fused multiply-adds and
//! independent accumulators. They exist because at these sizes faer's
//! general routines are dominated by per-call overhead: the optimizers'
//! vector updates are single fused passes (a quarter of the time of the
//! SSE2 loop), the $k$ products with the $L\times L$ Woodbury cores are one
//! register-blocked kernel rather than $k$ faer calls, and inverting the $k$
//! cores side by side in SIMD lanes takes about a third of the time of
//! faer's Cholesky factorization and inverse one matrix at a time. Larger
//! products (the Hessian's, the preconditioner's products with the coupling
//! rows) stay with faer, whose micro-kernels a hand-written small GEMM did
//! not beat. [`flat`], [`linalg`] and [`scratch`] use plain loops and faer.

pub(crate) mod flat;
pub(crate) mod linalg;
pub(crate) mod scratch;
pub(crate) mod spd;
pub(crate) mod vector;
