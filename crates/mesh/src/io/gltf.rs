//! glTF 2.0 / GLB reader and writer (placeholder being filled in).

use std::path::Path;

use crate::error::ParseError;
use crate::io::WriteOptions;
use crate::trimesh::TriMesh;

/// Parses a glTF (JSON) or GLB (binary) file from bytes.
///
/// # Errors
/// A [`ParseError`].
pub fn read(_bytes: &[u8], _base_dir: Option<&Path>) -> Result<TriMesh, ParseError> {
    todo!()
}

/// Serializes a mesh as a `.gltf` with an embedded buffer.
pub fn write_gltf(_mesh: &TriMesh, _options: &WriteOptions) -> Vec<u8> {
    todo!()
}

/// Serializes a mesh as a `.glb`.
pub fn write_glb(_mesh: &TriMesh, _options: &WriteOptions) -> Vec<u8> {
    todo!()
}
