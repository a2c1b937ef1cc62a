//! Point-to-point maps from functional maps: nearest neighbours in the
//! spectral embedding.

use faer::reborrow::{Reborrow, ReborrowMut};
use faer::traits::pulp::{Arch, Simd, WithSimd};
use faer::{Mat, MatRef};

/// Rows of `queries` per tile of the distance computation.
const QUERY_TILE: usize = 256;
/// Rows of `points` per tile: a 256 × 512 tile of cross terms is 1 MB and
/// stays in cache, where a block over all points is memory-bound.
const POINT_TILE: usize = 512;
/// Most entries (queries × points) of a [`FixedBlock`]'s cross products,
/// 128 MB: beyond it the block is kept as columns and its products are
/// recomputed by each search (same answers, no large allocation).
const MAX_FIXED_CROSS: usize = 1 << 24;

/// For each row of `queries` ($m\times d$) the index of the nearest row of
/// `points` ($n\times d$) in the Euclidean norm (ties: the lowest index).
///
/// Exact brute force with the expansion
/// $\lVert q - p\rVert^2 = \lVert q\rVert^2 - 2q\cdot p + \lVert p\rVert^2$,
/// the cross terms one cache-sized tile at a time by a matrix product
/// (BLAS-3, constant memory), the queries shared among the available
/// threads, the running minimum a SIMD select. Exact rather than a k-d
/// tree: the embeddings have $d = 20$–$200$ dimensions, where trees need
/// care to beat a product-based scan.
///
/// # Panics
/// If the column counts differ.
pub fn nearest_neighbors(points: MatRef<'_, f64>, queries: MatRef<'_, f64>) -> Vec<usize> {
    assert_eq!(
        points.ncols(),
        queries.ncols(),
        "nearest_neighbors: dimensions"
    );
    search(points, queries, None)
}

/// Columns appended to the points and the queries of many searches that
/// differ only in their other columns (ZoomOut's feature block beside a
/// growing spectral embedding): their cross products
/// $F_q F_p^\top$ ($m\times n$) and the points' squared norms, computed once.
///
/// [`nearest_neighbors_with`]`(P, Q, &FixedBlock::new(F_p, F_q))` is
/// [`nearest_neighbors`]`([P | F_p], [Q | F_q])` up to rounding, at the
/// cost of a search in $P$'s dimensions plus a pass over the stored
/// products. Above $2^{24}$ query–point pairs (128 MB) the products are
/// not stored but recomputed by every search.
#[derive(Debug, Clone)]
pub struct FixedBlock {
    /// Rows of the points and of the queries.
    rows: (usize, usize),
    store: FixedStore,
}

#[derive(Debug, Clone)]
enum FixedStore {
    /// $F_q F_p^\top$ (column $j$ the products with point $j$, contiguous
    /// over the queries) and $\lVert F_p\rVert^2$.
    Products { cross: Mat<f64>, norms: Vec<f64> },
    /// $F_p$ and $F_q$, above [`MAX_FIXED_CROSS`].
    Columns { points: Mat<f64>, queries: Mat<f64> },
}

impl FixedBlock {
    /// The block of `points` ($n\times c$) and `queries` ($m\times c$).
    ///
    /// # Panics
    /// If the column counts differ.
    pub fn new(points: MatRef<'_, f64>, queries: MatRef<'_, f64>) -> Self {
        Self::with_limit(points, queries, MAX_FIXED_CROSS)
    }

    /// [`Self::new`] storing the products only up to `limit` entries.
    #[doc(hidden)]
    pub fn with_limit(points: MatRef<'_, f64>, queries: MatRef<'_, f64>, limit: usize) -> Self {
        assert_eq!(points.ncols(), queries.ncols(), "FixedBlock: dimensions");
        let (n, m) = (points.nrows(), queries.nrows());
        let store = if m.saturating_mul(n) <= limit {
            // the products by column blocks of points, one block per thread
            let mut cross = Mat::<f64>::zeros(m, n);
            let threads = std::thread::available_parallelism().map_or(1, |t| t.get());
            let per_thread = n.div_ceil(threads.max(1)).max(1);
            std::thread::scope(|s| {
                let mut rest = cross.as_mut();
                let mut p0 = 0;
                while p0 < n {
                    let width = per_thread.min(n - p0);
                    let (block, tail) = rest.split_at_col_mut(width);
                    rest = tail;
                    let p = points.subrows(p0, width);
                    s.spawn(move || {
                        faer::linalg::matmul::matmul(
                            block,
                            faer::Accum::Replace,
                            queries,
                            p.transpose(),
                            1.0,
                            faer::Par::Seq,
                        );
                    });
                    p0 += width;
                }
            });
            FixedStore::Products {
                cross,
                norms: row_norms(points),
            }
        } else {
            FixedStore::Columns {
                points: points.to_owned(),
                queries: queries.to_owned(),
            }
        };
        Self {
            rows: (n, m),
            store,
        }
    }
}

