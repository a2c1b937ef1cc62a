//! Shape similarity from joint diagonalization (the paper's Fig. 9): two
//! shapes are similar when bases coupled from a few correspondences still
//! nearly diagonalize both Laplacians.

use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use cqhb_joint::CoupleParams;
use faer::Mat;

use crate::error::AppsError;
use crate::matching::AutoShape;
use crate::pipeline::basis::SpectralBasis;
use crate::pipeline::{Correspondence, couple_bases};

/// Parameters of [`dissimilarity_matrix`].
#[derive(Debug, Clone, PartialEq)]
pub struct SimilarityParams {
    /// Coupling of each pair (default [`CoupleParams::new`]`(20)`).
    pub couple: CoupleParams,
    /// Pairs solved concurrently (each solve is sequential). Default 1.
    pub threads: usize,
}

impl Default for SimilarityParams {
    fn default() -> Self {
        Self {
            couple: CoupleParams::new(20),
            threads: 1,
        }
    }
}

/// What [`dissimilarity_matrix`] found besides the matrix.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SimilarityInfo {
    /// Pairs whose optimization stopped on its budget (their best point is used).
    pub unconverged: Vec<(usize, usize)>,
    /// Optimizer seconds summed over the pairs.
    pub optimize_seconds: f64,
}

/// The $N\times N$ dissimilarity of a collection: for each pair $(i, j)$ the
/// bases are coupled from `landmarks` rows `rows` (row $r$: vertex
/// `landmarks[i][r]` of shape $i$ ↔ `landmarks[j][r]` of shape $j$) and
/// $$d_{ij} = \tfrac12\Big(\frac{\lVert\operatorname{off}(\hat\Phi_i^\top W_i\hat\Phi_i)\rVert_F}{\lVert\operatorname{diag}(\hat\Phi_i^\top W_i\hat\Phi_i)\rVert_F} + \text{the same for } j\Big).$$
/// Symmetric with a zero diagonal by construction.
///
/// # Errors
/// [`AppsError::InvalidParameter`] when the landmark lists and the bases
/// disagree in number or a row is missing; coupling errors of any pair.
pub fn dissimilarity_matrix(
    bases: &[&SpectralBasis],
    landmarks: &[Vec<u32>],
    rows: &[usize],
    params: &SimilarityParams,
) -> Result<(Mat<f64>, SimilarityInfo), AppsError> {
    dissimilarity_matrix_with_progress(bases, landmarks, rows, params, &|_, _| {})
}

