//! Coupled bases of meshes from their eigenbases and a graph of
//! correspondences (paper eqs. 10–13 and the band-wise split): the pipeline
//! after the eigensolves.

use std::time::Instant;

use cqhb_joint::diagnostics::{coupling_residuals, off_diagonal_ratios};
use cqhb_joint::{CoupleInfo, CoupleParams, Coupling, JointError, ShapeSpectrum};
use faer::Mat;

use super::basis::SpectralBasis;
use super::info::{Info, Timings};
use super::params::{CouplingParams, Method};
use crate::error::AppsError;

/// Corresponding vertices of two shapes: `pairs[r] = [i, j]` says vertex `i`
/// of shape `source` corresponds to vertex `j` of shape `target` (0-based).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Correspondence {
    /// Index of the first shape.
    pub source: usize,
    /// Index of the second shape.
    pub target: usize,
    /// The pairs.
    pub pairs: Vec<[u32; 2]>,
}

/// Corresponding **functions** of two shapes: column $i$ of `functions_source`
/// ($F$, $n_s\times q$) corresponds to column $i$ of `functions_target`
/// ($G$, $n_t\times q$). The coupling term is
/// $\mu\lVert(F^\top D_s\bar\Phi_s A_s - G^\top D_t\bar\Phi_t A_t)V\rVert_F^2$
/// ([`Coupling::from_functions`]): region indicators, descriptors,
/// landmark distances, …
#[derive(Debug, Clone, PartialEq)]
pub struct FunctionCorrespondence {
    /// Index of the first shape.
    pub source: usize,
    /// Index of the second shape.
    pub target: usize,
    /// $F$, one function per column, one row per vertex of `source`.
    pub functions_source: Mat<f64>,
    /// $G$, column-aligned with $F$, one row per vertex of `target`.
    pub functions_target: Mat<f64>,
}

/// One edge of the coupling graph.
#[derive(Debug, Clone, PartialEq)]
pub enum Link {
    /// Coupling at corresponding points ($P\bar\Phi_s A_s \approx Q\bar\Phi_t A_t$).
    Points(Correspondence),
    /// Coupling by corresponding functions.
    Functions(FunctionCorrespondence),
}

impl Link {
    /// The first shape of the edge.
    pub fn source(&self) -> usize {
        match self {
            Link::Points(c) => c.source,
            Link::Functions(f) => f.source,
        }
    }

    /// The second shape of the edge.
    pub fn target(&self) -> usize {
        match self {
            Link::Points(c) => c.target,
            Link::Functions(f) => f.target,
        }
    }

    /// Number of coupling rows: corresponding points, or functions $q$.
    pub fn len(&self) -> usize {
        match self {
            Link::Points(c) => c.pairs.len(),
            Link::Functions(f) => f.functions_source.ncols(),
        }
    }

