//! Seeded random perturbations of vertex positions.

use super::edges::Edges;
use super::{Rng, SyntheticError, check_non_negative};
use crate::trimesh::TriMesh;
use crate::vec3::{add, dot, norm, scale, sub};

/// Adds independent Gaussian noise of standard deviation `sigma` (absolute
/// units of the mesh) to every coordinate of every vertex; the triangles are
/// unchanged.
///
/// Deterministic: the noise is drawn from [`Rng::new`]`(seed)` with
/// [`Rng::normal`], vertex by vertex, `x`, `y`, `z`, so the same mesh, `sigma`
/// and seed give identical bits on every platform. `sigma = 0` returns the
/// mesh unchanged. Noise larger than the edge lengths can fold triangles;
/// choose `sigma` accordingly (a few percent of the mean edge length keeps a
/// fine mesh valid with high probability).
///
/// # Errors
/// [`SyntheticError::InvalidValue`] if `sigma` is negative or not finite;
/// [`SyntheticError::Mesh`] if a coordinate overflows to infinity.
pub fn jitter(mesh: &TriMesh, sigma: f64, seed: u64) -> Result<TriMesh, SyntheticError> {
    check_non_negative("sigma", sigma)?;
    if sigma == 0.0 {
        return Ok(mesh.clone());
    }
    let mut rng = Rng::new(seed);
    let positions = mesh
        .positions()
        .iter()
        .map(|p| p.map(|x| x + sigma * rng.normal()))
        .collect();
    Ok(mesh.with_positions(positions)?)
}

/// Moves every interior vertex within its tangent plane by Gaussian noise
/// whose standard deviation is `fraction` times the vertex's mean edge
/// length; the triangles are unchanged.
///
/// For vertex $i$ with area-weighted unit normal $n_i$ and mean length
/// $\bar h_i$ of its (unique) incident edges, a 3-vector $g$ of independent
/// standard normals is drawn and
/// $p_i \leftarrow p_i + \text{fraction} \cdot \bar h_i \,(g - (g \cdot n_i)\, n_i)$,
/// an isotropic 2-D Gaussian in the tangent plane with standard deviation
/// $\text{fraction} \cdot \bar h_i$ per tangent direction. Moving only
/// tangentially keeps a sphere close to a sphere (vertices leave it only to
/// second order), so the analytic spectrum stays the reference while the
/// triangulation becomes irregular. A `fraction` up to about 0.1 rarely folds
/// a triangle.
///
/// Vertices that stay where they are: vertices on the boundary (an end of
/// an edge with exactly one triangle side, so a [`grid`](super::grid) keeps
/// its exact outline), vertices with a zero normal (no triangle with area
/// around them) and unreferenced vertices. They still consume their three
/// draws, so the noise of every vertex depends only on its index and the
/// seed.
///
/// Deterministic: same mesh, `fraction` and seed give identical bits
/// ([`Rng::new`]`(seed)`, three [`Rng::normal`] draws per vertex in index
/// order). `fraction = 0` returns the mesh unchanged.
///
/// # Errors
/// [`SyntheticError::InvalidValue`] if `fraction` is negative or not finite;
/// [`SyntheticError::Mesh`] if a coordinate overflows to infinity.
pub fn jitter_tangential(
    mesh: &TriMesh,
    fraction: f64,
    seed: u64,
) -> Result<TriMesh, SyntheticError> {
    check_non_negative("fraction", fraction)?;
    if fraction == 0.0 {
        return Ok(mesh.clone());
    }
    let positions = mesh.positions();
    let n = mesh.n_vertices();
    let edges = Edges::new(mesh.triangles());
    let mut length_sum = vec![0.0; n];
    let mut degree = vec![0u32; n];
    let mut boundary = vec![false; n];
    for (&[a, b], &count) in edges.endpoints.iter().zip(&edges.side_count) {
        let (a, b) = (a as usize, b as usize);
        let len = norm(sub(positions[a], positions[b]));
        for v in [a, b] {
            length_sum[v] += len;
            degree[v] += 1;
            if count == 1 {
                boundary[v] = true;
            }
        }
    }
    let normals = mesh.vertex_normals();

    let mut rng = Rng::new(seed);
    let mut moved = Vec::with_capacity(n);
    for (i, &p) in positions.iter().enumerate() {
        let g = [rng.normal(), rng.normal(), rng.normal()];
        let normal = normals[i];
        if boundary[i] || degree[i] == 0 || normal == [0.0; 3] {
            moved.push(p);
            continue;
        }
        let tangent = sub(g, scale(normal, dot(g, normal)));
        let h = length_sum[i] / f64::from(degree[i]);
        moved.push(add(p, scale(tangent, fraction * h)));
    }
    Ok(mesh.with_positions(moved)?)
}

