//! A perspective camera that follows the character from a fixed world direction.

use stylemotion_motion::Vec3;

pub struct Camera {
    eye: Vec3,
    right: Vec3,
    up: Vec3,
    forward: Vec3,
    focal: f64,
    centre: (f64, f64),
}

impl Camera {
    /// Looks at `target` from `distance` away, from the front-right and above, with a vertical
    /// field of view of about 40° on a `width × height` image.
    pub fn following(target: Vec3, distance: f64, width: usize, height: usize) -> Camera {
        let dir = Vec3::new(0.55, 0.35, 0.76).normalized().expect("non-zero direction");
        let eye = target + dir * distance;
        let forward = (target - eye).normalized().expect("eye differs from target");
        let right = forward.cross(Vec3::Y).normalized().expect("camera is not vertical");
        let up = right.cross(forward);
        let focal = height as f64 / 2.0 / (20f64.to_radians()).tan();
        Camera { eye, right, up, forward, focal, centre: (width as f64 / 2.0, height as f64 / 2.0) }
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
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_target_projects_to_the_centre_and_up_is_up() {
        let cam = Camera::following(Vec3::new(1.0, 1.0, 2.0), 5.0, 200, 100);
        let (x, y) = cam.project(Vec3::new(1.0, 1.0, 2.0)).unwrap();
        assert!((x - 100.0).abs() < 1e-9 && (y - 50.0).abs() < 1e-9);
        let (_, y_above) = cam.project(Vec3::new(1.0, 1.5, 2.0)).unwrap();
        assert!(y_above < y);
        assert!(cam.project(Vec3::new(1.0, 1.0, 2.0) + Vec3::new(0.55, 0.35, 0.76) * 10.0).is_none());
    }
}
