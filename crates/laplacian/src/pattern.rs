//! The sparsity pattern shared by $W$ and the full mass matrix, built from
//! the sorted unique edges without hashing and without a global sort, and
//! the position of every edge's two off-diagonal entries.
//!
//! 1. Every face side $(i, j)$, $i \ne j$, is bucketed by $\min(i, j)$ (a
//!    counting sort); each bucket (a handful of sides) is sorted by
//!    $\max(i, j)$ and deduplicated. Read bucket after bucket, this lists the
//!    unique edges $(a, b)$, $a < b$, sorted lexicographically, and maps each
//!    side to its edge.
//! 2. Column $c$ holds, in this order, the rows $a < c$ of the edges
//!    $(a, c)$, the diagonal $c$, and the rows $b > c$ of the edges $(c, b)$.
//!    Walking the sorted edges fills both parts already sorted: the edges
//!    $(\cdot, c)$ arrive by increasing $a$, and the edges $(c, \cdot)$ are one
//!    contiguous run by increasing $b$. No per-column sort is needed.
//!
//! For faces with three distinct vertices the number of stored entries is
//! $n + 2E$. The assembly accumulates each face's contributions per edge and
//! writes them straight to the two recorded positions: no triplets, no
//! search.

use faer::sparse::{SparseColMat, SymbolicSparseColMat};

use crate::error::LaplacianError;

/// Marks a side that joins a vertex to itself (possible in an intrinsic
/// triangulation); it has no edge and no off-diagonal entry.
pub(crate) const NO_EDGE: u32 = u32::MAX;

/// The pattern and the scatter map.
#[derive(Debug, Clone)]
pub(crate) struct Pattern {
    /// Number of rows and columns.
    pub n: usize,
    /// CSC column pointers, length `n + 1`.
    pub col_ptr: Vec<usize>,
    /// CSC row indices, sorted within each column.
    pub row_idx: Vec<usize>,
    /// Position of the diagonal entry of each column.
    pub diag: Vec<usize>,
    /// The unique edges `(a, b)`, `a < b`, are numbered in lexicographic
    /// order; those with smaller endpoint `a` are
    /// `first_edge[a]..first_edge[a + 1]`, and their entries (row `b`,
    /// column `a`) lie contiguously just below the diagonal of column `a`.
    pub first_edge: Vec<usize>,
    /// Per edge `(a, b)`: the position of its entry (row `a`, column `b`).
    pub lower_pos: Vec<usize>,
    /// Per side `s = 3 f + k` (the side opposite corner `k` of face `f`): its
    /// edge, or [`NO_EDGE`].
    pub side_edge: Vec<u32>,
}

