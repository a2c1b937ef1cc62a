//! [`CoupledProblem`]: the data of the normalized coupled problem, its
//! construction, and its [`Cost`] implementation, which delegates to one
//! file per operation:
//!
//! - value and gradient of eqs. 10/11: `objective.rs` ([`CoupledProblem::terms`]);
//! - the Euclidean Hessian-vector product: `hessian.rs`;
//! - the Woodbury preconditioner: `preconditioner.rs`;
//! - the normalizations: `scaling.rs` ([`EigenvalueScaling`], [`CouplingScaling`]).

use faer::Mat;

use super::hessian::EdgeProducts;
use super::input::{Coupling, ShapeSpectrum, validate};
use super::penalty::{Penalty, PenaltyHessianWork, PenaltyWork};
use super::preconditioner::{Preconditioner, build_at_point, build_preconditioner};
use super::scaling::{CouplingScaling, EigenvalueScaling};
use crate::Cost;
use crate::error::JointError;
use crate::kernels::scratch::Reuse;
use crate::manifold::{Stiefel, StiefelProduct};

/// One coupling $e = (s, t)$ of the problem: the scaled rows
/// $\alpha_e P\bar\Phi_s$ ($l_e\times k'_s$) and $\beta_e Q\bar\Phi_t$
/// ($l_e\times k'_t$) and the squared weights $v_j^2$ (`None`: $V = I$).
#[derive(Clone, Debug)]
pub(super) struct Edge {
    pub(super) source: usize,
    pub(super) target: usize,
    pub(super) rows_source: Mat<f64>,
    pub(super) rows_target: Mat<f64>,
    pub(super) v2: Option<Vec<f64>>,
}

/// The objective of the coupled problem on
/// $\mathrm{St}(k'_1, k) \times \dots \times \mathrm{St}(k'_N, k)$:
///
/// $$f(A_1, \dots, A_N) = \sum_s p\big(A_s^\top\tilde\Lambda_s A_s\big)
/// + \mu\sum_{e = (s,t)} \big\lVert (\alpha_e P\bar\Phi_s A_s - \beta_e Q\bar\Phi_t A_t) V_e\big\rVert_F^2,$$
///
/// $p$ the [`Penalty`] (eq. 9 or 11, with $\tilde\Lambda_{s,k}$ as the target
/// of eq. 11), $\tilde\Lambda_s = \bar\Lambda_s/\sigma_s$
/// ([`EigenvalueScaling`]) and row scales $\alpha_e = e_s^{-1/2}$,
/// $\beta_e = e_t^{-1/2}$ ([`CouplingScaling`]). For two shapes and raw
/// scalings ($\sigma = \alpha = \beta = 1$) this is exactly eq. 10 (penalty
/// eq. 9) or its eq. 11 variant. The gradients are those of METHOD.md §3
/// with $\tilde\Lambda$ and the scaled rows in place of $\bar\Lambda$, $P\bar\Phi$, $Q\bar\Psi$.
#[derive(Clone, Debug)]
pub struct CoupledProblem {
    pub(super) k: usize,
    pub(super) penalty: Penalty,
    /// Per shape, the normalized eigenvalues $\tilde\Lambda_s$.
    pub(super) evals: Vec<Vec<f64>>,
    lambda_scales: Vec<f64>,
    row_scales: Vec<[f64; 2]>,
    pub(super) mu: f64,
    pub(super) edges: Vec<Edge>,
    /// Per edge, [`EdgeProducts`].
    pub(super) edge_products: Vec<EdgeProducts>,
    manifold: StiefelProduct,
    pub(super) preconditioner: Option<Preconditioner>,
    /// The preconditioner rebuilt at a point ([`Cost::adapt_preconditioner`]),
    /// used instead of [`CoupledProblem::preconditioner`] while set.
    adapted: Adapted,
    /// Work buffers of the objective, its gradient and its Hessian product.
    pub(super) work: Reuse<CostWork>,
}

