//! File formats of cqhb's numeric results, in one place: NumPy `.npy`
//! arrays ([`npy`]), Matrix Market sparse matrices ([`mtx`]), and the output
//! folders of `cqhb eigs` ([`eigs_dir`]: `evals.npy`, `evecs.npy`,
//! `eigs.json`) and `cqhb laplacian` ([`laplacian_dir`]: `W.mtx`, `D.mtx`,
//! `laplacian.json`), and the eigenbasis cache of `cqhb similarity --cache`
//! ([`basis_cache`]).
//!
//! The numeric crates compute and this one writes down what they computed,
//! so `cqhb-lanczos` and `cqhb-laplacian` need neither file I/O nor serde.
//! The formats are stable: the bytes of every file are covered by golden
//! tests (`tests/golden.rs`).
//!
//! # Conventions
//!
//! - Every file is written atomically by [`cqhb_mesh::io::write_atomic`]
//!   (a temporary file in the same folder, then a rename), and a folder is
//!   created when missing.
//! - Arrays are little-endian `float64` (indices `int64`) in C (row-major)
//!   order: an $n \times k$ basis has one row per vertex.
//! - Matrices are written so that reading gives back the same bits; a
//!   symmetric matrix is stored as its lower triangle, 1-based.
//! - Reports are pretty-printed JSON ending in a newline; times are in
//!   seconds, non-finite numbers are `null`.
//! - Errors ([`Error`]) name the file, or the line of the file, they are about.
//!
//! # Example
//!
//! ```
//! let bytes = cqhb_io::npy::encode(&[2, 3], &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
//! assert_eq!(bytes.len(), 128 + 6 * 8);
//! let (shape, data) = cqhb_io::npy::decode(&bytes).expect("a float64 array");
//! assert_eq!((shape, data[5]), (vec![2, 3], 6.0));
//! ```
#![deny(missing_docs)]

pub mod basis_cache;
pub mod eigs_dir;
mod error;
pub mod laplacian_dir;
pub mod mtx;
pub mod npy;

pub use error::Error;
