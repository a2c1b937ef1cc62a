//! Sylvester's law of inertia: counting eigenvalues below a shift.
//!
//! For a symmetric $A$ and a symmetric positive definite $B$, the pencil
//! $A - \lambda B$ has as many eigenvalues below $\sigma$ as the congruent
//! $A - \sigma B = P L D L^\top P^\top$ has negative pivots in $D$. The count
//! is exact as long as no eigenvalue lies within rounding distance of
//! $\sigma$ (then the pivot signs near it are ambiguous, and a zero pivot is
//! reported as [`EigenError::SingularShift`]).

use faer::Par;

use crate::error::EigenError;
use crate::pencil::Pencil;
use crate::shift_invert::{Factorization, Ordering};

/// The inertia $(\nu_-, \nu_0, \nu_+)$ of $A - \sigma B$: the numbers of
/// eigenvalues of the pencil below, at and above $\sigma$.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Inertia {
    /// Negative pivots: eigenvalues below $\sigma$.
    pub negative: usize,
    /// Zero pivots (a successful factorization has none).
    pub zero: usize,
    /// Positive pivots: eigenvalues above $\sigma$.
    pub positive: usize,
}

impl Inertia {
    /// Counts one pivot $d$ of an $LDL^\top$ factorization.
    pub(crate) fn add_pivot(&mut self, d: f64) {
        if d > 0.0 {
            self.positive += 1;
        } else if d < 0.0 {
            self.negative += 1;
        } else {
            self.zero += 1;
        }
    }
}

/// The number of eigenvalues of $A x = \lambda B x$ strictly below `sigma`,
/// from one sparse $LDL^\top$ factorization (symbolic and numeric) of
/// $A - \sigma B$.
///
/// For several shifts on one pencil, build a [`Factorization`] once and call
/// [`Factorization::inertia_at`], which reuses the symbolic part.
///
/// # Errors
/// [`EigenError::SingularShift`] when `sigma` is numerically an eigenvalue;
/// [`EigenError::Factorization`] when memory runs out.
pub fn count_below(pencil: &Pencil<'_>, sigma: f64) -> Result<usize, EigenError> {
    let f = Factorization::new(pencil, sigma, Ordering::Amd, Par::Seq)?;
    Ok(f.inertia().negative)
}
