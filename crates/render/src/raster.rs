//! Rasterization primitives: triangles with a z-buffer, anti-aliased line
//! segments and discs.
//!
//! Coordinates are continuous image coordinates (see the crate
//! documentation): pixel `(x, y)` is sampled at its centre `(x + ½, y + ½)`.
//! Triangles follow the top-left fill rule, so two triangles sharing an edge
//! never both cover (or both miss) a pixel centre on it; either orientation
//! is drawn (no back-face culling). Depth: smaller is nearer.

use crate::image::{Image, Rgba};

/// A depth buffer the size of an image, initialised to `+∞` (nothing drawn).
#[derive(Debug, Clone)]
pub struct DepthBuffer {
    width: u32,
    height: u32,
    depth: Vec<f32>,
}

impl DepthBuffer {
    /// A buffer of `width × height` depths, all `+∞`.
    pub fn new(width: u32, height: u32) -> DepthBuffer {
        DepthBuffer {
            width,
            height,
            depth: vec![f32::INFINITY; width as usize * height as usize],
        }
    }

    /// The depth at pixel `(x, y)`, `None` outside; `+∞` where nothing was
    /// drawn.
    pub fn get(&self, x: u32, y: u32) -> Option<f32> {
        if x < self.width && y < self.height {
            Some(self.depth[y as usize * self.width as usize + x as usize])
        } else {
            None
        }
    }
}

/// Signed doubled area of `(a, b, p)`; positive when `p` is to the right of
/// `a → b` in image coordinates (y down) — clockwise on screen.
fn edge(a: [f32; 2], b: [f32; 2], p: [f32; 2]) -> f32 {
    (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0])
}

/// Fills the triangle with screen vertices `v[i] = [x, y, depth]`, testing
/// and writing `depth`: a pixel is drawn when its centre is inside (top-left
/// rule on edges) and its interpolated depth is smaller than the buffer's.
/// `shade` gets the barycentric weights `[w0, w1, w2]` (summing to 1) of the
/// pixel centre and returns its colour, written without blending.
///
/// Degenerate (zero-area) or non-finite triangles draw nothing. `depth` must
/// be the size of `image` (it is, when both come from the same
/// `width × height`); pixels outside either are skipped.
pub fn fill_triangle(
    image: &mut Image,
    depth: &mut DepthBuffer,
    v: [[f32; 3]; 3],
    mut shade: impl FnMut([f32; 3]) -> Rgba,
) {
    let p = v.map(|q| [q[0], q[1]]);
    let area = edge(p[0], p[1], p[2]);
    if area == 0.0 || !area.is_finite() || v.iter().flatten().any(|c| !c.is_finite()) {
        return;
    }
    // Make the orientation positive (clockwise on screen) so that "inside"
    // is w ≥ 0 for every edge.
    let (p, v, swapped) = if area < 0.0 {
        ([p[0], p[2], p[1]], [v[0], v[2], v[1]], true)
    } else {
        (p, v, false)
    };
    let area = area.abs();
    let w = image.width().min(depth.width) as f32;
    let h = image.height().min(depth.height) as f32;
    let min_x = p.iter().map(|q| q[0]).fold(f32::INFINITY, f32::min);
    let max_x = p.iter().map(|q| q[0]).fold(f32::NEG_INFINITY, f32::max);
    let min_y = p.iter().map(|q| q[1]).fold(f32::INFINITY, f32::min);
    let max_y = p.iter().map(|q| q[1]).fold(f32::NEG_INFINITY, f32::max);
    let x0 = (min_x - 0.5).floor().max(0.0);
    let x1 = (max_x - 0.5).ceil().min(w - 1.0);
    let y0 = (min_y - 0.5).floor().max(0.0);
    let y1 = (max_y - 0.5).ceil().min(h - 1.0);
    if x0 > x1 || y0 > y1 {
        return;
    }
    // Top-left rule for a clockwise-on-screen (y down) triangle: an edge
    // a → b is "top" if horizontal going right, "left" if going up.
    let top_left = |a: [f32; 2], b: [f32; 2]| {
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        (dy == 0.0 && dx > 0.0) || dy < 0.0
    };
    // Edge i is opposite vertex i.
    let edges = [(p[1], p[2]), (p[2], p[0]), (p[0], p[1])];
    let bias = edges.map(|(a, b)| top_left(a, b));
    let dw = depth.width as usize;
    for y in y0 as usize..=y1 as usize {
        let py = y as f32 + 0.5;
        for x in x0 as usize..=x1 as usize {
            let q = [x as f32 + 0.5, py];
            let e = edges.map(|(a, b)| edge(a, b, q));
            let inside = (0..3).all(|i| e[i] > 0.0 || (e[i] == 0.0 && bias[i]));
            if !inside {
                continue;
            }
            let b = e.map(|ei| ei / area);
            let z = b[0] * v[0][2] + b[1] * v[1][2] + b[2] * v[2][2];
            let slot = &mut depth.depth[y * dw + x];
            if z < *slot {
                *slot = z;
                let weights = if swapped { [b[0], b[2], b[1]] } else { b };
                image.set(x as i64, y as i64, shade(weights));
            }
        }
    }
}

/// Distance from `p` to the segment `a b`.
fn segment_distance(a: [f32; 2], b: [f32; 2], p: [f32; 2]) -> f32 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len2 = dx * dx + dy * dy;
    let t = if len2 > 0.0 {
        (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let (ex, ey) = (a[0] + t * dx - p[0], a[1] + t * dy - p[1]);
    (ex * ex + ey * ey).sqrt()
}

/// Draws the segment `a b` with round caps, `width` pixels wide, blended
/// over the image with anti-aliased edges (coverage falls from 1 to 0 over
/// one pixel at distance `width / 2` from the segment). Non-finite input
/// draws nothing.
pub fn draw_line(image: &mut Image, a: [f32; 2], b: [f32; 2], width: f32, color: Rgba) {
    if !(a.iter().chain(&b).all(|c| c.is_finite()) && width.is_finite() && width > 0.0) {
        return;
    }
    let r = width / 2.0;
    let pad = r + 1.0;
    let x0 = (a[0].min(b[0]) - pad).floor().max(0.0) as i64;
    let x1 = (a[0].max(b[0]) + pad).ceil().min(image.width() as f32) as i64;
    let y0 = (a[1].min(b[1]) - pad).floor().max(0.0) as i64;
    let y1 = (a[1].max(b[1]) + pad).ceil().min(image.height() as f32) as i64;
    for y in y0..y1 {
        for x in x0..x1 {
            let d = segment_distance(a, b, [x as f32 + 0.5, y as f32 + 0.5]);
            let coverage = (r + 0.5 - d).clamp(0.0, 1.0);
            if coverage > 0.0 {
                image.blend(x, y, color, coverage);
            }
        }
    }
}

/// Draws a polyline (consecutive points joined by [`draw_line`] segments).
pub fn draw_polyline(image: &mut Image, points: &[[f32; 2]], width: f32, color: Rgba) {
    for pair in points.windows(2) {
        draw_line(image, pair[0], pair[1], width, color);
    }
}

/// Fills the disc of `radius` pixels about `center`, anti-aliased, blended.
pub fn fill_disc(image: &mut Image, center: [f32; 2], radius: f32, color: Rgba) {
    draw_line(image, center, center, 2.0 * radius, color);
}
