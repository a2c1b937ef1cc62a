//! Diagnostics of a run of [`minimize`](super::minimize).

use std::time::Duration;

/// Why the iteration stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum StopReason {
    /// The Riemannian gradient norm met the tolerance (success).
    GradientTolerance,
    /// The objective sits at its floating-point floor: it decreased by less
    /// than the stall tolerance over the stall window, or a line search
    /// failed while the predicted decrease was below the rounding noise of
    /// $f$ (success, but the gradient tolerance was not met — inspect
    /// [`Info::final_gradient_norm`]).
    Stalled,
    /// The iteration budget ran out (failure: [`OptimizeError::NotConverged`](super::OptimizeError::NotConverged)).
    MaxIterations,
    /// No step along steepest descent satisfied the line search (failure).
    LineSearchFailed,
}

impl StopReason {
    /// Whether this reason is a successful termination.
    pub fn is_success(self) -> bool {
        matches!(self, StopReason::GradientTolerance | StopReason::Stalled)
    }
}

/// What happened in a run.
#[derive(Clone, Debug, PartialEq)]
pub struct Info {
    /// Accepted steps.
    pub iterations: usize,
    /// Cost evaluations (value and gradient), including the starting point.
    pub evaluations: usize,
    /// $f$ at the start and after every accepted step (non-increasing).
    pub objective_trace: Vec<f64>,
    /// $\lVert\operatorname{grad} f\rVert$ at the start and after every accepted step.
    pub gradient_norm_trace: Vec<f64>,
    /// Final objective.
    pub final_objective: f64,
    /// Final Riemannian gradient norm.
    pub final_gradient_norm: f64,
    /// The gradient tolerance that was used, $\max(\tau_{abs}, \tau_{rel}\lVert\operatorname{grad} f(x_0)\rVert)$.
    pub gradient_tolerance: f64,
    /// How often L-BFGS fell back to steepest descent.
    pub steepest_descent_fallbacks: usize,
    /// Hessian-vector products (inner iterations of the trust-region
    /// method; 0 for the line-search methods).
    pub hessian_products: usize,
    /// Trust-region steps that were rejected (the radius shrank instead).
    pub rejected_steps: usize,
    /// Points at which the trust region rebuilt the cost's preconditioner
    /// ([`Cost::adapt_preconditioner`](crate::Cost::adapt_preconditioner)).
    pub preconditioner_rebuilds: usize,
    /// Rebuilds the cost refused (a factorization failed at the point); the
    /// preconditioner then in use is the point-independent one.
    pub failed_rebuilds: usize,
    /// Largest $\lVert A_s^\top A_s - I\rVert_F$ of the returned point.
    pub feasibility_error: f64,
    /// Wall-clock time.
    pub elapsed: Duration,
    /// Why the iteration stopped.
    pub stop_reason: StopReason,
}

impl Info {
    /// The record of a run that starts at objective `f` with gradient norm
    /// `gnorm` (one evaluation so far), stopping at `gradient_tolerance`;
    /// the stop reason stays [`StopReason::MaxIterations`] until the loop sets it.
    pub(crate) fn start(
        f: f64,
        gnorm: f64,
        gradient_tolerance: f64,
        start: std::time::Instant,
    ) -> Info {
        Info {
            iterations: 0,
            evaluations: 1,
            objective_trace: vec![f],
            gradient_norm_trace: vec![gnorm],
            final_objective: f,
            final_gradient_norm: gnorm,
            gradient_tolerance,
            steepest_descent_fallbacks: 0,
            hessian_products: 0,
            rejected_steps: 0,
            preconditioner_rebuilds: 0,
            failed_rebuilds: 0,
            feasibility_error: 0.0,
            elapsed: start.elapsed(),
            stop_reason: StopReason::MaxIterations,
        }
    }
}
