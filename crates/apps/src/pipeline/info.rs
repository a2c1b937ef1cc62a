//! What the pipeline reports besides the bases.

use super::params::Method;

/// Seconds spent per phase.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Timings {
    /// The eigensolves, wall clock (assembly included; 0 when the bases
    /// came in computed).
    pub eigensolve: f64,
    /// The coupling: coupling rows, optimization or closed form, diagnostics.
    pub optimize: f64,
    /// Everything (validation and sampling included).
    pub total: f64,
}

/// Diagnostics of coupled bases.
///
/// Off/diag ratios are
/// $\lVert\operatorname{off}(\hat\Phi_s^\top W_s\hat\Phi_s)\rVert_F /
/// \lVert\operatorname{diag}(\hat\Phi_s^\top W_s\hat\Phi_s)\rVert_F$ (0 for the
/// eigenbasis; [`cqhb_joint::diagnostics::off_diagonal_ratio`]); coupling
/// residuals $\lVert(P\bar\Phi_s A_s - Q\bar\Phi_t A_t)V\rVert_F$ (rows of
/// function couplings in place of $P\bar\Phi_s$, $Q\bar\Phi_t$).
#[derive(Debug, Clone, PartialEq)]
pub struct Info {
    /// How the bases were coupled.
    pub method: Method,
    /// Per shape, the off/diag ratio at the start: the optimizer's start
    /// (eq. 17) for [`Method::Optimize`], the separate eigenbases
    /// $A_s = I_{k'\times k}$ otherwise.
    pub initial_off_diagonal_ratio: Vec<f64>,
    /// Per shape, the off/diag ratio of the coupled basis.
    pub off_diagonal_ratio: Vec<f64>,
    /// Per coupling, the residual at the start (as the ratios).
    pub initial_coupling_residual: Vec<f64>,
    /// Per coupling, the residual of the coupled bases.
    pub coupling_residual: Vec<f64>,
    /// The optimizer's runs: one for [`Method::Optimize`], one per band for
    /// [`Method::Bands`], none for [`Method::Procrustes`].
    pub optimizer: Vec<cqhb_joint::optimize::Info>,
    /// Whether the optimizer met its stopping rule; `false` means the
    /// returned point is the best one found within the budget.
    pub converged: bool,
    /// Where the time went.
    pub timings: Timings,
}
