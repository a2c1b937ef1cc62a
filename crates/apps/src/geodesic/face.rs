//! One triangle's piecewise-linear calculus: its normal, its area and the
//! gradients of its corners' hat functions, from which the gradient of any
//! function given at the corners follows.

use cqhb_mesh::vec3::{cross, dot, sub};

/// A non-degenerate triangle's frame.
#[derive(Debug, Clone)]
pub(crate) struct FaceFrame {
    /// The unit normal of the winding (corner 0 → 1 → 2 counter-clockwise).
    pub(crate) normal: [f64; 3],
    /// Twice the area.
    pub(crate) twice_area: f64,
    /// $\nabla\lambda_c = n \times e_c / (2A)$, $e_c$ the edge opposite
    /// corner $c$ (counter-clockwise): the gradient of corner $c$'s hat
    /// function.
    pub(crate) grad_hat: [[f64; 3]; 3],
}

impl FaceFrame {
    /// The frame of the triangle with corners `x`; `None` when its area is
    /// zero or not finite (a degenerate face carries no gradient).
    pub(crate) fn new(x: [[f64; 3]; 3]) -> Option<Self> {
        let e = [sub(x[2], x[1]), sub(x[0], x[2]), sub(x[1], x[0])];
        let nrm = cross(e[2], sub(x[2], x[0]));
        let twice_area = dot(nrm, nrm).sqrt();
        if !(twice_area > 0.0 && twice_area.is_finite()) {
            return None;
        }
        let normal = nrm.map(|c| c / twice_area);
        let grad_hat = e.map(|ec| cross(normal, ec).map(|c| c / twice_area));
        Some(Self {
            normal,
            twice_area,
            grad_hat,
        })
    }

    /// The (constant) gradient on the face of the linear function with
    /// `values` at the corners.
    pub(crate) fn gradient(&self, values: [f64; 3]) -> [f64; 3] {
        let mut g = [0.0; 3];
        for (value, hat) in values.iter().zip(&self.grad_hat) {
            for (gd, hd) in g.iter_mut().zip(hat) {
                *gd += value * hd;
            }
        }
        g
    }
}
