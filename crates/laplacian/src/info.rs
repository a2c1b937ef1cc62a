//! Diagnostics returned by [`assemble`](crate::assemble).

use crate::params::{DegeneratePolicy, MassKind};

/// Degenerate faces found in the input, by 0-based face index (sorted).
/// See [`DegeneratePolicy`](crate::DegeneratePolicy) for the definitions and
/// what each policy does with them.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct DegenerateFaces {
    /// Faces that use one vertex index twice or three times. They never
    /// contribute (and are an error under `Strict`).
    pub repeated_vertex: Vec<usize>,
    /// Faces whose edge lengths fail the triangle inequality margin
    /// $\varepsilon \bar h$ (numerically zero area). Mollified under
    /// `Mollify`, dropped under `Skip`; always empty under `Strict`, which
    /// refuses them.
    pub collapsed: Vec<usize>,
}

impl DegenerateFaces {
    /// Number of degenerate faces of both kinds.
    pub fn count(&self) -> usize {
        self.repeated_vertex.len() + self.collapsed.len()
    }

    /// Whether no face is degenerate.
    pub fn is_empty(&self) -> bool {
        self.count() == 0
    }
}

/// What [`assemble`](crate::assemble) did.
#[derive(Debug, Clone, PartialEq)]
pub struct Info {
    /// Number of vertices $n$ (rows and columns of $W$ and $D$).
    pub n: usize,
    /// Stored entries of $W$ (both triangles and the diagonal): $n + 2E$ for
    /// $E$ unique edges of the faces used.
    pub nnz: usize,
    /// Faces of the input mesh.
    pub n_faces: usize,
    /// Faces of the input that contribute (all but the dropped degenerate ones).
    pub n_faces_used: usize,
    /// $\mathbf 1^\top D \mathbf 1$, the area of the metric the operators
    /// were built on (length²): the mesh area, unless faces were dropped or
    /// lengths mollified.
    pub area: f64,
    /// Degenerate faces found.
    pub degenerate: DegenerateFaces,
    /// The shift $\delta$ added to every edge length by mollification
    /// (length units); 0 when nothing was mollified.
    pub mollify_delta: f64,
    /// Mass kind assembled.
    pub mass_kind: MassKind,
    /// The degenerate-face policy applied.
    pub degenerate_policy: DegeneratePolicy,
    /// Whether the operators were built on the intrinsic Delaunay triangulation.
    pub intrinsic_delaunay: bool,
    /// Edge flips performed by the intrinsic Delaunay algorithm (0 without it).
    pub flips: usize,
    /// Interior edges of the final intrinsic triangulation that are still not
    /// Delaunay (their flip was geometrically impossible in floating point);
    /// 0 in practice, and always 0 without `intrinsic_delaunay`.
    pub non_delaunay_edges: usize,
    /// Vertices in no contributing face: their rows and columns of $W$ and
    /// $D$ are zero (so $D$ is singular). Unreferenced vertices, or vertices
    /// only of dropped degenerate faces.
    pub unused_vertices: Vec<u32>,
    /// Wall-clock time of the whole assembly, in seconds.
    pub assembly_seconds: f64,
    /// Wall-clock time of each step, in seconds.
    pub phase_seconds: PhaseSeconds,
}

/// Wall-clock time of each step of [`assemble`](crate::assemble), in seconds.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PhaseSeconds {
    /// Classifying the faces (degenerate faces, mollification shift).
    pub classify: f64,
    /// Building the intrinsic triangulation and flipping it to Delaunay (0 without).
    pub intrinsic: f64,
    /// Building the sparsity pattern.
    pub pattern: f64,
    /// The pass over the faces accumulating $W$ and $D$, and writing the matrices.
    pub accumulate: f64,
}
