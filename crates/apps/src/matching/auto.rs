//! Correspondence with no given points ([`MatchMethod::Auto`](super::MatchMethod)):
//! two guesses of a few landmarks, each refined by the anchored matcher,
//! and a judge between the two maps.
//!
//! 1. **Descriptor seed.** Both shapes at unit area; wave kernel signatures
//!    (pyFM's `n_descr` / `subsample_step`), each of unit $D/A$-norm;
//!    `fmap_12` ($k\times k$) by eq. 18 with Laplacian commutativity (the
//!    resolvent mask) and the commutativity with two operators of each
//!    descriptor: multiplication, and orientation
//!    ([`crate::fmap::orientation_operators`], Ren et al. 2018) at
//!    [`AutoMatchParams::orientation_share`] of the term. Its landmarks:
//!    [`AutoMatchParams::landmarks`] farthest-point vertices of shape 2 and
//!    their images.
//! 2. **Extremity seed.** [`AutoMatchParams::extremities`] geodesic
//!    farthest points per shape (head, limb tips, tail), assigned by the
//!    permutation that best preserves their geodesic distances; among the
//!    assignments within 10 % of the least distortion (a mirror image
//!    distorts nothing) the one whose orientations of pairs of distances
//!    at the other extremities agree best.
//! 3. Each seed: [`AutoMatchParams::rounds`] of the anchored matcher
//!    ([`super::anchored`]), each later round from the landmarks of the
//!    map of the round before.
//! 4. **Judge.** The extremity seed's map replaces the descriptor seed's
//!    when it keeps left and right (positive orientation agreement at 10
//!    spread points) and distorts their geodesic distances by less than
//!    three quarters as much.
//!
//! Why two seeds: on near-isometric pairs the descriptor map is right (and
//! the orientation operators keep it off the mirror image), but between
//! shapes that differ (a man and a gorilla) signatures of extremities look
//! alike and the map can turn head to feet; the extremities' distances
//! rule that out but leave the turns about the body's long axis that the
//! descriptors settle. The judge's margin favours the descriptor seed
//! because distances cannot see such a turn.

use faer::Mat;

use super::anchored::{
    AnchoredMatchParams, UnitArea, descriptors, heat_geodesics, on_both, unit_area,
};
use crate::error::AppsError;
use crate::fmap::{
    FmapParams, multiplication_operators, orientation_operators, p2p_from_fmap, solve_fmap,
};
use crate::geodesic::{HeatGeodesics, distance_orientation};
use crate::pipeline::basis::SpectralBasis;

/// How much less the extremity seed's map must distort distances than the
/// descriptor map's to replace it: a quarter.
const EXTREMITY_MARGIN: f64 = 0.75;

/// Assignments of extremities whose distortion is within this factor of
/// the least are taken as equally plausible (a tenth: a reflection
/// distorts no distance, so the mirror image of the best is within it).
const EXTREMITY_TOLERANCE: f64 = 1.1;

/// Parameters of the automatic matcher. Its descriptors are the anchored
/// matcher's signatures ([`AnchoredMatchParams::energies`],
/// [`AnchoredMatchParams::descriptor_step`]), without the landmark kernels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AutoMatchParams {
    /// Eq. 18's weights. Default: Laplacian commutativity $10^{-3}$ with the
    /// resolvent mask ($\gamma = 0.5$), operator commutativity 1.
    pub fmap: FmapParams,
    /// The orientation operators' share of the operator-commutativity term
    /// (their squared norms summed, against the multiplication operators').
    /// Default 1: the only evidence of orientation weighs as much as the
    /// multiplication operators. 0 leaves them out.
    pub orientation_share: f64,
    /// Landmarks picked from the map for the anchored matcher. Default 10
    /// (the number the anchored matcher's defaults were chosen with).
    pub landmarks: usize,
    /// Rounds of the anchored matcher per seed. Default 2 (the second
    /// from the first's map: it moves the extremity seed's 6 landmarks to
    /// 10 spread ones). 0 returns the descriptor map's nearest neighbours.
    pub rounds: usize,
    /// Extremities per shape for the second seed. Default 6: a head, four
    /// limbs and a tail. Below 3: no second seed.
    pub extremities: usize,
}

impl Default for AutoMatchParams {
    fn default() -> Self {
        Self {
            fmap: FmapParams {
                laplacian_commutativity: 1e-3,
                descriptor_commutativity: 1.0,
                resolvent_gamma: Some(0.5),
            },
            orientation_share: 1.0,
            landmarks: 10,
            rounds: 2,
            extremities: 6,
        }
    }
}

