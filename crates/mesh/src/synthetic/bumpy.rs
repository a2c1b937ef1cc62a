//! A sphere with smooth radial bumps, with the connectivity of the icosphere.

use super::{Rng, SyntheticError, icosphere};
use crate::trimesh::TriMesh;
use crate::vec3::{dot, norm, scale, sub};

/// One Gaussian bump of a [`BumpyParams`]: adds
/// $a \exp\!\left(-\lVert u - \hat d \rVert^2 / (2 w^2)\right)$ to the radius
/// in direction $u$.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bump {
    /// Centre direction $d$ (any non-zero length; it is normalized to $\hat d$).
    pub direction: [f64; 3],
    /// Height $a$ added to the unit radius at the centre; negative for a dent.
    pub amplitude: f64,
    /// Width $w$ (> 0), in units of the chordal distance on the unit sphere
    /// (about the angle in radians for small widths).
    pub width: f64,
}

/// The radial deformation of a [`bumpy_sphere`]:
/// $r(u) = 1 + \sum_k a_k \exp\!\left(-\lVert u - \hat d_k \rVert^2 / (2 w_k^2)\right)$
/// for a unit direction $u$, a smooth (analytic) function on the sphere.
#[derive(Debug, Clone, PartialEq)]
pub struct BumpyParams {
    /// The bumps; an empty list gives the unit sphere.
    pub bumps: Vec<Bump>,
}

/// Number of bumps of [`BumpyParams::default`].
const DEFAULT_COUNT: usize = 6;
/// Amplitude of the bumps of [`BumpyParams::default`].
const DEFAULT_AMPLITUDE: f64 = 0.3;
/// Width of the bumps of [`BumpyParams::default`].
const DEFAULT_WIDTH: f64 = 0.4;
/// Seed of the directions of [`BumpyParams::default`].
const DEFAULT_SEED: u64 = 0;

impl Default for BumpyParams {
    /// Six outward bumps of amplitude 0.3 and width 0.4 at the directions of
    /// seed 0: clearly non-isometric to the sphere, radius between 1 and
    /// about 1.6, smooth enough to be resolved from level 4 on.
    fn default() -> Self {
        BumpyParams::random(
            DEFAULT_COUNT,
            DEFAULT_AMPLITUDE,
            DEFAULT_WIDTH,
            DEFAULT_SEED,
        )
    }
}

impl BumpyParams {
    /// `count` bumps of the same `amplitude` and `width` at directions drawn
    /// uniformly on the sphere by [`Rng::new`]`(seed)`
    /// ([`Rng::unit_vector`], one per bump, in order).
    ///
    /// The values are not checked here; [`bumpy_sphere`] does.
    pub fn random(count: usize, amplitude: f64, width: f64, seed: u64) -> Self {
        let mut rng = Rng::new(seed);
        let bumps = (0..count)
            .map(|_| Bump {
                direction: rng.unit_vector(),
                amplitude,
                width,
            })
            .collect();
        BumpyParams { bumps }
    }

    /// The radius $r(u)$ in the direction of `u` (normalized first; a zero
    /// `u` gives $r$ at no particular direction, so pass a non-zero one).
    pub fn radius(&self, u: [f64; 3]) -> f64 {
        let u = crate::vec3::normalize(u);
        let mut r = 1.0;
        for b in &self.bumps {
            let d = crate::vec3::normalize(b.direction);
            let diff = sub(u, d);
            r += b.amplitude * (-dot(diff, diff) / (2.0 * b.width * b.width)).exp();
        }
        r
    }

    /// Checks every bump: direction finite and non-zero, amplitude finite,
    /// width finite and positive.
    fn validate(&self) -> Result<(), SyntheticError> {
        for (k, b) in self.bumps.iter().enumerate() {
            let len = norm(b.direction);
            if !(len.is_finite() && len > 0.0) {
                return Err(SyntheticError::InvalidBump {
                    bump: k,
                    parameter: "direction",
                    value: len,
                    requirement: "a finite, non-zero vector",
                });
            }
            if !b.amplitude.is_finite() {
                return Err(SyntheticError::InvalidBump {
                    bump: k,
                    parameter: "amplitude",
                    value: b.amplitude,
                    requirement: "finite",
                });
            }
            if !(b.width.is_finite() && b.width > 0.0) {
                return Err(SyntheticError::InvalidBump {
                    bump: k,
                    parameter: "width",
                    value: b.width,
                    requirement: "finite and positive",
                });
            }
        }
        Ok(())
    }
}

/// A bumpy sphere: vertex $u_i$ of [`icosphere`]`(level)` moved to
/// $r(u_i)\, u_i$, with the radius function $r$ of `params` (see
/// [`BumpyParams`]).
///
/// Same triangles and vertex numbering as `icosphere(level)` and
/// [`ellipsoid`](super::ellipsoid)`(level, _)`: vertex `i` ↔ vertex `i` is the
/// ground-truth correspondence of a non-isometric pair (the bumps stretch
/// the metric). Star-shaped around the origin: every ray from the origin
/// meets the surface once, because $r > 0$ at every vertex (checked) and
/// each triangle spans a cone of rays from the origin; triangles stay
/// counter-clockwise seen from outside.
///
/// # Errors
/// [`SyntheticError::LevelTooLarge`] as for [`icosphere`];
/// [`SyntheticError::InvalidBump`] for a non-finite or zero direction, a
/// non-finite amplitude, or a width that is not finite and positive;
/// [`SyntheticError::NotStarShaped`] naming the first vertex where
/// $r \le 0$ (dents deeper than the unit radius) or $r$ overflows.
pub fn bumpy_sphere(level: u32, params: &BumpyParams) -> Result<TriMesh, SyntheticError> {
    params.validate()?;
    let sphere = icosphere(level)?;
    let mut positions = Vec::with_capacity(sphere.n_vertices());
    for (i, &u) in sphere.positions().iter().enumerate() {
        let r = params.radius(u);
        if !(r.is_finite() && r > 0.0) {
            return Err(SyntheticError::NotStarShaped {
                vertex: i,
                radius: r,
            });
        }
        positions.push(scale(u, r));
    }
    Ok(sphere.with_positions(positions)?)
}

