//! Applications of coupled quasi-harmonic bases (Kovnatsky et al. 2013, §4),
//! and the pipeline they share:
//!
//! mesh → $(W, D)$ ([`cqhb_laplacian`]) → eigenbasis $(\bar\Lambda, \bar\Phi)$
//! ([`cqhb_lanczos`]) → coupled basis $\hat\Phi = \bar\Phi A$ ([`cqhb_joint`]).
//!
//! - [`pipeline`]: the pipeline as a library — [`SpectralBasis`] (one
//!   shape's $W$, $D$ and eigenpairs), [`compute_bases`](pipeline::compute_bases),
//!   [`couple`](pipeline::couple) (coupled bases over a graph of point or
//!   function correspondences, optimized, Procrustes or band-wise) and
//!   [`run`](pipeline::run), all of it from meshes.
//! - [`fmap`]: functional maps (`fmap_12` from a `p2p_21`) and their
//!   diagonality.
//! - [`geodesic`]: heat-method geodesic distances, geodesic diameter.
//! - [`descriptors`]: HKS, WKS (Aubry's and pyFM's), landmark heat and
//!   wave kernels.
//! - [`matching`]: [`match_meshes`](matching::match_meshes), functional
//!   correspondence: the default anchored matcher, or Laplacian or coupled
//!   bases with refinement.
//! - [`pose`]: pose transfer (eq. 7); [`editing`]: simultaneous spectral
//!   editing (eq. 21); [`similarity`]: dissimilarity of a collection;
//!   [`shape_dna`]: the Shape-DNA baseline (area-normalized spectra);
//!   [`retrieval`]: nearest-neighbour accuracy, mean average precision
//!   and super-class separation of a dissimilarity matrix.
//! - [`eval`]: geodesic errors against ground truth, cumulative curves.
//! - [`sample`]: farthest-point sampling.
//! - [`demo`]: the built-in synthetic pair of `cqhb demo`.
//!
//! Conventions: vertex indices are 0-based; `p2p_21[i]` is the vertex of
//! shape 1 matched to vertex `i` of shape 2 and `fmap_12` maps functions on
//! shape 1 to functions on shape 2 (pyFM's vocabulary). $W$ is positive
//! semi-definite (libigl's `cotmatrix` is $-W$); bases are $D$-orthonormal.
//! Library code does no printing; randomness is seeded.

#![deny(missing_docs)]

pub mod demo;
pub mod descriptors;
pub mod editing;
mod error;
pub mod eval;
pub mod fmap;
pub mod geodesic;
pub mod matching;
pub mod pipeline;
pub mod pose;
pub mod retrieval;
pub mod sample;
pub mod shape_dna;
pub mod similarity;

pub use error::AppsError;
pub use pipeline::{
    BasisParams, BasisTimings, Correspondence, CoupledBases, SpectralBasis, ZeroMassVertices,
    couple_bases, zero_mass_vertices,
};
