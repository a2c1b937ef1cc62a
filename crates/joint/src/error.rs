//! The error type of the coupled-basis API.

use faer::Mat;

use crate::coupled::CoupleInfo;
use crate::optimize::OptimizeError;

/// Which side of a [`Coupling`](crate::Coupling) an error refers to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    /// `rows_source` ($P\bar\Phi_s$).
    Source,
    /// `rows_target` ($Q\bar\Phi_t$).
    Target,
}

/// Errors of [`couple`](crate::couple) and the functions around it.
///
/// Shapes and couplings are named by their index in the input slices.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum JointError {
    /// No shapes were given.
    #[error("no shapes given")]
    NoShapes,
    /// A parameter is out of range.
    #[error("invalid parameter: {0}")]
    InvalidParams(&'static str),
    /// A shape has fewer eigenvalues than coupled functions requested.
    #[error("shape {shape}: k = {k} coupled functions need k' >= k eigenpairs, got k' = {k_prime}")]
    TooFewEigenvalues {
        /// Shape index.
        shape: usize,
        /// Requested $k$.
        k: usize,
        /// Available $k'$.
        k_prime: usize,
    },
    /// An eigenvalue is NaN or infinite.
    #[error("shape {shape}: eigenvalue {index} is not finite ({value})")]
    NonFiniteEigenvalue {
        /// Shape index.
        shape: usize,
        /// Eigenvalue index.
        index: usize,
        /// The value.
        value: f64,
    },
    /// All eigenvalues of a shape are zero, so they cannot be normalized.
    #[error("shape {shape}: all eigenvalues are zero; use EigenvalueScaling::Raw")]
    ZeroSpectrum {
        /// Shape index.
        shape: usize,
    },
    /// A coupling names a shape that does not exist.
    #[error("coupling {coupling}: shape index {shape} out of range (have {n_shapes} shapes)")]
    ShapeIndex {
        /// Coupling index.
        coupling: usize,
        /// The offending shape index.
        shape: usize,
        /// Number of shapes.
        n_shapes: usize,
    },
    /// A coupling joins a shape to itself.
    #[error("coupling {coupling}: couples shape {shape} with itself")]
    SelfCoupling {
        /// Coupling index.
        coupling: usize,
        /// Shape index.
        shape: usize,
    },
    /// The rows of a coupling do not have the shape's $k'$ columns.
    #[error("coupling {coupling}: {side:?} rows have {got} columns, the shape has k' = {expected}")]
    CouplingColumns {
        /// Coupling index.
        coupling: usize,
        /// Which side.
        side: Side,
        /// $k'$ of the shape.
        expected: usize,
        /// Columns given.
        got: usize,
    },
    /// The two sides of a coupling have different numbers of points.
    #[error("coupling {coupling}: {source_rows} source rows but {target_rows} target rows")]
    CouplingRows {
        /// Coupling index.
        coupling: usize,
        /// Rows of `rows_source`.
        source_rows: usize,
        /// Rows of `rows_target`.
        target_rows: usize,
    },
    /// A coupling has no points.
    #[error("coupling {coupling}: no corresponding points")]
    EmptyCoupling {
        /// Coupling index.
        coupling: usize,
    },
    /// A coupling matrix entry is NaN or infinite.
    #[error("coupling {coupling}: {side:?} entry ({row}, {col}) is not finite")]
    NonFiniteCoupling {
        /// Coupling index.
        coupling: usize,
        /// Which side.
        side: Side,
        /// Row (correspondence index).
        row: usize,
        /// Column (eigenvector index).
        col: usize,
    },
    /// Frequency weights of the wrong length, or negative / non-finite.
    #[error("coupling {coupling}: weights must be k = {k} finite non-negative values ({reason})")]
    BadWeights {
        /// Coupling index.
        coupling: usize,
        /// $k$.
        k: usize,
        /// What is wrong.
        reason: &'static str,
    },
    /// The coupled functions vanish at all corresponding points, so the
    /// coupling term cannot be normalized.
    #[error(
        "coupling {coupling}: eigenvector rows (weighted) are all zero; use CouplingScaling::Raw"
    )]
    ZeroCouplingEnergy {
        /// Coupling index.
        coupling: usize,
    },
    /// Bad input to [`Coupling::from_functions`](crate::Coupling::from_functions):
    /// a dimension mismatch or a non-finite entry, on one side of the
    /// coupling `source` → `target`.
    #[error(
        "function coupling {source_shape} -> {target_shape}, {side:?} side (shape {shape}): {what}"
    )]
    FunctionInput {
        /// The coupling's source shape.
        source_shape: usize,
        /// The coupling's target shape.
        target_shape: usize,
        /// Which side is wrong.
        side: Side,
        /// The shape of that side.
        shape: usize,
        /// What is wrong.
        what: String,
    },
    /// A given starting point has the wrong number or shape of matrices.
    #[error("starting point: expected {expected} matrices of shape k' x k; {reason}")]
    BadStart {
        /// Number of shapes.
        expected: usize,
        /// What is wrong.
        reason: String,
    },
    /// An SVD did not converge.
    #[error("SVD did not converge ({context})")]
    SvdFailed {
        /// Where.
        context: &'static str,
    },
    /// The optimizer failed before iterating (bad parameters or start).
    #[error(transparent)]
    Optimize(OptimizeError),
    /// The optimizer stopped without converging; carries the best point
    /// (one $k'_s \times k$ matrix per shape) and the diagnostics.
    #[error(
        "coupled optimization did not converge ({:?}) after {} iterations: gradient norm {:e} > {:e}",
        info.optimizer.stop_reason, info.optimizer.iterations,
        info.optimizer.final_gradient_norm, info.optimizer.gradient_tolerance
    )]
    NotConverged {
        /// Best point found.
        best: Vec<Mat<f64>>,
        /// Diagnostics.
        info: Box<CoupleInfo>,
    },
}
