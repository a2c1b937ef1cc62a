//! The default matcher ([`MatchMethod::Anchored`](super::MatchMethod)): a
//! functional map from wave-kernel descriptors, refined by ZoomOut anchored
//! at the landmarks.
//!
//! 1. Both shapes are normalized to unit area ($\Phi\sqrt A$, $\lambda A$,
//!    $D/A$) so that spectra, descriptors and embeddings compare across
//!    shapes of different size.
//! 2. Descriptors (pyFM's choice): wave kernel signatures and wave kernels
//!    around each landmark ([`crate::descriptors::wave_energies`]), every
//!    [`AnchoredMatchParams::descriptor_step`]-th energy, each normalized to
//!    unit $D$-norm.
//! 3. `fmap_12` ($k\times k$) by eq. 18 with descriptor commutativity and
//!    the resolvent Laplacian mask ([`crate::fmap::solve_fmap`]).
//! 4. [`crate::fmap::anchored_zoomout`] to $k_{\text{final}}$, with the
//!    geodesic distances from the landmarks (÷ √area, heat method), the
//!    wave kernel signatures ([`AnchoredMatchParams::signature_share`]) and
//!    the orientation of pairs of distances
//!    ([`AnchoredMatchParams::orientation_share`]) as the feature block,
//!    the landmarks as hard constraints, and each growing
//!    map fitted to the point map *and* to the descriptors (their
//!    preservation $\lVert CA - B\rVert^2$, which plain ZoomOut drops
//!    after the first map).
//!
//! Why: on non-isometric pairs ZoomOut alone drifts (its nearest
//! neighbours in a growing spectral embedding pick symmetric or
//! similar-looking parts), and the landmarks, used only as descriptors,
//! no longer constrain the map once the basis grows. Distances from
//! corresponding landmarks are functions that correspond on *any* pair,
//! isometric or not, up to the metric distortion; appended to the
//! embedding they keep every nearest-neighbour query near the right part;
//! the signatures beside them keep it on the right part where the pair
//! stretches, and the orientations on the right side of it.

use faer::{Mat, MatRef};

use crate::descriptors::{wave_descriptors, wave_energies};
use crate::error::AppsError;
use crate::fmap::{
    AnchoredParams, FmapParams, anchored_zoomout, multiplication_operators, p2p_from_fmap,
    solve_fmap,
};
use crate::geodesic::{HeatGeodesics, HeatParams, distance_orientation};
use crate::pipeline::basis::SpectralBasis;

/// Most correspondences turned into landmark descriptors and distance
/// features: each adds `energies / descriptor_step` descriptor columns
/// ($n$ values each) and a column of the embedding, so 900 given pairs would
/// mean 45,000 descriptors; beyond this many they add little (the
/// descriptors of nearby landmarks are nearly collinear).
pub const MAX_LANDMARKS: usize = 50;

/// Landmarks (evenly spaced among those used) whose pairs give the
/// orientation features: all $\binom{10}{2} = 45$ pairs of 10.
pub const ORIENTATION_LANDMARKS: usize = 10;