#[cfg(test)]
mod tests {
    use super::super::checks::{assert_closed_and_oriented, signed_volume};
    use super::*;

    #[test]
    fn bumpy_sphere_shares_icosphere_connectivity_and_follows_the_radius() {
        let params = BumpyParams::default();
        assert_eq!(params.bumps.len(), 6);
        let m = bumpy_sphere(4, &params).unwrap();
        let s = icosphere(4).unwrap();
        assert_eq!(m.triangles(), s.triangles());
        for (p, u) in m.positions().iter().zip(s.positions()) {
            let r = norm(*p);
            assert!((r - params.radius(*u)).abs() < 1e-14);
            assert!((1.0..1.0 + 6.0 * 0.3).contains(&r));
            // Radial: p is parallel to u.
            let c = crate::vec3::cross(*p, *u);
            assert!(norm(c) < 1e-14);
        }
        assert_closed_and_oriented(&m);
        assert!(signed_volume(&m) > signed_volume(&s));
        // Non-isometric to the sphere: the area grows noticeably.
        assert!(m.total_area() > 1.05 * s.total_area());
    }

    #[test]
    fn bumpy_sphere_radius_at_a_bump_centre() {
        let params = BumpyParams {
            bumps: vec![Bump {
                direction: [0.0, 0.0, 2.0],
                amplitude: 0.5,
                width: 0.3,
            }],
        };
        assert!((params.radius([0.0, 0.0, 1.0]) - 1.5).abs() < 1e-15);
        // At the south pole, |u − d|² = 4.
        let south = 1.0 + 0.5 * (-4.0f64 / (2.0 * 0.09)).exp();
        assert!((params.radius([0.0, 0.0, -3.0]) - south).abs() < 1e-15);
        // A bump centred on icosahedron vertex 1, (1, φ, 0) normalized, lifts
        // that vertex to radius 1.5; vertices far away hardly move.
        let phi = (1.0 + 5f64.sqrt()) / 2.0;
        let params = BumpyParams {
            bumps: vec![Bump {
                direction: [1.0, phi, 0.0],
                amplitude: 0.5,
                width: 0.3,
            }],
        };
        let m = bumpy_sphere(2, &params).unwrap();
        assert!((norm(m.positions()[1]) - 1.5).abs() < 1e-15);
        // Vertex 2 = (−1, −φ, 0) is antipodal.
        assert!((norm(m.positions()[2]) - south).abs() < 1e-15);
    }

    #[test]
    fn bumpy_sphere_is_deterministic_and_seed_dependent() {
        let a = bumpy_sphere(3, &BumpyParams::random(5, 0.2, 0.5, 11)).unwrap();
        let b = bumpy_sphere(3, &BumpyParams::random(5, 0.2, 0.5, 11)).unwrap();
        let c = bumpy_sphere(3, &BumpyParams::random(5, 0.2, 0.5, 12)).unwrap();
        assert_eq!(a, b);
        assert_ne!(a.positions(), c.positions());
        let empty = BumpyParams { bumps: Vec::new() };
        assert_eq!(bumpy_sphere(2, &empty).unwrap(), icosphere(2).unwrap());
    }

    #[test]
    fn bumpy_sphere_rejects_non_star_shaped_and_bad_bumps() {
        let deep = BumpyParams {
            bumps: vec![Bump {
                direction: [1.0, 0.0, 0.0],
                amplitude: -1.5,
                width: 0.5,
            }],
        };
        assert!(matches!(
            bumpy_sphere(2, &deep),
            Err(SyntheticError::NotStarShaped { .. })
        ));
        let mut bad = BumpyParams::default();
        bad.bumps[2].width = 0.0;
        assert!(matches!(
            bumpy_sphere(2, &bad),
            Err(SyntheticError::InvalidBump {
                bump: 2,
                parameter: "width",
                ..
            })
        ));
        let mut bad = BumpyParams::default();
        bad.bumps[0].direction = [0.0; 3];
        assert!(matches!(
            bumpy_sphere(2, &bad),
            Err(SyntheticError::InvalidBump {
                bump: 0,
                parameter: "direction",
                ..
            })
        ));
        let mut bad = BumpyParams::default();
        bad.bumps[1].amplitude = f64::NAN;
        assert!(matches!(
            bumpy_sphere(2, &bad),
            Err(SyntheticError::InvalidBump {
                bump: 1,
                parameter: "amplitude",
                ..
            })
        ));
        assert!(matches!(
            bumpy_sphere(11, &BumpyParams::default()),
            Err(SyntheticError::LevelTooLarge { .. })
        ));
    }
}
