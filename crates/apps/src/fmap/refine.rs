//! Refinements of a functional map and its point-to-point map: the ICP-like
//! alternation of Ovsjanikov et al. 2012 and ZoomOut (Melzi et al. 2019).

use cqhb_laplacian::Mass;
use faer::{Mat, MatRef};

use super::{fmap_from_p2p, p2p_from_fmap};
use crate::error::AppsError;
use crate::sample::random_subset;

/// Parameters of [`icp_refine`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct IcpParams {
    /// Alternations at most. Default 10 (Ovsjanikov et al.'s).
    pub max_iterations: usize,
}

impl Default for IcpParams {
    fn default() -> Self {
        Self { max_iterations: 10 }
    }
}

/// Ovsjanikov et al. 2012 §6.1: alternate `p2p_21` = nearest neighbours of
/// $\Phi_2$ among the rows of $\Phi_1C^\top$, and $C$ = the orthogonal
/// matrix nearest $\Phi_2^\top D_2\Pi_{21}\Phi_1$ ($UV^\top$ of its SVD:
/// near-isometries have orthogonal maps between orthonormal bases), until
/// the point map stops changing. `fmap_12` is $k\times k$, `phi_1`
/// $n_1\times k$, `phi_2` $n_2\times k$. Returns the refined map, the
/// point map and the alternations done.
///
/// # Errors
/// [`AppsError::InvalidParameter`] for a non-square map or mismatched sizes.
pub fn icp_refine(
    fmap_12: MatRef<'_, f64>,
    phi_1: MatRef<'_, f64>,
    phi_2: MatRef<'_, f64>,
    mass_2: &Mass,
    params: &IcpParams,
) -> Result<(Mat<f64>, Vec<usize>, usize), AppsError> {
    check(fmap_12, phi_1, phi_2)?;
    let mut c = fmap_12.to_owned();
    let mut p2p = p2p_from_fmap(c.as_ref(), phi_1, phi_2);
    let mut iterations = 0;
    while iterations < params.max_iterations {
        let raw = fmap_from_p2p(phi_1, phi_2, mass_2, &p2p)?;
        let svd = raw.thin_svd().map_err(|_| AppsError::InvalidParameter {
            name: "functional map",
            reason: "SVD did not converge in the ICP refinement".into(),
        })?;
        c = svd.U() * svd.V().transpose();
        iterations += 1;
        let next = p2p_from_fmap(c.as_ref(), phi_1, phi_2);
        let unchanged = next == p2p;
        p2p = next;
        if unchanged {
            break;
        }
    }
    Ok((c, p2p, iterations))
}

/// Parameters of [`zoomout`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ZoomOutParams {
    /// Size of the final map. Default 100 (bounded by the bases' columns).
    pub k_final: usize,
    /// Growth of the map per iteration. Default 1 (Melzi et al.'s).
    pub step: usize,
    /// Iterate on this many vertices per shape (a seeded random subset), as
    /// Melzi et al. suggest for speed: the intermediate maps are least-squares
    /// fits $\Phi_2(S)^{+}\,\Phi_1(\text{p2p}(S))$ (rows at the samples $S$), the final
    /// point map is computed for every vertex. `None`: all vertices (the
    /// exact method, $D_2$-weighted). Default `Some(1500)`: on 5,000-vertex
    /// TOSCA pairs it makes the refinement about ten times faster at the
    /// same geodesic error (`docs/PERFORMANCE.md`).
    pub samples: Option<usize>,
}

impl Default for ZoomOutParams {
    fn default() -> Self {
        Self {
            k_final: 100,
            step: 1,
            samples: Some(1500),
        }
    }
}

/// The rows `idx` of `m`, in that order.
pub(super) fn rows(m: MatRef<'_, f64>, idx: &[usize]) -> Mat<f64> {
    Mat::from_fn(idx.len(), m.ncols(), |i, j| m[(idx[i], j)])
}

