//! The error type of the applications.

use thiserror::Error;

/// Everything that can go wrong in [`crate`]: the wrapped errors of the
/// layers below, and inconsistent inputs named by shape and element.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum AppsError {
    /// Invalid mesh or correspondence data.
    #[error(transparent)]
    Mesh(#[from] cqhb_mesh::MeshError),
    /// A synthetic shape could not be generated.
    #[error(transparent)]
    Synthetic(#[from] cqhb_mesh::synthetic::SyntheticError),
    /// Laplacian assembly failed.
    #[error("shape {shape}: Laplacian: {source}")]
    Laplacian {
        /// Index of the shape.
        shape: usize,
        /// The cause.
        source: cqhb_laplacian::LaplacianError,
    },
    /// The eigensolve failed.
    #[error("shape {shape}: eigensolve: {source}")]
    Eigen {
        /// Index of the shape.
        shape: usize,
        /// The cause.
        source: cqhb_lanczos::EigenError,
    },
    /// The joint diagonalization failed.
    #[error(transparent)]
    Joint(#[from] cqhb_joint::JointError),
    /// A correspondence names a vertex past the end of its shape.
    #[error(
        "correspondence {pair} of coupling {coupling}: vertex {vertex} is past the end of shape {shape} ({n_vertices} vertices)"
    )]
    VertexOutOfRange {
        /// Index of the coupling.
        coupling: usize,
        /// Row of the correspondence.
        pair: usize,
        /// Index of the shape.
        shape: usize,
        /// The offending vertex.
        vertex: usize,
        /// Vertices of the shape.
        n_vertices: usize,
    },
    /// Vertices with no mass (in no face, or only in zero-area faces): the
    /// mass matrix is singular and so is $W\phi = \lambda D\phi$.
    #[error("shape {shape}: {vertices}")]
    ZeroMass {
        /// Index of the shape.
        shape: usize,
        /// Which vertices.
        vertices: crate::pipeline::ZeroMassVertices,
    },
    /// A coupling has no correspondences (or no functions).
    #[error("coupling {coupling} ({between}): no correspondences")]
    EmptyCoupling {
        /// Index of the coupling.
        coupling: usize,
        /// The two shapes, by name.
        between: String,
    },
    /// A mesh has fewer vertices than the eigenpairs asked of it.
    #[error("{name}: has {n_vertices} vertices, fewer than k' = {k_prime} eigenpairs")]
    TooFewVertices {
        /// Index of the shape.
        shape: usize,
        /// Its name.
        name: String,
        /// Its vertices.
        n_vertices: usize,
        /// $k'$.
        k_prime: usize,
    },
    /// A function matrix of a function coupling does not have one row per vertex.
    #[error(
        "coupling {coupling}: the functions on {name} have {rows} rows, the mesh has {n_vertices} vertices"
    )]
    FunctionRows {
        /// Index of the coupling.
        coupling: usize,
        /// Index of the shape.
        shape: usize,
        /// Its name.
        name: String,
        /// Rows given.
        rows: usize,
        /// Vertices of the shape.
        n_vertices: usize,
    },
    /// A parameter is out of its domain.
    #[error("invalid parameter {name}: {reason}")]
    InvalidParameter {
        /// The parameter.
        name: &'static str,
        /// Why.
        reason: String,
    },
}
