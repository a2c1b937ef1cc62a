//! An orthographic camera given by a view direction and an up vector.
//!
//! The camera looks along [`Camera::view_dir`]; the image's vertical axis
//! (upwards on screen) is [`Camera::up`] made orthogonal to the view
//! direction, and the image's horizontal axis (rightwards) is
//! `view_dir × up`. The presets follow the *z-up* convention (as in Blender):
//! [`Camera::front`] looks along `+y` with `+z` up, so `+x` is to the right.
//!
//! The scale and centre are not part of the camera: the renderer fits the
//! projection of the scene's vertices (its bounding box in view coordinates)
//! into the image, keeping the aspect ratio, with a margin.

use cqhb_mesh::vec3::{cross, dot};

use crate::error::RenderError;

/// An orthographic view: a direction to look along and an up vector.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// Direction the camera looks along (from the viewer into the scene); need
    /// not be normalized, must be nonzero.
    pub view_dir: [f64; 3],
    /// Up direction on screen; must not be parallel to `view_dir`.
    pub up: [f64; 3],
}

impl Default for Camera {
    /// [`Camera::front`].
    fn default() -> Self {
        Camera::front()
    }
}

/// The orthonormal view frame of a [`Camera`]: `right`, `up`, `forward`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ViewFrame {
    /// Rightwards on screen.
    pub right: [f64; 3],
    /// Upwards on screen.
    pub up: [f64; 3],
    /// Into the screen (away from the viewer).
    pub forward: [f64; 3],
}

impl ViewFrame {
    /// View coordinates `(x right, y up, depth)` of world point `p`; a
    /// larger depth is farther from the viewer.
    pub fn project(&self, p: [f64; 3]) -> [f64; 3] {
        [dot(p, self.right), dot(p, self.up), dot(p, self.forward)]
    }
}

impl Camera {
    /// A camera looking along `view_dir` with `up` upwards on screen.
    pub fn new(view_dir: [f64; 3], up: [f64; 3]) -> Camera {
        Camera { view_dir, up }
    }

    /// Looking along `+y`, `+z` up (`+x` to the right).
    pub fn front() -> Camera {
        Camera::new([0.0, 1.0, 0.0], [0.0, 0.0, 1.0])
    }

    /// Looking along `−y`, `+z` up (`−x` to the right).
    pub fn back() -> Camera {
        Camera::new([0.0, -1.0, 0.0], [0.0, 0.0, 1.0])
    }

    /// Looking along `−x` (from the `+x` side), `+z` up.
    pub fn right() -> Camera {
        Camera::new([-1.0, 0.0, 0.0], [0.0, 0.0, 1.0])
    }

    /// Looking along `+x` (from the `−x` side), `+z` up.
    pub fn left() -> Camera {
        Camera::new([1.0, 0.0, 0.0], [0.0, 0.0, 1.0])
    }

    /// Looking down along `−z`, `+y` up.
    pub fn top() -> Camera {
        Camera::new([0.0, 0.0, -1.0], [0.0, 1.0, 0.0])
    }

    /// Looking along `−z` with `+y` up: the usual *y-up* front view (for
    /// meshes modelled with `y` up, as glTF's convention is).
    pub fn front_y_up() -> Camera {
        Camera::new([0.0, 0.0, -1.0], [0.0, 1.0, 0.0])
    }

    /// The orthonormal frame.
    ///
    /// # Errors
    /// [`RenderError::InvalidParameter`] if `view_dir` is zero or not finite
    /// or `up` is (nearly) parallel to it.
    pub fn frame(&self) -> Result<ViewFrame, RenderError> {
        let f = normalize(self.view_dir).ok_or_else(|| {
            RenderError::InvalidParameter(format!("view direction {:?}", self.view_dir))
        })?;
        let r = normalize(cross(f, self.up)).ok_or_else(|| {
            RenderError::InvalidParameter(format!(
                "up {:?} parallel to view direction {:?}",
                self.up, self.view_dir
            ))
        })?;
        let u = cross(r, f);
        Ok(ViewFrame {
            right: r,
            up: u,
            forward: f,
        })
    }
}

pub(crate) fn normalize(a: [f64; 3]) -> Option<[f64; 3]> {
    let n = dot(a, a).sqrt();
    if n.is_finite() && n > 1e-12 {
        Some([a[0] / n, a[1] / n, a[2] / n])
    } else {
        None
    }
}
