//! The cotangent stiffness matrix $W$ (the paper's §2).
//!
//! $$w_{ij} = -\tfrac12 (\cot\alpha_{ij} + \cot\beta_{ij}) \quad (i \ne j),
//! \qquad w_{ii} = -\sum_{k \ne i} w_{ik},$$
//!
//! with $\alpha_{ij}, \beta_{ij}$ the angles opposite edge $ij$ in its two
//! triangles. A boundary edge has one triangle and takes its single
//! cotangent; a non-manifold edge sums the cotangents of all its triangles
//! (each face contributes $-\frac12\cot\theta_k$ to the edge opposite its
//! corner $k$, whatever else shares that edge; a duplicated face counts
//! twice).

use crate::cotan::FaceGeometry;
use crate::pattern::{NO_EDGE, Pattern};

/// Accumulates $W$ face by face, one weight per edge.
#[derive(Debug)]
pub(crate) struct StiffnessAccumulator {
    edge_w: Vec<f64>,
}

impl StiffnessAccumulator {
    /// An empty accumulator for the edges of `pattern`.
    pub fn new(pattern: &Pattern) -> Self {
        StiffnessAccumulator {
            edge_w: vec![0.0; pattern.n_edges()],
        }
    }

    /// Adds $-\frac12 \cot\theta_k$ to the edge opposite each corner $k$
    /// (`sides[k]`, or [`NO_EDGE`] for a side joining a vertex to itself,
    /// which contributes nothing).
    #[inline]
    pub fn add_face(&mut self, sides: &[u32], g: &FaceGeometry) {
        for (&e, &cot) in sides.iter().zip(&g.cot) {
            if e != NO_EDGE {
                self.edge_w[e as usize] -= 0.5 * cot;
            }
        }
    }

    /// The values of $W$ in `pattern`.
    ///
    /// Each edge's weight is written to both of its entries, so $W$ is
    /// exactly (bitwise) symmetric. Edge weights in $(0, $ `round_to_zero`$]$
    /// are first set to 0 (the intrinsic Delaunay path passes its flip
    /// tolerance: such a weight belongs to a cocircular quadrilateral, where
    /// the exact weight is 0; the plain path passes 0, which changes
    /// nothing). The diagonal is minus the sum of its column's off-diagonal
    /// entries, so $W \mathbf 1 = 0$ up to the rounding of that sum.
    pub fn finish(mut self, pattern: &Pattern, round_to_zero: f64) -> Vec<f64> {
        if round_to_zero > 0.0 {
            for w in &mut self.edge_w {
                if *w > 0.0 && *w <= round_to_zero {
                    *w = 0.0;
                }
            }
        }
        let mut val = pattern.values(&self.edge_w, &[]);
        for c in 0..pattern.n {
            let (lo, hi, d) = (pattern.col_ptr[c], pattern.col_ptr[c + 1], pattern.diag[c]);
            let off: f64 = val[lo..d].iter().sum::<f64>() + val[d + 1..hi].iter().sum::<f64>();
            val[d] = -off;
        }
        val
    }
}
