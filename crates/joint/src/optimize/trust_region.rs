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

use std::time::Instant;

use faer::Mat;

use super::{Info, OptimizeError, Params, StopReason};
use crate::Cost;
use crate::linalg::{axpy, scale};
use crate::manifold::StiefelProduct;

/// A rejected step counts as a stall when the model decrease is below this
/// many units of $\epsilon|f|$ (the objective's rounding noise).
const FLOOR_ULPS: f64 = 100.0;

/// Regularization of $\rho$ (Manopt's `rho_regularization`): near the floor
/// of $f$ both the actual and the predicted decrease are rounding noise.
const RHO_REGULARIZATION: f64 = 1e3;

fn zeros_like(x: &[Mat<f64>]) -> Vec<Mat<f64>> {
    x.iter().map(|a| Mat::zeros(a.nrows(), a.ncols())).collect()
}

fn copy(dst: &mut [Mat<f64>], src: &[Mat<f64>]) {
    for (d, s) in dst.iter_mut().zip(src) {
        d.as_mut().copy_from(s.as_ref());
    }
}

/// What the Hessian needs at the current point, and the workspaces of the
/// inner solver (allocated once per run).
struct Model<'a, C: Cost + ?Sized> {
    cost: &'a C,
    manifold: &'a StiefelProduct,
    preconditioned: bool,
    exact: bool,
    /// $\operatorname{sym}(X_s^\top\nabla_s f)$ per factor at the current point.
    sym: Vec<Mat<f64>>,
    /// Euclidean gradient at the current point (for the forward difference).
    egrad: Vec<Mat<f64>>,
    eta: Vec<Mat<f64>>,
    heta: Vec<Mat<f64>>,
    r: Vec<Mat<f64>>,
    z: Vec<Mat<f64>>,
    delta: Vec<Mat<f64>>,
    hdelta: Vec<Mat<f64>>,
    /// Scratch for the forward difference.
    shifted: Vec<Mat<f64>>,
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
        for ((s, a), g) in self.sym.iter_mut().zip(x).zip(egrad) {
            *s = crate::manifold::sym_tmul(a.as_ref(), g.as_ref());
        }
        if !self.exact {
            copy(&mut self.egrad, egrad);
        }
    }

    /// `out` $= \operatorname{Hess} f(x)[\xi]$ (tangent `xi`).
    fn hessian(&mut self, x: &[Mat<f64>], xi: &[Mat<f64>], out: &mut [Mat<f64>]) {
        if !self.exact {
            // Forward difference of the Euclidean gradient in the ambient space.
            let norm = self.manifold.norm(xi);
            let xnorm = self.manifold.norm(x).max(1.0);
            let h = if norm > 0.0 {
                f64::EPSILON.sqrt() * xnorm / norm
            } else {
                1.0
            };
            for ((s, a), d) in self.shifted.iter_mut().zip(x).zip(xi) {
                s.as_mut().copy_from(a.as_ref());
                axpy(s, h, d.as_ref());
            }
            self.cost.value_and_gradient(&self.shifted, out);
            for (o, g) in out.iter_mut().zip(&self.egrad) {
                axpy(o, -1.0, g.as_ref());
                scale(o, 1.0 / h);
            }
        } else {
            self.cost.hessian_vector(x, xi, out);
        }
        for ((o, d), s) in out.iter_mut().zip(xi).zip(&self.sym) {
            faer::linalg::matmul::matmul(
                o.as_mut(),
                faer::Accum::Add,
                d.as_ref(),
                s.as_ref(),
                -1.0,
                faer::Par::Seq,
            );
        }
        self.manifold.project_in_place(x, out);
    }

    /// `z` $= \Pi_x P\,\Pi_x r$ (or $r$ without a preconditioner).
    fn precondition(&mut self, x: &[Mat<f64>]) {
        copy(&mut self.z, &self.r);
        if self.preconditioned {
            self.cost.precondition(x, &mut self.z);
            self.manifold.project_in_place(x, &mut self.z);
        }
    }

    /// Truncated CG on $m(\eta) = f + \langle g,\eta\rangle + \tfrac12\langle\eta, H\eta\rangle$,
    /// $\lVert\eta\rVert_{P^{-1}} \le \Delta$; the step is left in `eta`, $H\eta$ in `heta`.
    fn tcg(
        &mut self,
        x: &[Mat<f64>],
        grad: &[Mat<f64>],
        radius: f64,
        max_inner: usize,
        params: &super::TrustRegionParams,
    ) -> Inner {
        let m = self.manifold;
        for (e, h) in self.eta.iter_mut().zip(self.heta.iter_mut()) {
            e.as_mut().fill(0.0);
            h.as_mut().fill(0.0);
        }
        copy(&mut self.r, grad);
        self.precondition(x);
        let mut z_r = m.inner(&self.z, &self.r);
        let mut d_pd = z_r;
        for (d, z) in self.delta.iter_mut().zip(&self.z) {
            d.as_mut().copy_from(z.as_ref());
            scale(d, -1.0);
        }
        let (mut e_pd, mut e_pe) = (0.0_f64, 0.0_f64);
        let r0 = m.norm(&self.r);
        let target = r0 * r0.powf(params.theta).min(params.kappa);
        let radius2 = radius * radius;
        let mut model = 0.0;
        let mut products = 0;
        let mut hdelta = std::mem::take(&mut self.hdelta);
        let delta = std::mem::take(&mut self.delta);
        let mut boundary = false;
        let mut delta = delta;
        while products < max_inner {
            self.hessian(x, &delta, &mut hdelta);
            products += 1;
            let d_hd = m.inner(&delta, &hdelta);
            let alpha = z_r / d_hd;
            let e_pe_new = e_pe + 2.0 * alpha * e_pd + alpha * alpha * d_pd;
            if d_hd.is_nan() || d_hd <= 0.0 || e_pe_new >= radius2 || !alpha.is_finite() {
                // Negative curvature or the boundary: go to the boundary.
                let tau = (-e_pd + (e_pd * e_pd + d_pd * (radius2 - e_pe)).sqrt()) / d_pd;
                if tau.is_finite() {
                    for (e, d) in self.eta.iter_mut().zip(&delta) {
                        axpy(e, tau, d.as_ref());
                    }
                    for (h, hd) in self.heta.iter_mut().zip(&hdelta) {
                        axpy(h, tau, hd.as_ref());
                    }
                }
                boundary = true;
                break;
            }
            for (e, d) in self.eta.iter_mut().zip(&delta) {
                axpy(e, alpha, d.as_ref());
            }
            for (h, hd) in self.heta.iter_mut().zip(&hdelta) {
                axpy(h, alpha, hd.as_ref());
            }
            // Safeguard: the model must decrease (it does in exact arithmetic).
            let new_model = m.inner(grad, &self.eta) + 0.5 * m.inner(&self.eta, &self.heta);
            if new_model >= model {
                for (e, d) in self.eta.iter_mut().zip(&delta) {
                    axpy(e, -alpha, d.as_ref());
                }
                for (h, hd) in self.heta.iter_mut().zip(&hdelta) {
                    axpy(h, -alpha, hd.as_ref());
                }
                break;
            }
            model = new_model;
            e_pe = e_pe_new;
            for (r, hd) in self.r.iter_mut().zip(&hdelta) {
                axpy(r, alpha, hd.as_ref());
            }
            if m.norm(&self.r) <= target {
                break;
            }
            self.precondition(x);
            let z_r_old = z_r;
            z_r = m.inner(&self.z, &self.r);
            let beta = z_r / z_r_old;
            for (d, z) in delta.iter_mut().zip(&self.z) {
                scale(d, beta);
                axpy(d, -1.0, z.as_ref());
            }
            // `delta` stays tangent: a combination of tangent vectors.
            e_pd = beta * (e_pd + alpha * d_pd);
            d_pd = z_r + beta * beta * d_pd;
        }
        self.hdelta = hdelta;
        self.delta = delta;
        Inner { boundary, products }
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
    let mut x = x0;
    let mut egrad = zeros_like(&x);
    let mut f = cost.value_and_gradient(&x, &mut egrad);
    if !f.is_finite() || !egrad.iter().all(|g| crate::linalg::all_finite(g.as_ref())) {
        return Err(OptimizeError::NonFiniteStart { value: f });
    }
    let mut grad = manifold.project(&x, &egrad);
    let mut gnorm = manifold.norm(&grad);
    let tolerance = params
        .gradient_abs_tolerance
        .max(params.gradient_rel_tolerance * gnorm);
    let mut info = Info::start(f, gnorm, tolerance, start);

    let preconditioned = params.precondition && {
        let mut probe = grad.clone();
        cost.precondition(&x, &mut probe)
    };
    let exact = {
        let mut probe = zeros_like(&x);
        cost.hessian_vector(&x, &grad, &mut probe)
    };
    let mut model = Model {
        cost,
        manifold,
        preconditioned,
        exact,
        sym: x.iter().map(|a| Mat::zeros(a.ncols(), a.ncols())).collect(),
        egrad: zeros_like(&x),
        eta: zeros_like(&x),
        heta: zeros_like(&x),
        r: zeros_like(&x),
        z: zeros_like(&x),
        delta: zeros_like(&x),
        hdelta: zeros_like(&x),
        shifted: zeros_like(&x),
    };
    model.set_point(&x, &egrad);
    let max_inner = if tr.max_inner == 0 {
        manifold.dimension().max(1)
    } else {
        tr.max_inner
    };
    // Initial radius: the P⁻¹-length of the preconditioned gradient step.
    copy(&mut model.r, &grad);
    model.precondition(&x);
    let step = manifold.inner(&grad, &model.z).sqrt();
    let mut radius = tr.initial_radius_factor
        * if step.is_finite() && step > 0.0 {
            step
        } else {
            gnorm.max(f64::MIN_POSITIVE)
        };
    let max_radius = radius * tr.max_radius_factor;
    let mut egrad_new = zeros_like(&x);
    let mut outer = 0;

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
        let inner = model.tcg(&x, &grad, radius, max_inner, tr);
        info.hessian_products += inner.products;
        let predicted =
            -(manifold.inner(&grad, &model.eta) + 0.5 * manifold.inner(&model.eta, &model.heta));
        let trial = manifold
            .retract(&x, &model.eta, 1.0, params.retraction)
            .ok()
            .map(|xt| {
                let ft = cost.value_and_gradient(&xt, &mut egrad_new);
                (xt, ft)
            });
        if trial.is_some() {
            info.evaluations += 1;
        }
        let trial = trial.filter(|(_, ft)| {
            ft.is_finite()
                && egrad_new
                    .iter()
                    .all(|g| crate::linalg::all_finite(g.as_ref()))
        });
        let reg = RHO_REGULARIZATION * f64::EPSILON * f.abs().max(1.0);
        let rho = trial.as_ref().map_or(f64::NEG_INFINITY, |(_, ft)| {
            (f - ft + reg) / (predicted + reg)
        });
        if rho < 0.25 {
            radius *= 0.25;
        } else if rho > 0.75 && inner.boundary {
            radius = (2.0 * radius).min(max_radius);
        }
        match trial {
            Some((xt, ft)) if rho > tr.rho_prime && ft <= f && predicted > 0.0 => {
                x = xt;
                f = ft;
                std::mem::swap(&mut egrad, &mut egrad_new);
                grad = manifold.project(&x, &egrad);
                gnorm = manifold.norm(&grad);
                model.set_point(&x, &egrad);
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
            }
        }
    };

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