/// What [`auto_match`] returns: the landmark-free $k\times k$ `fmap_12`,
/// the final `fmap_12`, `p2p_21` and the last round's refinement check
/// (none without rounds).
pub(super) type Auto = (
    Mat<f64>,
    Mat<f64>,
    Vec<usize>,
    Option<super::RefinementCheck>,
);

/// What the automatic matcher computes of one shape whatever the other:
/// its unit-area basis, the descriptor seed's coefficients and operators
/// and, when the matcher runs anchored rounds, its heat-method geodesics,
/// the extremities with their distances and orientations, and the judge's
/// spread points with theirs. A collection builds it once per shape
/// ([`crate::matching::match_prepared`]); each pair then only solves.
#[derive(Debug)]
pub struct AutoShape {
    unit: UnitArea,
    /// The rounds' part (none without rounds).
    rounds: Option<Rounds>,
    /// The initial map's size the operators are built for.
    k: usize,
    /// The signatures' coefficients in the first $k$ functions.
    coefs: Mat<f64>,
    /// Multiplication and orientation operators of the signatures.
    mult: Vec<Mat<f64>>,
    orient: Vec<Mat<f64>>,
}

/// What the anchored rounds and the judge need of one shape.
#[derive(Debug)]
struct Rounds {
    geodesics: HeatGeodesics,
    /// Extremities, distances from them ÷ √area ($n\times e$), their pairs
    /// $a < b$ and the orientations of the pairs' distances ($n\times$ pairs).
    extremities: (Vec<usize>, Mat<f64>, Vec<[usize; 2]>, Mat<f64>),
    /// The judge's spread points (farthest points of the positions), the
    /// distances between them ÷ √area (column $a$), their pairs and the
    /// orientations at them (pair, point).
    spread: Vec<usize>,
    spread_d: Vec<Vec<f64>>,
    spread_pairs: Vec<[usize; 2]>,
    spread_o: Vec<Vec<f64>>,
    /// $1/\sqrt{\text{area}}$.
    scale: f64,
}

impl AutoShape {
    /// Everything of `mesh` (with its `basis`) the matcher's pairs share,
    /// for maps of size `k`.
    ///
    /// # Errors
    /// [`AppsError::InvalidParameter`] when `k` exceeds the eigenpairs or
    /// the mesh does not match its basis; factorization errors.
    pub fn new(
        mesh: &cqhb_mesh::TriMesh,
        basis: &SpectralBasis,
        k: usize,
        p: &AutoMatchParams,
        a: &AnchoredMatchParams,
    ) -> Result<Self, AppsError> {
        if k == 0 || k > basis.k_prime() || mesh.n_vertices() != basis.n() {
            return Err(AppsError::InvalidParameter {
                name: "auto shape",
                reason: format!(
                    "k = {k} with {} eigenpairs, a mesh of {} vertices and a basis of {}",
                    basis.k_prime(),
                    mesh.n_vertices(),
                    basis.n()
                ),
            });
        }
        let unit = unit_area(basis);
        let (f, _) = descriptors(&unit, &[], a);
        let phi = unit.phi.as_ref().subcols(0, k);
        let coefs = unit.project(k, &f);
        let mult = multiplication_operators(phi, &unit.mass, f.as_ref());
        let orient = if p.orientation_share > 0.0 {
            orientation_operators(mesh, phi, f.as_ref())?
        } else {
            Vec::new()
        };
        let rounds = if p.rounds > 0 {
            Some(Rounds::new(mesh, basis, p, a)?)
        } else {
            None
        };
        // without rounds only the first k functions are used again
        let unit = if rounds.is_some() {
            unit
        } else {
            unit.truncated(k)
        };
        Ok(Self {
            unit,
            rounds,
            k,
            coefs,
            mult,
            orient,
        })
    }

    /// The map size the shape was built for.
    pub fn k(&self) -> usize {
        self.k
    }
}

