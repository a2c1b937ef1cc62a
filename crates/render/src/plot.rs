//! Line plots: several curves with labelled axes, ticks and a legend (for
//! example cumulative geodesic-error curves, `x ∈ [0, 0.25]`, `y ∈ [0, 1]`).
//!
//! Data coordinates map to the plot area with `x` increasing to the right
//! and `y` increasing **upwards** (unlike image coordinates); see
//! [`PlotFrame::to_pixel`].

use crate::error::RenderError;
use crate::image::{Image, Rgba};
use crate::raster::draw_polyline;
use crate::text::{Align, Font};

/// One curve.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend entry (empty: not listed).
    pub label: String,
    /// Points `[x, y]` joined in order; non-finite points break the curve.
    pub points: Vec<[f64; 2]>,
    /// Colour; `None` takes the next colour of [`PALETTE`].
    pub color: Option<Rgba>,
}

impl Series {
    /// A curve with a label and the palette's colour.
    pub fn new(label: impl Into<String>, points: Vec<[f64; 2]>) -> Series {
        Series {
            label: label.into(),
            points,
            color: None,
        }
    }
}

/// Default curve colours (matplotlib's "tab10" first eight).
pub const PALETTE: [Rgba; 8] = [
    Rgba::rgb(31, 119, 180),
    Rgba::rgb(255, 127, 14),
    Rgba::rgb(44, 160, 44),
    Rgba::rgb(214, 39, 40),
    Rgba::rgb(148, 103, 189),
    Rgba::rgb(140, 86, 75),
    Rgba::rgb(227, 119, 194),
    Rgba::rgb(127, 127, 127),
];

/// Where the legend goes, inside the plot area.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Legend {
    /// No legend.
    None,
    /// Upper-left corner.
    UpperLeft,
    /// Lower-right corner (out of the way of rising cumulative curves).
    #[default]
    LowerRight,
}

/// Options of [`render_plot`].
#[derive(Debug, Clone, PartialEq)]
pub struct PlotParams {
    /// Image width in pixels. Default 640.
    pub width: u32,
    /// Image height in pixels. Default 480.
    pub height: u32,
    /// Title above the plot. Default none.
    pub title: Option<String>,
    /// Label under the x axis. Default empty.
    pub x_label: String,
    /// Label left of the y axis (drawn vertically). Default empty.
    pub y_label: String,
    /// Shown x range; `None` (default) is the data's extent.
    pub x_range: Option<(f64, f64)>,
    /// Shown y range; `None` (default) is the data's extent.
    pub y_range: Option<(f64, f64)>,
    /// About how many ticks per axis (at "nice" values 1, 2, 5 × 10ᵏ).
    /// Default 6.
    pub ticks: usize,
    /// Curve width in pixels. Default 2.
    pub line_width: f32,
    /// Font size in pixels. Default 14.
    pub font_size: f32,
    /// Light grid lines at the ticks. Default true.
    pub grid: bool,
    /// Legend placement. Default [`Legend::LowerRight`].
    pub legend: Legend,
    /// Background colour. Default white.
    pub background: Rgba,
}

impl Default for PlotParams {
    fn default() -> Self {
        PlotParams {
            width: 640,
            height: 480,
            title: None,
            x_label: String::new(),
            y_label: String::new(),
            x_range: None,
            y_range: None,
            ticks: 6,
            line_width: 2.0,
            font_size: 14.0,
            grid: true,
            legend: Legend::LowerRight,
            background: Rgba::WHITE,
        }
    }
}

/// The plot area and the data ranges it shows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlotFrame {
    /// Left edge of the plot area (pixels).
    pub left: f32,
    /// Top edge.
    pub top: f32,
    /// Right edge.
    pub right: f32,
    /// Bottom edge.
    pub bottom: f32,
    /// Data x at the left and right edges.
    pub x_range: (f64, f64),
    /// Data y at the bottom and top edges.
    pub y_range: (f64, f64),
}

impl PlotFrame {
    /// Image coordinates of the data point `(x, y)`.
    pub fn to_pixel(&self, x: f64, y: f64) -> [f32; 2] {
        let tx = (x - self.x_range.0) / (self.x_range.1 - self.x_range.0);
        let ty = (y - self.y_range.0) / (self.y_range.1 - self.y_range.0);
        [
            self.left + (tx as f32) * (self.right - self.left),
            self.bottom - (ty as f32) * (self.bottom - self.top),
        ]
    }
}

