//! The coupled quasi-harmonic bases problem (paper §3, eqs. 9–11) for two or
//! more shapes.
//!
//! The paper's objects, one file each:
//!
//! - `input.rs` ([`ShapeSpectrum`], [`Coupling`], [`Mass`]): the plain
//!   data — eigenvalues per shape, and per coupling the eigenvector rows
//!   $P\bar\Phi_s$, $Q\bar\Phi_t$ at the corresponding points.
//! - `penalty.rs` ([`Penalty`]): the off-diagonality penalties of eq. 9
//!   (`Off`) and eq. 11 (`Ordered`, default), with gradients and Hessians.
//! - `coupling_term.rs`: the coupling term of eq. 10, with gradient and Hessian.
//! - `scaling.rs` ([`EigenvalueScaling`], [`CouplingScaling`]): the
//!   normalization that makes the default $\mu = 1$ mesh-independent.
//! - `objective.rs` ([`ObjectiveTerms`], [`CoupledProblem::terms`]): the
//!   normalized objective of eqs. 10/11, its value and Euclidean gradient.
//!
//! What the optimizer needs beyond value and gradient:
//!
//! - `hessian.rs`: the Euclidean Hessian-vector product of the objective.
//! - `preconditioner.rs`: the Woodbury preconditioner, an inverse of a model
//!   of that Hessian.
//!
//! Tying them together:
//!
//! - `problem.rs` ([`CoupledProblem`]): the normalized data, built once, and
//!   the [`Cost`](crate::Cost) whose methods are the files above.
//! - `solve.rs` ([`couple`], [`couple_from`]): the entry point — build,
//!   initialize (eq. 17, [`crate::init`]), optimize ([`crate::optimize`]),
//!   diagnose ([`crate::diagnostics`]).

mod coupling_term;
mod hessian;
mod input;
mod objective;
mod penalty;
mod preconditioner;
mod problem;
mod scaling;
mod solve;

pub(crate) use coupling_term::residual;
pub use input::{Coupling, Mass, ShapeSpectrum};
pub use objective::ObjectiveTerms;
pub use penalty::Penalty;
pub use problem::CoupledProblem;
pub use scaling::{CouplingScaling, EigenvalueScaling};
pub use solve::{CoupleInfo, CoupleParams, Init, couple, couple_from};
