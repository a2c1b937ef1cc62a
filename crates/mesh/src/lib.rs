//! Triangle meshes for cqhb.
//!
//! - [`TriMesh`]: vertex positions (`f64 × 3`) and triangles (`u32 × 3`) with
//!   the invariants every later crate relies on (finite coordinates, indices
//!   in range, non-empty), and per-element geometry (areas, normals, bounding
//!   box).
//! - [`topology`]: unique edges, boundary loops, connected components, Euler
//!   characteristic and genus, non-manifold edges and vertices.
//! - [`validate`](validate::validate): a report naming every suspicious
//!   element by index (degenerate, duplicate, non-manifold, unreferenced…).
//! - [`io`]: OFF, OBJ, PLY, STL, glTF/GLB readers and writers that never
//!   panic on bad bytes and write atomically.
//! - [`corr`]: correspondence files (`.vts`, `i j` pairs, dense maps) with an
//!   explicit index base.
//! - [`synthetic`]: icospheres, grids, tori, ellipsoids, bumpy spheres,
//!   subdivision and seeded jitter, for tests, benchmarks and the demo.
//! - [`colormap`]: scalar fields to vertex colours, to look at a basis
//!   function in any glTF viewer.
//!
//! Conventions: vertex and triangle indices are 0-based everywhere in the
//! API; 1-based file formats are converted at the boundary, and the index
//! base of a correspondence file is always given by the caller, never guessed.
//!
//! Dependencies: `gltf-json` (the reference Rust glTF crate's document
//! model and validator) parses, validates and builds glTF documents — the
//! higher-level `gltf` 1.4 loader panics on some malformed files, so the GLB
//! container and buffer access are our own, and `gltf` only checks our output
//! in tests; `base64` decodes embedded buffers; `thiserror` derives the error
//! types; `serde`/`serde_json` serialize reports and glTF JSON. Everything
//! else is small enough to own.
#![deny(missing_docs)]

pub mod colormap;
pub mod corr;
pub mod error;
pub mod io;
pub mod synthetic;
pub mod topology;
mod trimesh;
pub mod validate;
pub mod vec3;

pub use error::{Error, MeshError, ParseError, ParseErrorKind, Position};
pub use io::{Encoding, Format, WriteOptions, read_path, write_path};
pub use trimesh::{Aabb, TriMesh};
