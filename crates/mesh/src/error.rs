//! Error types of the mesh crate.
//!
//! Three layers, from the inside out:
//!
//! - [`MeshError`]: a vertex/triangle array pair that breaks an invariant of
//!   [`TriMesh`](crate::TriMesh) (empty, non-finite coordinate, index out of
//!   range). Names the offending element by index.
//! - [`ParseError`]: a byte stream that is not a valid file of its format.
//!   Names the source (file path, when known), the format and the position
//!   (line for text formats, byte offset for binary ones).
//! - [`Error`]: everything a caller of the path-based functions can meet,
//!   including I/O failures, each naming the file.

use std::fmt;
use std::path::PathBuf;

/// A violated invariant of [`TriMesh`](crate::TriMesh).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum MeshError {
    /// The mesh has no vertices.
    #[error("mesh has no vertices")]
    NoVertices,
    /// The mesh has no triangles.
    #[error("mesh has no triangles")]
    NoTriangles,
    /// A vertex coordinate is NaN or infinite.
    #[error("vertex {vertex} has a non-finite coordinate {axis} = {value}")]
    NonFinite {
        /// 0-based vertex index.
        vertex: usize,
        /// `'x'`, `'y'` or `'z'`.
        axis: char,
        /// The offending value.
        value: f64,
    },
    /// A triangle refers to a vertex that does not exist.
    #[error("triangle {triangle} refers to vertex {index}, but the mesh has {n_vertices} vertices")]
    IndexOutOfRange {
        /// 0-based triangle index.
        triangle: usize,
        /// The offending (0-based) vertex index.
        index: u64,
        /// Number of vertices.
        n_vertices: usize,
    },
    /// More vertices than `u32` indices can address.
    #[error("mesh has {n_vertices} vertices; at most {} are supported", u32::MAX)]
    TooManyVertices {
        /// Number of vertices.
        n_vertices: usize,
    },
    /// Two arrays that must have one entry per vertex (or per triangle) differ in length.
    #[error("{what} has {found} entries, expected {expected}")]
    LengthMismatch {
        /// What the array holds.
        what: &'static str,
        /// Entries expected.
        expected: usize,
        /// Entries found.
        found: usize,
    },
}

/// Where in an input a [`ParseError`] was found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum Position {
    /// 1-based line number of a text file.
    Line(usize),
    /// 0-based byte offset into a binary file.
    Byte(usize),
    /// The whole input (for example: it is empty).
    Whole,
}

impl fmt::Display for Position {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Position::Line(l) => write!(f, "line {l}"),
            Position::Byte(b) => write!(f, "byte {b}"),
            Position::Whole => Ok(()),
        }
    }
}

