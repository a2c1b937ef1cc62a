//! The whole pipeline: meshes and correspondences in, coupled bases out.

use std::time::Instant;

use cqhb_lanczos::Progress;

use super::bases::compute_bases;
use super::basis::SpectralBasis;
use super::coupled_bases::{CoupledBases, Link, couple};
use super::params::{NamedMesh, Params};
use super::sample::subsample;
use crate::error::AppsError;

/// What [`run`] returns.
#[derive(Debug, Clone)]
pub struct Output {
    /// Per mesh, $W$, $D$ and the first $k'$ eigenpairs.
    pub bases: Vec<SpectralBasis>,
    /// The links coupled, after sampling ([`Params::sample`]).
    pub links: Vec<Link>,
    /// $A_s$, $\hat\Phi_s$ and the diagnostics ([`Info`](super::Info),
    /// timings of all phases included).
    pub coupled: CoupledBases,
}

/// Runs the pipeline mesh → $(W, D)$ → eigenbasis → coupled basis:
/// validates everything first ([`Params::validate`], shape indices,
/// vertex ranges, function sizes, empty links — before any eigensolve),
/// samples the point correspondences, computes the eigenbases
/// ([`compute_bases`], `params.threads` at a time, `progress(shape, p)`
/// as they advance) and couples them ([`couple`]).
///
/// # Errors
/// [`AppsError::InvalidParameter`], [`AppsError::TooFewVertices`],
/// [`AppsError::VertexOutOfRange`], [`AppsError::FunctionRows`],
/// [`AppsError::EmptyCoupling`] (all naming the mesh), then the errors of
/// the eigensolves and of [`couple`].
pub fn run(
    meshes: &[NamedMesh<'_>],
    links: &[Link],
    params: &Params,
    progress: &(dyn Fn(usize, &Progress) + Sync),
) -> Result<Output, AppsError> {
    let t0 = Instant::now();
    let links = prepare_links(meshes, links, params)?;
    let t_eigs = Instant::now();
    let refs: Vec<_> = meshes.iter().map(|m| m.mesh).collect();
    let bases = compute_bases(&refs, &params.basis, params.threads, progress)?;
    let eigensolve = t_eigs.elapsed().as_secs_f64();
    let basis_refs: Vec<&SpectralBasis> = bases.iter().collect();
    let mut coupled = couple(&basis_refs, &links, &params.coupling)?;
    coupled.info.timings.eigensolve = eigensolve;
    coupled.info.timings.total = t0.elapsed().as_secs_f64();
    Ok(Output {
        bases,
        links,
        coupled,
    })
}

/// Validates `params` and `links` against `meshes` and samples the point
/// links: what [`run`] does before the eigensolves.
///
/// # Errors
/// As [`run`]'s validation.
pub fn prepare_links(
    meshes: &[NamedMesh<'_>],
    links: &[Link],
    params: &Params,
) -> Result<Vec<Link>, AppsError> {
    params.validate(meshes)?;
    let mut out = Vec::with_capacity(links.len());
    for (e, link) in links.iter().enumerate() {
        let (s, t) = (link.source(), link.target());
        if s >= meshes.len() || t >= meshes.len() || s == t {
            return Err(AppsError::InvalidParameter {
                name: "correspondence",
                reason: format!(
                    "coupling {e} joins shapes {s} and {t}: needs two different shapes below {}",
                    meshes.len()
                ),
            });
        }
        let mut link = link.clone();
        match &mut link {
            Link::Points(c) => {
                for (r, p) in c.pairs.iter().enumerate() {
                    for (side, shape) in [s, t].into_iter().enumerate() {
                        let n = meshes[shape].mesh.n_vertices();
                        if p[side] as usize >= n {
                            return Err(AppsError::VertexOutOfRange {
                                coupling: e,
                                pair: r,
                                shape,
                                vertex: p[side] as usize,
                                n_vertices: n,
                            });
                        }
                    }
                }
                if let Some(l) = params.sample {
                    c.pairs = subsample(&c.pairs, meshes[s].mesh, l);
                }
            }
            Link::Functions(f) => {
                for (shape, m) in [(s, &f.functions_source), (t, &f.functions_target)] {
                    let n = meshes[shape].mesh.n_vertices();
                    if m.nrows() != n {
                        return Err(AppsError::FunctionRows {
                            coupling: e,
                            shape,
                            name: meshes[shape].name.to_string(),
                            rows: m.nrows(),
                            n_vertices: n,
                        });
                    }
                }
                if f.functions_source.ncols() != f.functions_target.ncols() {
                    return Err(AppsError::InvalidParameter {
                        name: "functions",
                        reason: format!(
                            "coupling {e}: {} functions on {} but {} on {}: the columns must correspond",
                            f.functions_source.ncols(),
                            meshes[s].name,
                            f.functions_target.ncols(),
                            meshes[t].name
                        ),
                    });
                }
            }
        }
        if link.is_empty() {
            return Err(AppsError::EmptyCoupling {
                coupling: e,
                between: format!("{} and {}", meshes[s].name, meshes[t].name),
            });
        }
        out.push(link);
    }
    Ok(out)
}
