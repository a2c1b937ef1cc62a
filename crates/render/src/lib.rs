//! Headless rendering for cqhb, with no system libraries: pictures of
//! meshes carrying scalar fields (basis functions, errors), matrix heat maps
//! (functional maps, `Φ̂ᵀWΦ̂`) and line plots (cumulative error curves),
//! composed into panel grids with titles and written as PNG files.
//!
//! Everything is drawn on the CPU: a software triangle rasterizer with a
//! z-buffer ([`raster`]), an orthographic camera fitted to the mesh
//! ([`camera`]), text from an embedded open font through a pure-Rust glyph
//! rasterizer ([`text`]), PNG encoding through the `png` crate ([`image`]).
//!
//! # Conventions
//!
//! - **Image coordinates**: pixel `(x, y)` has its origin at the top-left
//!   corner, `x` to the right, `y` downwards; pixel `(x, y)` covers the square
//!   `[x, x + 1) × [y, y + 1)` and its centre is `(x + ½, y + ½)`.
//! - **Colour space**: every colour ([`Rgba`], the colour maps of
//!   [`cqhb_mesh::colormap`]) is **sRGB-encoded**, 8 bits per channel, with
//!   straight (not premultiplied) alpha; PNG files store these values as they
//!   are.
//! - **Hot and cold**: signed fields use the diverging
//!   [`Colormap::Coolwarm`](cqhb_mesh::colormap::Colormap::Coolwarm) map over a
//!   range symmetric about zero by default: *hot* (red) is positive, *cold*
//!   (blue) is negative, zero is the light grey midpoint.
//! - **Depth**: in the rasterizer a smaller depth is nearer the viewer.
//!
//! # Modules
//!
//! [`image`] (framebuffer, PNG), [`camera`] (view direction, fitting),
//! [`raster`] (triangles with a z-buffer, lines, discs), [`mesh`] (meshes with
//! fields, markers and correspondence lines), [`heatmap`] (matrices with a
//! colour bar), [`plot`] (curves with axes and legend), [`text`] (embedded
//! font), [`layout`] (grids of titled panels), [`error`].
//!
//! # Example
//!
//! ```
//! use cqhb_render::{Camera, MeshParams, render_mesh};
//! let sphere = cqhb_mesh::synthetic::icosphere(2)?;
//! let field: Vec<f64> = sphere.positions().iter().map(|p| p[2]).collect();
//! let params = MeshParams { width: 120, height: 90, ..MeshParams::default() };
//! let image = render_mesh(&sphere, Some(&field), &Camera::front(), &params)?;
//! let png = image.encode_png()?;
//! assert_eq!(&png[1..4], b"PNG");
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![deny(missing_docs)]

pub mod camera;
pub mod error;
pub mod heatmap;
pub mod image;
pub mod layout;
pub mod mesh;
pub mod plot;
pub mod raster;
pub mod text;

pub use camera::Camera;
pub use error::RenderError;
pub use heatmap::{HeatmapParams, render_heatmap};
pub use image::{Image, Rgba};
pub use layout::{Grid, Panel};
pub use mesh::{MeshParams, SceneMesh, Shading, render_mesh, render_pair, render_scene};
pub use plot::{PlotParams, Series, render_plot};
pub use text::{Align, Font};
