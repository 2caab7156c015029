//! A small RGB canvas: capsules (thick lines with round ends), discs, ellipses and bitmap text.
//! The figure and the marks are drawn on a clear layer at a multiple of the output size, then
//! box-filtered down over the floor (drawn at the output size), so that edges are smooth; only
//! the part of the layer drawn on is filtered.

use crate::font::{descends, glyph, ADVANCE, DESCENT};
use crate::look::Rgb;

/// The colour of a layer's pixels that nothing was drawn on (never drawn itself).
pub const CLEAR: Rgb = [255, 0, 255];

pub struct Canvas {
    pub width: usize,
    pub height: usize,
    pub pixels: Vec<Rgb>,
    /// Per row, the columns drawn on since the last [`Canvas::clear_drawn`] (end excluded; empty
    /// when `start >= end`): the labels, the path and the figure cover a fraction of each row.
    drawn: Vec<(usize, usize)>,
}

impl Canvas {
    pub fn new(width: usize, height: usize, background: Rgb) -> Canvas {
        Canvas { width, height, pixels: vec![background; width * height], drawn: vec![(width, 0); height] }
    }

    /// Makes the pixels drawn on since the last call [`CLEAR`] again.
    pub fn clear_drawn(&mut self) {
        for (row, span) in self.pixels.chunks_mut(self.width).zip(&mut self.drawn) {
            if span.0 < span.1 {
                row[span.0..span.1].fill(CLEAR);
            }
            *span = (self.width, 0);
        }
    }

    /// Puts this layer, `factor` times the size of `under`, over `under` into `out` at column
    /// `x`: each output pixel the mean of its block, where the layer's [`CLEAR`] pixels show
    /// `under`'s pixel.
    pub fn composite(&self, under: &Canvas, factor: usize, out: &mut Canvas, x: usize) {
        out.paste(under, x);
        let n = (factor * factor) as u32;
        for oy in 0..under.height.min(self.height / factor) {
            let rows = &self.drawn[oy * factor..(oy + 1) * factor];
            let (start, end) = rows.iter().fold((usize::MAX, 0), |(a, b), &(s, e)| (a.min(s), b.max(e)));
            for ox in start / factor..end.div_ceil(factor).min(under.width) {
                let below = under.pixels[oy * under.width + ox];
                let mut sum = [0u32; 3];
                for sy in oy * factor..(oy + 1) * factor {
                    for &p in &self.pixels[sy * self.width + ox * factor..sy * self.width + (ox + 1) * factor] {
                        let p = if p == CLEAR { below } else { p };
                        (0..3).for_each(|i| sum[i] += p[i] as u32);
                    }
                }
                out.pixels[oy * out.width + x + ox] = sum.map(|s| ((s + n / 2) / n) as u8);
            }
        }
    }

    /// Hands each row to `fill`, with the height of its pixels' centres.
    pub fn fill_rows(&mut self, mut fill: impl FnMut(f64, &mut [Rgb])) {
        for (y, row) in self.pixels.chunks_mut(self.width).enumerate() {
            fill(y as f64 + 0.5, row);
        }
    }

    /// Pixels within `radius` of the segment from `a` to `b` (a disc when `a == b`).
    pub fn capsule(&mut self, a: (f64, f64), b: (f64, f64), radius: f64, colour: Rgb) {
        if ![a.0, a.1, b.0, b.1, radius].iter().all(|v| v.is_finite()) {
            return;
        }
        let (d, len2) = ((b.0 - a.0, b.1 - a.1), (b.0 - a.0).powi(2) + (b.1 - a.1).powi(2));
        self.cover(
            a.0.min(b.0) - radius,
            a.1.min(b.1) - radius,
            a.0.max(b.0) + radius,
            a.1.max(b.1) + radius,
            |x, y| {
                let t = if len2 > 0.0 { (((x - a.0) * d.0 + (y - a.1) * d.1) / len2).clamp(0.0, 1.0) } else { 0.0 };
                let (px, py) = (a.0 + t * d.0 - x, a.1 + t * d.1 - y);
                px * px + py * py <= radius * radius
            },
            colour,
        );
    }

    pub fn disc(&mut self, (x, y): (f64, f64), radius: f64, colour: Rgb) {
        self.capsule((x, y), (x, y), radius, colour);
    }

    /// An axis-aligned filled ellipse: a disc on the floor seen from above at an angle.
    pub fn ellipse(&mut self, (cx, cy): (f64, f64), rx: f64, ry: f64, colour: Rgb) {
        if !(rx > 0.0 && ry > 0.0) {
            return;
        }
        self.cover(
            cx - rx,
            cy - ry,
            cx + rx,
            cy + ry,
            |x, y| ((x - cx) / rx).powi(2) + ((y - cy) / ry).powi(2) <= 1.0,
            colour,
        );
    }