/// $\arg\min_C\lVert A C - B\rVert_F$ by the normal equations (`a` has
/// many more rows than columns and full column rank on a vertex sample);
/// `name` names the parameter to blame when it has not.
pub(super) fn least_squares(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    name: &'static str,
) -> Result<Mat<f64>, AppsError> {
    use faer::linalg::solvers::{Llt, Solve};
    let ata: Mat<f64> = a.transpose() * a;
    let atb: Mat<f64> = a.transpose() * b;
    let llt =
        Llt::new(ata.as_ref(), faer::Side::Lower).map_err(|_| AppsError::InvalidParameter {
            name,
            reason: format!(
                "{} samples do not determine a {}-column map",
                a.nrows(),
                a.ncols()
            ),
        })?;
    Ok(llt.solve(atb.as_ref()))
}

/// ZoomOut (Melzi, Ren, Rodolà, Sharma, Wonka, Ovsjanikov, SIGGRAPH Asia
/// 2019): from a $k_0\times k_0$ `fmap_12`, alternate the point map from the
/// current $k\times k$ map and the $(k + s)\times(k + s)$ map of that point
/// map, up to $k_{final}$ (at most the columns of the bases, which must be
/// eigenbases ordered by frequency). Returns the final map and `p2p_21`
/// recovered from it.
///
/// # Errors
/// [`AppsError::InvalidParameter`] for a non-square start, mismatched sizes
/// or a zero step.
pub fn zoomout(
    fmap_12: MatRef<'_, f64>,
    phi_1: MatRef<'_, f64>,
    phi_2: MatRef<'_, f64>,
    mass_2: &Mass,
    params: &ZoomOutParams,
) -> Result<(Mat<f64>, Vec<usize>), AppsError> {
    let k0 = fmap_12.nrows();
    if fmap_12.ncols() != k0 || k0 > phi_1.ncols() || k0 > phi_2.ncols() || params.step == 0 {
        return Err(AppsError::InvalidParameter {
            name: "zoomout",
            reason: format!(
                "start map {}×{}, bases with {} and {} columns, step {}",
                fmap_12.nrows(),
                fmap_12.ncols(),
                phi_1.ncols(),
                phi_2.ncols(),
                params.step
            ),
        });
    }
    let k_final = params.k_final.min(phi_1.ncols()).min(phi_2.ncols()).max(k0);
    let mut c = fmap_12.to_owned();
    let mut k = k0;
    if let Some(count) = params.samples {
        let s1 = random_subset(phi_1.nrows(), count, 1);
        let s2 = random_subset(phi_2.nrows(), count, 2);
        let (p1, p2) = (rows(phi_1, &s1), rows(phi_2, &s2));
        while k < k_final {
            let near = p2p_from_fmap(c.as_ref(), p1.subcols(0, k), p2.subcols(0, k));
            k = (k + params.step).min(k_final);
            let target = Mat::from_fn(s2.len(), k, |i, j| p1[(near[i], j)]);
            c = least_squares(p2.subcols(0, k), target.as_ref(), "zoomout.samples")?;
        }
        let p2p = p2p_from_fmap(c.as_ref(), phi_1.subcols(0, k), phi_2.subcols(0, k));
        return Ok((c, p2p));
    }
    while k < k_final {
        let p2p = p2p_from_fmap(c.as_ref(), phi_1.subcols(0, k), phi_2.subcols(0, k));
        k = (k + params.step).min(k_final);
        c = fmap_from_p2p(phi_1.subcols(0, k), phi_2.subcols(0, k), mass_2, &p2p)?;
    }
    let p2p = p2p_from_fmap(c.as_ref(), phi_1.subcols(0, k), phi_2.subcols(0, k));
    Ok((c, p2p))
}

fn check(
    c: MatRef<'_, f64>,
    phi_1: MatRef<'_, f64>,
    phi_2: MatRef<'_, f64>,
) -> Result<(), AppsError> {
    if c.nrows() != c.ncols() || c.ncols() != phi_1.ncols() || c.nrows() != phi_2.ncols() {
        return Err(AppsError::InvalidParameter {
            name: "functional map",
            reason: format!(
                "map {}×{} with bases of {} and {} columns (square and equal needed)",
                c.nrows(),
                c.ncols(),
                phi_1.ncols(),
                phi_2.ncols()
            ),
        });
    }
    Ok(())
}
