//! The Euclidean Hessian-vector product of the coupled objective,
//! $\nabla^2 f(A)\lbrack Z\rbrack$, for the trust region's inner solver.
//!
//! Per shape the penalty's product (`penalty.rs`: $4\Lambda(ZR + A\dot R)$,
//! which depends on the point through $\Lambda A$ and the residual $R$), per
//! coupling the coupling term's, which is quadratic and so independent of
//! the point: with $\dot E = R_s Z_s - R_t Z_t$ (scaled rows),
//! $H_s \mathrel{+}= 2\mu R_s^\top\dot E V^2$ and
//! $H_t \mathrel{+}= -2\mu R_t^\top\dot E V^2$.
//!
//! Two forms: on matrices, allocating and straightforward (the reference
//! the tests compare against), and on flat vectors, which caches the
//! products of the point and allocates nothing (the one the optimizer calls
//! a few hundred times per solve).

use faer::Mat;

use super::coupling_term::coupling_hessian;
use super::penalty::{penalty_hessian, penalty_hessian_cached};
use super::problem::{CoupledProblem, Edge, two_mut};

/// Operands of an [`Edge`]'s Hessian products laid out for faer's
/// non-transposed kernel, which at these sizes is the faster one (a
/// transposed operand costs up to 1.6 times as much), and with both sides
/// stacked so that $\dot E$ is one $l\times(k'_s + k'_t)$ product rather
/// than two.
#[derive(Clone, Debug)]
pub(super) struct EdgeProducts {
    /// $J_e = [\,R_s \; -R_t\,]$, $l \times (k'_s + k'_t)$ (scaled rows).
    stacked: Mat<f64>,
    /// $R_s^\top$ and $R_t^\top$.
    transposed: [Mat<f64>; 2],
}

impl EdgeProducts {
    pub(super) fn new(e: &Edge) -> Self {
        let (rs, rt) = (&e.rows_source, &e.rows_target);
        let ks = rs.ncols();
        let stacked = Mat::from_fn(rs.nrows(), ks + rt.ncols(), |i, j| {
            if j < ks { rs[(i, j)] } else { -rt[(i, j - ks)] }
        });
        Self {
            stacked,
            transposed: [rs.transpose().to_owned(), rt.transpose().to_owned()],
        }
    }
}

impl CoupledProblem {
    /// $\nabla^2 f(A)[\xi]$ into `out` (overwritten, one matrix per shape):
    /// [`Cost::hessian_vector`](crate::Cost::hessian_vector). Always exact
    /// (`true`).
    ///
    /// # Panics
    ///
    /// If `x`, `xi` or `out` does not match [`CoupledProblem::manifold`].
    pub(super) fn hessian_product(
        &self,
        x: &[Mat<f64>],
        xi: &[Mat<f64>],
        out: &mut [Mat<f64>],
    ) -> bool {
        assert_eq!(x.len(), self.evals.len());
        assert_eq!(xi.len(), self.evals.len());
        assert_eq!(out.len(), self.evals.len());
        for (((ev, a), z), h) in self.evals.iter().zip(x).zip(xi).zip(out.iter_mut()) {
            h.as_mut().fill(0.0);
            penalty_hessian(self.penalty, ev, a.as_ref(), z.as_ref(), 1.0, h);
        }
        for e in &self.edges {
            let (hs, ht) = two_mut(out, e.source, e.target);
            coupling_hessian(
                e.rows_source.as_ref(),
                xi[e.source].as_ref(),
                e.rows_target.as_ref(),
                xi[e.target].as_ref(),
                e.v2.as_deref(),
                self.mu,
                hs,
                ht,
            );
        }
        true
    }

