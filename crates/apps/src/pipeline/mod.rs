//! The pipeline mesh → $(W, D)$ → eigenbasis $(\bar\Lambda, \bar\Phi)$ →
//! coupled basis $\hat\Phi = \bar\Phi A$, as the command-line tool, the
//! figures and library users run it.
//!
//! - [`basis`]: [`SpectralBasis`], one shape's $W$, $D$ and first $k'$
//!   eigenpairs ([`BasisParams`]).
//! - [`compute_bases`]: the eigenbases of several meshes, a few at a time,
//!   progress through a callback.
//! - [`subsample`], [`sample_rows`]: a few well-spread correspondences
//!   (farthest-point sampling on the source mesh).
//! - [`couple`] (file `coupled_bases.rs`): eigenbases and a graph of
//!   [`Link`]s — point [`Correspondence`]s or corresponding functions
//!   ([`FunctionCorrespondence`]) — to [`CoupledBases`], by optimization
//!   (eqs. 10–11), the $\mu\to\infty$ Procrustes limit (eqs. 12–13) or
//!   band by band ([`Method`]), with optional frequency weights $V$;
//!   [`couple_bases`] is the point-only, optimized case.
//! - [`run`]: all of it, validated before any work: [`Params`] in,
//!   [`Output`] (bases, links, coupled bases and [`Info`]) out, errors as
//!   [`Error`] naming the mesh.
//!
//! The library never prints: progress goes to the callback, diagnostics
//! into [`Info`].
//!
//! # Example
//!
//! Two non-isometric shapes of one connectivity (vertex $i$ ↔ vertex $i$),
//! coupled from 15 of their correspondences:
//!
//! ```
//! use cqhb_apps::pipeline::{self, Correspondence, NamedMesh, Params};
//! use cqhb_mesh::synthetic::{BumpyParams, bumpy_sphere, ellipsoid};
//!
//! let a = ellipsoid(3, [1.0, 0.8, 0.6])?;
//! let b = bumpy_sphere(3, &BumpyParams::random(6, 0.3, 0.5, 1))?;
//! let meshes = [NamedMesh::new("ellipsoid", &a), NamedMesh::new("bumpy", &b)];
//! let identity = (0..a.n_vertices() as u32).map(|v| [v, v]).collect();
//! let links = [Correspondence { source: 0, target: 1, pairs: identity }.into()];
//! let mut params = Params::new(10, 20); // k = 10 coupled functions from k' = 20
//! params.sample = Some(15); // 15 farthest-point correspondences
//! let out = pipeline::run(&meshes, &links, &params, &|_shape, _progress| {})?;
//!
//! let info = &out.coupled.info;
//! assert!(info.converged);
//! assert!(info.coupling_residual[0] < info.initial_coupling_residual[0]);
//! let phi_b = &out.coupled.bases[1]; // Φ̂ of the bumpy sphere, n × k, D-orthonormal
//! assert_eq!((phi_b.nrows(), phi_b.ncols()), (b.n_vertices(), 10));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod bases;
pub mod basis;
mod coupled_bases;
mod info;
mod params;
mod run;
mod sample;

pub use bases::compute_bases;
pub use basis::{BasisParams, BasisTimings, SpectralBasis, ZeroMassVertices, zero_mass_vertices};
pub use coupled_bases::{
    Correspondence, CoupledBases, FunctionCorrespondence, Link, couple, couple_bases,
};
pub use info::{Info, Timings};
pub use params::{CouplingParams, Method, NamedMesh, Params};
pub use run::{Output, prepare_links, run};
pub use sample::{sample_rows, subsample};

/// The pipeline's errors: [`AppsError`](crate::AppsError).
pub type Error = crate::AppsError;
