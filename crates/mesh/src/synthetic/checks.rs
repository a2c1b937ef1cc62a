//! Independent checks shared by the tests of the synthetic shapes.
//!
//! Written with hash maps rather than with [`super::edges`], so that the
//! tests do not trust the code they test.

use std::collections::{HashMap, HashSet};

use crate::trimesh::TriMesh;
use crate::vec3::{cross, dot};

/// Number of unique undirected edges `{a, b}`, `a ≠ b`.
pub(super) fn unique_edge_count(mesh: &TriMesh) -> usize {
    let mut set = HashSet::new();
    for t in mesh.triangles() {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            if a != b {
                set.insert((a.min(b), a.max(b)));
            }
        }
    }
    set.len()
}

/// Number of undirected edges used by exactly one triangle.
pub(super) fn boundary_edge_count(mesh: &TriMesh) -> usize {
    let mut count: HashMap<(u32, u32), usize> = HashMap::new();
    for t in mesh.triangles() {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            *count.entry((a.min(b), a.max(b))).or_default() += 1;
        }
    }
    count.values().filter(|&&c| c == 1).count()
}

/// Euler characteristic `V − E + F`.
pub(super) fn euler_characteristic(mesh: &TriMesh) -> i64 {
    mesh.n_vertices() as i64 - unique_edge_count(mesh) as i64 + mesh.n_triangles() as i64
}

/// Asserts that every directed edge `a → b` occurs exactly once and its
/// reverse `b → a` exactly once too: every edge is shared by exactly two
/// triangles with opposite orientations (closed, consistently oriented).
pub(super) fn assert_closed_and_oriented(mesh: &TriMesh) {
    let mut directed: HashMap<(u32, u32), usize> = HashMap::new();
    for t in mesh.triangles() {
        for k in 0..3 {
            *directed.entry((t[k], t[(k + 1) % 3])).or_default() += 1;
        }
    }
    for (&(a, b), &c) in &directed {
        assert_ne!(a, b, "degenerate triangle side {a}–{b}");
        assert_eq!(c, 1, "directed edge {a}→{b} occurs {c} times");
        assert_eq!(
            directed.get(&(b, a)),
            Some(&1),
            "edge {a}→{b} has no opposite half-edge"
        );
    }
}

/// Signed enclosed volume `Σ p0 · (p1 × p2) / 6`; positive for outward orientation.
pub(super) fn signed_volume(mesh: &TriMesh) -> f64 {
    (0..mesh.n_triangles())
        .map(|t| {
            let [p0, p1, p2] = mesh.corners(t);
            dot(p0, cross(p1, p2)) / 6.0
        })
        .sum()
}
