//! Small, exact 3-D geometry in f64: vectors, rotation matrices, unit quaternions, Euler angles in
//! any Tait-Bryan order, and the continuous 6-D rotation form (first two matrix columns).
//!
//! Conventions: right-handed, column vectors, `R * v`. A BVH channel list such as
//! `Zrotation Xrotation Yrotation` means `R = Rz(a) * Rx(b) * Ry(c)` (intrinsic, in listed order).

use std::ops::{Add, Mul, Neg, Sub};

/// A 3-D vector.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Vec3(pub [f64; 3]);

impl Vec3 {
    pub const ZERO: Vec3 = Vec3([0.0; 3]);
    pub const X: Vec3 = Vec3([1.0, 0.0, 0.0]);
    pub const Y: Vec3 = Vec3([0.0, 1.0, 0.0]);
    pub const Z: Vec3 = Vec3([0.0, 0.0, 1.0]);

    pub fn new(x: f64, y: f64, z: f64) -> Self {
        Vec3([x, y, z])
    }
    pub fn x(self) -> f64 {
        self.0[0]
    }
    pub fn y(self) -> f64 {
        self.0[1]
    }
    pub fn z(self) -> f64 {
        self.0[2]
    }
    pub fn dot(self, o: Vec3) -> f64 {
        self.0[0] * o.0[0] + self.0[1] * o.0[1] + self.0[2] * o.0[2]
    }
    pub fn cross(self, o: Vec3) -> Vec3 {
        let [a, b, c] = self.0;
        let [d, e, f] = o.0;
        Vec3([b * f - c * e, c * d - a * f, a * e - b * d])
    }
    pub fn norm(self) -> f64 {
        self.dot(self).sqrt()
    }
    /// The unit vector along `self`, or `None` for a (near) zero vector.
    pub fn normalized(self) -> Option<Vec3> {
        let n = self.norm();
        (n > 1e-12).then(|| self * (1.0 / n))
    }
    pub fn lerp(self, o: Vec3, t: f64) -> Vec3 {
        self + (o - self) * t
    }
}

impl Add for Vec3 {
    type Output = Vec3;
    fn add(self, o: Vec3) -> Vec3 {
        Vec3([self.0[0] + o.0[0], self.0[1] + o.0[1], self.0[2] + o.0[2]])
    }
}
impl Sub for Vec3 {
    type Output = Vec3;
    fn sub(self, o: Vec3) -> Vec3 {
        Vec3([self.0[0] - o.0[0], self.0[1] - o.0[1], self.0[2] - o.0[2]])
    }
}
impl Neg for Vec3 {
    type Output = Vec3;
    fn neg(self) -> Vec3 {
        Vec3([-self.0[0], -self.0[1], -self.0[2]])
    }
}
impl Mul<f64> for Vec3 {
    type Output = Vec3;
    fn mul(self, s: f64) -> Vec3 {
        Vec3([self.0[0] * s, self.0[1] * s, self.0[2] * s])
    }
}

/// A coordinate axis, as named in BVH channels.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Axis {
    X,
    Y,
    Z,
}

impl Axis {
    pub fn index(self) -> usize {
        match self {
            Axis::X => 0,
            Axis::Y => 1,
            Axis::Z => 2,
        }
    }
    pub fn letter(self) -> char {
        ['X', 'Y', 'Z'][self.index()]
    }
}

/// The six rotation orders with three distinct axes, the ones BVH files use.
pub const TAIT_BRYAN_ORDERS: [[Axis; 3]; 6] = [
    [Axis::X, Axis::Y, Axis::Z],
    [Axis::X, Axis::Z, Axis::Y],
    [Axis::Y, Axis::X, Axis::Z],
    [Axis::Y, Axis::Z, Axis::X],
    [Axis::Z, Axis::X, Axis::Y],
    [Axis::Z, Axis::Y, Axis::X],
];

/// A 3×3 matrix, row-major: `m[row][col]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mat3(pub [[f64; 3]; 3]);

impl Mat3 {
    pub const IDENTITY: Mat3 = Mat3([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]);

