//! Functional maps from corresponding functions: eq. 18 (full $C$, with
//! the usual regularizers) and eq. 19 (diagonal $C$ in coupled bases).

use faer::linalg::solvers::{Llt, Solve};
use faer::{Mat, MatRef, Side};

use crate::error::AppsError;

/// Largest $k_1 k_2$ for which descriptor commutativity is solved (a dense
/// $k_1k_2\times k_1k_2$ system: $k = 50$ gives 2,500 unknowns).
pub const MAX_DENSE_UNKNOWNS: usize = 2500;

/// Weights of [`solve_fmap`]'s energy
///
/// $$E(C) = \frac{\lVert CA - B\rVert_F^2}{\lVert B\rVert_F^2}
/// + \alpha \sum_{ij} \frac{(\lambda_{1,j} - \lambda_{2,i})^2}{\lVert(\lambda_{1,j} - \lambda_{2,i})^2\rVert_F} C_{ij}^2
/// + \beta \frac{\sum_d \lVert C X_d - Y_d C\rVert_F^2}{\sum_d \lVert Y_d\rVert_F^2}$$
///
/// (descriptor preservation; commutativity with the Laplacians, which for
/// eigenbases is the diagonal weight shown; commutativity with the
/// descriptors' multiplication operators $X_d = \Phi_1^\top D_1
/// \operatorname{diag}(f_d)\Phi_1$, $Y_d = \Phi_2^\top D_2
/// \operatorname{diag}(g_d)\Phi_2$ — [`multiplication_operator`]). Each term is
/// normalized as in pyFM, so the weights are comparable across meshes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FmapParams {
    /// $\alpha$, Laplacian commutativity. Default $10^{-3}$ (pyFM's `w_lap`).
    pub laplacian_commutativity: f64,
    /// $\beta$, descriptor commutativity. Default $0$ (off: the problem then
    /// splits into $k_2$ independent $k_1\times k_1$ systems); pyFM's `w_dcomm`
    /// is 1. Needs the operators and $k_1k_2 \le$ [`MAX_DENSE_UNKNOWNS`].
    pub descriptor_commutativity: f64,
    /// `Some(γ)`: the Laplacian commutativity weights are the resolvent mask
    /// of Ren et al. (SGP 2019, pyFM's default with γ = 0.5),
    /// $(\Re_{1,j} - \Re_{2,i})^2 + (\Im_{1,j} - \Im_{2,i})^2$ with
    /// $\Re = \tilde\lambda^\gamma/(\tilde\lambda^{2\gamma} + 1)$,
    /// $\Im = 1/(\tilde\lambda^{2\gamma} + 1)$ and $\tilde\lambda$ both spectra
    /// divided by their common maximum: bounded in $k$, where
    /// $(\lambda_{1,j} - \lambda_{2,i})^2$ grows without bound and lets the
    /// highest frequencies dominate. `None` (default): the squared
    /// differences.
    pub resolvent_gamma: Option<f64>,
}

impl Default for FmapParams {
    fn default() -> Self {
        Self {
            laplacian_commutativity: 1e-3,
            descriptor_commutativity: 0.0,
            resolvent_gamma: None,
        }
    }
}

/// The Laplacian commutativity weights $M_{ij}$ ($k_2\times k_1$) of
/// [`FmapParams`].
fn commutativity_mask(evals_1: &[f64], evals_2: &[f64], gamma: Option<f64>) -> Mat<f64> {
    let (k1, k2) = (evals_1.len(), evals_2.len());
    match gamma {
        None => Mat::from_fn(k2, k1, |i, j| (evals_1[j] - evals_2[i]).powi(2)),
        Some(g) => {
            let scale = evals_1
                .iter()
                .chain(evals_2)
                .fold(0.0f64, |m, l| m.max(l.abs()))
                .max(f64::MIN_POSITIVE);
            let parts = |l: f64| {
                let lg = (l.abs() / scale).powf(g);
                (lg / (lg * lg + 1.0), 1.0 / (lg * lg + 1.0))
            };
            Mat::from_fn(k2, k1, |i, j| {
                let ((r1, m1), (r2, m2)) = (parts(evals_1[j]), parts(evals_2[i]));
                (r1 - r2).powi(2) + (m1 - m2).powi(2)
            })
        }
    }
}

/// $\Phi^\top D\operatorname{diag}(f)\Phi$ ($k\times k$) for a lumped mass
/// `mass` ($n$) and a function `f` ($n$) on the vertices.
///
/// # Panics
/// If the lengths disagree with `phi`'s rows.
pub fn multiplication_operator(phi: MatRef<'_, f64>, mass: &[f64], f: &[f64]) -> Mat<f64> {
    assert!(mass.len() == phi.nrows() && f.len() == phi.nrows());
    let weighted = Mat::from_fn(phi.nrows(), phi.ncols(), |i, j| {
        mass[i] * f[i] * phi[(i, j)]
    });
    phi.transpose() * weighted.as_ref()
}

