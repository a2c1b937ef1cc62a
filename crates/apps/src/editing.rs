//! Simultaneous spectral editing (Rong et al. 2008; the paper's eqs. 20–21,
//! Fig. 8): a displacement field found on one shape in its coupled basis,
//! applied through the same coefficients to the coupled shape.

use faer::linalg::solvers::{PartialPivLu, Solve};
use faer::{Mat, MatRef};

use crate::error::AppsError;

/// Weights of the elastic energy of [`spectral_edit`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EditParams {
    /// $k_b$, bending ($\int\lvert\Delta d\rvert^2$). Default 1.
    pub bending: f64,
    /// $k_c$, stretching ($\int\lvert\nabla d\rvert^2$). Default 1.
    pub stretching: f64,
}

impl Default for EditParams {
    fn default() -> Self {
        Self {
            bending: 1.0,
            stretching: 1.0,
        }
    }
}

/// The spectral coefficients $\alpha$ ($k\times 3$) of the smoothest
/// displacement $d = \hat\Phi\alpha$ meeting the anchors:
///
/// $$\min_\alpha\ \alpha^\top\big(k_b A^\top\tilde\Lambda^2A + k_c A^\top\tilde\Lambda A\big)\alpha
/// \quad\text{s.t.}\quad (\hat\Phi\alpha)_{a_r} = d'_r,$$
///
/// the KKT system of eq. 21. With $\hat\Phi = \bar\Phi A$ and
/// $W\bar\Phi = D\bar\Phi\bar\Lambda$, $\hat\Phi^\top W\hat\Phi = A^\top\bar\Lambda A$
/// and $\hat\Phi^\top W D^{-1} W\hat\Phi = A^\top\bar\Lambda^2 A$ (the
/// bending energy with $L = D^{-1}W$), so no mesh operator is needed;
/// $\tilde\Lambda = \bar\Lambda/\lambda_{\max}$ makes the weights
/// scale-free. `phi` is $n\times k$, `coeffs` $A$ ($k'\times k$), `evals`
/// $\bar\Lambda$ ($k'$), `anchors` vertex indices with `displacements` (one
/// 3-vector each). Needs at most $k$ anchors whose basis rows are
/// independent; then the anchors are met exactly.
///
/// # Errors
/// [`AppsError::InvalidParameter`] for inconsistent sizes, more anchors
/// than basis functions or a singular system; [`AppsError::VertexOutOfRange`]
/// for an anchor past the end.
pub fn spectral_edit(
    phi: MatRef<'_, f64>,
    coeffs: MatRef<'_, f64>,
    evals: &[f64],
    anchors: &[usize],
    displacements: &[[f64; 3]],
    params: &EditParams,
) -> Result<Mat<f64>, AppsError> {
    let (n, k) = (phi.nrows(), phi.ncols());
    let r = anchors.len();
    let bad = |reason: String| AppsError::InvalidParameter {
        name: "spectral edit",
        reason,
    };
    if coeffs.ncols() != k || coeffs.nrows() != evals.len() || displacements.len() != r {
        return Err(bad(format!(
            "basis {n}×{k}, coefficients {}×{}, {} eigenvalues, {r} anchors, {} displacements",
            coeffs.nrows(),
            coeffs.ncols(),
            evals.len(),
            displacements.len()
        )));
    }
    if r == 0 || r > k {
        return Err(bad(format!("{r} anchors for {k} basis functions (1 to k)")));
    }
    if let Some((i, &v)) = anchors.iter().enumerate().find(|(_, v)| **v >= n) {
        return Err(AppsError::VertexOutOfRange {
            coupling: 0,
            pair: i,
            shape: 0,
            vertex: v,
            n_vertices: n,
        });
    }
    let max = evals
        .iter()
        .copied()
        .fold(0.0, f64::max)
        .max(f64::MIN_POSITIVE);
    let w: Vec<f64> = evals
        .iter()
        .map(|l| {
            let t = l / max;
            params.bending * t * t + params.stretching * t
        })
        .collect();
    let wa = Mat::from_fn(coeffs.nrows(), k, |i, j| w[i] * coeffs[(i, j)]);
    let s: Mat<f64> = coeffs.transpose() * wa.as_ref();
    let m = k + r;
    let kkt = Mat::from_fn(m, m, |i, j| match (i < k, j < k) {
        (true, true) => s[(i, j)],
        (true, false) => phi[(anchors[j - k], i)],
        (false, true) => phi[(anchors[i - k], j)],
        (false, false) => 0.0,
    });
    let rhs = Mat::from_fn(
        m,
        3,
        |i, c| if i < k { 0.0 } else { displacements[i - k][c] },
    );
    let x = PartialPivLu::new(kkt.as_ref()).solve(rhs.as_ref());
    let alpha = x.subrows(0, k).to_owned();
    // Check the anchors: a singular system shows up as a residual or NaN.
    let d: Mat<f64> = phi * alpha.as_ref();
    let scale = displacements
        .iter()
        .flat_map(|d| d.iter())
        .fold(0.0f64, |a, b| a.max(b.abs()))
        .max(f64::MIN_POSITIVE);
    for (i, &a) in anchors.iter().enumerate() {
        for c in 0..3 {
            let e = (d[(a, c)] - displacements[i][c]).abs();
            if e.is_nan() || e > 1e-6 * scale {
                return Err(bad(format!(
                    "the anchors are not independent in the basis (anchor {i}, vertex {a}: residual {e:.2e})"
                )));
            }
        }
    }
    Ok(alpha)
}

/// Positions moved by the displacement $\hat\Phi\alpha$.
///
/// # Panics
/// If the sizes disagree.
pub fn displaced(x: &[[f64; 3]], phi: MatRef<'_, f64>, alpha: MatRef<'_, f64>) -> Vec<[f64; 3]> {
    let d: Mat<f64> = phi * alpha;
    x.iter()
        .enumerate()
        .map(|(v, p)| [p[0] + d[(v, 0)], p[1] + d[(v, 1)], p[2] + d[(v, 2)]])
        .collect()
}
