//! Intrinsic Delaunay by edge flips (Bobenko & Springborn 2007; Sharp,
//! Soliman & Crane 2019, Algorithm 1).
//!
//! An interior edge with opposite angles $\alpha, \beta$ is *Delaunay* when
//! $\cot\alpha + \cot\beta \ge 0$, equivalently $\alpha + \beta \le \pi$.
//! A non-Delaunay edge always bounds a strictly convex quadrilateral, so it
//! can be flipped, and each flip strictly decreases the Dirichlet energy of
//! the piecewise-linear interpolant of a generic function; the algorithm
//! terminates with every edge Delaunay. The cotangent stiffness of the
//! result has $w_{ij} = -\frac12 (\cot\alpha + \cot\beta) \le 0$ on every
//! interior edge. A boundary edge has a single opposite angle and cannot be
//! flipped: its weight $-\frac12 \cot\theta$ stays positive when that angle
//! is obtuse, so on a mesh with boundary the sign guarantee covers interior
//! edges only.

use super::{IntrinsicTriangulation, NONE};
use crate::error::LaplacianError;
use crate::params::DelaunayParams;

impl IntrinsicTriangulation {
    /// Cotangent of the angle opposite half-edge `h` in its own face, from
    /// the face's cached geometry (the value the assembly will use).
    fn opposite_cot(&self, h: usize) -> f64 {
        // Half-edge 3 f + k runs from corner k to k + 1: opposite corner k + 2.
        self.geom[h / 3].cot[(h % 3 + 2) % 3]
    }

    /// $\cot\alpha + \cot\beta$ of the edge of half-edge `h` (the single
    /// cotangent on a boundary edge).
    ///
    /// # Panics
    /// If `h >= 3 n_faces()`.
    pub fn edge_cot_sum(&self, h: usize) -> f64 {
        let t = self.twin[h];
        let c = self.opposite_cot(h);
        if t == NONE {
            c
        } else {
            c + self.opposite_cot(t)
        }
    }

    /// Flips interior edges until every one satisfies
    /// $\cot\alpha + \cot\beta \ge -$[`tolerance`](DelaunayParams::tolerance),
    /// and returns the number of flips.
    ///
    /// A stack starts with every interior edge; a flip pushes the four edges
    /// of its quadrilateral. An edge whose flip is geometrically impossible
    /// in floating point (see [`non_delaunay_edges`](Self::non_delaunay_edges))
    /// is left as it is.
    ///
    /// # Errors
    /// [`LaplacianError::FlipLimit`] after
    /// [`max_flips_per_edge`](DelaunayParams::max_flips_per_edge)` × n_edges()`
    /// flips.
    pub fn flip_to_delaunay(&mut self, params: &DelaunayParams) -> Result<usize, LaplacianError> {
        let edges = self.n_edges();
        let limit = params.max_flips_per_edge.saturating_mul(edges.max(1));
        let tol = params.tolerance;
        let mut stack: Vec<usize> = (0..self.twin.len())
            .filter(|&h| self.twin[h] != NONE && h < self.twin[h])
            .collect();
        let mut flips = 0usize;
        while let Some(h) = stack.pop() {
            let t = self.twin[h];
            if t == NONE || self.edge_cot_sum(h) >= -tol {
                continue;
            }
            if flips >= limit {
                return Err(LaplacianError::FlipLimit { limit, edges });
            }
            if self.flip(h) {
                flips += 1;
                let (fa, fb) = (h / 3, t / 3);
                stack.extend([3 * fa, 3 * fa + 1, 3 * fb, 3 * fb + 1]);
            }
        }
        Ok(flips)
    }

    /// Number of interior edges with $\cot\alpha + \cot\beta < -$`tolerance`.
    pub fn non_delaunay_edges(&self, tolerance: f64) -> usize {
        (0..self.twin.len())
            .filter(|&h| self.twin[h] != NONE && h < self.twin[h])
            .filter(|&h| {
                let s = self.edge_cot_sum(h);
                s.is_nan() || s < -tolerance
            })
            .count()
    }
}

#[cfg(test)]
mod tests {
    use super::super::next;
    use super::*;
    use cqhb_mesh::TriMesh;

    /// Rhombus (0,0), (4,0) and (2,±0.5), split along the long diagonal
    /// 0–1: the angles opposite it are close to 180°.
    fn thin_rhombus() -> TriMesh {
        let p = vec![
            [0.0, 0.0, 0.0],
            [4.0, 0.0, 0.0],
            [2.0, 0.5, 0.0],
            [2.0, -0.5, 0.0],
        ];
        TriMesh::new(p, vec![[0, 1, 2], [1, 0, 3]]).unwrap()
    }

    #[test]
    fn a_thin_rhombus_gets_its_short_diagonal() {
        let m = thin_rhombus();
        let mut t = IntrinsicTriangulation::from_mesh(&m).unwrap();
        assert_eq!(t.non_delaunay_edges(0.0), 1);
        let flips = t.flip_to_delaunay(&DelaunayParams::default()).unwrap();
        assert_eq!(flips, 1);
        assert_eq!(t.non_delaunay_edges(0.0), 0);
        let interior = (0..6).find(|&h| t.twin[h] != NONE).unwrap();
        let (u, v) = (t.tail[interior], t.tail[next(interior)]);
        assert_eq!((u.min(v), u.max(v)), (2, 3));
        assert!((t.len[interior] - 1.0).abs() < 1e-14);
        assert!((t.total_area() - 2.0).abs() < 1e-14);
    }

    #[test]
    fn the_flip_cap_is_an_error() {
        let m = thin_rhombus();
        let mut t = IntrinsicTriangulation::from_mesh(&m).unwrap();
        let params = DelaunayParams {
            max_flips_per_edge: 0,
            ..DelaunayParams::default()
        };
        assert!(matches!(
            t.flip_to_delaunay(&params),
            Err(LaplacianError::FlipLimit { limit: 0, edges: 5 })
        ));
    }
}