/// Work buffers of [`CoupledProblem`]'s objective, gradient and Hessian
/// product: one [`PenaltyWork`] per shape and one $l_e\times k$ residual per
/// coupling, and the Hessian's cache of the point.
#[derive(Debug)]
pub(super) struct CostWork {
    pub(super) penalties: Vec<PenaltyWork>,
    pub(super) residuals: Vec<Mat<f64>>,
    /// Per coupling $e = (s, t)$, the direction's $[Z_s; Z_t]$ ($(k'_s + k'_t)\times k$).
    pub(super) stacked: Vec<Mat<f64>>,
    /// The point of the cached Hessian data (flat; empty when none).
    pub(super) hessian_point: Vec<f64>,
    /// Per shape, the penalty's products of the point [`CostWork::hessian_point`].
    pub(super) hessians: Vec<PenaltyHessianWork>,
}

impl CoupledProblem {
    /// Builds the problem for $k$ coupled functions with coupling weight `mu`.
    ///
    /// # Errors
    ///
    /// Every inconsistency of the input is reported by shape or coupling
    /// index ([`JointError`]); `mu` must be finite and $\ge 0$.
    pub fn new(
        shapes: &[ShapeSpectrum],
        couplings: &[Coupling],
        k: usize,
        mu: f64,
        penalty: Penalty,
        eigenvalue_scaling: EigenvalueScaling,
        coupling_scaling: CouplingScaling,
    ) -> Result<Self, JointError> {
        validate(shapes, couplings, k)?;
        if !(mu.is_finite() && mu >= 0.0) {
            return Err(JointError::InvalidParams(
                "mu must be finite and non-negative",
            ));
        }
        let mut lambda_scales = Vec::with_capacity(shapes.len());
        let mut evals = Vec::with_capacity(shapes.len());
        for (shape, s) in shapes.iter().enumerate() {
            let sigma = eigenvalue_scaling.scale(shape, &s.evals)?;
            lambda_scales.push(sigma);
            evals.push(s.evals.iter().map(|v| v / sigma).collect());
        }
        let mut edges = Vec::with_capacity(couplings.len());
        let mut row_scales = Vec::with_capacity(couplings.len());
        for (index, c) in couplings.iter().enumerate() {
            let v2: Option<Vec<f64>> = c
                .weights
                .as_ref()
                .map(|w| w.iter().map(|v| v * v).collect());
            let scales = coupling_scaling.row_scales(index, c, v2.as_deref(), k)?;
            let scaled = |m: &Mat<f64>, a: f64| {
                let mut out = Mat::<f64>::zeros(m.nrows(), m.ncols());
                for j in 0..m.ncols() {
                    for (o, x) in out.col_as_slice_mut(j).iter_mut().zip(m.col_as_slice(j)) {
                        *o = a * x;
                    }
                }
                out
            };
            row_scales.push(scales);
            edges.push(Edge {
                source: c.source,
                target: c.target,
                rows_source: scaled(&c.rows_source, scales[0]),
                rows_target: scaled(&c.rows_target, scales[1]),
                v2,
            });
        }
        let factors = shapes
            .iter()
            .map(|s| Stiefel::new(s.k_prime(), k))
            .collect::<Result<Vec<_>, _>>()
            .map_err(|_| JointError::InvalidParams("k must satisfy 1 <= k <= k'"))?;
        let preconditioner = build_preconditioner(&evals, &edges, k, mu, true);
        let edge_products = edges.iter().map(EdgeProducts::new).collect();
        Ok(Self {
            edge_products,
            preconditioner,
            adapted: Adapted::default(),
            work: Reuse::new(),
            k,
            penalty,
            evals,
            lambda_scales,
            row_scales,
            mu,
            edges,
            manifold: StiefelProduct::new(factors),
        })
    }

    /// $k$, the number of coupled functions.
    pub fn k(&self) -> usize {
        self.k
    }

    /// The product manifold of the variables.
    pub fn manifold(&self) -> &StiefelProduct {
        &self.manifold
    }

    /// $\sigma_s$ per shape ([`EigenvalueScaling`]).
    pub fn lambda_scales(&self) -> &[f64] {
        &self.lambda_scales
    }

    /// The row scales $[\alpha_e, \beta_e]$ per coupling ([`CouplingScaling`]).
    pub fn row_scales(&self) -> &[[f64; 2]] {
        &self.row_scales
    }

    /// The coupling weight $\mu$.
    pub fn mu(&self) -> f64 {
        self.mu
    }

