//! Coupled bases of meshes from their eigenbases and point correspondences:
//! the paper's pipeline after the eigensolves.

use std::time::Instant;

use cqhb_joint::{CoupleInfo, CoupleParams, Coupling, JointError, ShapeSpectrum};
use faer::Mat;

use crate::basis::SpectralBasis;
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

/// What [`couple_bases`] returns.
#[derive(Debug, Clone)]
pub struct CoupledBases {
    /// Per shape, $A_s$ ($k'_s\times k$, $A_s^\top A_s = I$).
    pub coefficients: Vec<Mat<f64>>,
    /// Per shape, $\hat\Phi_s = \bar\Phi_s A_s$ ($n_s\times k$, $D_s$-orthonormal).
    pub bases: Vec<Mat<f64>>,
    /// The joint diagonalization's diagnostics (off/diag ratios and coupling
    /// residuals before and after, the optimizer's trace).
    pub info: CoupleInfo,
    /// Whether the optimizer met its stopping rule; `false` means the
    /// returned point is the best one found within the budget.
    pub converged: bool,
    /// Seconds in the optimization (coupling rows and diagnostics included).
    pub optimize_seconds: f64,
}

/// Couples the eigenbases `bases` through `correspondences` (a graph over
/// the shapes, one [`Correspondence`] per edge): solves the paper's problem
/// (eq. 11 by default, see [`cqhb_joint::couple`]) for one $A_s$ per shape.
///
/// A run that stops on its iteration budget is returned with
/// `converged = false` only when `accept_unconverged`; otherwise it is
/// [`JointError::NotConverged`] (which carries the best point).
///
/// # Errors
/// [`AppsError::VertexOutOfRange`] for a correspondence past the end of its
/// shape, [`AppsError::InvalidParameter`] for a shape index out of range,
/// [`AppsError::Joint`] from the optimization.
pub fn couple_bases(
    bases: &[&SpectralBasis],
    correspondences: &[Correspondence],
    params: &CoupleParams,
    accept_unconverged: bool,
) -> Result<CoupledBases, AppsError> {
    let t0 = Instant::now();
    let mut couplings = Vec::with_capacity(correspondences.len());
    for (e, c) in correspondences.iter().enumerate() {
        for s in [c.source, c.target] {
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
        couplings.push(Coupling::from_correspondences(
            c.source,
            c.target,
            bases[c.source].vectors(),
            &idx[0],
            bases[c.target].vectors(),
            &idx[1],
        )?);
    }
    let shapes: Vec<ShapeSpectrum> = bases
        .iter()
        .map(|b| ShapeSpectrum::new(b.values().to_vec()))
        .collect();
    let (coefficients, info, converged) = match cqhb_joint::couple(&shapes, &couplings, params) {
        Ok((a, info)) => (a, info, true),
        Err(JointError::NotConverged { best, info }) if accept_unconverged => (best, *info, false),
        Err(e) => return Err(e.into()),
    };
    let bases = bases
        .iter()
        .zip(&coefficients)
        .map(|(b, a)| cqhb_joint::diagnostics::coupled_basis(b.vectors(), a.as_ref()))
        .collect();
    Ok(CoupledBases {
        coefficients,
        bases,
        info,
        converged,
        optimize_seconds: t0.elapsed().as_secs_f64(),
    })
}