fn data_range(series: &[Series], axis: usize) -> Option<(f64, f64)> {
    let mut r: Option<(f64, f64)> = None;
    for v in series.iter().flat_map(|s| s.points.iter()).map(|p| p[axis]) {
        if v.is_finite() {
            r = Some(match r {
                None => (v, v),
                Some((a, b)) => (a.min(v), b.max(v)),
            });
        }
    }
    r.map(|(a, b)| if a == b { (a - 0.5, b + 0.5) } else { (a, b) })
}

/// The frame [`render_plot`] uses for `series` under `params`.
///
/// # Errors
/// [`RenderError::Empty`] if no point is finite and a range is not given,
/// [`RenderError::InvalidParameter`] for a non-finite or empty range.
pub fn plot_frame(series: &[Series], params: &PlotParams) -> Result<PlotFrame, RenderError> {
    let range = |given: Option<(f64, f64)>, axis| -> Result<(f64, f64), RenderError> {
        let r = match given {
            Some(r) => r,
            None => data_range(series, axis)
                .ok_or(RenderError::Empty("a plot without finite points"))?,
        };
        if !(r.0.is_finite() && r.1.is_finite() && r.0 != r.1) {
            return Err(RenderError::InvalidParameter(format!("plot range {r:?}")));
        }
        Ok(r)
    };
    let x_range = range(params.x_range, 0)?;
    let y_range = range(params.y_range, 1)?;
    let fs = params.font_size;
    let top = if params.title.is_some() { fs * 2.4 } else { fs };
    Ok(PlotFrame {
        left: fs * 5.0,
        top,
        right: params.width as f32 - fs * 1.5,
        bottom: params.height as f32 - fs * 3.6,
        x_range,
        y_range,
    })
}

/// "Nice" tick values (multiples of 1, 2 or 5 × 10ᵏ) inside `[lo, hi]`.
pub fn nice_ticks(lo: f64, hi: f64, target: usize) -> Vec<f64> {
    let (a, b) = if lo <= hi { (lo, hi) } else { (hi, lo) };
    let span = b - a;
    if !(span.is_finite() && span > 0.0) {
        return vec![a];
    }
    let raw = span / target.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * mag)
        .find(|s| span / s <= target.max(1) as f64 + 0.5)
        .unwrap_or(10.0 * mag);
    let first = (a / step - 1e-9).ceil() as i64;
    let last = (b / step + 1e-9).floor() as i64;
    (first..=last).map(|k| k as f64 * step).collect()
}

fn tick_label(v: f64, step: f64) -> String {
    let decimals = if step > 0.0 {
        (-(step.log10().floor())).max(0.0) as usize
    } else {
        0
    };
    let s = format!("{v:.decimals$}");
    if s.starts_with('-') && s.trim_start_matches(['-', '0', '.']).is_empty() {
        s[1..].to_string()
    } else {
        s
    }
}

