//! The learned representation of docs/design.md §3, per frame:
//! `[6-D local rotations of the animated joints | root: vx, vz, ω, height | contacts: 4]`.
//!
//! The pelvis rotation is stored relative to the frame's heading (yaw), so a clip does not depend
//! on which way the actor faces; the root channels are the pelvis's planar velocity in the heading
//! frame, the heading's angular velocity (per frame) and the pelvis height. Integrating them from a
//! start position and heading gives back the world trajectory exactly.

use serde::{Deserialize, Serialize};
use stylemotion_motion::contacts::{foot_contacts, ContactThresholds};
use stylemotion_motion::filter::smooth_vec3;
use stylemotion_motion::geom::wrap_angle;
use stylemotion_motion::kinematics::world_transforms;
use stylemotion_motion::{Mat3, Motion, Quat, Vec3};

use crate::error::DataError;
use crate::rig::Rig;

pub const ROOT_CHANNELS: usize = 4;
pub const CONTACT_CHANNELS: usize = 4;

/// Where a decoded clip starts: planar position and heading (radians about +Y from +Z).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Start {
    pub x: f64,
    pub z: f64,
    pub heading: f64,
}

/// Settings of the encoding that change its output (part of the prepared dataset's cache key).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct EncodeSettings {
    /// Gaussian σ (frames) of the facing direction before its yaw becomes the heading.
    pub heading_sigma: f64,
    pub contacts: ContactThresholds,
}

impl Default for EncodeSettings {
    fn default() -> Self {
        EncodeSettings { heading_sigma: 4.0, contacts: ContactThresholds::default() }
    }
}

/// Channel counts of one frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct FrameLayout {
    pub rotations: usize,
}

impl FrameLayout {
    pub fn of(rig: &Rig) -> FrameLayout {
        FrameLayout { rotations: rig.rotation_channels() }
    }
    pub fn root_start(&self) -> usize {
        self.rotations
    }
    pub fn contact_start(&self) -> usize {
        self.rotations + ROOT_CHANNELS
    }
    pub fn width(&self) -> usize {
        self.rotations + ROOT_CHANNELS + CONTACT_CHANNELS
    }
}

/// A clip in the representation: `frames × layout.width()` values, frame-major.
#[derive(Clone, Debug, PartialEq)]
pub struct Encoded {
    pub layout: FrameLayout,
    pub frames: usize,
    pub values: Vec<f64>,
    pub start: Start,
}

impl Encoded {
    pub fn frame(&self, f: usize) -> &[f64] {
        let w = self.layout.width();
        &self.values[f * w..(f + 1) * w]
    }
}

/// Encodes a clip whose skeleton has the rig's topology (its own bone lengths may differ).
pub fn encode(motion: &Motion, rig: &Rig, settings: &EncodeSettings) -> Result<Encoded, DataError> {
    if !motion.skeleton.same_topology(&rig.skeleton) {
        return Err(DataError::Clip(
            "the clip's skeleton differs from the dataset's (joint names or hierarchy)".into(),
        ));
    }
    let frames = motion.frames();
    if frames < 2 {
        return Err(DataError::Clip(format!("a clip needs at least 2 frames, this one has {frames}")));
    }
    let n = rig.skeleton.len();
    let keys = rig.keys;
    let (world_rot, world_pos) = world_transforms(motion);
    let headings = headings(&world_pos, n, &rig.keys, settings.heading_sigma);
    let contacts = foot_contacts(&world_pos, n, &keys.feet, motion.fps(), rig.units_per_metre, settings.contacts);
    let layout = FrameLayout::of(rig);
    let w = layout.width();
    let mut values = Vec::with_capacity(frames * w);
    for f in 0..frames {
        let heading = Quat::from_axis_angle(Vec3::Y, headings[f]);
        for &j in &rig.animated {
            let r = if j == keys.pelvis { heading.conjugate() * world_rot[f * n + j] } else { motion.rotation(f, j) };
            values.extend(r.to_mat3().to_6d());
        }
        // Velocities look one frame ahead; the last frame repeats the one before.
        let g = f.min(frames - 2);
        let p = world_pos[g * n + keys.pelvis];
        let p_next = world_pos[(g + 1) * n + keys.pelvis];
        let step = Quat::from_axis_angle(Vec3::Y, headings[g]).conjugate().rotate(p_next - p);
        values.extend([
            step.x(),
            step.z(),
            wrap_angle(headings[g + 1] - headings[g]),
            world_pos[f * n + keys.pelvis].y(),
        ]);
        values.extend(contacts[f].iter().map(|&c| if c { 1.0 } else { 0.0 }));
    }
    let p0 = world_pos[keys.pelvis];
    Ok(Encoded { layout, frames, values, start: Start { x: p0.x(), z: p0.z(), heading: headings[0] } })
}

