//! The preconditioner of the coupled problem: per column $j$ of the stacked
//! variable, the inverse of a model $K_j$ of the Euclidean Hessian, in
//! Woodbury form when the coupling rows are fewer than the unknowns.
//!
//! The coupling terms act on column $j$ of every $A_s$ through
//! $2\mu v_j^2 J_e^\top J_e$ and the penalty's curvature at the eigenbasis
//! is diagonal, so $K_j = E_j + J^\top W_j J$ with $E_j$ diagonal and $J$
//! the $L\times n$ stacked coupling rows. When $L < n$ (at the paper's sizes
//! $L = 40$ rows, $n = 2k' = 80$ unknowns per column),
//! $K_j^{-1} = E_j^{-1} - E_j^{-1}J^\top C_j J E_j^{-1}$ needs one
//! $L\times L$ core $C_j$ per column instead of an $n\times n$ inverse: it
//! builds about three times faster than the explicit inverses and applies
//! faster, with the products by $J$ and $J^\top$ shared by all columns. The
//! explicit inverses remain for $L \ge n$.
//!
//! The curvature model is that of the eigenbasis ([`build_preconditioner`],
//! built once) or, rebuilt by the trust region in its local phase, that of
//! the current point in the basis $[A_s, A_s^\perp]$ ([`build_at_point`]),
//! applied as $W K_j^{-1} W^\top$: same forms, rotated rows.

use faer::Mat;

use super::penalty::Penalty;
use super::problem::Edge;
use crate::kernels::scratch::Reuse;

/// Per column $j$ of the stacked variable $[A_1; \dots; A_N]$, the inverse
/// of $K_j = 2\mu\sum_e v_{e,j}^2 J_e^\top J_e + \operatorname{diag}(c_{\cdot j}) + \delta I$.
#[derive(Clone, Debug)]
pub(super) struct Preconditioner {
    offsets: Vec<usize>,
    kind: PreconditionerKind,
    /// Per shape $s$, the orthogonal $W_s$ ($k'_s\times k'_s$) and
    /// $W_s^\top$ of a model built at a point ([`build_at_point`]): the
    /// preconditioner is then $W K_j^{-1} W^\top$ per column, $W$ the
    /// block diagonal of the $W_s$. `None` for the eigenbasis ($W = I$).
    rotation: Option<Vec<[Mat<f64>; 2]>>,
    /// The work buffers of [`PreconditionerKind::LowRank`].
    scratch: Reuse<LowRankScratch>,
    /// One factor of one vector in the rotated basis ($k'_s\times k$).
    rotated: Reuse<Vec<f64>>,
}

/// Work buffers of the Woodbury form for $r$ vectors: $X = E^{-1}v$ and
/// $Y = J^\top T$ ($n\times kr$), $Z = JX$ and $T$ ($L\times kr$), column
/// $jr + c$ for column $j$ of vector $c$.
#[derive(Debug, Default)]
struct LowRankScratch {
    x: Vec<f64>,
    z: Vec<f64>,
    t: Vec<f64>,
    y: Vec<f64>,
}

#[derive(Clone, Debug)]
enum PreconditionerKind {
    /// $K_j^{-1}$, explicit: one small matrix-vector product per column is
    /// several times faster than two triangular solves at these sizes.
    Dense(Vec<Mat<f64>>),
    /// Woodbury form, when the stacked coupling rows $J$ ($L\times n$) are
    /// fewer than the unknowns: with $E_j = \operatorname{diag}(c_{\cdot j}) + \delta I$
    /// and $S_j = \operatorname{diag}(\sqrt{2\mu}\,v_{e,j})$ per row,
    /// $K_j^{-1} = E_j^{-1} - E_j^{-1}J^\top C_j J E_j^{-1}$,
    /// $C_j = S_j(I + S_j J E_j^{-1} J^\top S_j)^{-1}S_j$ ($L\times L$).
    /// The products with $J$ and $J^\top$ run for all columns at once.
    LowRank {
        /// $J$, $L \times n$, and $J^\top$, stored (faer's product with a
        /// non-transposed left operand is the faster one at these sizes).
        rows: Mat<f64>,
        rows_t: Mat<f64>,
        /// $E_j^{-1}$, $n \times k$.
        inv_diag: Mat<f64>,
        /// $C_j$ per column, column-major, one after another ($kL^2$
        /// entries), cache-line aligned (each core is read whole per application).
        cores: crate::kernels::vector::Aligned,
    },
}

impl Preconditioner {
    /// Copies column `j` of every factor of the flat `v` into `col` (length $n$).
    fn gather(&self, k: usize, v: &[f64], j: usize, col: &mut [f64]) {
        for s in 0..self.offsets.len() - 1 {
            let (o0, o1) = (self.offsets[s], self.offsets[s + 1]);
            let rows = o1 - o0;
            let base = o0 * k + j * rows;
            col[o0..o1].copy_from_slice(&v[base..base + rows]);
        }
    }

    /// The inverse of [`Preconditioner::gather`].
    fn scatter(&self, k: usize, col: &[f64], j: usize, v: &mut [f64]) {
        for s in 0..self.offsets.len() - 1 {
            let (o0, o1) = (self.offsets[s], self.offsets[s + 1]);
            let rows = o1 - o0;
            let base = o0 * k + j * rows;
            v[base..base + rows].copy_from_slice(&col[o0..o1]);
        }
    }