/// [`nearest_neighbors`] of `[queries | F_q]` among `[points | F_p]` with
/// the fixed columns $F$ in `fixed`.
///
/// # Panics
/// If the column counts of `points` and `queries` differ, or their row
/// counts are not the block's.
pub fn nearest_neighbors_with(
    points: MatRef<'_, f64>,
    queries: MatRef<'_, f64>,
    fixed: &FixedBlock,
) -> Vec<usize> {
    assert_eq!(
        points.ncols(),
        queries.ncols(),
        "nearest_neighbors_with: dimensions"
    );
    assert_eq!(
        (points.nrows(), queries.nrows()),
        fixed.rows,
        "nearest_neighbors_with: rows of the fixed block"
    );
    match &fixed.store {
        FixedStore::Products { cross, norms } => {
            search(points, queries, Some((cross.as_ref(), norms)))
        }
        FixedStore::Columns {
            points: f_p,
            queries: f_q,
        } => {
            let cat = |a: MatRef<'_, f64>, b: &Mat<f64>| {
                Mat::from_fn(a.nrows(), a.ncols() + b.ncols(), |i, j| {
                    if j < a.ncols() {
                        a[(i, j)]
                    } else {
                        b[(i, j - a.ncols())]
                    }
                })
            };
            let (p, q) = (cat(points, f_p), cat(queries, f_q));
            search(p.as_ref(), q.as_ref(), None)
        }
    }
}

/// $\lVert p_i\rVert^2$ of each row.
fn row_norms(points: MatRef<'_, f64>) -> Vec<f64> {
    (0..points.nrows())
        .map(|i| (0..points.ncols()).map(|j| points[(i, j)].powi(2)).sum())
        .collect()
}

/// The search, with precomputed cross products and norms of appended
/// columns (`fixed`) or without.
fn search(
    points: MatRef<'_, f64>,
    queries: MatRef<'_, f64>,
    fixed: Option<(MatRef<'_, f64>, &[f64])>,
) -> Vec<usize> {
    let (n, m) = (points.nrows(), queries.nrows());
    let mut norms = row_norms(points);
    if let Some((_, extra)) = fixed {
        for (a, b) in norms.iter_mut().zip(extra) {
            *a += b;
        }
    }
    let mut best = vec![0usize; m];
    if n == 0 {
        return best;
    }
    // the queries split into one run of whole tiles per thread; each
    // query's answer does not depend on the split
    let threads = std::thread::available_parallelism().map_or(1, |t| t.get());
    let tiles = m.div_ceil(QUERY_TILE);
    let per_thread = tiles.div_ceil(threads.clamp(1, tiles.max(1))).max(1) * QUERY_TILE;
    std::thread::scope(|s| {
        for (k, out) in best.chunks_mut(per_thread).enumerate() {
            let r0 = k * per_thread;
            let q = queries.subrows(r0, out.len());
            let f = fixed.map(|(c, _)| c.subrows(r0, out.len()));
            let norms = &norms;
            s.spawn(move || nearest_in_tiles(points, norms, q, f, out));
        }
    });
    best
}

/// [`search`] of the rows of `queries` into `best`, one thread; `cross`
/// the fixed block's products of these queries.
fn nearest_in_tiles(
    points: MatRef<'_, f64>,
    norms: &[f64],
    queries: MatRef<'_, f64>,
    cross: Option<MatRef<'_, f64>>,
    best: &mut [usize],
) {
    let (n, m) = (points.nrows(), queries.nrows());
    // per query: the least ‖p‖² − 2q·p so far and its point
    let mut best_d = vec![f64::INFINITY; m];
    let mut best_i = vec![0u64; m];
    let mut tile = Mat::<f64>::zeros(QUERY_TILE, POINT_TILE);
    let mut q0 = 0;
    while q0 < m {
        let qm = QUERY_TILE.min(m - q0);
        let q = queries.subrows(q0, qm);
        let (bd, bi) = (&mut best_d[q0..q0 + qm], &mut best_i[q0..q0 + qm]);
        let mut p0 = 0;
        while p0 < n {
            let pn = POINT_TILE.min(n - p0);
            let mut t = tile.as_mut().submatrix_mut(0, 0, qm, pn);
            let accum = match cross {
                Some(c) => {
                    t.copy_from(c.submatrix(q0, p0, qm, pn));
                    faer::Accum::Add
                }
                None => faer::Accum::Replace,
            };
            faer::linalg::matmul::matmul(
                t.rb_mut(),
                accum,
                q,
                points.subrows(p0, pn).transpose(),
                1.0,
                faer::Par::Seq,
            );
            Arch::new().dispatch(ArgminUpdate {
                tile: t.rb(),
                norms: &norms[p0..p0 + pn],
                first: p0 as u64,
                best_d: &mut *bd,
                best_i: &mut *bi,
            });
            p0 += pn;
        }
        q0 += qm;
    }
    for (b, &i) in best.iter_mut().zip(&best_i) {
        *b = i as usize;
    }
}

/// A tile of cross terms $q\cdot p$ (queries × points `first..`) against
/// the queries' best so far: where $\lVert p\rVert^2 - 2q\cdot p$ is below
/// it, it becomes the best and $p$ its point; strict, so ties keep the
/// lower index.
struct ArgminUpdate<'a> {
    tile: MatRef<'a, f64>,
    norms: &'a [f64],
    first: u64,
    best_d: &'a mut [f64],
    best_i: &'a mut [u64],
}

