//! Draws one frame of a scene: the floor ([`crate::floor`]), the root path (walked part darker), the last few seconds' footprints, the shadow, the
//! feet planted now, the figure far parts first (paler with depth) with its head, then the label
//! and the frame counter.

use stylemotion_motion::{Side, Vec3};

use crate::camera::Camera;
use crate::floor::draw_floor;
use crate::framing::Shot;
use crate::look::{self, Part, Rgb};
use crate::raster::Canvas;
use crate::scene::{Scene, Step};

/// Half-thickness of the figure's bones (limbs, spine) and of the path on the floor, in metres.
const LIMB_M: f64 = 0.032;
const TRUNK_M: f64 = 0.045;
const PATH_M: f64 = 0.012;
/// Radius of a footprint and of the mark under a planted foot, in metres.
const FOOTPRINT_M: f64 = 0.035;
const CONTACT_M: f64 = 0.06;
/// How far back and ahead the root path is drawn, and how long footprints stay, in seconds.
const PATH_WINDOW_S: f64 = 4.0;
const FOOTPRINT_WINDOW_S: f64 = 3.0;
/// The labels' margin and the counter's font-pixel size, in output pixels.
const MARGIN_PX: f64 = 6.0;
const COUNTER_PX: f64 = 2.0;
/// Depth, in metres either side of the pelvis, over which limbs fade from near to far.
const DEPTH_SPAN_M: f64 = 0.25;

/// A scene ready to be drawn: its camera path, its footprints and its label.
pub struct Panel<'a> {
    pub scene: &'a Scene,
    pub label: String,
    /// The largest font-pixel size the label may take, in output pixels (panels side by side
    /// share the smallest of theirs, so that their labels match).
    pub label_cap: f64,
    shot: Shot,
    steps: Vec<Step>,
}

