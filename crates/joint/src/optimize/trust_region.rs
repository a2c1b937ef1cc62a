//! The Riemannian trust-region method ([`Method::TrustRegion`](super::Method::TrustRegion)):
//! Absil, Baker & Gallivan's RTR with the truncated conjugate-gradient
//! (Steihaug–Toint) inner solver, preconditioned, on the exact Riemannian
//! Hessian.
//!
//! On $\mathrm{St}(n,p)$ with the embedded metric the Riemannian Hessian is
//! $\operatorname{Hess} f(X)[\xi] = \Pi_X\big(\nabla^2 f(X)[\xi] - \xi\,\operatorname{sym}(X^\top\nabla f(X))\big)$
//! (factor-wise on a product), from the cost's Euclidean Hessian-vector
//! product ([`Cost::hessian_vector`]) or, without one, a forward difference
//! of the Euclidean gradient.
//!
//! Every tangent vector is flat (the layout of the line-search methods), the
//! inner solver allocates nothing, and one inner step is one Hessian product
//! ([`Cost::hessian_vector_flat`], which may cache products of the point),
//! one preconditioner application ([`Cost::precondition_flat`], one
//! right-hand side), two tangent projections (of $\operatorname{Hess}f[\delta]$
//! and of $P r$) and the fused SIMD vector updates. The term
//! $\xi\operatorname{sym}(X^\top\nabla f)$ uses the $p\times p$
//! $\operatorname{sym}(X_s^\top\nabla_s f)$ formed once per accepted point.
//!
//! In the local phase (gradient below
//! [`TrustRegionParams::rebuild_gradient`](super::TrustRegionParams::rebuild_gradient)
//! of its start) an inner solve of at least
//! [`TrustRegionParams::rebuild_after`](super::TrustRegionParams::rebuild_after)
//! products has the cost rebuild its preconditioner at the point of the
//! next solve ([`Cost::adapt_preconditioner`]): a model of the start
//! mispredicts the curvature near the solution, which is where the inner
//! solves grow long. The radius, a length in the preconditioner's norm, is
//! rescaled with it.

use std::time::Instant;

use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, Par};

use super::{Info, OptimizeError, Params, StopReason};
use crate::Cost;
use crate::kernels::flat::{self, Layout, Scratch};
use crate::manifold::StiefelProduct;

/// A rejected step counts as a stall when the model decrease is below this
/// many units of $\epsilon|f|$ (the objective's rounding noise).
const FLOOR_ULPS: f64 = 100.0;

/// Regularization of $\rho$ (Manopt's `rho_regularization`): near the floor
/// of $f$ both the actual and the predicted decrease are rounding noise.
const RHO_REGULARIZATION: f64 = 1e3;

/// What the Hessian needs at the current point, and the flat workspaces of
/// the inner solver (allocated once per run).
struct Model<'a, C: Cost + ?Sized> {
    cost: &'a C,
    manifold: &'a StiefelProduct,
    layout: Layout,
    scratch: Scratch,
    preconditioned: bool,
    exact: bool,
    /// $\operatorname{sym}(X_s^\top\nabla_s f)$ per factor at the current point.
    sym: Vec<Mat<f64>>,
    /// Euclidean gradient at the current point, flat (for the forward difference).
    egrad: Vec<f64>,
    eta: Vec<f64>,
    heta: Vec<f64>,
    r: Vec<f64>,
    z: Vec<f64>,
    delta: Vec<f64>,
    hdelta: Vec<f64>,
    /// Scratch of the forward difference: the shifted point and its gradient.
    shifted: Vec<Mat<f64>>,
    shifted_grad: Vec<Mat<f64>>,
}

/// How the inner solver ended.
struct Inner {
    /// The step reached the trust-region boundary (or negative curvature).
    boundary: bool,
    /// Hessian products used.
    products: usize,
}

