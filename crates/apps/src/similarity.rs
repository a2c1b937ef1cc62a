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
    whole_collection(bases.len(), progress, &|job| {
        landmark_pair_dissimilarities(bases, landmarks, rows, params, job)
    })
}

/// The dissimilarities of the pairs `job.pairs` of the collection of
/// [`dissimilarity_matrix`] (landmark rows `rows` couple each pair), each
/// reported to `job.on_pair` as it finishes; in the order of `job.pairs`.
///
/// # Errors
/// As [`dissimilarity_matrix`], and [`AppsError::InvalidParameter`] for a
/// pair that is not $i < j < N$.
pub fn landmark_pair_dissimilarities(
    bases: &[&SpectralBasis],
    landmarks: &[Vec<u32>],
    rows: &[usize],
    params: &SimilarityParams,
    job: &PairJob<'_>,
) -> Result<Vec<PairResult>, AppsError> {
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
    over_pairs(bases, &corr_of, params, job)
}

/// The collection's matrix with each pair's correspondences from the
/// automatic matcher ([`MatchMethod::Auto`](crate::matching::MatchMethod)):
/// no points are given. For the pair $(i, j)$, $j$ is matched onto $i$ and
/// `points` farthest-point vertices of shape $j$ with their images couple
/// the first `coupling_k_prime` eigenpairs of each basis; with
/// [`AutoSimilarity::both_directions`] $i$ is matched onto $j$ too, the
/// pair coupled again from those, and the lower ratio kept. `bases` must hold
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
    whole_collection(bases.len(), progress, &|job| {
        auto_pair_dissimilarities(meshes, bases, auto, params, job)
    })
}

/// The dissimilarities of the pairs `job.pairs` of the collection of
/// [`auto_dissimilarity_matrix_with_progress`], each reported to
/// `job.on_pair` as it finishes; in the order of `job.pairs`.
///
/// # Errors
/// As [`auto_dissimilarity_matrix_with_progress`], and
/// [`AppsError::InvalidParameter`] for a pair that is not $i < j < N$.
pub fn auto_pair_dissimilarities(
    meshes: &[&cqhb_mesh::TriMesh],
    bases: &[&SpectralBasis],
    auto: &AutoSimilarity,
    params: &SimilarityParams,
    job: &PairJob<'_>,
) -> Result<Vec<PairResult>, AppsError> {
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
    let shapes = parallel_try_map(meshes.len(), params.threads, &|s| {
        AutoShape::new(
            meshes[s],
            bases[s],
            params_match.k,
            &params_match.auto,
            &params_match.anchored,
        )
    })?;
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
    over_pairs(&coupling, &corr_of, params, job)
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

/// One pair's result: $d_{ij}$ and how its coupling went.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairResult {
    /// The first shape, $i < j$.
    pub i: usize,
    /// The second shape.
    pub j: usize,
    /// $d_{ij}$, the mean off/diag ratio of the two coupled bases (the
    /// least over the pair's correspondence sets).
    pub dissimilarity: f64,
    /// Whether the coupling's optimizer converged (else its best point is used).
    pub converged: bool,
    /// The optimizer's seconds.
    pub optimize_seconds: f64,
}

/// Which pairs to compute, and who hears of each one finished.
#[derive(Clone, Copy)]
pub struct PairJob<'a> {
    /// The pairs $(i, j)$, $i < j$, each at most once.
    pub pairs: &'a [(usize, usize)],
    /// Called from the worker threads after each pair with the result, the
    /// number of pairs of the job finished so far and their total.
    pub on_pair: &'a (dyn Fn(&PairResult, usize, usize) + Sync),
}

impl std::fmt::Debug for PairJob<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PairJob")
            .field("pairs", &self.pairs.len())
            .finish_non_exhaustive()
    }
}

/// Every pair $i < j < n$, in lexicographic order: the upper triangle row
/// by row, pair number $p$ of a collection of $n$ shapes.
pub fn all_pairs(n: usize) -> Vec<(usize, usize)> {
    (0..n)
        .flat_map(|i| (i + 1..n).map(move |j| (i, j)))
        .collect()
}

/// One of `count` disjoint sets of the pairs of a collection, numbered from
/// 0 (as Slurm's `SLURM_ARRAY_TASK_ID` and Kubernetes'
/// `JOB_COMPLETION_INDEX` are): shard `index` holds the pairs whose number
/// in [`all_pairs`] is `index` modulo `count`. The shards cover every
/// pair exactly once; their sizes differ by at most one, and since pair
/// numbers run row by row, every shard samples every part of the
/// collection (no shard gets all the pairs of the largest meshes).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    index: usize,
    count: usize,
}

impl Shard {
    /// Shard `index` of `count` (`index < count`).
    ///
    /// # Errors
    /// [`AppsError::InvalidParameter`] unless `index < count`.
    pub fn new(index: usize, count: usize) -> Result<Self, AppsError> {
        if index >= count {
            return Err(AppsError::InvalidParameter {
                name: "shard",
                reason: format!(
                    "shard {index} of {count}: shards are numbered 0 to {}",
                    count.saturating_sub(1)
                ),
            });
        }
        Ok(Self { index, count })
    }

