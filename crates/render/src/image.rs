//! RGBA framebuffers and PNG files.
//!
//! PNG encoding and decoding go through the `png` crate (image-rs): it does
//! the filtering, DEFLATE compression and CRCs that a by-hand encoder would
//! get subtly wrong or slow, is pure Rust and has no system dependencies.

use std::path::Path;

use crate::error::RenderError;

/// Largest width or height of an [`Image`], in pixels.
pub const MAX_SIDE: u32 = 16384;

/// An sRGB-encoded colour with straight alpha, 8 bits per channel:
/// `[r, g, b, a]`, `a = 255` opaque.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct Rgba(pub [u8; 4]);

impl Rgba {
    /// Opaque white.
    pub const WHITE: Rgba = Rgba([255, 255, 255, 255]);
    /// Opaque black.
    pub const BLACK: Rgba = Rgba([0, 0, 0, 255]);
    /// Fully transparent black.
    pub const TRANSPARENT: Rgba = Rgba([0, 0, 0, 0]);

    /// An opaque colour from 8-bit sRGB channels.
    pub const fn rgb(r: u8, g: u8, b: u8) -> Rgba {
        Rgba([r, g, b, 255])
    }

    /// An opaque colour from sRGB channels in `[0, 1]` (as returned by
    /// [`cqhb_mesh::colormap`]): clamped, rounded to the nearest 8-bit value;
    /// NaN becomes 0.
    pub fn from_f32(c: [f32; 3]) -> Rgba {
        let q = |v: f32| {
            if v.is_nan() {
                0
            } else {
                (v.clamp(0.0, 1.0) * 255.0).round() as u8
            }
        };
        Rgba([q(c[0]), q(c[1]), q(c[2]), 255])
    }

    /// The sRGB channels in `[0, 1]`, without alpha.
    pub fn to_f32(self) -> [f32; 3] {
        [0, 1, 2].map(|i| f32::from(self.0[i]) / 255.0)
    }
}

/// An RGBA8 framebuffer, row-major from the top-left pixel (see the crate
/// documentation for the coordinate convention), sRGB-encoded, straight
/// alpha.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Image {
    width: u32,
    height: u32,
    data: Vec<u8>,
}

impl Image {
    /// An image filled with `fill`.
    ///
    /// # Errors
    /// [`RenderError::InvalidSize`] if a side is 0 or above [`MAX_SIDE`].
    pub fn new(width: u32, height: u32, fill: Rgba) -> Result<Image, RenderError> {
        check_size(width, height)?;
        let n = width as usize * height as usize;
        let mut data = Vec::with_capacity(4 * n);
        for _ in 0..n {
            data.extend_from_slice(&fill.0);
        }
        Ok(Image {
            width,
            height,
            data,
        })
    }

    /// An image from raw RGBA8 bytes, row-major from the top-left pixel.
    ///
    /// # Errors
    /// [`RenderError::InvalidSize`], or [`RenderError::LengthMismatch`] if
    /// `data.len() != 4 · width · height`.
    pub fn from_raw(width: u32, height: u32, data: Vec<u8>) -> Result<Image, RenderError> {
        check_size(width, height)?;
        let expected = 4 * width as usize * height as usize;
        if data.len() != expected {
            return Err(RenderError::LengthMismatch {
                what: "RGBA bytes",
                expected,
                got: data.len(),
            });
        }
        Ok(Image {
            width,
            height,
            data,
        })
    }

    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The RGBA8 bytes, row-major from the top-left pixel.
    pub fn as_raw(&self) -> &[u8] {
        &self.data
    }

    fn index(&self, x: i64, y: i64) -> Option<usize> {
        if x < 0 || y < 0 || x >= i64::from(self.width) || y >= i64::from(self.height) {
            None
        } else {
            Some(4 * (y as usize * self.width as usize + x as usize))
        }
    }

    /// The pixel at `(x, y)`, `None` outside the image.
    pub fn get(&self, x: i64, y: i64) -> Option<Rgba> {
        let i = self.index(x, y)?;
        let mut c = [0; 4];
        c.copy_from_slice(&self.data[i..i + 4]);
        Some(Rgba(c))
    }

    /// Sets the pixel at `(x, y)`; does nothing outside the image.
    pub fn set(&mut self, x: i64, y: i64, color: Rgba) {
        if let Some(i) = self.index(x, y) {
            self.data[i..i + 4].copy_from_slice(&color.0);
        }
    }

    /// Draws `color` over the pixel at `(x, y)` with opacity
    /// `coverage · alpha` ("over" compositing in sRGB values, coverage
    /// clamped to `[0, 1]`); does nothing outside the image.
    pub fn blend(&mut self, x: i64, y: i64, color: Rgba, coverage: f32) {
        let Some(i) = self.index(x, y) else {
            return;
        };
        let a = coverage.clamp(0.0, 1.0) * f32::from(color.0[3]) / 255.0;
        if a <= 0.0 {
            return;
        }
        let da = f32::from(self.data[i + 3]) / 255.0;
        let oa = a + da * (1.0 - a);
        for c in 0..3 {
            let s = f32::from(color.0[c]);
            let d = f32::from(self.data[i + c]);
            let o = if oa > 0.0 {
                (s * a + d * da * (1.0 - a)) / oa
            } else {
                0.0
            };
            self.data[i + c] = o.round().clamp(0.0, 255.0) as u8;
        }
        self.data[i + 3] = (oa * 255.0).round().clamp(0.0, 255.0) as u8;
    }