    /// Text with its top-left corner at `(x, y)`, each font pixel `size` pixels square.
    pub fn text(&mut self, (x, y): (f64, f64), s: &str, size: f64, colour: Rgb) {
        for (i, ch) in s.chars().enumerate() {
            let ox = x + (i * ADVANCE) as f64 * size;
            let oy = y + if descends(ch) { DESCENT as f64 * size } else { 0.0 };
            for (row, bits) in glyph(ch).iter().enumerate() {
                for col in 0..5 {
                    if bits & (0x10 >> col) != 0 {
                        let (px, py) = (ox + col as f64 * size, oy + row as f64 * size);
                        self.cover(px, py, px + size - 1e-9, py + size - 1e-9, |_, _| true, colour);
                    }
                }
            }
        }
    }

    /// Paints the pixels whose centres lie in the box and pass `inside`; off-canvas parts and
    /// shapes far larger than the canvas (a point near the camera plane) are skipped.
    fn cover(&mut self, x0: f64, y0: f64, x1: f64, y1: f64, inside: impl Fn(f64, f64) -> bool, colour: Rgb) {
        let limit = 4.0 * (self.width + self.height) as f64;
        if !(x1 - x0 < limit && y1 - y0 < limit) {
            return;
        }
        let clamp = |v: f64, n: usize| v.clamp(0.0, n as f64) as usize;
        let (xa, xb) = (clamp((x0 - 0.5).ceil(), self.width), clamp((x1 - 0.5).floor() + 1.0, self.width));
        let (ya, yb) = (clamp((y0 - 0.5).ceil(), self.height), clamp((y1 - 0.5).floor() + 1.0, self.height));
        if xa >= xb {
            return;
        }
        for span in &mut self.drawn[ya..yb] {
            *span = (span.0.min(xa), span.1.max(xb));
        }
        for py in ya..yb {
            for px in xa..xb {
                if inside(px as f64 + 0.5, py as f64 + 0.5) {
                    self.pixels[py * self.width + px] = colour;
                }
            }
        }
    }

    /// Copies `other` into this canvas with its top-left corner at column `x`.
    pub fn paste(&mut self, other: &Canvas, x: usize) {
        for y in 0..other.height.min(self.height) {
            let n = other.width.min(self.width.saturating_sub(x));
            let row = &other.pixels[y * other.width..y * other.width + n];
            self.pixels[y * self.width + x..y * self.width + x + n].copy_from_slice(row);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const BG: Rgb = [0, 0, 0];
    const INK: Rgb = [200, 100, 0];

    #[test]
    fn capsules_and_discs_paint_the_expected_pixels() {
        let mut c = Canvas::new(10, 10, BG);
        c.capsule((0.5, 5.5), (9.5, 5.5), 0.5, INK);
        assert!((0..10).all(|x| c.pixels[5 * 10 + x] == INK));
        assert_eq!(c.pixels[4 * 10 + 3], BG);
        c.disc((2.5, 2.5), 1.0, [7; 3]);
        assert_eq!(c.pixels[2 * 10 + 2], [7; 3]);
        assert_eq!(c.pixels[2 * 10 + 3], [7; 3]);
        assert_eq!(c.pixels[0], BG);
        // Off-canvas, huge and non-finite shapes are ignored without panicking.
        let mut d = Canvas::new(10, 10, BG);
        d.capsule((-50.0, -50.0), (f64::NAN, 3.0), 3.0, INK);
        d.capsule((-500.0, -500.0), (-400.0, -400.0), 3.0, INK);
        d.capsule((-1e9, 5.0), (1e9, 5.0), 3.0, INK);
        assert!(!d.pixels.contains(&INK));
    }

    #[test]
    fn a_layer_is_averaged_over_what_lies_under_it_where_drawn() {
        let mut under = Canvas::new(3, 2, [100, 100, 100]);
        under.pixels[1] = [40, 40, 40];
        let mut layer = Canvas::new(6, 4, CLEAR);
        // Two of the four sub-pixels of output pixel (1, 0) are drawn white.
        layer.capsule((2.5, 0.5), (3.5, 0.5), 0.4, [200, 200, 200]);
        let mut out = Canvas::new(4, 2, BG);
        layer.composite(&under, 2, &mut out, 1);
        assert_eq!(out.pixels[0], BG, "left of the pasted panel");
        assert_eq!(out.pixels[2], [120, 120, 120], "half white over the dark pixel");
        assert_eq!(out.pixels[1], [100, 100, 100]);
        assert_eq!(out.pixels[4 + 3], [100, 100, 100]);
        // Cleared, the layer shows the floor alone.
        layer.clear_drawn();
        assert!(layer.pixels.iter().all(|&p| p == CLEAR));
    }

    #[test]
    fn text_draws_glyph_pixels() {
        let mut c = Canvas::new(12, 14, BG);
        c.text((0.0, 0.0), "1", 2.0, INK);
        // The stem of the `1` is the middle column of its 5 × 7 glyph.
        assert_eq!(c.pixels[4 * 12 + 4], INK);
        assert_eq!(c.pixels[4 * 12], BG);
    }
}