    /// Applies $K_j^{-1}$ to column $j$ of every factor of `xi` (one
    /// matrix per shape, $k$ columns each), through a flat copy.
    pub(super) fn apply_to_mats(&self, k: usize, xi: &mut [Mat<f64>]) {
        let n = self.offsets[self.offsets.len() - 1];
        let mut flat = vec![0.0; n * k];
        for (s, m) in xi.iter().enumerate() {
            let base = self.offsets[s] * k;
            let rows = m.nrows();
            for j in 0..k {
                flat[base + j * rows..base + (j + 1) * rows].copy_from_slice(m.col_as_slice(j));
            }
        }
        self.apply(k, &mut [&mut flat]);
        for (s, m) in xi.iter_mut().enumerate() {
            let base = self.offsets[s] * k;
            let rows = m.nrows();
            for j in 0..k {
                m.col_as_slice_mut(j)
                    .copy_from_slice(&flat[base + j * rows..base + (j + 1) * rows]);
            }
        }
    }

    /// Applies $W K_j^{-1} W^\top$ to column $j$ of every factor of every
    /// flat vector ($W = I$ at the eigenbasis).
    pub(super) fn apply(&self, k: usize, vectors: &mut [&mut [f64]]) {
        let Some(rotation) = &self.rotation else {
            self.apply_model(k, vectors);
            return;
        };
        self.rotate(k, rotation, 1, vectors);
        self.apply_model(k, vectors);
        self.rotate(k, rotation, 0, vectors);
    }

    /// Multiplies factor $s$ of every vector by `rotation[s][which]`
    /// ($W_s$ for 0, $W_s^\top$ for 1), through one $k'_s\times k$ buffer.
    fn rotate(
        &self,
        k: usize,
        rotation: &[[Mat<f64>; 2]],
        which: usize,
        vectors: &mut [&mut [f64]],
    ) {
        use faer::{Accum, MatMut, MatRef, Par};
        self.rotated.with(Vec::new, |buf| {
            for v in vectors.iter_mut() {
                for (s, w) in rotation.iter().enumerate() {
                    let (o0, o1) = (self.offsets[s] * k, self.offsets[s + 1] * k);
                    let rows = self.offsets[s + 1] - self.offsets[s];
                    buf.clear();
                    buf.extend_from_slice(&v[o0..o1]);
                    faer::linalg::matmul::matmul(
                        MatMut::from_column_major_slice_mut(&mut v[o0..o1], rows, k),
                        Accum::Replace,
                        w[which].as_ref(),
                        MatRef::from_column_major_slice(buf, rows, k),
                        1.0,
                        Par::Seq,
                    );
                }
            }
        });
    }

    /// Applies $K_j^{-1}$ to column $j$ of every factor of every flat vector.
    fn apply_model(&self, k: usize, vectors: &mut [&mut [f64]]) {
        use faer::linalg::matmul::matmul;
        use faer::{Accum, MatMut, MatRef, Par};
        let n = self.offsets[self.offsets.len() - 1];
        let r = vectors.len();
        match &self.kind {
            PreconditionerKind::Dense(inverses) => {
                // Column j of every factor of every vector, stacked: n × r.
                let mut rhs = Mat::<f64>::zeros(n, r);
                let mut out = Mat::<f64>::zeros(n, r);
                for (j, inv) in inverses.iter().enumerate() {
                    for (c, v) in vectors.iter().enumerate() {
                        self.gather(k, v, j, rhs.col_as_slice_mut(c));
                    }
                    matmul(
                        out.as_mut(),
                        Accum::Replace,
                        inv.as_ref(),
                        rhs.as_ref(),
                        1.0,
                        Par::Seq,
                    );
                    for (c, v) in vectors.iter_mut().enumerate() {
                        self.scatter(k, out.col_as_slice(c), j, v);
                    }
                }
            }
            PreconditionerKind::LowRank {
                rows,
                rows_t,
                inv_diag,
                cores,
            } => self.scratch.with(LowRankScratch::default, |s| {
                let l = rows.nrows();
                let kr = k * r;
                s.x.resize(n * kr, 0.0);
                s.z.resize(l * kr, 0.0);
                s.t.resize(l * kr, 0.0);
                s.y.resize(n * kr, 0.0);
                // X = E⁻¹ v, gathered and scaled in one pass per factor.
                for (c, v) in vectors.iter().enumerate() {
                    for j in 0..k {
                        let col = &mut s.x[(j * r + c) * n..(j * r + c + 1) * n];
                        let d = inv_diag.col_as_slice(j);
                        for (&o0, &o1) in self.offsets.iter().zip(&self.offsets[1..]) {
                            let base = o0 * k + j * (o1 - o0);
                            crate::kernels::vector::mul_into(
                                &mut col[o0..o1],
                                1.0,
                                &d[o0..o1],
                                &v[base..base + (o1 - o0)],
                            );
                        }
                    }
                }
                // Z = J X, T_j = C_j Z_j, Y = Jᵀ T.
                matmul(
                    MatMut::from_column_major_slice_mut(&mut s.z, l, kr),
                    Accum::Replace,
                    rows.as_ref(),
                    MatRef::from_column_major_slice(&s.x, n, kr),
                    1.0,
                    Par::Seq,
                );
                s.t.fill(0.0);
                for ((core, z), t) in cores
                    .chunks_exact(l * l)
                    .zip(s.z.chunks_exact(l * r))
                    .zip(s.t.chunks_exact_mut(l * r))
                {
                    crate::kernels::vector::matmat_add(core, z, t, r);
                }
                matmul(
                    MatMut::from_column_major_slice_mut(&mut s.y, n, kr),
                    Accum::Replace,
                    rows_t.as_ref(),
                    MatRef::from_column_major_slice(&s.t, l, kr),
                    1.0,
                    Par::Seq,
                );
                // K⁻¹v = X − E⁻¹ Y, written straight into v.
                for (c, v) in vectors.iter_mut().enumerate() {
                    for j in 0..k {
                        let cc = j * r + c;
                        let x = &s.x[cc * n..(cc + 1) * n];
                        let y = &s.y[cc * n..(cc + 1) * n];
                        let d = inv_diag.col_as_slice(j);
                        for (&o0, &o1) in self.offsets.iter().zip(&self.offsets[1..]) {
                            let base = o0 * k + j * (o1 - o0);
                            crate::kernels::vector::sub_mul_into(
                                &mut v[base..base + (o1 - o0)],
                                &x[o0..o1],
                                &d[o0..o1],
                                &y[o0..o1],
                            );
                        }
                    }
                }
            }),
        }
    }
}

