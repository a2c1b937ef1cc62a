//! Orientation of pairs of distance functions: at each point, the signed
//! sine of the angle from the gradient of one distance to the gradient of
//! the other, measured about the outward normal.

use cqhb_mesh::vec3::{cross, dot, sub};
use faer::{Mat, MatRef};

use crate::error::AppsError;

use super::face::FaceFrame;

/// For each pair $(a, b)$ of columns of `distances` ($n\times l$, one
/// distance function per column, e.g. from [`super::HeatGeodesics`]), the
/// vertex function
/// $$o_{ab} = \big\langle n,\ \hat\nabla d_a \times \hat\nabla d_b\big\rangle
/// \in [-1, 1],$$
/// the unit gradients taken per face (piecewise-linear $d$), $n$ the unit
/// face normal oriented *outward* (the faces' winding is flipped when the
/// signed volume it encloses, about the centroid, is clearly negative; a
/// flat or open surface enclosing no volume keeps its winding), and the
/// face values averaged onto the vertices by area. Faces where a gradient
/// vanishes or the face is degenerate add nothing; a vertex with no such
/// face gets 0.
///
/// Why: distances from landmarks are symmetric under a reflection of the
/// shape (front ↔ back, left ↔ right), and so are the wave kernel
/// signatures; a reflection reverses the orientation, so $o_{ab}$ changes
/// sign there. It is the pointwise counterpart of the orientation term of
/// Ren et al. 2018 (BCICP), built from the landmarks instead of
/// descriptors. Where the two gradients are parallel (far along a limb)
/// it is near 0 and says nothing.
///
/// # Errors
/// [`AppsError::InvalidParameter`] when `distances` has a row count other
/// than the vertex count or a pair names a column past the end.
pub fn distance_orientation(
    mesh: &cqhb_mesh::TriMesh,
    distances: MatRef<'_, f64>,
    pairs: &[[usize; 2]],
) -> Result<Mat<f64>, AppsError> {
    let n = mesh.n_vertices();
    let l = distances.ncols();
    if distances.nrows() != n || pairs.iter().any(|p| p[0] >= l || p[1] >= l) {
        return Err(AppsError::InvalidParameter {
            name: "distance_orientation",
            reason: format!(
                "distances {}×{l} for {n} vertices, pairs must index its columns",
                distances.nrows()
            ),
        });
    }
    let p = mesh.positions();
    let sign = outward_sign(mesh);
    let mut out = Mat::<f64>::zeros(n, pairs.len());
    let mut weight = vec![0.0; n];
    let mut grads = vec![[0.0; 3]; l];
    let mut valid = vec![false; l];
    for t in mesh.triangles() {
        let v = t.map(|x| x as usize);
        let Some(frame) = FaceFrame::new(v.map(|i| p[i])) else {
            continue;
        };
        let unit = frame.normal.map(|c| sign * c);
        for j in 0..l {
            let g = frame.gradient(v.map(|i| distances[(i, j)]));
            let norm = dot(g, g).sqrt();
            valid[j] = norm > 0.0 && norm.is_finite();
            grads[j] = if valid[j] {
                g.map(|c| c / norm)
            } else {
                [0.0; 3]
            };
        }
        let area = 0.5 * frame.twice_area;
        for i in v {
            weight[i] += area;
        }
        for (q, &[a, b]) in pairs.iter().enumerate() {
            if valid[a] && valid[b] {
                let o = area * dot(unit, cross(grads[a], grads[b]));
                for i in v {
                    out[(i, q)] += o;
                }
            }
        }
    }
    for (i, w) in weight.iter().enumerate() {
        if *w > 0.0 {
            for q in 0..pairs.len() {
                out[(i, q)] /= w;
            }
        }
    }
    Ok(out)
}