/// The yaw of the body's facing direction in every frame: `across × up`, where `across` points
/// from the right hip and shoulder to the left ones, smoothed over time.
fn headings(world_pos: &[Vec3], n: usize, keys: &stylemotion_motion::KeyJoints, sigma: f64) -> Vec<f64> {
    let frames = world_pos.len() / n;
    let mut last = Vec3::Z;
    let forward: Vec<Vec3> = (0..frames)
        .map(|f| {
            let p = |j: usize| world_pos[f * n + j];
            let across = (p(keys.left_hip) - p(keys.right_hip)) + (p(keys.left_shoulder) - p(keys.right_shoulder));
            let fwd = across.cross(Vec3::Y);
            if let Some(d) = Vec3::new(fwd.x(), 0.0, fwd.z()).normalized() {
                last = d;
            }
            last
        })
        .collect();
    smooth_vec3(&forward, sigma).into_iter().map(|d| d.x().atan2(d.z())).collect()
}

/// Decodes `frames × width` values into a clip on the rig's skeleton, starting at `start`.
/// Rotation channels need not be exact rotations: each 6-D pair is orthonormalised.
pub fn decode(values: &[f64], rig: &Rig, start: Start, fps: f64) -> Motion {
    let layout = FrameLayout::of(rig);
    let w = layout.width();
    let frames = values.len() / w;
    let n = rig.skeleton.len();
    let pelvis = rig.keys.pelvis;
    let (above_rot, above_pos) = rig.above_pelvis();
    let mut motion = Motion::rest(&rig.skeleton, frames, 1.0 / fps);
    let (mut heading, mut pos) = (start.heading, Vec3::new(start.x, 0.0, start.z));
    for f in 0..frames {
        let row = &values[f * w..(f + 1) * w];
        let root = &row[layout.root_start()..layout.root_start() + ROOT_CHANNELS];
        let heading_q = Quat::from_axis_angle(Vec3::Y, heading);
        let rots = &mut motion.rotations[f * n..(f + 1) * n];
        rots.copy_from_slice(&rig.fixed_rotations);
        for (k, &j) in rig.animated.iter().enumerate() {
            let six: [f64; 6] = std::array::from_fn(|i| row[6 * k + i]);
            let r = Quat::from_mat3(&Mat3::from_6d(&six));
            rots[j] = if j == pelvis { above_rot.conjugate() * heading_q * r } else { r };
        }
        let world = Vec3::new(pos.x(), root[3], pos.z());
        motion.translations[f * n + pelvis] = above_rot.conjugate().rotate(world - above_pos);
        pos = pos + heading_q.rotate(Vec3::new(root[0], 0.0, root[1]));
        heading += root[2];
    }
    motion
}

/// Contacts of an encoded frame, thresholded at 0.5.
pub fn frame_contacts(layout: &FrameLayout, row: &[f64]) -> [bool; CONTACT_CHANNELS] {
    std::array::from_fn(|k| row[layout.contact_start() + k] > 0.5)
}

/// Replaces the planar root velocity of `values` (`frames × width` rows, contacts as
/// probabilities) by the one that keeps the feet in contact where they are: from frame `f` to
/// `f + 1` the pelvis moves by the contact feet's mean displacement relative to it, reversed.
/// Each foot joint counts with weight `min(c_f, c_{f+1})`, and the result is blended with the
/// rows' own velocity by the largest of those weights, so frames with no contact keep it. The
/// change is smoothed over time with a Gaussian of `sigma` frames (0: none), so that a leg's
/// one-frame glitch does not shake the whole body. Heading, height and rotations are kept.
pub fn root_from_stance(values: &mut [f64], rig: &Rig, fps: f64, sigma: f64) {
    let layout = FrameLayout::of(rig);
    let w = layout.width();
    let frames = values.len() / w;
    if frames < 2 {
        return;
    }
    let (rs, cs) = (layout.root_start(), layout.contact_start());
    let mut still = values.to_vec();
    for f in 0..frames {
        still[f * w + rs] = 0.0;
        still[f * w + rs + 1] = 0.0;
    }
    // With no planar motion the pelvis stays over the origin: positions are offsets from it.
    let (_, pos) = world_transforms(&decode(&still, rig, Start::default(), fps));
    let n = rig.skeleton.len();
    let mut heading = 0.0;
    let mut change = vec![Vec3::ZERO; frames];
    for f in 0..frames - 1 {
        let (row, next) = (f * w, (f + 1) * w);
        let (mut sum, mut weight, mut most) = (Vec3::ZERO, 0.0, 0.0f64);
        for (k, &j) in rig.keys.feet.iter().enumerate() {
            let c = values[row + cs + k].min(values[next + cs + k]).clamp(0.0, 1.0);
            if c > 0.0 {
                sum = sum + (pos[f * n + j] - pos[(f + 1) * n + j]) * c;
                weight += c;
                most = most.max(c);
            }
        }
        if weight > 0.0 {
            let stance = Quat::from_axis_angle(Vec3::Y, heading).conjugate().rotate(sum * (1.0 / weight));
            let own = Vec3::new(values[row + rs], 0.0, values[row + rs + 1]);
            change[f] = (Vec3::new(stance.x(), 0.0, stance.z()) - own) * most;
        }
        heading += values[row + rs + 2];
    }
    for (f, c) in smooth_vec3(&change, sigma).into_iter().enumerate() {
        values[f * w + rs] += c.x();
        values[f * w + rs + 1] += c.z();
    }
}
