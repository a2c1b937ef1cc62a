//! Pictures of triangle meshes, flat grey or coloured by a per-vertex scalar
//! field, with optional marker points and correspondence lines.
//!
//! Fields are mapped through a [`Colormap`] with the rules of
//! [`cqhb_mesh::colormap::map_scalars`]; by default the diverging
//! [`Colormap::Coolwarm`] over a range symmetric about zero, so a basis
//! function's positive lobes are *hot* (red), negative lobes *cold* (blue)
//! and its nodal set the light grey midpoint. The normalized field value is
//! interpolated across each triangle (Gouraud) and mapped to a colour per
//! pixel — interpolating the vertex *colours* instead would turn the
//! blue–red transition of a diverging map purple instead of passing through
//! its light midpoint. Surfaces are lit per pixel by a head light
//! (slightly above and left of the viewer), two-sided so that inconsistently
//! oriented faces are lit too. Lighting scales the sRGB colour (it is not a
//! physically linear model; it keeps the colour map's hues recognisable).

use cqhb_mesh::TriMesh;
use cqhb_mesh::colormap::{Colormap, NAN_COLOR};

use crate::camera::{Camera, ViewFrame, normalize};
use crate::error::RenderError;
use crate::image::{Image, Rgba};
use crate::raster::{DepthBuffer, draw_line, fill_disc, fill_triangle};
use cqhb_mesh::vec3::dot;

/// How surfaces are lit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Shading {
    /// No lighting: the interpolated vertex colours as they are.
    Unlit,
    /// Ambient plus diffuse (Lambert) light.
    Lambert,
    /// Ambient plus diffuse plus a white Blinn–Phong highlight.
    #[default]
    Phong,
}

/// Options of [`render_mesh`], [`render_pair`] and [`render_scene`].
#[derive(Debug, Clone, PartialEq)]
pub struct MeshParams {
    /// Image width in pixels. Default 800.
    pub width: u32,
    /// Image height in pixels. Default 600.
    pub height: u32,
    /// Background colour. Default white.
    pub background: Rgba,
    /// Colour map for scalar fields. Default [`Colormap::Coolwarm`].
    pub colormap: Colormap,
    /// Field values shown at the two ends of the map; `None` (the default)
    /// uses each mesh's [`Colormap::default_range`]: symmetric `±max|f|`
    /// for coolwarm, `min..max` for viridis. Must be finite.
    pub range: Option<(f64, f64)>,
    /// Surface colour of meshes without a field. Default grey `(190, 190, 190)`.
    pub base_color: Rgba,
    /// Lighting model. Default [`Shading::Phong`].
    pub shading: Shading,
    /// Ambient light fraction. Default 0.35.
    pub ambient: f32,
    /// Diffuse light fraction. Default 0.65.
    pub diffuse: f32,
    /// Strength of the white highlight ([`Shading::Phong`] only). Default 0.12.
    pub specular: f32,
    /// Blinn–Phong exponent. Default 40.
    pub shininess: f32,
    /// Empty border on each side, as a fraction of the image's smaller side.
    /// Default 0.05.
    pub margin: f64,
    /// Marker disc radius in pixels. Default 4.
    pub marker_radius: f32,
    /// Marker colour. Default black.
    pub marker_color: Rgba,
    /// Correspondence line width in pixels. Default 1.
    pub line_width: f32,
    /// Correspondence line colour. Default dark green `(20, 120, 40)`, 200/255 opaque.
    pub line_color: Rgba,
    /// Gap between the two meshes of [`render_pair`], as a fraction of the
    /// wider one's width. Default 0.15.
    pub gap: f64,
}

impl Default for MeshParams {
    fn default() -> Self {
        MeshParams {
            width: 800,
            height: 600,
            background: Rgba::WHITE,
            colormap: Colormap::Coolwarm,
            range: None,
            base_color: Rgba::rgb(190, 190, 190),
            shading: Shading::Phong,
            ambient: 0.35,
            diffuse: 0.65,
            specular: 0.12,
            shininess: 40.0,
            margin: 0.05,
            marker_radius: 4.0,
            marker_color: Rgba::BLACK,
            line_width: 1.0,
            line_color: Rgba([20, 120, 40, 200]),
            gap: 0.15,
        }
    }
}