    /// Whether the edge has no coupling rows.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

impl From<Correspondence> for Link {
    fn from(c: Correspondence) -> Self {
        Link::Points(c)
    }
}

impl From<FunctionCorrespondence> for Link {
    fn from(f: FunctionCorrespondence) -> Self {
        Link::Functions(f)
    }
}

/// What [`couple`] returns.
#[derive(Debug, Clone)]
pub struct CoupledBases {
    /// Per shape, $A_s$ ($k'_s\times k$, $A_s^\top A_s = I$).
    pub coefficients: Vec<Mat<f64>>,
    /// Per shape, $\hat\Phi_s = \bar\Phi_s A_s$ ($n_s\times k$, $D_s$-orthonormal).
    pub bases: Vec<Mat<f64>>,
    /// Off/diag ratios and coupling residuals before and after, the
    /// optimizer's runs, convergence, timings.
    pub info: Info,
}

impl CoupledBases {
    /// The optimizer's runs (one, one per band, none for the closed form)
    /// and how many stopped on their budget, at least one when the
    /// coupling is flagged unconverged.
    pub fn optimizer_runs(&self) -> (usize, usize) {
        let failed = self
            .info
            .optimizer
            .iter()
            .filter(|o| !o.stop_reason.is_success())
            .count();
        let failed = if self.info.converged {
            failed
        } else {
            failed.max(1)
        };
        (self.info.optimizer.len().max(failed), failed)
    }
}

/// Couples the eigenbases `bases` through point correspondences (a graph
/// over the shapes, one [`Correspondence`] per edge) by optimization
/// ([`Method::Optimize`], $V = I$): [`couple`] for the common case.
///
/// A run that stops on its iteration budget is returned with
/// `info.converged = false` only when `accept_unconverged`; otherwise it is
/// [`JointError::NotConverged`] (which carries the best point).
///
/// # Errors
/// As [`couple`].
pub fn couple_bases(
    bases: &[&SpectralBasis],
    correspondences: &[Correspondence],
    params: &CoupleParams,
    accept_unconverged: bool,
) -> Result<CoupledBases, AppsError> {
    let links: Vec<Link> = correspondences.iter().cloned().map(Link::Points).collect();
    let params = CouplingParams {
        couple: *params,
        accept_unconverged,
        ..CouplingParams::new(params.k)
    };
    couple(bases, &links, &params)
}

/// Couples the eigenbases `bases` through `links` (a graph over the shapes,
/// one [`Link`] per edge): one $A_s$ per shape by `params.method` — the
/// paper's problem (eq. 11 by default, see [`cqhb_joint::couple`]), its
/// $\mu\to\infty$ limit, or band by band — with the frequency weights
/// `params.weights` on every coupling.
///
/// # Errors
/// [`AppsError::InvalidParameter`] for a shape index out of range or bad
/// parameters ([`CouplingParams::validate`]),
/// [`AppsError::VertexOutOfRange`] for a correspondence past the end of
/// its shape, [`AppsError::EmptyCoupling`] for an edge without rows,
/// [`AppsError::Joint`] from the coupling rows and the optimization (a
/// band that stops on its budget is an error whatever
/// `accept_unconverged` says: [`cqhb_joint::band::couple_bands`] returns
/// no assembled point then).
pub fn couple(
    bases: &[&SpectralBasis],
    links: &[Link],
    params: &CouplingParams,
) -> Result<CoupledBases, AppsError> {
    let t0 = Instant::now();
    params.validate()?;
    let k = params.couple.k;
    let mut couplings = Vec::with_capacity(links.len());
    for (e, link) in links.iter().enumerate() {
        for s in [link.source(), link.target()] {
            if s >= bases.len() {
                return Err(AppsError::InvalidParameter {
                    name: "correspondence",
                    reason: format!(
                        "coupling {e} names shape {s}, but there are {} shapes",
                        bases.len()
                    ),
                });
            }
        }
        if link.is_empty() {
            return Err(AppsError::EmptyCoupling {
                coupling: e,
                between: format!("shapes {} and {}", link.source(), link.target()),
            });
        }
        let mut coupling = coupling_rows(bases, e, link)?;
        coupling.weights = params.weights.clone();
        couplings.push(coupling);
    }
    let shapes: Vec<ShapeSpectrum> = bases
        .iter()
        .map(|b| ShapeSpectrum::new(b.values().to_vec()))
        .collect();
    let (coefficients, mut info) = match params.method {
        Method::Optimize => {
            let (a, joint, converged) =
                match cqhb_joint::couple(&shapes, &couplings, &params.couple) {
                    Ok((a, joint)) => (a, joint, true),
                    Err(JointError::NotConverged { best, info }) if params.accept_unconverged => {
                        (best, *info, false)
                    }
                    Err(e) => return Err(e.into()),
                };
            (a, info_of_run(params.method, joint, converged))
        }
        Method::Procrustes => {
            let a = cqhb_joint::procrustes::procrustes_tree(&shapes, &couplings, k)?;
            let info = closed_form_info(params.method, &shapes, &couplings, &a, Vec::new());
            (a, info)
        }
        Method::Bands { size } => {
            let (a, runs) =
                cqhb_joint::band::couple_bands(&shapes, &couplings, size, &params.couple)?;
            let optimizer = runs.into_iter().map(|r| r.optimizer).collect();
            let info = closed_form_info(params.method, &shapes, &couplings, &a, optimizer);
            (a, info)
        }
    };
    let phis = bases
        .iter()
        .zip(&coefficients)
        .map(|(b, a)| cqhb_joint::diagnostics::coupled_basis(b.vectors(), a.as_ref()))
        .collect();
    info.timings.optimize = t0.elapsed().as_secs_f64();
    info.timings.total = info.timings.optimize;
    Ok(CoupledBases {
        coefficients,
        bases: phis,
        info,
    })
}

/// The coupling rows of edge `e`: eigenvector rows at the points, or the
/// functions' spectral coefficients.
fn coupling_rows(bases: &[&SpectralBasis], e: usize, link: &Link) -> Result<Coupling, AppsError> {
    match link {
        Link::Points(c) => {
            let mut idx = [Vec::new(), Vec::new()];
            for (r, p) in c.pairs.iter().enumerate() {
                for (side, shape) in [c.source, c.target].into_iter().enumerate() {
                    let v = p[side] as usize;
                    let n = bases[shape].n();
                    if v >= n {
                        return Err(AppsError::VertexOutOfRange {
                            coupling: e,
                            pair: r,
                            shape,
                            vertex: v,
                            n_vertices: n,
                        });
                    }
                    idx[side].push(v);
                }
            }
            Ok(Coupling::from_correspondences(
                c.source,
                c.target,
                bases[c.source].vectors(),
                &idx[0],
                bases[c.target].vectors(),
                &idx[1],
            )?)
        }
        Link::Functions(f) => {
            let (bs, bt) = (bases[f.source], bases[f.target]);
            Ok(Coupling::from_functions(
                f.source,
                f.target,
                bs.vectors(),
                joint_mass(&bs.laplacian.mass),
                f.functions_source.as_ref(),
                bt.vectors(),
                joint_mass(&bt.laplacian.mass),
                f.functions_target.as_ref(),
            )?)
        }
    }
}

/// The joint crate's view of a mass matrix.
fn joint_mass(mass: &cqhb_laplacian::Mass) -> cqhb_joint::Mass<'_> {
    match mass {
        cqhb_laplacian::Mass::Diagonal(d) => cqhb_joint::Mass::Diagonal(d),
        cqhb_laplacian::Mass::Full(m) => cqhb_joint::Mass::Sparse(m.as_ref()),
    }
}

