//! A flat rectangle triangulated on a regular grid.

use super::{SyntheticError, check_at_least, check_positive, check_vertex_count};
use crate::trimesh::TriMesh;

/// The rectangle $[0, w] \times [0, h]$ in the plane $z = 0$, on a regular
/// grid of `nx × ny` cells, each split into two triangles; counter-clockwise
/// seen from $+z$. It has a boundary (the rectangle's outline, $2(n_x + n_y)$
/// edges).
///
/// Vertex `i + j (nx + 1)`, for `i ∈ 0..=nx`, `j ∈ 0..=ny`, sits at
/// $(w \, i / n_x, \; h \, j / n_y, \; 0)$, so there are $(n_x + 1)(n_y + 1)$
/// vertices; the corners are exactly at $0$, $w$, $h$.
///
/// Diagonal pattern: every cell is split along the same diagonal, from
/// $(i, j)$ to $(i + 1, j + 1)$, into `[(i, j), (i+1, j), (i+1, j+1)]` and
/// `[(i, j), (i+1, j+1), (i, j+1)]` (triangles `2 c` and `2 c + 1` of cell
/// `c = i + j nx`). With this pattern every interior vertex has six
/// triangles of the same total area, so a lumped (barycentric) mass matrix is
/// uniform in the interior; the alternating "union jack" pattern would give
/// vertices of degree 4 and 8 and masses in ratio 1 : 2. For square cells
/// the diagonal's cotangent weight is zero and the cotangent Laplacian is the
/// 5-point stencil.
///
/// Reference spectrum: the Neumann Laplacian of the unit square has
/// eigenvalues $\pi^2 (m^2 + n^2)$, $m, n = 0, 1, 2, \dots$ (of $[0, w] \times
/// [0, h]$: $\pi^2 (m^2 / w^2 + n^2 / h^2)$).
///
/// # Errors
/// [`SyntheticError::TooFew`] if `nx` or `ny` is zero;
/// [`SyntheticError::InvalidValue`] if `width` or `height` is not finite and
/// positive; [`SyntheticError::TooManyVertices`] beyond `u32::MAX` vertices.
pub fn grid(nx: usize, ny: usize, width: f64, height: f64) -> Result<TriMesh, SyntheticError> {
    check_at_least("nx", nx, 1)?;
    check_at_least("ny", ny, 1)?;
    check_positive("width", width)?;
    check_positive("height", height)?;
    check_vertex_count("grid", (nx as u128 + 1).saturating_mul(ny as u128 + 1))?;

    let mut positions = Vec::with_capacity((nx + 1) * (ny + 1));
    for j in 0..=ny {
        let y = height * (j as f64 / ny as f64);
        for i in 0..=nx {
            let x = width * (i as f64 / nx as f64);
            positions.push([x, y, 0.0]);
        }
    }
    // Every index is below (nx + 1)(ny + 1) ≤ u32::MAX.
    let row = nx as u32 + 1;
    let mut triangles = Vec::with_capacity(2 * nx * ny);
    for j in 0..ny as u32 {
        for i in 0..nx as u32 {
            let a = i + j * row;
            let b = a + 1;
            let c = b + row;
            let d = a + row;
            triangles.push([a, b, c]);
            triangles.push([a, c, d]);
        }
    }
    Ok(TriMesh::new(positions, triangles)?)
}

/// The unit square $[0, 1]^2$ as an `n × n` [`grid`].
///
/// # Errors
/// [`SyntheticError::TooFew`] if `n` is zero (reported as `nx`);
/// [`SyntheticError::TooManyVertices`] beyond `u32::MAX` vertices.
pub fn unit_square(n: usize) -> Result<TriMesh, SyntheticError> {
    grid(n, n, 1.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::super::checks::{boundary_edge_count, euler_characteristic, unique_edge_count};
    use super::*;

    #[test]
    fn grid_counts_area_and_boundary() {
        for &(nx, ny, w, h) in &[(1, 1, 1.0, 1.0), (3, 5, 2.0, 0.7), (10, 4, 0.1, 30.0)] {
            let m = grid(nx, ny, w, h).unwrap();
            assert_eq!(m.n_vertices(), (nx + 1) * (ny + 1));
            assert_eq!(m.n_triangles(), 2 * nx * ny);
            let area = m.total_area();
            assert!((area - w * h).abs() <= 1e-13 * w * h, "area {area}");
            assert_eq!(boundary_edge_count(&m), 2 * (nx + ny));
            assert_eq!(
                unique_edge_count(&m),
                nx * (ny + 1) + ny * (nx + 1) + nx * ny
            );
            // A disc: V − E + F = 1.
            assert_eq!(euler_characteristic(&m), 1);
            let b = m.bounding_box();
            assert_eq!(b.min, [0.0; 3]);
            assert_eq!(b.max, [w, h, 0.0]);
        }
    }

    #[test]
    fn grid_faces_plus_z() {
        let m = grid(4, 3, 1.0, 2.0).unwrap();
        for t in 0..m.n_triangles() {
            let c = m.triangle_cross(t);
            assert!(c[2] > 0.0 && c[0] == 0.0 && c[1] == 0.0, "triangle {t}");
        }
    }

    #[test]
    fn grid_interior_vertices_have_degree_six() {
        let m = unit_square(6).unwrap();
        let mut degree = vec![0usize; m.n_vertices()];
        for t in m.triangles() {
            for &v in t {
                degree[v as usize] += 1;
            }
        }
        for j in 1..6 {
            for i in 1..6 {
                assert_eq!(degree[i + 7 * j], 6);
            }
        }
    }

    #[test]
    fn grid_rejects_bad_parameters() {
        assert_eq!(
            grid(0, 3, 1.0, 1.0),
            Err(SyntheticError::TooFew {
                parameter: "nx",
                value: 0,
                min: 1
            })
        );
        assert!(matches!(
            grid(2, 0, 1.0, 1.0),
            Err(SyntheticError::TooFew {
                parameter: "ny",
                ..
            })
        ));
        assert!(matches!(
            grid(2, 2, -1.0, 1.0),
            Err(SyntheticError::InvalidValue {
                parameter: "width",
                ..
            })
        ));
        assert!(matches!(
            grid(2, 2, 1.0, f64::NAN),
            Err(SyntheticError::InvalidValue {
                parameter: "height",
                ..
            })
        ));
        assert!(matches!(
            grid(2, 2, f64::INFINITY, 1.0),
            Err(SyntheticError::InvalidValue { .. })
        ));
        assert!(matches!(
            grid(1 << 16, 1 << 16, 1.0, 1.0),
            Err(SyntheticError::TooManyVertices { .. })
        ));
        assert!(matches!(
            grid(usize::MAX, usize::MAX, 1.0, 1.0),
            Err(SyntheticError::TooManyVertices { .. })
        ));
        assert!(unit_square(0).is_err());
    }
}
