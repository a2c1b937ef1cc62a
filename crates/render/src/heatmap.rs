//! Matrix heat maps with a colour bar (a functional map `C`, `Φ̂ᵀWΦ̂`).
//!
//! Entry `(i, j)` of a `rows × cols` matrix is the cell in row `i` from the
//! top and column `j` from the left, as the matrix is printed. With the
//! default diverging map and symmetric range, positive entries are *hot*
//! (red), negative *cold* (blue), zeros light grey.

use cqhb_mesh::colormap::Colormap;

use crate::error::RenderError;
use crate::image::{Image, Rgba};
use crate::text::{Align, Font};

/// Options of [`render_heatmap`].
#[derive(Debug, Clone, PartialEq)]
pub struct HeatmapParams {
    /// Image width in pixels. Default 520.
    pub width: u32,
    /// Image height in pixels. Default 440.
    pub height: u32,
    /// Colour map. Default [`Colormap::Coolwarm`].
    pub colormap: Colormap,
    /// Values at the two ends of the map; `None` (default) uses
    /// [`Colormap::default_range`] (symmetric `±max|a|` for coolwarm). Must
    /// be finite.
    pub range: Option<(f64, f64)>,
    /// Draw a colour bar with its end (and zero) values on the right.
    /// Default true.
    pub colorbar: bool,
    /// Title above the matrix. Default none.
    pub title: Option<String>,
    /// Font size in pixels. Default 14.
    pub font_size: f32,
    /// Background colour. Default white.
    pub background: Rgba,
    /// Border margin in pixels. Default 10.
    pub margin: u32,
}

impl Default for HeatmapParams {
    fn default() -> Self {
        HeatmapParams {
            width: 520,
            height: 440,
            colormap: Colormap::Coolwarm,
            range: None,
            colorbar: true,
            title: None,
            font_size: 14.0,
            background: Rgba::WHITE,
            margin: 10,
        }
    }
}

/// Where [`render_heatmap`] puts the cells: cell `(i, j)` covers
/// `[x0 + j·cell, x0 + (j+1)·cell) × [y0 + i·cell, y0 + (i+1)·cell)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct HeatmapLayout {
    /// Left edge of the matrix.
    pub x0: u32,
    /// Top edge of the matrix.
    pub y0: u32,
    /// Side of a (square) cell in pixels, at least 1.
    pub cell: u32,
}

impl HeatmapLayout {
    /// The centre pixel of cell `(i, j)`.
    pub fn cell_center(&self, i: usize, j: usize) -> (u32, u32) {
        (
            self.x0 + j as u32 * self.cell + self.cell / 2,
            self.y0 + i as u32 * self.cell + self.cell / 2,
        )
    }
}

const COLORBAR_WIDTH: f32 = 18.0;

/// The cell layout of a `rows × cols` heat map under `params`.
pub fn heatmap_layout(rows: usize, cols: usize, params: &HeatmapParams) -> HeatmapLayout {
    let m = params.margin as f32;
    let title_h = if params.title.is_some() {
        params.font_size * 1.8
    } else {
        0.0
    };
    let bar_w = if params.colorbar {
        COLORBAR_WIDTH + params.font_size * 5.5
    } else {
        0.0
    };
    let avail_w = (params.width as f32 - 2.0 * m - bar_w).max(1.0);
    let avail_h = (params.height as f32 - 2.0 * m - title_h).max(1.0);
    let cell = (avail_w / cols.max(1) as f32)
        .min(avail_h / rows.max(1) as f32)
        .floor()
        .max(1.0) as u32;
    let mat_h = cell as f32 * rows as f32;
    let x0 = m as u32;
    let y0 = (m + title_h + 0.5 * (avail_h - mat_h).max(0.0)) as u32;
    HeatmapLayout { x0, y0, cell }
}

fn format_value(v: f64) -> String {
    if v == 0.0 {
        "0".to_string()
    } else if v.abs() >= 1e4 || v.abs() < 1e-2 {
        format!("{v:.2e}")
    } else {
        format!("{v:.3}")
    }
}