#[cfg(test)]
mod tests {
    use super::super::{grid, icosphere};
    use super::*;

    #[test]
    fn jitter_is_deterministic_and_seed_dependent() {
        let m = icosphere(3).unwrap();
        let a = jitter(&m, 0.01, 5).unwrap();
        let b = jitter(&m, 0.01, 5).unwrap();
        let c = jitter(&m, 0.01, 6).unwrap();
        let bits = |m: &TriMesh| -> Vec<[u64; 3]> {
            m.positions().iter().map(|p| p.map(f64::to_bits)).collect()
        };
        assert_eq!(bits(&a), bits(&b));
        assert_ne!(bits(&a), bits(&c));
        assert_eq!(a.triangles(), m.triangles());
    }

    #[test]
    fn jitter_with_sigma_zero_leaves_positions_unchanged() {
        let m = grid(3, 3, 1.0, 1.0).unwrap();
        assert_eq!(jitter(&m, 0.0, 1).unwrap(), m);
        assert_eq!(jitter_tangential(&m, 0.0, 1).unwrap(), m);
    }

    #[test]
    fn jitter_has_the_requested_standard_deviation() {
        let m = icosphere(5).unwrap();
        let sigma = 0.003;
        let j = jitter(&m, sigma, 9).unwrap();
        let mut s1 = 0.0;
        let mut s2 = 0.0;
        for (p, q) in j.positions().iter().zip(m.positions()) {
            for k in 0..3 {
                let d = p[k] - q[k];
                s1 += d;
                s2 += d * d;
            }
        }
        let count = 3.0 * m.n_vertices() as f64;
        let mean = s1 / count;
        let std = (s2 / count).sqrt();
        assert!(mean.abs() < 0.05 * sigma, "mean {mean}");
        assert!((std / sigma - 1.0).abs() < 0.02, "std {std}");
    }

    #[test]
    fn jitter_tangential_moves_within_the_tangent_plane() {
        let m = icosphere(4).unwrap();
        let fraction = 0.05;
        let j = jitter_tangential(&m, fraction, 3).unwrap();
        let normals = m.vertex_normals();
        let mut max_radial: f64 = 0.0;
        let mut max_radius_change: f64 = 0.0;
        let mut moved = 0;
        for ((p, q), n) in j.positions().iter().zip(m.positions()).zip(&normals) {
            let d = sub(*p, *q);
            max_radial = max_radial.max(dot(d, *n).abs());
            max_radius_change = max_radius_change.max((norm(*p) - 1.0).abs());
            if norm(d) > 0.0 {
                moved += 1;
            }
        }
        assert_eq!(moved, m.n_vertices());
        assert!(max_radial < 1e-14, "normal component {max_radial}");
        // Mean edge length ≈ 0.076 at level 4; radial change is second order.
        assert!(
            max_radius_change < 1e-3,
            "radius change {max_radius_change}"
        );
        assert_eq!(jitter_tangential(&m, fraction, 3).unwrap(), j);
        assert_ne!(jitter_tangential(&m, fraction, 4).unwrap(), j);
    }

    #[test]
    fn jitter_tangential_keeps_a_grid_outline_and_plane() {
        let m = grid(8, 6, 2.0, 1.5).unwrap();
        let j = jitter_tangential(&m, 0.1, 1).unwrap();
        for (v, (p, q)) in j.positions().iter().zip(m.positions()).enumerate() {
            assert_eq!(p[2], 0.0);
            let (i, k) = (v % 9, v / 9);
            let on_boundary = i == 0 || i == 8 || k == 0 || k == 6;
            if on_boundary {
                assert_eq!(p, q, "boundary vertex {v} moved");
            } else {
                assert_ne!(p, q, "interior vertex {v} did not move");
            }
        }
        assert!((j.total_area() - 3.0).abs() < 1e-12);
        // No triangle folded.
        for t in 0..j.n_triangles() {
            assert!(j.triangle_cross(t)[2] > 0.0);
        }
    }

    #[test]
    fn jitter_rejects_bad_sizes() {
        let m = grid(2, 2, 1.0, 1.0).unwrap();
        assert!(matches!(
            jitter(&m, -0.1, 0),
            Err(SyntheticError::InvalidValue {
                parameter: "sigma",
                ..
            })
        ));
        assert!(matches!(
            jitter(&m, f64::NAN, 0),
            Err(SyntheticError::InvalidValue { .. })
        ));
        assert!(matches!(
            jitter_tangential(&m, f64::INFINITY, 0),
            Err(SyntheticError::InvalidValue {
                parameter: "fraction",
                ..
            })
        ));
        assert!(matches!(
            jitter(&m, f64::MAX, 0),
            Err(SyntheticError::Mesh(_))
        ));
    }
}
