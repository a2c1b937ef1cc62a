//! The entry point: [`couple`] builds the [`CoupledProblem`], picks the
//! start ([`Init`]: eq. 17, identity or the Procrustes limit of eqs. 12–13),
//! runs the optimizer and reports the paper's diagnostics ([`CoupleInfo`]).

use faer::Mat;

use super::input::{Coupling, ShapeSpectrum};
use super::objective::ObjectiveTerms;
use super::penalty::Penalty;
use super::problem::CoupledProblem;
use super::scaling::{CouplingScaling, EigenvalueScaling};
use crate::error::JointError;
use crate::init::sign_init;
use crate::optimize::{self, OptimizeError};

/// The starting point of [`couple`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Init {
    /// Eq. 17: identity for the root, sign flips fixed along a spanning tree
    /// of the coupling graph ([`sign_init`]); with
    /// `cluster_tolerance` $\tau$, Procrustes rotations inside clusters of
    /// eigenvalues closer than $\tau\lambda_{\max}$ (`None`: eq. 17 exactly).
    /// Default ([`Init::DEFAULT`]): $\tau = 10^{-3}$, well below the typical
    /// gap $\lambda_{\max}/k'$ of consecutive eigenvalues and far above the
    /// eigensolver's error of a repeated eigenvalue.
    Signs {
        /// $\tau$; `None` for eq. 17 exactly.
        cluster_tolerance: Option<f64>,
    },
    /// $A_s = I_{k'\times k}$ for every shape (the separate eigenbases).
    Identity,
    /// The $\mu\to\infty$ solution: Procrustes along the spanning tree
    /// ([`procrustes`](crate::procrustes::procrustes) for the root's first
    /// edge, [`procrustes_fixed`](crate::procrustes::procrustes_fixed) for the
    /// other shapes).
    Procrustes,
}

impl Init {
    /// The default start, `Signs { cluster_tolerance: Some(1e-3) }`.
    pub const DEFAULT: Init = Init::Signs {
        cluster_tolerance: Some(1e-3),
    };
}

impl Default for Init {
    fn default() -> Self {
        Init::DEFAULT
    }
}

/// Parameters of [`couple`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CoupleParams {
    /// $k$, the number of coupled functions per shape ($k \le k'_s$).
    pub k: usize,
    /// The coupling weight $\mu \ge 0$. Under [`CouplingScaling::Energy`]
    /// (default) it is dimensionless: $\mu = 1$ weighs a relative squared
    /// coupling residual of 1 like a unit of normalized off-diagonality;
    /// under [`CouplingScaling::Raw`] it is the paper's raw weight.
    /// Default $1$ (the paper states no value).
    pub mu: f64,
    /// Default [`Penalty::Ordered`] (eq. 11), as in all the paper's experiments.
    pub penalty: Penalty,
    /// Default [`EigenvalueScaling::Largest`].
    pub eigenvalue_scaling: EigenvalueScaling,
    /// Default [`CouplingScaling::Energy`].
    pub coupling_scaling: CouplingScaling,
    /// Default [`Init::DEFAULT`] (eq. 17 with cluster rotations).
    pub init: Init,
    /// The optimizer: [`optimize::Params::default`] except for the method,
    /// the preconditioned Riemannian trust region
    /// ([`Method::TrustRegion`](optimize::Method::TrustRegion)) on the
    /// problem's exact Hessian, faster than L-BFGS at the paper's sizes
    /// except on nearly degenerate spectra (see the [`optimize`] module
    /// docs, *Which method*).
    pub optimizer: optimize::Params,
}

impl CoupleParams {
    /// Defaults for $k$ coupled functions.
    pub fn new(k: usize) -> Self {
        Self {
            k,
            mu: 1.0,
            penalty: Penalty::Ordered,
            eigenvalue_scaling: EigenvalueScaling::Largest,
            coupling_scaling: CouplingScaling::Energy,
            init: Init::DEFAULT,
            optimizer: optimize::Params {
                method: optimize::Method::TrustRegion,
                ..optimize::Params::default()
            },
        }
    }
}

/// Diagnostics of [`couple`].
#[derive(Clone, Debug, PartialEq)]
pub struct CoupleInfo {
    /// The optimizer's run.
    pub optimizer: optimize::Info,
    /// $\sigma_s$ per shape.
    pub lambda_scales: Vec<f64>,
    /// Row scales $[\alpha_e, \beta_e]$ per coupling ([`CouplingScaling`]).
    pub row_scales: Vec<[f64; 2]>,
    /// The objective terms at the starting point.
    pub initial_terms: ObjectiveTerms,
    /// The objective terms at the returned point.
    pub final_terms: ObjectiveTerms,
    /// Per shape, [`off_diagonal_ratio`](crate::diagnostics::off_diagonal_ratio) at the start.
    pub initial_off_diagonal_ratio: Vec<f64>,
    /// Per shape, the off/diag ratio of $A_s^\top\bar\Lambda_s A_s$ at the returned point.
    pub off_diagonal_ratio: Vec<f64>,
    /// Per coupling, [`coupling_residual`](crate::diagnostics::coupling_residual) at the start.
    pub initial_coupling_residual: Vec<f64>,
    /// Per coupling, $\lVert(P\bar\Phi_s A_s - Q\bar\Phi_t A_t)V\rVert_F$ at the returned point.
    pub coupling_residual: Vec<f64>,
}