    /// Rotation by `angle` radians about a coordinate axis.
    pub fn about_axis(axis: Axis, angle: f64) -> Mat3 {
        let (s, c) = angle.sin_cos();
        match axis {
            Axis::X => Mat3([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]]),
            Axis::Y => Mat3([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]]),
            Axis::Z => Mat3([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]),
        }
    }

    pub fn from_columns(a: Vec3, b: Vec3, c: Vec3) -> Mat3 {
        Mat3([[a.0[0], b.0[0], c.0[0]], [a.0[1], b.0[1], c.0[1]], [a.0[2], b.0[2], c.0[2]]])
    }
    pub fn column(&self, c: usize) -> Vec3 {
        Vec3([self.0[0][c], self.0[1][c], self.0[2][c]])
    }
    pub fn transpose(&self) -> Mat3 {
        let m = &self.0;
        Mat3([[m[0][0], m[1][0], m[2][0]], [m[0][1], m[1][1], m[2][1]], [m[0][2], m[1][2], m[2][2]]])
    }
    pub fn mul_vec(&self, v: Vec3) -> Vec3 {
        let m = &self.0;
        Vec3([
            m[0][0] * v.0[0] + m[0][1] * v.0[1] + m[0][2] * v.0[2],
            m[1][0] * v.0[0] + m[1][1] * v.0[1] + m[1][2] * v.0[2],
            m[2][0] * v.0[0] + m[2][1] * v.0[1] + m[2][2] * v.0[2],
        ])
    }
    pub fn max_abs_diff(&self, o: &Mat3) -> f64 {
        let mut d: f64 = 0.0;
        for r in 0..3 {
            for c in 0..3 {
                d = d.max((self.0[r][c] - o.0[r][c]).abs());
            }
        }
        d
    }

    /// The continuous 6-D form: the first two columns, `[c0.x, c0.y, c0.z, c1.x, c1.y, c1.z]`.
    pub fn to_6d(&self) -> [f64; 6] {
        let m = &self.0;
        [m[0][0], m[1][0], m[2][0], m[0][1], m[1][1], m[2][1]]
    }

    /// The rotation nearest a 6-D vector, by Gram-Schmidt on its two columns. Any input gives a
    /// proper rotation; degenerate inputs (zero or parallel columns) fall back to identity axes.
    pub fn from_6d(v: &[f64; 6]) -> Mat3 {
        let a = Vec3([v[0], v[1], v[2]]);
        let b = Vec3([v[3], v[4], v[5]]);
        let c0 = a.normalized().unwrap_or(Vec3::X);
        let c1 = (b - c0 * c0.dot(b)).normalized().or_else(|| (Vec3::Y - c0 * c0.y()).normalized()).unwrap_or(Vec3::Z);
        Mat3::from_columns(c0, c1, c0.cross(c1))
    }

    /// Euler angles (radians) such that `R = R_{order[0]}(a0) R_{order[1]}(a1) R_{order[2]}(a2)`.
    /// Only Tait-Bryan orders (three distinct axes) are meaningful; the BVH reader rejects others.
    pub fn to_euler(&self, order: [Axis; 3]) -> [f64; 3] {
        let (a, b, c) = (order[0].index(), order[1].index(), order[2].index());
        // +1 for cyclic orders (XYZ, YZX, ZXY), -1 for the others.
        let s = if (b + 3 - a) % 3 == 1 { 1.0 } else { -1.0 };
        let m = &self.0;
        let sb = (s * m[a][c]).clamp(-1.0, 1.0);
        let beta = sb.asin();
        if sb.abs() < 1.0 - 1e-12 {
            let alpha = (-s * m[b][c]).atan2(m[c][c]);
            let gamma = (-s * m[a][b]).atan2(m[a][a]);
            [alpha, beta, gamma]
        } else {
            // Gimbal lock: only a0 + a2 (or a0 - a2) is defined; put it all in a0.
            let alpha = (s * m[c][b]).atan2(m[b][b]);
            [alpha, beta, 0.0]
        }
    }

    pub fn from_euler(order: [Axis; 3], angles: [f64; 3]) -> Mat3 {
        Mat3::about_axis(order[0], angles[0])
            * Mat3::about_axis(order[1], angles[1])
            * Mat3::about_axis(order[2], angles[2])
    }
}

impl Mul for Mat3 {
    type Output = Mat3;
    fn mul(self, o: Mat3) -> Mat3 {
        let mut r = [[0.0; 3]; 3];
        for (i, row) in r.iter_mut().enumerate() {
            for (j, cell) in row.iter_mut().enumerate() {
                *cell = (0..3).map(|k| self.0[i][k] * o.0[k][j]).sum();
            }
        }
        Mat3(r)
    }
}

/// A unit quaternion `w + xi + yj + zk` (Hamilton product).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quat {
    pub w: f64,
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

impl Quat {
    pub const IDENTITY: Quat = Quat { w: 1.0, x: 0.0, y: 0.0, z: 0.0 };

    pub fn from_axis_angle(axis: Vec3, angle: f64) -> Quat {
        let a = axis.normalized().unwrap_or(Vec3::X);
        let (s, c) = (angle * 0.5).sin_cos();
        Quat { w: c, x: a.0[0] * s, y: a.0[1] * s, z: a.0[2] * s }
    }

