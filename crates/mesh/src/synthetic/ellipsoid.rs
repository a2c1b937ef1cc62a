//! An ellipsoid with the connectivity of the icosphere.

use super::{SyntheticError, check_positive, icosphere};
use crate::trimesh::TriMesh;

/// The ellipsoid $x^2/a^2 + y^2/b^2 + z^2/c^2 = 1$: [`icosphere`]`(level)`
/// with every vertex scaled by `semi_axes = [a, b, c]` along $x, y, z$.
///
/// Same triangles and vertex numbering as `icosphere(level)` (and as
/// [`bumpy_sphere`](super::bumpy_sphere) of the same level), so vertex `i` ↔
/// vertex `i` is the ground-truth correspondence. Every vertex lies exactly
/// on the ellipsoid up to rounding; the orientation stays outward (a
/// positive diagonal scaling keeps orientations). Unequal semi-axes make it
/// non-isometric to the sphere.
///
/// # Errors
/// [`SyntheticError::LevelTooLarge`] as for [`icosphere`];
/// [`SyntheticError::InvalidValue`] if a semi-axis is not finite and positive.
pub fn ellipsoid(level: u32, semi_axes: [f64; 3]) -> Result<TriMesh, SyntheticError> {
    check_positive("semi_axes[0]", semi_axes[0])?;
    check_positive("semi_axes[1]", semi_axes[1])?;
    check_positive("semi_axes[2]", semi_axes[2])?;
    let sphere = icosphere(level)?;
    let positions = sphere
        .positions()
        .iter()
        .map(|p| {
            [
                p[0] * semi_axes[0],
                p[1] * semi_axes[1],
                p[2] * semi_axes[2],
            ]
        })
        .collect();
    Ok(sphere.with_positions(positions)?)
}

#[cfg(test)]
mod tests {
    use super::super::checks::{assert_closed_and_oriented, signed_volume};
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn ellipsoid_shares_icosphere_connectivity_and_lies_on_the_ellipsoid() {
        let [a, b, c] = [2.0, 1.0, 0.5];
        let e = ellipsoid(3, [a, b, c]).unwrap();
        let s = icosphere(3).unwrap();
        assert_eq!(e.triangles(), s.triangles());
        for (p, q) in e.positions().iter().zip(s.positions()) {
            let f = (p[0] / a).powi(2) + (p[1] / b).powi(2) + (p[2] / c).powi(2);
            assert!((f - 1.0).abs() < 1e-14);
            assert_eq!(p[0], q[0] * a);
        }
        assert_closed_and_oriented(&e);
        let v = signed_volume(&ellipsoid(5, [a, b, c]).unwrap());
        let exact = 4.0 / 3.0 * PI * a * b * c;
        assert!(v > 0.0 && (v - exact).abs() < 5e-3 * exact, "volume {v}");
    }

    #[test]
    fn ellipsoid_with_unit_axes_is_the_icosphere() {
        assert_eq!(ellipsoid(2, [1.0; 3]).unwrap(), icosphere(2).unwrap());
    }

    #[test]
    fn ellipsoid_rejects_bad_parameters() {
        assert!(matches!(
            ellipsoid(2, [1.0, 0.0, 1.0]),
            Err(SyntheticError::InvalidValue {
                parameter: "semi_axes[1]",
                ..
            })
        ));
        assert!(matches!(
            ellipsoid(2, [1.0, 1.0, f64::INFINITY]),
            Err(SyntheticError::InvalidValue {
                parameter: "semi_axes[2]",
                ..
            })
        ));
        assert!(matches!(
            ellipsoid(11, [1.0; 3]),
            Err(SyntheticError::LevelTooLarge { .. })
        ));
    }
}