/// [`dissimilarity_matrix`], calling `progress(done, total)` after each pair
/// (from the worker threads).
///
/// # Errors
/// As [`dissimilarity_matrix`].
pub fn dissimilarity_matrix_with_progress(
    bases: &[&SpectralBasis],
    landmarks: &[Vec<u32>],
    rows: &[usize],
    params: &SimilarityParams,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<(Mat<f64>, SimilarityInfo), AppsError> {
    let n = bases.len();
    if landmarks.len() != n {
        return Err(AppsError::InvalidParameter {
            name: "landmarks",
            reason: format!("{} lists for {n} shapes", landmarks.len()),
        });
    }
    for (s, l) in landmarks.iter().enumerate() {
        if let Some(&r) = rows.iter().find(|&&r| r >= l.len()) {
            return Err(AppsError::InvalidParameter {
                name: "rows",
                reason: format!("row {r} past the end of shape {s}'s {} landmarks", l.len()),
            });
        }
    }
    let corr_of = |i: usize, j: usize| -> Result<Vec<Vec<[u32; 2]>>, AppsError> {
        Ok(vec![
            rows.iter()
                .map(|&r| [landmarks[i][r], landmarks[j][r]])
                .collect(),
        ])
    };
    over_pairs(bases, &corr_of, params, progress)
}

/// The collection's matrix with each pair's correspondences from the
/// automatic matcher ([`MatchMethod::Auto`](crate::matching::MatchMethod)):
/// no points are given. For the pair $(i, j)$, $j$ is matched onto $i$ and
/// `points` farthest-point vertices of shape $j$ with their images couple
/// the first `coupling_k_prime` eigenpairs of each basis. `bases` must hold
/// the matcher's eigenpairs ([`AutoSimilarity::eigenpairs`]) and `meshes`
/// be theirs.
///
/// # Errors
/// As [`dissimilarity_matrix`], and the matcher's errors.
pub fn auto_dissimilarity_matrix_with_progress(
    meshes: &[&cqhb_mesh::TriMesh],
    bases: &[&SpectralBasis],
    auto: &AutoSimilarity,
    params: &SimilarityParams,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<(Mat<f64>, SimilarityInfo), AppsError> {
    if meshes.len() != bases.len() || auto.points == 0 {
        return Err(AppsError::InvalidParameter {
            name: "auto similarity",
            reason: format!(
                "{} meshes, {} bases, {} points per pair",
                meshes.len(),
                bases.len(),
                auto.points
            ),
        });
    }
    let truncated: Vec<SpectralBasis> = bases
        .iter()
        .map(|b| b.truncated(auto.coupling_k_prime))
        .collect();
    let coupling: Vec<&SpectralBasis> = truncated.iter().collect();
    let params_match = crate::matching::MatchParams {
        method: crate::matching::MatchMethod::Auto,
        ..auto.matching.clone()
    };
    // what the matcher computes of a shape whatever the other, once per shape
    let shapes = parallel_map(meshes.len(), params.threads, &|s| {
        AutoShape::new(
            meshes[s],
            bases[s],
            params_match.k,
            &params_match.auto,
            &params_match.anchored,
        )
    })
    .into_iter()
    .collect::<Result<Vec<_>, _>>()?;
    // `points` farthest-point vertices of shape `to` and their images on
    // shape `onto`, as [vertex of onto, vertex of to]
    let sampled = |onto: usize, to: usize| -> Result<Vec<[u32; 2]>, AppsError> {
        let m = crate::matching::match_prepared(
            [meshes[onto], meshes[to]],
            [bases[onto], bases[to]],
            [&shapes[onto], &shapes[to]],
            &params_match,
        )?;
        let all: Vec<usize> = (0..meshes[to].n_vertices()).collect();
        Ok(
            crate::sample::farthest_points(meshes[to].positions(), &all, 0, auto.points)
                .into_iter()
                .map(|v| [m.p2p_21[v] as u32, v as u32])
                .collect(),
        )
    };
    let corr_of = |i: usize, j: usize| -> Result<Vec<Vec<[u32; 2]>>, AppsError> {
        let mut attempts = vec![sampled(i, j)?];
        if auto.both_directions {
            attempts.push(sampled(j, i)?.into_iter().map(|[a, b]| [b, a]).collect());
        }
        Ok(attempts)
    };
    over_pairs(&coupling, &corr_of, params, progress)
}

/// How [`auto_dissimilarity_matrix_with_progress`] finds and uses the
/// correspondences.
///
/// The default matcher is the automatic one without its anchored rounds
/// ([`AutoMatchParams::rounds`](crate::matching::AutoMatchParams) = 0):
/// the $k\times k$ map of wave kernel signatures with orientation
/// operators and its nearest neighbours, about a tenth of the cost of a
/// refined map. The paper's promise is similarity from a small number of
/// *inaccurate* correspondences, and the coupling only asks them to put
/// each point on the right part of the other shape; on TOSCA the refined
/// maps rank the collection no better (`docs/FIGURES.md`, Fig. 9).
#[derive(Debug, Clone, PartialEq)]
pub struct AutoSimilarity {
    /// The matcher's parameters (its method is set to `Auto`). Default
    /// [`MatchParams::default`](crate::matching::MatchParams) with no
    /// anchored rounds.
    pub matching: crate::matching::MatchParams,
    /// Correspondences per pair. Default 25 (the landmark version's).
    pub points: usize,
    /// Eigenpairs per shape the coupling uses. Default 40.
    pub coupling_k_prime: usize,
    /// Match each pair both ways ($j$ onto $i$ and $i$ onto $j$), couple
    /// from each, and keep the lower ratio. Default true: a failed map can
    /// only make two shapes look less alike (correspondences on the wrong
    /// parts do not diagonalize), so the better of two independent tries
    /// is the closer estimate of the pair's dissimilarity.
    pub both_directions: bool,
}

impl AutoSimilarity {
    /// The eigenpairs each basis needs: the coupling's $k'$, and the
    /// matcher's: its signatures span the spectrum `cqhb match --auto`
    /// computes (its ZoomOut's $k_{\text{final}}$, 100), with or without
    /// the rounds that refine to it, so that the first map is that of
    /// the matcher.
    pub fn eigenpairs(&self) -> usize {
        let m = &self.matching;
        self.coupling_k_prime
            .max(m.k)
            .max(m.anchored.zoomout.k_final)
    }
}

impl Default for AutoSimilarity {
    fn default() -> Self {
        let mut matching = crate::matching::MatchParams::default();
        matching.auto.rounds = 0;
        Self {
            matching,
            points: 25,
            coupling_k_prime: 40,
            both_directions: true,
        }
    }
}

/// Every pair $i < j$ coupled from each correspondence set of `corr_of(i,
/// j)` (`[vertex of i, vertex of j]`), on `params.threads` threads: the
/// symmetric matrix of the mean off/diag ratios, the least over the sets
/// (a pair is unconverged when any of its couplings is).
fn over_pairs(
    bases: &[&SpectralBasis],
    corr_of: &(dyn Fn(usize, usize) -> Result<Vec<Vec<[u32; 2]>>, AppsError> + Sync),
    params: &SimilarityParams,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<(Mat<f64>, SimilarityInfo), AppsError> {
    let n = bases.len();
    let pairs: Vec<(usize, usize)> = (0..n)
        .flat_map(|i| (i + 1..n).map(move |j| (i, j)))
        .collect();
    let results = Mutex::new(Vec::with_capacity(pairs.len()));
    let next = AtomicUsize::new(0);
    let first_error = Mutex::new(None::<AppsError>);
    std::thread::scope(|scope| {
        for _ in 0..params.threads.max(1).min(pairs.len().max(1)) {
            scope.spawn(|| {
                loop {
                    let p = next.fetch_add(1, Ordering::Relaxed);
                    let Some(&(i, j)) = pairs.get(p) else { break };
                    let coupled = corr_of(i, j).and_then(|attempts| {
                        let mut best = (f64::INFINITY, true, 0.0);
                        for pairs in attempts {
                            let corr = Correspondence {
                                source: 0,
                                target: 1,
                                pairs,
                            };
                            let c =
                                couple_bases(&[bases[i], bases[j]], &[corr], &params.couple, true)?;
                            let d =
                                0.5 * (c.info.off_diagonal_ratio[0] + c.info.off_diagonal_ratio[1]);
                            best = (
                                best.0.min(d),
                                best.1 && c.info.converged,
                                best.2 + c.info.timings.optimize,
                            );
                        }
                        Ok(best)
                    });
                    match coupled {
                        Ok((d, converged, secs)) => {
                            if let Ok(mut r) = results.lock() {
                                r.push((i, j, d, converged, secs));
                                progress(r.len(), pairs.len());
                            }
                        }
                        Err(e) => {
                            if let Ok(mut f) = first_error.lock() {
                                f.get_or_insert(e);
                            }
                            next.store(pairs.len(), Ordering::Relaxed);
                        }
                    }
                }
            });
        }
    });
    if let Some(e) = first_error.into_inner().ok().flatten() {
        return Err(e);
    }
    let mut m = Mat::zeros(n, n);
    let mut info = SimilarityInfo::default();
    let mut results = results.into_inner().unwrap_or_default();
    results.sort_by_key(|r| (r.0, r.1));
    for (i, j, d, converged, secs) in results {
        m[(i, j)] = d;
        m[(j, i)] = d;
        info.optimize_seconds += secs;
        if !converged {
            info.unconverged.push((i, j));
        }
    }
    Ok((m, info))
}

/// `[f(0), …, f(n − 1)]` computed on `threads` threads.
fn parallel_map<T: Send>(n: usize, threads: usize, f: &(dyn Fn(usize) -> T + Sync)) -> Vec<T> {
    let next = AtomicUsize::new(0);
    let out: Mutex<Vec<(usize, T)>> = Mutex::new(Vec::with_capacity(n));
    std::thread::scope(|scope| {
        for _ in 0..threads.clamp(1, n.max(1)) {
            scope.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    if i >= n {
                        break;
                    }
                    let y = f(i);
                    if let Ok(mut o) = out.lock() {
                        o.push((i, y));
                    }
                }
            });
        }
    });
    let mut out = out.into_inner().unwrap_or_default();
    out.sort_by_key(|(i, _)| *i);
    out.into_iter().map(|(_, y)| y).collect()
}

/// Nearest-neighbour retrieval accuracy: the fraction of shapes whose
/// least dissimilar other shape has the same class label.
pub fn nearest_neighbor_accuracy(d: &Mat<f64>, classes: &[String]) -> f64 {
    let n = d.nrows();
    if n < 2 {
        return 1.0;
    }
    let hits = (0..n)
        .filter(|&i| {
            let nn = (0..n)
                .filter(|&j| j != i)
                .min_by(|&a, &b| d[(i, a)].total_cmp(&d[(i, b)]));
            nn.is_some_and(|j| classes[j] == classes[i])
        })
        .count();
    hits as f64 / n as f64
}