    pub fn dot(self, o: Quat) -> f64 {
        self.w * o.w + self.x * o.x + self.y * o.y + self.z * o.z
    }
    pub fn conjugate(self) -> Quat {
        Quat { w: self.w, x: -self.x, y: -self.y, z: -self.z }
    }
    pub fn normalized(self) -> Quat {
        let n = self.dot(self).sqrt();
        if n < 1e-12 {
            Quat::IDENTITY
        } else {
            Quat { w: self.w / n, x: self.x / n, y: self.y / n, z: self.z / n }
        }
    }
    pub fn rotate(self, v: Vec3) -> Vec3 {
        self.to_mat3().mul_vec(v)
    }

    /// Rotation matrix of a unit quaternion.
    pub fn to_mat3(self) -> Mat3 {
        let Quat { w, x, y, z } = self;
        Mat3([
            [1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - w * z), 2.0 * (x * z + w * y)],
            [2.0 * (x * y + w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - w * x)],
            [2.0 * (x * z - w * y), 2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y)],
        ])
    }

    /// The quaternion of a rotation matrix (Shepperd's method: stable for every rotation).
    pub fn from_mat3(m: &Mat3) -> Quat {
        let m = &m.0;
        let trace = m[0][0] + m[1][1] + m[2][2];
        let q = if trace > 0.0 {
            let s = (trace + 1.0).sqrt() * 2.0;
            Quat { w: 0.25 * s, x: (m[2][1] - m[1][2]) / s, y: (m[0][2] - m[2][0]) / s, z: (m[1][0] - m[0][1]) / s }
        } else if m[0][0] > m[1][1] && m[0][0] > m[2][2] {
            let s = (1.0 + m[0][0] - m[1][1] - m[2][2]).sqrt() * 2.0;
            Quat { w: (m[2][1] - m[1][2]) / s, x: 0.25 * s, y: (m[0][1] + m[1][0]) / s, z: (m[0][2] + m[2][0]) / s }
        } else if m[1][1] > m[2][2] {
            let s = (1.0 + m[1][1] - m[0][0] - m[2][2]).sqrt() * 2.0;
            Quat { w: (m[0][2] - m[2][0]) / s, x: (m[0][1] + m[1][0]) / s, y: 0.25 * s, z: (m[1][2] + m[2][1]) / s }
        } else {
            let s = (1.0 + m[2][2] - m[0][0] - m[1][1]).sqrt() * 2.0;
            Quat { w: (m[1][0] - m[0][1]) / s, x: (m[0][2] + m[2][0]) / s, y: (m[1][2] + m[2][1]) / s, z: 0.25 * s }
        };
        q.normalized()
    }

    pub fn from_euler(order: [Axis; 3], angles: [f64; 3]) -> Quat {
        let axis = |a: Axis| [Vec3::X, Vec3::Y, Vec3::Z][a.index()];
        Quat::from_axis_angle(axis(order[0]), angles[0])
            * Quat::from_axis_angle(axis(order[1]), angles[1])
            * Quat::from_axis_angle(axis(order[2]), angles[2])
    }

    pub fn to_euler(self, order: [Axis; 3]) -> [f64; 3] {
        self.to_mat3().to_euler(order)
    }

    /// Spherical interpolation along the shorter arc.
    pub fn slerp(self, o: Quat, t: f64) -> Quat {
        let mut d = self.dot(o);
        let o = if d < 0.0 {
            d = -d;
            Quat { w: -o.w, x: -o.x, y: -o.y, z: -o.z }
        } else {
            o
        };
        if d > 0.9995 {
            let lerp = |a: f64, b: f64| a + (b - a) * t;
            return Quat { w: lerp(self.w, o.w), x: lerp(self.x, o.x), y: lerp(self.y, o.y), z: lerp(self.z, o.z) }
                .normalized();
        }
        let theta = d.acos();
        let (a, b) = (((1.0 - t) * theta).sin() / theta.sin(), (t * theta).sin() / theta.sin());
        Quat { w: a * self.w + b * o.w, x: a * self.x + b * o.x, y: a * self.y + b * o.y, z: a * self.z + b * o.z }
    }

    /// The angle (radians, in [0, π]) of the rotation taking `self` to `o`.
    pub fn angle_to(self, o: Quat) -> f64 {
        // atan2 of the relative rotation's parts: accurate near zero, unlike acos of the dot.
        let d = self.conjugate() * o;
        let v = (d.x * d.x + d.y * d.y + d.z * d.z).sqrt();
        2.0 * v.atan2(d.w.abs())
    }
}

impl Mul for Quat {
    type Output = Quat;
    fn mul(self, o: Quat) -> Quat {
        Quat {
            w: self.w * o.w - self.x * o.x - self.y * o.y - self.z * o.z,
            x: self.w * o.x + self.x * o.w + self.y * o.z - self.z * o.y,
            y: self.w * o.y - self.x * o.z + self.y * o.w + self.z * o.x,
            z: self.w * o.z + self.x * o.y - self.y * o.x + self.z * o.w,
        }
    }
}

