//! The unit sphere as a subdivided icosahedron.

use super::SyntheticError;
use super::subdivide::split4;
use crate::trimesh::TriMesh;
use crate::vec3::{add, normalize};

/// Largest accepted [`icosphere`] level: level 10 has 10 485 762 vertices and
/// 20 971 520 triangles (about 750 MB as a [`TriMesh`]); level 11 would be
/// four times that. (Indices would overflow `u32` only at level 15.)
pub const MAX_ICOSPHERE_LEVEL: u32 = 10;

/// The unit sphere: a regular icosahedron subdivided `level` times, every
/// vertex projected onto the sphere.
///
/// Each step splits every triangle into four at its edge midpoints (shared
/// between the two triangles of an edge, found with a sorted edge list, so no
/// vertex is duplicated) and projects the new vertices onto the sphere,
/// $p = (a + b) / \lVert a + b \rVert$. Every vertex has $\lVert p \rVert = 1$
/// up to rounding (below $10^{-15}$).
///
/// Counts: $V = 10 \cdot 4^\ell + 2$ vertices (12, 42, 162, 642, 2562, 10 242,
/// 40 962, 163 842 for levels 0 to 7), $F = 20 \cdot 4^\ell$ triangles,
/// $E = 30 \cdot 4^\ell$ edges; closed, genus 0, triangles counter-clockwise
/// seen from outside.
///
/// Numbering: vertices `0..12` are the icosahedron's, and each step appends
/// the midpoints of the previous level's edges in sorted `(min, max)` order,
/// so `icosphere(l)`'s vertices are the first vertices of `icosphere(l + 1)`
/// and the connectivity equals that of [`subdivide_midpoint`](super::subdivide_midpoint)
/// applied `level` times to the icosahedron. [`ellipsoid`](super::ellipsoid)
/// and [`bumpy_sphere`](super::bumpy_sphere) move these vertices and keep the
/// triangles, so vertex `i` corresponds to vertex `i`.
///
/// Reference spectrum: the Laplace–Beltrami eigenvalues of the unit sphere
/// are $l(l + 1)$, $l = 0, 1, 2, \dots$, with multiplicity $2l + 1$; its area
/// is $4\pi$ (the polyhedron is inscribed, so its area is slightly smaller:
/// $0.03\,\%$ at level 5, $2 \cdot 10^{-5}$ at level 7).
///
/// # Errors
/// [`SyntheticError::LevelTooLarge`] if `level >` [`MAX_ICOSPHERE_LEVEL`].
pub fn icosphere(level: u32) -> Result<TriMesh, SyntheticError> {
    if level > MAX_ICOSPHERE_LEVEL {
        return Err(SyntheticError::LevelTooLarge {
            level,
            max: MAX_ICOSPHERE_LEVEL,
        });
    }
    let (mut positions, mut triangles) = icosahedron();
    for _ in 0..level {
        let split = split4(positions.len(), &triangles, "icosphere")?;
        positions.reserve_exact(split.endpoints.len());
        for [a, b] in split.endpoints {
            let mid = normalize(add(positions[a as usize], positions[b as usize]));
            positions.push(mid);
        }
        triangles = split.triangles;
    }
    Ok(TriMesh::new(positions, triangles)?)
}

/// The regular icosahedron inscribed in the unit sphere: vertices the cyclic
/// permutations of $(\pm 1, \pm \varphi, 0)$ normalized, $\varphi$ the golden
/// ratio; 20 triangles counter-clockwise seen from outside.
fn icosahedron() -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    let phi = (1.0 + 5f64.sqrt()) / 2.0;
    let raw = [
        [-1.0, phi, 0.0],
        [1.0, phi, 0.0],
        [-1.0, -phi, 0.0],
        [1.0, -phi, 0.0],
        [0.0, -1.0, phi],
        [0.0, 1.0, phi],
        [0.0, -1.0, -phi],
        [0.0, 1.0, -phi],
        [phi, 0.0, -1.0],
        [phi, 0.0, 1.0],
        [-phi, 0.0, -1.0],
        [-phi, 0.0, 1.0],
    ];
    let positions = raw.iter().map(|&p| normalize(p)).collect();
    let triangles = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    (positions, triangles)
}

