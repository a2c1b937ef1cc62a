//! The error type of the crate: every variant names the face, edge or
//! entry it is about.

/// What can go wrong while assembling a Laplacian.
///
/// Face indices are 0-based indices into
/// [`TriMesh::triangles`](cqhb_mesh::TriMesh::triangles); edges are `[i, j]`
/// with `i < j`.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum LaplacianError {
    /// A parameter outside its documented range.
    #[error("{parameter} = {value} is invalid: it must be {requirement}")]
    InvalidParameter {
        /// Name of the field, as in [`Params`](crate::Params).
        parameter: &'static str,
        /// The value given.
        value: f64,
        /// What the value must be.
        requirement: &'static str,
    },
    /// Strict mode: a triangle that uses one vertex twice.
    #[error("face {face} repeats a vertex: {vertices:?} (strict mode refuses degenerate faces)")]
    RepeatedVertex {
        /// The face.
        face: usize,
        /// Its vertex indices.
        vertices: [u32; 3],
    },
    /// Strict mode: a triangle of zero area or of quality below the threshold.
    #[error(
        "face {face} is degenerate: quality {quality:e} is below {min_quality:e} \
         (area {area:e}; strict mode refuses degenerate faces)"
    )]
    DegenerateFace {
        /// The face.
        face: usize,
        /// Its quality $4\sqrt3 A / (a^2 + b^2 + c^2)$ (0 for zero area).
        quality: f64,
        /// The threshold of [`DegeneratePolicy::Strict`](crate::DegeneratePolicy::Strict).
        min_quality: f64,
        /// Its area.
        area: f64,
    },
    /// A triangle whose cotangents or area came out infinite or NaN (for
    /// example a zero-area triangle when degenerate faces are neither
    /// mollified nor skipped); nothing non-finite ever reaches a matrix.
    #[error("face {face}: its cotangent weights or area are not finite ({what})")]
    NonFiniteFace {
        /// The face (of the input mesh, or of the intrinsic triangulation
        /// when `intrinsic` is true).
        face: usize,
        /// Whether `face` indexes the intrinsic triangulation rather than the mesh.
        intrinsic: bool,
        /// Which quantity.
        what: &'static str,
    },
    /// Every face was dropped as degenerate: there is nothing to assemble.
    #[error("none of the {n_faces} faces is usable: all repeat a vertex or are collapsed")]
    NoUsableFaces {
        /// Number of faces of the input.
        n_faces: usize,
    },
    /// More faces than the assembly's `u32` side indices can address
    /// (`u32::MAX / 3`, about 1.4 billion).
    #[error("{faces} faces are more than the supported {}", u32::MAX / 3)]
    TooLarge {
        /// Number of faces.
        faces: usize,
    },
    /// Intrinsic Delaunay: an edge with three or more triangles.
    #[error(
        "edge {}–{} has {faces} triangles: the intrinsic Delaunay Laplacian needs \
         every edge to have at most two (use the plain cotangent Laplacian for \
         non-manifold meshes)",
        edge[0],
        edge[1]
    )]
    NonManifoldEdge {
        /// The edge.
        edge: [u32; 2],
        /// Number of triangle sides on it.
        faces: usize,
    },
    /// Intrinsic Delaunay: an interior edge whose two triangles traverse it in
    /// the same direction.
    #[error(
        "edge {}–{}: its two triangles disagree on orientation; the intrinsic \
         Delaunay Laplacian needs a consistently oriented mesh",
        edge[0],
        edge[1]
    )]
    InconsistentOrientation {
        /// The edge.
        edge: [u32; 2],
    },
    /// Intrinsic Delaunay: the flip loop reached its cap before every edge was
    /// Delaunay.
    #[error(
        "intrinsic Delaunay flips did not finish within {limit} flips \
         ({edges} edges × max_flips_per_edge)"
    )]
    FlipLimit {
        /// The cap, `max_flips_per_edge × edges`.
        limit: usize,
        /// Number of edges of the triangulation.
        edges: usize,
    },
    /// A sparse matrix whose structure is invalid (for example a conversion
    /// from a matrix with unsorted or duplicate indices).
    #[error("invalid sparse matrix: {0}")]
    InvalidMatrix(String),
}