    /// Fresh [`CostWork`] for this problem's shapes.
    pub(super) fn new_work(&self) -> CostWork {
        CostWork {
            penalties: self
                .evals
                .iter()
                .map(|ev| PenaltyWork::new(ev.len(), self.k))
                .collect(),
            residuals: self
                .edges
                .iter()
                .map(|e| Mat::zeros(e.rows_source.nrows(), self.k))
                .collect(),
            stacked: self
                .edges
                .iter()
                .map(|e| Mat::zeros(e.rows_source.ncols() + e.rows_target.ncols(), self.k))
                .collect(),
            hessian_point: Vec::new(),
            hessians: self
                .evals
                .iter()
                .map(|ev| PenaltyHessianWork::new(ev.len(), self.k))
                .collect(),
        }
    }
}

/// The coupled objective for the optimizer. Value and gradient:
/// `objective.rs`; Hessian products: `hessian.rs`; preconditioner:
/// `preconditioner.rs`.
impl Cost for CoupledProblem {
    fn value(&self, x: &[Mat<f64>]) -> f64 {
        self.terms(x).total()
    }

    fn value_and_gradient(&self, x: &[Mat<f64>], grad: &mut [Mat<f64>]) -> f64 {
        self.objective_and_gradient(x, grad)
    }

    fn hessian_vector(&self, x: &[Mat<f64>], xi: &[Mat<f64>], out: &mut [Mat<f64>]) -> bool {
        self.hessian_product(x, xi, out)
    }

    /// Caches the products $\Lambda_s A_s$ and the penalty residuals $R_s$
    /// of the point between calls at the same point; allocates nothing.
    fn hessian_vector_flat(&self, x: &[Mat<f64>], xi: &[f64], out: &mut [f64]) -> bool {
        self.hessian_product_flat(x, xi, out)
    }

    fn precondition_flat(&self, _x: &[Mat<f64>], vectors: &mut [&mut [f64]]) -> bool {
        let adapted = self.adapted.lock();
        let Some(p) = adapted.as_ref().or(self.preconditioner.as_ref()) else {
            return false;
        };
        p.apply(self.k, vectors);
        true
    }

    fn precondition(&self, _x: &[Mat<f64>], xi: &mut [Mat<f64>]) -> bool {
        let adapted = self.adapted.lock();
        let Some(p) = adapted.as_ref().or(self.preconditioner.as_ref()) else {
            return false;
        };
        p.apply_to_mats(self.k, xi);
        true
    }

    /// Rebuilds the preconditioner at the point (`preconditioner.rs`,
    /// `build_at_point`: the penalty's exact curvature in the basis
    /// $[A_s, A_s^\perp]$). When a factorization fails at the point, the
    /// eigenbasis preconditioner is used and `false` returned (the trust
    /// region counts it in [`Info::failed_rebuilds`](crate::optimize::Info::failed_rebuilds)).
    fn adapt_preconditioner(&self, x: &[Mat<f64>], egrad: &[Mat<f64>]) -> bool {
        let mut adapted = self.adapted.lock();
        if self.preconditioner.is_none() {
            return false;
        }
        *adapted = build_at_point(
            &self.evals,
            self.penalty,
            &self.edges,
            x,
            egrad,
            self.k,
            self.mu,
            true,
        );
        adapted.is_some()
    }

    fn reset_preconditioner(&self) {
        *self.adapted.lock() = None;
    }
}

/// A preconditioner set through `&self` ([`Cost::adapt_preconditioner`]).
/// Cloning gives an empty one: a cloned problem starts from its
/// point-independent preconditioner.
#[derive(Debug, Default)]
struct Adapted(std::sync::Mutex<Option<Preconditioner>>);

impl Adapted {
    fn lock(&self) -> std::sync::MutexGuard<'_, Option<Preconditioner>> {
        // A panic while the lock was held left the old or the new value: both valid.
        self.0
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }
}

impl Clone for Adapted {
    fn clone(&self) -> Self {
        Self::default()
    }
}

/// Mutable references to two distinct elements.
pub(super) fn two_mut<T>(v: &mut [T], i: usize, j: usize) -> (&mut T, &mut T) {
    assert_ne!(i, j);
    if i < j {
        let (a, b) = v.split_at_mut(j);
        (&mut a[i], &mut b[0])
    } else {
        let (a, b) = v.split_at_mut(i);
        (&mut b[0], &mut a[j])
    }
}
