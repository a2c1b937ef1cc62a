//! The mass matrix $D$: barycentric lumped (the paper's), mixed Voronoi, or
//! the consistent FEM mass. Units: length². Every kind has
//! $\mathbf 1^\top D \mathbf 1 = \sum_t A_t$.

use faer::sparse::SparseColMat;

use crate::cotan::FaceGeometry;
use crate::params::MassKind;
use crate::pattern::{NO_EDGE, Pattern};

/// A mass matrix, diagonal (lumped) or sparse (consistent).
///
/// For the generalized eigenproblem $W \phi = \lambda D \phi$: a diagonal
/// mass makes $D^{-1/2} W D^{-1/2}$ and $D^{-1}$ free; a full mass is
/// stored with *exactly* the pattern of the stiffness matrix it was
/// assembled with (same column pointers and row indices), so
/// $W - \sigma D$ is an entrywise combination of the two value arrays (see
/// [`Laplacian::shifted`](crate::Laplacian::shifted)).
#[derive(Debug, Clone)]
pub enum Mass {
    /// $D = \operatorname{diag}(d)$, $d_i \ge 0$ ([`MassKind::Barycentric`], [`MassKind::Voronoi`]).
    Diagonal(Vec<f64>),
    /// The consistent mass ([`MassKind::Full`]), symmetric positive
    /// semi-definite, both triangles stored.
    Full(SparseColMat<usize, f64>),
}

impl Mass {
    /// Number of rows (and columns), the number of vertices.
    pub fn n(&self) -> usize {
        match self {
            Mass::Diagonal(d) => d.len(),
            Mass::Full(m) => m.nrows(),
        }
    }

    /// The diagonal, when the mass is lumped.
    pub fn diagonal(&self) -> Option<&[f64]> {
        match self {
            Mass::Diagonal(d) => Some(d),
            Mass::Full(_) => None,
        }
    }

    /// Whether the mass is diagonal (lumped).
    pub fn is_diagonal(&self) -> bool {
        matches!(self, Mass::Diagonal(_))
    }

    /// $\mathbf 1^\top D \mathbf 1$, the total area of the metric (length²).
    pub fn total(&self) -> f64 {
        match self {
            Mass::Diagonal(d) => d.iter().sum(),
            Mass::Full(m) => m.val().iter().sum(),
        }
    }

    /// The row sums $D \mathbf 1$: the diagonal itself for a lumped mass, the
    /// barycentric masses for the full one.
    pub fn lumped(&self) -> Vec<f64> {
        match self {
            Mass::Diagonal(d) => d.clone(),
            Mass::Full(m) => {
                let mut out = vec![0.0; m.ncols()];
                for (c, o) in out.iter_mut().enumerate() {
                    *o = m.val_of_col(c).iter().sum();
                }
                out
            }
        }
    }

    /// $y = D x$.
    ///
    /// # Panics
    /// If `x.len() != self.n()`.
    pub fn apply(&self, x: &[f64]) -> Vec<f64> {
        assert_eq!(x.len(), self.n(), "Mass::apply: vector length");
        match self {
            Mass::Diagonal(d) => d.iter().zip(x).map(|(a, b)| a * b).collect(),
            Mass::Full(m) => {
                // Symmetric: (D x)_i = Σ_j D_ji x_j, one column at a time.
                (0..m.ncols())
                    .map(|c| {
                        m.row_idx_of_col_raw(c)
                            .iter()
                            .zip(m.val_of_col(c))
                            .map(|(r, v)| v * x[*r])
                            .sum()
                    })
                    .collect()
            }
        }
    }

    /// $D$ as a faer sparse matrix (a diagonal mass gives a diagonal
    /// pattern with `n` entries).
    pub fn to_sparse(&self) -> SparseColMat<usize, f64> {
        match self {
            Mass::Full(m) => m.clone(),
            Mass::Diagonal(d) => {
                let n = d.len();
                let symbolic = faer::sparse::SymbolicSparseColMat::new_checked(
                    n,
                    n,
                    (0..=n).collect(),
                    None,
                    (0..n).collect(),
                );
                SparseColMat::new(symbolic, d.clone())
            }
        }
    }
}

/// The three corner masses of one face under the mixed Voronoi rule.
#[inline]
pub(crate) fn voronoi_corners(g: &FaceGeometry) -> [f64; 3] {
    let a = g.area;
    for k in 0..3 {
        if g.cot[k] < 0.0 {
            let mut out = [0.25 * a; 3];
            out[k] = 0.5 * a;
            return out;
        }
    }
    // Corner k is met by the edges opposite corners k+1 and k+2; each
    // contributes ℓ² cot(opposite angle) / 8.
    let part = |k: usize| g.sq_len[k] * g.cot[k];
    let (p0, p1, p2) = (part(0), part(1), part(2));
    [0.125 * (p1 + p2), 0.125 * (p2 + p0), 0.125 * (p0 + p1)]
}

