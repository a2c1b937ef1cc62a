//! ZoomOut anchored at landmarks: the point maps of every iteration are
//! nearest neighbours in the spectral embedding *extended by landmark
//! features* (functions that correspond by construction, such as geodesic
//! distances to corresponding landmarks), and the landmarks themselves are
//! hard constraints of every point map.

use faer::{Mat, MatRef};

use super::nearest_neighbors;
use crate::error::AppsError;
use crate::sample::random_subset;

/// Parameters of [`anchored_zoomout`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AnchoredParams {
    /// Size of the final map.
    pub k_final: usize,
    /// Growth per iteration.
    pub step: usize,
    /// Vertices per shape the iterations run on (seeded); the final map is
    /// computed for every vertex.
    pub samples: usize,
    /// Weight of the feature block relative to the spectral block.
    pub feature_weight: f64,
    /// Refine both directions together (the bijective ZoomOut of Ren et
    /// al. 2021): vertex $i$ of shape 2 goes to the vertex $j$ of shape 1
    /// minimizing $\lVert\Phi_1(j)C_{12}^\top - \Phi_2(i)\rVert^2 +
    /// \lVert\Phi_1(j) - \Phi_2(i)C_{21}^\top\rVert^2$ (plus the features),
    /// so that a match must also be explained by the reverse map, and
    /// $C_{21}$ is refined alike from the point map $1\to 2$.
    pub bidirectional: bool,
}

impl Default for AnchoredParams {
    fn default() -> Self {
        Self {
            k_final: 60,
            step: 1,
            samples: 1500,
            feature_weight: 1.0,
            bidirectional: false,
        }
    }
}

fn rows(m: MatRef<'_, f64>, idx: &[usize]) -> Mat<f64> {
    Mat::from_fn(idx.len(), m.ncols(), |i, j| m[(idx[i], j)])
}