/// The preconditioner of [`CoupledProblem`](super::CoupledProblem): per column
/// $j$, the exact Euclidean Hessian of the coupling terms (which act on
/// column $j$ of every $A_s$ through $2\mu v_j^2 J_e^\top J_e$, $J_e =
/// [\,\alpha P\bar\Phi_s \; -\beta Q\bar\Phi_t\,]$ placed in the stacked
/// rows of $s$ and $t$) plus the penalty's curvature at the eigenbasis,
/// $c_{ij} = 2(\tilde\lambda_i - \tilde\lambda_j)^2$ for row $i$ of shape
/// $s$ (the curvature of a rotation of $\phi_j$ towards $\phi_i$), plus
/// $\delta = 10^{-3}\operatorname{tr}(K_j)/n$ to keep it definite. `None`
/// when a factorization fails (the optimizer then runs unpreconditioned).
/// With `low_rank`, the Woodbury form when it applies.
pub(super) fn build_preconditioner(
    evals: &[Vec<f64>],
    edges: &[Edge],
    k: usize,
    mu: f64,
    low_rank: bool,
) -> Option<Preconditioner> {
    let offsets = offsets_of(evals.iter().map(Vec::len));
    let mut diag = Mat::<f64>::zeros(offsets[offsets.len() - 1], k);
    for j in 0..k {
        for (s, ev) in evals.iter().enumerate() {
            for (i, li) in ev.iter().enumerate() {
                let d = li - ev[j];
                diag[(offsets[s] + i, j)] = 2.0 * d * d;
            }
        }
    }
    build_from_model(&diag, edges, &offsets, k, mu, low_rank, None)
}

/// The start of each shape's rows in a stacked column, and the total.
fn offsets_of(rows: impl Iterator<Item = usize>) -> Vec<usize> {
    let mut offsets = vec![0];
    for r in rows {
        offsets.push(offsets[offsets.len() - 1] + r);
    }
    offsets
}

