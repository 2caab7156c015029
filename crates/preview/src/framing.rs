//! Where the camera stands in each frame: it looks at the figure from three-quarters front, from
//! a fixed direction chosen from the way the figure faces over the clip, follows the pelvis
//! smoothly along the floor, and keeps the figure's height at about 70 % of the image (never
//! under [`MIN_FILL`]) by moving nearer or farther.

use stylemotion_motion::Vec3;

use crate::camera::Camera;
use crate::scene::Scene;

/// The share of the image height the figure is framed to fill.
pub const FILL: f64 = 0.7;
/// The least share of the image height the figure fills in any frame.
pub const MIN_FILL: f64 = 0.6;
/// The camera's height angle above the floor, in radians (about 17°).
pub const PITCH: f64 = 0.3;
/// How far round from the figure's front the camera stands, towards its left, in radians (50°).
const VIEW_YAW: f64 = 0.87;
/// Half-widths of the smoothing windows, in seconds: the floor track, and the height and distance.
const TRACK_SMOOTHING_S: f64 = 0.5;
const ZOOM_SMOOTHING_S: f64 = 0.4;
/// Margin kept between the figure and the image's edges, as a share of the image height.
const MARGIN: f64 = 0.04;

/// The camera's path over a clip, in scene units; independent of the image's resolution.
#[derive(Clone, Debug)]
pub struct Shot {
    pub yaw: f64,
    pub pitch: f64,
    pub targets: Vec<Vec3>,
    pub distances: Vec<f64>,
    /// Width over height of the image framed for.
    pub aspect: f64,
}

impl Shot {
    /// Frames `scene` for images `aspect` times as wide as they are high.
    pub fn new(scene: &Scene, aspect: f64) -> Shot {
        let yaw = facing_yaw(scene) + VIEW_YAW;
        let n = scene.frames;
        let upm = scene.units_per_metre;
        let track = smooth(&(0..n).map(|f| scene.ground(f)).collect::<Vec<_>>(), window(scene, TRACK_SMOOTHING_S));
        // Per frame, the height and distance that would frame the figure exactly; then smoothed,
        // so that the camera glides, and corrected where smoothing let the figure out.
        let mut shot = Shot { yaw, pitch: PITCH, targets: track, distances: vec![3.5 * upm; n], aspect };
        for f in 0..n {
            shot.fit(scene, f, FILL);
        }
        let zoom_window = window(scene, ZOOM_SMOOTHING_S);
        let heights: Vec<Vec3> = shot.targets.iter().map(|t| Vec3::new(0.0, t.y(), 0.0)).collect();
        let heights = smooth(&heights, zoom_window);
        let distances: Vec<Vec3> = shot.distances.iter().map(|&d| Vec3::new(d, 0.0, 0.0)).collect();
        let distances = smooth(&distances, zoom_window);
        for f in 0..n {
            let t = shot.targets[f];
            shot.targets[f] = Vec3::new(t.x(), heights[f].y(), t.z());
            shot.distances[f] = distances[f].x();
            shot.correct(scene, f);
        }
        shot
    }

    /// The camera of frame `f` on a `width × height` image.
    pub fn camera(&self, f: usize, width: f64, height: f64) -> Camera {
        Camera::looking_at(self.targets[f], self.yaw, self.pitch, self.distances[f], width, height)
    }

    /// A camera on an image of height 1 (fractions of the image height).
    fn unit_camera(&self, f: usize) -> Camera {
        self.camera(f, self.aspect, 1.0)
    }

    /// Sets frame `f`'s height and distance so that the figure fills `fill` of the image height,
    /// centred vertically.
    fn fit(&mut self, scene: &Scene, f: usize, fill: f64) {
        let ys: Vec<f64> = scene.body.iter().map(|&j| scene.positions[f][j].y()).collect();
        let mid =
            0.5 * (ys.iter().cloned().fold(f64::INFINITY, f64::min) + ys.iter().cloned().fold(f64::MIN, f64::max));
        let t = self.targets[f];
        self.targets[f] = Vec3::new(t.x(), mid, t.z());
        for _ in 0..6 {
            let Some(e) = extent(scene, f, &self.unit_camera(f)) else { return };
            self.distances[f] *= (e.bottom - e.top) / fill;
            self.recentre_vertically(f, &e);
        }
    }

