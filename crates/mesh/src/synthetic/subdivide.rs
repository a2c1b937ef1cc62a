//! Midpoint (1-to-4) subdivision of any triangle mesh.

use super::SyntheticError;
use super::check_vertex_count;
use super::edges::{Edges, NO_EDGE};
use crate::trimesh::TriMesh;
use crate::vec3::{add, scale};

/// Splits every triangle into four at its edge midpoints, keeping every
/// position on the plane of its original triangle (no smoothing), so the
/// surface and its total area are unchanged.
///
/// Vertices `0..n` are the input vertices, unchanged (unreferenced ones
/// included); vertex `n + e` is the midpoint of the `e`-th unique edge, the
/// edges being sorted by their `(min, max)` vertex pair. The result has
/// `n + E` vertices (`E` unique edges) and `4 F` triangles: triangle
/// `[p0, p1, p2]` with midpoints `m0` of `p0 p1`, `m1` of `p1 p2`, `m2` of
/// `p2 p0` becomes, at indices `4 t .. 4 t + 4`,
/// `[p0, m0, m2]`, `[m0, p1, m1]`, `[m2, m1, p2]`, `[m0, m1, m2]`, all with
/// the orientation of their parent.
///
/// A midpoint is shared by every triangle on its edge, also on a
/// non-manifold edge. A triangle side whose two corners are the same vertex
/// (as in `[3, 3, 7]`) is not an edge and its "midpoint" is that vertex, so
/// a degenerate triangle splits deterministically into four degenerate
/// triangles without creating a new vertex for that side.
///
/// Used to make large versions of real meshes for scaling benchmarks;
/// `subdivide_midpoint` of `icosphere(l)` has exactly the connectivity of
/// `icosphere(l + 1)`.
///
/// # Panics
/// If the result would have more than `u32::MAX` vertices; that needs an
/// input of more than two billion vertices and edges, whose subdivision
/// would not fit in memory anyway. Nothing else can fail: the input is a
/// valid [`TriMesh`] and midpoints of finite points are finite.
pub fn subdivide_midpoint(mesh: &TriMesh) -> TriMesh {
    let Split {
        endpoints,
        triangles,
    } = split4(mesh.n_vertices(), mesh.triangles(), "subdivided mesh")
        .expect("the subdivided mesh has at most u32::MAX vertices");
    let mut positions = mesh.positions().to_vec();
    positions.reserve_exact(endpoints.len());
    for [a, b] in endpoints {
        let mid = scale(add(positions[a as usize], positions[b as usize]), 0.5);
        positions.push(mid);
    }
    TriMesh::new(positions, triangles).expect("midpoint subdivision keeps the mesh invariants")
}

/// Connectivity of one midpoint subdivision step, from [`split4`].
pub(super) struct Split {
    /// Unique edges `[a, b]`, `a < b`, sorted; the midpoint of edge `e` is
    /// vertex `n_vertices + e`.
    pub(super) endpoints: Vec<[u32; 2]>,
    /// The `4 F` new triangles.
    pub(super) triangles: Vec<[u32; 3]>,
}

/// Connectivity of one midpoint subdivision step: the unique edges (whose
/// midpoints become vertices `n_vertices + e`, in this order) and the `4 F`
/// new triangles, as described at [`subdivide_midpoint`].
///
/// # Errors
/// [`SyntheticError::TooManyVertices`] (naming `shape`) if `n_vertices + E`
/// exceeds `u32::MAX`.
pub(super) fn split4(
    n_vertices: usize,
    triangles: &[[u32; 3]],
    shape: &'static str,
) -> Result<Split, SyntheticError> {
    let edges = Edges::new(triangles);
    let total = n_vertices as u128 + edges.endpoints.len() as u128;
    check_vertex_count(shape, total)?;
    // Both fit in u32 now.
    let base = n_vertices as u32;
    let mut out = Vec::with_capacity(4 * triangles.len());
    for (t, &[p0, p1, p2]) in triangles.iter().enumerate() {
        let corner = [p0, p1, p2];
        let mid = |k: usize| match edges.side_edge[3 * t + k] {
            NO_EDGE => corner[k],
            e => base + e,
        };
        let (m0, m1, m2) = (mid(0), mid(1), mid(2));
        out.push([p0, m0, m2]);
        out.push([m0, p1, m1]);
        out.push([m2, m1, p2]);
        out.push([m0, m1, m2]);
    }
    Ok(Split {
        endpoints: edges.endpoints,
        triangles: out,
    })
}

