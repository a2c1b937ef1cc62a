//! The error type of the eigensolver, with diagnostics.

/// Everything that can go wrong in [`solve`](crate::solve) and its helpers.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum EigenError {
    /// More eigenpairs were asked for than the problem has.
    #[error("asked for k = {k} eigenpairs of a problem of size n = {n}: k must be at most n")]
    TooManyEigenpairs {
        /// The requested number of eigenpairs.
        k: usize,
        /// The size of the problem.
        n: usize,
    },
    /// A parameter out of its range.
    #[error("parameter {name} = {value} is invalid: it must be {requirement}")]
    InvalidParameter {
        /// Name of the field of [`Params`](crate::Params).
        name: &'static str,
        /// The value given, formatted.
        value: String,
        /// What it must be.
        requirement: &'static str,
    },
    /// The matrices do not form a valid pencil (shapes, finiteness, mass).
    #[error("invalid pencil: {0}")]
    InvalidPencil(String),
    /// $A - \sigma B$ could not be factored: a zero pivot in $LDL^\top$
    /// (the shift is an eigenvalue, or too close to one).
    #[error(
        "A − σB is singular for σ = {sigma} (zero pivot at permuted index {pivot}); move the shift"
    )]
    SingularShift {
        /// The shift.
        sigma: f64,
        /// The index (in the fill-reducing order) of the zero pivot.
        pivot: usize,
    },
    /// Another failure of the sparse factorization (out of memory).
    #[error("sparse factorization failed: {0}")]
    Factorization(String),
    /// The dense eigensolver failed.
    #[error("dense eigensolver failed: {0}")]
    Dense(String),
    /// The iteration budget ran out before the wanted pairs converged. The
    /// pairs that did converge are returned, ascending.
    #[error(
        "no convergence after {restarts} restarts and {solves} solves: {} of {wanted} \
         eigenpairs converged to the tolerance {tolerance:e}{}; try an explicit shift \
         slightly below the smallest wanted eigenvalue (Params::shift = Shift::Value, \
         `cqhb eigs --sigma`), a larger basis (Params::max_basis) or more restarts \
         (Params::max_restarts)",
        values.len(),
        converged_summary(values, residuals)
    )]
    NoConvergence {
        /// Number of pairs wanted.
        wanted: usize,
        /// Eigenvalues that converged, ascending.
        values: Vec<f64>,
        /// Their backward errors (see the crate docs).
        residuals: Vec<f64>,
        /// Restarts performed.
        restarts: usize,
        /// Operator applications (vector solves).
        solves: usize,
        /// The tolerance.
        tolerance: f64,
    },
    /// The inertia count disagrees with the eigenvalues found, even after
    /// the retries of [`Params::inertia_retries`](crate::Params::inertia_retries).
    #[error(
        "Sylvester inertia counts {expected} eigenvalues in [{lo}, {hi}) but {found} were \
         found there"
    )]
    MissingEigenvalues {
        /// Lower end of the checked interval.
        lo: f64,
        /// Upper end of the checked interval.
        hi: f64,
        /// Eigenvalues in the interval according to the inertia of $LDL^\top$.
        expected: usize,
        /// Eigenvalues found in the interval.
        found: usize,
    },
}

/// ", converged λ in [a, b], largest backward error e" for the message of
/// [`EigenError::NoConvergence`], or nothing when none converged.
fn converged_summary(values: &[f64], residuals: &[f64]) -> String {
    match (values.first(), values.last()) {
        (Some(lo), Some(hi)) => format!(
            " (converged λ in [{lo:e}, {hi:e}], largest backward error {:.1e})",
            residuals.iter().fold(0.0f64, |m, r| m.max(*r))
        ),
        _ => String::new(),
    }
}