/// Accumulates a mass matrix face by face.
#[derive(Debug)]
pub(crate) enum MassAccumulator {
    /// Barycentric: a third of the face's area to each corner.
    Barycentric(Vec<f64>),
    /// Mixed Voronoi corner areas.
    Voronoi(Vec<f64>),
    /// Consistent: $A/12$ per edge of the face, $A/6$ per corner.
    Full {
        /// Off-diagonal value per edge of the pattern.
        edge: Vec<f64>,
        /// Diagonal value per vertex.
        diag: Vec<f64>,
    },
}

impl MassAccumulator {
    /// An empty accumulator of `kind` for `pattern`.
    pub fn new(kind: MassKind, pattern: &Pattern) -> Self {
        let n = pattern.n;
        match kind {
            MassKind::Barycentric => MassAccumulator::Barycentric(vec![0.0; n]),
            MassKind::Voronoi => MassAccumulator::Voronoi(vec![0.0; n]),
            MassKind::Full => MassAccumulator::Full {
                edge: vec![0.0; pattern.n_edges()],
                diag: vec![0.0; n],
            },
        }
    }

    /// Adds the face with vertices `tri`, sides `sides` (edge indices of the
    /// pattern, [`NO_EDGE`] for a side joining a vertex to itself) and
    /// geometry `g`.
    #[inline]
    pub fn add_face(&mut self, tri: &[u32; 3], sides: &[u32], g: &FaceGeometry) {
        match self {
            MassAccumulator::Barycentric(d) => {
                let third = g.area / 3.0;
                for &v in tri {
                    d[v as usize] += third;
                }
            }
            MassAccumulator::Voronoi(d) => {
                let m = voronoi_corners(g);
                for k in 0..3 {
                    d[tri[k] as usize] += m[k];
                }
            }
            MassAccumulator::Full { edge, diag } => {
                let sixth = g.area / 6.0;
                let twelfth = g.area / 12.0;
                for k in 0..3 {
                    diag[tri[k] as usize] += sixth;
                    let e = sides[k];
                    if e == NO_EDGE {
                        // A side from a vertex to itself: both of its corner
                        // pairs are that vertex's diagonal.
                        diag[tri[(k + 1) % 3] as usize] += 2.0 * twelfth;
                    } else {
                        edge[e as usize] += twelfth;
                    }
                }
            }
        }
    }

    /// The mass matrix; a full one in (a copy of) `pattern`.
    pub fn finish(self, pattern: &Pattern) -> Mass {
        match self {
            MassAccumulator::Barycentric(d) | MassAccumulator::Voronoi(d) => Mass::Diagonal(d),
            MassAccumulator::Full { edge, diag } => {
                Mass::Full(pattern.to_faer(pattern.values(&edge, &diag)))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn voronoi_of_an_acute_triangle_by_hand() {
        // (0,0), (2,0), (1,2): cotangents 1/2, 1/2, 3/4; area 2; the
        // circumcentre (1, 3/4) cuts the Voronoi region of the apex to 0.625.
        let g = FaceGeometry::from_positions([[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [1.0, 2.0, 0.0]]);
        let m = voronoi_corners(&g);
        let expected = [0.6875, 0.6875, 0.625];
        for k in 0..3 {
            assert!((m[k] - expected[k]).abs() < 1e-15, "{m:?}");
        }
    }

    #[test]
    fn voronoi_of_an_obtuse_triangle_by_hand() {
        // Obtuse at corner 2: (0,0), (4,0), (1,1), area 2.
        let g = FaceGeometry::from_positions([[0.0, 0.0, 0.0], [4.0, 0.0, 0.0], [1.0, 1.0, 0.0]]);
        assert_eq!(voronoi_corners(&g), [0.5, 0.5, 1.0]);
    }

    #[test]
    fn voronoi_rules_agree_on_a_right_triangle() {
        let g = FaceGeometry::from_positions([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]);
        assert_eq!(voronoi_corners(&g), [0.25, 0.125, 0.125]);
    }

    #[test]
    fn diagonal_mass_to_sparse_and_apply() {
        let m = Mass::Diagonal(vec![1.0, 2.0, 3.0]);
        let s = m.to_sparse();
        assert_eq!(s.compute_nnz(), 3);
        assert_eq!(m.apply(&[1.0, 1.0, 2.0]), vec![1.0, 2.0, 6.0]);
        assert_eq!(m.total(), 6.0);
        assert_eq!(m.lumped(), vec![1.0, 2.0, 3.0]);
        assert!(m.is_diagonal());
    }
}