impl<C: Cost + ?Sized> Model<'_, C> {
    /// Sets the point-dependent part of the Hessian at `x` with Euclidean gradient `egrad`.
    fn set_point(&mut self, x: &[Mat<f64>], egrad: &[Mat<f64>]) {
        self.scratch.set_point(x);
        for ((s, a), g) in self.sym.iter_mut().zip(x).zip(egrad) {
            matmul(
                s.as_mut(),
                Accum::Replace,
                a.as_ref().transpose(),
                g.as_ref(),
                1.0,
                Par::Seq,
            );
            let p = s.nrows();
            for j in 0..p {
                for i in 0..j {
                    let m = 0.5 * (s[(i, j)] + s[(j, i)]);
                    s[(i, j)] = m;
                    s[(j, i)] = m;
                }
            }
        }
        if !self.exact {
            self.layout.gather(egrad, &mut self.egrad);
        }
    }

    /// `out` $= \operatorname{Hess} f(x)[\xi]$ (tangent `xi`).
    fn hessian(&mut self, x: &[Mat<f64>], xi: &[f64], out: &mut [f64]) {
        if self.exact {
            self.cost.hessian_vector_flat(x, xi, out);
        } else {
            // Forward difference of the Euclidean gradient in the ambient space.
            let norm = flat::dot(xi, xi).sqrt();
            let xnorm = self.manifold.norm(x).max(1.0);
            let h = if norm > 0.0 {
                f64::EPSILON.sqrt() * xnorm / norm
            } else {
                1.0
            };
            for (s, (sh, a)) in self.shifted.iter_mut().zip(x).enumerate() {
                let d = self.layout.factor(xi, s);
                for j in 0..a.ncols() {
                    for i in 0..a.nrows() {
                        sh[(i, j)] = a[(i, j)] + h * d[(i, j)];
                    }
                }
            }
            self.cost
                .value_and_gradient(&self.shifted, &mut self.shifted_grad);
            self.layout.gather(&self.shifted_grad, out);
            flat::axpy(out, -1.0, &self.egrad);
            flat::scale(out, 1.0 / h);
        }
        for (s, sym) in self.sym.iter().enumerate() {
            let (o, d) = (self.layout.factor_mut(out, s), self.layout.factor(xi, s));
            matmul(o, Accum::Add, d, sym.as_ref(), -1.0, Par::Seq);
        }
        flat::project_at_point(&self.layout, x, out, &mut self.scratch);
    }

    /// `z` $= \Pi_x P r$ (or $r$ without a preconditioner; $r$ is tangent).
    fn precondition(&mut self, x: &[Mat<f64>]) {
        self.z.copy_from_slice(&self.r);
        if self.preconditioned {
            self.cost.precondition_flat(x, &mut [&mut self.z]);
            flat::project_at_point(&self.layout, x, &mut self.z, &mut self.scratch);
        }
    }

    /// Rebuilds the cost's preconditioner at `x` and returns the factor by
    /// which the radius, a length in the preconditioner's norm, is rescaled:
    /// the ratio of the new to the old length $\sqrt{\langle g, Pg\rangle}$
    /// of the preconditioned gradient step (1 when the rebuild failed).
    fn rebuild(
        &mut self,
        x: &[Mat<f64>],
        egrad: &[Mat<f64>],
        grad: &[f64],
        info: &mut Info,
    ) -> f64 {
        self.r.copy_from_slice(grad);
        self.precondition(x);
        let old = flat::dot(grad, &self.z).sqrt();
        if !self.cost.adapt_preconditioner(x, egrad) {
            info.failed_rebuilds += 1;
            return 1.0;
        }
        info.preconditioner_rebuilds += 1;
        self.precondition(x);
        let new = flat::dot(grad, &self.z).sqrt();
        let ratio = new / old;
        if ratio.is_finite() && ratio > 0.0 {
            ratio
        } else {
            1.0
        }
    }

    /// Truncated CG on $m(\eta) = f + \langle g,\eta\rangle + \tfrac12\langle\eta, H\eta\rangle$,
    /// $\lVert\eta\rVert_{P^{-1}} \le \Delta$; the step is left in `eta`,
    /// $H\eta$ in `heta`; returns also $m(\eta) - f$ in `model`.
    fn tcg(
        &mut self,
        x: &[Mat<f64>],
        grad: &[f64],
        radius: f64,
        max_inner: usize,
        params: &super::TrustRegionParams,
    ) -> (Inner, f64) {
        self.eta.fill(0.0);
        self.heta.fill(0.0);
        self.r.copy_from_slice(grad);
        self.precondition(x);
        let mut z_r = flat::dot(&self.z, &self.r);
        let mut d_pd = z_r;
        for (d, z) in self.delta.iter_mut().zip(&self.z) {
            *d = -z;
        }
        let (mut e_pd, mut e_pe) = (0.0_f64, 0.0_f64);
        let r0 = flat::dot(&self.r, &self.r).sqrt();
        let target = r0 * r0.powf(params.theta).min(params.kappa);
        let radius2 = radius * radius;
        let mut model = 0.0;
        let mut products = 0;
        let mut boundary = false;
        let mut hdelta = std::mem::take(&mut self.hdelta);
        let mut delta = std::mem::take(&mut self.delta);
        while products < max_inner {
            self.hessian(x, &delta, &mut hdelta);
            products += 1;
            let d_hd = flat::dot(&delta, &hdelta);
            let alpha = z_r / d_hd;
            let e_pe_new = e_pe + 2.0 * alpha * e_pd + alpha * alpha * d_pd;
            if d_hd.is_nan() || d_hd <= 0.0 || e_pe_new >= radius2 || !alpha.is_finite() {
                // Negative curvature or the boundary: go to the boundary.
                let tau = (-e_pd + (e_pd * e_pd + d_pd * (radius2 - e_pe)).sqrt()) / d_pd;
                if tau.is_finite() {
                    flat::axpy(&mut self.eta, tau, &delta);
                    flat::axpy(&mut self.heta, tau, &hdelta);
                }
                model = flat::dot(grad, &self.eta) + 0.5 * flat::dot(&self.eta, &self.heta);
                boundary = true;
                break;
            }
            // m(η) − f = ⟨g, η⟩ + ½⟨η, Hη⟩, each inner product fused with its update.
            let g_e = flat::axpy_dot(&mut self.eta, alpha, &delta, grad);
            let e_he = flat::axpy_dot(&mut self.heta, alpha, &hdelta, &self.eta);
            let new_model = g_e + 0.5 * e_he;
            // Safeguard: the model must decrease (it does in exact arithmetic).
            if new_model >= model {
                flat::axpy(&mut self.eta, -alpha, &delta);
                flat::axpy(&mut self.heta, -alpha, &hdelta);
                break;
            }
            model = new_model;
            e_pe = e_pe_new;
            flat::axpy(&mut self.r, alpha, &hdelta);
            if flat::dot(&self.r, &self.r).sqrt() <= target {
                break;
            }
            self.precondition(x);
            let z_r_old = z_r;
            z_r = flat::dot(&self.z, &self.r);
            let beta = z_r / z_r_old;
            // δ ← βδ − z stays tangent: a combination of tangent vectors.
            for (d, z) in delta.iter_mut().zip(&self.z) {
                *d = beta * *d - z;
            }
            e_pd = beta * (e_pd + alpha * d_pd);
            d_pd = z_r + beta * beta * d_pd;
        }
        self.hdelta = hdelta;
        self.delta = delta;
        (Inner { boundary, products }, model)
    }
}

