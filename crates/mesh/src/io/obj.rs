//! OBJ (in progress).

use crate::error::ParseError;
use crate::io::WriteOptions;
use crate::trimesh::TriMesh;

/// Parses.
///
/// # Errors
/// A [`ParseError`].
pub fn read(_bytes: &[u8]) -> Result<TriMesh, ParseError> {
    todo!()
}

/// Serializes.
pub fn write(_mesh: &TriMesh, _options: &WriteOptions) -> Vec<u8> {
    todo!()
}