/// Parameters of the anchored matcher.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AnchoredMatchParams {
    /// Wave-kernel energies (pyFM's `n_descr`). Default 100.
    pub energies: usize,
    /// Keep every this-many-th energy (pyFM's `subsample_step`). Default 2.
    pub descriptor_step: usize,
    /// Eq. 18's weights. Default: Laplacian commutativity $10^{-3}$ with the
    /// resolvent mask ($\gamma = 0.5$), descriptor commutativity 1.
    pub fmap: FmapParams,
    /// The refinement. Default: to $k_{\text{final}} = 100$ in steps of 5,
    /// 1,500 samples, feature weight 3, landmark share 1, descriptor share 1
    /// (the landmarks, the estimated matches and the descriptors weigh
    /// alike in every fit).
    pub zoomout: AnchoredParams,
    /// The heat method's time factor $m$ ($t = mh^2$) for the landmark
    /// distances. Default 10: on the shared TOSCA meshes these distances
    /// are within 4.6 % (mean relative error) of exact polyhedral ones,
    /// where $m = 1$ (Crane et al.'s choice, best near the source) is off by
    /// 30–36 % far from the source — there the heat values are so small
    /// that round-off turns their gradient's direction to noise
    /// (`cargo xtask geodesic-check`).
    pub distance_time_factor: f64,
    /// The wave kernel signatures' share of the refinement's feature block:
    /// they are appended to the landmark distances, scaled so that their
    /// spread (area-weighted variance, summed over columns and both
    /// shapes) is this multiple of the distances'. Default 1: the two kinds
    /// of evidence weigh alike. 0 leaves them out.
    ///
    /// Why: the distances from the landmarks are metric, so where a
    /// non-isometric pair stretches (a gorilla's short legs against a
    /// man's long ones) they send a vertex to the point at the same
    /// distance — the man's shin for the gorilla's foot; the signature is
    /// local shape and says "foot".
    pub signature_share: f64,
    /// The orientation block's share of the feature block
    /// ([`crate::geodesic::distance_orientation`] of the pairs of
    /// [`ORIENTATION_LANDMARKS`] landmarks' distances), in the same spread
    /// units as [`Self::signature_share`]. Default 2: the only evidence
    /// that tells a shape from its mirror image weighs as much as the two
    /// mirror-blind blocks (distances and signatures) together. 0 leaves
    /// it out.
    ///
    /// Why: distances from landmarks near the plane of symmetry and the
    /// signatures are (nearly) the same at a point and at its mirror image,
    /// so front and back of a torso, or left and right of a limb, swap
    /// wherever no landmark is close; the orientation changes sign there.
    /// It needs the two meshes' outward sides to agree (each is oriented
    /// by its enclosed volume).
    pub orientation_share: f64,
}

impl Default for AnchoredMatchParams {
    fn default() -> Self {
        Self {
            energies: 100,
            descriptor_step: 2,
            fmap: FmapParams {
                laplacian_commutativity: 1e-3,
                descriptor_commutativity: 1.0,
                resolvent_gamma: Some(0.5),
            },
            zoomout: AnchoredParams {
                k_final: 100,
                step: 5,
                samples: 1500,
                feature_weight: 3.0,
                landmark_share: 1.0,
                descriptor_share: 1.0,
            },
            distance_time_factor: 10.0,
            signature_share: 1.0,
            orientation_share: 2.0,
        }
    }
}

/// A shape at unit area: $\Phi\sqrt A$ ($D/A$-orthonormal), $\lambda A$, $D/A$,
/// and $(D/A)\,\Phi\sqrt A$ (its rows weighted by the mass, for
/// projections: the coefficients of $f$ in the first $k$ functions are
/// $\Phi_k^\top (D/A) f$).
#[derive(Debug, Clone)]
pub(super) struct UnitArea {
    pub(super) phi: Mat<f64>,
    mass_phi: Mat<f64>,
    pub(super) evals: Vec<f64>,
    pub(super) mass: Vec<f64>,
}

impl UnitArea {
    /// The first `k` functions only.
    pub(super) fn truncated(&self, k: usize) -> UnitArea {
        let k = k.min(self.phi.ncols());
        UnitArea {
            phi: self.phi.as_ref().subcols(0, k).to_owned(),
            mass_phi: self.mass_phi.as_ref().subcols(0, k).to_owned(),
            evals: self.evals[..k].to_vec(),
            mass: self.mass.clone(),
        }
    }

    /// Coefficients of the columns of `f` in the first `k` functions.
    pub(super) fn project(&self, k: usize, f: &Mat<f64>) -> Mat<f64> {
        self.mass_phi.as_ref().subcols(0, k).transpose() * f.as_ref()
    }
}

