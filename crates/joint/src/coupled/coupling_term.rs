//! The coupling term of eq. 10 and its gradients.
//!
//! With the residual $E = P\bar\Phi_s A_s - Q\bar\Phi_t A_t$ ($l\times k$) and
//! $V = \operatorname{diag}(v)$:
//!
//! $$c(A_s, A_t) = \lVert E V\rVert_F^2,\qquad
//! \nabla_{A_s} c = 2(P\bar\Phi_s)^\top E V^2,\qquad
//! \nabla_{A_t} c = -2(Q\bar\Phi_t)^\top E V^2.$$

use faer::{Mat, MatRef};

use crate::kernels::linalg::mul;

/// The residual $E = R_s A_s - R_t A_t$.
pub(crate) fn residual(
    rows_s: MatRef<'_, f64>,
    a_s: MatRef<'_, f64>,
    rows_t: MatRef<'_, f64>,
    a_t: MatRef<'_, f64>,
) -> Mat<f64> {
    let mut e = mul(rows_s, a_s);
    faer::linalg::matmul::matmul(
        e.as_mut(),
        faer::Accum::Add,
        rows_t,
        a_t,
        -1.0,
        faer::Par::Seq,
    );
    e
}

/// The value $\lVert EV\rVert_F^2$ (`v2` holds $v_j^2$, `None` is $V = I$),
/// and if `grads` is given, `weight` times the gradients **added** to
/// $(G_s, G_t)$. `e` is the $l\times k$ work buffer of the residual.
#[allow(clippy::too_many_arguments)]
pub(crate) fn coupling(
    rows_s: MatRef<'_, f64>,
    a_s: MatRef<'_, f64>,
    rows_t: MatRef<'_, f64>,
    a_t: MatRef<'_, f64>,
    v2: Option<&[f64]>,
    weight: f64,
    grads: Option<(&mut Mat<f64>, &mut Mat<f64>)>,
    e: &mut Mat<f64>,
) -> f64 {
    let (par, acc) = (faer::Par::Seq, faer::Accum::Add);
    faer::linalg::matmul::matmul(e.as_mut(), faer::Accum::Replace, rows_s, a_s, 1.0, par);
    faer::linalg::matmul::matmul(e.as_mut(), acc, rows_t, a_t, -1.0, par);
    let mut value = 0.0;
    for j in 0..e.ncols() {
        let w = v2.map_or(1.0, |v| v[j]);
        for i in 0..e.nrows() {
            let x = e[(i, j)];
            value += w * x * x;
            e[(i, j)] = w * x; // E V²
        }
    }
    if let Some((gs, gt)) = grads
        && weight != 0.0
    {
        add_back_products(rows_s, rows_t, e.as_ref(), 2.0 * weight, gs, gt);
    }
    value
}

/// The Hessian-vector product of the coupling term along $(Z_s, Z_t)$,
/// times `weight`, **added** to $(H_s, H_t)$. The term is quadratic, so it
/// does not depend on the point: with $\dot E = R_s Z_s - R_t Z_t$,
/// $H_s \mathrel{+}= 2 R_s^\top\dot E V^2$, $H_t \mathrel{+}= -2 R_t^\top\dot E V^2$.
#[allow(clippy::too_many_arguments)]
pub(crate) fn coupling_hessian(
    rows_s: MatRef<'_, f64>,
    z_s: MatRef<'_, f64>,
    rows_t: MatRef<'_, f64>,
    z_t: MatRef<'_, f64>,
    v2: Option<&[f64]>,
    weight: f64,
    hs: &mut Mat<f64>,
    ht: &mut Mat<f64>,
) {
    if weight == 0.0 {
        return;
    }
    let mut e = residual(rows_s, z_s, rows_t, z_t);
    if let Some(v) = v2 {
        for j in 0..e.ncols() {
            for i in 0..e.nrows() {
                e[(i, j)] *= v[j];
            }
        }
    }
    add_back_products(rows_s, rows_t, e.as_ref(), 2.0 * weight, hs, ht);
}

/// $H_s \mathrel{+}= \alpha R_s^\top Y$, $H_t \mathrel{-}= \alpha R_t^\top Y$: the
/// back-products of the gradient ($Y = EV^2$) and of the Hessian
/// ($Y = \dot EV^2$).
fn add_back_products(
    rows_s: MatRef<'_, f64>,
    rows_t: MatRef<'_, f64>,
    y: MatRef<'_, f64>,
    alpha: f64,
    hs: &mut Mat<f64>,
    ht: &mut Mat<f64>,
) {
    for (h, rows, sign) in [(hs, rows_s, 1.0), (ht, rows_t, -1.0)] {
        faer::linalg::matmul::matmul(
            h.as_mut(),
            faer::Accum::Add,
            rows.transpose(),
            y,
            sign * alpha,
            faer::Par::Seq,
        );
    }
}