/// What is wrong with an input, independent of where it was found.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ParseErrorKind {
    /// The input holds nothing (or only comments and white space).
    #[error("empty input")]
    Empty,
    /// The input ended before a declared or required element.
    #[error("unexpected end of input: expected {expected}")]
    Truncated {
        /// What was expected next.
        expected: String,
    },
    /// A token that does not parse as what it must be.
    #[error("expected {expected}, found {found:?}")]
    BadToken {
        /// What was expected.
        expected: String,
        /// The token found (cut to 40 characters).
        found: String,
    },
    /// The magic number / header keyword of the format is missing.
    #[error("not a valid {format} file: {detail}")]
    BadMagic {
        /// Format name.
        format: &'static str,
        /// What was found instead.
        detail: String,
    },
    /// A coordinate that is NaN or infinite.
    #[error("vertex {vertex} has a non-finite coordinate")]
    NonFinite {
        /// 0-based vertex index.
        vertex: usize,
    },
    /// A face index that names no vertex.
    #[error("face {face} refers to vertex {index}, but the file has {n_vertices} vertices{base}", base = if *.one_based { " (indices are 1-based)" } else { "" })]
    IndexOutOfRange {
        /// 0-based face index, counted in the file.
        face: usize,
        /// The index as written in the file.
        index: i64,
        /// Number of vertices.
        n_vertices: usize,
        /// Whether the format's indices are 1-based.
        one_based: bool,
    },
    /// A vertex index in a correspondence file that names no vertex of its shape.
    #[error("{shape} vertex index {index} is out of range: the shape has {n_vertices} vertices{base}", base = if *.one_based { " (indices are 1-based)" } else { " (indices are 0-based)" })]
    VertexOutOfRange {
        /// Which shape the index refers to (`"source"`, `"target"`, `"first"`, …).
        shape: &'static str,
        /// The index as written in the file.
        index: i64,
        /// Number of vertices of that shape.
        n_vertices: usize,
        /// Whether the file's indices are 1-based.
        one_based: bool,
    },
    /// A face with fewer than three vertices.
    #[error("face {face} has {count} vertices; at least 3 are needed")]
    TooFewVertices {
        /// 0-based face index, counted in the file.
        face: usize,
        /// Number of vertices it lists.
        count: usize,
    },
    /// A header count that disagrees with the content.
    #[error("header declares {declared} {what}, the file holds {found}")]
    CountMismatch {
        /// What is counted.
        what: &'static str,
        /// Declared count.
        declared: u64,
        /// Count found.
        found: u64,
    },
    /// A header count larger than the input could possibly hold.
    #[error("header declares {declared} {what}, but the {len}-byte input can hold at most {max}")]
    CountTooLarge {
        /// What is counted.
        what: &'static str,
        /// Declared count.
        declared: u64,
        /// Upper bound implied by the input size.
        max: u64,
        /// Input length in bytes.
        len: usize,
    },
    /// A binary input longer than its header count says.
    #[error(
        "the size is inconsistent: {extra} trailing bytes after the {declared} {what} the header declares"
    )]
    TrailingBytes {
        /// What is counted.
        what: &'static str,
        /// Declared count.
        declared: u64,
        /// Bytes after the last declared record.
        extra: u64,
    },
    /// A valid file using a feature this reader does not support.
    #[error("unsupported: {0}")]
    Unsupported(String),
    /// Content that is well-formed but inconsistent (for example, a glTF accessor out of its buffer).
    #[error("{0}")]
    Invalid(String),
    /// The parsed arrays do not form a valid [`TriMesh`](crate::TriMesh).
    #[error(transparent)]
    Mesh(#[from] MeshError),
}

/// A byte stream that is not a valid file of its format.
#[derive(Debug, Clone, PartialEq)]
pub struct ParseError {
    /// The file, when the input came from one.
    pub file: Option<PathBuf>,
    /// Format (or kind of file) being read: `"OFF"`, `"PLY"`, `"vts"`, …
    pub format: &'static str,
    /// Where the problem was found.
    pub position: Position,
    /// What the problem is.
    pub kind: ParseErrorKind,
}

impl ParseError {
    /// A new error without a file name (readers over bytes use this).
    pub fn new(format: &'static str, position: Position, kind: ParseErrorKind) -> Self {
        ParseError {
            file: None,
            format,
            position,
            kind,
        }
    }

    /// Attaches the file the input came from.
    pub fn with_file(mut self, file: impl Into<PathBuf>) -> Self {
        self.file = Some(file.into());
        self
    }
}

impl fmt::Display for ParseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.file {
            Some(p) => write!(f, "{}", p.display())?,
            None => write!(f, "<{} input>", self.format)?,
        }
        match self.position {
            Position::Line(l) => write!(f, ":{l}")?,
            Position::Byte(b) => write!(f, ": byte {b}")?,
            Position::Whole => {}
        }
        write!(f, ": {}", self.kind)
    }
}

impl std::error::Error for ParseError {}

/// Any failure of the path-based API of this crate.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// Reading or writing a file failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// A file's content is malformed.
    #[error(transparent)]
    Parse(#[from] ParseError),
    /// Arrays that do not form a valid mesh.
    #[error(transparent)]
    Mesh(#[from] MeshError),
    /// A file name whose extension names no supported format.
    #[error("{}: cannot tell the mesh format from the extension (supported: off, obj, ply, stl, gltf, glb)", path.display())]
    UnknownFormat {
        /// The file.
        path: PathBuf,
    },
    /// A request the writer cannot honour (for example colours in a format without them).
    #[error("{}: {message}", path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
}

impl Error {
    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            source,
        }
    }
}

/// Shortens a token for an error message.
pub(crate) fn snippet(token: &str) -> String {
    const MAX: usize = 40;
    if token.chars().count() <= MAX {
        token.to_string()
    } else {
        let mut s: String = token.chars().take(MAX).collect();
        s.push('…');
        s
    }
}
