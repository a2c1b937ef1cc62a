//! Parameters of [`minimize`](super::minimize).

use crate::manifold::Retraction;

/// The optimization method.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Method {
    /// Riemannian L-BFGS with a weak Wolfe line search (default of the
    /// generic optimizer).
    #[default]
    Lbfgs,
    /// Riemannian steepest descent with Armijo backtracking.
    GradientDescent,
    /// Riemannian trust-region method with a truncated (Steihaug–Toint)
    /// conjugate-gradient inner solver on the exact Riemannian Hessian
    /// ([`Cost::hessian_vector`](crate::Cost::hessian_vector)), preconditioned
    /// by the cost's preconditioner; see [`TrustRegionParams`]. The default
    /// of the coupled problem ([`CoupleParams::new`](crate::CoupleParams::new)):
    /// there it needs 10–40 times fewer outer iterations than L-BFGS and is
    /// faster per solve except on nearly degenerate spectra (see the
    /// [module docs](super#which-method)).
    TrustRegion,
}

/// Parameters of [`Method::TrustRegion`].
///
/// The inner solver stops at the trust-region boundary, at negative
/// curvature, after [`TrustRegionParams::max_inner`] Hessian products, or
/// when the residual of the Newton equation satisfies
/// $\lVert r_j\rVert \le \lVert r_0\rVert\min(\lVert r_0\rVert^\theta, \kappa)$
/// (superlinear local convergence for $\theta > 0$). A step $\eta$ is
/// accepted when $\rho = (f(x) - f(R_x\eta)) / (m(0) - m(\eta)) > \rho'$
/// **and** $f(R_x\eta) \le f(x)$; the radius is quartered when
/// $\rho < 1/4$ and doubled (up to [`TrustRegionParams::max_radius_factor`]
/// times the initial radius) when $\rho > 3/4$ and the step reached the boundary.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrustRegionParams {
    /// Maximum inner (conjugate-gradient) iterations per outer step; `0`
    /// means the manifold dimension. Default 0.
    pub max_inner: usize,
    /// $\kappa$ of the inner stopping rule. Default $0.2$.
    pub kappa: f64,
    /// $\theta$ of the inner stopping rule. Default $0.25$: with the
    /// preconditioned gradient norms of the coupled problem
    /// ($\lVert r_0\rVert \lesssim 10^{-1}$), $\theta = 1$ makes every
    /// inner solve quadratic-accurate, which costs more Hessian products
    /// (about twice as many on the random and real-data bench problems)
    /// than the few extra outer iterations of a looser solve.
    pub theta: f64,
    /// $\rho'$, the acceptance threshold, in $[0, 1/4)$. Default $0.1$.
    pub rho_prime: f64,
    /// The initial radius, in the norm of the preconditioner (the
    /// $P^{-1}$-norm; the Frobenius norm without one), as a multiple of the
    /// length $\sqrt{\langle g, Pg\rangle}$ of the preconditioned gradient
    /// step. Default $3$: the number of Hessian products varies by about
    /// ±20 % with this factor, without a trend, between 1 and 100; 3 did
    /// best on the random and real-data bench problems.
    pub initial_radius_factor: f64,
    /// The largest radius as a multiple of the initial one. Default $10^3$.
    pub max_radius_factor: f64,
    /// When an inner solve takes at least this many Hessian products, the
    /// cost's preconditioner is rebuilt
    /// ([`Cost::adapt_preconditioner`](crate::Cost::adapt_preconditioner))
    /// at the point of the next solve and kept until the next such rebuild,
    /// the radius rescaled to the new norm; `0` never rebuilds. Long inner
    /// solves mark the local phase, where a model of the Hessian at the
    /// point beats one of the start; a rebuild costs about ten inner steps,
    /// so short solves keep the model they have. Default 20.
    pub rebuild_after: usize,
    /// Rebuilds happen only once the gradient norm is at most this
    /// fraction of its starting value. Default $10^{-2}$: the global phase
    /// runs as without rebuilds, so the same basin (and minimum) is reached;
    /// rebuilding from the start ended in other local minima on some
    /// cross-class pairs.
    pub rebuild_gradient: f64,
}

