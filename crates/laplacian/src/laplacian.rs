//! The pair $(W, D)$ returned by [`assemble`](crate::assemble).

use faer::sparse::SparseColMat;

use crate::error::LaplacianError;
use crate::mass::Mass;

/// The cotangent stiffness $W$ and the mass $D$ of a mesh.
///
/// - `stiffness`: $W$, $n \times n$, symmetric positive semi-definite,
///   $W \mathbf 1 = 0$, $w_{ij} = -\frac12(\cot\alpha_{ij} + \cot\beta_{ij})$.
///   Both triangles and every diagonal entry are stored (the diagonal even
///   where it is zero), row indices sorted within each column. Unitless:
///   invariant under uniform scaling of the mesh. It is the *weak*
///   (integrated) Laplacian: pointwise values in, integrated values out.
///   libigl's `cotmatrix` is $-W$.
/// - `mass`: $D$, in length², diagonal or (for [`MassKind::Full`](crate::MassKind::Full))
///   sparse with exactly the pattern of $W$.
///
/// The strong form is $L = D^{-1} W$; the harmonic basis solves
/// $W \Phi = D \Phi \Lambda$, $\Phi^\top D \Phi = I$, with eigenvalues in
/// 1/length².
#[derive(Debug, Clone)]
pub struct Laplacian {
    /// The stiffness matrix $W$.
    pub stiffness: SparseColMat<usize, f64>,
    /// The mass matrix $D$.
    pub mass: Mass,
}

impl Laplacian {
    /// Number of vertices $n$.
    pub fn n(&self) -> usize {
        self.stiffness.nrows()
    }

    /// $W - \sigma D$ in the pattern of $W$: the matrix a shift-invert
    /// eigensolver factors (for $\sigma < 0$ it is symmetric positive
    /// definite on a connected mesh with positive masses).
    ///
    /// # Errors
    /// [`LaplacianError::InvalidMatrix`] when the fields were replaced by
    /// matrices that break the documented invariants (a missing diagonal
    /// entry in $W$, a full mass with another pattern, other sizes).
    pub fn shifted(&self, sigma: f64) -> Result<SparseColMat<usize, f64>, LaplacianError> {
        let w = &self.stiffness;
        let n = w.ncols();
        if w.nrows() != n || self.mass.n() != n {
            return Err(LaplacianError::InvalidMatrix(format!(
                "W is {}×{} but D has {} rows",
                w.nrows(),
                n,
                self.mass.n()
            )));
        }
        let mut out = w.clone();
        match &self.mass {
            Mass::Diagonal(d) => {
                let (symbolic, val) = out.parts_mut();
                for (c, &dc) in d.iter().enumerate() {
                    let start = symbolic.col_ptr()[c];
                    let rows = symbolic.row_idx_of_col_raw(c);
                    let k = rows.binary_search(&c).map_err(|_| {
                        LaplacianError::InvalidMatrix(format!(
                            "W has no stored diagonal entry in column {c}"
                        ))
                    })?;
                    val[start + k] -= sigma * dc;
                }
            }
            Mass::Full(m) => {
                let same = m.nrows() == n
                    && m.symbolic().col_ptr() == w.symbolic().col_ptr()
                    && m.symbolic().row_idx() == w.symbolic().row_idx()
                    && m.symbolic().col_nnz().is_none()
                    && w.symbolic().col_nnz().is_none();
                if !same {
                    return Err(LaplacianError::InvalidMatrix(
                        "the full mass matrix does not have the pattern of W".into(),
                    ));
                }
                let (_, val) = out.parts_mut();
                for (v, mv) in val.iter_mut().zip(m.val()) {
                    *v -= sigma * mv;
                }
            }
        }
        Ok(out)
    }
}
