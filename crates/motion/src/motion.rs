//! A clip as local joint transforms per frame: the form that kinematics, resampling, mirroring and
//! the learned representation work on.

use crate::bvh::Bvh;
use crate::geom::{Quat, Vec3};
use crate::skeleton::{Channel, Skeleton};

/// Local rotation and translation of every joint in every frame.
///
/// A joint's translation is its `OFFSET` unless it has position channels, which replace the
/// offset (the convention of Blender's and three.js's importers); an axis without a channel keeps
/// the offset's value.
#[derive(Clone, Debug, PartialEq)]
pub struct Motion {
    pub skeleton: Skeleton,
    pub frame_time: f64,
    /// Frame-major: `rotations[frame * joints + joint]`.
    pub rotations: Vec<Quat>,
    pub translations: Vec<Vec3>,
}

impl Motion {
    pub fn frames(&self) -> usize {
        self.rotations.len() / self.skeleton.len().max(1)
    }

    pub fn fps(&self) -> f64 {
        1.0 / self.frame_time
    }

    pub fn duration_s(&self) -> f64 {
        self.frames() as f64 * self.frame_time
    }

    pub fn rotation(&self, frame: usize, joint: usize) -> Quat {
        self.rotations[frame * self.skeleton.len() + joint]
    }

    pub fn translation(&self, frame: usize, joint: usize) -> Vec3 {
        self.translations[frame * self.skeleton.len() + joint]
    }

    pub fn frame_rotations(&self, frame: usize) -> &[Quat] {
        let n = self.skeleton.len();
        &self.rotations[frame * n..(frame + 1) * n]
    }

    pub fn frame_translations(&self, frame: usize) -> &[Vec3] {
        let n = self.skeleton.len();
        &self.translations[frame * n..(frame + 1) * n]
    }

    pub fn from_bvh(bvh: &Bvh) -> Motion {
        let sk = &bvh.skeleton;
        let n = sk.len();
        let mut rotations = Vec::with_capacity(bvh.frames * n);
        let mut translations = Vec::with_capacity(bvh.frames * n);
        for f in 0..bvh.frames {
            let mut values = bvh.frame(f).iter();
            for joint in &sk.joints {
                let mut t = joint.offset;
                let mut r = Quat::IDENTITY;
                for ch in &joint.channels {
                    let v = *values.next().expect("Bvh rows hold one value per channel");
                    match ch {
                        Channel::Position(a) => t.0[a.index()] = v,
                        Channel::Rotation(a) => {
                            let axis = [Vec3::X, Vec3::Y, Vec3::Z][a.index()];
                            r = r * Quat::from_axis_angle(axis, v.to_radians());
                        }
                    }
                }
                rotations.push(r);
                translations.push(t);
            }
        }
        Motion { skeleton: sk.clone(), frame_time: bvh.frame_time, rotations, translations }
    }

    /// Back to channel values in the skeleton's own layout and rotation orders.
    pub fn to_bvh(&self) -> Bvh {
        let sk = &self.skeleton;
        let frames = self.frames();
        let mut values = Vec::with_capacity(frames * sk.channel_count());
        for f in 0..frames {
            for (j, joint) in sk.joints.iter().enumerate() {
                let t = self.translation(f, j);
                let euler = joint.rotation_order().map(|order| (order, self.rotation(f, j).to_euler(order)));
                let mut rot_i = 0;
                for ch in &joint.channels {
                    match ch {
                        Channel::Position(a) => values.push(t.0[a.index()]),
                        Channel::Rotation(_) => {
                            let (_, angles) = euler.expect("joints with rotation channels have three of them");
                            values.push(angles[rot_i].to_degrees());
                            rot_i += 1;
                        }
                    }
                }
            }
        }
        Bvh { skeleton: sk.clone(), frame_time: self.frame_time, frames, values }
    }

    /// A motion of `frames` frames in the rest pose (identity rotations, offsets as translations).
    pub fn rest(skeleton: &Skeleton, frames: usize, frame_time: f64) -> Motion {
        let n = skeleton.len();
        let mut translations = Vec::with_capacity(frames * n);
        for _ in 0..frames {
            translations.extend(skeleton.joints.iter().map(|j| j.offset));
        }
        Motion { skeleton: skeleton.clone(), frame_time, rotations: vec![Quat::IDENTITY; frames * n], translations }
    }

    /// The frames `start..end` as a new motion.
    pub fn slice(&self, start: usize, end: usize) -> Motion {
        let n = self.skeleton.len();
        Motion {
            skeleton: self.skeleton.clone(),
            frame_time: self.frame_time,
            rotations: self.rotations[start * n..end * n].to_vec(),
            translations: self.translations[start * n..end * n].to_vec(),
        }
    }

    /// Largest rotation angle (radians) between the same joint in two motions of equal shape.
    pub fn max_rotation_difference(&self, other: &Motion) -> f64 {
        self.rotations.iter().zip(&other.rotations).map(|(a, b)| a.angle_to(*b)).fold(0.0, f64::max)
    }
}
