//! Text from an embedded open font, rasterized in pure Rust.
//!
//! Glyphs are outlined and rasterized with anti-aliasing by `ab_glyph`
//! (pure Rust; no fontconfig or freetype, which a fresh machine lacks). The
//! font is **Hack Regular** (a monospaced face derived from Bitstream Vera
//! and DejaVu Sans Mono; licensed under the MIT licence together with the
//! Bitstream Vera licence, both permitting embedding and redistribution),
//! taken from the `epaint_default_fonts` crate (the egui project's bundled
//! fonts), so no font file is committed here.

use ab_glyph::{Font as _, FontRef, PxScale, ScaleFont as _, point};

use crate::error::RenderError;
use crate::image::{Image, Rgba};

/// Horizontal alignment of a line of text about its anchor point.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Align {
    /// The anchor is the left end.
    #[default]
    Left,
    /// The anchor is the middle.
    Center,
    /// The anchor is the right end.
    Right,
}

/// The embedded font.
#[derive(Debug, Clone)]
pub struct Font {
    font: FontRef<'static>,
}

impl Font {
    /// The embedded font (Hack Regular).
    ///
    /// # Errors
    /// [`RenderError::Font`] if the embedded bytes do not parse (does not
    /// happen with the pinned font crate).
    pub fn embedded() -> Result<Font, RenderError> {
        let font = FontRef::try_from_slice(epaint_default_fonts::HACK_REGULAR)
            .map_err(|e| RenderError::Font(e.to_string()))?;
        Ok(Font { font })
    }

    /// `(width, height)` in pixels of one line of `text` at `size` pixels
    /// (the font's ascent-to-descent height; a size of 14 gives a line about
    /// 16 pixels tall).
    pub fn measure(&self, text: &str, size: f32) -> (f32, f32) {
        let scaled = self.font.as_scaled(PxScale::from(size));
        let mut x = 0.0;
        let mut prev = None;
        for c in text.chars() {
            let id = scaled.glyph_id(c);
            if let Some(p) = prev {
                x += scaled.kern(p, id);
            }
            x += scaled.h_advance(id);
            prev = Some(id);
        }
        (x, scaled.ascent() - scaled.descent())
    }

    /// Draws one line of `text` at `size` pixels, blended over `image`:
    /// `(x, y)` is the anchor, `y` the **top** of the line box (the ascent
    /// line) and `x` its left end, middle or right end by `align`. Control
    /// characters are drawn as the font's missing-glyph box.
    #[allow(clippy::too_many_arguments)] // text, anchor (x, y), size, colour, alignment: all needed
    pub fn draw(
        &self,
        image: &mut Image,
        text: &str,
        x: f32,
        y: f32,
        size: f32,
        color: Rgba,
        align: Align,
    ) {
        if !(size.is_finite() && size > 0.0 && x.is_finite() && y.is_finite()) {
            return;
        }
        let scaled = self.font.as_scaled(PxScale::from(size));
        let (w, _) = self.measure(text, size);
        let mut cx = match align {
            Align::Left => x,
            Align::Center => x - 0.5 * w,
            Align::Right => x - w,
        };
        let baseline = y + scaled.ascent();
        let mut prev = None;
        for c in text.chars() {
            let id = scaled.glyph_id(c);
            if let Some(p) = prev {
                cx += scaled.kern(p, id);
            }
            let glyph = id.with_scale_and_position(size, point(cx, baseline));
            cx += scaled.h_advance(id);
            prev = Some(id);
            if let Some(outline) = scaled.outline_glyph(glyph) {
                let b = outline.px_bounds();
                let (ox, oy) = (b.min.x as i64, b.min.y as i64);
                outline.draw(|gx, gy, cov| {
                    image.blend(ox + i64::from(gx), oy + i64::from(gy), color, cov);
                });
            }
        }
    }

    /// Draws one line of `text` turned a quarter turn counter-clockwise
    /// (reading upwards, as a y-axis label), centred on `(cx, cy)`.
    pub fn draw_vertical(
        &self,
        image: &mut Image,
        text: &str,
        cx: f32,
        cy: f32,
        size: f32,
        color: Rgba,
    ) {
        let (w, h) = self.measure(text, size);
        let (tw, th) = (w.ceil().max(1.0) as u32 + 2, h.ceil().max(1.0) as u32 + 2);
        let Ok(mut tmp) = Image::new(tw, th, Rgba::TRANSPARENT) else {
            return;
        };
        self.draw(&mut tmp, text, 1.0, 1.0, size, color, Align::Left);
        let rotated = tmp.rotate_ccw();
        let x = (cx - 0.5 * rotated.width() as f32).round() as i64;
        let y = (cy - 0.5 * rotated.height() as f32).round() as i64;
        image.blit(&rotated, x, y);
    }
}