    /// The whole collection: shard 0 of 1.
    pub fn whole() -> Self {
        Self { index: 0, count: 1 }
    }

    /// Its number, from 0.
    pub fn index(self) -> usize {
        self.index
    }

    /// The number of shards.
    pub fn count(self) -> usize {
        self.count
    }

    /// Its pairs of a collection of `n` shapes, in lexicographic order.
    pub fn pairs(self, n: usize) -> Vec<(usize, usize)> {
        all_pairs(n)
            .into_iter()
            .skip(self.index)
            .step_by(self.count)
            .collect()
    }
}

/// The matrix of all pairs of `n` shapes by `pairs_of` (a job of every
/// pair, `progress(done, total)` after each).
fn whole_collection(
    n: usize,
    progress: &(dyn Fn(usize, usize) + Sync),
    pairs_of: &dyn Fn(&PairJob<'_>) -> Result<Vec<PairResult>, AppsError>,
) -> Result<(Mat<f64>, SimilarityInfo), AppsError> {
    let pairs = all_pairs(n);
    let on_pair = |_: &PairResult, done: usize, total: usize| progress(done, total);
    let job = PairJob {
        pairs: &pairs,
        on_pair: &on_pair,
    };
    Ok(assemble(n, &pairs_of(&job)?))
}

/// The symmetric $N\times N$ matrix of `results` (zero where no pair is
/// given, the diagonal included) and what they report.
pub fn assemble(n: usize, results: &[PairResult]) -> (Mat<f64>, SimilarityInfo) {
    let mut m = Mat::zeros(n, n);
    let mut info = SimilarityInfo::default();
    let mut sorted: Vec<&PairResult> = results.iter().collect();
    sorted.sort_by_key(|r| (r.i, r.j));
    for r in sorted {
        m[(r.i, r.j)] = r.dissimilarity;
        m[(r.j, r.i)] = r.dissimilarity;
        info.optimize_seconds += r.optimize_seconds;
        if !r.converged {
            info.unconverged.push((r.i, r.j));
        }
    }
    (m, info)
}

/// The pairs `job.pairs`, each coupled from each correspondence set of
/// `corr_of(i, j)` (`[vertex of i, vertex of j]`) with the least mean
/// off/diag ratio over the sets kept (unconverged when any coupling is), on
/// `params.threads` threads; results in the order of `job.pairs`.
fn over_pairs(
    bases: &[&SpectralBasis],
    corr_of: &(dyn Fn(usize, usize) -> Result<Vec<Vec<[u32; 2]>>, AppsError> + Sync),
    params: &SimilarityParams,
    job: &PairJob<'_>,
) -> Result<Vec<PairResult>, AppsError> {
    let n = bases.len();
    let pairs = job.pairs;
    if let Some(&(i, j)) = pairs.iter().find(|&&(i, j)| !(i < j && j < n)) {
        return Err(AppsError::InvalidParameter {
            name: "pairs",
            reason: format!("({i}, {j}) is not a pair i < j of {n} shapes"),
        });
    }
    // the count of finished pairs, locked while `on_pair` hears of one so
    // that the counts it sees rise by one at a time
    let done = Mutex::new(0usize);
    parallel_try_map(pairs.len(), params.threads, &|p| {
        let (i, j) = pairs[p];
        let mut best = (f64::INFINITY, true, 0.0);
        for set in corr_of(i, j)? {
            let corr = Correspondence {
                source: 0,
                target: 1,
                pairs: set,
            };
            let c = couple_bases(&[bases[i], bases[j]], &[corr], &params.couple, true)?;
            let d = 0.5 * (c.info.off_diagonal_ratio[0] + c.info.off_diagonal_ratio[1]);
            best = (
                best.0.min(d),
                best.1 && c.info.converged,
                best.2 + c.info.timings.optimize,
            );
        }
        let (dissimilarity, converged, optimize_seconds) = best;
        let r = PairResult {
            i,
            j,
            dissimilarity,
            converged,
            optimize_seconds,
        };
        if let Ok(mut done) = done.lock() {
            *done += 1;
            (job.on_pair)(&r, *done, pairs.len());
        }
        Ok(r)
    })
}

/// `[f(0), …, f(n − 1)]` computed on `threads` threads, each taking the
/// next index as it finishes one; after an error no index is started, and
/// the error of the lowest index that failed is returned.
fn parallel_try_map<T: Send>(
    n: usize,
    threads: usize,
    f: &(dyn Fn(usize) -> Result<T, AppsError> + Sync),
) -> Result<Vec<T>, AppsError> {
    let next = AtomicUsize::new(0);
    let out: Mutex<Vec<(usize, Result<T, AppsError>)>> = Mutex::new(Vec::with_capacity(n));
    std::thread::scope(|scope| {
        for _ in 0..threads.clamp(1, n.max(1)) {
            scope.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    if i >= n {
                        break;
                    }
                    let y = f(i);
                    if y.is_err() {
                        next.store(n, Ordering::Relaxed);
                    }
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
