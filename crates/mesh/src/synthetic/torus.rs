//! A ring torus around the z axis.

use std::f64::consts::TAU;

use super::{SyntheticError, check_at_least, check_positive, check_vertex_count};
use crate::trimesh::TriMesh;

/// A ring torus around the $z$ axis with tube centre radius $R$
/// (`major_radius`) and tube radius $r$ (`minor_radius`), $R > r > 0$; closed,
/// genus 1, triangles counter-clockwise seen from outside.
///
/// Vertex `i · minor_segments + j`, for `i ∈ 0..major_segments` (angle
/// $u_i = 2\pi i / n_u$ around the $z$ axis) and `j ∈ 0..minor_segments`
/// (angle $v_j = 2\pi j / n_v$ around the tube, $v = 0$ on the outer
/// equator), sits at
/// $((R + r \cos v_j) \cos u_i, \; (R + r \cos v_j) \sin u_i, \; r \sin v_j)$.
/// Each of the $n_u n_v$ quads `(i, j), (i+1, j), (i+1, j+1), (i, j+1)`
/// (indices modulo the segment counts) is split along its `(i, j)–(i+1, j+1)`
/// diagonal into triangles `2 q` and `2 q + 1`, `q = i n_v + j`.
///
/// $n_u n_v$ vertices, $2 n_u n_v$ triangles, $3 n_u n_v$ edges
/// ($V - E + F = 0$). The area tends to $4\pi^2 R r$ as the segment counts
/// grow (the polyhedron is inscribed, so it is slightly smaller).
///
/// # Errors
/// [`SyntheticError::TooFew`] if a segment count is below 3 (fewer would
/// repeat triangles); [`SyntheticError::InvalidValue`] if a radius is not
/// finite and positive or if `minor_radius >= major_radius` (a
/// self-intersecting spindle torus); [`SyntheticError::TooManyVertices`]
/// beyond `u32::MAX` vertices.
pub fn torus(
    major_segments: usize,
    minor_segments: usize,
    major_radius: f64,
    minor_radius: f64,
) -> Result<TriMesh, SyntheticError> {
    check_at_least("major_segments", major_segments, 3)?;
    check_at_least("minor_segments", minor_segments, 3)?;
    check_positive("major_radius", major_radius)?;
    check_positive("minor_radius", minor_radius)?;
    if minor_radius >= major_radius {
        return Err(SyntheticError::InvalidValue {
            parameter: "minor_radius",
            value: minor_radius,
            requirement: "smaller than major_radius",
        });
    }
    check_vertex_count(
        "torus",
        (major_segments as u128).saturating_mul(minor_segments as u128),
    )?;

    let (nu, nv) = (major_segments, minor_segments);
    let tube: Vec<(f64, f64)> = (0..nv)
        .map(|j| (TAU * (j as f64 / nv as f64)).sin_cos())
        .collect();
    let mut positions = Vec::with_capacity(nu * nv);
    for i in 0..nu {
        let (sin_u, cos_u) = (TAU * (i as f64 / nu as f64)).sin_cos();
        for &(sin_v, cos_v) in &tube {
            let rho = major_radius + minor_radius * cos_v;
            positions.push([rho * cos_u, rho * sin_u, minor_radius * sin_v]);
        }
    }
    // Every index is below nu · nv ≤ u32::MAX.
    let index = |i: usize, j: usize| ((i % nu) * nv + (j % nv)) as u32;
    let mut triangles = Vec::with_capacity(2 * nu * nv);
    for i in 0..nu {
        for j in 0..nv {
            let a = index(i, j);
            let b = index(i + 1, j);
            let c = index(i + 1, j + 1);
            let d = index(i, j + 1);
            triangles.push([a, b, c]);
            triangles.push([a, c, d]);
        }
    }
    Ok(TriMesh::new(positions, triangles)?)
}

#[cfg(test)]
mod tests {
    use super::super::checks::{
        assert_closed_and_oriented, euler_characteristic, signed_volume, unique_edge_count,
    };
    use super::*;
    use crate::vec3::{dot, sub};
    use std::f64::consts::PI;

    #[test]
    fn torus_counts_topology_and_orientation() {
        let m = torus(16, 8, 3.0, 1.0).unwrap();
        assert_eq!(m.n_vertices(), 128);
        assert_eq!(m.n_triangles(), 256);
        assert_eq!(unique_edge_count(&m), 384);
        assert_eq!(euler_characteristic(&m), 0);
        assert_closed_and_oriented(&m);
        // Outward: the volume is positive and approaches 2π²Rr².
        let v = signed_volume(&m);
        assert!(v > 0.0);
        // Each face normal points away from the tube's centre circle.
        for t in 0..m.n_triangles() {
            let [p0, p1, p2] = m.corners(t);
            let c = [
                (p0[0] + p1[0] + p2[0]) / 3.0,
                (p0[1] + p1[1] + p2[1]) / 3.0,
                (p0[2] + p1[2] + p2[2]) / 3.0,
            ];
            let rho = (c[0] * c[0] + c[1] * c[1]).sqrt();
            let on_circle = [3.0 * c[0] / rho, 3.0 * c[1] / rho, 0.0];
            assert!(
                dot(m.triangle_cross(t), sub(c, on_circle)) > 0.0,
                "triangle {t}"
            );
        }
    }

    #[test]
    fn torus_area_converges_to_4_pi_squared_r_r() {
        let (big, small) = (2.0, 0.5);
        let exact = 4.0 * PI * PI * big * small;
        let mut previous = f64::INFINITY;
        for k in [1, 2, 4, 8] {
            let m = torus(16 * k, 8 * k, big, small).unwrap();
            let error = (exact - m.total_area()) / exact;
            assert!(error > 0.0 && error < previous, "{k}: {error}");
            previous = error;
        }
        assert!(previous < 1e-3, "area error {previous}");
        let m = torus(128, 64, big, small).unwrap();
        let v = signed_volume(&m);
        let exact_v = 2.0 * PI * PI * big * small * small;
        assert!(
            (v - exact_v).abs() < 5e-3 * exact_v,
            "volume {v} vs {exact_v}"
        );
    }

    #[test]
    fn torus_rejects_bad_parameters() {
        assert!(matches!(
            torus(2, 8, 2.0, 1.0),
            Err(SyntheticError::TooFew {
                parameter: "major_segments",
                value: 2,
                min: 3
            })
        ));
        assert!(matches!(
            torus(8, 0, 2.0, 1.0),
            Err(SyntheticError::TooFew {
                parameter: "minor_segments",
                ..
            })
        ));
        assert!(matches!(
            torus(8, 8, 0.0, 1.0),
            Err(SyntheticError::InvalidValue {
                parameter: "major_radius",
                ..
            })
        ));
        assert!(matches!(
            torus(8, 8, 2.0, f64::NAN),
            Err(SyntheticError::InvalidValue {
                parameter: "minor_radius",
                ..
            })
        ));
        assert!(matches!(
            torus(8, 8, 1.0, 1.0),
            Err(SyntheticError::InvalidValue {
                parameter: "minor_radius",
                ..
            })
        ));
        assert!(matches!(
            torus(1 << 20, 1 << 20, 2.0, 1.0),
            Err(SyntheticError::TooManyVertices { .. })
        ));
    }
}