/// [`Info`] of an optimization run.
fn info_of_run(method: Method, joint: CoupleInfo, converged: bool) -> Info {
    Info {
        method,
        initial_off_diagonal_ratio: joint.initial_off_diagonal_ratio,
        off_diagonal_ratio: joint.off_diagonal_ratio,
        initial_coupling_residual: joint.initial_coupling_residual,
        coupling_residual: joint.coupling_residual,
        optimizer: vec![joint.optimizer],
        converged,
        timings: Timings::default(),
    }
}

/// [`Info`] of the Procrustes limit or the bands: diagnostics of `a`, and
/// of the separate eigenbases $A_s = I_{k'\times k}$ as the start.
fn closed_form_info(
    method: Method,
    shapes: &[ShapeSpectrum],
    couplings: &[Coupling],
    a: &[Mat<f64>],
    optimizer: Vec<cqhb_joint::optimize::Info>,
) -> Info {
    let k = a.first().map_or(0, |m| m.ncols());
    let start: Vec<Mat<f64>> = shapes
        .iter()
        .map(|s| Mat::identity(s.k_prime(), k))
        .collect();
    Info {
        method,
        initial_off_diagonal_ratio: off_diagonal_ratios(shapes, &start),
        off_diagonal_ratio: off_diagonal_ratios(shapes, a),
        initial_coupling_residual: coupling_residuals(couplings, &start),
        coupling_residual: coupling_residuals(couplings, a),
        optimizer,
        converged: true,
        timings: Timings::default(),
    }
}
