//! Grids of equally sized, titled panels composed into one image.

use crate::error::RenderError;
use crate::image::{Image, Rgba};
use crate::text::{Align, Font};

/// One panel: an image and the title drawn above it.
#[derive(Debug, Clone)]
pub struct Panel {
    /// The panel's picture; centred in its cell, clipped if larger than
    /// [`Grid::panel_width`] × [`Grid::panel_height`].
    pub image: Image,
    /// Title centred above the picture (may be empty).
    pub title: String,
}

impl Panel {
    /// A panel with a title.
    pub fn new(image: Image, title: impl Into<String>) -> Panel {
        Panel {
            image,
            title: title.into(),
        }
    }
}

/// A grid layout: panels filled row by row, `cols` per row, each cell a
/// title strip of `title_height` pixels above a `panel_width × panel_height`
/// picture, cells separated (and surrounded) by `gap` pixels.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    /// Panels per row. [`Grid::new`] takes it; must be at least 1.
    pub cols: usize,
    /// Width of each panel's picture in pixels.
    pub panel_width: u32,
    /// Height of each panel's picture in pixels.
    pub panel_height: u32,
    /// Height of the title strip above each picture. Default 28 (0: no titles).
    pub title_height: u32,
    /// Space between and around the cells. Default 8.
    pub gap: u32,
    /// Title font size in pixels. Default 18.
    pub font_size: f32,
    /// Background colour. Default white.
    pub background: Rgba,
    /// Title colour. Default black.
    pub title_color: Rgba,
}

impl Grid {
    /// A grid of `cols` columns of `panel_width × panel_height` pictures,
    /// with the documented defaults for the rest.
    pub fn new(cols: usize, panel_width: u32, panel_height: u32) -> Grid {
        Grid {
            cols,
            panel_width,
            panel_height,
            title_height: 28,
            gap: 8,
            font_size: 18.0,
            background: Rgba::WHITE,
            title_color: Rgba::BLACK,
        }
    }

    /// Number of rows needed for `n` panels.
    pub fn rows(&self, n: usize) -> usize {
        n.div_ceil(self.cols.max(1))
    }

    /// `(width, height)` of the composed image for `n` panels.
    pub fn size(&self, n: usize) -> (u64, u64) {
        let cols = self.cols.max(1).min(n.max(1)) as u64;
        let rows = self.rows(n) as u64;
        let g = u64::from(self.gap);
        (
            cols * u64::from(self.panel_width) + (cols + 1) * g,
            rows * u64::from(self.title_height + self.panel_height) + (rows + 1) * g,
        )
    }

    /// Top-left corner of panel `i`'s picture in the composed image.
    pub fn panel_origin(&self, i: usize) -> (u32, u32) {
        let cols = self.cols.max(1);
        let (r, c) = ((i / cols) as u32, (i % cols) as u32);
        (
            self.gap + c * (self.panel_width + self.gap),
            self.gap + r * (self.title_height + self.panel_height + self.gap) + self.title_height,
        )
    }

    /// Composes `panels` into one image.
    ///
    /// # Errors
    /// [`RenderError::Empty`] without panels, [`RenderError::InvalidParameter`]
    /// for `cols == 0`, [`RenderError::InvalidSize`] if the result is too
    /// large, [`RenderError::Font`].
    pub fn compose(&self, panels: &[Panel]) -> Result<Image, RenderError> {
        if panels.is_empty() {
            return Err(RenderError::Empty("a grid without panels"));
        }
        if self.cols == 0 {
            return Err(RenderError::InvalidParameter(
                "a grid with 0 columns".into(),
            ));
        }
        let (w, h) = self.size(panels.len());
        let clamp = |v: u64| u32::try_from(v).unwrap_or(u32::MAX);
        let mut out = Image::new(clamp(w), clamp(h), self.background)?;
        let font = Font::embedded()?;
        for (i, p) in panels.iter().enumerate() {
            let (x, y) = self.panel_origin(i);
            let dx = (i64::from(self.panel_width) - i64::from(p.image.width())) / 2;
            let dy = (i64::from(self.panel_height) - i64::from(p.image.height())) / 2;
            // Clip to the cell by copying only the part that fits.
            for sy in 0..i64::from(p.image.height()) {
                let ty = dy + sy;
                if ty < 0 || ty >= i64::from(self.panel_height) {
                    continue;
                }
                for sx in 0..i64::from(p.image.width()) {
                    let tx = dx + sx;
                    if tx < 0 || tx >= i64::from(self.panel_width) {
                        continue;
                    }
                    if let Some(c) = p.image.get(sx, sy) {
                        out.blend(i64::from(x) + tx, i64::from(y) + ty, c, 1.0);
                    }
                }
            }
            if self.title_height > 0 && !p.title.is_empty() {
                let (_, th) = font.measure(&p.title, self.font_size);
                let ty = y as f32 - 0.5 * (self.title_height as f32 + th);
                let tx = x as f32 + 0.5 * self.panel_width as f32;
                font.draw(
                    &mut out,
                    &p.title,
                    tx,
                    ty,
                    self.font_size,
                    self.title_color,
                    Align::Center,
                );
            }
        }
        Ok(out)
    }
}