impl Rounds {
    fn new(
        mesh: &cqhb_mesh::TriMesh,
        basis: &SpectralBasis,
        p: &AutoMatchParams,
        a: &AnchoredMatchParams,
    ) -> Result<Self, AppsError> {
        let geodesics = heat_geodesics(mesh, basis, a.distance_time_factor)?;
        let scale = 1.0 / basis.laplacian.mass.total().sqrt();
        let geo = &geodesics;
        let extremities = if p.extremities >= 3 {
            let (points, d) = extremities(geo, scale, p.extremities)?;
            let pairs = pairs_of(points.len());
            let o = distance_orientation(mesh, d.as_ref(), &pairs)?;
            (points, d, pairs, o)
        } else {
            (Vec::new(), Mat::zeros(0, 0), Vec::new(), Mat::zeros(0, 0))
        };
        let all: Vec<usize> = (0..mesh.n_vertices()).collect();
        let spread = crate::sample::farthest_points(mesh.positions(), &all, 0, p.landmarks);
        let d = geo.distances(&spread)?;
        let spread_d = (0..spread.len())
            .map(|a| spread.iter().map(|&v| scale * d[(v, a)]).collect())
            .collect();
        let spread_pairs = pairs_of(spread.len());
        let o = distance_orientation(mesh, finite(d).as_ref(), &spread_pairs)?;
        let spread_o = (0..spread_pairs.len())
            .map(|q| spread.iter().map(|&v| o[(v, q)]).collect())
            .collect();
        Ok(Self {
            geodesics,
            extremities,
            spread,
            spread_d,
            spread_pairs,
            spread_o,
            scale,
        })
    }
}

/// The pairs $a < b$ of `l` points.
fn pairs_of(l: usize) -> Vec<[usize; 2]> {
    (0..l)
        .flat_map(|a| (a + 1..l).map(move |b| [a, b]))
        .collect()
}

/// The landmark-free map of step 2 in the unit-area bases, and its
/// `p2p_21`.
fn landmark_free_fmap(
    shapes: [&AutoShape; 2],
    p: &AutoMatchParams,
) -> Result<(Mat<f64>, Vec<usize>), AppsError> {
    let k = shapes[0].k;
    let [s1, s2] = shapes;
    let norm2 = |ops: &[Mat<f64>]| ops.iter().map(|o| o.squared_norm_l2()).sum::<f64>();
    let mut ops: Vec<(Mat<f64>, Mat<f64>)> = s1
        .mult
        .iter()
        .cloned()
        .zip(s2.mult.iter().cloned())
        .collect();
    let (nm, no) = (norm2(&s2.mult), norm2(&s2.orient));
    if p.orientation_share > 0.0 && no > 0.0 {
        // scaled so that Σ‖O₂‖² is `orientation_share` × Σ‖M₂‖²
        let s = (p.orientation_share * nm / no).sqrt();
        ops.extend(
            s1.orient
                .iter()
                .zip(&s2.orient)
                .map(|(x, y)| (x * faer::Scale(s), y * faer::Scale(s))),
        );
    }
    let (u1, u2) = (&s1.unit, &s2.unit);
    let c = solve_fmap(
        s1.coefs.as_ref(),
        s2.coefs.as_ref(),
        &u1.evals[..k],
        &u2.evals[..k],
        &ops,
        &p.fmap,
    )?;
    let p2p = p2p_from_fmap(
        c.as_ref(),
        u1.phi.as_ref().subcols(0, k),
        u2.phi.as_ref().subcols(0, k),
    );
    Ok((c, p2p))
}

/// The automatic matcher on two shapes with their meshes, `k` the initial
/// map's size, `a` the anchored matcher's parameters for its rounds.
pub(super) fn auto_match(
    meshes: [&cqhb_mesh::TriMesh; 2],
    bases: [&SpectralBasis; 2],
    k: usize,
    p: &AutoMatchParams,
    a: &AnchoredMatchParams,
) -> Result<Auto, AppsError> {
    let [s1, s2] = on_both(|i| AutoShape::new(meshes[i], bases[i], k, p, a));
    let (s1, s2) = (s1?, s2?);
    auto_match_prepared(meshes, bases, [&s1, &s2], p, a)
}

