//! Classification of degenerate faces (the operation behind
//! [`DegeneratePolicy`]): one pass over the faces that stores nothing per
//! face, deciding which faces contribute and the mollification shift
//! $\delta$. The geometry itself is computed later, on the fly, by
//! [`face_geometry`].

use cqhb_mesh::TriMesh;

use crate::cotan::{FaceGeometry, edge_sq_lengths, mollify_delta, triangle_margin};
use crate::error::LaplacianError;
use crate::info::DegenerateFaces;
use crate::params::DegeneratePolicy;

/// Which faces contribute, and how their geometry is computed.
#[derive(Debug, Clone)]
pub(crate) struct Classification {
    /// What was found.
    pub degenerate: DegenerateFaces,
    /// Mollification shift added to every edge length (0 if none).
    pub delta: f64,
    /// `None` when every face contributes, else the contributing faces.
    pub active: Option<Vec<bool>>,
    /// Number of contributing faces.
    pub n_active: usize,
}

impl Classification {
    /// Whether face `t` contributes.
    #[inline]
    pub fn is_active(&self, t: usize) -> bool {
        self.active.as_ref().is_none_or(|a| a[t])
    }
}

/// The geometry of mesh face `t` under a mollification shift `delta`: from
/// its edge vectors when `delta == 0`, else from its edge lengths plus
/// `delta`.
#[inline]
pub(crate) fn face_geometry(mesh: &TriMesh, t: usize, delta: f64) -> FaceGeometry {
    let p = mesh.corners(t);
    if delta > 0.0 {
        FaceGeometry::from_lengths(edge_sq_lengths(p).map(|s| s.sqrt() + delta))
    } else {
        FaceGeometry::from_positions(p)
    }
}

/// Applies `policy` to the faces of `mesh`.
///
/// # Errors
/// Under `Strict`, the first degenerate face ([`LaplacianError::RepeatedVertex`],
/// [`LaplacianError::DegenerateFace`]); [`LaplacianError::NoUsableFaces`]
/// when nothing is left.
pub(crate) fn classify(
    mesh: &TriMesh,
    policy: &DegeneratePolicy,
) -> Result<Classification, LaplacianError> {
    let tris = mesh.triangles();
    let mut degenerate = DegenerateFaces::default();
    let repeated = |t: &[u32; 3]| t[0] == t[1] || t[1] == t[2] || t[0] == t[2];
    let epsilon = match *policy {
        DegeneratePolicy::Strict { min_quality } => {
            for (t, tri) in tris.iter().enumerate() {
                if repeated(tri) {
                    return Err(LaplacianError::RepeatedVertex {
                        face: t,
                        vertices: *tri,
                    });
                }
                let g = FaceGeometry::from_positions(mesh.corners(t));
                let q = g.quality();
                if !(g.area > 0.0 && q >= min_quality) {
                    return Err(LaplacianError::DegenerateFace {
                        face: t,
                        quality: q,
                        min_quality,
                        area: g.area,
                    });
                }
            }
            return Ok(Classification {
                degenerate,
                delta: 0.0,
                active: None,
                n_active: tris.len(),
            });
        }
        DegeneratePolicy::Mollify { epsilon } | DegeneratePolicy::Skip { epsilon } => epsilon,
    };

    // Mean edge length and smallest triangle-inequality margin.
    let mut length_sum = 0.0;
    let mut min_margin = f64::INFINITY;
    let mut n_proper = 0usize;
    for (t, tri) in tris.iter().enumerate() {
        if repeated(tri) {
            degenerate.repeated_vertex.push(t);
            continue;
        }
        let len = edge_sq_lengths(mesh.corners(t)).map(f64::sqrt);
        length_sum += len[0] + len[1] + len[2];
        min_margin = min_margin.min(triangle_margin(len));
        n_proper += 1;
    }
    if n_proper == 0 {
        return Err(LaplacianError::NoUsableFaces {
            n_faces: tris.len(),
        });
    }
    let mean_length = length_sum / (3 * n_proper) as f64;
    let threshold = epsilon * mean_length;

    let mut delta = 0.0;
    let mut drop_collapsed = false;
    // (Positions are finite, so no margin is NaN.)
    if min_margin < threshold {
        // Rare: a second pass lists the collapsed faces.
        for (t, tri) in tris.iter().enumerate() {
            if !repeated(tri) {
                let len = edge_sq_lengths(mesh.corners(t)).map(f64::sqrt);
                if triangle_margin(len) < threshold {
                    degenerate.collapsed.push(t);
                }
            }
        }
        // Mollification repairs a few bad faces of a surface; when every
        // face is degenerate there is no surface to repair (a spectrum of
        // the shifted lengths alone would be made up).
        if degenerate.count() == tris.len() {
            return Err(LaplacianError::NoUsableFaces {
                n_faces: tris.len(),
            });
        }
        match policy {
            DegeneratePolicy::Mollify { .. } => {
                delta = mollify_delta(min_margin, mean_length, epsilon)
            }
            _ => drop_collapsed = true,
        }
    }

    let n_dropped = degenerate.repeated_vertex.len()
        + if drop_collapsed {
            degenerate.collapsed.len()
        } else {
            0
        };
    let active = (n_dropped > 0).then(|| {
        let mut a = vec![true; tris.len()];
        for &t in &degenerate.repeated_vertex {
            a[t] = false;
        }
        if drop_collapsed {
            for &t in &degenerate.collapsed {
                a[t] = false;
            }
        }
        a
    });
    let n_active = tris.len() - n_dropped;
    if n_active == 0 {
        return Err(LaplacianError::NoUsableFaces {
            n_faces: tris.len(),
        });
    }
    Ok(Classification {
        degenerate,
        delta,
        active,
        n_active,
    })
}
