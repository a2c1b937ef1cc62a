//! The main entry: classify faces → (optionally) intrinsic Delaunay →
//! pattern → one fused pass over the faces for $W$ and $D$.

use std::time::Instant;

use cqhb_mesh::TriMesh;

use crate::cotan::{FaceGeometry, edge_sq_lengths};
use crate::degenerate::{Classification, classify, face_geometry};
use crate::error::LaplacianError;
use crate::info::{Info, PhaseSeconds};
use crate::intrinsic::IntrinsicTriangulation;
use crate::laplacian::Laplacian;
use crate::mass::{Mass, MassAccumulator};
use crate::params::Params;
use crate::pattern::Pattern;
use crate::stiffness::StiffnessAccumulator;

/// Assembles the cotangent stiffness $W$ and the mass $D$ of `mesh`.
///
/// Steps: (1) every face is classified (one pass, nothing stored per face):
/// degenerate faces are mollified, dropped or refused according to
/// [`Params::degenerate`]; (2) with [`Params::intrinsic_delaunay`], the
/// contributing faces become an intrinsic triangulation that is flipped to
/// Delaunay; (3) the sparsity pattern is built from the faces' edges;
/// (4) one pass over the faces computes each face's geometry and adds its
/// contributions to $W$ and $D$.
///
/// Cost: $O(F)$ plus a tiny sort per vertex (see the crate docs).
///
/// # Errors
/// [`LaplacianError::InvalidParameter`]; under
/// [`DegeneratePolicy::Strict`](crate::DegeneratePolicy::Strict) the first
/// degenerate face; [`LaplacianError::NonFiniteFace`];
/// [`LaplacianError::NoUsableFaces`]; [`LaplacianError::TooLarge`]; with
/// intrinsic Delaunay also [`LaplacianError::NonManifoldEdge`],
/// [`LaplacianError::InconsistentOrientation`] and
/// [`LaplacianError::FlipLimit`].
pub fn assemble(mesh: &TriMesh, params: &Params) -> Result<(Laplacian, Info), LaplacianError> {
    let start = Instant::now();
    params.validate()?;
    let n = mesh.n_vertices();
    let class = classify(mesh, &params.degenerate)?;
    let mut phases = PhaseSeconds {
        classify: start.elapsed().as_secs_f64(),
        ..PhaseSeconds::default()
    };
    let lap = |t: &mut Instant| {
        let now = Instant::now();
        let dt = (now - *t).as_secs_f64();
        *t = now;
        dt
    };
    let mut clock = Instant::now();

    let (pattern, w_values, mass, flips, non_delaunay_edges) = if params.intrinsic_delaunay {
        let mut tri = intrinsic_triangulation(mesh, &class)?;
        let flips = tri.flip_to_delaunay(&params.delaunay)?;
        let non_delaunay = tri.non_delaunay_edges(params.delaunay.tolerance);
        let (faces, geom) = tri.face_data()?;
        phases.intrinsic = lap(&mut clock);
        let pattern = Pattern::new(n, &faces, None)?;
        phases.pattern = lap(&mut clock);
        // An intrinsic edge judged Delaunay within the tolerance has weight
        // ≤ tolerance / 2; two parallel edges between the same vertices, ≤ tolerance.
        let (w, d) = accumulate(
            &pattern,
            params,
            params.delaunay.tolerance,
            &faces,
            None,
            |f| Ok(geom[f]),
        )?;
        (pattern, w, d, flips, non_delaunay)
    } else {
        let faces = mesh.triangles();
        let active = class.active.as_deref();
        let pattern = Pattern::new(n, faces, active)?;
        phases.pattern = lap(&mut clock);
        let delta = class.delta;
        let (w, d) = accumulate(&pattern, params, 0.0, faces, active, |t| {
            let g = face_geometry(mesh, t, delta);
            if g.is_finite() {
                Ok(g)
            } else {
                Err(LaplacianError::NonFiniteFace {
                    face: t,
                    intrinsic: false,
                    what: if g.area.is_finite() {
                        "cotangents"
                    } else {
                        "area"
                    },
                })
            }
        })?;
        (pattern, w, d, 0, 0)
    };

    let unused_vertices = (0..n)
        .filter(|&c| pattern.col_ptr[c + 1] - pattern.col_ptr[c] == 1)
        .map(|c| c as u32)
        .collect();
    let nnz = pattern.nnz();
    let stiffness = pattern.into_faer(w_values);
    phases.accumulate = lap(&mut clock);
    let info = Info {
        n,
        nnz,
        n_faces: mesh.n_triangles(),
        n_faces_used: class.n_active,
        area: mass.total(),
        degenerate: class.degenerate,
        mollify_delta: class.delta,
        mass_kind: params.mass,
        degenerate_policy: params.degenerate,
        intrinsic_delaunay: params.intrinsic_delaunay,
        flips,
        non_delaunay_edges,
        unused_vertices,
        assembly_seconds: start.elapsed().as_secs_f64(),
        phase_seconds: phases,
    };
    Ok((Laplacian { stiffness, mass }, info))
}

/// One pass over the active faces adding each face's geometry `geom(f)` to
/// $W$ and $D$; returns the values of $W$ in `pattern` and the mass.
fn accumulate(
    pattern: &Pattern,
    params: &Params,
    round_to_zero: f64,
    faces: &[[u32; 3]],
    active: Option<&[bool]>,
    geom: impl Fn(usize) -> Result<FaceGeometry, LaplacianError>,
) -> Result<(Vec<f64>, Mass), LaplacianError> {
    let mut w = StiffnessAccumulator::new(pattern);
    let mut d = MassAccumulator::new(params.mass, pattern);
    for ((f, tri), sides) in faces
        .iter()
        .enumerate()
        .zip(pattern.side_edge.chunks_exact(3))
    {
        if active.is_some_and(|a| !a[f]) {
            continue;
        }
        let g = geom(f)?;
        w.add_face(sides, &g);
        d.add_face(tri, sides, &g);
    }
    Ok((w.finish(pattern, round_to_zero), d.finish(pattern)))
}

/// The intrinsic triangulation of the contributing faces, with the initial
/// lengths of the chosen metric (Euclidean plus the mollification shift)
/// and, for each face, exactly the geometry the plain path would use.
fn intrinsic_triangulation(
    mesh: &TriMesh,
    class: &Classification,
) -> Result<IntrinsicTriangulation, LaplacianError> {
    let mut origin = Vec::with_capacity(class.n_active);
    let mut faces = Vec::with_capacity(class.n_active);
    let mut lengths = Vec::with_capacity(class.n_active);
    let mut geom = Vec::with_capacity(class.n_active);
    for (t, &tri) in mesh.triangles().iter().enumerate() {
        if !class.is_active(t) {
            continue;
        }
        let p = mesh.corners(t);
        origin.push(t);
        faces.push(tri);
        lengths.push(edge_sq_lengths(p).map(|s| s.sqrt() + class.delta));
        geom.push(face_geometry(mesh, t, class.delta));
    }
    IntrinsicTriangulation::with_geometry(mesh.n_vertices(), &faces, &lengths, geom).map_err(|e| {
        match e {
            // Report mesh faces, not the indices of the kept ones.
            LaplacianError::NonFiniteFace { face, what, .. } => LaplacianError::NonFiniteFace {
                face: origin[face],
                intrinsic: false,
                what,
            },
            other => other,
        }
    })
}