    /// [`CoupledProblem::hessian_product`] on flat vectors:
    /// [`Cost::hessian_vector_flat`](crate::Cost::hessian_vector_flat). The
    /// products $\Lambda_s A_s$ and the penalty residuals $R_s$ of the point
    /// are cached (recomputed only when `x` differs from the last point,
    /// compared entry by entry), so a product costs three
    /// $k'\times k\times k$ products per shape and two $l\times k'\times k$
    /// per side of each coupling, with no allocation.
    ///
    /// # Panics
    ///
    /// If `x`, `xi` or `out` does not match [`CoupledProblem::manifold`].
    pub(super) fn hessian_product_flat(&self, x: &[Mat<f64>], xi: &[f64], out: &mut [f64]) -> bool {
        assert_eq!(x.len(), self.evals.len());
        let mut offsets = Vec::with_capacity(x.len() + 1);
        let mut n = 0;
        for a in x {
            offsets.push(n);
            n += a.nrows() * a.ncols();
        }
        offsets.push(n);
        assert_eq!(xi.len(), n);
        assert_eq!(out.len(), n);
        fn view<'v>(
            v: &'v [f64],
            offsets: &[usize],
            x: &[Mat<f64>],
            s: usize,
        ) -> faer::MatRef<'v, f64> {
            faer::MatRef::from_column_major_slice(
                &v[offsets[s]..offsets[s + 1]],
                x[s].nrows(),
                x[s].ncols(),
            )
        }
        self.work.with(
            || self.new_work(),
            |w| {
                let same = w.hessian_point.len() == n
                    && x.iter().enumerate().all(|(s, a)| {
                        (0..a.ncols()).all(|j| {
                            let base = offsets[s] + j * a.nrows();
                            // Branch-free (vectorizes): no early exit.
                            w.hessian_point[base..base + a.nrows()]
                                .iter()
                                .zip(a.col_as_slice(j))
                                .fold(true, |same, (p, q)| same & (p == q))
                        })
                    });
                if !same {
                    w.hessian_point.resize(n, 0.0);
                    for (s, ((ev, a), hw)) in
                        self.evals.iter().zip(x).zip(&mut w.hessians).enumerate()
                    {
                        hw.set_point(self.penalty, ev, a.as_ref());
                        for j in 0..a.ncols() {
                            let base = offsets[s] + j * a.nrows();
                            w.hessian_point[base..base + a.nrows()]
                                .copy_from_slice(a.col_as_slice(j));
                        }
                    }
                }
                for (s, ((ev, a), hw)) in self.evals.iter().zip(x).zip(&mut w.hessians).enumerate()
                {
                    let (r, c) = (a.nrows(), a.ncols());
                    let o = faer::MatMut::from_column_major_slice_mut(
                        &mut out[offsets[s]..offsets[s + 1]],
                        r,
                        c,
                    );
                    penalty_hessian_cached(self.penalty, ev, view(xi, &offsets, x, s), hw, o);
                }
                if self.mu != 0.0 {
                    use faer::linalg::matmul::matmul;
                    use faer::{Accum, Par};
                    for ((e, ep), (res, stacked)) in self
                        .edges
                        .iter()
                        .zip(&self.edge_products)
                        .zip(w.residuals.iter_mut().zip(&mut w.stacked))
                    {
                        // Ė V² with Ė = R_s Z_s − R_t Z_t = J_e [Z_s; Z_t].
                        let (zs, zt) = (
                            view(xi, &offsets, x, e.source),
                            view(xi, &offsets, x, e.target),
                        );
                        let ks = zs.nrows();
                        for j in 0..self.k {
                            let col = stacked.col_as_slice_mut(j);
                            col[..ks].copy_from_slice(col_slice(zs, j));
                            col[ks..].copy_from_slice(col_slice(zt, j));
                        }
                        matmul(
                            res.as_mut(),
                            Accum::Replace,
                            ep.stacked.as_ref(),
                            stacked.as_ref(),
                            1.0,
                            Par::Seq,
                        );
                        if let Some(v) = &e.v2 {
                            for (j, vj) in v.iter().enumerate() {
                                for y in res.col_as_slice_mut(j) {
                                    *y *= vj;
                                }
                            }
                        }
                        for (side, rows_t, sign) in [
                            (e.source, &ep.transposed[0], 2.0),
                            (e.target, &ep.transposed[1], -2.0),
                        ] {
                            let (r, c) = (x[side].nrows(), x[side].ncols());
                            let o = faer::MatMut::from_column_major_slice_mut(
                                &mut out[offsets[side]..offsets[side + 1]],
                                r,
                                c,
                            );
                            matmul(
                                o,
                                Accum::Add,
                                rows_t.as_ref(),
                                res.as_ref(),
                                sign * self.mu,
                                Par::Seq,
                            );
                        }
                    }
                }
            },
        );
        true
    }
}

/// Column `j` of a column-major view over a flat slice.
fn col_slice(m: faer::MatRef<'_, f64>, j: usize) -> &[f64] {
    m.col(j)
        .try_as_col_major()
        .map_or(&[][..], |c| c.as_slice())
}