pub(super) fn unit_area(b: &SpectralBasis) -> UnitArea {
    let a = b.laplacian.mass.total();
    let s = a.sqrt();
    let mass: Vec<f64> = b.laplacian.mass.lumped().iter().map(|m| m / a).collect();
    let mut phi = b.vectors().to_owned();
    let mut mass_phi = phi.clone();
    for j in 0..phi.ncols() {
        let (col, mcol) = (phi.col_as_slice_mut(j), mass_phi.col_as_slice_mut(j));
        for ((x, y), m) in col.iter_mut().zip(mcol.iter_mut()).zip(&mass) {
            *x *= s;
            *y = *x * m;
        }
    }
    UnitArea {
        phi,
        mass_phi,
        evals: b.values().iter().map(|l| l * a).collect(),
        mass,
    }
}

/// Wave kernel signatures and landmark wave kernels, each column of unit
/// $D/A$-norm, and the number of signature columns (the first ones).
pub(super) fn descriptors(
    s: &UnitArea,
    landmarks: &[usize],
    p: &AnchoredMatchParams,
) -> (Mat<f64>, usize) {
    let (e, sigma) = wave_energies(&s.evals, p.energies);
    let e: Vec<f64> = e.into_iter().step_by(p.descriptor_step.max(1)).collect();
    let mut f = wave_descriptors(&s.evals, s.phi.as_ref(), landmarks, &e, sigma);
    for j in 0..f.ncols() {
        let col = f.col_as_slice_mut(j);
        let n = col
            .iter()
            .zip(&s.mass)
            .map(|(x, m)| x * x * m)
            .sum::<f64>()
            .sqrt();
        if n > 0.0 {
            col.iter_mut().for_each(|x| *x /= n);
        }
    }
    (f, e.len())
}

/// Area-weighted variance of each column of `m`, summed.
fn spread(m: MatRef<'_, f64>, mass: &[f64]) -> f64 {
    let total: f64 = mass.iter().sum();
    (0..m.ncols())
        .map(|j| {
            let col = m.col(j);
            let mean = (0..m.nrows()).map(|i| mass[i] * col[i]).sum::<f64>() / total;
            (0..m.nrows())
                .map(|i| mass[i] * (col[i] - mean).powi(2))
                .sum::<f64>()
                / total
        })
        .sum()
}

