//! Mesh validation: a report that names every suspicious element by index.
//!
//! Nothing here rejects a mesh: real inputs have boundaries, slits,
//! non-manifold spots and slivers, and each later algorithm decides what it
//! can live with (the Laplacian's strict mode, for instance, refuses
//! degenerate triangles). [`ValidationReport::findings`] lists the problems
//! in words.
//!
//! # Triangle quality
//!
//! The quality of a triangle with area `A` and edge lengths `a, b, c` is
//!
//! ```text
//! q = 4√3 · A / (a² + b² + c²)  ∈ [0, 1],
//! ```
//!
//! 1 for an equilateral triangle, 0 for a degenerate one, and invariant under
//! scaling. For a sliver with smallest angle θ, `q ≈ √3 · θ`, so the default
//! [`ValidateParams::near_degenerate_quality`] `= 1e-3` flags angles below
//! about 0.03°, where a cotangent weight exceeds ~1700.

use serde::Serialize;

use crate::topology::Topology;
use crate::trimesh::{Aabb, TriMesh};

/// Thresholds of [`validate_with`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ValidateParams {
    /// A triangle with quality `q` at most this is *zero-area*. Default `1e-14`
    /// (a few ulps of the squared edge lengths: area lost to rounding).
    pub zero_area_quality: f64,
    /// A triangle with quality below this (and above the zero-area threshold)
    /// is *near-degenerate*. Default `1e-3`.
    pub near_degenerate_quality: f64,
}

impl Default for ValidateParams {
    fn default() -> Self {
        ValidateParams {
            zero_area_quality: 1e-14,
            near_degenerate_quality: 1e-3,
        }
    }
}

/// What [`validate`] found. Indices are 0-based; edges are `[i, j]` with `i < j`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ValidationReport {
    /// Number of vertices.
    pub vertices: usize,
    /// Number of triangles.
    pub faces: usize,
    /// Number of unique edges.
    pub edges: usize,
    /// Total surface area (units²).
    pub area: f64,
    /// Bounding box of all vertices.
    pub bounding_box: Aabb,
    /// Connected components (through shared vertices).
    pub components: usize,
    /// Number of closed boundary loops (0 for a watertight mesh).
    pub boundary_loops: usize,
    /// Number of boundary edges.
    pub boundary_edges: usize,
    /// `V − E + F` over referenced vertices.
    pub euler_characteristic: i64,
    /// Total genus, when the mesh is a consistently oriented manifold.
    pub genus: Option<u32>,
    /// Edges shared by three or more triangles.
    pub nonmanifold_edges: Vec<[u32; 2]>,
    /// Vertices where separate fans of triangles meet.
    pub nonmanifold_vertices: Vec<u32>,
    /// Interior edges whose two triangles disagree on orientation.
    pub inconsistently_oriented_edges: Vec<[u32; 2]>,
    /// Vertices no triangle uses.
    pub unreferenced_vertices: Vec<u32>,
    /// Triangles with the same vertex set as an earlier one: `[earlier, later]`.
    pub duplicate_faces: Vec<[usize; 2]>,
    /// Triangles that repeat a vertex or have (numerically) zero area.
    pub zero_area_faces: Vec<usize>,
    /// Triangles with quality below [`ValidateParams::near_degenerate_quality`].
    pub near_degenerate_faces: Vec<usize>,
    /// Smallest triangle quality in the mesh.
    pub min_quality: f64,
}

impl ValidationReport {
    /// Whether nothing suspicious was found (a boundary is not suspicious).
    pub fn is_clean(&self) -> bool {
        self.findings().is_empty()
    }

    /// Whether every edge has at most two triangles and every vertex one fan.
    pub fn is_manifold(&self) -> bool {
        self.nonmanifold_edges.is_empty() && self.nonmanifold_vertices.is_empty()
    }

    /// One line per kind of problem, naming up to eight elements each.
    pub fn findings(&self) -> Vec<String> {
        let mut out = Vec::new();
        let mut add = |n: usize, what: &str, list: Vec<String>| {
            if n > 0 {
                let shown: Vec<String> = list.into_iter().take(8).collect();
                let more = if n > shown.len() { ", …" } else { "" };
                out.push(format!("{n} {what}: {}{more}", shown.join(", ")));
            }
        };
        let edges = |e: &[[u32; 2]]| e.iter().map(|[a, b]| format!("{a}–{b}")).collect();
        let items = |e: &[u32]| e.iter().map(|v| v.to_string()).collect();
        let faces = |e: &[usize]| e.iter().map(|v| v.to_string()).collect();
        add(
            self.nonmanifold_edges.len(),
            "non-manifold edges",
            edges(&self.nonmanifold_edges),
        );
        add(
            self.nonmanifold_vertices.len(),
            "non-manifold vertices",
            items(&self.nonmanifold_vertices),
        );
        add(
            self.inconsistently_oriented_edges.len(),
            "inconsistently oriented edges",
            edges(&self.inconsistently_oriented_edges),
        );
        add(
            self.unreferenced_vertices.len(),
            "unreferenced vertices",
            items(&self.unreferenced_vertices),
        );
        add(
            self.duplicate_faces.len(),
            "duplicate faces",
            self.duplicate_faces
                .iter()
                .map(|[a, b]| format!("{b} (= {a})"))
                .collect(),
        );
        add(
            self.zero_area_faces.len(),
            "zero-area faces",
            faces(&self.zero_area_faces),
        );
        add(
            self.near_degenerate_faces.len(),
            "near-degenerate faces",
            faces(&self.near_degenerate_faces),
        );
        out
    }
}