/// Computes coupled bases for `shapes` coupled by `couplings`: one
/// $k'_s\times k$ matrix $A_s$ per shape with $A_s^\top A_s = I_k$, the
/// coupled basis being $\hat\Phi_s = \bar\Phi_s A_s$
/// ([`coupled_basis`](crate::diagnostics::coupled_basis)).
///
/// Minimizes the [`CoupledProblem`] objective from the [`Init`] start with
/// [`optimize::minimize`].
///
/// # Errors
///
/// Input inconsistencies by index ([`JointError`]); optimizer setup errors
/// as [`JointError::Optimize`]; a run that stops without converging as
/// [`JointError::NotConverged`] carrying the best point and its
/// [`CoupleInfo`].
pub fn couple(
    shapes: &[ShapeSpectrum],
    couplings: &[Coupling],
    params: &CoupleParams,
) -> Result<(Vec<Mat<f64>>, CoupleInfo), JointError> {
    let problem = CoupledProblem::with_params(shapes, couplings, params)?;
    let x0 = initial_point(shapes, couplings, params)?;
    run(&problem, shapes, couplings, params, x0)
}

/// [`couple`] from a given starting point `x0` (one $k'_s\times k$ matrix
/// per shape, on the Stiefel manifold); [`CoupleParams::init`] is ignored.
///
/// # Errors
///
/// As [`couple`]; [`JointError::BadStart`] when `x0` does not fit.
pub fn couple_from(
    shapes: &[ShapeSpectrum],
    couplings: &[Coupling],
    params: &CoupleParams,
    x0: Vec<Mat<f64>>,
) -> Result<(Vec<Mat<f64>>, CoupleInfo), JointError> {
    let problem = CoupledProblem::with_params(shapes, couplings, params)?;
    if let Err(e) = problem.manifold().check_point(&x0) {
        return Err(JointError::BadStart {
            expected: shapes.len(),
            reason: e.to_string(),
        });
    }
    run(&problem, shapes, couplings, params, x0)
}

impl CoupledProblem {
    /// [`CoupledProblem::new`] with the `k`, `mu`, penalty and scalings of
    /// `params` (what [`couple`] optimizes).
    ///
    /// # Errors
    ///
    /// As [`CoupledProblem::new`].
    pub fn with_params(
        shapes: &[ShapeSpectrum],
        couplings: &[Coupling],
        params: &CoupleParams,
    ) -> Result<Self, JointError> {
        CoupledProblem::new(
            shapes,
            couplings,
            params.k,
            params.mu,
            params.penalty,
            params.eigenvalue_scaling,
            params.coupling_scaling,
        )
    }
}

/// The starting point chosen by `params.init` (input already validated).
fn initial_point(
    shapes: &[ShapeSpectrum],
    couplings: &[Coupling],
    params: &CoupleParams,
) -> Result<Vec<Mat<f64>>, JointError> {
    let k = params.k;
    Ok(match params.init {
        Init::Identity => shapes
            .iter()
            .map(|s| Mat::identity(s.k_prime(), k))
            .collect(),
        Init::Signs { cluster_tolerance } => {
            if cluster_tolerance.is_some_and(|t| !(t >= 0.0 && t.is_finite())) {
                return Err(JointError::InvalidParams(
                    "cluster_tolerance must be finite and >= 0",
                ));
            }
            sign_init(shapes, couplings, k, cluster_tolerance)
        }
        Init::Procrustes => crate::procrustes::procrustes_tree(shapes, couplings, k)?,
    })
}

fn diagnostics(
    shapes: &[ShapeSpectrum],
    couplings: &[Coupling],
    x: &[Mat<f64>],
) -> (Vec<f64>, Vec<f64>) {
    (
        crate::diagnostics::off_diagonal_ratios(shapes, x),
        crate::diagnostics::coupling_residuals(couplings, x),
    )
}

fn run(
    problem: &CoupledProblem,
    shapes: &[ShapeSpectrum],
    couplings: &[Coupling],
    params: &CoupleParams,
    x0: Vec<Mat<f64>>,
) -> Result<(Vec<Mat<f64>>, CoupleInfo), JointError> {
    let initial_terms = problem.terms(&x0);
    let (initial_off_diagonal_ratio, initial_coupling_residual) =
        diagnostics(shapes, couplings, &x0);
    let finish = |x: &[Mat<f64>], optimizer: optimize::Info| {
        let (off_diagonal_ratio, coupling_residual) = diagnostics(shapes, couplings, x);
        CoupleInfo {
            optimizer,
            lambda_scales: problem.lambda_scales().to_vec(),
            row_scales: problem.row_scales().to_vec(),
            initial_terms: initial_terms.clone(),
            final_terms: problem.terms(x),
            initial_off_diagonal_ratio: initial_off_diagonal_ratio.clone(),
            off_diagonal_ratio,
            initial_coupling_residual: initial_coupling_residual.clone(),
            coupling_residual,
        }
    };
    match optimize::minimize(problem, problem.manifold(), x0, &params.optimizer) {
        Ok((x, info)) => {
            let info = finish(&x, info);
            Ok((x, info))
        }
        Err(OptimizeError::NotConverged { best, info }) => {
            let info = Box::new(finish(&best, *info));
            Err(JointError::NotConverged { best, info })
        }
        Err(e) => Err(JointError::Optimize(e)),
    }
}
