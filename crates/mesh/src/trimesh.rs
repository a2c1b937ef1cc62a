//! The triangle mesh type and its per-element geometry.

use crate::error::MeshError;
use crate::vec3::{add, cross, norm, normalize, sub};

/// An axis-aligned bounding box.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Aabb {
    /// Smallest coordinate along each axis.
    pub min: [f64; 3],
    /// Largest coordinate along each axis.
    pub max: [f64; 3],
}

impl Aabb {
    /// Length of the box diagonal, `‖max − min‖`.
    pub fn diagonal(&self) -> f64 {
        norm(sub(self.max, self.min))
    }

    /// Side lengths `max − min`.
    pub fn extent(&self) -> [f64; 3] {
        sub(self.max, self.min)
    }
}

/// A triangle mesh: vertex positions and triangles indexing them.
///
/// # Invariants
///
/// Upheld by every constructor, so code that takes a `&TriMesh` need not
/// check them again:
///
/// - at least one vertex and one triangle;
/// - every coordinate is finite (no NaN, no ±∞);
/// - every triangle index is `< n_vertices()`, and `n_vertices() ≤ u32::MAX`.
///
/// *Not* guaranteed (they occur in real data, and
/// [`validate`](crate::validate::validate) reports them by index): manifoldness,
/// consistent orientation, absence of degenerate, duplicate or zero-area
/// triangles, absence of unreferenced vertices. A triangle may even repeat a
/// vertex (`[3, 3, 7]`); it has zero area.
///
/// Triangles are ordered counter-clockwise seen from outside for an outward
/// normal `(p1 − p0) × (p2 − p0)`. Units are those of the input file.
#[derive(Debug, Clone, PartialEq)]
pub struct TriMesh {
    positions: Vec<[f64; 3]>,
    triangles: Vec<[u32; 3]>,
}

impl TriMesh {
    /// Builds a mesh, checking the invariants.
    ///
    /// # Errors
    /// [`MeshError`] naming the first vertex or triangle that breaks an invariant.
    pub fn new(positions: Vec<[f64; 3]>, triangles: Vec<[u32; 3]>) -> Result<Self, MeshError> {
        if positions.is_empty() {
            return Err(MeshError::NoVertices);
        }
        if triangles.is_empty() {
            return Err(MeshError::NoTriangles);
        }
        if positions.len() > u32::MAX as usize {
            return Err(MeshError::TooManyVertices {
                n_vertices: positions.len(),
            });
        }
        check_finite(&positions)?;
        let n = positions.len();
        for (t, tri) in triangles.iter().enumerate() {
            for &i in tri {
                if i as usize >= n {
                    return Err(MeshError::IndexOutOfRange {
                        triangle: t,
                        index: u64::from(i),
                        n_vertices: n,
                    });
                }
            }
        }
        Ok(TriMesh {
            positions,
            triangles,
        })
    }

    /// The same connectivity with new vertex positions (another pose of the shape).
    ///
    /// # Errors
    /// [`MeshError::LengthMismatch`] when the count differs, [`MeshError::NonFinite`].
    pub fn with_positions(&self, positions: Vec<[f64; 3]>) -> Result<Self, MeshError> {
        if positions.len() != self.positions.len() {
            return Err(MeshError::LengthMismatch {
                what: "positions",
                expected: self.positions.len(),
                found: positions.len(),
            });
        }
        check_finite(&positions)?;
        Ok(TriMesh {
            positions,
            triangles: self.triangles.clone(),
        })
    }

    /// Vertex positions, `n_vertices × 3`.
    pub fn positions(&self) -> &[[f64; 3]] {
        &self.positions
    }