/// The inverses of $K_j = 2\mu\sum_e v_{e,j}^2 J_e^\top J_e + \operatorname{diag}(c_{\cdot j}) + \delta I$
/// for the curvatures `diag` ($c$, $n\times k$) and the coupling rows of
/// `edges` (already in the basis of `rotation`), in Woodbury form when
/// `low_rank` and it applies, else explicit.
fn build_from_model(
    diag: &Mat<f64>,
    edges: &[Edge],
    offsets: &[usize],
    k: usize,
    mu: f64,
    low_rank: bool,
    rotation: Option<Vec<[Mat<f64>; 2]>>,
) -> Option<Preconditioner> {
    let n = offsets[offsets.len() - 1];
    if low_rank && let Some(kind) = build_low_rank(diag, edges, offsets, k, mu) {
        return Some(Preconditioner {
            offsets: offsets.to_vec(),
            kind,
            rotation,
            scratch: Reuse::new(),
            rotated: Reuse::new(),
        });
    }
    // Gram blocks per edge: RᵀR of both sides and the cross term.
    let grams: Vec<[Mat<f64>; 3]> = edges
        .iter()
        .map(|e| {
            [
                crate::kernels::linalg::tmul(e.rows_source.as_ref(), e.rows_source.as_ref()),
                crate::kernels::linalg::tmul(e.rows_target.as_ref(), e.rows_target.as_ref()),
                crate::kernels::linalg::tmul(e.rows_source.as_ref(), e.rows_target.as_ref()),
            ]
        })
        .collect();
    let mut factors = Vec::with_capacity(k);
    for j in 0..k {
        let mut kj = Mat::<f64>::zeros(n, n);
        for (e, [gss, gtt, gst]) in edges.iter().zip(&grams) {
            let w = 2.0 * mu * e.v2.as_ref().map_or(1.0, |v| v[j]);
            if w == 0.0 {
                continue;
            }
            let (os, ot) = (offsets[e.source], offsets[e.target]);
            for b in 0..gss.ncols() {
                for a in 0..gss.nrows() {
                    kj[(os + a, os + b)] += w * gss[(a, b)];
                }
            }
            for b in 0..gtt.ncols() {
                for a in 0..gtt.nrows() {
                    kj[(ot + a, ot + b)] += w * gtt[(a, b)];
                }
            }
            for b in 0..gst.ncols() {
                for a in 0..gst.nrows() {
                    kj[(os + a, ot + b)] -= w * gst[(a, b)];
                    kj[(ot + b, os + a)] -= w * gst[(a, b)];
                }
            }
        }
        for i in 0..n {
            kj[(i, i)] += diag[(i, j)];
        }
        let trace: f64 = (0..n).map(|i| kj[(i, i)]).sum();
        let delta = 1e-3 * trace / n as f64 + f64::MIN_POSITIVE;
        for i in 0..n {
            kj[(i, i)] += delta;
        }
        let llt = kj.llt(faer::Side::Lower).ok()?;
        factors.push(faer::linalg::solvers::DenseSolveCore::inverse(&llt));
    }
    Some(Preconditioner {
        offsets: offsets.to_vec(),
        kind: PreconditionerKind::Dense(factors),
        rotation,
        scratch: Reuse::new(),
        rotated: Reuse::new(),
    })
}

/// The preconditioner rebuilt as a model of the Riemannian Hessian at the
/// point $x = (A_s)$ with Euclidean gradient `egrad`: per shape the basis
/// $W_s = [A_s, A_s^\perp]$, in which $c_{ij}$ is the exact diagonal of the
/// penalty's Riemannian Hessian (with the $-\xi\operatorname{sym}(A_s^\top\nabla_s f)$
/// term) along the tangent directions $A_s(e_ie_j^\top - e_je_i^\top)/\sqrt2$
/// ($i < k$) and $A_s^\perp e_{i-k}e_j^\top$ ($i \ge k$), negative values
/// set to zero, and the coupling is exact with the rows $R_sW_s$; the same
/// $\delta$ and forms as [`build_preconditioner`]. At the eigenbasis the
/// rows $i \ge k$ have no curvature (the penalty is quartic there), so the
/// model of [`build_preconditioner`] is the better start; near a solution
/// this one is: its curvatures follow the residuals and multipliers of the
/// point, which shrink the spread of the preconditioned Hessian.
/// `None` when a factorization fails.
#[allow(clippy::too_many_arguments)]
pub(super) fn build_at_point(
    evals: &[Vec<f64>],
    penalty: Penalty,
    edges: &[Edge],
    x: &[Mat<f64>],
    egrad: &[Mat<f64>],
    k: usize,
    mu: f64,
    low_rank: bool,
) -> Option<Preconditioner> {
    let offsets = offsets_of(evals.iter().map(Vec::len));
    let mut diag = Mat::<f64>::zeros(offsets[offsets.len() - 1], k);
    let mut rotation = Vec::with_capacity(x.len());
    for (s, ((ev, a), g)) in evals.iter().zip(x).zip(egrad).enumerate() {
        let (w, c) = point_curvature(penalty, ev, a, g);
        for j in 0..k {
            for (d, c) in diag.col_as_slice_mut(j)[offsets[s]..offsets[s + 1]]
                .iter_mut()
                .zip(c.col_as_slice(j))
            {
                *d = c.max(0.0);
            }
        }
        let wt = w.transpose().to_owned();
        rotation.push([w, wt]);
    }
    let rotated: Vec<Edge> = edges
        .iter()
        .map(|e| Edge {
            source: e.source,
            target: e.target,
            rows_source: &e.rows_source * &rotation[e.source][0],
            rows_target: &e.rows_target * &rotation[e.target][0],
            v2: e.v2.clone(),
        })
        .collect();
    build_from_model(&diag, &rotated, &offsets, k, mu, low_rank, Some(rotation))
}