/// Wraps an angle to (−π, π].
pub fn wrap_angle(a: f64) -> f64 {
    let two_pi = std::f64::consts::TAU;
    let mut r = a.rem_euclid(two_pi);
    if r > std::f64::consts::PI {
        r -= two_pi;
    }
    r
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    const ORDERS: [[Axis; 3]; 6] = TAIT_BRYAN_ORDERS;

    #[test]
    fn known_rotations_move_known_vectors() {
        let r = Mat3::about_axis(Axis::Z, FRAC_PI_2);
        let v = r.mul_vec(Vec3::X);
        assert!((v - Vec3::Y).norm() < 1e-12, "{v:?}");
        let q = Quat::from_axis_angle(Vec3::Y, FRAC_PI_2);
        let v = q.rotate(Vec3::Z);
        assert!((v - Vec3::X).norm() < 1e-12, "{v:?}");
    }

    #[test]
    fn euler_round_trips_in_every_order() {
        let samples = [[0.3, -0.7, 1.1], [2.5, 1.2, -2.9], [-0.1, 0.0, 0.05], [1.0, FRAC_PI_2, 0.4]];
        for order in ORDERS {
            for a in samples {
                let m = Mat3::from_euler(order, a);
                let back = m.to_euler(order);
                let m2 = Mat3::from_euler(order, back);
                assert!(m.max_abs_diff(&m2) < 1e-9, "{order:?} {a:?} -> {back:?}");
                // Quaternion path agrees with the matrix path.
                let q = Quat::from_euler(order, a);
                assert!(q.to_mat3().max_abs_diff(&m) < 1e-12);
                if (a[1].abs() - FRAC_PI_2).abs() > 1e-6 {
                    for k in 0..3 {
                        assert!((wrap_angle(back[k] - a[k])).abs() < 1e-9, "{order:?} {a:?} -> {back:?}");
                    }
                }
            }
        }
    }

    #[test]
    fn quaternion_matrix_and_6d_round_trip() {
        for order in ORDERS {
            let q = Quat::from_euler(order, [0.9, -2.2, 0.4]);
            let m = q.to_mat3();
            let q2 = Quat::from_mat3(&m);
            assert!(q.angle_to(q2) < 1e-9);
            let m6 = Mat3::from_6d(&m.to_6d());
            assert!(m.max_abs_diff(&m6) < 1e-12);
        }
        // 180° rotations take Shepperd's other branches.
        for axis in [Vec3::X, Vec3::Y, Vec3::Z, Vec3::new(1.0, 1.0, 0.0)] {
            let q = Quat::from_axis_angle(axis, std::f64::consts::PI);
            assert!(q.angle_to(Quat::from_mat3(&q.to_mat3())) < 1e-9);
        }
    }

    #[test]
    fn six_d_projects_noisy_input_to_a_rotation() {
        let m = Mat3::from_6d(&[1.0, 0.1, 0.0, 0.2, 2.0, 0.1]);
        let mtm = m.transpose() * m;
        assert!(mtm.max_abs_diff(&Mat3::IDENTITY) < 1e-12);
        let det = m.column(0).cross(m.column(1)).dot(m.column(2));
        assert!((det - 1.0).abs() < 1e-12);
        // Degenerate input still gives a rotation.
        let m = Mat3::from_6d(&[0.0; 6]);
        assert!((m.transpose() * m).max_abs_diff(&Mat3::IDENTITY) < 1e-12);
    }

    #[test]
    fn slerp_hits_ends_and_midpoint() {
        let a = Quat::IDENTITY;
        let b = Quat::from_axis_angle(Vec3::Z, 1.0);
        assert!(a.slerp(b, 0.0).angle_to(a) < 1e-12);
        assert!(a.slerp(b, 1.0).angle_to(b) < 1e-9);
        let mid = a.slerp(b, 0.5);
        assert!(mid.angle_to(Quat::from_axis_angle(Vec3::Z, 0.5)) < 1e-9);
        // Takes the short way even when the second quaternion is on the other hemisphere.
        let neg_b = Quat { w: -b.w, x: -b.x, y: -b.y, z: -b.z };
        assert!(a.slerp(neg_b, 0.5).angle_to(mid) < 1e-9);
    }

    #[test]
    fn wrap_angle_stays_in_range() {
        for a in [-10.0, -std::f64::consts::PI, 0.0, 3.2, 7.0, 100.0] {
            let w = wrap_angle(a);
            assert!(w > -std::f64::consts::PI - 1e-12 && w <= std::f64::consts::PI + 1e-12);
            assert!(
                ((a - w) / std::f64::consts::TAU).fract().abs() < 1e-9
                    || ((a - w) / std::f64::consts::TAU).fract().abs() > 1.0 - 1e-9
            );
        }
    }
}