/// $+1$ or $-1$: the factor that turns each face's winding normal outward.
/// The winding is flipped when the signed volume it encloses, about the
/// centroid, is clearly negative; a flat or open surface enclosing no
/// volume keeps its winding (rather than one decided by round-off).
pub(crate) fn outward_sign(mesh: &cqhb_mesh::TriMesh) -> f64 {
    let p = mesh.positions();
    let n = p.len().max(1) as f64;
    let centroid = p.iter().fold([0.0; 3], |s, x| {
        [s[0] + x[0] / n, s[1] + x[1] / n, s[2] + x[2] / n]
    });
    let volume: f64 = mesh
        .triangles()
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| sub(p[i as usize], centroid));
            dot(a, cross(b, c))
        })
        .sum();
    if volume < -1e-9 * mesh.total_area().powf(1.5) {
        -1.0
    } else {
        1.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// On the plane z = 0 (normal +z once oriented), with d_a = x and
    /// d_b = y the gradients are e_x, e_y and o = ⟨e_z, e_x × e_y⟩ = 1; a
    /// mirrored copy (x → −x) gives −1; swapping the pair flips the sign.
    #[test]
    fn plane_orientation_and_its_mirror() {
        let m = 6;
        let mut pos = Vec::new();
        for j in 0..m {
            for i in 0..m {
                pos.push([i as f64, j as f64, 0.0]);
            }
        }
        let mut tris = Vec::new();
        for j in 0..m - 1 {
            for i in 0..m - 1 {
                let a = (j * m + i) as u32;
                tris.push([a, a + 1, a + m as u32 + 1]);
                tris.push([a, a + m as u32 + 1, a + m as u32]);
            }
        }
        // a flat sheet encloses no volume: add an apex below so the
        // outward side is +z (a cone over the sheet, closed)
        let apex = pos.len() as u32;
        pos.push([2.5, 2.5, -10.0]);
        let n = m as u32;
        let boundary: Vec<u32> = (0..n - 1)
            .chain((1..n).map(|j| j * n + n - 1))
            .chain((1..n).rev().map(|i| (n - 1) * n + i))
            .chain((1..n).rev().map(|j| j * n))
            .collect();
        for w in 0..boundary.len() {
            let (a, b) = (boundary[w], boundary[(w + 1) % boundary.len()]);
            tris.push([b, a, apex]);
        }
        let mesh = cqhb_mesh::TriMesh::new(pos.clone(), tris.clone()).unwrap();
        let d = Mat::from_fn(pos.len(), 2, |v, j| pos[v][j]);
        let o = distance_orientation(&mesh, d.as_ref(), &[[0, 1], [1, 0]]).unwrap();
        // interior vertices of the sheet see only sheet faces
        for j in 1..m - 1 {
            for i in 1..m - 1 {
                let v = j * m + i;
                assert!((o[(v, 0)] - 1.0).abs() < 1e-12, "{}", o[(v, 0)]);
                assert!((o[(v, 1)] + 1.0).abs() < 1e-12);
            }
        }
        // the mirror image: x → −x with the winding reversed to stay a
        // valid closed surface; its outward side is still +z
        let mpos: Vec<[f64; 3]> = pos.iter().map(|p| [-p[0], p[1], p[2]]).collect();
        let mtris: Vec<[u32; 3]> = tris.iter().map(|t| [t[0], t[2], t[1]]).collect();
        let mirror = cqhb_mesh::TriMesh::new(mpos.clone(), mtris).unwrap();
        // the same distance functions carried over: d_a = −x, d_b = y
        let md = Mat::from_fn(
            pos.len(),
            2,
            |v, j| if j == 0 { -mpos[v][0] } else { mpos[v][1] },
        );
        let mo = distance_orientation(&mirror, md.as_ref(), &[[0, 1]]).unwrap();
        let v = 2 * m + 2;
        assert!((mo[(v, 0)] + 1.0).abs() < 1e-12, "{}", mo[(v, 0)]);
        assert!(distance_orientation(&mesh, d.as_ref(), &[[0, 1], [0, 2]]).is_err());
        // the sheet alone, open and flat: its counter-clockwise winding
        // (normal +z) is kept, not decided by the round-off of a zero volume
        let sheet_tris: Vec<[u32; 3]> = tris[..2 * (m - 1) * (m - 1)].to_vec();
        let sheet = cqhb_mesh::TriMesh::new(pos[..m * m].to_vec(), sheet_tris).unwrap();
        let sd = Mat::from_fn(m * m, 2, |v, j| pos[v][j]);
        let so = distance_orientation(&sheet, sd.as_ref(), &[[0, 1]]).unwrap();
        assert!(
            (so[(2 * m + 2, 0)] - 1.0).abs() < 1e-12,
            "{}",
            so[(2 * m + 2, 0)]
        );
    }
}
