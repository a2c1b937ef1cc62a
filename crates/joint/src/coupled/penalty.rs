//! The off-diagonality penalties of eqs. 9 and 11 and their gradients.
//!
//! With $M = A^\top\Lambda A$ ($\Lambda = \operatorname{diag}(\lambda)$,
//! $A \in \mathbb{R}^{k'\times k}$, $M$ symmetric $k \times k$):
//!
//! | penalty | value | Euclidean gradient |
//! |---|---|---|
//! | [`Penalty::Off`] (eq. 9) | $\operatorname{off}(M) = \sum_{i\ne j} m_{ij}^2$ | $4\Lambda A\,(M - \operatorname{Diag}(M))$ |
//! | [`Penalty::Ordered`] (eq. 11) | $\lVert M - \Lambda_k\rVert_F^2$ | $4\Lambda A\,(M - \Lambda_k)$ |
//!
//! $\Lambda_k = \operatorname{diag}(\lambda_1, \dots, \lambda_k)$.

use faer::{Mat, MatRef};

use crate::kernels::linalg::{diag_mul, tmul};

/// The off-diagonality penalty of each shape.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Penalty {
    /// Eq. 9, $\operatorname{off}(A^\top\bar\Lambda A)$: invariant under
    /// rotations inside eigenspaces, so it does *not* order the coupled
    /// functions (any orthogonal mixing of exact eigenvectors is optimal).
    Off,
    /// Eq. 11, $\lVert A^\top\bar\Lambda A - \bar\Lambda_k\rVert_F^2$: also
    /// pulls the diagonal to the original eigenvalues, so the coupled basis
    /// is ordered by frequency. The paper uses it in all experiments (default).
    #[default]
    Ordered,
}

/// Work buffers of [`penalty`]: $\Lambda A$ ($k'\times k$) and the
/// residual $M - T$ ($k\times k$).
#[derive(Debug)]
pub(crate) struct PenaltyWork {
    la: Mat<f64>,
    r: Mat<f64>,
}

impl PenaltyWork {
    /// Buffers for $A \in \mathbb{R}^{k'\times k}$.
    pub(crate) fn new(k_prime: usize, k: usize) -> Self {
        Self {
            la: Mat::zeros(k_prime, k),
            r: Mat::zeros(k, k),
        }
    }
}

/// The value of the penalty at `a`, and (if `grad` is given) its gradient
/// times `weight` **added** to `grad`. `evals` are the $k'$ diagonal entries
/// of $\Lambda$; the value is not multiplied by `weight`. `work` must have
/// the shapes of `a` ([`PenaltyWork::new`]).
pub(crate) fn penalty(
    penalty: Penalty,
    evals: &[f64],
    a: MatRef<'_, f64>,
    weight: f64,
    grad: Option<&mut Mat<f64>>,
    work: &mut PenaltyWork,
) -> f64 {
    let PenaltyWork { la, r } = work;
    let k = a.ncols();
    for j in 0..k {
        for (i, (l, e)) in la.col_as_slice_mut(j).iter_mut().zip(evals).enumerate() {
            *l = e * a[(i, j)];
        }
    }
    faer::linalg::matmul::matmul(
        r.as_mut(),
        faer::Accum::Replace,
        a.transpose(),
        la.as_ref(),
        1.0,
        faer::Par::Seq,
    );
    // Symmetrize against rounding: M is symmetric in exact arithmetic.
    for j in 0..k {
        for i in 0..j {
            let m = 0.5 * (r[(i, j)] + r[(j, i)]);
            r[(i, j)] = m;
            r[(j, i)] = m;
        }
    }
    for i in 0..k {
        r[(i, i)] = match penalty {
            Penalty::Off => 0.0,
            Penalty::Ordered => r[(i, i)] - evals[i],
        };
    }
    let value = crate::kernels::linalg::norm2(r.as_ref());
    if let Some(g) = grad {
        faer::linalg::matmul::matmul(
            g.as_mut(),
            faer::Accum::Add,
            la.as_ref(),
            r.as_ref(),
            4.0 * weight,
            faer::Par::Seq,
        );
    }
    value
}

/// The Hessian-vector product of the penalty at `a` along `z`, times
/// `weight`, **added** to `out`: with $R = M - T$ (the residual of the
/// value) and $\dot M = Z^\top\Lambda A + A^\top\Lambda Z$,
/// $\nabla^2 p(A)\lbrack Z\rbrack = 4\Lambda Z R + 4\Lambda A \dot R$, $\dot R = \dot M$
/// for eq. 11 and $\dot M - \operatorname{Diag}(\dot M)$ for eq. 9.
pub(crate) fn penalty_hessian(
    penalty: Penalty,
    evals: &[f64],
    a: MatRef<'_, f64>,
    z: MatRef<'_, f64>,
    weight: f64,
    out: &mut Mat<f64>,
) {
    let la = diag_mul(evals, a);
    let lz = diag_mul(evals, z);
    let mut r = tmul(a, la.as_ref());
    let mut dm = tmul(z, la.as_ref());
    let k = a.ncols();
    for j in 0..k {
        for i in 0..j {
            let m = 0.5 * (r[(i, j)] + r[(j, i)]);
            r[(i, j)] = m;
            r[(j, i)] = m;
            let d = dm[(i, j)] + dm[(j, i)];
            dm[(i, j)] = d;
            dm[(j, i)] = d;
        }
    }
    for i in 0..k {
        r[(i, i)] = match penalty {
            Penalty::Off => 0.0,
            Penalty::Ordered => r[(i, i)] - evals[i],
        };
        dm[(i, i)] = match penalty {
            Penalty::Off => 0.0,
            Penalty::Ordered => 2.0 * dm[(i, i)],
        };
    }
    let (acc, par) = (faer::Accum::Add, faer::Par::Seq);
    faer::linalg::matmul::matmul(
        out.as_mut(),
        acc,
        lz.as_ref(),
        r.as_ref(),
        4.0 * weight,
        par,
    );
    faer::linalg::matmul::matmul(
        out.as_mut(),
        acc,
        la.as_ref(),
        dm.as_ref(),
        4.0 * weight,
        par,
    );
}