fn frob2(m: MatRef<'_, f64>) -> f64 {
    let mut s = 0.0;
    for j in 0..m.ncols() {
        for i in 0..m.nrows() {
            s += m[(i, j)] * m[(i, j)];
        }
    }
    s
}

fn invalid(reason: String) -> AppsError {
    AppsError::InvalidParameter {
        name: "functional map",
        reason,
    }
}

/// Eq. 18: `fmap_12` $C$ ($k_2\times k_1$) minimizing [`FmapParams`]'s
/// energy, from the coefficients `a` ($k_1\times p$, $a = \Phi_1^\top D_1 f$)
/// and `b` ($k_2\times p$) of $p$ corresponding functions, the eigenvalues
/// `evals_1` ($k_1$), `evals_2` ($k_2$), and for descriptor commutativity the
/// operator pairs `ops` ($X_d$: $k_1\times k_1$, $Y_d$: $k_2\times k_2$).
///
/// Solved exactly through the normal equations (Cholesky): per row of $C$
/// when $\beta = 0$, as one dense system of $k_1k_2$ unknowns otherwise.
///
/// # Errors
/// [`AppsError::InvalidParameter`] for inconsistent sizes, negative
/// weights, too many unknowns for $\beta > 0$, or an under-determined
/// problem (fewer independent functions than $k_1$ and no regularization).
pub fn solve_fmap(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    evals_1: &[f64],
    evals_2: &[f64],
    ops: &[(Mat<f64>, Mat<f64>)],
    params: &FmapParams,
) -> Result<Mat<f64>, AppsError> {
    let (k1, k2, p) = (a.nrows(), b.nrows(), a.ncols());
    if b.ncols() != p || evals_1.len() != k1 || evals_2.len() != k2 || p == 0 {
        return Err(invalid(format!(
            "sizes: a {k1}×{p}, b {}×{}, {} and {} eigenvalues",
            b.nrows(),
            b.ncols(),
            evals_1.len(),
            evals_2.len()
        )));
    }
    let (alpha, beta) = (
        params.laplacian_commutativity,
        params.descriptor_commutativity,
    );
    if !(alpha >= 0.0 && beta >= 0.0 && alpha.is_finite() && beta.is_finite()) {
        return Err(invalid(format!(
            "weights must be finite and ≥ 0: {params:?}"
        )));
    }
    let sb = frob2(b).max(f64::MIN_POSITIVE);
    let mut w = commutativity_mask(evals_1, evals_2, params.resolvent_gamma);
    let wn = frob2(w.as_ref()).sqrt();
    if wn > 0.0 {
        w = Mat::from_fn(k2, k1, |i, j| alpha * w[(i, j)] / wn);
    }
    let aat: Mat<f64> = a * a.transpose();
    let bat: Mat<f64> = b * a.transpose(); // k2 × k1
    let underdetermined = || {
        invalid(format!(
            "{p} functions do not determine a {k2}×{k1} map; add functions or regularization"
        ))
    };
    if beta == 0.0 || ops.is_empty() {
        let mut c = Mat::zeros(k2, k1);
        for i in 0..k2 {
            let n = Mat::from_fn(k1, k1, |r, s| {
                aat[(r, s)] / sb + if r == s { w[(i, r)] } else { 0.0 }
            });
            let rhs = Mat::from_fn(k1, 1, |r, _| bat[(i, r)] / sb);
            let llt = Llt::new(n.as_ref(), Side::Lower).map_err(|_| underdetermined())?;
            let x = llt.solve(rhs.as_ref());
            for r in 0..k1 {
                c[(i, r)] = x[(r, 0)];
            }
        }
        return Ok(c);
    }
    let m = k1 * k2;
    if m > MAX_DENSE_UNKNOWNS {
        return Err(invalid(format!(
            "descriptor commutativity with k1·k2 = {m} unknowns (at most {MAX_DENSE_UNKNOWNS})"
        )));
    }
    for (d, (x, y)) in ops.iter().enumerate() {
        if x.nrows() != k1 || x.ncols() != k1 || y.nrows() != k2 || y.ncols() != k2 {
            return Err(invalid(format!("operator pair {d} has the wrong size")));
        }
    }
    let sy: f64 = ops
        .iter()
        .map(|(_, y)| frob2(y.as_ref()))
        .sum::<f64>()
        .max(f64::MIN_POSITIVE);
    // Unknown vec(C), index i + j·k2. (P ⊗ Q)[(i + j k2), (i' + j' k2)] = P[j, j'] Q[i, i'].
    let mut n = Mat::<f64>::zeros(m, m);
    for jp in 0..k1 {
        for j in 0..k1 {
            for i in 0..k2 {
                n[(i + j * k2, i + jp * k2)] += aat[(j, jp)] / sb;
            }
        }
    }
    for j in 0..k1 {
        for i in 0..k2 {
            n[(i + j * k2, i + j * k2)] += w[(i, j)];
        }
    }
    let bw = beta / sy;
    // Σ_d ‖C X_d − Y_d C‖² has the normal matrix
    // Σ_d (X_d X_dᵀ ⊗ I) + (I ⊗ Y_dᵀ Y_d) − (X_d ⊗ Y_d) − (X_dᵀ ⊗ Y_dᵀ), assembled from
    // three sums over the operators: Σ X Xᵀ, Σ Yᵀ Y and S = Σ vec(X) vec(Y)ᵀ
    // (one product of k1² × d by d × k2², not d products of k⁴ loops).
    let mut xxt = Mat::<f64>::zeros(k1, k1);
    let mut yty = Mat::<f64>::zeros(k2, k2);
    let xs = Mat::from_fn(k1 * k1, ops.len(), |r, d| ops[d].0[(r / k1, r % k1)]);
    let ys = Mat::from_fn(ops.len(), k2 * k2, |d, r| ops[d].1[(r / k2, r % k2)]);
    for (x, y) in ops {
        xxt += x * x.transpose();
        yty += y.transpose() * y;
    }
    // sum[(j k1 + jp), (i k2 + ip)] = Σ_d x_d[j, jp] y_d[i, ip]
    let sum: Mat<f64> = xs.as_ref() * ys.as_ref();
    for jp in 0..k1 {
        for ip in 0..k2 {
            let col = ip + jp * k2;
            for j in 0..k1 {
                for i in 0..k2 {
                    let mut v = -sum[(j * k1 + jp, i * k2 + ip)] - sum[(jp * k1 + j, ip * k2 + i)];
                    if i == ip {
                        v += xxt[(j, jp)];
                    }
                    if j == jp {
                        v += yty[(i, ip)];
                    }
                    n[(i + j * k2, col)] += bw * v;
                }
            }
        }
    }
    let rhs = Mat::from_fn(m, 1, |r, _| bat[(r % k2, r / k2)] / sb);
    let llt = Llt::new(n.as_ref(), Side::Lower).map_err(|_| underdetermined())?;
    let x = llt.solve(rhs.as_ref());
    Ok(Mat::from_fn(k2, k1, |i, j| x[(i + j * k2, 0)]))
}