impl Pattern {
    /// Builds the pattern of the faces `faces[f]` with `active[f]` (all
    /// faces when `active` is `None`) over `n` vertices; the sides of
    /// inactive faces get [`NO_EDGE`].
    ///
    /// Every vertex index must be `< n` (the callers pass the faces of a
    /// [`TriMesh`](cqhb_mesh::TriMesh) or of an intrinsic triangulation over
    /// its vertices).
    ///
    /// # Errors
    /// [`LaplacianError::TooLarge`] beyond `u32::MAX / 3` faces (side
    /// indices are stored as `u32`).
    pub fn new(
        n: usize,
        faces: &[[u32; 3]],
        active: Option<&[bool]>,
    ) -> Result<Pattern, LaplacianError> {
        let is_active = |f: usize| active.is_none_or(|a| a[f]);
        let n_sides = 3 * faces.len();
        if n_sides >= u32::MAX as usize {
            return Err(LaplacianError::TooLarge { faces: faces.len() });
        }
        // 1. Bucket the sides by their smaller endpoint.
        let mut start = vec![0usize; n + 1];
        for (fi, f) in faces.iter().enumerate() {
            if !is_active(fi) {
                continue;
            }
            for k in 0..3 {
                let (i, j) = (f[(k + 1) % 3], f[(k + 2) % 3]);
                if i != j {
                    start[i.min(j) as usize + 1] += 1;
                }
            }
        }
        for c in 0..n {
            start[c + 1] += start[c];
        }
        let mut bucket: Vec<(u32, u32)> = vec![(0, 0); start[n]];
        let mut fill = start[..n].to_vec();
        for (fi, f) in faces.iter().enumerate() {
            if !is_active(fi) {
                continue;
            }
            for k in 0..3 {
                let (i, j) = (f[(k + 1) % 3], f[(k + 2) % 3]);
                if i != j {
                    let lo = i.min(j) as usize;
                    // `3 fi + k < n_sides < u32::MAX`.
                    bucket[fill[lo]] = (i.max(j), (3 * fi + k) as u32);
                    fill[lo] += 1;
                }
            }
        }
        drop(fill);

        // Sort each bucket by the larger endpoint, deduplicate: the edges.
        let mut side_edge = vec![NO_EDGE; n_sides];
        let mut upper: Vec<u32> = Vec::with_capacity(start[n] / 2 + 16);
        let mut first_edge = Vec::with_capacity(n + 1);
        let mut n_lower = vec![0usize; n];
        for a in 0..n {
            first_edge.push(upper.len());
            let seg = &mut bucket[start[a]..start[a + 1]];
            sort_small_by_first(seg);
            let mut last = u32::MAX;
            for &(b, s) in seg.iter() {
                if b != last {
                    upper.push(b);
                    n_lower[b as usize] += 1;
                    last = b;
                }
                // Edge indices are below n_sides < u32::MAX.
                side_edge[s as usize] = (upper.len() - 1) as u32;
            }
        }
        first_edge.push(upper.len());
        drop(bucket);
        drop(start);

        // 2. Columns: lower rows, diagonal, upper rows.
        let mut col_ptr = Vec::with_capacity(n + 1);
        let mut diag = Vec::with_capacity(n);
        col_ptr.push(0);
        for c in 0..n {
            let n_upper = first_edge[c + 1] - first_edge[c];
            diag.push(col_ptr[c] + n_lower[c]);
            col_ptr.push(col_ptr[c] + n_lower[c] + 1 + n_upper);
        }
        drop(n_lower);
        let nnz = col_ptr[n];
        let mut row_idx = vec![0usize; nnz];
        let mut lower_fill = col_ptr[..n].to_vec();
        let mut lower_pos = Vec::with_capacity(upper.len());
        for a in 0..n {
            let d = diag[a];
            row_idx[d] = a;
            let run = &upper[first_edge[a]..first_edge[a + 1]];
            for (k, &b) in run.iter().enumerate() {
                let b = b as usize;
                row_idx[d + 1 + k] = b;
                let q = lower_fill[b];
                lower_fill[b] += 1;
                row_idx[q] = a;
                lower_pos.push(q);
            }
        }
        Ok(Pattern {
            n,
            col_ptr,
            row_idx,
            diag,
            first_edge,
            lower_pos,
            side_edge,
        })
    }

    /// Number of unique edges.
    pub fn n_edges(&self) -> usize {
        self.lower_pos.len()
    }

    /// Number of stored entries.
    pub fn nnz(&self) -> usize {
        self.row_idx.len()
    }

    /// Values with this pattern from per-edge off-diagonal values and
    /// per-vertex diagonal values (`diag_val` may be shorter than `n`: the
    /// remaining diagonal entries are 0).
    pub fn values(&self, edge_val: &[f64], diag_val: &[f64]) -> Vec<f64> {
        let mut val = vec![0.0; self.nnz()];
        for a in 0..self.n {
            let (lo, hi) = (self.first_edge[a], self.first_edge[a + 1]);
            let d = self.diag[a];
            val[d + 1..d + 1 + (hi - lo)].copy_from_slice(&edge_val[lo..hi]);
        }
        for (&q, &v) in self.lower_pos.iter().zip(edge_val) {
            val[q] = v;
        }
        for (&d, &v) in self.diag.iter().zip(diag_val) {
            val[d] = v;
        }
        val
    }

    /// A faer matrix with this pattern (copied) and the values `val`.
    pub fn to_faer(&self, val: Vec<f64>) -> SparseColMat<usize, f64> {
        // The pattern is valid by construction (sorted, unique, in range),
        // so the checks of `new_checked` pass; they cost one linear scan.
        let symbolic = SymbolicSparseColMat::new_checked(
            self.n,
            self.n,
            self.col_ptr.clone(),
            None,
            self.row_idx.clone(),
        );
        SparseColMat::new(symbolic, val)
    }

    /// A faer matrix with this pattern (moved) and the values `val`.
    pub fn into_faer(self, val: Vec<f64>) -> SparseColMat<usize, f64> {
        let symbolic =
            SymbolicSparseColMat::new_checked(self.n, self.n, self.col_ptr, None, self.row_idx);
        SparseColMat::new(symbolic, val)
    }
}

