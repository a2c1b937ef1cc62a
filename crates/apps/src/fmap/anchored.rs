//! ZoomOut anchored at landmarks: the point maps of every iteration are
//! nearest neighbours in the spectral embedding *extended by landmark
//! features* (functions that correspond by construction, such as geodesic
//! distances to corresponding landmarks), and the landmarks themselves are
//! hard constraints of every point map.

use faer::{Mat, MatRef};

use super::refine::{least_squares, rows};
use super::{FixedBlock, nearest_neighbors, nearest_neighbors_with};
use crate::error::AppsError;
use crate::sample::random_subset;

/// Parameters of [`anchored_zoomout`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AnchoredParams {
    /// Size of the final map.
    pub k_final: usize,
    /// Growth per iteration.
    pub step: usize,
    /// Vertices of shape 2 the iterations fit on (seeded); their matches are
    /// searched among *all* vertices of shape 1 (a subsample there would
    /// quantize every target to the subsample's spacing), and the final map
    /// is computed for every vertex.
    pub samples: usize,
    /// Weight of the feature block relative to the spectral block.
    pub feature_weight: f64,
    /// Weight of all landmark rows together in each least-squares fit,
    /// relative to all sampled rows: each landmark row weighs
    /// `landmark_share · samples / landmarks`. The landmarks are known
    /// correspondences and the samples' matches estimates, so at 1 the few
    /// exact rows count as much as the many estimated ones; at the
    /// weight of one sample each (≈ 0.007 for 10 landmarks and 1,500
    /// samples) they hardly steer the map.
    pub landmark_share: f64,
    /// Weight of descriptor preservation $\lVert C A_k - B_k\rVert^2$ in each
    /// fit, relative to the point term (traces of their normal matrices):
    /// 0 fits the point map alone (ZoomOut's).
    pub descriptor_share: f64,
}

impl Default for AnchoredParams {
    fn default() -> Self {
        Self {
            k_final: 60,
            step: 1,
            samples: 1500,
            feature_weight: 1.0,
            landmark_share: 1.0,
            descriptor_share: 0.0,
        }
    }
}

/// `[Φ Cᵀ | w F]` or `[Φ | w F]`.
fn embed(phi: MatRef<'_, f64>, c: Option<MatRef<'_, f64>>, f: MatRef<'_, f64>, w: f64) -> Mat<f64> {
    let spectral: Mat<f64> = match c {
        Some(c) => phi * c.transpose(),
        None => phi.to_owned(),
    };
    let d = spectral.ncols();
    Mat::from_fn(phi.nrows(), d + f.ncols(), |i, j| {
        if j < d {
            spectral[(i, j)]
        } else {
            w * f[(i, j - d)]
        }
    })
}