/// One shape's basis $W = [A, A^\perp]$ ($k'\times k'$, orthogonal) and the
/// $k'\times k$ curvatures of [`build_at_point`] (row $i$ of column $j$;
/// zero for $i = j$, the normal direction), from the point `a`, its
/// eigenvalues and the Euclidean gradient `g` of the whole objective. With
/// $M = A^\top\Lambda A$, $R = M - T$ the penalty's residual and
/// $S = \operatorname{sym}(A^\top g)$, the quadratic form
/// $\langle\xi, \nabla^2 p[\xi] - \xi S\rangle$ is, along
/// $(a_ie_j^\top - a_je_i^\top)/\sqrt2$,
/// $2(m_{ii}r_{jj} + m_{jj}r_{ii} - 2m_{ij}r_{ij}) + 2q_{ij} - \tfrac12(s_{ii} + s_{jj})$,
/// $q_{ij} = \lVert m_i\rVert^2 + \lVert m_j\rVert^2 + 2m_{ij}^2 - 2m_{ii}m_{jj}$
/// (eq. 11; eq. 9 subtracts $4m_{ij}^2$), and along $w e_j^\top$, $w$ a
/// column of $A^\perp$ and $u = A^\top\Lambda w$,
/// $4(w^\top\Lambda w)\,r_{jj} + 4(\lVert u\rVert^2 \pm u_j^2) - s_{jj}$
/// ($+$ for eq. 11, $-$ for eq. 9).
fn point_curvature(
    penalty: Penalty,
    ev: &[f64],
    a: &Mat<f64>,
    g: &Mat<f64>,
) -> (Mat<f64>, Mat<f64>) {
    let (kp, k) = (a.nrows(), a.ncols());
    let q = a.qr().compute_Q();
    let w = Mat::from_fn(kp, kp, |r, c| if c < k { a[(r, c)] } else { q[(r, c)] });
    let la = crate::kernels::linalg::diag_mul(ev, a.as_ref());
    let m = crate::kernels::linalg::tmul(a.as_ref(), la.as_ref());
    let m = Mat::from_fn(k, k, |i, j| 0.5 * (m[(i, j)] + m[(j, i)]));
    let res = Mat::from_fn(k, k, |i, j| match (penalty, i == j) {
        (_, false) => m[(i, j)],
        (Penalty::Off, true) => 0.0,
        (Penalty::Ordered, true) => m[(i, i)] - ev[i],
    });
    let sg = crate::kernels::linalg::tmul(a.as_ref(), g.as_ref());
    let col2: Vec<f64> = (0..k)
        .map(|i| (0..k).map(|r| m[(r, i)] * m[(r, i)]).sum())
        .collect();
    let perp = w.as_ref().subcols(k, kp - k);
    let u = crate::kernels::linalg::tmul(la.as_ref(), perp);
    let wlw: Vec<f64> = (0..kp - k)
        .map(|c| (0..kp).map(|r| ev[r] * perp[(r, c)] * perp[(r, c)]).sum())
        .collect();
    let uu: Vec<f64> = (0..kp - k)
        .map(|c| (0..k).map(|r| u[(r, c)] * u[(r, c)]).sum())
        .collect();
    let mut out = Mat::<f64>::zeros(kp, k);
    for j in 0..k {
        for i in (0..k).filter(|&i| i != j) {
            let (mij, rij) = (m[(i, j)], res[(i, j)]);
            let r = 2.0 * (m[(i, i)] * res[(j, j)] + m[(j, j)] * res[(i, i)] - 2.0 * mij * rij);
            let mut q = col2[i] + col2[j] + 2.0 * mij * mij - 2.0 * m[(i, i)] * m[(j, j)];
            if penalty == Penalty::Off {
                q -= 4.0 * mij * mij;
            }
            out[(i, j)] = r + 2.0 * q - 0.5 * (sg[(i, i)] + sg[(j, j)]);
        }
        for c in 0..kp - k {
            let uj = u[(j, c)] * u[(j, c)];
            let pen = match penalty {
                Penalty::Ordered => uu[c] + uj,
                Penalty::Off => uu[c] - uj,
            };
            out[(k + c, j)] = 4.0 * wlw[c] * res[(j, j)] + 4.0 * pen - sg[(j, j)];
        }
    }
    (w, out)
}