/// `[A | B | w F]` for the bidirectional embedding.
fn embed2(a: MatRef<'_, f64>, b: MatRef<'_, f64>, f: MatRef<'_, f64>, w: f64) -> Mat<f64> {
    let (da, db) = (a.ncols(), b.ncols());
    Mat::from_fn(a.nrows(), da + db + f.ncols(), |i, j| {
        if j < da {
            a[(i, j)]
        } else if j < da + db {
            b[(i, j - da)]
        } else {
            w * f[(i, j - da - db)]
        }
    })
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

/// $\arg\min_C\lVert A C - B\rVert_F$ by the normal equations.
fn least_squares(a: MatRef<'_, f64>, b: MatRef<'_, f64>) -> Result<Mat<f64>, AppsError> {
    use faer::linalg::solvers::{Llt, Solve};
    let ata: Mat<f64> = a.transpose() * a;
    let atb: Mat<f64> = a.transpose() * b;
    let llt =
        Llt::new(ata.as_ref(), faer::Side::Lower).map_err(|_| AppsError::InvalidParameter {
            name: "anchored zoomout",
            reason: format!(
                "{} samples do not determine a {}-column map",
                a.nrows(),
                a.ncols()
            ),
        })?;
    Ok(llt.solve(atb.as_ref()))
}

/// From a $k_0\times k_0$ `fmap_12`, ZoomOut to `k_final` where each point
/// map is the nearest neighbour of $[\Phi_2 \mid wF_2]$ among
/// $[\Phi_1C^\top \mid wF_1]$, and the landmark vertices of shape 2 map to
/// their landmarks. `phi_*` are orthonormal eigenbases (columns by
/// frequency), `f_1`/`f_2` corresponding feature functions ($n_i\times q$).
///
/// # Errors
/// [`AppsError::InvalidParameter`] on inconsistent sizes.
pub fn anchored_zoomout(
    fmap_12: MatRef<'_, f64>,
    phi_1: MatRef<'_, f64>,
    phi_2: MatRef<'_, f64>,
    f_1: MatRef<'_, f64>,
    f_2: MatRef<'_, f64>,
    landmarks: &[[u32; 2]],
    params: &AnchoredParams,
) -> Result<(Mat<f64>, Vec<usize>), AppsError> {
    if params.bidirectional {
        return bidirectional(fmap_12, phi_1, phi_2, f_1, f_2, landmarks, params);
    }
    let k0 = fmap_12.nrows();
    let k_final = params.k_final.min(phi_1.ncols()).min(phi_2.ncols()).max(k0);
    let w = params.feature_weight;
    let s1 = random_subset(phi_1.nrows(), params.samples, 1);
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
    let (p1, p2) = (rows(phi_1, &s1), rows(phi_2, &s2));
    let (g1, g2) = (rows(f_1, &s1), rows(f_2, &s2));
    let mut c = fmap_12.to_owned();
    let mut k = k0;
    while k < k_final {
        let e1 = embed(p1.subcols(0, k), Some(c.as_ref()), g1.as_ref(), w);
        let e2 = embed(p2.subcols(0, k), None, g2.as_ref(), w);
        let near = nearest_neighbors(e1.as_ref(), e2.as_ref());
        k = (k + params.step).min(k_final);
        let target = Mat::from_fn(s2.len(), k, |i, j| match forced.get(&s2[i]) {
            Some(&v) => phi_1[(v, j)],
            None => p1[(near[i], j)],
        });
        c = least_squares(p2.subcols(0, k), target.as_ref())?;
    }
    let e1 = embed(phi_1.subcols(0, k), Some(c.as_ref()), f_1, w);
    let e2 = embed(phi_2.subcols(0, k), None, f_2, w);
    let mut p2p = nearest_neighbors(e1.as_ref(), e2.as_ref());
    for (&v2, &v1) in &forced {
        p2p[v2] = v1;
    }
    Ok((c, p2p))
}

/// A seeded sample of `0..n` that contains `always`, ascending.
fn sample_with(
    n: usize,
    count: usize,
    seed: u64,
    always: impl Iterator<Item = usize>,
) -> Vec<usize> {
    let mut s = random_subset(n, count, seed);
    for v in always {
        if s.binary_search(&v).is_err() {
            s.push(v);
        }
    }
    s.sort_unstable();
    s
}

/// [`anchored_zoomout`] with [`AnchoredParams::bidirectional`].
fn bidirectional(
    fmap_12: MatRef<'_, f64>,
    phi_1: MatRef<'_, f64>,
    phi_2: MatRef<'_, f64>,
    f_1: MatRef<'_, f64>,
    f_2: MatRef<'_, f64>,
    landmarks: &[[u32; 2]],
    params: &AnchoredParams,
) -> Result<(Mat<f64>, Vec<usize>), AppsError> {
    let k0 = fmap_12.nrows();
    let k_final = params.k_final.min(phi_1.ncols()).min(phi_2.ncols()).max(k0);
    let w = params.feature_weight;
    let to_1: std::collections::HashMap<usize, usize> = landmarks
        .iter()
        .map(|p| (p[1] as usize, p[0] as usize))
        .collect();
    let to_2: std::collections::HashMap<usize, usize> = landmarks
        .iter()
        .map(|p| (p[0] as usize, p[1] as usize))
        .collect();
    let s1 = sample_with(phi_1.nrows(), params.samples, 1, to_2.keys().copied());
    let s2 = sample_with(phi_2.nrows(), params.samples, 2, to_1.keys().copied());
    let (p1, p2) = (rows(phi_1, &s1), rows(phi_2, &s2));
    let (g1, g2) = (rows(f_1, &s1), rows(f_2, &s2));
    // Φ2 c12 ≈ Π21 Φ1 and Φ1 c21 ≈ Π12 Φ2; c21 starts as c12ᵀ (the inverse
    // of an orthogonal map between orthonormal bases).
    let mut c12 = fmap_12.to_owned();
    let mut c21 = fmap_12.transpose().to_owned();
    let mut k = k0;
    let maps = |c12: &Mat<f64>,
                c21: &Mat<f64>,
                a: MatRef<'_, f64>,
                b: MatRef<'_, f64>,
                ga: MatRef<'_, f64>,
                gb: MatRef<'_, f64>| {
        // points of shape 1 (a), queries of shape 2 (b)
        let pa: Mat<f64> = a * c12.transpose();
        let qb: Mat<f64> = b * c21.transpose();
        let points = embed2(pa.as_ref(), a, ga, w);
        let queries = embed2(b, qb.as_ref(), gb, w);
        nearest_neighbors(points.as_ref(), queries.as_ref())
    };
    while k < k_final {
        let (a, b) = (p1.subcols(0, k), p2.subcols(0, k));
        let near_21 = maps(&c12, &c21, a, b, g1.as_ref(), g2.as_ref());
        let near_12 = maps(&c21, &c12, b, a, g2.as_ref(), g1.as_ref());
        k = (k + params.step).min(k_final);
        let t1 = Mat::from_fn(s2.len(), k, |i, j| match to_1.get(&s2[i]) {
            Some(&v) => phi_1[(v, j)],
            None => p1[(near_21[i], j)],
        });
        let t2 = Mat::from_fn(s1.len(), k, |i, j| match to_2.get(&s1[i]) {
            Some(&v) => phi_2[(v, j)],
            None => p2[(near_12[i], j)],
        });
        c12 = least_squares(p2.subcols(0, k), t1.as_ref())?;
        c21 = least_squares(p1.subcols(0, k), t2.as_ref())?;
    }
    let mut p2p = maps(
        &c12,
        &c21,
        phi_1.subcols(0, k),
        phi_2.subcols(0, k),
        f_1,
        f_2,
    );
    for (&v2, &v1) in &to_1 {
        p2p[v2] = v1;
    }
    Ok((c12, p2p))
}