/// Renders the curves: a frame with ticks and tick labels, optional grid,
/// axis labels, title and legend; curves clipped to the plot area.
///
/// # Errors
/// See [`plot_frame`]; [`RenderError::InvalidSize`], [`RenderError::Font`].
pub fn render_plot(series: &[Series], params: &PlotParams) -> Result<Image, RenderError> {
    let frame = plot_frame(series, params)?;
    let mut plot = Image::new(params.width, params.height, params.background)?;
    let font = Font::embedded()?;
    let fs = params.font_size;
    let axis = Rgba::rgb(40, 40, 40);
    let grid = Rgba::rgb(225, 225, 225);
    let (l, t, r, b) = (frame.left, frame.top, frame.right, frame.bottom);
    let (_, th) = font.measure("0", fs);

    let xt = nice_ticks(frame.x_range.0, frame.x_range.1, params.ticks);
    let yt = nice_ticks(frame.y_range.0, frame.y_range.1, params.ticks);
    let step = |v: &[f64]| if v.len() > 1 { v[1] - v[0] } else { 1.0 };
    let (xs, ys) = (step(&xt), step(&yt));
    for &x in &xt {
        let px = frame.to_pixel(x, frame.y_range.0)[0].round() as i64;
        if params.grid {
            plot.fill_rect(px, t as i64, 1, (b - t) as i64, grid);
        }
        plot.fill_rect(px, b as i64, 1, 5, axis);
        font.draw(
            &mut plot,
            &tick_label(x, xs),
            px as f32,
            b + 6.0,
            fs,
            axis,
            Align::Center,
        );
    }
    for &y in &yt {
        let py = frame.to_pixel(frame.x_range.0, y)[1].round() as i64;
        if params.grid {
            plot.fill_rect(l as i64, py, (r - l) as i64, 1, grid);
        }
        plot.fill_rect(l as i64 - 5, py, 5, 1, axis);
        font.draw(
            &mut plot,
            &tick_label(y, ys),
            l - 8.0,
            py as f32 - 0.5 * th,
            fs,
            axis,
            Align::Right,
        );
    }

    // Curves, drawn on a transparent layer clipped to the plot area.
    let (cw, ch) = ((r - l).max(1.0) as u32, (b - t).max(1.0) as u32);
    let mut layer = Image::new(cw, ch, Rgba::TRANSPARENT)?;
    let mut palette = PALETTE.iter().cycle();
    let mut colors = Vec::with_capacity(series.len());
    for s in series {
        let color = s
            .color
            .unwrap_or_else(|| *palette.next().unwrap_or(&PALETTE[0]));
        colors.push(color);
        let mut run: Vec<[f32; 2]> = Vec::new();
        for p in &s.points {
            if p[0].is_finite() && p[1].is_finite() {
                let q = frame.to_pixel(p[0], p[1]);
                run.push([q[0] - l.round(), q[1] - t.round()]);
            } else {
                draw_run(&mut layer, &run, params.line_width, color);
                run.clear();
            }
        }
        draw_run(&mut layer, &run, params.line_width, color);
    }
    plot.blit(&layer, l.round() as i64, t.round() as i64);
    plot.stroke_rect(
        l.round() as i64,
        t.round() as i64,
        (r - l).round() as i64 + 1,
        (b - t).round() as i64 + 1,
        axis,
    );

    if let Some(title) = &params.title {
        font.draw(
            &mut plot,
            title,
            0.5 * (l + r),
            0.6 * fs,
            fs * 1.15,
            Rgba::BLACK,
            Align::Center,
        );
    }
    if !params.x_label.is_empty() {
        font.draw(
            &mut plot,
            &params.x_label,
            0.5 * (l + r),
            b + 8.0 + th,
            fs,
            Rgba::BLACK,
            Align::Center,
        );
    }
    if !params.y_label.is_empty() {
        font.draw_vertical(
            &mut plot,
            &params.y_label,
            0.8 * fs,
            0.5 * (t + b),
            fs,
            Rgba::BLACK,
        );
    }

    let entries: Vec<(&str, Rgba)> = series
        .iter()
        .zip(&colors)
        .filter(|(s, _)| !s.label.is_empty())
        .map(|(s, &c)| (s.label.as_str(), c))
        .collect();
    if params.legend != Legend::None && !entries.is_empty() {
        let line_h = th * 1.3;
        let swatch = 2.0 * fs;
        let text_w = entries
            .iter()
            .map(|(s, _)| font.measure(s, fs).0)
            .fold(0.0, f32::max);
        let (bw, bh) = (
            swatch + text_w + 0.9 * fs + 6.0,
            line_h * entries.len() as f32 + 8.0,
        );
        let (bx, by) = match params.legend {
            Legend::UpperLeft => (l + 10.0, t + 10.0),
            _ => (r - 10.0 - bw, b - 10.0 - bh),
        };
        plot.fill_rect(bx as i64, by as i64, bw as i64, bh as i64, Rgba::WHITE);
        plot.stroke_rect(
            bx as i64,
            by as i64,
            bw as i64,
            bh as i64,
            Rgba::rgb(160, 160, 160),
        );
        for (k, (label, color)) in entries.iter().enumerate() {
            let y = by + 4.0 + k as f32 * line_h;
            let my = y + 0.5 * th;
            crate::raster::draw_line(
                &mut plot,
                [bx + 6.0, my],
                [bx + 4.0 + swatch, my],
                params.line_width,
                *color,
            );
            font.draw(
                &mut plot,
                label,
                bx + swatch + 0.5 * fs + 4.0,
                y,
                fs,
                Rgba::BLACK,
                Align::Left,
            );
        }
    }
    Ok(plot)
}

fn draw_run(layer: &mut Image, run: &[[f32; 2]], width: f32, color: Rgba) {
    if run.len() == 1 {
        crate::raster::fill_disc(layer, run[0], 0.5 * width, color);
    } else {
        draw_polyline(layer, run, width, color);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nice_ticks_and_labels() {
        let t = nice_ticks(0.0, 0.25, 6);
        assert_eq!(t.len(), 6);
        assert!((t[1] - 0.05).abs() < 1e-12 && (t[5] - 0.25).abs() < 1e-12);
        assert_eq!(nice_ticks(0.0, 1.0, 6).len(), 6); // 0, 0.2, …, 1
        assert_eq!(tick_label(0.05, 0.05), "0.05");
        assert_eq!(tick_label(-0.0, 0.2), "0.0");
        assert_eq!(nice_ticks(1.0, 1.0, 5), vec![1.0]);
    }
}
