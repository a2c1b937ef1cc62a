//! Coupled quasi-harmonic bases (Kovnatsky, Bronstein, Bronstein, Glashoff,
//! Kimmel, *Coupled quasi-harmonic bases*, Eurographics 2013, §3).
//!
//! Given, for each of $N \ge 1$ shapes, the first $k'$ Laplace–Beltrami
//! eigenvalues $\bar\Lambda_s$ (ascending) and, for each pair of shapes
//! with correspondences, the rows $P\bar\Phi_s$, $Q\bar\Phi_t$ of the
//! $D$-orthonormal eigenvectors at the corresponding points, find
//! $A_s \in \mathbb{R}^{k'_s\times k}$, $A_s^\top A_s = I_k$, minimizing
//!
//! $$\sum_s \big\lVert A_s^\top\tilde\Lambda_s A_s - \tilde\Lambda_{s,k}\big\rVert_F^2
//! + \sum_{(s,t)} \frac{\mu}{c_{st}}\big\lVert (P\bar\Phi_s A_s - Q\bar\Phi_t A_t)V\rVert_F^2$$
//!
//! (eq. 11; eq. 9's $\operatorname{off}(\cdot)$ as an option), with
//! normalized eigenvalues $\tilde\Lambda_s = \bar\Lambda_s/\lambda_{s,\max}$
//! and coupling energies $c_{st}$ ([`EigenvalueScaling`],
//! [`CouplingScaling`]; raw variants reproduce the paper's eq. 10 exactly).
//! The coupled bases are $\hat\Phi_s = \bar\Phi_s A_s$; they stay
//! $D$-orthonormal and $\hat\Phi_s^\top W_s\hat\Phi_s = A_s^\top\bar\Lambda_s A_s$.
//!
//! # Layers
//!
//! - [`manifold`]: Stiefel manifolds and their products (projection,
//!   QR / polar retraction, transport by projection).
//! - [`Cost`] and [`optimize`]: Riemannian L-BFGS, trust region and
//!   gradient descent on any [`Cost`]; they know nothing about Laplacians.
//! - [`coupled`]: the paper's problem, one file per object — the inputs,
//!   the penalties of eqs. 9 and 11, the coupling term of eq. 10, their
//!   normalization and the objective (value and gradient) — then the
//!   objective's Hessian and its Woodbury preconditioner, and [`couple`],
//!   the entry point.
//! - [`init`] (eq. 17), [`procrustes`] (eqs. 12–13, $\mu\to\infty$),
//!   [`diagnostics`] (off/diag ratio, coupling residual, $\hat\Phi = \bar\Phi A$),
//!   [`band`] (band-wise computation).
//! - `kernels` (private): the numerical machinery under all of these — SIMD
//!   kernels on flat vectors, the batched inversion of the preconditioner's
//!   small SPD cores, the optimizers' flat tangent vectors with their
//!   projection and retraction, small dense helpers and reusable work
//!   buffers. It knows nothing of the paper; the layers above call it, never
//!   the reverse.
//!
//! This crate depends on neither the Laplacian nor the eigensolver crate: it
//! takes plain data. It is deterministic (no randomness at all) and runs
//! single-threaded ([`faer::Par::Seq`]).
//!
//! # Example
//!
//! ```
//! use cqhb_joint::{couple, CoupleParams, Coupling, ShapeSpectrum};
//! use faer::Mat;
//!
//! // Two shapes with the same spectrum; shape 1's eigenvectors are shape 0's
//! // with the sign of φ₂ flipped.
//! let evals = vec![0.0, 1.0, 2.0, 3.0];
//! let rows0 = Mat::from_fn(6, 4, |i, j| ((i * 7 + j * 3) % 5) as f64 - 2.0);
//! let rows1 = Mat::from_fn(6, 4, |i, j| if j == 1 { -rows0[(i, j)] } else { rows0[(i, j)] });
//! let shapes = [ShapeSpectrum::new(evals.clone()), ShapeSpectrum::new(evals)];
//! let couplings = [Coupling::new(0, 1, rows0, rows1)];
//! let (a, info) = couple(&shapes, &couplings, &CoupleParams::new(3)).unwrap();
//! assert!(info.coupling_residual[0] < 1e-8);
//! assert!((a[1][(1, 1)] + 1.0).abs() < 1e-8);
//! ```

#![deny(missing_docs)]

pub mod band;
pub mod cost;
pub mod coupled;
pub mod diagnostics;
mod error;
pub mod init;
mod kernels;
pub mod manifold;
pub mod optimize;
pub mod procrustes;
#[cfg(test)]
mod test_rng;

pub use cost::Cost;
pub use coupled::{
    CoupleInfo, CoupleParams, CoupledProblem, Coupling, CouplingScaling, EigenvalueScaling, Init,
    Mass, ObjectiveTerms, Penalty, ShapeSpectrum, couple, couple_from,
};
pub use error::{JointError, Side};
