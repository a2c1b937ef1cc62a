//! STL reader and writer (placeholder being filled in).

use crate::error::ParseError;
use crate::io::WriteOptions;
use crate::trimesh::TriMesh;

/// Parses a STL file from bytes.
///
/// # Errors
/// A [`ParseError`] naming the position.
pub fn read(_bytes: &[u8]) -> Result<TriMesh, ParseError> {
    todo!()
}

/// Serializes a mesh as STL.
pub fn write(_mesh: &TriMesh, _options: &WriteOptions) -> Vec<u8> {
    todo!()
}
