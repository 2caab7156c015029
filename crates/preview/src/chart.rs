//! A chart: a small RGB image drawn pixel by pixel (lines, rectangles, text in the previews'
//! bitmap font) and encoded as PNG, so that the loss plot and the evaluation's figures need no
//! plotting library.

use crate::error::PreviewError;
use crate::font::{descends, glyph, DESCENT};

pub use crate::font::ADVANCE;

pub type Rgb = [u8; 3];

pub struct Chart {
    w: usize,
    h: usize,
    pixels: Vec<u8>,
}

impl Chart {
    /// A white `w × h` image.
    pub fn new(w: usize, h: usize) -> Self {
        Self { w, h, pixels: vec![255; w * h * 3] }
    }

    pub fn set(&mut self, x: i64, y: i64, c: Rgb) {
        if (0..self.w as i64).contains(&x) && (0..self.h as i64).contains(&y) {
            let i = (y as usize * self.w + x as usize) * 3;
            self.pixels[i..i + 3].copy_from_slice(&c);
        }
    }

    /// A filled rectangle with corners (x0, y0) and (x1, y1), inclusive.
    pub fn rect(&mut self, (x0, y0): (i64, i64), (x1, y1): (i64, i64), c: Rgb) {
        for y in y0.min(y1)..=y0.max(y1) {
            for x in x0.min(x1)..=x0.max(x1) {
                self.set(x, y, c);
            }
        }
    }

    /// Bresenham's line.
    pub fn line(&mut self, (x0, y0): (i64, i64), (x1, y1): (i64, i64), c: Rgb) {
        let (dx, dy) = ((x1 - x0).abs(), -(y1 - y0).abs());
        let (sx, sy) = (if x0 < x1 { 1 } else { -1 }, if y0 < y1 { 1 } else { -1 });
        let (mut x, mut y, mut err) = (x0, y0, dx + dy);
        loop {
            self.set(x, y, c);
            if x == x1 && y == y1 {
                break;
            }
            let e2 = 2 * err;
            if e2 >= dy {
                err += dy;
                x += sx;
            }
            if e2 <= dx {
                err += dx;
                y += sy;
            }
        }
    }

    /// Text with its top-left corner at (x, y), at `scale`; `g p q y` hang below the line.
    pub fn text(&mut self, x: i64, y: i64, s: &str, scale: i64, c: Rgb) {
        for (i, ch) in s.chars().enumerate() {
            let ox = x + (i * ADVANCE) as i64 * scale;
            let oy = y + if descends(ch) { (DESCENT as i64) * scale } else { 0 };
            for (row, bits) in glyph(ch).iter().enumerate() {
                for col in 0..5 {
                    if bits & (0x10 >> col) != 0 {
                        for d in 0..scale * scale {
                            self.set(ox + col * scale + d % scale, oy + row as i64 * scale + d / scale, c);
                        }
                    }
                }
            }
        }
    }

    /// The image as PNG bytes.
    pub fn png(self) -> Result<Vec<u8>, PreviewError> {
        let mut out = Vec::new();
        let mut enc = png::Encoder::new(&mut out, self.w as u32, self.h as u32);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut writer = enc.write_header()?;
        writer.write_image_data(&self.pixels)?;
        writer.finish()?;
        Ok(out)
    }
}
