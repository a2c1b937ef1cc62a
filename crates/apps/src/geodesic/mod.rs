//! Geodesic distances on meshes, for evaluating correspondences: the heat
//! method ([`HeatGeodesics`]), the geodesic diameter, and the orientation
//! of pairs of distance functions ([`distance_orientation`]).

pub(crate) mod face;
mod heat;
mod orientation;

pub use heat::{HeatGeodesics, HeatParams};
pub use orientation::distance_orientation;
pub(crate) use orientation::outward_sign;

use crate::error::AppsError;

/// An estimate of the geodesic diameter $\max_{x,y} d(x, y)$ by repeated
/// double sweeps: from vertex 0 to its farthest vertex $a$, from $a$ to its
/// farthest $b$, and so on while the distance grows (at most `sweeps`
/// sweeps). A lower bound, exact on many shapes, within a few percent on
/// the others (it is how the field normalizes errors "by the diameter").
/// On a mesh of several components: the largest finite distance reached,
/// a diameter of the component the sweeps run in.
///
/// # Errors
/// From [`HeatGeodesics::distances`].
pub fn geodesic_diameter(geo: &HeatGeodesics, sweeps: usize) -> Result<f64, AppsError> {
    let mut from = 0usize;
    let mut best = 0.0f64;
    for _ in 0..sweeps.max(1) {
        let d = geo.distances(&[from])?;
        let (far, dist) = (0..d.nrows())
            .map(|v| (v, d[(v, 0)]))
            .filter(|x| x.1.is_finite())
            .fold((from, 0.0), |acc, x| if x.1 > acc.1 { x } else { acc });
        if dist <= best {
            break;
        }
        best = dist;
        from = far;
    }
    Ok(best)
}