/// The refinement's feature blocks $[G_i \mid s_1E^1_i \mid s_2E^2_i \dots]$:
/// the landmark distances $G_i$ and extra blocks $E^q_i$ (signatures,
/// orientations), each with one scale for both shapes such that
/// $s_q^2\,\mathrm{spread}(E^q) = \text{share}_q\cdot\mathrm{spread}(G)$,
/// spreads summed over the two shapes
/// ([`AnchoredMatchParams::signature_share`],
/// [`AnchoredMatchParams::orientation_share`]). A block with share 0 (or
/// no spread) is left out.
fn feature_blocks(
    distances: [&Mat<f64>; 2],
    extras: &[([MatRef<'_, f64>; 2], f64)],
    mass: [&[f64]; 2],
) -> [Mat<f64>; 2] {
    let sg = spread(distances[0].as_ref(), mass[0]) + spread(distances[1].as_ref(), mass[1]);
    let blocks: Vec<([MatRef<'_, f64>; 2], f64)> = extras
        .iter()
        .filter_map(|&(e, share)| {
            let se = spread(e[0], mass[0]) + spread(e[1], mass[1]);
            (share > 0.0 && se > 0.0).then(|| (e, (share * sg / se).sqrt()))
        })
        .collect();
    std::array::from_fn(|s| {
        let g = distances[s];
        let cols = g.ncols() + blocks.iter().map(|(e, _)| e[s].ncols()).sum::<usize>();
        let mut out = Mat::zeros(g.nrows(), cols);
        out.as_mut().subcols_mut(0, g.ncols()).copy_from(g.as_ref());
        let mut c0 = g.ncols();
        for (e, scale) in &blocks {
            let e = e[s];
            out.as_mut()
                .subcols_mut(c0, e.ncols())
                .copy_from(e * faer::Scale(*scale));
            c0 += e.ncols();
        }
        out
    })
}

/// Geodesic distances ÷ √area from each landmark (heat method), $n\times l$;
/// on the components a landmark is not on, its largest finite distance.
fn landmark_distances(
    geo: &HeatGeodesics,
    b: &SpectralBasis,
    points: &[usize],
) -> Result<Mat<f64>, AppsError> {
    let mut d = geo.distances(points)?;
    let s = 1.0 / b.laplacian.mass.total().sqrt();
    for j in 0..d.ncols() {
        // a vertex the landmark cannot reach (another component) is as far
        // as the farthest one it reaches: features must stay finite
        let far = (0..d.nrows())
            .map(|i| d[(i, j)])
            .filter(|x| x.is_finite())
            .fold(0.0, f64::max);
        for i in 0..d.nrows() {
            let x = d[(i, j)];
            d[(i, j)] = s * if x.is_finite() { x } else { far };
        }
    }
    Ok(d)
}

/// What the anchored matcher computes of one shape whatever the landmarks
/// and the other shape: its unit-area basis and its heat-method geodesics
/// (two sparse factorizations). Given when one shape is matched many times
/// (the automatic matcher's rounds, a collection); built per call
/// otherwise.
pub(super) type Prepared<'a> = (&'a UnitArea, &'a HeatGeodesics);

/// The heat-method geodesics the anchored matcher measures landmark
/// distances with ([`AnchoredMatchParams::distance_time_factor`]).
pub(super) fn heat_geodesics(
    mesh: &cqhb_mesh::TriMesh,
    basis: &SpectralBasis,
    time_factor: f64,
) -> Result<HeatGeodesics, AppsError> {
    let hp = HeatParams {
        time_factor,
        ..HeatParams::default()
    };
    HeatGeodesics::new(mesh, &basis.laplacian, &hp)
}

/// What the matcher needs of one shape, computed for the two shapes on two
/// threads (the dense products here run on one thread each).
struct Shape<'a> {
    /// The unit-area basis: the prepared one, or built for this call.
    unit: std::borrow::Cow<'a, UnitArea>,
    /// Wave kernel signatures, then landmark wave kernels ($n\times q$).
    descriptors: Mat<f64>,
    /// Signature columns among the descriptors (the first ones).
    n_wks: usize,
    /// The descriptors' coefficients in the first $k$ functions.
    coefs: Mat<f64>,
    /// The same in the first $k_{\text{final}}$, for descriptor preservation.
    coefs_final: Mat<f64>,
    /// Multiplication operators of the descriptors ($k\times k$).
    ops: Vec<Mat<f64>>,
    /// Landmark distances ÷ √area ($n\times l$).
    distances: Mat<f64>,
    /// Orientations of pairs of landmark distances ($n\times 0$ at share 0).
    orientations: Mat<f64>,
}

impl<'a> Shape<'a> {
    fn new(
        mesh: &cqhb_mesh::TriMesh,
        basis: &SpectralBasis,
        prepared: Option<Prepared<'a>>,
        landmarks: &[usize],
        k: usize,
        p: &AnchoredMatchParams,
    ) -> Result<Self, AppsError> {
        let (unit, distances) = match prepared {
            Some((unit, geo)) => (
                std::borrow::Cow::Borrowed(unit),
                landmark_distances(geo, basis, landmarks)?,
            ),
            None => {
                let geo = heat_geodesics(mesh, basis, p.distance_time_factor)?;
                (
                    std::borrow::Cow::Owned(unit_area(basis)),
                    landmark_distances(&geo, basis, landmarks)?,
                )
            }
        };
        let (descriptors, n_wks) = self::descriptors(&unit, landmarks, p);
        let coefs = unit.project(k, &descriptors);
        let coefs_final = unit.project(p.zoomout.k_final, &descriptors);
        let ops = if p.fmap.descriptor_commutativity > 0.0 {
            multiplication_operators(
                unit.phi.as_ref().subcols(0, k),
                &unit.mass,
                descriptors.as_ref(),
            )
        } else {
            Vec::new()
        };
        let orientations = if p.orientation_share > 0.0 {
            let l = distances.ncols().min(ORIENTATION_LANDMARKS);
            let cols: Vec<usize> = (0..l).map(|i| i * distances.ncols() / l.max(1)).collect();
            let pairs: Vec<[usize; 2]> = (0..l)
                .flat_map(|a| (a + 1..l).map(move |b| [a, b]))
                .map(|[a, b]| [cols[a], cols[b]])
                .collect();
            distance_orientation(mesh, distances.as_ref(), &pairs)?
        } else {
            Mat::zeros(distances.nrows(), 0)
        };
        Ok(Self {
            unit,
            descriptors,
            n_wks,
            coefs,
            coefs_final,
            ops,
            distances,
            orientations,
        })
    }
}

/// `[f(0), f(1)]`, `f(1)` on a second thread (a panic there resumes here).
pub(super) fn on_both<T: Send>(f: impl Fn(usize) -> T + Sync) -> [T; 2] {
    std::thread::scope(|scope| {
        let second = scope.spawn(|| f(1));
        let first = f(0);
        let second = second
            .join()
            .unwrap_or_else(|panic| std::panic::resume_unwind(panic));
        [first, second]
    })
}

/// What [`anchored_match`] returns: (initial $k\times k$ `fmap_12`, final
/// `fmap_12`, final `p2p_21`, the refinement check), the maps in the
/// unit-area eigenbases.
pub(super) type Anchored = (Mat<f64>, Mat<f64>, Vec<usize>, super::RefinementCheck);

/// [`super::RefinementCheck`]'s measure of `p2p_21`.
fn distance_distortion(g1: &Mat<f64>, g2: &Mat<f64>, mass_2: &[f64], p2p_21: &[usize]) -> f64 {
    (0..g2.nrows())
        .map(|x| {
            let y = p2p_21[x];
            mass_2[x]
                * (0..g2.ncols())
                    .map(|l| (g1[(y, l)] - g2[(x, l)]).powi(2))
                    .sum::<f64>()
        })
        .sum()
}

/// The anchored matcher on two shapes with their meshes (for the landmark
/// distances) and `k` (the initial map's size).
pub(super) fn anchored_match(
    meshes: [&cqhb_mesh::TriMesh; 2],
    bases: [&SpectralBasis; 2],
    pairs: &[[u32; 2]],
    k: usize,
    p: &AnchoredMatchParams,
) -> Result<Anchored, AppsError> {
    anchored_match_prepared(meshes, bases, [None, None], pairs, k, p)
}

/// [`anchored_match`] with the shapes' [`Prepared`] parts given (built here
/// where `None`).
pub(super) fn anchored_match_prepared(
    meshes: [&cqhb_mesh::TriMesh; 2],
    bases: [&SpectralBasis; 2],
    prepared: [Option<Prepared<'_>>; 2],
    pairs: &[[u32; 2]],
    k: usize,
    p: &AnchoredMatchParams,
) -> Result<Anchored, AppsError> {
    let kf = p.zoomout.k_final;
    if kf < k || kf > bases[0].k_prime() || kf > bases[1].k_prime() {
        return Err(AppsError::InvalidParameter {
            name: "zoomout.k_final",
            reason: format!(
                "{kf}: between k = {k} and the eigenpairs computed ({} and {})",
                bases[0].k_prime(),
                bases[1].k_prime()
            ),
        });
    }
    for (m, b) in meshes.iter().zip(&bases) {
        if m.n_vertices() != b.n() {
            return Err(AppsError::InvalidParameter {
                name: "meshes",
                reason: format!(
                    "a mesh has {} vertices, its basis {}",
                    m.n_vertices(),
                    b.n()
                ),
            });
        }
    }
    // At most MAX_LANDMARKS of the pairs (evenly spaced in the given order)
    // become descriptors and distance features; all stay hard constraints.
    let used: Vec<[u32; 2]> = if pairs.len() > MAX_LANDMARKS {
        (0..MAX_LANDMARKS)
            .map(|i| pairs[i * pairs.len() / MAX_LANDMARKS])
            .collect()
    } else {
        pairs.to_vec()
    };
    let [s1, s2] = on_both(|i| {
        let landmarks: Vec<usize> = used.iter().map(|q| q[i] as usize).collect();
        Shape::new(meshes[i], bases[i], prepared[i], &landmarks, k, p)
    });
    let (s1, s2) = (s1?, s2?);
    let ops: Vec<(Mat<f64>, Mat<f64>)> = s1.ops.into_iter().zip(s2.ops).collect();
    let c0 = solve_fmap(
        s1.coefs.as_ref(),
        s2.coefs.as_ref(),
        &s1.unit.evals[..k],
        &s2.unit.evals[..k],
        &ops,
        &p.fmap,
    )?;
    let (p1, p2) = (
        s1.unit.phi.as_ref().subcols(0, k),
        s2.unit.phi.as_ref().subcols(0, k),
    );
    let p2p0 = p2p_from_fmap(c0.as_ref(), p1, p2);
    let n_wks = s1.n_wks;
    let features = feature_blocks(
        [&s1.distances, &s2.distances],
        &[
            (
                [
                    s1.descriptors.as_ref().subcols(0, n_wks),
                    s2.descriptors.as_ref().subcols(0, n_wks),
                ],
                p.signature_share,
            ),
            (
                [s1.orientations.as_ref(), s2.orientations.as_ref()],
                p.orientation_share,
            ),
        ],
        [&s1.unit.mass, &s2.unit.mass],
    );
    let (c, p2p) = anchored_zoomout(
        c0.as_ref(),
        s1.unit.phi.as_ref().subcols(0, kf),
        s2.unit.phi.as_ref().subcols(0, kf),
        [features[0].as_ref(), features[1].as_ref()],
        pairs,
        Some((s1.coefs_final.as_ref(), s2.coefs_final.as_ref())),
        &p.zoomout,
    )?;
    let (g1, g2) = (&s1.distances, &s2.distances);
    let before = distance_distortion(g1, g2, &s2.unit.mass, &p2p0);
    let after = distance_distortion(g1, g2, &s2.unit.mass, &p2p);
    let check = super::RefinementCheck {
        before,
        after,
        improved: after <= before,
    };
    Ok((c0, c, p2p, check))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The signature block's spread is `share` times the distances', on the
    /// two shapes together; the distances pass through unchanged; share 0
    /// leaves the distances alone.
    #[test]
    fn signatures_are_scaled_to_their_share_of_the_spread() {
        let mut rng = cqhb_mesh::synthetic::Rng::new(3);
        let mut g = |r: usize, c: usize, s: f64| Mat::from_fn(r, c, |_, _| s * rng.normal() + 1.0);
        let (g1, g2) = (g(40, 3, 0.3), g(50, 3, 0.2));
        let (w1, w2) = (g(40, 5, 7.0), g(50, 5, 9.0));
        let m1: Vec<f64> = (0..40).map(|i| 1.0 + (i % 3) as f64).collect();
        let m2: Vec<f64> = (0..50).map(|i| 2.0 + (i % 5) as f64).collect();
        let sg = spread(g1.as_ref(), &m1) + spread(g2.as_ref(), &m2);
        for share in [0.5, 1.0, 2.0] {
            let [f1, f2] = feature_blocks(
                [&g1, &g2],
                &[([w1.as_ref(), w2.as_ref()], share)],
                [&m1, &m2],
            );
            assert_eq!((f1.ncols(), f2.ncols()), (8, 8));
            let sw =
                spread(f1.as_ref().subcols(3, 5), &m1) + spread(f2.as_ref().subcols(3, 5), &m2);
            assert!(
                (sw / sg - share).abs() < 1e-12,
                "share {share}: {}",
                sw / sg
            );
            assert_eq!(f1.as_ref().subcols(0, 3), g1.as_ref());
            // one scale for both shapes: the block is a multiple of the signatures
            let r = f2[(7, 4)] / w2[(7, 1)];
            assert!((f1[(3, 6)] / w1[(3, 3)] - r).abs() < 1e-12 * r);
        }
        let [f1, _] = feature_blocks([&g1, &g2], &[([w1.as_ref(), w2.as_ref()], 0.0)], [&m1, &m2]);
        assert_eq!(f1, g1);
    }
}