#[cfg(test)]
mod tests {
    use super::super::checks::{assert_closed_and_oriented, unique_edge_count};
    use super::super::{grid, icosphere, torus};
    use super::*;

    fn assert_area_kept(mesh: &TriMesh) {
        let s = subdivide_midpoint(mesh);
        let (a0, a1) = (mesh.total_area(), s.total_area());
        assert!(
            (a1 - a0).abs() <= 1e-12 * a0,
            "area {a0} became {a1} after subdivision"
        );
        assert_eq!(s.n_vertices(), mesh.n_vertices() + unique_edge_count(mesh));
        assert_eq!(s.n_triangles(), 4 * mesh.n_triangles());
        // The original vertices are untouched.
        assert_eq!(&s.positions()[..mesh.n_vertices()], mesh.positions());
    }

    #[test]
    fn subdivide_keeps_area_and_counts() {
        assert_area_kept(&icosphere(2).unwrap());
        assert_area_kept(&grid(3, 5, 2.0, 0.7).unwrap());
        assert_area_kept(&torus(12, 7, 2.0, 0.5).unwrap());
    }

    #[test]
    fn subdivide_keeps_closed_oriented_surfaces_closed_and_oriented() {
        let s = subdivide_midpoint(&torus(10, 6, 3.0, 1.0).unwrap());
        assert_closed_and_oriented(&s);
        let s = subdivide_midpoint(&icosphere(1).unwrap());
        assert_closed_and_oriented(&s);
    }

    #[test]
    fn subdivide_icosphere_gives_next_level_connectivity() {
        for level in 0..3 {
            let s = subdivide_midpoint(&icosphere(level).unwrap());
            let next = icosphere(level + 1).unwrap();
            assert_eq!(s.triangles(), next.triangles());
            // Positions differ only by the projection onto the sphere.
            for (p, q) in s.positions().iter().zip(next.positions()) {
                let n = crate::vec3::norm(*p);
                for k in 0..3 {
                    assert!((p[k] / n - q[k]).abs() < 1e-15);
                }
            }
        }
    }

    #[test]
    fn subdivide_handles_non_manifold_and_degenerate_triangles() {
        // Three triangles on edge 0–1 (non-manifold), one triangle with a
        // repeated vertex, one fully collapsed triangle, one unreferenced vertex.
        let positions = vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, -1.0, 0.0],
            [0.0, 0.0, 1.0],
            [5.0, 5.0, 5.0],
        ];
        let triangles = vec![[0, 1, 2], [1, 0, 3], [0, 1, 4], [2, 2, 4], [3, 3, 3]];
        let mesh = TriMesh::new(positions, triangles).unwrap();
        let s = subdivide_midpoint(&mesh);
        // Unique edges: 0–1, 0–2, 0–3, 0–4, 1–2, 1–3, 1–4, 2–4.
        assert_eq!(unique_edge_count(&mesh), 8);
        assert_eq!(s.n_vertices(), 6 + 8);
        assert_eq!(s.n_triangles(), 20);
        // The midpoint of 0–1 is shared by the three triangles on it.
        let m01 = 6;
        assert_eq!(s.positions()[m01], [0.5, 0.0, 0.0]);
        for t in 0..3 {
            assert!(
                s.triangles()[4 * t..4 * t + 4]
                    .iter()
                    .any(|tri| tri.contains(&(m01 as u32)))
            );
        }
        // [2, 2, 4]: side 2–2 keeps vertex 2, sides 2–4 and 4–2 share one midpoint.
        let m24 = 6 + 7;
        assert_eq!(
            &s.triangles()[12..16],
            &[[2, 2, m24], [2, 2, m24], [m24, m24, 4], [2, m24, m24]]
        );
        assert_eq!(&s.triangles()[16..20], &[[3, 3, 3]; 4]);
        assert!((s.total_area() - mesh.total_area()).abs() < 1e-15);
        // Deterministic.
        assert_eq!(subdivide_midpoint(&mesh), s);
    }
}