/// [`auto_match`] with both shapes' [`AutoShape`] parts built.
pub(super) fn auto_match_prepared(
    meshes: [&cqhb_mesh::TriMesh; 2],
    bases: [&SpectralBasis; 2],
    shapes: [&AutoShape; 2],
    p: &AutoMatchParams,
    a: &AnchoredMatchParams,
) -> Result<Auto, AppsError> {
    if p.landmarks == 0 && p.rounds > 0 {
        return Err(AppsError::InvalidParameter {
            name: "auto.landmarks",
            reason: "0: the anchored rounds need at least one landmark".into(),
        });
    }
    let k = shapes[0].k;
    if shapes[1].k != k {
        return Err(AppsError::InvalidParameter {
            name: "auto shapes",
            reason: format!("built for maps of size {k} and {}", shapes[1].k),
        });
    }
    let (c0, p2p0) = landmark_free_fmap(shapes, p)?;
    let (Some(r1), Some(r2)) = (&shapes[0].rounds, &shapes[1].rounds) else {
        // no rounds (the shapes were built without their part)
        return Ok((c0.clone(), c0, p2p0, None));
    };
    let spread = &r2.spread;
    let pick = |p2p: &[usize]| -> Vec<[u32; 2]> {
        spread.iter().map(|&v| [p2p[v] as u32, v as u32]).collect()
    };
    // each seed (the map's landmarks; the matched extremities) runs its
    // rounds; the extremities' map replaces the first only when it
    // distorts the spread points' distances clearly less
    // (EXTREMITY_MARGIN): distances cannot tell a map from its mirror
    // image, and the first seed's orientation is the better founded
    let mut seeds = vec![pick(&p2p0)];
    if p.extremities >= 3 {
        seeds.push(matched_extremities([r1, r2]));
    }
    let judged = seeds.len() > 1;
    let prepared = [
        Some((&shapes[0].unit, &r1.geodesics)),
        Some((&shapes[1].unit, &r2.geodesics)),
    ];
    let mut best: Option<((f64, f64), Auto)> = None;
    for seed in seeds {
        let (mut c, mut p2p, mut check) = (c0.clone(), p2p0.clone(), None);
        for round in 0..p.rounds {
            let landmarks = if round == 0 { seed.clone() } else { pick(&p2p) };
            let (_, fmap, map, round_check) = super::anchored::anchored_match_prepared(
                meshes, bases, prepared, &landmarks, k, a,
            )?;
            (c, p2p, check) = (fmap, map, Some(round_check));
        }
        let score = if judged {
            distortion(meshes[0], [r1, r2], &p2p)?
        } else {
            (0.0, 0.0)
        };
        let better = match &best {
            None => true,
            // not a mirror image, and clearly less distorting
            Some(((dist, _), _)) => score.1 > 0.0 && score.0 < EXTREMITY_MARGIN * dist,
        };
        if better {
            best = Some((score, (c0.clone(), c, p2p, check)));
        }
    }
    Ok(best.expect("at least one seed").1)
}

/// The metric distortion of a map at well-spread points $v_a$ of shape 2,
/// $\sum_{a<b}|d_1(m(v_a), m(v_b)) - d_2(v_a, v_b)| / \sum_{a<b} d_2(v_a, v_b)$
/// (geodesic distances ÷ √area, heat method), and its orientation
/// agreement: the mean of $o^2_{ab}(v_c)\,o^1_{ab}(m(v_c))$ over triples,
/// $o_{ab}$ the orientation of the distances from $v_a$, $v_b$
/// ([`distance_orientation`]), positive for a map that keeps left and
/// right and negative for a mirror image. A map that swaps parts (head
/// and feet) distorts the distances; the judge between seeds.
fn distortion(
    mesh_1: &cqhb_mesh::TriMesh,
    shapes: [&Rounds; 2],
    p2p_21: &[usize],
) -> Result<(f64, f64), AppsError> {
    let [s1, s2] = shapes;
    let images: Vec<usize> = s2.spread.iter().map(|&v| p2p_21[v]).collect();
    let d = finite(s1.geodesics.distances(&images)?);
    let (mut err, mut total) = (0.0, 0.0);
    for a in 0..images.len() {
        for b in a + 1..images.len() {
            err += (s1.scale * d[(images[b], a)] - s2.spread_d[a][b]).abs();
            total += s2.spread_d[a][b];
        }
    }
    let o_1 = distance_orientation(mesh_1, d.as_ref(), &s2.spread_pairs)?;
    let (mut agree, mut count) = (0.0, 0usize);
    for (q, &[a, b]) in s2.spread_pairs.iter().enumerate() {
        for (c, &v) in images.iter().enumerate() {
            if c != a && c != b {
                agree += s2.spread_o[q][c] * o_1[(v, q)];
                count += 1;
            }
        }
    }
    Ok((
        err / total.max(f64::MIN_POSITIVE),
        agree / count.max(1) as f64,
    ))
}

/// `d` with unreachable (infinite) distances set to 0.
fn finite(mut d: Mat<f64>) -> Mat<f64> {
    for j in 0..d.ncols() {
        for x in d.col_as_slice_mut(j) {
            if !x.is_finite() {
                *x = 0.0;
            }
        }
    }
    d
}

