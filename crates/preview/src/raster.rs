//! A tiny indexed-colour canvas: thick lines and discs, enough for stick figures.

pub struct Canvas {
    pub width: usize,
    pub height: usize,
    pub pixels: Vec<u8>,
}

impl Canvas {
    pub fn new(width: usize, height: usize, background: u8) -> Canvas {
        Canvas { width, height, pixels: vec![background; width * height] }
    }

    pub fn clear(&mut self, colour: u8) {
        self.pixels.fill(colour);
    }

    pub fn disc(&mut self, cx: f64, cy: f64, radius: f64, colour: u8) {
        let r = radius.max(0.5);
        let (x0, x1) = ((cx - r).floor().max(0.0) as i64, (cx + r).ceil().min(self.width as f64 - 1.0) as i64);
        let (y0, y1) = ((cy - r).floor().max(0.0) as i64, (cy + r).ceil().min(self.height as f64 - 1.0) as i64);
        for y in y0..=y1 {
            for x in x0..=x1 {
                let (dx, dy) = (x as f64 - cx, y as f64 - cy);
                if dx * dx + dy * dy <= r * r {
                    self.pixels[y as usize * self.width + x as usize] = colour;
                }
            }
        }
    }

    /// A line of the given width from (x0, y0) to (x1, y1); parts off the canvas are skipped.
    pub fn line(&mut self, (x0, y0): (f64, f64), (x1, y1): (f64, f64), width: f64, colour: u8) {
        if ![x0, y0, x1, y1].iter().all(|v| v.is_finite()) {
            return;
        }
        let len = ((x1 - x0).powi(2) + (y1 - y0).powi(2)).sqrt();
        // Lines far off the canvas (a point behind the camera projects far away) are dropped.
        if len > 4.0 * (self.width + self.height) as f64 {
            return;
        }
        let steps = len.ceil().max(1.0) as usize;
        for i in 0..=steps {
            let t = i as f64 / steps as f64;
            let (x, y) = (x0 + (x1 - x0) * t, y0 + (y1 - y0) * t);
            if x >= -width && y >= -width && x < self.width as f64 + width && y < self.height as f64 + width {
                if width <= 1.0 {
                    if x >= 0.0 && y >= 0.0 && (x as usize) < self.width && (y as usize) < self.height {
                        self.pixels[y as usize * self.width + x as usize] = colour;
                    }
                } else {
                    self.disc(x, y, width / 2.0, colour);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_and_discs_paint_the_expected_pixels() {
        let mut c = Canvas::new(10, 10, 0);
        c.line((0.0, 5.0), (9.0, 5.0), 1.0, 3);
        assert!((0..10).all(|x| c.pixels[5 * 10 + x] == 3));
        assert_eq!(c.pixels[4 * 10 + 3], 0);
        c.disc(2.0, 2.0, 1.0, 7);
        assert_eq!(c.pixels[2 * 10 + 2], 7);
        assert_eq!(c.pixels[2 * 10 + 3], 7);
        assert_eq!(c.pixels[0], 0);
        // Off-canvas and non-finite lines are ignored without panicking.
        c.line((-50.0, -50.0), (f64::NAN, 3.0), 3.0, 1);
        c.line((-500.0, -500.0), (-400.0, -400.0), 3.0, 1);
        assert!(!c.pixels.contains(&1));
    }
}