/// Eq. 19: in coupled bases $C$ is nearly diagonal, so only
/// $c_{ii} = \sum_p a_{ip}b_{ip} / \sum_p a_{ip}^2$ are solved for
/// (closed-form least squares per entry). `a` and `b` are $k\times p$.
/// Returns the diagonal $k\times k$ `fmap_12`.
///
/// # Errors
/// [`AppsError::InvalidParameter`] when the sizes differ or a row of `a`
/// vanishes.
pub fn solve_diagonal_fmap(a: MatRef<'_, f64>, b: MatRef<'_, f64>) -> Result<Mat<f64>, AppsError> {
    if a.nrows() != b.nrows() || a.ncols() != b.ncols() {
        return Err(invalid(format!(
            "a is {}×{}, b {}×{}",
            a.nrows(),
            a.ncols(),
            b.nrows(),
            b.ncols()
        )));
    }
    let k = a.nrows();
    let mut c = Mat::zeros(k, k);
    for i in 0..k {
        let (mut ab, mut aa) = (0.0, 0.0);
        for q in 0..a.ncols() {
            ab += a[(i, q)] * b[(i, q)];
            aa += a[(i, q)] * a[(i, q)];
        }
        if aa.is_nan() || aa <= 0.0 {
            return Err(invalid(format!("row {i} of the coefficients vanishes")));
        }
        c[(i, i)] = ab / aa;
    }
    Ok(c)
}

/// [`multiplication_operator`] of every column of `f` ($n\times q$) at
/// once: one product of the $n\times k(k+1)/2$ matrix of weighted basis
/// products $m_i\phi_a(i)\phi_b(i)$ ($a \le b$) with $F$, instead of $q$
/// products of $n\times k$ matrices (each too thin to run at full speed).
///
/// # Panics
/// If the lengths disagree with `phi`'s rows.
pub fn multiplication_operators(
    phi: MatRef<'_, f64>,
    mass: &[f64],
    f: MatRef<'_, f64>,
) -> Vec<Mat<f64>> {
    let (n, k) = (phi.nrows(), phi.ncols());
    assert!(mass.len() == n && f.nrows() == n);
    let pairs: Vec<(usize, usize)> = (0..k).flat_map(|a| (a..k).map(move |b| (a, b))).collect();
    let q = Mat::from_fn(n, pairs.len(), |i, c| {
        let (a, b) = pairs[c];
        mass[i] * phi[(i, a)] * phi[(i, b)]
    });
    let prod: Mat<f64> = q.transpose() * f;
    (0..f.ncols())
        .map(|d| {
            let mut op = Mat::zeros(k, k);
            for (c, &(a, b)) in pairs.iter().enumerate() {
                op[(a, b)] = prod[(c, d)];
                op[(b, a)] = prod[(c, d)];
            }
            op
        })
        .collect()
}
