//! Column-slice helpers: the vector kernels run on contiguous slices (no
//! bounds-checked 2-D indexing in the inner loops).

use faer::{MatMut, MatRef};

/// Column `j` of `m` as a slice, copied only if it is not contiguous.
pub(crate) fn col(m: MatRef<'_, f64>, j: usize) -> std::borrow::Cow<'_, [f64]> {
    match m.col(j).try_as_col_major() {
        Some(c) => std::borrow::Cow::Borrowed(c.as_slice()),
        None => std::borrow::Cow::Owned((0..m.nrows()).map(|i| m[(i, j)]).collect()),
    }
}

/// Calls `f(x_j, out_j)` for every column pair.
pub(crate) fn map_cols(
    x: MatRef<'_, f64>,
    out: MatMut<'_, f64>,
    mut f: impl FnMut(&[f64], &mut [f64]),
) {
    let mut out = out;
    let n = out.nrows();
    let mut tmp = Vec::new();
    for j in 0..x.ncols() {
        let xj = col(x, j);
        let oc = out.rb_mut().col_mut(j);
        match oc.try_as_col_major_mut() {
            Some(o) => f(&xj, o.as_slice_mut()),
            None => {
                tmp.clear();
                tmp.resize(n, 0.0);
                f(&xj, &mut tmp);
                let mut oc = out.rb_mut().col_mut(j);
                for (i, v) in tmp.iter().enumerate() {
                    oc[i] = *v;
                }
            }
        }
    }
}

/// $x \cdot y$.
pub(crate) fn dot(x: &[f64], y: &[f64]) -> f64 {
    // Four accumulators: vectorizes and is deterministic.
    let mut acc = [0.0f64; 4];
    let chunks = x.len() / 4;
    for c in 0..chunks {
        for l in 0..4 {
            acc[l] += x[4 * c + l] * y[4 * c + l];
        }
    }
    let mut s = (acc[0] + acc[1]) + (acc[2] + acc[3]);
    for i in 4 * chunks..x.len() {
        s += x[i] * y[i];
    }
    s
}

use faer::prelude::ReborrowMut;
