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

    /// A coupling by corresponding **functions** instead of points: column
    /// $i$ of `functions_source` ($F$, $n_s\times q$) on shape $s$
    /// corresponds to column $i$ of `functions_target` ($G$, $n_t\times q$)
    /// on shape $t$ (region indicators, descriptors, landmark distances, …).
    /// The coupling rows are the spectral coefficients of the functions,
    /// `rows_source` $= F^\top D_s\bar\Phi_s$ ($q\times k'_s$) and
    /// `rows_target` $= G^\top D_t\bar\Phi_t$, so the term is
    /// $\mu\lVert(F^\top D_s\bar\Phi_s A_s - G^\top D_t\bar\Phi_t A_t)V\rVert_F^2$:
    /// the coefficients of corresponding functions agree in the coupled
    /// bases. A point coupling is the special case of delta functions
    /// $f = e_v / d_v$ (diagonal mass), whose coefficients are the rows of
    /// $\bar\Phi$ at $v$; indicator functions $f = e_v$ give those rows
    /// times $d_v$.
    ///
    /// # Errors
    ///
    /// [`JointError::FunctionInput`], naming the coupling's shapes and the
    /// side, when the eigenvectors, the mass and the functions of a side
    /// disagree in their number of vertices, when the two sides have
    /// different numbers of functions $q$ (or none), or on a non-finite
    /// entry.
    #[allow(clippy::too_many_arguments)]
    pub fn from_functions(
        source: usize,
        target: usize,
        evecs_source: faer::MatRef<'_, f64>,
        mass_source: Mass<'_>,
        functions_source: faer::MatRef<'_, f64>,
        evecs_target: faer::MatRef<'_, f64>,
        mass_target: Mass<'_>,
        functions_target: faer::MatRef<'_, f64>,
    ) -> Result<Self, JointError> {
        let fail = |side, what: String| JointError::FunctionInput {
            source_shape: source,
            target_shape: target,
            side,
            shape: if side == Side::Source { source } else { target },
            what,
        };
        if functions_source.ncols() != functions_target.ncols() {
            return Err(fail(
                Side::Target,
                format!(
                    "{} functions, the source side has {}",
                    functions_target.ncols(),
                    functions_source.ncols()
                ),
            ));
        }
        if functions_source.ncols() == 0 {
            return Err(fail(Side::Source, "no functions".into()));
        }
        let rows_source = spectral_coefficients(evecs_source, mass_source, functions_source)
            .map_err(|what| fail(Side::Source, what))?;
        let rows_target = spectral_coefficients(evecs_target, mass_target, functions_target)
            .map_err(|what| fail(Side::Target, what))?;
        Ok(Self::new(source, target, rows_source, rows_target))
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

/// The mass matrix $D$ of a shape, for [`Coupling::from_functions`].
#[derive(Clone, Copy, Debug)]
pub enum Mass<'a> {
    /// A lumped (diagonal) mass: $D = \operatorname{diag}(d)$, one entry per vertex.
    Diagonal(&'a [f64]),
    /// A general sparse symmetric mass matrix ($n\times n$, both triangles
    /// stored, e.g. the consistent FEM mass).
    Sparse(faer::sparse::SparseColMatRef<'a, usize, f64>),
}

impl Mass<'_> {
    /// $n$, the number of vertices.
    pub fn dim(&self) -> usize {
        match self {
            Mass::Diagonal(d) => d.len(),
            Mass::Sparse(m) => m.nrows(),
        }
    }

    /// $DX$.
    fn apply(&self, x: faer::MatRef<'_, f64>) -> Result<Mat<f64>, String> {
        match *self {
            Mass::Diagonal(d) => {
                if let Some(i) = d.iter().position(|v| !v.is_finite()) {
                    return Err(format!("mass entry {i} is not finite"));
                }
                Ok(Mat::from_fn(x.nrows(), x.ncols(), |i, j| d[i] * x[(i, j)]))
            }
            Mass::Sparse(m) => {
                if m.nrows() != m.ncols() {
                    return Err(format!("mass is {} x {}, not square", m.nrows(), m.ncols()));
                }
                let mut out = Mat::<f64>::zeros(x.nrows(), x.ncols());
                for c in 0..m.ncols() {
                    let rows = m.symbolic().row_idx_of_col_raw(c);
                    let vals = m.val_of_col(c);
                    for (&r, &v) in rows.iter().zip(vals) {
                        if !v.is_finite() {
                            return Err(format!("mass entry ({r}, {c}) is not finite"));
                        }
                        for j in 0..x.ncols() {
                            out[(r, j)] += v * x[(c, j)];
                        }
                    }
                }
                Ok(out)
            }
        }
    }
}

/// $F^\top D\bar\Phi$, after checking the dimensions and finiteness.
fn spectral_coefficients(
    evecs: faer::MatRef<'_, f64>,
    mass: Mass<'_>,
    functions: faer::MatRef<'_, f64>,
) -> Result<Mat<f64>, String> {
    let n = evecs.nrows();
    if mass.dim() != n {
        return Err(format!(
            "mass has {} vertices, the eigenvectors {n}",
            mass.dim()
        ));
    }
    if functions.nrows() != n {
        return Err(format!(
            "functions have {} rows, the eigenvectors {n}",
            functions.nrows()
        ));
    }
    for (what, m) in [("eigenvector", evecs), ("function", functions)] {
        for j in 0..m.ncols() {
            if let Some(i) = (0..n).find(|&i| !m[(i, j)].is_finite()) {
                return Err(format!("{what} entry ({i}, {j}) is not finite"));
            }
        }
    }
    // (DF)ᵀΦ̄ = FᵀDΦ̄ for symmetric D; DF is the smaller product when q < k'.
    let df = mass.apply(functions)?;
    Ok(crate::kernels::linalg::tmul(df.as_ref(), evecs))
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
                // One SIMD pass per column; the scan below only on failure.
                if crate::kernels::vector::all_finite(rows.col_as_slice(col)) {
                    continue;
                }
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