impl<'a> Panel<'a> {
    /// Frames `scene` for images `aspect` times as wide as high.
    pub fn new(scene: &'a Scene, label: &str, aspect: f64) -> Panel<'a> {
        Panel { scene, label: label.to_string(), label_cap: 2.0, shot: Shot::new(scene, aspect), steps: scene.steps() }
    }

    /// The size the label is drawn at on a canvas `width` pixels wide (`ss` per output pixel),
    /// in output pixels.
    pub fn label_size(&self, width: usize, ss: f64) -> f64 {
        let (_, room) = self.counter_place(width, ss);
        fit_label(&self.label, room, ss, self.label_cap).1 / ss
    }

    /// Where the counter starts, and the room left for the label.
    fn counter_place(&self, width: usize, ss: f64) -> (f64, f64) {
        let widest = format!("{0}/{0}", self.scene.frames);
        let x = width as f64 - MARGIN_PX * ss - crate::font::text_width(&widest) as f64 * COUNTER_PX * ss;
        (x, x - 2.0 * MARGIN_PX * ss)
    }

    /// Draws frame `f`: the floor on `under`, at the output size, and everything on it on the
    /// clear `canvas`, `ss` times larger (see [`Canvas::composite`]).
    pub fn draw(&self, under: &mut Canvas, canvas: &mut Canvas, f: usize, ss: f64) {
        let floor_cam = self.shot.camera(f, under.width as f64, under.height as f64);
        draw_floor(under, &floor_cam, self.scene, self.shot.targets[f]);
        canvas.clear_drawn();
        let cam = self.shot.camera(f, canvas.width as f64, canvas.height as f64);
        let upm = self.scene.units_per_metre;
        let floor = Floor { cam: &cam, upm, ss };
        // The root path: walked part darker, the part still ahead lighter; a few seconds either
        // side, so that a long clip that keeps to one spot does not scribble over the floor.
        let (fps, frames) = (self.scene.fps, self.scene.frames);
        let window = (PATH_WINDOW_S * fps).round() as usize;
        for g in f.saturating_sub(window).max(1)..frames.min(f + window + 1) {
            let colour = if g <= f { look::PATH_PAST } else { look::PATH_AHEAD };
            floor.segment(canvas, self.scene.ground(g - 1), self.scene.ground(g), PATH_M, colour);
        }
        let recent = (FOOTPRINT_WINDOW_S * fps).round() as usize;
        for s in self.steps.iter().filter(|s| s.end < f && s.end + recent >= f) {
            floor.disc(canvas, s.at, FOOTPRINT_M, look::FOOTPRINT);
        }
        let pos = &self.scene.positions[f];
        let on_floor = |p: Vec3| Vec3::new(p.x(), self.scene.floor, p.z());
        for &(p, c, side) in &self.scene.bones {
            floor.segment(canvas, on_floor(pos[p]), on_floor(pos[c]), bone_radius(side), look::SHADOW);
        }
        if let Some((centre, r)) = self.scene.head_at(f) {
            floor.disc(canvas, on_floor(centre), r / upm, look::SHADOW);
        }
        if let Some(row) = self.scene.contacts.get(f) {
            for (k, &j) in self.scene.feet.iter().enumerate() {
                if row.get(k).copied().unwrap_or(false) {
                    floor.disc(canvas, on_floor(pos[j]), CONTACT_M, look::CONTACT);
                }
            }
        }
        draw_figure(canvas, &cam, self.scene, f, ss);
        self.draw_labels(canvas, f, ss);
    }

    /// The label at the top left and `frame/frames` at the top right, with a halo so that they
    /// read over the floor and the figure.
    fn draw_labels(&self, canvas: &mut Canvas, f: usize, ss: f64) {
        let margin = MARGIN_PX * ss;
        let (counter_x, room) = self.counter_place(canvas.width, ss);
        halo_text(canvas, (counter_x, margin), &format!("{}/{}", f + 1, self.scene.frames), COUNTER_PX * ss);
        let (label, size) = fit_label(&self.label, room, ss, self.label_cap);
        halo_text(canvas, (margin, margin), &label, size);
    }
}

/// The label at the largest of three sizes (at most `cap` output pixels a font pixel) that fits
/// in `room` pixels, shortened with `…` if even the smallest is too wide; returns it with its
/// font-pixel size in canvas pixels.
fn fit_label(label: &str, room: f64, ss: f64, cap: f64) -> (String, f64) {
    for size in [2.0 * ss, 1.5 * ss, ss].into_iter().filter(|&s| s <= cap * ss + 1e-9) {
        if crate::font::text_width(label) as f64 * size <= room {
            return (label.to_string(), size);
        }
    }
    let chars = (room / ss / crate::font::ADVANCE as f64).floor().max(1.0) as usize;
    let short: String = label.chars().take(chars.saturating_sub(1)).chain(['…']).collect();
    (short, ss)
}

fn halo_text(canvas: &mut Canvas, (x, y): (f64, f64), s: &str, size: f64) {
    let d = (size / 2.0).max(1.0);
    for (dx, dy) in [(-d, -d), (0.0, -d), (d, -d), (-d, 0.0), (d, 0.0), (-d, d), (0.0, d), (d, d)] {
        canvas.text((x + dx, y + dy), s, size, look::BACKGROUND);
    }
    canvas.text((x, y), s, size, look::TEXT);
}

/// Marks on the floor, sized in metres and seen in perspective.
struct Floor<'c> {
    cam: &'c Camera,
    upm: f64,
    ss: f64,
}

impl Floor<'_> {
    fn segment(&self, canvas: &mut Canvas, a: Vec3, b: Vec3, half_m: f64, colour: Rgb) {
        if let (Some(pa), Some(pb)) = (self.cam.project(a), self.cam.project(b)) {
            let z = self.cam.depth((a + b) * 0.5);
            let r = (half_m * self.upm * self.cam.scale_at(z)).max(0.6 * self.ss);
            canvas.capsule(pa, pb, r, colour);
        }
    }

    /// A disc of radius `radius_m` lying on the floor at `at`: an ellipse on the image.
    fn disc(&self, canvas: &mut Canvas, at: Vec3, radius_m: f64, colour: Rgb) {
        let r = radius_m * self.upm;
        let eye = self.cam.eye();
        let towards =
            Vec3::new(at.x() - eye.x(), 0.0, at.z() - eye.z()).normalized().unwrap_or(Vec3::new(0.0, 0.0, 1.0));
        let (Some(c), Some(near), Some(far)) =
            (self.cam.project(at), self.cam.project(at - towards * r), self.cam.project(at + towards * r))
        else {
            return;
        };
        let rx = r * self.cam.scale_at(self.cam.depth(at));
        let ry = 0.5 * (near.1 - far.1).abs();
        canvas.ellipse(c, rx.max(0.8 * self.ss), ry.max(0.6 * self.ss), colour);
    }
}