impl WithSimd for ArgminUpdate<'_> {
    type Output = ();
    #[inline(always)]
    fn with_simd<S: Simd>(self, simd: S) {
        let Self {
            tile,
            norms,
            first,
            best_d,
            best_i,
        } = self;
        let (dh, dt) = S::as_mut_simd_f64s(best_d);
        let (ih, it) = S::as_mut_simd_u64s(best_i);
        let minus_two = simd.splat_f64s(-2.0);
        for (c, (&norm_c, index)) in norms.iter().zip(first..).enumerate() {
            let col = tile
                .col(c)
                .try_as_col_major()
                .expect("tile columns are contiguous")
                .as_slice();
            let (xh, xt) = S::as_simd_f64s(col);
            let (norm, index_s) = (simd.splat_f64s(norm_c), simd.splat_u64s(index));
            for ((x, d), i) in xh.iter().zip(dh.iter_mut()).zip(ih.iter_mut()) {
                let v = simd.mul_add_f64s(minus_two, *x, norm);
                let better = simd.less_than_f64s(v, *d);
                *d = simd.select_f64s(better, v, *d);
                *i = simd.select_u64s(better, index_s, *i);
            }
            for ((x, d), i) in xt.iter().zip(dt.iter_mut()).zip(it.iter_mut()) {
                let v = (-2.0f64).mul_add(*x, norm_c);
                if v < *d {
                    *d = v;
                    *i = index;
                }
            }
        }
    }
}

/// `p2p_21` from `fmap_12` ($k_2\times k_1$): vertex $i$ of shape 2 goes to
/// the vertex $j$ of shape 1 whose mapped embedding $(\Phi_1 C_{12}^\top)_j$
/// is nearest $(\Phi_2)_i$ (pyFM's convention). `phi_1` is $n_1\times k_1$,
/// `phi_2` $n_2\times k_2$.
///
/// # Panics
/// If the sizes of `fmap_12` do not match the bases.
pub fn p2p_from_fmap(
    fmap_12: MatRef<'_, f64>,
    phi_1: MatRef<'_, f64>,
    phi_2: MatRef<'_, f64>,
) -> Vec<usize> {
    assert_eq!(fmap_12.ncols(), phi_1.ncols(), "p2p_from_fmap: k1");
    assert_eq!(fmap_12.nrows(), phi_2.ncols(), "p2p_from_fmap: k2");
    let embedded: Mat<f64> = phi_1 * fmap_12.transpose();
    nearest_neighbors(embedded.as_ref(), phi_2)
}