#[cfg(test)]
mod tests {
    use super::super::checks::{
        assert_closed_and_oriented, euler_characteristic, signed_volume, unique_edge_count,
    };
    use super::*;
    use crate::vec3::{dot, norm};
    use std::f64::consts::PI;

    #[test]
    fn icosphere_counts_and_euler_characteristic() {
        for level in 0..=4u32 {
            let m = icosphere(level).unwrap();
            let p = 4usize.pow(level);
            assert_eq!(m.n_vertices(), 10 * p + 2, "level {level}");
            assert_eq!(m.n_triangles(), 20 * p);
            assert_eq!(unique_edge_count(&m), 30 * p);
            assert_eq!(euler_characteristic(&m), 2);
        }
        assert_eq!(icosphere(5).unwrap().n_vertices(), 10_242);
        assert_eq!(icosphere(6).unwrap().n_vertices(), 40_962);
    }

    #[test]
    fn icosphere_vertices_are_on_the_unit_sphere() {
        let m = icosphere(5).unwrap();
        for (i, p) in m.positions().iter().enumerate() {
            assert!(
                (norm(*p) - 1.0).abs() <= 1e-15,
                "vertex {i}: |p| = {}",
                norm(*p)
            );
        }
    }

    #[test]
    fn icosphere_is_closed_and_outward_oriented() {
        for level in 0..=3 {
            let m = icosphere(level).unwrap();
            assert_closed_and_oriented(&m);
            assert!(signed_volume(&m) > 0.0);
            // Each face normal points away from the centre.
            for t in 0..m.n_triangles() {
                let [p0, p1, p2] = m.corners(t);
                let centroid = add(add(p0, p1), p2);
                assert!(dot(m.triangle_cross(t), centroid) > 0.0, "triangle {t}");
            }
        }
    }

    #[test]
    fn icosphere_area_and_volume_converge_to_the_sphere() {
        let mut previous_error = f64::INFINITY;
        for level in 0..=5 {
            let m = icosphere(level).unwrap();
            let error = (4.0 * PI - m.total_area()) / (4.0 * PI);
            assert!(
                error > 0.0 && error < previous_error,
                "level {level}: {error}"
            );
            previous_error = error;
        }
        assert!(previous_error < 3e-3, "level 5 area error {previous_error}");
        let v = signed_volume(&icosphere(5).unwrap());
        assert!(
            (v - 4.0 * PI / 3.0).abs() < 5e-3 * 4.0 * PI / 3.0,
            "volume {v}"
        );
    }

    #[test]
    fn icosphere_has_no_duplicate_vertices() {
        let m = icosphere(3).unwrap();
        let mut keys: Vec<[u64; 3]> = m
            .positions()
            .iter()
            .map(|p| p.map(|x| (x * 1e9).round() as i64 as u64))
            .collect();
        keys.sort_unstable();
        keys.dedup();
        assert_eq!(keys.len(), m.n_vertices());
    }

    #[test]
    fn icosphere_levels_are_nested() {
        let coarse = icosphere(2).unwrap();
        let fine = icosphere(3).unwrap();
        assert_eq!(coarse.positions(), &fine.positions()[..coarse.n_vertices()]);
    }

    #[test]
    fn icosphere_level_too_large_is_an_error() {
        assert_eq!(
            icosphere(MAX_ICOSPHERE_LEVEL + 1),
            Err(SyntheticError::LevelTooLarge {
                level: 11,
                max: MAX_ICOSPHERE_LEVEL
            })
        );
        assert!(icosphere(u32::MAX).is_err());
    }

    #[test]
    fn icosphere_level_7_counts() {
        // 163 842 vertices: the largest level the benchmarks use. Its speed is
        // measured by the benchmarks, not here.
        let m = icosphere(7).unwrap();
        assert_eq!(m.n_vertices(), 163_842);
        assert_eq!(m.n_triangles(), 327_680);
    }
}
