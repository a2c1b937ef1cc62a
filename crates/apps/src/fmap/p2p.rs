//! Point-to-point maps from functional maps: nearest neighbours in the
//! spectral embedding.

use faer::reborrow::{Reborrow, ReborrowMut};
use faer::{Mat, MatRef};

/// Rows of `queries` per tile of the distance computation.
const QUERY_TILE: usize = 256;
/// Rows of `points` per tile: a 256 × 512 tile of cross terms is 1 MB and
/// stays in cache, where a block over all points is memory-bound.
const POINT_TILE: usize = 512;

/// For each row of `queries` ($m\times d$) the index of the nearest row of
/// `points` ($n\times d$) in the Euclidean norm (ties: the lowest index).
///
/// Exact brute force with the expansion
/// $\lVert q - p\rVert^2 = \lVert q\rVert^2 - 2q\cdot p + \lVert p\rVert^2$,
/// the cross terms one cache-sized tile at a time by a matrix product
/// (BLAS-3, constant memory), the queries shared among the available
/// threads. Exact rather than a k-d tree: the embeddings
/// have $d = 20$–$100$ dimensions, where trees need care to beat a
/// product-based scan.
///
/// # Panics
/// If the column counts differ.
pub fn nearest_neighbors(points: MatRef<'_, f64>, queries: MatRef<'_, f64>) -> Vec<usize> {
    assert_eq!(
        points.ncols(),
        queries.ncols(),
        "nearest_neighbors: dimensions"
    );
    let (n, m) = (points.nrows(), queries.nrows());
    let norms: Vec<f64> = (0..n)
        .map(|i| (0..points.ncols()).map(|j| points[(i, j)].powi(2)).sum())
        .collect();
    let mut best = vec![0usize; m];
    // the queries split into one run of whole tiles per thread; each
    // query's answer does not depend on the split
    let threads = std::thread::available_parallelism().map_or(1, |t| t.get());
    let tiles = m.div_ceil(QUERY_TILE);
    let per_thread = tiles.div_ceil(threads.clamp(1, tiles.max(1))).max(1) * QUERY_TILE;
    std::thread::scope(|s| {
        for (k, out) in best.chunks_mut(per_thread).enumerate() {
            let q = queries.subrows(k * per_thread, out.len());
            let norms = &norms;
            s.spawn(move || nearest_in_tiles(points, norms, q, out));
        }
    });
    best
}

/// [`nearest_neighbors`] of the rows of `queries` into `best`, one thread.
fn nearest_in_tiles(
    points: MatRef<'_, f64>,
    norms: &[f64],
    queries: MatRef<'_, f64>,
    best: &mut [usize],
) {
    let (n, m) = (points.nrows(), queries.nrows());
    // per query: the least ‖p‖² − 2q·p so far and its point, in two arrays
    // so that the update below is a branch-free select the compiler
    // vectorizes
    let mut best_d = vec![f64::INFINITY; m];
    let mut tile = Mat::<f64>::zeros(QUERY_TILE, POINT_TILE);
    let mut q0 = 0;
    while q0 < m {
        let qm = QUERY_TILE.min(m - q0);
        let q = queries.subrows(q0, qm);
        let (bd, bi) = (&mut best_d[q0..q0 + qm], &mut best[q0..q0 + qm]);
        let mut p0 = 0;
        while p0 < n {
            let pn = POINT_TILE.min(n - p0);
            let mut t = tile.as_mut().submatrix_mut(0, 0, qm, pn);
            faer::linalg::matmul::matmul(
                t.rb_mut(),
                faer::Accum::Replace,
                q,
                points.subrows(p0, pn).transpose(),
                1.0,
                faer::Par::Seq,
            );
            for c in 0..pn {
                let norm = norms[p0 + c];
                let col = t
                    .rb()
                    .col(c)
                    .try_as_col_major()
                    .expect("tile columns are contiguous")
                    .as_slice();
                for ((d, i), &x) in bd.iter_mut().zip(bi.iter_mut()).zip(col) {
                    let v = norm - 2.0 * x;
                    let better = v < *d;
                    *d = if better { v } else { *d };
                    *i = if better { p0 + c } else { *i };
                }
            }
            p0 += pn;
        }
        q0 += qm;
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
