//! Point-to-point maps from functional maps: nearest neighbours in the
//! spectral embedding.

use faer::{Mat, MatRef};

/// Rows of `queries` per block of the distance computation.
const BLOCK: usize = 512;

/// For each row of `queries` ($m\times d$) the index of the nearest row of
/// `points` ($n\times d$) in the Euclidean norm (ties: the lowest index).
///
/// Exact brute force with the expansion
/// $\lVert q - p\rVert^2 = \lVert q\rVert^2 - 2q\cdot p + \lVert p\rVert^2$,
/// the cross terms one $512\times n$ block at a time by a matrix product
/// (BLAS-3, `O(BLOCK · n)` memory). Exact rather than a k-d tree: the
/// embeddings have $d = 20$–$100$ dimensions, where trees degrade to brute
/// force anyway, and at $n \approx 5{,}000$ a product-based scan takes tens
/// of milliseconds.
///
/// # Panics
/// If the column counts differ.
pub fn nearest_neighbors(points: MatRef<'_, f64>, queries: MatRef<'_, f64>) -> Vec<usize> {
    assert_eq!(
        points.ncols(),
        queries.ncols(),
        "nearest_neighbors: dimensions"
    );
    let n = points.nrows();
    let norms: Vec<f64> = (0..n)
        .map(|i| (0..points.ncols()).map(|j| points[(i, j)].powi(2)).sum())
        .collect();
    let mut out = Vec::with_capacity(queries.nrows());
    let mut start = 0;
    while start < queries.nrows() {
        let m = BLOCK.min(queries.nrows() - start);
        let q = queries.subrows(start, m);
        let cross: Mat<f64> = q * points.transpose();
        for r in 0..m {
            let mut best = (usize::MAX, f64::INFINITY);
            for (c, norm) in norms.iter().enumerate() {
                let d = norm - 2.0 * cross[(r, c)];
                if d < best.1 {
                    best = (c, d);
                }
            }
            out.push(if best.0 == usize::MAX { 0 } else { best.0 });
        }
        start += m;
    }
    out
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