/// The Woodbury form of [`build_preconditioner`] (same $K_j$), for
/// $L = \sum_e l_e < n$; `None` when it does not apply or a factorization fails.
///
/// The cores $C_j = S_j M_j^{-1} S_j$, $M_j = I + S_j H_j S_j$, need the $k$
/// symmetric $L\times L$ matrices $H_j = J E_j^{-1} J^\top$,
/// $(H_j)_{ab} = \sum_c J_{ac} J_{bc}\,(E_j^{-1})_c$. They are one product:
/// with $G$ the $n\times L(L+1)/2$ matrix of the products $J_{ac} J_{bc}$ of
/// the row pairs $a \ge b$ (packed lower order: column $b$, then row $a$),
/// $(E^{-1})^\top G$ ($E^{-1}$ the $n\times k$ matrix of the $(E_j^{-1})_c$)
/// holds the packed lower triangle of $H_j$ in row $j$: half the
/// multiply-adds of $k$ separate products $(J E_j^{-1}) J^\top$, as one
/// large product instead of $k$ small ones. $G$ is formed and multiplied in
/// chunks of whole columns $b$ (about [`PAIR_CHUNK`] pairs, 100 KB at
/// $n = 80$), and each chunk of rows of the product is transposed into the
/// packed $H_j$ at the start of the cores' buffer, which
/// [`crate::kernels::spd::woodbury_cores`] then replaces by the cores in place (all
/// $k$ at once, one per SIMD lane). Beyond the cores themselves this needs
/// no buffer of more than one chunk.
fn build_low_rank(
    curvature: &Mat<f64>,
    edges: &[Edge],
    offsets: &[usize],
    k: usize,
    mu: f64,
) -> Option<PreconditionerKind> {
    let n = offsets[offsets.len() - 1];
    let l: usize = edges.iter().map(|e| e.rows_source.nrows()).sum();
    if l == 0 || l >= n {
        return None;
    }
    // J: per edge, [α PΦ_s, −β QΦ_t] in the columns of s and t.
    let mut rows = Mat::<f64>::zeros(l, n);
    let mut edge_of_row = Vec::with_capacity(l);
    let mut r0 = 0;
    for (index, e) in edges.iter().enumerate() {
        let le = e.rows_source.nrows();
        let (os, ot) = (offsets[e.source], offsets[e.target]);
        for (block, sign, offset) in [(&e.rows_source, 1.0, os), (&e.rows_target, -1.0, ot)] {
            for b in 0..block.ncols() {
                let dst = &mut rows.col_as_slice_mut(offset + b)[r0..r0 + le];
                for (d, x) in dst.iter_mut().zip(block.col_as_slice(b)) {
                    *d = sign * x;
                }
            }
        }
        edge_of_row.extend(std::iter::repeat_n(index, le));
        r0 += le;
    }
    // Squared norms of the columns of J per edge, for tr(K_j).
    let energies: Vec<f64> = edges
        .iter()
        .map(|e| {
            let (s, t) =
                crate::kernels::linalg::norm2_pair(e.rows_source.as_ref(), e.rows_target.as_ref());
            s + t
        })
        .collect();
    // Per column j: E_j⁻¹ (column j of an n × k matrix) and the row scales
    // S_j (row j of a k × L matrix).
    let mut inv_diag = Mat::<f64>::zeros(n, k);
    let mut row_scales = vec![0.0; l * k];
    let mut w = vec![0.0; edges.len()];
    for j in 0..k {
        for (w, e) in w.iter_mut().zip(edges) {
            *w = 2.0 * mu * e.v2.as_ref().map_or(1.0, |v| v[j]);
        }
        let mut trace: f64 = w.iter().zip(&energies).map(|(w, e)| w * e).sum();
        let diag = inv_diag.col_as_slice_mut(j);
        for (d, c) in diag.iter_mut().zip(curvature.col_as_slice(j)) {
            *d = *c;
            trace += *c;
        }
        let delta = 1e-3 * trace / n as f64 + f64::MIN_POSITIVE;
        for d in diag.iter_mut() {
            *d = 1.0 / (*d + delta);
        }
        if !crate::kernels::vector::all_finite(diag) {
            return None;
        }
        for (a, &e) in edge_of_row.iter().enumerate() {
            row_scales[j + a * k] = w[e].max(0.0).sqrt();
        }
    }
    // The packed H_j into the first k L(L+1)/2 entries of the cores' buffer.
    // The chunk buffers live to the end of the function: dropping them
    // before the sweeps (whose batch buffer then reuses their memory) makes
    // the whole construction measurably slower.
    let pairs = l * (l + 1) / 2;
    let mut cores = vec![0.0; k * l * l];
    let jt = rows.transpose().to_owned();
    let most = (PAIR_CHUNK + l).min(pairs);
    let mut products = vec![0.0; n * most];
    let mut block = vec![0.0; k * most];
    let (mut b0, mut p0) = (0, 0);
    while b0 < l {
        // Columns b0..b1 of the packed triangle: m pairs.
        let (mut b1, mut m) = (b0, 0);
        while b1 < l && m < PAIR_CHUNK {
            m += l - b1;
            b1 += 1;
        }
        let products = &mut products[..n * m];
        crate::kernels::spd::pair_products(&jt, b0, b1, products);
        let block = &mut block[..k * m];
        faer::linalg::matmul::matmul(
            faer::MatMut::from_column_major_slice_mut(block, k, m),
            faer::Accum::Replace,
            inv_diag.as_ref().transpose(),
            faer::MatRef::from_column_major_slice(products, n, m),
            1.0,
            faer::Par::Seq,
        );
        crate::kernels::spd::transpose_into(block, k, m, &mut cores[p0..], pairs);
        b0 = b1;
        p0 += m;
    }
    // C_j = S_j (I + S_j H_j S_j)⁻¹ S_j, all k at once.
    if !crate::kernels::spd::woodbury_cores(&mut cores, &row_scales, l, k) {
        return None;
    }
    Some(PreconditionerKind::LowRank {
        rows_t: jt,
        rows,
        inv_diag,
        // A fresh copy, not the work buffer itself: slightly faster per
        // application (placement against the other hot data).
        cores: crate::kernels::vector::Aligned::from_slice(&cores),
    })
}

/// Pairs of rows of $J$ per chunk of the product forming the $H_j$ of
/// [`build_low_rank`]: large enough for an efficient product, small enough
/// for the chunk of $G$ to stay in cache and the transient memory to stay
/// well below that of the cores.
const PAIR_CHUNK: usize = 128;

#[cfg(test)]
mod tests {
    use super::*;

