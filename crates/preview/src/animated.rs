//! Animated GIF previews: one panel per scene, side by side, on one clock (a shorter clip holds its
//! last frame), the figure drawn at twice the size and smoothed down over the floor, in one fixed
//! palette. Frames are drawn on all cores and written in order.

use std::borrow::Cow;
use std::collections::BTreeMap;
use std::io::Write;
use std::sync::mpsc;

use crate::error::PreviewError;
use crate::look;
use crate::palette::Palette;
use crate::raster::{Canvas, CLEAR};
use crate::render::Panel;
use crate::scene::Scene;
use crate::View;

/// Canvas pixels per output pixel in each direction.
const SUPERSAMPLE: usize = 2;

/// GIF settings: the size of each panel, and the highest frame rate kept (frames of faster clips
/// are dropped; 15 halves a 30 fps clip's file at the cost of smoothness).
#[derive(Clone, Copy, Debug)]
pub struct GifOptions {
    pub width: usize,
    pub height: usize,
    pub max_fps: f64,
}

impl Default for GifOptions {
    /// 360 × 360 per panel, at most 30 fps (GIF delays are whole hundredths of a second, and
    /// browsers slow down anything faster than 50 fps).
    fn default() -> Self {
        GifOptions { width: 360, height: 360, max_fps: 30.0 }
    }
}

/// Writes the views side by side as a looping animated GIF, `views.len() × width` wide.
pub fn write_gif<W: Write>(views: &[View], out: W, options: GifOptions) -> Result<(), PreviewError> {
    let Some(first) = views.first() else { return Err(PreviewError::NoViews) };
    if let Some(empty) = views.iter().find(|v| v.scene.frames == 0) {
        return Err(PreviewError::NoFrames(empty.label.to_string()));
    }
    let (w, h) = (options.width, options.height);
    let total_w = w * views.len();
    if total_w > u16::MAX as usize || h > u16::MAX as usize || w == 0 || h == 0 {
        return Err(PreviewError::Size { width: total_w, height: h });
    }
    let palette = Palette::preview();
    let mut encoder = gif::Encoder::new(out, total_w as u16, h as u16, &palette.table())?;
    encoder.set_repeat(gif::Repeat::Infinite)?;
    let mut panels: Vec<Panel> = views.iter().map(|v| Panel::new(v.scene, v.label, w as f64 / h as f64)).collect();
    // Labels side by side at one size: the smallest any of them needs.
    let label_size = panels.iter().map(|p| p.label_size(w * SUPERSAMPLE, SUPERSAMPLE as f64)).fold(f64::MAX, f64::min);
    panels.iter_mut().for_each(|p| p.label_cap = label_size);
    let fps = first.scene.fps;
    let duration = views.iter().map(|v| v.scene.duration()).fold(0.0, f64::max);
    let frames = ((duration * fps).round() as usize).max(1);
    // A little slack: a BVH frame time of 0.0333333 s is 30.00003 fps.
    let step = ((fps / options.max_fps.max(1.0) - 1e-3).ceil() as usize).max(1);
    let ticks: Vec<usize> = (0..frames).step_by(step).collect();
    let sheet = Sheet { panels: &panels, width: w, height: h, fps };
    // Delays are in 1/100 s: accumulate so that the average matches the clip's frame rate.
    let at = |k: usize| (k as f64 * 100.0 / fps).round() as u64;
    let mut write = |i: usize, indices: &[u8]| -> Result<(), PreviewError> {
        let k = ticks[i];
        let frame = gif::Frame {
            width: total_w as u16,
            height: h as u16,
            buffer: Cow::Borrowed(indices),
            delay: (at((k + step).min(frames)) - at(k)).clamp(2, u16::MAX as u64) as u16,
            ..gif::Frame::default()
        };
        Ok(encoder.write_frame(&frame)?)
    };
    let workers = std::thread::available_parallelism().map_or(1, |n| n.get()).clamp(1, 8).min(ticks.len());
    std::thread::scope(|scope| {
        let (send, receive) = mpsc::sync_channel::<(usize, Vec<u8>)>(2 * workers);
        for worker in 0..workers {
            let (send, sheet, ticks, mut palette) = (send.clone(), &sheet, &ticks, palette.clone());
            scope.spawn(move || {
                let mut scratch = sheet.scratch();
                for i in (worker..ticks.len()).step_by(workers) {
                    let indices = sheet.draw(ticks[i], &mut scratch, &mut palette);
                    // The writer stopped (an error): stop drawing.
                    if send.send((i, indices)).is_err() {
                        return;
                    }
                }
            });
        }
        drop(send);
        // Frames arrive in any order; write them in order.
        let (mut next, mut waiting) = (0, BTreeMap::new());
        for (i, indices) in receive {
            waiting.insert(i, indices);
            while let Some(indices) = waiting.remove(&next) {
                write(next, &indices)?;
                next += 1;
            }
        }
        Ok(())
    })
}

/// The panels of one GIF and the clock they share.
struct Sheet<'a> {
    panels: &'a [Panel<'a>],
    width: usize,
    height: usize,
    fps: f64,
}

/// Canvases one drawing thread reuses from frame to frame: the floor, the layer drawn over it,
/// and the whole frame.
struct Scratch {
    floor: Canvas,
    layer: Canvas,
    image: Canvas,
}

/// The frame of `scene` on show at tick `k` of a clock at `clock_fps`. Frame rates that agree to
/// 0.1 % step together frame for frame: a BVH frame time of 0.0333333 s reads as 30.00003 fps,
/// and flooring k · 30 / 30.00003 showed an exactly-30-fps clip beside it one frame behind from
/// the second tick on (a restyled clip's counter one below its input's).
fn frame_at(k: usize, clock_fps: f64, scene: &Scene) -> usize {
    let f = if (scene.fps / clock_fps - 1.0).abs() < 1e-3 {
        k
    } else {
        (k as f64 / clock_fps * scene.fps + 1e-6).floor() as usize
    };
    f.min(scene.frames - 1)
}

impl Sheet<'_> {
    fn scratch(&self) -> Scratch {
        Scratch {
            floor: Canvas::new(self.width, self.height, look::BACKGROUND),
            layer: Canvas::new(self.width * SUPERSAMPLE, self.height * SUPERSAMPLE, CLEAR),
            image: Canvas::new(self.width * self.panels.len(), self.height, look::BACKGROUND),
        }
    }

    /// The palette indices of the frame at clock tick `k`.
    fn draw(&self, k: usize, scratch: &mut Scratch, palette: &mut Palette) -> Vec<u8> {
        let (w, total_w) = (self.width, self.width * self.panels.len());
        for (i, panel) in self.panels.iter().enumerate() {
            let f = frame_at(k, self.fps, panel.scene);
            panel.draw(&mut scratch.floor, &mut scratch.layer, f, SUPERSAMPLE as f64);
            scratch.layer.composite(&scratch.floor, SUPERSAMPLE, &mut scratch.image, i * w);
            if i > 0 {
                (0..self.height).for_each(|y| scratch.image.pixels[y * total_w + i * w] = look::DIVIDER);
            }
        }
        // Neighbouring pixels are mostly alike: look up each run of one colour once.
        let pixels = &scratch.image.pixels;
        let mut run = (pixels[0], palette.index(pixels[0]));
        pixels
            .iter()
            .map(|&c| {
                if c != run.0 {
                    run = (c, palette.index(c));
                }
                run.1
            })
            .collect()
    }
}
