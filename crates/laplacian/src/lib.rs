//! Cotangent Laplacians of triangle meshes for cqhb: the stiffness matrix
//! $W$ and the mass matrix $D$ of §2 of Kovnatsky et al., *Coupled
//! quasi-harmonic bases* (Eurographics 2013).
//!
//! # Conventions
//!
//! For an edge $ij$ with opposite angles $\alpha_{ij}, \beta_{ij}$
//!
//! $$w_{ij} = -\tfrac12 (\cot\alpha_{ij} + \cot\beta_{ij}) \quad (i \ne j),
//! \qquad w_{ii} = -\sum_{k \ne i} w_{ik}.$$
//!
//! - **Sign.** $W$ is symmetric **positive** semi-definite and
//!   $W \mathbf 1 = 0$. libigl's `cotmatrix` is $-W$ (negative
//!   semi-definite); geometry-central's `cotanLaplacian` is $W$.
//! - **Boundary and non-manifold edges.** A boundary edge takes its single
//!   cotangent; an edge shared by three or more triangles sums the
//!   cotangents of all of them.
//! - **Weak form.** $W$ is the weak (integrated) Laplacian: pointwise values
//!   in, integrated values out. Pair it with $D$: $L = D^{-1} W$ is the
//!   strong form, and the harmonic basis solves $W \Phi = D \Phi \Lambda$,
//!   $\Phi^\top D \Phi = I$, $0 = \lambda_1 \le \lambda_2 \le \dots$
//! - **Shapes and units.** Both matrices are $n \times n$ for $n$ vertices
//!   (all vertices of the mesh, used or not). $W$ is unitless (invariant
//!   under uniform scaling); $D$ is in length²; eigenvalues are in 1/length².
//! - **Mass.** [`MassKind::Barycentric`] (the paper's, default):
//!   $D_{ii} = \frac13 \sum_{t \ni i} A_t$; [`MassKind::Voronoi`]: mixed
//!   Voronoi (Meyer et al. 2003, libigl's semantics); [`MassKind::Full`]: the
//!   consistent FEM mass ($A/6$ diagonal, $A/12$ off-diagonal per triangle).
//!   Each sums to the total area.
//! - **Storage.** [`faer::sparse::SparseColMat`]`<usize, f64>` with both
//!   triangles stored, every diagonal entry present, rows sorted in each
//!   column; $W$ is *bitwise* symmetric. A full $D$ has exactly the pattern
//!   of $W$. [`convert`] copies to and from `sprs::CsMat`.
//!
//! # Degenerate triangles
//!
//! Cotangents are computed stably ($\cot\theta = u \cdot v / \lVert u \times v
//! \rVert$ from edge vectors, or the law of cosines with Kahan's Heron
//! formula from lengths; see [`cotan`]). Faces that repeat a vertex index
//! never contribute. Collapsed faces (zero area, up to a margin) are by
//! default *mollified* (Sharp & Crane 2020, §4.5), or dropped, or refused;
//! see [`DegeneratePolicy`]. [`Info::degenerate`] names them.
//!
//! # Intrinsic Delaunay
//!
//! With [`Params::intrinsic_delaunay`] the operators are built on the
//! intrinsic Delaunay triangulation of the same surface ([`intrinsic`]):
//! edges are flipped on the edge-length metric until every interior edge
//! satisfies $\cot\alpha + \cot\beta \ge 0$, so every interior off-diagonal
//! entry of $W$ is $\le 0$. The mass comes from the intrinsic triangles
//! (same total area). Needs an edge-manifold, consistently oriented mesh.
//!
//! # Example
//!
//! ```
//! use cqhb_laplacian::{Params, assemble};
//! let mesh = cqhb_mesh::synthetic::icosphere(2)?;
//! let (lap, info) = assemble(&mesh, &Params::default())?;
//! assert_eq!(lap.n(), 162);
//! assert_eq!(info.nnz, 162 + 2 * 480);
//! assert!((info.area - mesh.total_area()).abs() < 1e-12);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! # Assembly
//!
//! One pass classifies the faces (storing nothing per face); the pattern is
//! built from the faces' edges by a counting sort on the smaller endpoint
//! and a tiny sort per vertex, which lists the unique edges already sorted
//! and fills every column in order; one more pass over the faces computes
//! each face's geometry and accumulates one weight per edge for $W$ (and
//! the mass), which is then written to both of the edge's recorded
//! positions: no triplets, no hashing, no search.
//!
//! Why not faer's `try_new_from_triplets`: building from triplets sorts
//! and merges every face's nine contributions, and on icospheres it takes
//! several times as long as the whole assembly of $W$ and $D$ here
//! (`cargo bench -p cqhb-laplacian` compares the two).
//!
//! # Modules
//!
//! [`cotan`] per-triangle geometry; [`assemble()`] the entry point;
//! [`Mass`] and [`Laplacian`] the results; [`intrinsic`] intrinsic
//! triangulations and Delaunay flips; [`convert`] sprs interchange.
//! Matrix Market files and the `cqhb laplacian` output folder are written
//! by `cqhb-io` (`cqhb_io::mtx`, `cqhb_io::laplacian_dir`).
#![deny(missing_docs)]

mod assemble;
pub mod convert;
pub mod cotan;
mod degenerate;
mod error;
mod info;
pub mod intrinsic;
mod laplacian;
mod mass;
mod params;
mod pattern;
mod stiffness;

pub use assemble::assemble;
pub use error::LaplacianError;
pub use info::{DegenerateFaces, Info, PhaseSeconds};
pub use laplacian::Laplacian;
pub use mass::Mass;
pub use params::{
    DEFAULT_DELAUNAY_TOLERANCE, DEFAULT_MAX_FLIPS_PER_EDGE, DEFAULT_MOLLIFY_EPSILON,
    DEFAULT_STRICT_MIN_QUALITY, DegeneratePolicy, DelaunayParams, MassKind, Params,
};