/// [`minimize`](super::minimize) for [`Method::TrustRegion`](super::Method::TrustRegion);
/// `params` validated and `x0` checked by the caller.
pub(super) fn minimize<C: Cost + ?Sized>(
    cost: &C,
    manifold: &StiefelProduct,
    x0: Vec<Mat<f64>>,
    params: &Params,
    start: Instant,
) -> Result<(Vec<Mat<f64>>, Info), OptimizeError> {
    let tr = &params.trust_region;
    let layout = Layout::new(manifold);
    let mut scratch = Scratch::new(&layout);
    let mut x = x0;
    let mut egrad = layout.zero_mats();
    let mut f = cost.value_and_gradient(&x, &mut egrad);
    let mut grad = layout.zeros();
    layout.gather(&egrad, &mut grad);
    if !f.is_finite() || !flat::all_finite(&grad) {
        return Err(OptimizeError::NonFiniteStart { value: f });
    }
    flat::project(&layout, &x, &mut grad, &mut scratch);
    let mut gnorm = flat::dot(&grad, &grad).sqrt();
    if !gnorm.is_finite() {
        // Finite entries whose squares overflow: no test below could pass honestly.
        return Err(OptimizeError::NonFiniteStart { value: f });
    }
    let tolerance = params
        .gradient_abs_tolerance
        .max(params.gradient_rel_tolerance * gnorm);
    let mut info = Info::start(f, gnorm, tolerance, start);

    // Every run starts from the point-independent preconditioner.
    cost.reset_preconditioner();
    let preconditioned = params.precondition && {
        let mut probe = grad.clone();
        cost.precondition_flat(&x, &mut [&mut probe])
    };
    let exact = {
        let mut probe = layout.zeros();
        cost.hessian_vector_flat(&x, &grad, &mut probe)
    };
    let mut model = Model {
        cost,
        manifold,
        preconditioned,
        exact,
        sym: x.iter().map(|a| Mat::zeros(a.ncols(), a.ncols())).collect(),
        egrad: layout.zeros(),
        eta: layout.zeros(),
        heta: layout.zeros(),
        r: layout.zeros(),
        z: layout.zeros(),
        delta: layout.zeros(),
        hdelta: layout.zeros(),
        shifted: layout.zero_mats(),
        shifted_grad: layout.zero_mats(),
        scratch: Scratch::new(&layout),
        layout: layout.clone(),
    };
    model.set_point(&x, &egrad);
    let max_inner = if tr.max_inner == 0 {
        manifold.dimension().max(1)
    } else {
        tr.max_inner
    };
    // Initial radius: the P⁻¹-length of the preconditioned gradient step.
    model.r.copy_from_slice(&grad);
    model.precondition(&x);
    let step = flat::dot(&grad, &model.z).sqrt();
    let mut radius = tr.initial_radius_factor
        * if step.is_finite() && step > 0.0 {
            step
        } else {
            gnorm.max(f64::MIN_POSITIVE)
        };
    let max_radius = radius * tr.max_radius_factor;
    let mut egrad_new = layout.zero_mats();
    let mut xt = layout.zero_mats();
    let mut outer = 0;
    // The preconditioner was rebuilt at the current point.
    let mut adapted_here = false;

    let reason = loop {
        if gnorm <= tolerance {
            break StopReason::GradientTolerance;
        }
        if outer >= params.max_iterations {
            break StopReason::MaxIterations;
        }
        if params.stall_iterations > 0 && info.iterations >= params.stall_iterations {
            let trace = &info.objective_trace;
            let old = trace[trace.len() - 1 - params.stall_iterations];
            if old - f <= params.stall_tolerance * f.abs() {
                break StopReason::Stalled;
            }
        }
        outer += 1;
        let (inner, model_change) = model.tcg(&x, &grad, radius, max_inner, tr);
        info.hessian_products += inner.products;
        // Only in the local phase, so the global phase (which decides the
        // basin, and so the minimum) takes exactly the steps it took without.
        let long = preconditioned
            && tr.rebuild_after > 0
            && inner.products >= tr.rebuild_after
            && gnorm <= tr.rebuild_gradient * info.gradient_norm_trace[0];
        let predicted = -model_change;
        let retracted = flat::retract(
            &layout,
            manifold,
            &x,
            &model.eta,
            1.0,
            params.retraction,
            &mut xt,
            &mut scratch,
        )
        .is_ok();
        let ft = if retracted {
            info.evaluations += 1;
            let ft = cost.value_and_gradient(&xt, &mut egrad_new);
            let finite = ft.is_finite()
                && egrad_new
                    .iter()
                    .all(|g| (0..g.ncols()).all(|j| flat::all_finite(g.col_as_slice(j))));
            finite.then_some(ft)
        } else {
            None
        };
        let reg = RHO_REGULARIZATION * f64::EPSILON * f.abs().max(1.0);
        let rho = ft.map_or(f64::NEG_INFINITY, |ft| (f - ft + reg) / (predicted + reg));
        if rho < 0.25 {
            radius *= 0.25;
        } else if rho > 0.75 && inner.boundary {
            radius = (2.0 * radius).min(max_radius);
        }
        match ft {
            Some(ft) if rho > tr.rho_prime && ft <= f && predicted > 0.0 => {
                std::mem::swap(&mut x, &mut xt);
                f = ft;
                std::mem::swap(&mut egrad, &mut egrad_new);
                layout.gather(&egrad, &mut grad);
                flat::project(&layout, &x, &mut grad, &mut scratch);
                gnorm = flat::dot(&grad, &grad).sqrt();
                model.set_point(&x, &egrad);
                adapted_here = false;
                if preconditioned && long {
                    radius *= model.rebuild(&x, &egrad, &grad, &mut info);
                    adapted_here = true;
                }
                info.iterations += 1;
                info.objective_trace.push(f);
                info.gradient_norm_trace.push(gnorm);
            }
            _ => {
                info.rejected_steps += 1;
                // At the floating-point floor of f no decrease is measurable.
                if predicted <= FLOOR_ULPS * f64::EPSILON * f.abs() {
                    break StopReason::Stalled;
                }
                if long && !adapted_here {
                    radius *= model.rebuild(&x, &egrad, &grad, &mut info);
                    adapted_here = true;
                }
            }
        }
    };

    cost.reset_preconditioner();
    info.final_objective = f;
    info.final_gradient_norm = gnorm;
    info.feasibility_error = manifold.feasibility_error(&x);
    info.stop_reason = reason;
    info.elapsed = start.elapsed();
    if reason.is_success() {
        Ok((x, info))
    } else {
        Err(OptimizeError::NotConverged {
            best: x,
            info: Box::new(info),
        })
    }
}