impl Default for TrustRegionParams {
    fn default() -> Self {
        Self {
            max_inner: 0,
            kappa: 0.2,
            theta: 0.25,
            rho_prime: 0.1,
            initial_radius_factor: 3.0,
            max_radius_factor: 1e3,
            rebuild_after: 20,
            rebuild_gradient: 1e-2,
        }
    }
}

/// Line search parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LineSearchParams {
    /// Armijo (sufficient decrease) constant $c_1 \in (0, 1)$. Default $10^{-4}$.
    pub armijo: f64,
    /// Weak Wolfe curvature constant $c_2 \in (c_1, 1)$, used by L-BFGS only;
    /// `None` disables the curvature test (pure Armijo backtracking).
    /// Default `Some(0.9)`, the usual value for quasi-Newton methods.
    pub wolfe: Option<f64>,
    /// Step reduction factor of backtracking, in $(0, 1)$. Default $0.5$.
    pub backtrack: f64,
    /// Maximum cost evaluations per line search. Default 40.
    pub max_evaluations: usize,
    /// Length (in the ambient Frobenius norm) of the very first trial step,
    /// taken along steepest descent: $t_0 = \min(1, \ell_0 / \lVert\operatorname{grad} f\rVert)$
    /// with $\ell_0$ this value. Default $0.1$ (a Stiefel point has norm
    /// $\sqrt{k}$).
    pub initial_step_length: f64,
}

impl Default for LineSearchParams {
    fn default() -> Self {
        Self {
            armijo: 1e-4,
            wolfe: Some(0.9),
            backtrack: 0.5,
            max_evaluations: 40,
            initial_step_length: 0.1,
        }
    }
}

/// Parameters of [`minimize`](super::minimize).
///
/// The iteration stops successfully when the Riemannian gradient norm
/// satisfies $\lVert\operatorname{grad} f(x)\rVert \le \max(\tau_{abs},
/// \tau_{rel}\lVert\operatorname{grad} f(x_0)\rVert)$
/// ([`StopReason::GradientTolerance`](super::StopReason::GradientTolerance)), or when
/// the objective stalls: $f_{i-m} - f_i \le \tau_{stall}\,|f_i|$ over the
/// last $m$ = [`Params::stall_iterations`] iterations
/// ([`StopReason::Stalled`](super::StopReason::Stalled)). It fails after
/// [`Params::max_iterations`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Params {
    /// Method. Default [`Method::Lbfgs`] (the coupled problem's
    /// [`CoupleParams::new`](crate::CoupleParams::new) uses [`Method::TrustRegion`]).
    pub method: Method,
    /// L-BFGS memory (number of stored pairs). Default 10.
    pub memory: usize,
    /// Transport every stored pair to the new tangent space at each
    /// iteration (the textbook Riemannian L-BFGS), instead of forming only the
    /// newest pair in the new tangent space and projecting the two-loop
    /// result onto it. Default `false`: on random coupled problems both
    /// need about the same number of iterations, and skipping the $4m$
    /// projections per iteration halves its cost. The projected
    /// direction $d = -\Pi_x(Hg)$ is still a descent direction, since $H$
    /// is positive definite and $g$ tangent: $\langle g, d\rangle = -\langle g, Hg\rangle$.
    pub transport_memory: bool,
    /// Use the cost's preconditioner ([`Cost::precondition`](crate::Cost::precondition)),
    /// if it has one, as L-BFGS's initial inverse Hessian $H_0 = \gamma P$
    /// and for its steepest-descent steps. Default `true`. Gradient descent
    /// never preconditions.
    pub precondition: bool,
    /// Iteration budget. Default 2000.
    pub max_iterations: usize,
    /// $\tau_{abs}$. Default $10^{-12}$.
    pub gradient_abs_tolerance: f64,
    /// $\tau_{rel}$. Default $10^{-5}$: the error of the minimizer is about
    /// $\lVert\operatorname{grad} f\rVert/h$ ($h$ the curvature), while the
    /// gradient cannot be driven below $\sim\sqrt{\epsilon |f| h}$, so much
    /// smaller values end at the floating-point floor ([`StopReason::Stalled`](super::StopReason::Stalled)).
    pub gradient_rel_tolerance: f64,
    /// $m$ of the stall test; 0 disables it. Default 20.
    pub stall_iterations: usize,
    /// $\tau_{stall}$. Default $10^{-10}$: twenty iterations that change $f$
    /// by less than $10^{-10}|f|$ mean the remaining progress is negligible
    /// for the diagnostics we report (ratios to 3 digits); flat problems
    /// (near-degenerate eigenvalues, few or noisy correspondences) otherwise
    /// spend thousands of iterations polishing the gradient.
    pub stall_tolerance: f64,
    /// Retraction. Default [`Retraction::Qr`].
    pub retraction: Retraction,
    /// Largest accepted $\lVert X_0^\top X_0 - I\rVert_F$ per factor for the
    /// starting point. Default $10^{-8}$.
    pub feasibility_tolerance: f64,
    /// Line search (L-BFGS and gradient descent).
    pub line_search: LineSearchParams,
    /// The trust-region method's parameters ([`Method::TrustRegion`]).
    pub trust_region: TrustRegionParams,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            method: Method::Lbfgs,
            memory: 10,
            transport_memory: false,
            precondition: true,
            max_iterations: 2000,
            gradient_abs_tolerance: 1e-12,
            gradient_rel_tolerance: 1e-5,
            stall_iterations: 20,
            stall_tolerance: 1e-10,
            retraction: Retraction::Qr,
            feasibility_tolerance: 1e-8,
            line_search: LineSearchParams::default(),
            trust_region: TrustRegionParams::default(),
        }
    }
}

