//! The coupled objective (eqs. 10/11, normalized) as a [`Cost`].

use faer::Mat;

use super::coupling_term::{coupling, coupling_hessian};
use super::input::{Coupling, ShapeSpectrum, validate};
use super::penalty::{
    Penalty, PenaltyHessianWork, PenaltyWork, penalty, penalty_hessian, penalty_hessian_cached,
};
use crate::Cost;
use crate::error::JointError;
use crate::manifold::{Stiefel, StiefelProduct};
use crate::scratch::Reuse;

/// How the eigenvalues enter the off-diagonality penalty.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum EigenvalueScaling {
    /// Divide the eigenvalues of shape $s$ by $\sigma_s = \max_i |\lambda_i|$
    /// (for an ascending non-negative spectrum, the largest eigenvalue used,
    /// $\lambda_{k'}$): $\tilde\Lambda_s = \bar\Lambda_s/\sigma_s$ has entries
    /// in $[0, 1]$, so the penalty is dimensionless, of order one, and
    /// invariant to the scale of the mesh ($\lambda \propto 1/\text{length}^2$).
    /// The penalty of shape $s$ is the raw one divided by $\sigma_s^2$.
    /// Default.
    #[default]
    Largest,
    /// $\sigma_s = 1$: the paper's raw eqs. 9/11.
    Raw,
}

/// How the eigenvector rows of a coupling are normalized.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum CouplingScaling {
    /// Each side's rows are divided by the root of their expected energy in
    /// $k$ coupled functions: the term of coupling $e = (s, t)$ is
    /// $$\mu\,\Big\lVert\Big(\frac{P\bar\Phi_s}{\sqrt{e_s}} A_s - \frac{Q\bar\Phi_t}{\sqrt{e_t}} A_t\Big)V\Big\rVert_F^2,
    /// \qquad e_s = \frac{k}{k'_s}\lVert P\bar\Phi_s\rVert_F^2\,\overline{v^2},\quad
    /// e_t = \frac{k}{k'_t}\lVert Q\bar\Phi_t\rVert_F^2\,\overline{v^2},$$
    /// $\overline{v^2}$ the mean of the squared weights. All $k'$ columns
    /// enter, so $e_s$ does not change when the eigenvectors are rotated
    /// inside an eigenspace (or sign-flipped): an exactly coupled solution
    /// stays exact under the scaling.
    ///
    /// The term is then a *relative* squared residual: $0$ for perfectly
    /// coupled bases, about $2$ for uncorrelated ones, independent of the
    /// number $l$ of correspondences (energies grow like $l$), of each
    /// mesh's scale and resolution ($D$-orthonormal eigenvectors scale like
    /// $1/\sqrt{\text{area}}$, so shapes of different areas are compared
    /// fairly) and of the scale of $V$. For shapes of equal area it is the
    /// paper's term with $\mu_{\text{paper}} = \mu/e$. Together with
    /// [`EigenvalueScaling::Largest`] the default $\mu = 1$ weighs coupling
    /// and diagonality comparably on any mesh. Default.
    #[default]
    Energy,
    /// No scaling: $\mu$ is the paper's raw weight,
    /// $\mu\lVert(P\bar\Phi_s A_s - Q\bar\Phi_t A_t)V\rVert_F^2$.
    Raw,
}

/// The weighted terms of the objective at a point.
#[derive(Clone, Debug, PartialEq)]
pub struct ObjectiveTerms {
    /// Per shape, the (scaled) off-diagonality penalty.
    pub penalties: Vec<f64>,
    /// Per coupling, the (scaled) coupling term including $\mu$.
    pub couplings: Vec<f64>,
}

impl ObjectiveTerms {
    /// The objective, the sum of all terms.
    pub fn total(&self) -> f64 {
        self.penalties.iter().sum::<f64>() + self.couplings.iter().sum::<f64>()
    }
}

#[derive(Clone, Debug)]
struct Edge {
    source: usize,
    target: usize,
    rows_source: Mat<f64>,
    rows_target: Mat<f64>,
    v2: Option<Vec<f64>>,
}

/// Operands of an [`Edge`]'s Hessian products laid out for faer's
/// non-transposed kernel: at the bench sizes a product with a transposed
/// $40\times 40$ operand costs 1.9 µs against 1.2 µs, and one
/// $l\times 2k'$ product 1.8 µs against 2.4 µs for two $l\times k'$ ones.
#[derive(Clone, Debug)]
struct EdgeProducts {
    /// $J_e = [\,R_s \; -R_t\,]$, $l \times (k'_s + k'_t)$ (scaled rows).
    stacked: Mat<f64>,
    /// $R_s^\top$ and $R_t^\top$.
    transposed: [Mat<f64>; 2],
}