    /// Moves the target up or down so that the figure's extent `e` is centred vertically.
    fn recentre_vertically(&mut self, f: usize, e: &Extent) {
        let cam = self.unit_camera(f);
        let offset = 0.5 * (e.top + e.bottom) - 0.5;
        let per_unit = cam.scale_at(self.distances[f]) * self.pitch.cos();
        let t = self.targets[f];
        self.targets[f] = Vec3::new(t.x(), t.y() - offset / per_unit, t.z());
    }

    /// Keeps the figure inside the image and at least [`MIN_FILL`] high after smoothing; a figure
    /// too wide for that (lying down, arms spread in a narrow panel) is kept whole rather than tall.
    fn correct(&mut self, scene: &Scene, f: usize) {
        let (room_w, room_h) = (self.aspect - 2.0 * MARGIN, 1.0 - 2.0 * MARGIN);
        for _ in 0..8 {
            let cam = self.unit_camera(f);
            let Some(e) = extent(scene, f, &cam) else { return };
            let (width, height) = (e.right - e.left, e.bottom - e.top);
            if width > room_w || height > room_h {
                self.distances[f] *= (width / room_w).max(height / room_h) * 1.01;
            } else if height < MIN_FILL + 0.01 && width < 0.99 * room_w {
                // Nearer, as far as the width allows.
                self.distances[f] *= (height / (MIN_FILL + 0.02)).max(width / room_w);
            } else if e.top < MARGIN || e.bottom > 1.0 - MARGIN {
                self.recentre_vertically(f, &e);
            } else if e.left < MARGIN || e.right > self.aspect - MARGIN {
                // Slide the target sideways, along the image's horizontal, until the figure is in.
                let shift = if e.left < MARGIN { e.left - MARGIN } else { e.right - (self.aspect - MARGIN) };
                let sideways = Vec3::new(self.yaw.cos(), 0.0, -self.yaw.sin());
                self.targets[f] = self.targets[f] + sideways * (shift / cam.scale_at(self.distances[f]));
            } else {
                return;
            }
        }
    }
}

/// The figure's bounding box on the image, head included.
#[derive(Clone, Copy, Debug)]
pub struct Extent {
    pub left: f64,
    pub right: f64,
    pub top: f64,
    pub bottom: f64,
}

/// The projected bounding box of the figure in frame `f`: its joints and its head's disc.
pub fn extent(scene: &Scene, f: usize, cam: &Camera) -> Option<Extent> {
    let mut e = Extent { left: f64::INFINITY, right: f64::NEG_INFINITY, top: f64::INFINITY, bottom: f64::NEG_INFINITY };
    let mut add = |p: Vec3, r: f64| -> Option<()> {
        let (x, y) = cam.project(p)?;
        let r = r * cam.scale_at(cam.depth(p));
        e = Extent {
            left: e.left.min(x - r),
            right: e.right.max(x + r),
            top: e.top.min(y - r),
            bottom: e.bottom.max(y + r),
        };
        Some(())
    };
    for &j in &scene.body {
        add(scene.positions[f][j], 0.0)?;
    }
    if let Some((centre, radius)) = scene.head_at(f) {
        add(centre, radius)?;
    }
    e.left.is_finite().then_some(e)
}