/// Renders the row-major `rows × cols` matrix `values` as a heat map: square
/// cells as large as fit, a colour bar on the right labelled with the range
/// ends (and 0 when inside), an optional title. NaN entries get the colour
/// map's NaN grey.
///
/// # Errors
/// [`RenderError::Empty`] for an empty matrix,
/// [`RenderError::LengthMismatch`] if `values.len() != rows · cols`,
/// [`RenderError::InvalidParameter`] for a non-finite range,
/// [`RenderError::InvalidSize`], [`RenderError::Font`].
pub fn render_heatmap(
    values: &[f64],
    rows: usize,
    cols: usize,
    params: &HeatmapParams,
) -> Result<Image, RenderError> {
    if rows == 0 || cols == 0 {
        return Err(RenderError::Empty("an empty matrix"));
    }
    if values.len() != rows.saturating_mul(cols) {
        return Err(RenderError::LengthMismatch {
            what: "matrix entries",
            expected: rows.saturating_mul(cols),
            got: values.len(),
        });
    }
    let (lo, hi) = params
        .range
        .unwrap_or_else(|| params.colormap.default_range(values));
    if !(lo.is_finite() && hi.is_finite()) {
        return Err(RenderError::InvalidParameter(format!(
            "colour range ({lo}, {hi}) is not finite"
        )));
    }
    let mut image = Image::new(params.width, params.height, params.background)?;
    let font = Font::embedded()?;
    let layout = heatmap_layout(rows, cols, params);
    let colors = cqhb_mesh::colormap::map_scalars(values, params.colormap, Some((lo, hi)));
    let c = i64::from(layout.cell);
    for i in 0..rows {
        for j in 0..cols {
            let x = i64::from(layout.x0) + j as i64 * c;
            let y = i64::from(layout.y0) + i as i64 * c;
            image.fill_rect(x, y, c, c, Rgba::from_f32(colors[i * cols + j]));
        }
    }
    let mat_w = c * cols as i64;
    let mat_h = c * rows as i64;
    let frame = Rgba::rgb(80, 80, 80);
    image.stroke_rect(
        i64::from(layout.x0) - 1,
        i64::from(layout.y0) - 1,
        mat_w + 2,
        mat_h + 2,
        frame,
    );
    if let Some(title) = &params.title {
        font.draw(
            &mut image,
            title,
            layout.x0 as f32 + 0.5 * mat_w as f32,
            params.margin as f32,
            params.font_size,
            Rgba::BLACK,
            Align::Center,
        );
    }
    if params.colorbar {
        let bx = i64::from(layout.x0) + mat_w + (params.font_size as i64).max(8);
        let by = i64::from(layout.y0);
        let bh = mat_h.max(2);
        let bw = COLORBAR_WIDTH as i64;
        for y in 0..bh {
            let t = 1.0 - y as f64 / (bh - 1) as f64;
            let col = Rgba::from_f32(params.colormap.eval(t));
            image.fill_rect(bx, by + y, bw, 1, col);
        }
        image.stroke_rect(bx - 1, by - 1, bw + 2, bh + 2, frame);
        let fs = params.font_size;
        let (_, th) = font.measure("0", fs);
        let mut label = |v: f64, y: f32| {
            image.fill_rect(bx + bw, y as i64, 4, 1, frame);
            let ty = (y - 0.5 * th).clamp(0.0, params.height as f32 - th);
            font.draw(
                &mut image,
                &format_value(v),
                (bx + bw + 6) as f32,
                ty,
                fs,
                Rgba::BLACK,
                Align::Left,
            );
        };
        label(hi, by as f32);
        label(lo, (by + bh - 1) as f32);
        if (lo < 0.0 && hi > 0.0) || (lo > 0.0 && hi < 0.0) {
            let t = (0.0 - lo) / (hi - lo);
            label(0.0, by as f32 + ((1.0 - t) * (bh - 1) as f64) as f32);
        }
    }
    Ok(image)
}
