//! Animated GIF previews: a stick figure on a floor grid, seen by a camera that follows the pelvis,
//! with left limbs blue, right limbs orange and feet in contact marked red.

use std::borrow::Cow;
use std::io::Write;

use stylemotion_motion::{Side, Vec3};

use crate::camera::Camera;
use crate::raster::Canvas;
use crate::scene::Scene;

const BACKGROUND: u8 = 0;
const GRID: u8 = 1;
const CENTRE: u8 = 2;
const LEFT: u8 = 3;
const RIGHT: u8 = 4;
const CONTACT: u8 = 5;
const SHADOW: u8 = 6;

const PALETTE: [u8; 24] = [
    248, 248, 245, // background
    205, 205, 200, // grid
    45, 45, 60, // centre bones
    30, 110, 200, // left
    225, 115, 30, // right
    215, 30, 30, // contact
    175, 175, 170, // shadow
    0, 0, 0, // unused
];

/// GIF settings.
#[derive(Clone, Copy, Debug)]
pub struct GifOptions {
    pub width: usize,
    pub height: usize,
}

impl Default for GifOptions {
    fn default() -> Self {
        GifOptions { width: 360, height: 360 }
    }
}

/// Writes the scene as a looping animated GIF.
pub fn write_gif<W: Write>(scene: &Scene, out: W, options: GifOptions) -> Result<(), String> {
    let (w, h) = (options.width, options.height);
    let mut encoder = gif::Encoder::new(out, w as u16, h as u16, &PALETTE).map_err(|e| e.to_string())?;
    encoder.set_repeat(gif::Repeat::Infinite).map_err(|e| e.to_string())?;
    let upm = scene.units_per_metre;
    let mut canvas = Canvas::new(w, h, BACKGROUND);
    // The camera target follows the pelvis smoothly, so that steps do not shake the view.
    let mut target: Option<Vec3> = None;
    for f in 0..scene.frames {
        let pelvis = scene.positions[f][scene.pelvis];
        let goal = Vec3::new(pelvis.x(), scene.floor + 0.9 * upm, pelvis.z());
        let t = match target {
            None => goal,
            Some(prev) => prev.lerp(goal, 0.25),
        };
        target = Some(t);
        let cam = Camera::following(t, 3.2 * upm, w, h);
        canvas.clear(BACKGROUND);
        draw_grid(&mut canvas, &cam, t, scene.floor, upm);
        draw_figure(&mut canvas, &cam, scene, f);
        // Delays are in 1/100 s: accumulate so that the average matches the clip's frame rate.
        let at = |k: usize| (k as f64 * 100.0 / scene.fps).round() as u16;
        let frame = gif::Frame {
            width: w as u16,
            height: h as u16,
            buffer: Cow::Borrowed(&canvas.pixels),
            delay: (at(f + 1) - at(f)).max(2),
            ..gif::Frame::default()
        };
        encoder.write_frame(&frame).map_err(|e| e.to_string())?;
    }
    Ok(())
}

/// Floor lines every 0.5 m in a 6 m square around the target, fixed in the world.
fn draw_grid(canvas: &mut Canvas, cam: &Camera, target: Vec3, floor: f64, upm: f64) {
    let step = 0.5 * upm;
    let half = 12;
    let (cx, cz) = ((target.x() / step).round(), (target.z() / step).round());
    for i in -half..=half {
        let a = (cx + i as f64) * step;
        let b = (cz + i as f64) * step;
        let (z0, z1) = ((cz - half as f64) * step, (cz + half as f64) * step);
        let (x0, x1) = ((cx - half as f64) * step, (cx + half as f64) * step);
        for (p, q) in
            [(Vec3::new(a, floor, z0), Vec3::new(a, floor, z1)), (Vec3::new(x0, floor, b), Vec3::new(x1, floor, b))]
        {
            if let (Some(p), Some(q)) = (cam.project(p), cam.project(q)) {
                canvas.line(p, q, 1.0, GRID);
            }
        }
    }
}

fn draw_figure(canvas: &mut Canvas, cam: &Camera, scene: &Scene, f: usize) {
    let pos = &scene.positions[f];
    let scale = canvas.height as f64 / 360.0;
    // A shadow on the floor first, then the bones, then the joints in contact.
    for &(p, c, _) in &scene.bones {
        let flat = |v: Vec3| Vec3::new(v.x(), scene.floor, v.z());
        if let (Some(a), Some(b)) = (cam.project(flat(pos[p])), cam.project(flat(pos[c]))) {
            canvas.line(a, b, 3.0 * scale, SHADOW);
        }
    }
    for &(p, c, side) in &scene.bones {
        let colour = match side {
            Some(Side::Left) => LEFT,
            Some(Side::Right) => RIGHT,
            None => CENTRE,
        };
        if let (Some(a), Some(b)) = (cam.project(pos[p]), cam.project(pos[c])) {
            canvas.line(a, b, 4.0 * scale, colour);
        }
    }
    if let Some(row) = scene.contacts.get(f) {
        for (k, &j) in scene.feet.iter().enumerate() {
            if row.get(k).copied().unwrap_or(false) {
                if let Some((x, y)) = cam.project(pos[j]) {
                    canvas.disc(x, y, 5.0 * scale, CONTACT);
                }
            }
        }
    }
}