/// `count` geodesic farthest points of a shape (the first the farthest from
/// vertex 0) and the distances from them times `scale` (÷ √area;
/// $n\times$ count).
fn extremities(
    geo: &HeatGeodesics,
    scale: f64,
    count: usize,
) -> Result<(Vec<usize>, Mat<f64>), AppsError> {
    let argmax = |d: &[f64]| {
        d.iter()
            .enumerate()
            .filter(|(_, x)| x.is_finite())
            .fold(
                (0, f64::NEG_INFINITY),
                |b, (i, &x)| if x > b.1 { (i, x) } else { b },
            )
            .0
    };
    let d0 = geo.distances(&[0])?;
    let mut points = vec![argmax(d0.col_as_slice(0))];
    let mut nearest: Vec<f64> = geo.distances(&points)?.col_as_slice(0).to_vec();
    while points.len() < count {
        let next = argmax(&nearest);
        if points.contains(&next) {
            break;
        }
        points.push(next);
        let d = geo.distances(&[next])?;
        for (m, x) in nearest.iter_mut().zip(d.col_as_slice(0)) {
            *m = m.min(*x);
        }
    }
    let mut d = geo.distances(&points)?;
    for j in 0..d.ncols() {
        for x in d.col_as_slice_mut(j) {
            *x = if x.is_finite() { *x * scale } else { 0.0 };
        }
    }
    Ok((points, d))
}

/// The extremities of the two shapes and the assignment between them that
/// best preserves their geodesic distances (every permutation), left and
/// right told apart by the orientation of pairs of distances at the other
/// extremities: `[vertex of 1, vertex of 2]` pairs.
fn matched_extremities(shapes: [&Rounds; 2]) -> Vec<[u32; 2]> {
    let [(p1, d1, pairs1, o1), (p2, d2, pairs2, o2)] = shapes.map(|s| &s.extremities);
    let l = p1.len().min(p2.len());
    // o_ab at vertex v, for any order of a, b (o_ba = −o_ab)
    let orient = |o: &Mat<f64>, pairs: &[[usize; 2]], a: usize, b: usize, v: usize| {
        let (lo, hi, s) = if a < b { (a, b, 1.0) } else { (b, a, -1.0) };
        let q = pairs
            .iter()
            .position(|p| *p == [lo, hi])
            .expect("every pair of extremities is listed");
        s * o[(v, q)]
    };
    let mean2: f64 = (0..l)
        .flat_map(|a| (0..l).map(move |b| (a, b)))
        .filter(|(a, b)| a < b)
        .map(|(a, b)| d2[(p2[b], a)])
        .sum::<f64>()
        .max(f64::MIN_POSITIVE);
    // (distortion, orientation agreement, assignment of 2's extremities)
    let mut scored: Vec<(f64, f64, Vec<usize>)> = Vec::new();
    let mut perm: Vec<usize> = (0..p1.len()).collect();
    permutations(&mut perm, 0, &mut |pi| {
        let pi = &pi[..l];
        let mut dist = 0.0;
        let mut agree = 0.0;
        for a in 0..l {
            for b in a + 1..l {
                dist += (d2[(p2[b], a)] - d1[(p1[pi[b]], pi[a])]).abs();
                for c in (0..l).filter(|&c| c != a && c != b) {
                    agree += orient(o2, pairs2, a, b, p2[c])
                        * orient(o1, pairs1, pi[a], pi[b], p1[pi[c]]);
                }
            }
        }
        scored.push((dist / mean2, agree, pi.to_vec()));
    });
    let best = scored.iter().map(|s| s.0).fold(f64::INFINITY, f64::min);
    // among the assignments within EXTREMITY_TOLERANCE of the least
    // distortion (a reflection distorts no distance), the best-oriented one
    let (_, _, pi) = scored
        .into_iter()
        .filter(|s| s.0 <= EXTREMITY_TOLERANCE * best)
        .fold(None::<(f64, f64, Vec<usize>)>, |b, s| match b {
            Some(b) if b.1 >= s.1 => Some(b),
            _ => Some(s),
        })
        .expect("at least one assignment");
    (0..l).map(|a| [p1[pi[a]] as u32, p2[a] as u32]).collect()
}

/// Calls `f` with every permutation of `v[k..]` (Heap-free recursion by
/// swaps; `v` is restored).
fn permutations(v: &mut Vec<usize>, k: usize, f: &mut dyn FnMut(&[usize])) {
    if k == v.len() {
        f(v);
        return;
    }
    for i in k..v.len() {
        v.swap(k, i);
        permutations(v, k + 1, f);
        v.swap(k, i);
    }
}
