//! The plain data the coupled problem is built from.

use faer::Mat;

use crate::error::{JointError, Side};

/// The spectrum of one shape: the first $k'$ eigenvalues
/// $\bar\Lambda = \operatorname{diag}(\lambda_1, \dots, \lambda_{k'})$ of
/// $W\phi = \lambda D\phi$ (ascending, $\lambda \ge 0$ for the positive
/// semi-definite cotangent stiffness $W$; units $1/\text{length}^2$).
///
/// The eigenvectors $\bar\Phi$ ($n \times k'$, $\bar\Phi^\top D\bar\Phi = I$)
/// are not needed: the problem sees them only through their rows at the
/// corresponding points ([`Coupling`]).
#[derive(Clone, Debug, PartialEq)]
pub struct ShapeSpectrum {
    /// $\lambda_1, \dots, \lambda_{k'}$, ascending.
    pub evals: Vec<f64>,
}

impl ShapeSpectrum {
    /// A spectrum from its eigenvalues.
    pub fn new(evals: Vec<f64>) -> Self {
        Self { evals }
    }

    /// $k'$.
    pub fn k_prime(&self) -> usize {
        self.evals.len()
    }
}

/// Correspondences between shape `source` ($s$) and shape `target` ($t$):
/// the coupling term $\mu\lVert (P\bar\Phi_s A_s - Q\bar\Phi_t A_t)V\rVert_F^2$
/// of eq. 10.
///
/// Row $i$ of `rows_source` is the row of the eigenvector matrix
/// $\bar\Phi_s$ at the $i$-th corresponding vertex of shape $s$
/// ($P\bar\Phi_s$, $l \times k'_s$); row $i$ of `rows_target` the row of
/// $\bar\Phi_t$ at its partner ($Q\bar\Phi_t$, $l \times k'_t$).
#[derive(Clone, Debug, PartialEq)]
pub struct Coupling {
    /// Index of shape $s$.
    pub source: usize,
    /// Index of shape $t$.
    pub target: usize,
    /// $P\bar\Phi_s$, $l \times k'_s$.
    pub rows_source: Mat<f64>,
    /// $Q\bar\Phi_t$, $l \times k'_t$.
    pub rows_target: Mat<f64>,
    /// Frequency weights $v_1, \dots, v_k$ of $V = \operatorname{diag}(v)$
    /// (non-negative, typically decreasing); `None` is $V = I$.
    pub weights: Option<Vec<f64>>,
}

impl Coupling {
    /// A coupling with $V = I$.
    pub fn new(source: usize, target: usize, rows_source: Mat<f64>, rows_target: Mat<f64>) -> Self {
        Self {
            source,
            target,
            rows_source,
            rows_target,
            weights: None,
        }
    }

    /// Picks the rows of full eigenvector matrices at corresponding vertex
    /// indices: `rows_source` row $i$ = row `points_source[i]` of `evecs_source`.
    ///
    /// # Errors
    ///
    /// [`JointError::InvalidParams`] when the index lists differ in length
    /// or an index is out of range.
    pub fn from_correspondences(
        source: usize,
        target: usize,
        evecs_source: faer::MatRef<'_, f64>,
        points_source: &[usize],
        evecs_target: faer::MatRef<'_, f64>,
        points_target: &[usize],
    ) -> Result<Self, JointError> {
        if points_source.len() != points_target.len() {
            return Err(JointError::InvalidParams(
                "correspondence index lists differ in length",
            ));
        }
        if points_source.iter().any(|&i| i >= evecs_source.nrows())
            || points_target.iter().any(|&i| i >= evecs_target.nrows())
        {
            return Err(JointError::InvalidParams(
                "correspondence vertex index out of range",
            ));
        }
        let rs = Mat::from_fn(points_source.len(), evecs_source.ncols(), |i, j| {
            evecs_source[(points_source[i], j)]
        });
        let rt = Mat::from_fn(points_target.len(), evecs_target.ncols(), |i, j| {
            evecs_target[(points_target[i], j)]
        });
        Ok(Self::new(source, target, rs, rt))
    }

    /// The number of corresponding points $l$.
    pub fn len(&self) -> usize {
        self.rows_source.nrows()
    }

    /// Whether there are no corresponding points.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// Checks shapes and couplings against each other and $k$.
pub(crate) fn validate(
    shapes: &[ShapeSpectrum],
    couplings: &[Coupling],
    k: usize,
) -> Result<(), JointError> {
    if shapes.is_empty() {
        return Err(JointError::NoShapes);
    }
    if k == 0 {
        return Err(JointError::InvalidParams("k must be positive"));
    }
    for (shape, s) in shapes.iter().enumerate() {
        if s.k_prime() < k {
            return Err(JointError::TooFewEigenvalues {
                shape,
                k,
                k_prime: s.k_prime(),
            });
        }
        if let Some((index, &value)) = s.evals.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(JointError::NonFiniteEigenvalue {
                shape,
                index,
                value,
            });
        }
    }
    let n_shapes = shapes.len();
    for (coupling, c) in couplings.iter().enumerate() {
        for shape in [c.source, c.target] {
            if shape >= n_shapes {
                return Err(JointError::ShapeIndex {
                    coupling,
                    shape,
                    n_shapes,
                });
            }
        }
        if c.source == c.target {
            return Err(JointError::SelfCoupling {
                coupling,
                shape: c.source,
            });
        }
        for (side, rows, shape) in [
            (Side::Source, &c.rows_source, c.source),
            (Side::Target, &c.rows_target, c.target),
        ] {
            let expected = shapes[shape].k_prime();
            if rows.ncols() != expected {
                return Err(JointError::CouplingColumns {
                    coupling,
                    side,
                    expected,
                    got: rows.ncols(),
                });
            }
            for col in 0..rows.ncols() {
                for row in 0..rows.nrows() {
                    if !rows[(row, col)].is_finite() {
                        return Err(JointError::NonFiniteCoupling {
                            coupling,
                            side,
                            row,
                            col,
                        });
                    }
                }
            }
        }
        if c.rows_source.nrows() != c.rows_target.nrows() {
            return Err(JointError::CouplingRows {
                coupling,
                source_rows: c.rows_source.nrows(),
                target_rows: c.rows_target.nrows(),
            });
        }
        if c.is_empty() {
            return Err(JointError::EmptyCoupling { coupling });
        }
        if let Some(w) = &c.weights {
            if w.len() != k {
                return Err(JointError::BadWeights {
                    coupling,
                    k,
                    reason: "wrong length",
                });
            }
            if w.iter().any(|v| !(v.is_finite() && *v >= 0.0)) {
                return Err(JointError::BadWeights {
                    coupling,
                    k,
                    reason: "negative or non-finite value",
                });
            }
        }
    }
    Ok(())
}