/// The quality `4√3·A / (a² + b² + c²)` of triangle `t` (see the module docs).
///
/// # Panics
/// If `t >= mesh.n_triangles()`.
pub fn triangle_quality(mesh: &TriMesh, t: usize) -> f64 {
    let [a, b, c] = mesh.edge_lengths(t);
    let s = a * a + b * b + c * c;
    if s == 0.0 {
        return 0.0;
    }
    let area = 0.5 * crate::vec3::norm(mesh.triangle_cross(t));
    (4.0 * 3f64.sqrt() * area / s).min(1.0)
}

/// Validates with the default thresholds.
pub fn validate(mesh: &TriMesh) -> ValidationReport {
    validate_with(mesh, &ValidateParams::default())
}

/// Validates with explicit thresholds.
pub fn validate_with(mesh: &TriMesh, params: &ValidateParams) -> ValidationReport {
    validate_topology(mesh, &Topology::new(mesh), params)
}

/// Validates, reusing an already computed [`Topology`] of `mesh`.
pub fn validate_topology(
    mesh: &TriMesh,
    topo: &Topology,
    params: &ValidateParams,
) -> ValidationReport {
    let mut zero_area_faces = Vec::new();
    let mut near_degenerate_faces = Vec::new();
    let mut min_quality = f64::INFINITY;
    for (t, tri) in mesh.triangles().iter().enumerate() {
        let repeated = tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2];
        let q = if repeated {
            0.0
        } else {
            triangle_quality(mesh, t)
        };
        min_quality = min_quality.min(q);
        if repeated || q <= params.zero_area_quality {
            zero_area_faces.push(t);
        } else if q < params.near_degenerate_quality {
            near_degenerate_faces.push(t);
        }
    }

    let mut keyed: Vec<([u32; 3], usize)> = mesh
        .triangles()
        .iter()
        .enumerate()
        .map(|(t, tri)| {
            let mut k = *tri;
            k.sort_unstable();
            (k, t)
        })
        .collect();
    keyed.sort_unstable();
    let mut duplicate_faces = Vec::new();
    let mut i = 0;
    while i < keyed.len() {
        let mut j = i + 1;
        while j < keyed.len() && keyed[j].0 == keyed[i].0 {
            duplicate_faces.push([keyed[i].1, keyed[j].1]);
            j += 1;
        }
        i = j;
    }
    duplicate_faces.sort_unstable_by_key(|d| d[1]);

    ValidationReport {
        vertices: mesh.n_vertices(),
        faces: mesh.n_triangles(),
        edges: topo.edges().len(),
        area: mesh.total_area(),
        bounding_box: mesh.bounding_box(),
        components: topo.n_components(),
        boundary_loops: topo.boundary_loops().len(),
        boundary_edges: topo.boundary_edges().len(),
        euler_characteristic: topo.euler_characteristic(mesh.n_triangles()),
        genus: topo.genus(mesh.n_triangles()),
        nonmanifold_edges: topo.nonmanifold_edges(),
        nonmanifold_vertices: topo.nonmanifold_vertices().to_vec(),
        inconsistently_oriented_edges: topo.inconsistent_edges(),
        unreferenced_vertices: topo.unreferenced_vertices(),
        duplicate_faces,
        zero_area_faces,
        near_degenerate_faces,
        min_quality,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clean_square() {
        let m = TriMesh::new(
            vec![
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [1.0, 1.0, 0.0],
                [0.0, 1.0, 0.0],
            ],
            vec![[0, 1, 2], [0, 2, 3]],
        )
        .unwrap();
        let r = validate(&m);
        assert!(r.is_clean(), "{:?}", r.findings());
        assert_eq!((r.vertices, r.faces, r.edges), (4, 2, 5));
        assert_eq!(r.boundary_loops, 1);
        assert_eq!(r.genus, Some(0));
        assert_eq!(r.area, 1.0);
        // An isosceles right triangle: q = 4√3·(1/2)/(1+1+2).
        assert!((r.min_quality - 3f64.sqrt() / 2.0).abs() < 1e-15);
    }

    #[test]
    fn names_every_problem() {
        let m = TriMesh::new(
            vec![
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [0.0, 1.0, 0.0],
                [2.0, 0.0, 0.0],
                [9.0, 9.0, 9.0],
                [0.5, 1e-6, 0.0],
            ],
            vec![[0, 1, 2], [2, 1, 0], [0, 1, 3], [0, 0, 1], [0, 1, 5]],
        )
        .unwrap();
        let r = validate(&m);
        assert_eq!(r.duplicate_faces, vec![[0, 1]]);
        assert_eq!(r.zero_area_faces, vec![2, 3]);
        assert_eq!(r.near_degenerate_faces, vec![4]);
        assert_eq!(r.unreferenced_vertices, vec![4]);
        assert_eq!(r.nonmanifold_edges, vec![[0, 1]]);
        let f = r.findings();
        assert!(
            f.iter()
                .any(|l| l.starts_with("1 duplicate faces: 1 (= 0)")),
            "{f:?}"
        );
        assert!(
            f.iter()
                .any(|l| l.starts_with("1 unreferenced vertices: 4")),
            "{f:?}"
        );
        assert!(!r.is_clean());
        assert_eq!(r.genus, None);
    }

    #[test]
    fn quality_is_scale_invariant() {
        for s in [1e-8, 1.0, 1e8] {
            let m = TriMesh::new(
                vec![
                    [0.0, 0.0, 0.0],
                    [s, 0.0, 0.0],
                    [0.5 * s, 0.75f64.sqrt() * s, 0.0],
                ],
                vec![[0, 1, 2]],
            )
            .unwrap();
            assert!((triangle_quality(&m, 0) - 1.0).abs() < 1e-12);
        }
    }
}