impl EdgeProducts {
    fn new(e: &Edge) -> Self {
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
    k: usize,
    penalty: Penalty,
    evals: Vec<Vec<f64>>,
    lambda_scales: Vec<f64>,
    row_scales: Vec<[f64; 2]>,
    mu: f64,
    edges: Vec<Edge>,
    /// Per edge, [`EdgeProducts`].
    edge_products: Vec<EdgeProducts>,
    manifold: StiefelProduct,
    preconditioner: Option<Preconditioner>,
    /// Work buffers of the objective and its gradient.
    work: Reuse<CostWork>,
}

/// Work buffers of [`CoupledProblem`]'s objective: one [`PenaltyWork`] per
/// shape and one $l_e\times k$ residual per coupling.
#[derive(Debug)]
struct CostWork {
    penalties: Vec<PenaltyWork>,
    residuals: Vec<Mat<f64>>,
    /// Per coupling $e = (s, t)$, the direction's $[Z_s; Z_t]$ ($(k'_s + k'_t)\times k$).
    stacked: Vec<Mat<f64>>,
    /// The point of the cached Hessian data (flat; empty when none).
    hessian_point: Vec<f64>,
    /// Per shape, the penalty's products of the point [`CostWork::hessian_point`].
    hessians: Vec<PenaltyHessianWork>,
}

/// Per column $j$ of the stacked variable $[A_1; \dots; A_N]$, the inverse
/// of $K_j = 2\mu\sum_e v_{e,j}^2 J_e^\top J_e + \operatorname{diag}(c_{\cdot j}) + \delta I$.
#[derive(Clone, Debug)]
struct Preconditioner {
    offsets: Vec<usize>,
    kind: PreconditionerKind,
    /// The work buffers of [`PreconditionerKind::LowRank`].
    scratch: Reuse<LowRankScratch>,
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
        /// $J$, $L \times n$, and $J^\top$ (faer's non-transposed product
        /// is the faster one: 2.2 against 2.4 µs for $80\times 40\times 20$).
        rows: Mat<f64>,
        rows_t: Mat<f64>,
        /// $E_j^{-1}$, $n \times k$.
        inv_diag: Mat<f64>,
        /// $C_j$ per column, column-major, one after another ($kL^2$
        /// entries), cache-line aligned (each core is read whole per application).
        cores: crate::vector::Aligned,
    },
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
            let sigma = match eigenvalue_scaling {
                EigenvalueScaling::Raw => 1.0,
                EigenvalueScaling::Largest => {
                    let m = s.evals.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
                    if m == 0.0 {
                        return Err(JointError::ZeroSpectrum { shape });
                    }
                    m
                }
            };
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
            let mut scales = [1.0; 2];
            if coupling_scaling == CouplingScaling::Energy {
                let mean_v2 = v2
                    .as_ref()
                    .map_or(1.0, |v| v.iter().sum::<f64>() / k as f64);
                let norms =
                    crate::linalg::norm2_pair(c.rows_source.as_ref(), c.rows_target.as_ref());
                for ((scale, rows), norm) in scales
                    .iter_mut()
                    .zip([&c.rows_source, &c.rows_target])
                    .zip([norms.0, norms.1])
                {
                    let energy = norm * k as f64 / rows.ncols() as f64 * mean_v2;
                    if !(energy > 0.0 && energy.is_finite()) {
                        return Err(JointError::ZeroCouplingEnergy { coupling: index });
                    }
                    *scale = 1.0 / energy.sqrt();
                }
            }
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

    /// The individual weighted terms at `x` (one $k'_s\times k$ matrix per shape).
    ///
    /// # Panics
    ///
    /// If `x` does not match [`CoupledProblem::manifold`].
    pub fn terms(&self, x: &[Mat<f64>]) -> ObjectiveTerms {
        assert_eq!(x.len(), self.evals.len());
        self.work.with(
            || self.new_work(),
            |w| {
                let penalties = self
                    .evals
                    .iter()
                    .zip(x)
                    .zip(&mut w.penalties)
                    .map(|((ev, a), pw)| penalty(self.penalty, ev, a.as_ref(), 1.0, None, pw))
                    .collect();
                let couplings = self
                    .edges
                    .iter()
                    .zip(&mut w.residuals)
                    .map(|(e, res)| {
                        self.mu
                            * coupling(
                                e.rows_source.as_ref(),
                                x[e.source].as_ref(),
                                e.rows_target.as_ref(),
                                x[e.target].as_ref(),
                                e.v2.as_deref(),
                                0.0,
                                None,
                                res,
                            )
                    })
                    .collect();
                ObjectiveTerms {
                    penalties,
                    couplings,
                }
            },
        )
    }

