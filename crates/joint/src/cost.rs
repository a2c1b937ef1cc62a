//! The objective seen by the optimizer: a smooth function on a product of
//! Stiefel manifolds, evaluated through its extension to the ambient space.
//!
//! The optimizer ([`crate::optimize`]) knows nothing about Laplacians: it
//! needs $f(X)$ and the **Euclidean** gradient $\nabla f(X)$ of a smooth
//! extension of $f$ to $\mathbb{R}^{n_1\times p_1}\times\dots$; it forms the
//! Riemannian gradient itself by tangent projection.

use faer::Mat;

/// A smooth objective $f(A_1, \dots, A_N)$ on a product of Stiefel manifolds.
pub trait Cost {
    /// $f(X)$ at the point `x` (one matrix per factor).
    fn value(&self, x: &[Mat<f64>]) -> f64;

    /// $f(X)$ and the Euclidean gradient $\nabla f(X)$, written into `grad`
    /// (one matrix per factor, the shapes of `x`; overwritten, not
    /// accumulated). Returns $f(X)$.
    fn value_and_gradient(&self, x: &[Mat<f64>], grad: &mut [Mat<f64>]) -> f64;

    /// Applies a preconditioner $P \approx (\nabla^2 f)^{-1}$ — a fixed
    /// symmetric positive definite operator on the ambient space — to `xi`
    /// in place, and returns `true`; the default has none and returns
    /// `false` without touching `xi`. The optimizer projects the result onto
    /// the tangent space ($\Pi P \Pi$ is then positive definite there).
    fn precondition(&self, x: &[Mat<f64>], xi: &mut [Mat<f64>]) -> bool {
        let _ = (x, xi);
        false
    }

    /// Rebuilds the preconditioner as a model of the Hessian at the point
    /// `x` with Euclidean gradient `egrad`; returns whether the cost has such
    /// a rebuilt form and it was built (the default: `false`, nothing
    /// changes). The trust region calls it at the points where its inner
    /// solves run long, and [`Cost::reset_preconditioner`] before and after
    /// a run, so a run's result does not depend on earlier runs.
    fn adapt_preconditioner(&self, x: &[Mat<f64>], egrad: &[Mat<f64>]) -> bool {
        let _ = (x, egrad);
        false
    }

    /// Restores the point-independent preconditioner after
    /// [`Cost::adapt_preconditioner`] (the default does nothing).
    fn reset_preconditioner(&self) {}

    /// [`Cost::precondition`] applied to several vectors at once, each
    /// stored *flat*: the factors one after another, each column-major (a
    /// cost can then read its preconditioner's data once for all of them).
    /// Returns whether there is a preconditioner. The default copies each
    /// vector into matrices of the shapes of `x` and calls
    /// [`Cost::precondition`].
    fn precondition_flat(&self, x: &[Mat<f64>], vectors: &mut [&mut [f64]]) -> bool {
        let mut mats: Vec<Mat<f64>> = x.iter().map(|a| Mat::zeros(a.nrows(), a.ncols())).collect();
        let mut any = true;
        for v in vectors.iter_mut() {
            let mut offset = 0;
            for m in &mut mats {
                for j in 0..m.ncols() {
                    let n = m.nrows();
                    m.col_as_slice_mut(j)
                        .copy_from_slice(&v[offset..offset + n]);
                    offset += n;
                }
            }
            if !self.precondition(x, &mut mats) {
                any = false;
                break;
            }
            let mut offset = 0;
            for m in &mats {
                for j in 0..m.ncols() {
                    let n = m.nrows();
                    v[offset..offset + n].copy_from_slice(m.col_as_slice(j));
                    offset += n;
                }
            }
        }
        any
    }

    /// Writes the **Euclidean** Hessian-vector product
    /// $\nabla^2 f(X)[\xi]$ (the directional derivative of the Euclidean
    /// gradient along `xi`) into `out` (overwritten, the shapes of `x`) and
    /// returns `true`; the default has none and returns `false` without
    /// touching `out`. The trust-region method
    /// ([`Method::TrustRegion`](crate::optimize::Method::TrustRegion)) forms
    /// the Riemannian Hessian from it; without it, it falls back to a
    /// forward difference of the Euclidean gradient.
    fn hessian_vector(&self, x: &[Mat<f64>], xi: &[Mat<f64>], out: &mut [Mat<f64>]) -> bool {
        let _ = (x, xi, out);
        false
    }

    /// [`Cost::hessian_vector`] on *flat* vectors (the layout of
    /// [`Cost::precondition_flat`]): writes $\nabla^2 f(X)[\xi]$ into `out`
    /// (overwritten, the length of `xi`) and returns whether there is an
    /// exact product. The default copies `xi` into matrices of the shapes
    /// of `x` and calls [`Cost::hessian_vector`]. A cost may cache products
    /// of the point `x` between calls at the same point (the trust region
    /// calls it many times per point).
    fn hessian_vector_flat(&self, x: &[Mat<f64>], xi: &[f64], out: &mut [f64]) -> bool {
        let to_mats = |v: &[f64]| -> Vec<Mat<f64>> {
            let mut offset = 0;
            x.iter()
                .map(|a| {
                    let (r, c) = (a.nrows(), a.ncols());
                    let m = Mat::from_fn(r, c, |i, j| v[offset + i + j * r]);
                    offset += r * c;
                    m
                })
                .collect()
        };
        let xi = to_mats(xi);
        let mut h = to_mats(out);
        if !self.hessian_vector(x, &xi, &mut h) {
            return false;
        }
        let mut offset = 0;
        for m in &h {
            for j in 0..m.ncols() {
                let n = m.nrows();
                out[offset..offset + n].copy_from_slice(m.col_as_slice(j));
                offset += n;
            }
        }
        true
    }
}

impl<C: Cost + ?Sized> Cost for &C {
    fn value(&self, x: &[Mat<f64>]) -> f64 {
        (**self).value(x)
    }

    fn value_and_gradient(&self, x: &[Mat<f64>], grad: &mut [Mat<f64>]) -> f64 {
        (**self).value_and_gradient(x, grad)
    }

    fn precondition(&self, x: &[Mat<f64>], xi: &mut [Mat<f64>]) -> bool {
        (**self).precondition(x, xi)
    }

    fn adapt_preconditioner(&self, x: &[Mat<f64>], egrad: &[Mat<f64>]) -> bool {
        (**self).adapt_preconditioner(x, egrad)
    }

    fn reset_preconditioner(&self) {
        (**self).reset_preconditioner();
    }

    fn precondition_flat(&self, x: &[Mat<f64>], vectors: &mut [&mut [f64]]) -> bool {
        (**self).precondition_flat(x, vectors)
    }

    fn hessian_vector(&self, x: &[Mat<f64>], xi: &[Mat<f64>], out: &mut [Mat<f64>]) -> bool {
        (**self).hessian_vector(x, xi, out)
    }

    fn hessian_vector_flat(&self, x: &[Mat<f64>], xi: &[f64], out: &mut [f64]) -> bool {
        (**self).hessian_vector_flat(x, xi, out)
    }
}