/// Half-thickness of a bone, in metres: the spine and neck thicker than the limbs.
fn bone_radius(side: Option<Side>) -> f64 {
    if side.is_none() {
        TRUNK_M
    } else {
        LIMB_M
    }
}

/// Something of the figure to draw, at its depth.
enum Piece {
    Bone {
        a: (f64, f64),
        b: (f64, f64),
        radius: f64,
        part: Part,
    },
    /// The head, with a nose where the figure faces when that side is towards the camera.
    Head {
        centre: (f64, f64),
        radius: f64,
        nose: Option<(f64, f64)>,
    },
}

/// The bones and head, farthest first, each with a dark edge and paler the farther it is.
fn draw_figure(canvas: &mut Canvas, cam: &Camera, scene: &Scene, f: usize, ss: f64) {
    let pos = &scene.positions[f];
    let upm = scene.units_per_metre;
    let pelvis_depth = cam.depth(pos[scene.pelvis]);
    let mut pieces: Vec<(f64, Piece)> = Vec::new();
    for &(p, c, side) in &scene.bones {
        let (Some(a), Some(b)) = (cam.project(pos[p]), cam.project(pos[c])) else { continue };
        let z = cam.depth((pos[p] + pos[c]) * 0.5);
        let radius = bone_radius(side) * upm * cam.scale_at(z);
        pieces.push((z, Piece::Bone { a, b, radius, part: Part::Limb(side) }));
    }
    if let Some((centre, r)) = scene.head_at(f) {
        if let Some(c) = cam.project(centre) {
            let z = cam.depth(centre);
            let tip = scene.facing_at(f).map(|front| centre + front * (0.8 * r) - Vec3::Y * (0.15 * r));
            let nose = tip.filter(|&t| cam.depth(t) < z).and_then(|t| cam.project(t));
            pieces.push((z, Piece::Head { centre: c, radius: r * cam.scale_at(z), nose }));
        }
    }
    pieces.sort_by(|a, b| b.0.total_cmp(&a.0));
    let level = |z: f64| -> usize {
        let rel = ((z - pelvis_depth) / upm + DEPTH_SPAN_M) / (2.0 * DEPTH_SPAN_M);
        ((rel * look::DEPTH_LEVELS as f64).floor().max(0.0) as usize).min(look::DEPTH_LEVELS - 1)
    };
    let edge = 1.2 * ss;
    for (z, piece) in pieces {
        match piece {
            Piece::Bone { a, b, radius, part } => {
                let (fill, dark) = look::part(part, level(z));
                canvas.capsule(a, b, radius + edge, dark);
                canvas.capsule(a, b, radius, fill);
            }
            Piece::Head { centre, radius, nose } => {
                let (fill, dark) = look::part(Part::Head, level(z));
                canvas.disc(centre, radius + edge, dark);
                canvas.disc(centre, radius, fill);
                if let Some(tip) = nose {
                    canvas.disc(tip, 0.22 * radius, dark);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_labels_shrink_then_shorten() {
        assert_eq!(fit_label("walk", 200.0, 2.0, 2.0), ("walk".to_string(), 4.0));
        assert_eq!(fit_label("walk", 200.0, 2.0, 1.5), ("walk".to_string(), 3.0), "a cap shared with a neighbour");
        let (label, size) = fit_label("a_long_file_name_of_a_clip", 200.0, 2.0, 2.0);
        assert_eq!(size, 2.0);
        assert!(label.ends_with('…') && label.chars().count() <= 200 / 12);
    }
}