/// From a $k_0\times k_0$ `fmap_12`, ZoomOut to `k_final` where each point
/// map is the nearest neighbour of $[\Phi_2 \mid wF_2]$ among
/// $[\Phi_1C^\top \mid wF_1]$, and the landmark vertices of shape 2 map to
/// their landmarks. `phi_*` are orthonormal eigenbases (columns by
/// frequency), `features` = $[F_1, F_2]$ corresponding feature functions
/// ($n_i\times q$), `descriptors` = $(A, B)$ the coefficients in `phi_1`,
/// `phi_2` of corresponding descriptors ($\ge k_{\text{final}}$ rows, $p$
/// columns) for [`AnchoredParams::descriptor_share`]. Returns the final map
/// ($\Phi_2 C \approx \Pi_{21}\Phi_1$ on the samples) and `p2p_21`.
///
/// # Errors
/// [`AppsError::InvalidParameter`] on inconsistent sizes, or when the
/// samples do not determine a map.
pub fn anchored_zoomout(
    fmap_12: MatRef<'_, f64>,
    phi_1: MatRef<'_, f64>,
    phi_2: MatRef<'_, f64>,
    features: [MatRef<'_, f64>; 2],
    landmarks: &[[u32; 2]],
    descriptors: Option<(MatRef<'_, f64>, MatRef<'_, f64>)>,
    params: &AnchoredParams,
) -> Result<(Mat<f64>, Vec<usize>), AppsError> {
    let [f_1, f_2] = features;
    let k0 = fmap_12.nrows();
    let k_final = params.k_final.min(phi_1.ncols()).min(phi_2.ncols()).max(k0);
    let descriptors_fit = descriptors.is_none_or(|(a, b)| {
        a.nrows() >= k_final && b.nrows() >= k_final && a.ncols() == b.ncols()
    });
    if fmap_12.ncols() != k0
        || k0 > phi_1.ncols()
        || k0 > phi_2.ncols()
        || f_1.nrows() != phi_1.nrows()
        || f_2.nrows() != phi_2.nrows()
        || f_1.ncols() != f_2.ncols()
        || params.step == 0
        || !descriptors_fit
        || landmarks
            .iter()
            .any(|p| p[0] as usize >= phi_1.nrows() || p[1] as usize >= phi_2.nrows())
    {
        return Err(AppsError::InvalidParameter {
            name: "anchored zoomout",
            reason: format!(
                "start map {}×{}, bases {}×{} and {}×{}, features {}×{} and {}×{}, step {}, landmarks or descriptors out of range",
                fmap_12.nrows(),
                fmap_12.ncols(),
                phi_1.nrows(),
                phi_1.ncols(),
                phi_2.nrows(),
                phi_2.ncols(),
                f_1.nrows(),
                f_1.ncols(),
                f_2.nrows(),
                f_2.ncols(),
                params.step
            ),
        });
    }
    let w = params.feature_weight;
    let mut s2 = random_subset(phi_2.nrows(), params.samples, 2);
    // landmark rows of shape 2 always sampled, their images forced
    let forced: std::collections::HashMap<usize, usize> = landmarks
        .iter()
        .map(|p| (p[1] as usize, p[0] as usize))
        .collect();
    for &v in forced.keys() {
        if s2.binary_search(&v).is_err() {
            s2.push(v);
        }
    }
    s2.sort_unstable();
    let p2 = rows(phi_2, &s2);
    let g2 = rows(f_2, &s2);
    // the feature block is the same in every search: its products once
    let scaled = |f: MatRef<'_, f64>| Mat::from_fn(f.nrows(), f.ncols(), |i, j| w * f[(i, j)]);
    let fixed = FixedBlock::new(scaled(f_1).as_ref(), scaled(g2.as_ref()).as_ref());
    let lw = (params.landmark_share * s2.len() as f64 / forced.len().max(1) as f64).sqrt();
    let image: Vec<Option<usize>> = s2.iter().map(|v| forced.get(v).copied()).collect();
    // the fits' matrix at k_final, landmark rows weighted; each k fits on
    // its leading columns
    let a = Mat::from_fn(s2.len(), k_final, |i, j| match image[i] {
        Some(_) => lw * p2[(i, j)],
        None => p2[(i, j)],
    });
    let fit = match descriptors {
        Some((da, db)) if params.descriptor_share > 0.0 => Some(DescriptorFit::new(
            a.as_ref(),
            da.subrows(0, k_final),
            db.subrows(0, k_final),
            params.descriptor_share,
        )),
        _ => None,
    };
    let mut c = fmap_12.to_owned();
    let mut k = k0;
    while k < k_final {
        let e1: Mat<f64> = phi_1.subcols(0, k) * c.transpose();
        let near = nearest_neighbors_with(e1.as_ref(), p2.subcols(0, k), &fixed);
        k = (k + params.step).min(k_final);
        let target = Mat::from_fn(s2.len(), k, |i, j| match image[i] {
            Some(v) => lw * phi_1[(v, j)],
            None => phi_1[(near[i], j)],
        });
        let a = a.subcols(0, k);
        c = match &fit {
            Some(fit) => fit.solve(a, target.as_ref())?,
            None => least_squares(a, target.as_ref(), "anchored zoomout samples")?,
        };
    }
    let e1 = embed(phi_1.subcols(0, k), Some(c.as_ref()), f_1, w);
    let e2 = embed(phi_2.subcols(0, k), None, f_2, w);
    let mut p2p = nearest_neighbors(e1.as_ref(), e2.as_ref());
    for (&v2, &v1) in &forced {
        p2p[v2] = v1;
    }
    Ok((c, p2p))
}

/// $\arg\min_C \lVert PC - T\rVert^2 + \mu\lVert CA - B\rVert^2$ for the
/// leading $k$ columns of $P$ and rows of $A$, $B$, with
/// $\mu$ = `share` · tr$(P^\top P)$ / tr$(AA^\top)$: the Sylvester equation
/// $P^\top P\,C + \mu\,C\,AA^\top = P^\top T + \mu BA^\top$, solved in the
/// eigenbases of its two symmetric matrices. The products $P^\top P$,
/// $AA^\top$, $BA^\top$ at full size are formed once; each $k$ takes their
/// leading blocks.
struct DescriptorFit {
    ptp: Mat<f64>,
    aat: Mat<f64>,
    bat: Mat<f64>,
    share: f64,
}

impl DescriptorFit {
    fn new(p: MatRef<'_, f64>, a: MatRef<'_, f64>, b: MatRef<'_, f64>, share: f64) -> Self {
        Self {
            ptp: p.transpose() * p,
            aat: a * a.transpose(),
            bat: b * a.transpose(),
            share,
        }
    }

    /// The map for `p` (the leading $k$ columns of the $P$ it was built
    /// with) and `t` ($k$ columns).
    fn solve(&self, p: MatRef<'_, f64>, t: MatRef<'_, f64>) -> Result<Mat<f64>, AppsError> {
        let k = p.ncols();
        let m = self.ptp.as_ref().submatrix(0, 0, k, k);
        let n = self.aat.as_ref().submatrix(0, 0, k, k);
        let tr = |x: MatRef<'_, f64>| (0..k).map(|i| x[(i, i)]).sum::<f64>();
        let mu = self.share * tr(m) / tr(n).max(f64::MIN_POSITIVE);
        let rhs: Mat<f64> =
            p.transpose() * t + self.bat.as_ref().submatrix(0, 0, k, k) * faer::Scale(mu);
        let bad = || AppsError::InvalidParameter {
            name: "anchored zoomout",
            reason: "eigendecomposition of the normal matrices failed".into(),
        };
        let em = m.self_adjoint_eigen(faer::Side::Lower).map_err(|_| bad())?;
        let en = n.self_adjoint_eigen(faer::Side::Lower).map_err(|_| bad())?;
        let (u, v) = (em.U(), en.U());
        let (lm, ln) = (em.S(), en.S());
        let r: Mat<f64> = u.transpose() * rhs.as_ref() * v;
        let ct = Mat::from_fn(r.nrows(), r.ncols(), |i, j| {
            r[(i, j)] / (lm[i] + mu * ln[j]).max(f64::MIN_POSITIVE)
        });
        Ok(u * ct.as_ref() * v.transpose())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The Sylvester solve against the normal equations of the vectorized
    /// problem, $(I\otimes P^\top P + \mu\,AA^\top\otimes I)\,\mathrm{vec}(C) = \mathrm{vec}(P^\top T + \mu BA^\top)$.
    #[test]
    fn descriptor_fit_solves_the_normal_equations() {
        let mut rng = cqhb_mesh::synthetic::Rng::new(5);
        let mut g = |r: usize, c: usize| Mat::from_fn(r, c, |_, _| rng.normal());
        let (n, k, q) = (30, 4, 7);
        let (p, t, a, b) = (g(n, k), g(n, k), g(k, q), g(k, q));
        let c = DescriptorFit::new(p.as_ref(), a.as_ref(), b.as_ref(), 0.7)
            .solve(p.as_ref(), t.as_ref())
            .unwrap();
        let m: Mat<f64> = p.transpose() * p.as_ref();
        let nn: Mat<f64> = a.as_ref() * a.transpose();
        let tr = |x: &Mat<f64>| (0..k).map(|i| x[(i, i)]).sum::<f64>();
        let mu = 0.7 * tr(&m) / tr(&nn);
        // residual of M C + μ C N − (Pᵀ T + μ B Aᵀ)
        let lhs: Mat<f64> = &m * &c + (&c * &nn) * faer::Scale(mu);
        let rhs: Mat<f64> = p.transpose() * t.as_ref() + (&b * a.transpose()) * faer::Scale(mu);
        let r = (&lhs - &rhs).norm_l2() / rhs.norm_l2();
        assert!(r < 1e-12, "relative residual {r}");
    }
}