/// One mesh of a scene.
#[derive(Debug, Clone, Copy)]
pub struct SceneMesh<'a> {
    /// The mesh.
    pub mesh: &'a TriMesh,
    /// A value per vertex to colour by, or `None` for
    /// [`MeshParams::base_color`].
    pub field: Option<&'a [f64]>,
    /// Translation added to every vertex (world units).
    pub offset: [f64; 3],
    /// Vertices marked with a disc (drawn on top of everything).
    pub markers: &'a [u32],
}

impl<'a> SceneMesh<'a> {
    /// A mesh with an optional field, no offset, no markers.
    pub fn new(mesh: &'a TriMesh, field: Option<&'a [f64]>) -> SceneMesh<'a> {
        SceneMesh {
            mesh,
            field,
            offset: [0.0; 3],
            markers: &[],
        }
    }
}

/// Renders one mesh, coloured by `field` (one value per vertex) or flat grey.
///
/// # Errors
/// See [`render_scene`].
pub fn render_mesh(
    mesh: &TriMesh,
    field: Option<&[f64]>,
    camera: &Camera,
    params: &MeshParams,
) -> Result<Image, RenderError> {
    render_scene(&[SceneMesh::new(mesh, field)], &[], camera, params)
}

/// Renders two meshes side by side (`b` to the right of `a` on screen,
/// vertically centred on it) with markers at the corresponding vertices
/// `pairs[k] = [vertex of a, vertex of b]` and a line between each pair.
///
/// # Errors
/// See [`render_scene`].
pub fn render_pair(
    a: (&TriMesh, Option<&[f64]>),
    b: (&TriMesh, Option<&[f64]>),
    pairs: &[[u32; 2]],
    camera: &Camera,
    params: &MeshParams,
) -> Result<Image, RenderError> {
    let frame = camera.frame()?;
    let ext_a = extent(a.0, &frame);
    let ext_b = extent(b.0, &frame);
    let (Some(ea), Some(eb)) = (ext_a, ext_b) else {
        return Err(RenderError::Empty("a mesh without vertices"));
    };
    let width = (ea[1] - ea[0]).max(eb[1] - eb[0]);
    let shift_x = ea[1] + params.gap * width - eb[0];
    let shift_y = 0.5 * (ea[2] + ea[3]) - 0.5 * (eb[2] + eb[3]);
    let offset = [0, 1, 2].map(|i| shift_x * frame.right[i] + shift_y * frame.up[i]);
    let markers_a: Vec<u32> = pairs.iter().map(|p| p[0]).collect();
    let markers_b: Vec<u32> = pairs.iter().map(|p| p[1]).collect();
    let scene = [
        SceneMesh {
            mesh: a.0,
            field: a.1,
            offset: [0.0; 3],
            markers: &markers_a,
        },
        SceneMesh {
            mesh: b.0,
            field: b.1,
            offset,
            markers: &markers_b,
        },
    ];
    let segments: Vec<[(usize, u32); 2]> = pairs.iter().map(|p| [(0, p[0]), (1, p[1])]).collect();
    render_scene(&scene, &segments, camera, params)
}

/// `[x_min, x_max, y_min, y_max]` of the projected vertices.
fn extent(mesh: &TriMesh, frame: &ViewFrame) -> Option<[f64; 4]> {
    let mut e: Option<[f64; 4]> = None;
    for &p in mesh.positions() {
        let q = frame.project(p);
        e = Some(match e {
            None => [q[0], q[0], q[1], q[1]],
            Some(e) => [
                e[0].min(q[0]),
                e[1].max(q[0]),
                e[2].min(q[1]),
                e[3].max(q[1]),
            ],
        });
    }
    e
}

