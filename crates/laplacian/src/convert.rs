//! Conversions between faer's and sprs' compressed sparse column matrices,
//! for interchange with crates that speak sprs. Both store the same three
//! arrays (column pointers, row indices, values), so a conversion is a copy
//! of those arrays, or a move for the `into_` variant.

use faer::sparse::{SparseColMat, SparseColMatRef, SymbolicSparseColMat};

use crate::error::LaplacianError;

/// A copy of `m` as an sprs CSC matrix.
pub fn to_sprs(m: SparseColMatRef<'_, usize, f64>) -> sprs::CsMat<f64> {
    let (nrows, ncols) = (m.nrows(), m.ncols());
    let mut indptr = Vec::with_capacity(ncols + 1);
    let mut indices = Vec::with_capacity(m.compute_nnz());
    let mut data = Vec::with_capacity(m.compute_nnz());
    indptr.push(0);
    for c in 0..ncols {
        indices.extend_from_slice(m.row_idx_of_col_raw(c));
        data.extend_from_slice(m.val_of_col(c));
        indptr.push(indices.len());
    }
    csc_or_copy(nrows, ncols, indptr, indices, data)
}

/// `m` as an sprs CSC matrix, moving its arrays when it has no per-column
/// counts (always true of the matrices this crate makes).
pub fn into_sprs(m: SparseColMat<usize, f64>) -> sprs::CsMat<f64> {
    if m.symbolic().col_nnz().is_some() {
        return to_sprs(m.as_ref());
    }
    let (symbolic, data) = m.into_parts();
    let (nrows, ncols, indptr, _, indices) = symbolic.into_parts();
    csc_or_copy(nrows, ncols, indptr, indices, data)
}

fn csc_or_copy(
    nrows: usize,
    ncols: usize,
    indptr: Vec<usize>,
    indices: Vec<usize>,
    data: Vec<f64>,
) -> sprs::CsMat<f64> {
    // faer's invariants (sorted, unique, in-range row indices; monotone
    // pointers) are sprs' invariants, so this never fails; should sprs ever
    // disagree, build through its triplet path instead of panicking.
    match sprs::CsMat::try_new_csc((nrows, ncols), indptr, indices, data) {
        Ok(m) => m,
        Err((indptr, indices, data, _)) => {
            let mut tri = sprs::TriMat::new((nrows, ncols));
            for c in 0..ncols {
                for k in indptr[c]..indptr[c + 1] {
                    tri.add_triplet(indices[k], c, data[k]);
                }
            }
            tri.to_csc()
        }
    }
}

/// `m` (CSC or CSR) as a faer CSC matrix.
///
/// # Errors
/// [`LaplacianError::InvalidMatrix`] if a value is not finite.
pub fn from_sprs(m: &sprs::CsMat<f64>) -> Result<SparseColMat<usize, f64>, LaplacianError> {
    let csc;
    let m = if m.is_csc() {
        m
    } else {
        csc = m.to_csc();
        &csc
    };
    let (nrows, ncols) = m.shape();
    let indptr = m.proper_indptr().into_owned();
    let indices = m.indices().to_vec();
    let data = m.data().to_vec();
    checked_csc(nrows, ncols, indptr, indices, data)
}

/// A faer matrix from CSC arrays (`col_ptr` of length `ncols + 1`, row
/// indices strictly increasing within each column) after checking every
/// invariant faer's constructor asserts, so that it cannot panic, and that
/// every value is finite.
///
/// # Errors
/// [`LaplacianError::InvalidMatrix`] naming the first violation.
pub fn checked_csc(
    nrows: usize,
    ncols: usize,
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    val: Vec<f64>,
) -> Result<SparseColMat<usize, f64>, LaplacianError> {
    let bad = |m: String| Err(LaplacianError::InvalidMatrix(m));
    if col_ptr.len() != ncols + 1 || col_ptr.first() != Some(&0) {
        return bad(format!(
            "{} column pointers for {ncols} columns",
            col_ptr.len()
        ));
    }
    if col_ptr[ncols] != row_idx.len() || row_idx.len() != val.len() {
        return bad("column pointers, row indices and values disagree in length".into());
    }
    for c in 0..ncols {
        let (lo, hi) = (col_ptr[c], col_ptr[c + 1]);
        if lo > hi || hi > row_idx.len() {
            return bad(format!("column pointers decrease at column {c}"));
        }
        let rows = &row_idx[lo..hi];
        for w in rows.windows(2) {
            if w[0] >= w[1] {
                return bad(format!(
                    "row indices of column {c} are not strictly increasing"
                ));
            }
        }
        if let Some(&r) = rows.last()
            && r >= nrows
        {
            return bad(format!("row index {r} out of range in column {c}"));
        }
    }
    if let Some(k) = val.iter().position(|v| !v.is_finite()) {
        return bad(format!("value {} at position {k} is not finite", val[k]));
    }
    let symbolic = SymbolicSparseColMat::new_checked(nrows, ncols, col_ptr, None, row_idx);
    Ok(SparseColMat::new(symbolic, val))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_through_sprs() {
        let m = checked_csc(3, 2, vec![0, 2, 3], vec![0, 2, 1], vec![1.0, -2.0, 0.5]).unwrap();
        let s = to_sprs(m.as_ref());
        assert_eq!(s.shape(), (3, 2));
        assert_eq!(s.get(2, 0), Some(&-2.0));
        let back = from_sprs(&s).unwrap();
        assert_eq!(back.val(), m.val());
        let moved = into_sprs(back);
        assert_eq!(moved, s);
        let csr = s.to_csr();
        assert_eq!(from_sprs(&csr).unwrap().val(), m.val());
    }

    #[test]
    fn invalid_arrays_are_errors_not_panics() {
        assert!(checked_csc(2, 1, vec![0, 2], vec![1, 0], vec![1.0, 1.0]).is_err());
        assert!(checked_csc(2, 1, vec![0, 1], vec![2], vec![1.0]).is_err());
        assert!(checked_csc(2, 1, vec![0, 1], vec![0], vec![f64::NAN]).is_err());
        assert!(checked_csc(2, 2, vec![0, 1], vec![0], vec![1.0]).is_err());
        assert!(checked_csc(2, 1, vec![0, 3], vec![0], vec![1.0]).is_err());
    }
}