    /// The cores of the Woodbury form (one product for all $H_j$, batched
    /// sweeps) agree with the per-column route, $C_j = S_j
    /// (I + S_j J E_j^{-1} J^\top S_j)^{-1} S_j$ from faer's Cholesky
    /// inverse, for three shapes, two weighted couplings (one weight zero)
    /// and a number of columns that leaves a partial SIMD batch.
    #[test]
    fn low_rank_cores_match_cholesky_route() {
        let mut rand = crate::test_rng::uniform(2024);
        let (k, mu) = (7, 0.8);
        let kps = [11, 13, 12];
        let evals: Vec<Vec<f64>> = kps
            .iter()
            .map(|&kp| {
                let mut v: Vec<f64> = (0..kp).map(|i| i as f64 * (1.0 + 0.3 * rand())).collect();
                v.sort_by(f64::total_cmp);
                v
            })
            .collect();
        let mut edge = |source: usize, target: usize, l: usize, zero: usize| Edge {
            source,
            target,
            rows_source: Mat::from_fn(l, kps[source], |_, _| rand()),
            rows_target: Mat::from_fn(l, kps[target], |_, _| rand()),
            v2: Some(
                (0..k)
                    .map(|j| {
                        if j == zero {
                            0.0
                        } else {
                            0.2 + 2.0 * (j % 3) as f64
                        }
                    })
                    .collect(),
            ),
        };
        let edges = vec![edge(0, 1, 9, 2), edge(2, 1, 6, 5)];
        let p = build_preconditioner(&evals, &edges, k, mu, true).expect("low rank");
        let PreconditionerKind::LowRank {
            rows,
            inv_diag,
            cores,
            ..
        } = &p.kind
        else {
            panic!("expected the Woodbury form");
        };
        let l = rows.nrows();
        for j in 0..k {
            let sqrt_w: Vec<f64> = edges
                .iter()
                .flat_map(|e| {
                    let w = 2.0 * mu * e.v2.as_ref().map_or(1.0, |v| v[j]);
                    std::iter::repeat_n(w.max(0.0).sqrt(), e.rows_source.nrows())
                })
                .collect();
            let scaled = Mat::from_fn(l, rows.ncols(), |a, c| {
                sqrt_w[a] * rows[(a, c)] * inv_diag[(c, j)]
            });
            let h = &scaled * rows.transpose();
            let m = Mat::from_fn(l, l, |a, b| {
                f64::from(u8::from(a == b)) + h[(a, b)] * sqrt_w[b]
            });
            let inv = faer::linalg::solvers::DenseSolveCore::inverse(
                &m.llt(faer::Side::Lower).expect("definite"),
            );
            let expect = Mat::from_fn(l, l, |a, b| inv[(a, b)] * sqrt_w[a] * sqrt_w[b]);
            let scale = (0..l * l).fold(0.0_f64, |m, i| m.max(expect[(i % l, i / l)].abs()));
            for b in 0..l {
                for a in 0..l {
                    let got = cores[j * l * l + a + b * l];
                    assert!(
                        (got - expect[(a, b)]).abs() <= 1e-12 * scale,
                        "j={j} ({a},{b}): {got} vs {}",
                        expect[(a, b)]
                    );
                }
            }
        }
    }

    /// The Woodbury form applies the same $K_j^{-1}$ as the explicit inverses.
    #[test]
    fn low_rank_preconditioner_matches_dense() {
        let (kp, k, l) = (9, 4, 5);
        let mut rand = crate::test_rng::uniform(12345);
        let evals: Vec<Vec<f64>> = (0..2)
            .map(|s| (0..kp).map(|i| (i + s) as f64 / kp as f64).collect())
            .collect();
        let edges = vec![Edge {
            source: 0,
            target: 1,
            rows_source: Mat::from_fn(l, kp, |_, _| rand()),
            rows_target: Mat::from_fn(l, kp, |_, _| rand()),
            v2: Some((0..k).map(|j| 0.5 + j as f64).collect()),
        }];
        let dense = build_preconditioner(&evals, &edges, k, 0.7, false).expect("dense");
        let low = build_preconditioner(&evals, &edges, k, 0.7, true).expect("low rank");
        assert!(matches!(low.kind, PreconditionerKind::LowRank { .. }));
        assert!(matches!(dense.kind, PreconditionerKind::Dense(_)));
        let v: Vec<f64> = (0..2 * kp * k).map(|_| rand()).collect();
        let w: Vec<f64> = (0..2 * kp * k).map(|_| rand()).collect();
        let (mut a, mut b) = (v.clone(), w.clone());
        dense.apply(k, &mut [&mut a, &mut b]);
        let (mut c, mut d) = (v, w);
        low.apply(k, &mut [&mut c, &mut d]);
        for (x, y) in a.iter().chain(&b).zip(c.iter().chain(&d)) {
            assert!((x - y).abs() <= 1e-9 * (1.0 + x.abs()), "{x} vs {y}");
        }
    }

    /// A random point of $\mathrm{St}(k', k)$ (Q of a random matrix).
    fn stiefel(rand: &mut impl FnMut() -> f64, kp: usize, k: usize) -> Mat<f64> {
        Mat::from_fn(kp, k, |_, _| rand() - 0.5)
            .qr()
            .compute_thin_Q()
    }