impl Params {
    /// Checks the ranges of the parameters; returns a description of the
    /// first violation.
    pub(crate) fn validate(&self) -> Result<(), &'static str> {
        let ls = &self.line_search;
        if !(ls.armijo > 0.0 && ls.armijo < 1.0) {
            return Err("line_search.armijo must lie in (0, 1)");
        }
        if let Some(c2) = ls.wolfe
            && !(c2 > ls.armijo && c2 < 1.0)
        {
            return Err("line_search.wolfe must lie in (armijo, 1)");
        }
        if !(ls.backtrack > 0.0 && ls.backtrack < 1.0) {
            return Err("line_search.backtrack must lie in (0, 1)");
        }
        if ls.max_evaluations == 0 {
            return Err("line_search.max_evaluations must be positive");
        }
        if !(ls.initial_step_length > 0.0 && ls.initial_step_length.is_finite()) {
            return Err("line_search.initial_step_length must be positive and finite");
        }
        if !(self.gradient_abs_tolerance >= 0.0 && self.gradient_rel_tolerance >= 0.0) {
            return Err("gradient tolerances must be non-negative");
        }
        if self.stall_tolerance.is_nan() || self.stall_tolerance < 0.0 {
            return Err("stall_tolerance must be non-negative");
        }
        let tr = &self.trust_region;
        if !(tr.kappa > 0.0 && tr.kappa < 1.0) {
            return Err("trust_region.kappa must lie in (0, 1)");
        }
        if !(tr.theta >= 0.0 && tr.theta.is_finite()) {
            return Err("trust_region.theta must be finite and >= 0");
        }
        if !(tr.rho_prime >= 0.0 && tr.rho_prime < 0.25) {
            return Err("trust_region.rho_prime must lie in [0, 1/4)");
        }
        if !(tr.initial_radius_factor > 0.0 && tr.initial_radius_factor.is_finite()) {
            return Err("trust_region.initial_radius_factor must be positive and finite");
        }
        if !(tr.rebuild_gradient >= 0.0 && tr.rebuild_gradient.is_finite()) {
            return Err("trust_region.rebuild_gradient must be finite and >= 0");
        }
        if tr.max_radius_factor.is_nan() || tr.max_radius_factor < 1.0 {
            return Err("trust_region.max_radius_factor must be >= 1");
        }
        if self.feasibility_tolerance.is_nan() || self.feasibility_tolerance < 0.0 {
            return Err("feasibility_tolerance must be non-negative");
        }
        Ok(())
    }
}
