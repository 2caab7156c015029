//! A perspective camera looking at a target from a yaw, a pitch and a distance, with a vertical
//! field of view of 40°. The HTML player uses the same conventions (`player.html`).

use stylemotion_motion::Vec3;

/// Half the vertical field of view.
const HALF_FOV_DEG: f64 = 20.0;

#[derive(Clone, Copy, Debug)]
pub struct Camera {
    eye: Vec3,
    right: Vec3,
    up: Vec3,
    forward: Vec3,
    focal: f64,
    centre: (f64, f64),
}

impl Camera {
    /// Looks at `target` from `distance` away, from the direction
    /// `(sin yaw · cos pitch, sin pitch, cos yaw · cos pitch)`, on a `width × height` image.
    pub fn looking_at(target: Vec3, yaw: f64, pitch: f64, distance: f64, width: f64, height: f64) -> Camera {
        let dir = Vec3::new(yaw.sin() * pitch.cos(), pitch.sin(), yaw.cos() * pitch.cos());
        let eye = target + dir * distance;
        let forward = -dir;
        let right = forward.cross(Vec3::Y).normalized().expect("the camera is not vertical");
        let up = right.cross(forward);
        let focal = height / 2.0 / HALF_FOV_DEG.to_radians().tan();
        Camera { eye, right, up, forward, focal, centre: (width / 2.0, height / 2.0) }
    }

    /// Pixel coordinates of a world point, or `None` when it is behind the camera.
    pub fn project(&self, p: Vec3) -> Option<(f64, f64)> {
        let d = p - self.eye;
        let z = d.dot(self.forward);
        if z < 1e-6 {
            return None;
        }
        Some((self.centre.0 + self.focal * d.dot(self.right) / z, self.centre.1 - self.focal * d.dot(self.up) / z))
    }

    /// Distance of `p` in front of the camera, along its axis.
    pub fn depth(&self, p: Vec3) -> f64 {
        (p - self.eye).dot(self.forward)
    }

    /// Pixels per world unit at depth `z`: the projected size of a sphere's radius.
    pub fn scale_at(&self, z: f64) -> f64 {
        self.focal / z.max(1e-6)
    }

    pub fn eye(&self) -> Vec3 {
        self.eye
    }

    /// Where the pixel row at height `y` meets the floor plane at height `floor`: the point seen
    /// at column 0, the step along the floor per column, and the row's depth (all pixels of a
    /// row lie at one depth, as the camera does not roll). `None` above the horizon.
    pub fn floor_row(&self, y: f64, floor: f64) -> Option<(Vec3, Vec3, f64)> {
        let base = self.forward * self.focal - self.right * self.centre.0 - self.up * (y - self.centre.1);
        if base.y() >= 0.0 {
            return None;
        }
        let t = (floor - self.eye.y()) / base.y();
        (t > 0.0).then(|| (self.eye + base * t, self.right * t, t * self.focal))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_target_projects_to_the_centre_and_up_is_up() {
        let target = Vec3::new(1.0, 1.0, 2.0);
        let cam = Camera::looking_at(target, 0.6, 0.35, 5.0, 200.0, 100.0);
        let (x, y) = cam.project(target).unwrap();
        assert!((x - 100.0).abs() < 1e-9 && (y - 50.0).abs() < 1e-9);
        let (_, y_above) = cam.project(Vec3::new(1.0, 1.5, 2.0)).unwrap();
        assert!(y_above < y);
        assert!(cam.project(cam.eye() + (cam.eye() - target)).is_none());
        // A floor row's points project back onto the row, all at the row's depth.
        let (start, step, depth) = cam.floor_row(80.5, 0.0).unwrap();
        for x in [0.0, 37.5, 199.5] {
            let p = start + step * x;
            let (px, py) = cam.project(p).unwrap();
            assert!((px - x).abs() < 1e-6 && (py - 80.5).abs() < 1e-6);
            assert!((cam.depth(p) - depth).abs() < 1e-6);
        }
        // Seen from 6° up, the top row of a 40° view looks above the horizon.
        let level = Camera::looking_at(target, 0.6, 0.1, 5.0, 200.0, 100.0);
        assert!(level.floor_row(0.5, 0.0).is_none() && level.floor_row(99.5, 0.0).is_some());
    }
}