/// What [`penalty_hessian_cached`] needs of the point $A$: $\Lambda A$
/// ($k'\times k$) and the residual $R = \operatorname{sym}(A^\top\Lambda A) - T$
/// ($k\times k$) as in [`penalty`], laid out for faer's non-transposed
/// product: $(\Lambda A)^\top$ ($k\times k'$), $[\,\cdot\;A\,]$
/// ($k'\times 2k$, the direction goes in the first $k$ columns) and
/// $[R;\,\cdot\,]$ ($2k\times k$, $\dot R$ goes in the last $k$ rows), so a
/// product is two faer calls, $\dot N = (\Lambda A)^\top Z$ and
/// $W = [Z\;A]\,[R;\dot R]$: at the paper's sizes about three quarters of
/// the time of the three products $Z^\top(\Lambda A)$, $ZR$ and $A\dot R$.
#[derive(Debug)]
pub(crate) struct PenaltyHessianWork {
    /// $\Lambda A$ and $R$.
    point: PenaltyWork,
    /// $(\Lambda A)^\top$.
    lat: Mat<f64>,
    /// $[Z\;A]$.
    za: Mat<f64>,
    /// $[R;\dot R]$.
    rd: Mat<f64>,
    /// $W = ZR + A\dot R$.
    w: Mat<f64>,
}

impl PenaltyHessianWork {
    /// Buffers for $A \in \mathbb{R}^{k'\times k}$.
    pub(crate) fn new(k_prime: usize, k: usize) -> Self {
        Self {
            point: PenaltyWork::new(k_prime, k),
            lat: Mat::zeros(k, k_prime),
            za: Mat::zeros(k_prime, 2 * k),
            rd: Mat::zeros(2 * k, k),
            w: Mat::zeros(k_prime, k),
        }
    }

    /// Sets the point $A$: $\Lambda A$, $R$ (as in [`penalty`]) and their layouts.
    pub(crate) fn set_point(&mut self, penalty: Penalty, evals: &[f64], a: MatRef<'_, f64>) {
        // The value's residual is exactly R; the gradient is not needed.
        let _ = self::penalty(penalty, evals, a, 1.0, None, &mut self.point);
        let k = a.ncols();
        self.lat.copy_from(self.point.la.transpose());
        self.za.as_mut().subcols_mut(k, k).copy_from(a);
        self.rd.as_mut().subrows_mut(0, k).copy_from(&self.point.r);
    }
}

/// [`penalty_hessian`] with the products of the point cached in `work`
/// ([`PenaltyHessianWork::set_point`]); **overwrites** `out` with
/// $\nabla^2 p(A)\lbrack Z\rbrack = 4\Lambda(ZR + A\dot R)$, $\dot R = \dot M$ for
/// eq. 11 and $\dot M - \operatorname{Diag}(\dot M)$ for eq. 9,
/// $\dot M = \dot N + \dot N^\top$, $\dot N = (\Lambda A)^\top Z$ (two
/// products, no allocation).
pub(crate) fn penalty_hessian_cached(
    penalty: Penalty,
    evals: &[f64],
    z: MatRef<'_, f64>,
    work: &mut PenaltyHessianWork,
    mut out: faer::MatMut<'_, f64>,
) {
    use faer::linalg::matmul::matmul;
    use faer::{Accum, Par};
    let PenaltyHessianWork { lat, za, rd, w, .. } = work;
    let k = z.ncols();
    za.as_mut().subcols_mut(0, k).copy_from(z);
    let mut dr = rd.as_mut().subrows_mut(k, k);
    matmul(dr.as_mut(), Accum::Replace, lat.as_ref(), z, 1.0, Par::Seq);
    for j in 0..k {
        for i in 0..j {
            let d = dr[(i, j)] + dr[(j, i)];
            dr[(i, j)] = d;
            dr[(j, i)] = d;
        }
        dr[(j, j)] = match penalty {
            Penalty::Off => 0.0,
            Penalty::Ordered => 2.0 * dr[(j, j)],
        };
    }
    matmul(
        w.as_mut(),
        Accum::Replace,
        za.as_ref(),
        rd.as_ref(),
        1.0,
        Par::Seq,
    );
    for j in 0..k {
        match out.as_mut().col_mut(j).try_as_col_major_mut() {
            Some(o) => {
                crate::kernels::vector::mul_into(o.as_slice_mut(), 4.0, evals, w.col_as_slice(j))
            }
            None => {
                for ((o, x), l) in out
                    .as_mut()
                    .col_mut(j)
                    .iter_mut()
                    .zip(w.col_as_slice(j))
                    .zip(evals)
                {
                    *o = 4.0 * (l * x);
                }
            }
        }
    }
}
