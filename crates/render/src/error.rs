//! The error type of this crate.

/// What can go wrong while rendering or writing an image.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RenderError {
    /// An image size of zero, or too large (more than
    /// [`MAX_SIDE`](crate::image::MAX_SIDE) pixels on a side).
    #[error("invalid image size {width}×{height}")]
    InvalidSize {
        /// Requested width in pixels.
        width: u32,
        /// Requested height in pixels.
        height: u32,
    },
    /// A per-vertex (or per-cell) array whose length does not match.
    #[error("{what}: expected {expected} values, got {got}")]
    LengthMismatch {
        /// Which array.
        what: &'static str,
        /// The length it should have.
        expected: usize,
        /// The length it has.
        got: usize,
    },
    /// A vertex index (marker, correspondence) out of range.
    #[error("{what}: vertex {index} out of range (mesh has {n_vertices} vertices)")]
    VertexOutOfRange {
        /// Which array.
        what: &'static str,
        /// The offending index.
        index: u32,
        /// Number of vertices of the mesh.
        n_vertices: usize,
    },
    /// A mesh index (in a correspondence segment) out of range.
    #[error("segment refers to mesh {index}, the scene has {n_meshes}")]
    MeshOutOfRange {
        /// The offending mesh index.
        index: usize,
        /// Number of meshes in the scene.
        n_meshes: usize,
    },
    /// Nothing to draw: a scene without vertices, a plot without points, an
    /// empty matrix, a grid without panels.
    #[error("nothing to draw: {0}")]
    Empty(&'static str),
    /// A parameter out of its documented domain (for example a non-finite
    /// range or a zero view direction).
    #[error("invalid parameter: {0}")]
    InvalidParameter(String),
    /// PNG encoding failed.
    #[error("PNG encoding: {0}")]
    PngEncode(#[from] png::EncodingError),
    /// PNG decoding failed, or the PNG has a layout [`Image::decode_png`](crate::Image::decode_png) does not read.
    #[error("PNG decoding: {0}")]
    PngDecode(String),
    /// Writing the file failed.
    #[error(transparent)]
    Io(#[from] cqhb_mesh::error::Error),
    /// The embedded font could not be parsed (should not happen).
    #[error("font: {0}")]
    Font(String),
}