/// Sorts a small slice by its first component: insertion sort, which beats
/// the general sort on the handful of sides a vertex has; long slices (a
/// vertex of very high degree) go to the standard library's sort.
fn sort_small_by_first(seg: &mut [(u32, u32)]) {
    if seg.len() > 24 {
        seg.sort_unstable_by_key(|e| e.0);
        return;
    }
    for i in 1..seg.len() {
        let x = seg[i];
        let mut j = i;
        while j > 0 && seg[j - 1].0 > x.0 {
            seg[j] = seg[j - 1];
            j -= 1;
        }
        seg[j] = x;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The edge `(a, b)` of edge index `e`, and its two positions.
    fn edge(p: &Pattern, e: usize) -> ((usize, usize), [usize; 2]) {
        let a = (0..p.n)
            .find(|&a| p.first_edge[a] <= e && e < p.first_edge[a + 1])
            .unwrap();
        let upper = p.diag[a] + 1 + (e - p.first_edge[a]);
        ((a, p.row_idx[upper]), [upper, p.lower_pos[e]])
    }

    fn check_positions(p: &Pattern, faces: &[[u32; 3]]) {
        for (f, tri) in faces.iter().enumerate() {
            for k in 0..3 {
                let (i, j) = (tri[(k + 1) % 3] as usize, tri[(k + 2) % 3] as usize);
                let e = p.side_edge[3 * f + k];
                if i == j {
                    assert_eq!(e, NO_EDGE);
                    continue;
                }
                let ((a, b), [pa, pb]) = edge(p, e as usize);
                assert_eq!((a, b), (i.min(j), i.max(j)));
                assert_eq!(p.row_idx[pa], b);
                assert!(p.col_ptr[a] <= pa && pa < p.col_ptr[a + 1]);
                assert_eq!(p.row_idx[pb], a);
                assert!(p.col_ptr[b] <= pb && pb < p.col_ptr[b + 1]);
            }
        }
        for c in 0..p.n {
            let rows = &p.row_idx[p.col_ptr[c]..p.col_ptr[c + 1]];
            assert!(rows.windows(2).all(|w| w[0] < w[1]), "column {c}: {rows:?}");
            assert_eq!(p.row_idx[p.diag[c]], c);
        }
    }

    #[test]
    fn two_triangles_pattern() {
        // 0-1-2 and 1-3-2: edges 01 02 12 13 23.
        let faces = [[0u32, 1, 2], [1, 3, 2]];
        let p = Pattern::new(4, &faces, None).unwrap();
        assert_eq!(p.col_ptr, vec![0, 3, 7, 11, 14]);
        assert_eq!(p.row_idx, vec![0, 1, 2, 0, 1, 2, 3, 0, 1, 2, 3, 1, 2, 3]);
        assert_eq!(p.diag, vec![0, 4, 9, 13]);
        assert_eq!(p.n_edges(), 5);
        assert_eq!(p.nnz(), 4 + 2 * 5);
        // Side 0 of face 0 joins 1 and 2: (row 2, col 1) at 5, (row 1, col 2) at 8.
        assert_eq!(edge(&p, p.side_edge[0] as usize), ((1, 2), [5, 8]));
        check_positions(&p, &faces);
        // Values land where they belong.
        let v = p.values(&[1.0, 2.0, 3.0, 4.0, 5.0], &[9.0; 4]);
        assert_eq!(
            v,
            vec![
                9.0, 1.0, 2.0, 1.0, 9.0, 3.0, 4.0, 2.0, 3.0, 9.0, 5.0, 4.0, 5.0, 9.0
            ]
        );
        // An inactive face leaves out its edges.
        let q = Pattern::new(4, &faces, Some(&[true, false])).unwrap();
        assert_eq!(q.n_edges(), 3);
        assert_eq!(q.side_edge[3..], [NO_EDGE; 3]);
    }

    #[test]
    fn loops_and_isolated_vertices() {
        let faces = [[0u32, 0, 1]];
        let p = Pattern::new(5, &faces, None).unwrap();
        // Only edge 0-1 (twice); vertices 2, 3, 4 keep their diagonal only.
        assert_eq!(p.col_ptr, vec![0, 2, 4, 5, 6, 7]);
        assert_eq!(p.side_edge[2], NO_EDGE);
        check_positions(&p, &faces);
        let _ = p.to_faer(vec![0.0; p.nnz()]);
    }

    #[test]
    fn high_degree_vertices_and_duplicates() {
        // A fan of 40 triangles around vertex 0, listed twice.
        let mut faces: Vec<[u32; 3]> = (1..=40u32).map(|i| [0, i, i % 40 + 1]).collect();
        faces.extend(faces.clone().iter().rev());
        let p = Pattern::new(41, &faces, None).unwrap();
        assert_eq!(p.n_edges(), 80);
        assert_eq!(p.nnz(), 41 + 160);
        check_positions(&p, &faces);
    }
}