    /// The curvatures of [`point_curvature`] are the quadratic forms
    /// $\langle\xi, \nabla^2 p[\xi] - \xi\operatorname{sym}(A^\top g)\rangle$
    /// of the penalty's Hessian product along the unit tangent directions
    /// of the basis $[A, A^\perp]$, for both penalties at a random point.
    #[test]
    fn point_curvature_is_the_hessian_diagonal() {
        let mut rand = crate::test_rng::uniform(77);
        let (kp, k) = (9, 4);
        let mut ev: Vec<f64> = (0..kp).map(|_| rand()).collect();
        ev.sort_by(f64::total_cmp);
        let a = stiefel(&mut rand, kp, k);
        let g = Mat::from_fn(kp, k, |_, _| rand() - 0.5);
        let ag = crate::kernels::linalg::tmul(a.as_ref(), g.as_ref());
        let sym = Mat::from_fn(k, k, |i, j| 0.5 * (ag[(i, j)] + ag[(j, i)]));
        for penalty in [Penalty::Ordered, Penalty::Off] {
            let (w, c) = point_curvature(penalty, &ev, &a, &g);
            let wtw = crate::kernels::linalg::tmul(w.as_ref(), w.as_ref());
            for j in 0..kp {
                for i in 0..kp {
                    let e = f64::from(u8::from(i == j));
                    assert!((wtw[(i, j)] - e).abs() <= 1e-12, "W not orthogonal");
                }
            }
            for j in 0..k {
                for i in (0..kp).filter(|&i| i != j) {
                    let h = std::f64::consts::FRAC_1_SQRT_2;
                    let z = Mat::from_fn(kp, k, |r, col| {
                        if i < k {
                            h * (f64::from(u8::from(col == j)) * w[(r, i)]
                                - f64::from(u8::from(col == i)) * w[(r, j)])
                        } else {
                            f64::from(u8::from(col == j)) * w[(r, i)]
                        }
                    });
                    let mut hz = Mat::<f64>::zeros(kp, k);
                    super::super::penalty::penalty_hessian(
                        penalty,
                        &ev,
                        a.as_ref(),
                        z.as_ref(),
                        1.0,
                        &mut hz,
                    );
                    let zs = &z * &sym;
                    let q: f64 = (0..k)
                        .flat_map(|col| (0..kp).map(move |r| (r, col)))
                        .map(|(r, col)| z[(r, col)] * (hz[(r, col)] - zs[(r, col)]))
                        .sum();
                    assert!(
                        (q - c[(i, j)]).abs() <= 1e-12 * (1.0 + q.abs()),
                        "{penalty:?} ({i}, {j}): {q} vs {}",
                        c[(i, j)]
                    );
                }
            }
        }
    }

    /// The preconditioner rebuilt at a point is symmetric positive definite
    /// on the ambient space, in both forms (Woodbury, $L < n$, and explicit,
    /// forced and for $L \ge n$): its matrix, column by column from unit
    /// vectors, is symmetric and has a Cholesky factor.
    #[test]
    fn point_preconditioner_is_symmetric_positive_definite() {
        let mut rand = crate::test_rng::uniform(4242);
        let (kp, k, mu) = (8, 3, 0.9);
        let evals: Vec<Vec<f64>> = (0..2)
            .map(|_| {
                let mut v: Vec<f64> = (0..kp).map(|_| rand()).collect();
                v.sort_by(f64::total_cmp);
                v
            })
            .collect();
        let x: Vec<Mat<f64>> = (0..2).map(|_| stiefel(&mut rand, kp, k)).collect();
        let g: Vec<Mat<f64>> = (0..2)
            .map(|_| Mat::from_fn(kp, k, |_, _| rand() - 0.5))
            .collect();
        for (l, low_rank, woodbury) in [(5, true, true), (5, false, false), (19, true, false)] {
            let edges = vec![Edge {
                source: 0,
                target: 1,
                rows_source: Mat::from_fn(l, kp, |_, _| rand() - 0.5),
                rows_target: Mat::from_fn(l, kp, |_, _| rand() - 0.5),
                v2: None,
            }];
            for penalty in [Penalty::Ordered, Penalty::Off] {
                let p = build_at_point(&evals, penalty, &edges, &x, &g, k, mu, low_rank)
                    .expect("definite");
                assert_eq!(
                    matches!(p.kind, PreconditionerKind::LowRank { .. }),
                    woodbury
                );
                let n = 2 * kp * k;
                let mut m = Mat::<f64>::zeros(n, n);
                for c in 0..n {
                    let mut e = vec![0.0; n];
                    e[c] = 1.0;
                    p.apply(k, &mut [&mut e]);
                    for (r, v) in e.into_iter().enumerate() {
                        m[(r, c)] = v;
                    }
                }
                let scale = (0..n * n).fold(0.0_f64, |s, i| s.max(m[(i % n, i / n)].abs()));
                for c in 0..n {
                    for r in 0..c {
                        assert!(
                            (m[(r, c)] - m[(c, r)]).abs() <= 1e-12 * scale,
                            "not symmetric at ({r}, {c})"
                        );
                    }
                }
                let sym = Mat::from_fn(n, n, |r, c| 0.5 * (m[(r, c)] + m[(c, r)]));
                let eig = sym.self_adjoint_eigen(faer::Side::Lower).expect("eigen");
                let min = (0..n).map(|i| eig.S()[i]).fold(f64::INFINITY, f64::min);
                assert!(min > 1e-9 * scale, "smallest eigenvalue {min} of {scale}");
            }
        }
    }
}
