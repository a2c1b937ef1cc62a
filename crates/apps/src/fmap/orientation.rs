//! Orientation operators of descriptors (Ren, Poulenard, Liu, Ovsjanikov
//! 2018, "Continuous and orientation-preserving correspondences via
//! functional maps", the term pyFM calls `w_orient`): for a descriptor $f$,
//! the linear operator
//! $$O_f\,g = \big\langle n,\ \hat\nabla f \times \nabla g\big\rangle$$
//! on functions $g$, in a basis. A reflection reverses the orientation, so
//! a map that commutes with these operators ($C O^1_f = O^2_f C$) keeps
//! left and right, where the descriptors alone (symmetric ones, such as
//! wave kernel signatures) cannot tell a shape from its mirror image.

use cqhb_mesh::vec3::{cross, dot};
use faer::{Mat, MatRef};

use crate::error::AppsError;
use crate::geodesic::face::FaceFrame;
use crate::geodesic::outward_sign;

/// The operators $O_f$ of the columns $f$ of `descriptors` ($n\times q$) in
/// the basis `phi` ($n\times k$, orthonormal for the lumped mass), each
/// $k\times k$:
/// $$(O_f)_{ij} = \sum_t A_t\,\bar\phi_i(t)\,
///   \big\langle n_t,\ \hat\nabla f_t \times \nabla\phi_{j,t}\big\rangle,$$
/// with per-face (piecewise-linear) gradients, $\hat\nabla f_t$ the unit
/// gradient (a face where it vanishes adds nothing), $n_t$ the unit normal
/// oriented outward as in [`crate::geodesic::distance_orientation`],
/// $A_t$ the face area and $\bar\phi_i(t)$ the mean of $\phi_i$ at the
/// face's corners: the lumped-mass inner product $\langle\phi_i,
/// O_f\phi_j\rangle$ with the face values spread evenly over its corners.
///
/// Computed as $U^\top W_f$ with $U_{ti} = A_t\bar\phi_i(t)$ and
/// $W_f = S_f\Phi$, $S_f$ holding the three per-face weights
/// $\langle n_t\times\hat\nabla f_t, \nabla\lambda_c\rangle$ of the
/// corners ($\lambda_c$ the barycentric coordinates): one product for all
/// descriptors.
///
/// # Errors
/// [`AppsError::InvalidParameter`] when `phi` or `descriptors` does not
/// have one row per vertex.
pub fn orientation_operators(
    mesh: &cqhb_mesh::TriMesh,
    phi: MatRef<'_, f64>,
    descriptors: MatRef<'_, f64>,
) -> Result<Vec<Mat<f64>>, AppsError> {
    let n = mesh.n_vertices();
    if phi.nrows() != n || descriptors.nrows() != n {
        return Err(AppsError::InvalidParameter {
            name: "orientation_operators",
            reason: format!(
                "basis {}×{} and descriptors {}×{} for {n} vertices",
                phi.nrows(),
                phi.ncols(),
                descriptors.nrows(),
                descriptors.ncols()
            ),
        });
    }
    let (k, q) = (phi.ncols(), descriptors.ncols());
    let faces = mesh.triangles();
    let p = mesh.positions();
    let sign = outward_sign(mesh);
    // U (F × k) and W (F × k·q), column d·k + j of W the face values of
    // O_{f_d} φ_j
    let mut u = Mat::<f64>::zeros(faces.len(), k);
    let mut w = Mat::<f64>::zeros(faces.len(), k * q);
    for (t, tri) in faces.iter().enumerate() {
        let v = tri.map(|x| x as usize);
        let Some(frame) = FaceFrame::new(v.map(|i| p[i])) else {
            continue;
        };
        let outward = frame.normal.map(|c| sign * c);
        let area = 0.5 * frame.twice_area;
        for j in 0..k {
            u[(t, j)] = area * (phi[(v[0], j)] + phi[(v[1], j)] + phi[(v[2], j)]) / 3.0;
        }
        for d in 0..q {
            let g = frame.gradient(v.map(|i| descriptors[(i, d)]));
            let norm = dot(g, g).sqrt();
            if !(norm > 0.0 && norm.is_finite()) {
                continue;
            }
            // ⟨n, ĝ × ∇φ⟩ = ⟨n × ĝ, ∇φ⟩ = Σ_c φ(v_c) ⟨n × ĝ, ∇λ_c⟩
            let r = cross(outward, g.map(|c| c / norm));
            let s = frame.grad_hat.map(|gc| dot(r, gc));
            for j in 0..k {
                w[(t, d * k + j)] =
                    s[0] * phi[(v[0], j)] + s[1] * phi[(v[1], j)] + s[2] * phi[(v[2], j)];
            }
        }
    }
    let all: Mat<f64> = u.transpose() * w.as_ref();
    Ok((0..q)
        .map(|d| all.as_ref().subcols(d * k, k).to_owned())
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// On the unit-spaced plane z = 0 (normal +z), $O_x g = \partial_y g$
    /// and $O_y g = -\partial_x g$: with the basis $(1, x, y)$ the row of
    /// the constant is $(0, 0, A)$ and $(0, -A, 0)$, $A$ the area.
    #[test]
    fn on_a_plane_the_operators_are_rotated_derivatives() {
        let m = 5;
        let mesh =
            cqhb_mesh::synthetic::grid(m - 1, m - 1, (m - 1) as f64, (m - 1) as f64).unwrap();
        let pos = mesh.positions().to_vec();
        let phi = Mat::from_fn(pos.len(), 3, |v, j| match j {
            0 => 1.0,
            1 => pos[v][0],
            _ => pos[v][1],
        });
        let f = Mat::from_fn(pos.len(), 2, |v, d| pos[v][d]);
        let ops = orientation_operators(&mesh, phi.as_ref(), f.as_ref()).unwrap();
        let area = ((m - 1) * (m - 1)) as f64;
        let close = |a: f64, b: f64| (a - b).abs() < 1e-12 * area;
        assert!(close(ops[0][(0, 0)], 0.0) && close(ops[0][(0, 1)], 0.0));
        assert!(close(ops[0][(0, 2)], area), "{:?}", ops[0]);
        assert!(close(ops[1][(0, 1)], -area) && close(ops[1][(0, 2)], 0.0));
        // the constant has no gradient: its column is zero
        assert!((0..3).all(|i| close(ops[0][(i, 0)], 0.0)));
    }
}