/// Renders several meshes in one orthographic view fitted to all of them,
/// then the line segments `segments[k] = [(mesh, vertex), (mesh, vertex)]`
/// (indices into `meshes` and its vertices), then every mesh's markers.
/// Lines and markers are drawn on top of the surfaces (not depth tested).
///
/// # Errors
/// - [`RenderError::InvalidSize`] for a zero or too large image size;
/// - [`RenderError::InvalidParameter`] for a bad camera or a non-finite
///   range;
/// - [`RenderError::LengthMismatch`] if a field's length is not the mesh's
///   number of vertices;
/// - [`RenderError::VertexOutOfRange`] / [`RenderError::MeshOutOfRange`]
///   for bad markers or segments;
/// - [`RenderError::Empty`] if no mesh has a vertex.
pub fn render_scene(
    meshes: &[SceneMesh<'_>],
    segments: &[[(usize, u32); 2]],
    camera: &Camera,
    params: &MeshParams,
) -> Result<Image, RenderError> {
    let mut image = Image::new(params.width, params.height, params.background)?;
    let frame = camera.frame()?;
    if let Some((lo, hi)) = params.range
        && !(lo.is_finite() && hi.is_finite())
    {
        return Err(RenderError::InvalidParameter(format!(
            "colour range ({lo}, {hi}) is not finite"
        )));
    }
    for m in meshes {
        let n = m.mesh.n_vertices();
        if let Some(f) = m.field
            && f.len() != n
        {
            return Err(RenderError::LengthMismatch {
                what: "field",
                expected: n,
                got: f.len(),
            });
        }
        if let Some(&index) = m.markers.iter().find(|&&i| i as usize >= n) {
            return Err(RenderError::VertexOutOfRange {
                what: "markers",
                index,
                n_vertices: n,
            });
        }
    }
    for seg in segments {
        for &(mi, vi) in seg {
            let m = meshes.get(mi).ok_or(RenderError::MeshOutOfRange {
                index: mi,
                n_meshes: meshes.len(),
            })?;
            if vi as usize >= m.mesh.n_vertices() {
                return Err(RenderError::VertexOutOfRange {
                    what: "segments",
                    index: vi,
                    n_vertices: m.mesh.n_vertices(),
                });
            }
        }
    }

    // View coordinates of every vertex, and the fit.
    let views: Vec<Vec<[f64; 3]>> = meshes
        .iter()
        .map(|m| {
            m.mesh
                .positions()
                .iter()
                .map(|p| {
                    frame.project([p[0] + m.offset[0], p[1] + m.offset[1], p[2] + m.offset[2]])
                })
                .collect()
        })
        .collect();
    let mut ext: Option<[f64; 4]> = None;
    for q in views.iter().flatten() {
        ext = Some(match ext {
            None => [q[0], q[0], q[1], q[1]],
            Some(e) => [
                e[0].min(q[0]),
                e[1].max(q[0]),
                e[2].min(q[1]),
                e[3].max(q[1]),
            ],
        });
    }
    let e = ext.ok_or(RenderError::Empty("no mesh vertices"))?;
    let (w, h) = (f64::from(params.width), f64::from(params.height));
    let pad = params.margin.clamp(0.0, 0.45) * w.min(h);
    let (dx, dy) = (e[1] - e[0], e[3] - e[2]);
    let sx = if dx > 0.0 {
        (w - 2.0 * pad) / dx
    } else {
        f64::INFINITY
    };
    let sy = if dy > 0.0 {
        (h - 2.0 * pad) / dy
    } else {
        f64::INFINITY
    };
    let mut scale = sx.min(sy);
    if !scale.is_finite() {
        scale = 1.0;
    }
    let (cx, cy) = (0.5 * (e[0] + e[1]), 0.5 * (e[2] + e[3]));
    // depth in pixels from the nearest vertex, so that it fits an f32 at
    // any finite scale of the scene (the raw depth of a mesh at 1e150
    // overflowed to infinity and nothing passed the depth test)
    let z0 = views
        .iter()
        .flatten()
        .map(|q| q[2])
        .fold(f64::INFINITY, f64::min);
    let to_screen = |q: [f64; 3]| -> [f32; 3] {
        [
            (0.5 * w + (q[0] - cx) * scale) as f32,
            (0.5 * h - (q[1] - cy) * scale) as f32,
            ((q[2] - z0) * scale) as f32,
        ]
    };

    // Lighting in view coordinates (x right, y up, z into the screen).
    let light = normalize([-0.35, 0.45, -1.0]).unwrap_or([0.0, 0.0, -1.0]);
    let half = normalize([light[0], light[1], light[2] - 1.0]).unwrap_or([0.0, 0.0, -1.0]);
    let light = light.map(|c| c as f32);
    let half = half.map(|c| c as f32);
    let (ambient, diffuse, specular, shininess) = (
        params.ambient,
        params.diffuse,
        params.specular,
        params.shininess,
    );
    let shading = params.shading;

    let mut depth = DepthBuffer::new(params.width, params.height);
    for (m, view) in meshes.iter().zip(&views) {
        // Per vertex: the normalized field value in [0, 1] (NaN for NaN).
        let ts: Option<Vec<f32>> = m
            .field
            .map(|f| normalized(f, params.colormap, params.range));
        let base = params.base_color.to_f32();
        let colormap = params.colormap;
        let normals: Vec<[f32; 3]> = if shading == Shading::Unlit {
            Vec::new()
        } else {
            unit_scale_normals(m.mesh)
                .into_iter()
                .map(|n| {
                    [
                        dot(n, frame.right) as f32,
                        dot(n, frame.up) as f32,
                        dot(n, frame.forward) as f32,
                    ]
                })
                .collect()
        };
        let screen: Vec<[f32; 3]> = view.iter().map(|&q| to_screen(q)).collect();
        for t in m.mesh.triangles() {
            let idx = t.map(|i| i as usize);
            let v = idx.map(|i| screen[i]);
            let tv = ts.as_ref().map(|ts| idx.map(|i| ts[i]));
            let n = if normals.is_empty() {
                [[0.0; 3]; 3]
            } else {
                idx.map(|i| normals[i])
            };
            fill_triangle(&mut image, &mut depth, v, |b| {
                let mut col = match tv {
                    Some(t) => {
                        let t = b[0] * t[0] + b[1] * t[1] + b[2] * t[2];
                        if t.is_nan() {
                            NAN_COLOR
                        } else {
                            colormap.eval(f64::from(t))
                        }
                    }
                    None => base,
                };
                if shading != Shading::Unlit {
                    let mut nn = [0.0f32; 3];
                    for k in 0..3 {
                        nn[k] = b[0] * n[0][k] + b[1] * n[1][k] + b[2] * n[2][k];
                    }
                    let len = (nn[0] * nn[0] + nn[1] * nn[1] + nn[2] * nn[2]).sqrt();
                    let (lambert, spec) = if len > 0.0 && len.is_finite() {
                        let nn = nn.map(|x| x / len);
                        let ndl = (nn[0] * light[0] + nn[1] * light[1] + nn[2] * light[2]).abs();
                        let ndh = (nn[0] * half[0] + nn[1] * half[1] + nn[2] * half[2]).abs();
                        (ndl, ndh.powf(shininess))
                    } else {
                        (1.0, 0.0)
                    };
                    let f = ambient + diffuse * lambert;
                    let s = if shading == Shading::Phong {
                        specular * spec
                    } else {
                        0.0
                    };
                    col = col.map(|x| x * f + s);
                }
                Rgba::from_f32(col)
            });
        }
    }

    let vertex_px = |mi: usize, vi: u32| -> [f32; 2] {
        let s = to_screen(views[mi][vi as usize]);
        [s[0], s[1]]
    };
    for seg in segments {
        let a = vertex_px(seg[0].0, seg[0].1);
        let b = vertex_px(seg[1].0, seg[1].1);
        draw_line(&mut image, a, b, params.line_width, params.line_color);
    }
    for (mi, m) in meshes.iter().enumerate() {
        for &vi in m.markers {
            fill_disc(
                &mut image,
                vertex_px(mi, vi),
                params.marker_radius,
                params.marker_color,
            );
        }
    }
    Ok(image)
}

/// Field values mapped to `[0, 1]` with the rules of
/// [`cqhb_mesh::colormap::map_scalars`] (default range, degenerate ranges,
/// infinities, reversed ranges); NaN stays NaN. The range is finite (checked
/// by the caller).
/// The vertex normals of `mesh` computed on a copy scaled by a power of two
/// to unit size: the same normals (the scaling is exact unless it
/// underflows), also
/// for meshes so large or small that the cross products of their edges
/// overflow or underflow.
fn unit_scale_normals(mesh: &TriMesh) -> Vec<[f64; 3]> {
    let big = mesh
        .positions()
        .iter()
        .flatten()
        .fold(0.0f64, |m, x| m.max(x.abs()));
    if !(big.is_finite() && big > 0.0) {
        return mesh.vertex_normals();
    }
    let s = 2f64.powi(-(big.log2().floor() as i32));
    let scaled: Vec<[f64; 3]> = mesh.positions().iter().map(|p| p.map(|x| x * s)).collect();
    match TriMesh::new(scaled, mesh.triangles().to_vec()) {
        Ok(m) => m.vertex_normals(),
        Err(_) => mesh.vertex_normals(),
    }
}

fn normalized(values: &[f64], map: Colormap, range: Option<(f64, f64)>) -> Vec<f32> {
    let (lo, hi) = range.unwrap_or_else(|| map.default_range(values));
    let width = hi - lo;
    values
        .iter()
        .map(|&v| {
            // NaN stays NaN through the clamp.
            let t = cqhb_mesh::colormap::normalize(v, lo, width).clamp(0.0, 1.0);
            t as f32
        })
        .collect()
}