    /// Fresh [`CostWork`] for this problem's shapes.
    fn new_work(&self) -> CostWork {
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

impl Cost for CoupledProblem {
    fn value(&self, x: &[Mat<f64>]) -> f64 {
        self.terms(x).total()
    }

    fn value_and_gradient(&self, x: &[Mat<f64>], grad: &mut [Mat<f64>]) -> f64 {
        assert_eq!(x.len(), self.evals.len());
        assert_eq!(grad.len(), self.evals.len());
        self.work.with(
            || self.new_work(),
            |w| {
                let mut value = 0.0;
                for (((ev, a), g), pw) in self
                    .evals
                    .iter()
                    .zip(x)
                    .zip(grad.iter_mut())
                    .zip(&mut w.penalties)
                {
                    g.as_mut().fill(0.0);
                    value += penalty(self.penalty, ev, a.as_ref(), 1.0, Some(g), pw);
                }
                for (e, res) in self.edges.iter().zip(&mut w.residuals) {
                    // Two distinct indices (validated), so split the slice.
                    let (gs, gt) = two_mut(grad, e.source, e.target);
                    value += self.mu
                        * coupling(
                            e.rows_source.as_ref(),
                            x[e.source].as_ref(),
                            e.rows_target.as_ref(),
                            x[e.target].as_ref(),
                            e.v2.as_deref(),
                            self.mu,
                            Some((gs, gt)),
                            res,
                        );
                }
                value
            },
        )
    }

    fn hessian_vector(&self, x: &[Mat<f64>], xi: &[Mat<f64>], out: &mut [Mat<f64>]) -> bool {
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

    /// The flat product caches $\Lambda_s A_s$ and the penalty residuals
    /// $R_s$ of the point (recomputed only when `x` differs from the last
    /// point, compared entry by entry), so a product costs three
    /// $k'\times k\times k$ products per shape and two $l\times k'\times k$
    /// per side of each coupling, with no allocation.
    fn hessian_vector_flat(&self, x: &[Mat<f64>], xi: &[f64], out: &mut [f64]) -> bool {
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

    fn precondition_flat(&self, _x: &[Mat<f64>], vectors: &mut [&mut [f64]]) -> bool {
        let Some(p) = &self.preconditioner else {
            return false;
        };
        p.apply(self.k, vectors);
        true
    }

    fn precondition(&self, _x: &[Mat<f64>], xi: &mut [Mat<f64>]) -> bool {
        let Some(p) = &self.preconditioner else {
            return false;
        };
        let n = p.offsets[p.offsets.len() - 1];
        let mut flat = vec![0.0; n * self.k];
        for (s, m) in xi.iter().enumerate() {
            let base = p.offsets[s] * self.k;
            let rows = m.nrows();
            for j in 0..self.k {
                flat[base + j * rows..base + (j + 1) * rows].copy_from_slice(m.col_as_slice(j));
            }
        }
        p.apply(self.k, &mut [&mut flat]);
        for (s, m) in xi.iter_mut().enumerate() {
            let base = p.offsets[s] * self.k;
            let rows = m.nrows();
            for j in 0..self.k {
                m.col_as_slice_mut(j)
                    .copy_from_slice(&flat[base + j * rows..base + (j + 1) * rows]);
            }
        }
        true
    }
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

    /// Applies $K_j^{-1}$ to column $j$ of every factor of every flat vector.
    fn apply(&self, k: usize, vectors: &mut [&mut [f64]]) {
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
                            crate::vector::mul_into(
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
                    crate::vector::matmat_add(core, z, t, r);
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
                            crate::vector::sub_mul_into(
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

/// The preconditioner of [`CoupledProblem`]: per column
/// $j$, the exact Euclidean Hessian of the coupling terms (which act on
/// column $j$ of every $A_s$ through $2\mu v_j^2 J_e^\top J_e$, $J_e =
/// [\,\alpha P\bar\Phi_s \; -\beta Q\bar\Phi_t\,]$ placed in the stacked
/// rows of $s$ and $t$) plus the penalty's curvature at the eigenbasis,
/// $c_{ij} = 2(\tilde\lambda_i - \tilde\lambda_j)^2$ for row $i$ of shape
/// $s$ (the curvature of a rotation of $\phi_j$ towards $\phi_i$), plus
/// $\delta = 10^{-3}\operatorname{tr}(K_j)/n$ to keep it definite. `None`
/// when a factorization fails (the optimizer then runs unpreconditioned).
/// With `low_rank`, the Woodbury form when it applies.
fn build_preconditioner(
    evals: &[Vec<f64>],
    edges: &[Edge],
    k: usize,
    mu: f64,
    low_rank: bool,
) -> Option<Preconditioner> {
    let mut offsets = Vec::with_capacity(evals.len() + 1);
    let mut n = 0;
    for e in evals {
        offsets.push(n);
        n += e.len();
    }
    offsets.push(n);
    if low_rank && let Some(p) = build_low_rank(evals, edges, &offsets, k, mu) {
        return Some(p);
    }
    // Gram blocks per edge: RᵀR of both sides and the cross term.
    let grams: Vec<[Mat<f64>; 3]> = edges
        .iter()
        .map(|e| {
            [
                crate::linalg::tmul(e.rows_source.as_ref(), e.rows_source.as_ref()),
                crate::linalg::tmul(e.rows_target.as_ref(), e.rows_target.as_ref()),
                crate::linalg::tmul(e.rows_source.as_ref(), e.rows_target.as_ref()),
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
        for (s, ev) in evals.iter().enumerate() {
            for (i, li) in ev.iter().enumerate() {
                let d = li - ev[j];
                kj[(offsets[s] + i, offsets[s] + i)] += 2.0 * d * d;
            }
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
        offsets,
        kind: PreconditionerKind::Dense(factors),
        scratch: Reuse::new(),
    })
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
/// [`crate::spd::woodbury_cores`] then replaces by the cores in place (all
/// $k$ at once, one per SIMD lane). Beyond the cores themselves this needs
/// no buffer of more than one chunk.
fn build_low_rank(
    evals: &[Vec<f64>],
    edges: &[Edge],
    offsets: &[usize],
    k: usize,
    mu: f64,
) -> Option<Preconditioner> {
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
            let (s, t) = crate::linalg::norm2_pair(e.rows_source.as_ref(), e.rows_target.as_ref());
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
        for (s, ev) in evals.iter().enumerate() {
            for (d, li) in diag[offsets[s]..offsets[s + 1]].iter_mut().zip(ev) {
                let x = li - ev[j];
                *d = 2.0 * x * x;
                trace += *d;
            }
        }
        let delta = 1e-3 * trace / n as f64 + f64::MIN_POSITIVE;
        for d in diag.iter_mut() {
            *d = 1.0 / (*d + delta);
        }
        if !crate::vector::all_finite(diag) {
            return None;
        }
        for (a, &e) in edge_of_row.iter().enumerate() {
            row_scales[j + a * k] = w[e].max(0.0).sqrt();
        }
    }
    // The packed H_j into the first k L(L+1)/2 entries of the cores' buffer.
    // The chunk buffers live to the end of the function: dropping them
    // before the sweeps made the whole `new` slower on the bench problem
    // (153 against 137 µs; the sweeps' batch buffer then reuses their
    // memory, but the cause was not pinned down).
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
        crate::spd::pair_products(&jt, b0, b1, products);
        let block = &mut block[..k * m];
        faer::linalg::matmul::matmul(
            faer::MatMut::from_column_major_slice_mut(block, k, m),
            faer::Accum::Replace,
            inv_diag.as_ref().transpose(),
            faer::MatRef::from_column_major_slice(products, n, m),
            1.0,
            faer::Par::Seq,
        );
        crate::spd::transpose_into(block, k, m, &mut cores[p0..], pairs);
        b0 = b1;
        p0 += m;
    }
    // C_j = S_j (I + S_j H_j S_j)⁻¹ S_j, all k at once.
    if !crate::spd::woodbury_cores(&mut cores, &row_scales, l, k) {
        return None;
    }
    Some(Preconditioner {
        offsets: offsets.to_vec(),
        kind: PreconditionerKind::LowRank {
            rows_t: jt,
            rows,
            inv_diag,
            // A fresh copy, not the work buffer itself: measured 1–2 % faster
            // per application (placement against the other hot data).
            cores: crate::vector::Aligned::from_slice(&cores),
        },
        scratch: Reuse::new(),
    })
}

/// Column `j` of a column-major view over a flat slice.
fn col_slice(m: faer::MatRef<'_, f64>, j: usize) -> &[f64] {
    m.col(j)
        .try_as_col_major()
        .map_or(&[][..], |c| c.as_slice())
}

/// Pairs of rows of $J$ per chunk of the product forming the $H_j$ of
/// [`build_low_rank`]: large enough for an efficient product, small enough
/// for the chunk of $G$ to stay in cache and the transient memory to stay
/// well below that of the cores.
const PAIR_CHUNK: usize = 128;

/// Mutable references to two distinct elements.
fn two_mut<T>(v: &mut [T], i: usize, j: usize) -> (&mut T, &mut T) {
    assert_ne!(i, j);
    if i < j {
        let (a, b) = v.split_at_mut(j);
        (&mut a[i], &mut b[0])
    } else {
        let (a, b) = v.split_at_mut(i);
        (&mut b[0], &mut a[j])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The cores of the Woodbury form (one product for all $H_j$, batched
    /// sweeps) agree with the per-column route they replaced, $C_j = S_j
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
}
