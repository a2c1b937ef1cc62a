//! The coupled quasi-harmonic bases problem (paper §3, eqs. 9–11) for two or
//! more shapes.
//!
//! - [`input`](ShapeSpectrum): the plain data — eigenvalues per shape, and
//!   per coupling the eigenvector rows at the corresponding points.
//! - [`Penalty`]: eq. 9 (`Off`) or eq. 11 (`Ordered`, default).
//! - [`CoupledProblem`]: the normalized objective as a [`Cost`](crate::Cost).
//! - [`couple`] / [`couple_from`]: build, initialize (eq. 17), optimize,
//!   diagnose.

mod couple;
mod coupling_term;
mod input;
mod penalty;
mod problem;

pub use couple::{CoupleInfo, CoupleParams, Init, couple, couple_from};
pub(crate) use coupling_term::residual;
pub use input::{Coupling, Mass, ShapeSpectrum};
pub use penalty::Penalty;
pub use problem::{CoupledProblem, CouplingScaling, EigenvalueScaling, ObjectiveTerms};
