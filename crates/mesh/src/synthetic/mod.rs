//! Synthetic shapes with known geometry, for tests, examples, the demo and
//! benchmarks.
//!
//! | function | shape | closed | fails on |
//! |---|---|---|---|
//! | [`icosphere`] | unit sphere, subdivided icosahedron, $10 \cdot 4^\ell + 2$ vertices | yes | `level >` [`MAX_ICOSPHERE_LEVEL`] |
//! | [`grid`], [`unit_square`] | rectangle $[0, w] \times [0, h]$ in the plane $z = 0$ | no (boundary) | zero cells, bad sizes |
//! | [`torus`] | ring torus around the $z$ axis, radii $R > r > 0$ | yes (genus 1) | fewer than 3 segments, bad radii |
//! | [`ellipsoid`] | icosphere scaled by $(a, b, c)$ | yes | bad level or semi-axes |
//! | [`bumpy_sphere`] | icosphere moved radially by Gaussian bumps | yes | bad level or bumps, radius $\le 0$ |
//! | [`subdivide_midpoint`] | any mesh, each triangle split into 4 on its own plane | as input | never (see its panics) |
//! | [`jitter`], [`jitter_tangential`] | any mesh with seeded noise | as input | bad noise size |
//!
//! [`icosphere`], [`ellipsoid`] and [`bumpy_sphere`] of the same level share
//! their connectivity exactly: vertex `i` of one corresponds to vertex `i` of
//! the other, which gives a non-isometric pair with a known ground-truth
//! vertex-to-vertex map. [`subdivide_midpoint`] applied to `icosphere(l)`
//! gives the connectivity of `icosphere(l + 1)` too.
//!
//! Analytic references these shapes are made for: the Laplace–Beltrami
//! eigenvalues of the unit sphere are $l(l + 1)$ with multiplicity
//! $2l + 1$; those of the unit square with Neumann boundary conditions are
//! $\pi^2 (m^2 + n^2)$; the area of the torus is $4 \pi^2 R r$.
//!
//! Every triangle is counter-clockwise seen from outside (outward normal
//! $(p_1 - p_0) \times (p_2 - p_0)$); the grid faces $+z$.
//!
//! Randomness comes from [`Rng`], a small seeded generator (xoshiro256\*\*
//! seeded by SplitMix64) whose stream is bit-identical on every platform; other
//! crates use it for their seeded tests too.

mod bumpy;
#[cfg(test)]
mod checks;
mod edges;
mod ellipsoid;
mod grid;
mod icosphere;
mod jitter;
mod rng;
mod subdivide;
mod torus;

pub use bumpy::{Bump, BumpyParams, bumpy_sphere};
pub use ellipsoid::ellipsoid;
pub use grid::{grid, unit_square};
pub use icosphere::{MAX_ICOSPHERE_LEVEL, icosphere};
pub use jitter::{jitter, jitter_tangential};
pub use rng::Rng;
pub use subdivide::subdivide_midpoint;
pub use torus::torus;

use crate::error::MeshError;

/// An invalid parameter of a synthetic shape, named with its value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SyntheticError {
    /// A count (segments, cells) below its minimum.
    #[error("{parameter} = {value} is too small: at least {min} is needed")]
    TooFew {
        /// Name of the parameter, as in the function signature.
        parameter: &'static str,
        /// The value given.
        value: usize,
        /// Smallest accepted value.
        min: usize,
    },
    /// A real parameter that is non-finite or out of its range.
    #[error("{parameter} = {value} is invalid: it must be {requirement}")]
    InvalidValue {
        /// Name of the parameter, as in the function signature.
        parameter: &'static str,
        /// The value given.
        value: f64,
        /// What the value must be, for example `"finite and positive"`.
        requirement: &'static str,
    },
    /// An icosphere subdivision level above [`MAX_ICOSPHERE_LEVEL`].
    #[error(
        "icosphere level {level} is too large: at most {max} is supported \
         (10·4^level + 2 vertices)"
    )]
    LevelTooLarge {
        /// The level given.
        level: u32,
        /// Largest accepted level.
        max: u32,
    },
    /// A field of one [`Bump`] of a [`BumpyParams`] that is non-finite or out of range.
    #[error("bump {bump}: {parameter} = {value} is invalid: it must be {requirement}")]
    InvalidBump {
        /// 0-based index of the bump in [`BumpyParams::bumps`].
        bump: usize,
        /// Name of the field.
        parameter: &'static str,
        /// The value given (for a direction: its length).
        value: f64,
        /// What the value must be.
        requirement: &'static str,
    },
    /// A shape that would need more vertices than `u32` indices can address.
    #[error(
        "the {shape} would have {n_vertices} vertices; at most {} are supported",
        u32::MAX
    )]
    TooManyVertices {
        /// Which shape.
        shape: &'static str,
        /// Number of vertices it would have.
        n_vertices: u128,
    },
    /// A bumpy sphere whose radius is not positive at some vertex, so it would
    /// not be star-shaped around the origin.
    #[error(
        "the bumpy sphere has radius {radius} at vertex {vertex}; it must be \
         positive (and finite) everywhere to stay star-shaped"
    )]
    NotStarShaped {
        /// 0-based vertex index.
        vertex: usize,
        /// Radius $r(u)$ there.
        radius: f64,
    },
    /// The resulting arrays break an invariant of [`TriMesh`](crate::TriMesh)
    /// (for example noise so large that a coordinate overflows to infinity).
    #[error(transparent)]
    Mesh(#[from] MeshError),
}

/// Checks that `value` is finite and strictly positive.
fn check_positive(parameter: &'static str, value: f64) -> Result<(), SyntheticError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(SyntheticError::InvalidValue {
            parameter,
            value,
            requirement: "finite and positive",
        })
    }
}

/// Checks that `value` is finite and not negative.
fn check_non_negative(parameter: &'static str, value: f64) -> Result<(), SyntheticError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(SyntheticError::InvalidValue {
            parameter,
            value,
            requirement: "finite and not negative",
        })
    }
}

/// Checks that `value >= min`.
fn check_at_least(parameter: &'static str, value: usize, min: usize) -> Result<(), SyntheticError> {
    if value >= min {
        Ok(())
    } else {
        Err(SyntheticError::TooFew {
            parameter,
            value,
            min,
        })
    }
}

/// Checks that a shape with `n_vertices` vertices can be indexed by `u32`.
fn check_vertex_count(shape: &'static str, n_vertices: u128) -> Result<(), SyntheticError> {
    if n_vertices <= u128::from(u32::MAX) {
        Ok(())
    } else {
        Err(SyntheticError::TooManyVertices { shape, n_vertices })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn synthetic_error_messages_name_parameter_and_value() {
        let e = check_positive("width", -1.5).unwrap_err();
        assert_eq!(
            e.to_string(),
            "width = -1.5 is invalid: it must be finite and positive"
        );
        let e = check_at_least("nx", 0, 1).unwrap_err();
        assert_eq!(e.to_string(), "nx = 0 is too small: at least 1 is needed");
        assert!(check_non_negative("sigma", f64::NAN).is_err());
        assert!(check_non_negative("sigma", 0.0).is_ok());
        assert!(check_vertex_count("grid", u128::from(u32::MAX)).is_ok());
        assert!(check_vertex_count("grid", u128::from(u32::MAX) + 1).is_err());
    }
}