    /// Triangles, `n_triangles × 3`, 0-based vertex indices.
    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.triangles
    }

    /// Number of vertices `n`.
    pub fn n_vertices(&self) -> usize {
        self.positions.len()
    }

    /// Number of triangles.
    pub fn n_triangles(&self) -> usize {
        self.triangles.len()
    }

    /// Gives back the arrays.
    pub fn into_parts(self) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
        (self.positions, self.triangles)
    }

    /// The three corner positions of triangle `t`.
    ///
    /// # Panics
    /// If `t >= n_triangles()`.
    pub fn corners(&self, t: usize) -> [[f64; 3]; 3] {
        let [a, b, c] = self.triangles[t];
        [
            self.positions[a as usize],
            self.positions[b as usize],
            self.positions[c as usize],
        ]
    }

    /// Unnormalized normal `(p1 − p0) × (p2 − p0)` of triangle `t`; its length is twice the area.
    ///
    /// # Panics
    /// If `t >= n_triangles()`.
    pub fn triangle_cross(&self, t: usize) -> [f64; 3] {
        let [p0, p1, p2] = self.corners(t);
        cross(sub(p1, p0), sub(p2, p0))
    }

    /// Area of every triangle (units²).
    pub fn face_areas(&self) -> Vec<f64> {
        (0..self.n_triangles())
            .map(|t| 0.5 * norm(self.triangle_cross(t)))
            .collect()
    }

    /// Unit normal of every triangle; `[0, 0, 0]` for a zero-area triangle.
    pub fn face_normals(&self) -> Vec<[f64; 3]> {
        (0..self.n_triangles())
            .map(|t| normalize(self.triangle_cross(t)))
            .collect()
    }

    /// Area-weighted unit vertex normals; `[0, 0, 0]` where no triangle with area touches the vertex.
    pub fn vertex_normals(&self) -> Vec<[f64; 3]> {
        let mut acc = vec![[0.0; 3]; self.n_vertices()];
        for (t, tri) in self.triangles.iter().enumerate() {
            let c = self.triangle_cross(t);
            for &i in tri {
                acc[i as usize] = add(acc[i as usize], c);
            }
        }
        acc.into_iter().map(normalize).collect()
    }

    /// Total surface area (units²).
    pub fn total_area(&self) -> f64 {
        // A plain f64 sum: its relative rounding error, at most ~F·ε, stays
        // below 1e-9 even for 10^6 triangles.
        self.face_areas().iter().sum()
    }

    /// Bounding box of all vertices (referenced or not).
    pub fn bounding_box(&self) -> Aabb {
        let mut min = [f64::INFINITY; 3];
        let mut max = [f64::NEG_INFINITY; 3];
        for p in &self.positions {
            for k in 0..3 {
                min[k] = min[k].min(p[k]);
                max[k] = max[k].max(p[k]);
            }
        }
        Aabb { min, max }
    }

    /// Lengths of the three edges of triangle `t`, opposite corners 0, 1, 2.
    ///
    /// # Panics
    /// If `t >= n_triangles()`.
    pub fn edge_lengths(&self, t: usize) -> [f64; 3] {
        let [p0, p1, p2] = self.corners(t);
        [norm(sub(p2, p1)), norm(sub(p0, p2)), norm(sub(p1, p0))]
    }
}

fn check_finite(positions: &[[f64; 3]]) -> Result<(), MeshError> {
    for (v, p) in positions.iter().enumerate() {
        for (k, &x) in p.iter().enumerate() {
            if !x.is_finite() {
                return Err(MeshError::NonFinite {
                    vertex: v,
                    axis: ['x', 'y', 'z'][k],
                    value: x,
                });
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn two_triangles() -> TriMesh {
        TriMesh::new(
            vec![
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [0.0, 1.0, 0.0],
                [1.0, 1.0, 0.0],
            ],
            vec![[0, 1, 2], [1, 3, 2]],
        )
        .unwrap()
    }

    #[test]
    fn areas_normals_bbox() {
        let m = two_triangles();
        assert_eq!(m.face_areas(), vec![0.5, 0.5]);
        assert_eq!(m.total_area(), 1.0);
        assert_eq!(m.face_normals(), vec![[0.0, 0.0, 1.0]; 2]);
        assert_eq!(m.vertex_normals(), vec![[0.0, 0.0, 1.0]; 4]);
        let b = m.bounding_box();
        assert_eq!(b.min, [0.0; 3]);
        assert_eq!(b.max, [1.0, 1.0, 0.0]);
        assert!((b.diagonal() - 2f64.sqrt()).abs() < 1e-15);
        assert_eq!(m.edge_lengths(0), [2f64.sqrt(), 1.0, 1.0]);
    }

    #[test]
    fn invariants_are_checked() {
        assert_eq!(
            TriMesh::new(vec![], vec![[0, 1, 2]]),
            Err(MeshError::NoVertices)
        );
        assert_eq!(
            TriMesh::new(vec![[0.0; 3]], vec![]),
            Err(MeshError::NoTriangles)
        );
        assert!(matches!(
            TriMesh::new(vec![[0.0, f64::NAN, 0.0]; 3], vec![[0, 1, 2]]),
            Err(MeshError::NonFinite {
                vertex: 0,
                axis: 'y',
                ..
            })
        ));
        assert_eq!(
            TriMesh::new(vec![[0.0; 3]; 3], vec![[0, 1, 2], [0, 1, 3]]),
            Err(MeshError::IndexOutOfRange {
                triangle: 1,
                index: 3,
                n_vertices: 3
            })
        );
        let m = two_triangles();
        assert!(m.with_positions(vec![[0.0; 3]; 3]).is_err());
        assert!(m.with_positions(vec![[2.0; 3]; 4]).is_ok());
    }
}