    /// Fills the rectangle `[x, x + w) × [y, y + h)` (clipped) with `color`
    /// (no blending).
    pub fn fill_rect(&mut self, x: i64, y: i64, w: i64, h: i64, color: Rgba) {
        let x0 = x.max(0);
        let y0 = y.max(0);
        let x1 = (x + w).min(i64::from(self.width));
        let y1 = (y + h).min(i64::from(self.height));
        for yy in y0..y1 {
            for xx in x0..x1 {
                self.set(xx, yy, color);
            }
        }
    }

    /// Draws the outline of the rectangle `[x, x + w) × [y, y + h)`, one pixel
    /// wide.
    pub fn stroke_rect(&mut self, x: i64, y: i64, w: i64, h: i64, color: Rgba) {
        self.fill_rect(x, y, w, 1, color);
        self.fill_rect(x, y + h - 1, w, 1, color);
        self.fill_rect(x, y, 1, h, color);
        self.fill_rect(x + w - 1, y, 1, h, color);
    }

    /// Draws `other` with its top-left corner at `(x, y)` (clipped), alpha
    /// compositing it over this image.
    pub fn blit(&mut self, other: &Image, x: i64, y: i64) {
        for sy in 0..i64::from(other.height) {
            for sx in 0..i64::from(other.width) {
                if let Some(c) = other.get(sx, sy) {
                    if c.0[3] == 255 {
                        self.set(x + sx, y + sy, c);
                    } else {
                        self.blend(x + sx, y + sy, c, 1.0);
                    }
                }
            }
        }
    }

    /// This image turned a quarter turn counter-clockwise (for vertical
    /// text): the result is `height × width`.
    pub fn rotate_ccw(&self) -> Image {
        let (w, h) = (self.width, self.height);
        let mut data = vec![0u8; self.data.len()];
        // Destination (dx, dy) with dx in 0..h, dy in 0..w comes from
        // source (x = w - 1 - dy, y = dx).
        for dy in 0..w as usize {
            for dx in 0..h as usize {
                let sx = w as usize - 1 - dy;
                let sy = dx;
                let s = 4 * (sy * w as usize + sx);
                let d = 4 * (dy * h as usize + dx);
                data[d..d + 4].copy_from_slice(&self.data[s..s + 4]);
            }
        }
        Image {
            width: h,
            height: w,
            data,
        }
    }

    /// The PNG encoding (8-bit RGBA, non-interlaced) of this image.
    ///
    /// # Errors
    /// [`RenderError::PngEncode`] (should not happen for a valid image).
    pub fn encode_png(&self) -> Result<Vec<u8>, RenderError> {
        let mut out = Vec::new();
        {
            let mut encoder = png::Encoder::new(&mut out, self.width, self.height);
            encoder.set_color(png::ColorType::Rgba);
            encoder.set_depth(png::BitDepth::Eight);
            encoder.set_compression(png::Compression::Fast);
            encoder.set_source_srgb(png::SrgbRenderingIntent::Perceptual);
            let mut writer = encoder.write_header()?;
            writer.write_image_data(&self.data)?;
            writer.finish()?;
        }
        Ok(out)
    }

    /// Writes the PNG encoding to `path` atomically (a temporary file in the
    /// same folder renamed over `path`, through
    /// [`cqhb_mesh::io::write_atomic`]).
    ///
    /// # Errors
    /// [`RenderError::Io`] naming the file, or [`RenderError::PngEncode`].
    pub fn save_png(&self, path: impl AsRef<Path>) -> Result<(), RenderError> {
        let bytes = self.encode_png()?;
        cqhb_mesh::io::write_atomic(path.as_ref(), &bytes)?;
        Ok(())
    }

    /// Decodes a PNG: any bit depth and colour type is converted to 8-bit
    /// RGBA (grey replicated, missing alpha opaque, 16-bit stripped to 8).
    /// Only the first frame of an animated PNG is read.
    ///
    /// # Errors
    /// [`RenderError::PngDecode`] for a malformed file.
    pub fn decode_png(bytes: &[u8]) -> Result<Image, RenderError> {
        let err = |e: png::DecodingError| RenderError::PngDecode(e.to_string());
        let mut decoder = png::Decoder::new(std::io::Cursor::new(bytes));
        decoder.set_transformations(png::Transformations::normalize_to_color8());
        let mut reader = decoder.read_info().map_err(err)?;
        let size = reader
            .output_buffer_size()
            .ok_or_else(|| RenderError::PngDecode("image too large".into()))?;
        let mut buf = vec![0; size];
        let info = reader.next_frame(&mut buf).map_err(err)?;
        buf.truncate(info.buffer_size());
        let (w, h) = (info.width, info.height);
        let n = w as usize * h as usize;
        let data = match info.color_type {
            png::ColorType::Rgba => buf,
            png::ColorType::Rgb => buf
                .chunks_exact(3)
                .flat_map(|c| [c[0], c[1], c[2], 255])
                .collect(),
            png::ColorType::Grayscale => buf.iter().flat_map(|&g| [g, g, g, 255]).collect(),
            png::ColorType::GrayscaleAlpha => buf
                .chunks_exact(2)
                .flat_map(|c| [c[0], c[0], c[0], c[1]])
                .collect(),
            png::ColorType::Indexed => {
                return Err(RenderError::PngDecode("unexpanded palette".into()));
            }
        };
        if data.len() != 4 * n {
            return Err(RenderError::PngDecode(format!(
                "{} bytes for {w}×{h} pixels",
                data.len()
            )));
        }
        Image::from_raw(w, h, data)
    }
}

fn check_size(width: u32, height: u32) -> Result<(), RenderError> {
    if width == 0 || height == 0 || width > MAX_SIDE || height > MAX_SIDE {
        Err(RenderError::InvalidSize { width, height })
    } else {
        Ok(())
    }
}