/// The yaw of the way the figure faces on average over the clip (0 faces +Z); from the hips, or
/// from the direction of travel when the rig has no hips.
fn facing_yaw(scene: &Scene) -> f64 {
    if scene.frames == 0 {
        return 0.0;
    }
    let mut sum = (0..scene.frames).filter_map(|f| scene.facing_at(f)).fold(Vec3::new(0.0, 0.0, 0.0), |s, v| s + v);
    // Facing that averages out (a walk there and back) falls back to the first frame's.
    if sum.norm() < 0.3 * scene.frames as f64 {
        sum = scene.facing_at(0).unwrap_or(sum);
    }
    if sum.norm() < 1e-9 {
        sum = scene.ground(scene.frames - 1) - scene.ground(0);
    }
    if sum.x().hypot(sum.z()) < 1e-9 {
        return 0.0;
    }
    sum.x().atan2(sum.z())
}

/// Half-width in frames of a window of `seconds`.
fn window(scene: &Scene, seconds: f64) -> usize {
    (seconds * scene.fps).round().max(0.0) as usize
}

/// A centred moving average with `half` frames on each side (fewer near the ends).
fn smooth(values: &[Vec3], half: usize) -> Vec<Vec3> {
    (0..values.len())
        .map(|i| {
            let (a, b) = (i.saturating_sub(half), (i + half).min(values.len() - 1));
            let sum = values[a..=b].iter().fold(Vec3::new(0.0, 0.0, 0.0), |s, &v| s + v);
            sum * (1.0 / (b - a + 1) as f64)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use stylemotion_motion::geom::Axis;
    use stylemotion_motion::synthetic::{humanoid, walking_clip, wavy_motion};

    fn check_framed(scene: &Scene, aspect: f64) {
        let shot = Shot::new(scene, aspect);
        for f in 0..scene.frames {
            let e = extent(scene, f, &shot.unit_camera(f)).unwrap();
            let fill = e.bottom - e.top;
            assert!(fill >= MIN_FILL, "frame {f}: the figure fills {:.0} % of the height", 100.0 * fill);
            assert!(e.top >= 0.0 && e.bottom <= 1.0, "frame {f}: out of the image vertically: {e:?}");
            assert!(e.left >= 0.0 && e.right <= aspect, "frame {f}: out of the image sideways: {e:?}");
        }
    }

    #[test]
    fn a_walk_that_leaves_its_start_stays_framed() {
        // 160 cm/s for 4 s: the figure walks 6.4 m away from where it started.
        check_framed(&Scene::new(&walking_clip(120), None), 1.0);
    }

    #[test]
    fn a_turning_wavy_motion_stays_framed_in_wide_and_square_images() {
        let scene = Scene::new(&wavy_motion(&humanoid([Axis::Z, Axis::X, Axis::Y]), 90, 30.0, 3), None);
        check_framed(&scene, 1.0);
        check_framed(&scene, 1.6);
    }

    #[test]
    fn a_figure_lying_on_the_floor_is_kept_whole() {
        // The humanoid turned face up: 1.8 m long and a few centimetres high.
        let sk = humanoid([Axis::Z, Axis::X, Axis::Y]);
        let mut m = stylemotion_motion::Motion::rest(&sk, 10, 1.0 / 30.0);
        for f in 0..10 {
            m.rotations[f * sk.len()] = stylemotion_motion::Quat::from_axis_angle(Vec3::X, -1.5);
            m.translations[f * sk.len()] = Vec3::new(0.0, 10.0, 0.0);
        }
        let scene = Scene::new(&m, None);
        for aspect in [1.0, 0.7] {
            let shot = Shot::new(&scene, aspect);
            for f in 0..scene.frames {
                let e = extent(&scene, f, &shot.unit_camera(f)).unwrap();
                assert!(e.top >= 0.0 && e.bottom <= 1.0 && e.left >= 0.0 && e.right <= aspect, "frame {f}: {e:?}");
            }
        }
    }

    #[test]
    fn the_camera_looks_at_a_walker_from_three_quarters_front() {
        // walking_clip faces +Z (yaw 0); the camera stands round towards the figure's left (+X).
        let scene = Scene::new(&walking_clip(30), None);
        assert!(facing_yaw(&scene).abs() < 1e-6);
        let shot = Shot::new(&scene, 1.0);
        assert!((shot.yaw - VIEW_YAW).abs() < 1e-6);
    }
}
