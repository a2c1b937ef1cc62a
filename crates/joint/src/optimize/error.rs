//! Errors of [`minimize`](super::minimize).

use faer::Mat;

use super::Info;
use crate::manifold::ManifoldError;

/// Errors of [`minimize`](super::minimize).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum OptimizeError {
    /// A parameter is out of range.
    #[error("invalid optimizer parameter: {0}")]
    InvalidParams(&'static str),
    /// The starting point does not match the manifold.
    #[error("starting point: {0}")]
    Manifold(#[from] ManifoldError),
    /// The starting point is not on the manifold.
    #[error("starting point is off the manifold: factor {factor} has ||AᵀA − I||_F = {error:e}")]
    InfeasibleStart {
        /// Index of the factor.
        factor: usize,
        /// Its $\lVert A^\top A - I\rVert_F$.
        error: f64,
    },
    /// The objective, its gradient or the gradient's norm is not finite at
    /// the starting point (e.g. weights so large that squares overflow).
    #[error(
        "objective ({value:e}), its gradient or the gradient's norm is not finite at the starting point"
    )]
    NonFiniteStart {
        /// $f(x_0)$.
        value: f64,
    },
    /// The iteration stopped without meeting a success criterion
    /// ([`StopReason::MaxIterations`](super::StopReason::MaxIterations) or
    /// [`StopReason::LineSearchFailed`](super::StopReason::LineSearchFailed)).
    /// Carries the best point found (the last accepted iterate) and the
    /// diagnostics.
    #[error(
        "no convergence ({:?}) after {} iterations: gradient norm {:e} > tolerance {:e}",
        info.stop_reason, info.iterations, info.final_gradient_norm, info.gradient_tolerance
    )]
    NotConverged {
        /// The best point found.
        best: Vec<Mat<f64>>,
        /// Diagnostics of the run.
        info: Box<Info>,
    },
}
