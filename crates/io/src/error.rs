//! The error type of the crate: every variant names the file, or the line
//! and entry of the content it is about.

use std::path::PathBuf;

/// What can go wrong while writing or reading a result file.
///
/// Matrix Market lines are 1-based, as an editor shows them; matrix rows and
/// columns are 0-based.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A malformed Matrix Market file.
    #[error("Matrix Market line {line}: {message}")]
    MatrixMarket {
        /// 1-based line number (the line after the last one for a truncated file).
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// A matrix written as `symmetric` that is not bitwise symmetric.
    #[error("entry ({row}, {col}) differs from ({col}, {row}): the matrix is not symmetric")]
    NotSymmetric {
        /// 0-based row.
        row: usize,
        /// 0-based column.
        col: usize,
    },
    /// A matrix that cannot be written in the requested form (a
    /// rectangular matrix as `symmetric`).
    #[error("invalid sparse matrix: {0}")]
    InvalidMatrix(String),
    /// A file or folder could not be read or created.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// An error about a file's content, with the file named.
    #[error("{}: {source}", path.display())]
    InFile {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        #[source]
        source: Box<Error>,
    },
    /// A damaged or mismatched eigenbasis cache entry ([`crate::basis_cache`]).
    #[error("invalid basis cache entry: {0}")]
    Cache(String),
    /// A JSON report could not be serialized.
    #[error("{}: {source}", path.display())]
    Json {
        /// The report's file.
        path: PathBuf,
        /// serde_json's error.
        #[source]
        source: serde_json::Error,
    },
    /// Writing a file failed (from [`cqhb_mesh::io::write_atomic`], whose
    /// error names the file).
    #[error(transparent)]
    Write(#[from] cqhb_mesh::Error),
}

impl Error {
    /// Wraps `self` with the name of the file it is about.
    pub(crate) fn in_file(self, path: impl Into<PathBuf>) -> Self {
        Error::InFile {
            path: path.into(),
            source: Box::new(self),
        }
    }
}
