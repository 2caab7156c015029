//! Geometric losses on x̂0 through differentiable forward kinematics (the MDM/EDGE form): joint
//! positions, joint velocities, joint accelerations, and foot velocity where the data's contacts
//! are on, squared and as a norm; and the log of each joint's mean speed, acceleration and jerk
//! over the window.
//!
//! Positions are in metres, in each frame's heading frame: the pelvis stands at (0, h, 0) with
//! its heading-relative rotation, as the representation stores it (docs/data.md). A foot's
//! velocity from frame t to t+1, in frame t's heading frame, needs no integration of the path:
//! `v = (vx, 0, vz)_t + R_y(ω_t) q_{t+1} − q_t`, where q is the foot in its frame's heading frame
//! and (vx, vz, ω) are the root channels of frame t.
//!
//! The model crate knows nothing of skeletons: [`Body`] is the skeleton in the model's channel
//! layout, built by the training crate from the dataset's rig.

use burn::prelude::*;
use serde::{Deserialize, Serialize};

/// How a joint's local rotation is given.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum JointRotation {
    /// The k-th 6-D block of the rotation channels.
    Channels(usize),
    /// A constant rotation matrix, row-major (joints that are not animated).
    Fixed([f32; 9]),
}

/// One joint of the pelvis's subtree.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BodyJoint {
    /// Index of the parent in [`Body::joints`]; `None` only for the pelvis (the first).
    pub parent: Option<usize>,
    /// Offset from the parent, in the parent's frame, in metres.
    pub offset: [f32; 3],
    pub rotation: JointRotation,
}

/// The skeleton as differentiable forward kinematics needs it, with the normalisation of the
/// rotation and root channels.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Body {
    /// Parents before children; the pelvis first.
    pub joints: Vec<BodyJoint>,
    /// Left ankle, left toe, right ankle, right toe (indices into `joints`), in the order of
    /// the contact channels.
    pub feet: [usize; 4],
    pub rot_mean: Vec<f32>,
    pub rot_std: Vec<f32>,
    /// Mean and std of the root channels (vx, vz, ω, height), in skeleton units.
    pub root_mean: [f32; 4],
    pub root_std: [f32; 4],
    /// Metres per skeleton unit (root translation and height).
    pub metres_per_unit: f32,
    /// Frames per second of the prepared clips: the dynamics term's floors are per second.
    pub frames_per_second: f32,
}

impl Body {
    /// A stand-in skeleton for benchmarks and tests on synthetic batches: one joint per 6-D block
    /// of `n_rot` channels, each 10 cm up its parent's y axis, the last four joints as feet, unit
    /// statistics and centimetre units. Real training builds its body from the dataset's rig.
    pub fn chain(n_rot: usize) -> Body {
        let n = (n_rot / 6).max(1);
        let joints = (0..n)
            .map(|k| BodyJoint {
                parent: k.checked_sub(1),
                offset: if k == 0 { [0.0; 3] } else { [0.0, 0.1, 0.0] },
                rotation: JointRotation::Channels(k),
            })
            .collect();
        Body {
            joints,
            feet: std::array::from_fn(|i| n.saturating_sub(4 - i).min(n - 1)),
            rot_mean: vec![0.0; n_rot],
            rot_std: vec![1.0; n_rot],
            root_mean: [0.0; 4],
            root_std: [1.0; 4],
            metres_per_unit: 0.01,
            frames_per_second: 30.0,
        }
    }
}

/// Joint positions `[B, T, J, 3]` (metres, heading frame) of normalised rotations
/// `rot [B, n_rot, T]` and normalised root channels `root [B, 4, T]` (only the height is read).
pub fn joint_positions(body: &Body, rot: Tensor<3>, root: Tensor<3>) -> Tensor<4> {
    let device = rot.device();
    let [b, n_rot, frames] = rot.dims();
    let n = b * frames;
    let channel_row = |v: &[f32]| Tensor::<1>::from_floats(v, &device).reshape([1, v.len(), 1]);
    let rot = rot * channel_row(&body.rot_std) + channel_row(&body.rot_mean);
    // [B, n_rot, T] → [N = B·T, blocks, 6].
    let six = rot.swap_dims(1, 2).reshape([n, n_rot / 6, 6]);
    let height = denormalised_root(body, root, 3).reshape([n, 1]) * body.metres_per_unit;

    let mut world_rot: Vec<Tensor<3>> = Vec::with_capacity(body.joints.len());
    let mut world_pos: Vec<Tensor<2>> = Vec::with_capacity(body.joints.len());
    for joint in &body.joints {
        let local = match &joint.rotation {
            JointRotation::Channels(k) => rotation_from_6d(six.clone().narrow(1, *k, 1).reshape([n, 6])),
            JointRotation::Fixed(m) => {
                Tensor::<1>::from_floats(m.as_slice(), &device).reshape([1, 3, 3]).expand([n, 3, 3])
            }
        };
        match joint.parent {
            None => {
                let zeros = Tensor::<2>::zeros([n, 1], &device);
                world_pos.push(Tensor::cat(vec![zeros.clone(), height.clone(), zeros], 1));
                world_rot.push(local);
            }
            Some(p) => {
                let offset = Tensor::<1>::from_floats(joint.offset.as_slice(), &device).reshape([1, 1, 3]);
                let moved = (world_rot[p].clone() * offset).sum_dim(2).reshape([n, 3]);
                world_pos.push(world_pos[p].clone() + moved);
                world_rot.push(world_rot[p].clone().matmul(local));
            }
        }
    }
    Tensor::stack::<3>(world_pos, 1).reshape([b, frames, body.joints.len(), 3])
}

/// Root channel `c` of `root [B, 4, T]` in skeleton units, `[B, T]`.
fn denormalised_root(body: &Body, root: Tensor<3>, c: usize) -> Tensor<2> {
    let [b, _, frames] = root.dims();
    root.narrow(1, c, 1).reshape([b, frames]) * body.root_std[c] + body.root_mean[c]
}

/// Gram-Schmidt of the two columns of each 6-D row, `[N, 6]` → rotation matrices `[N, 3, 3]`
/// (`m[n, i, j]` = row i, column j), as `Mat3::from_6d` does for one.
pub fn rotation_from_6d(six: Tensor<2>) -> Tensor<3> {
    let n = six.dims()[0];
    let unit = |v: Tensor<2>| v.clone() / (v.square().sum_dim(1) + 1e-12).sqrt();
    let c0 = unit(six.clone().narrow(1, 0, 3));
    let b = six.narrow(1, 3, 3);
    let c1 = unit(b.clone() - c0.clone() * (c0.clone() * b).sum_dim(1));
    let c2 = cross(c0.clone(), c1.clone());
    Tensor::stack::<3>(vec![c0, c1, c2], 2).reshape([n, 3, 3])
}

fn cross(a: Tensor<2>, b: Tensor<2>) -> Tensor<2> {
    let at = |v: &Tensor<2>, i: usize| v.clone().narrow(1, i, 1);
    let x = at(&a, 1) * at(&b, 2) - at(&a, 2) * at(&b, 1);
    let y = at(&a, 2) * at(&b, 0) - at(&a, 0) * at(&b, 2);
    let z = at(&a, 0) * at(&b, 1) - at(&a, 1) * at(&b, 0);
    Tensor::cat(vec![x, y, z], 1)
}

/// Per-sample mean over all but the first axis of a `[B, …]` tensor.
fn per_sample_mean<const D: usize>(x: Tensor<D>) -> Tensor<1> {
    let b = x.dims()[0];
    x.reshape([b as i64, -1]).mean_dim(1).reshape([b])
}

/// First difference over frames of `[B, T, J, 3]`.
fn frame_difference(p: Tensor<4>) -> Tensor<4> {
    let t = p.dims()[1];
    p.clone().narrow(1, 1, t - 1) - p.narrow(1, 0, t - 1)
}

/// Below this error (metres per frame, 0.3 mm/s) the planted-feet norm turns quadratic, so that it
/// has a gradient at zero.
const PLANTED_SOFTENING: f32 = 1e-5;

/// A window's mean speed, acceleration or jerk counts from this floor (m/s, m/s², m/s³), as
/// the dynamics FID's features do (`stylemotion_eval::metrics::dynamics_features`): a joint that
/// stands still is not asked for the log of nothing.
const DYNAMICS_FLOOR: f32 = 1e-3;

/// Below this (metres per frame, squared) a difference's norm turns quadratic, so that a joint
/// at rest has a gradient.
const NORM_SOFTENING: f32 = 1e-12;

/// Per window and joint, the log of the mean norm of the first, second and third differences
/// over frames (speed, acceleration, jerk, per second), `[B, 3, J]`.
fn dynamics_logs(p: Tensor<4>, fps: f32) -> Tensor<3> {
    let [b, _, joints, _] = p.dims();
    let mut logs = Vec::with_capacity(3);
    let device = p.device();
    let mut d = p;
    for order in 1..=3 {
        if d.dims()[1] < 2 {
            // A window too short for this order has none: both sides sit on the floor.
            logs.push(Tensor::<3>::full([b, 1, joints], DYNAMICS_FLOOR.ln(), &device));
            continue;
        }
        d = frame_difference(d);
        let norm = (d.clone().square().sum_dim(3) + NORM_SOFTENING).sqrt();
        let mean = norm.mean_dim(1).reshape([b, 1, joints]) * fps.powi(order);
        logs.push((mean + DYNAMICS_FLOOR).log());
    }
    Tensor::cat(logs, 1)
}

/// The six geometric terms of one batch, each per sample `[B]` (element means).
pub struct GeometricLosses {
    /// ‖P̂ − P‖² over joints and frames.
    pub position: Tensor<1>,
    /// ‖ΔP̂ − ΔP‖² (velocities per frame).
    pub velocity: Tensor<1>,
    /// ‖Δ²P̂ − Δ²P‖² (accelerations per frame²): what reaches the hands' jerk, which the
    /// rotation-space acceleration term leaves, since a small rotation error near the root swings
    /// the whole arm.
    pub acceleration: Tensor<1>,
    /// ‖v̂_foot · f‖² over the four foot joints, f the data's contacts at frame t.
    pub foot: Tensor<1>,
    /// ‖v̂_foot − v_foot‖ · f (metres per frame, not squared): a square's gradient fades with the
    /// error, so a standing foot that wanders a few millimetres a frame is all but free under
    /// [`GeometricLosses::foot`]; the norm pushes on it as hard as on a large slide. Against the
    /// data's foot velocity rather than zero, so that a walking foot's roll on and off the floor
    /// within a contact is not pushed still.
    pub planted: Tensor<1>,
    /// (log m̂ − log m)² per joint of each window's mean speed, acceleration and jerk m (per
    /// second, from a floor of 1 mm/s^k), the statistics the dynamics FID compares: the squared
    /// terms above reward a blurred x̂0 where the data is uncertain, which leaves joints' jerk
    /// below real; a magnitude asks for the data's liveliness without asking where it goes.
    pub dynamics: Tensor<1>,
}

/// The geometric terms of predicted rotations `rot_hat` against the data's `rot`: the root
/// `fk_root` (normalised; the predicted or the data's, as `FkRoot` chooses) sets their
/// height and carries the feet's path; the data's `contacts [B, 4, T]` are in {0, 1}.
pub fn geometric_losses(
    body: &Body,
    rot_hat: Tensor<3>,
    rot: Tensor<3>,
    root: Tensor<3>,
    fk_root: Tensor<3>,
    contacts: Tensor<3>,
) -> GeometricLosses {
    let p_hat = joint_positions(body, rot_hat, fk_root.clone());
    let p = joint_positions(body, rot, root.clone()).detach();
    let position = per_sample_mean((p_hat.clone() - p.clone()).square());
    let fps = body.frames_per_second;
    let dynamics = per_sample_mean((dynamics_logs(p_hat.clone(), fps) - dynamics_logs(p.clone(), fps)).square());
    let (v_hat, v) = (frame_difference(p_hat.clone()), frame_difference(p.clone()));
    let velocity = per_sample_mean((v_hat.clone() - v.clone()).square());
    let acceleration = per_sample_mean((frame_difference(v_hat) - frame_difference(v)).square());
    let foot_hat = foot_velocities(body, p_hat, fk_root);
    let on = mask(contacts);
    let foot = per_sample_mean(foot_hat.clone().square() * on.clone());
    let error = (foot_hat - foot_velocities(body, p, root)).square().sum_dim(3);
    let softened = (error + PLANTED_SOFTENING * PLANTED_SOFTENING).sqrt() - PLANTED_SOFTENING;
    let planted = per_sample_mean(softened * on);
    GeometricLosses { position, velocity, acceleration, foot, planted, dynamics }
}

/// Foot velocities `[B, T−1, 4, 3]` (metres per frame, frame t's heading frame) from positions
/// `[B, T, J, 3]` and the root channels.
fn foot_velocities(body: &Body, positions: Tensor<4>, root: Tensor<3>) -> Tensor<4> {
    let [b, frames, _, _] = positions.dims();
    let device = positions.device();
    let feet: Vec<i64> = body.feet.iter().map(|&j| j as i64).collect();
    let q = positions.select(2, Tensor::<1, Int>::from_ints(feet.as_slice(), &device)); // [B, T, 4, 3]
    let (q_now, q_next) = (q.clone().narrow(1, 0, frames - 1), q.narrow(1, 1, frames - 1));
    let step = |c: usize, scale: f32| {
        (denormalised_root(body, root.clone(), c).narrow(1, 0, frames - 1) * scale).reshape([b, frames - 1, 1])
    };
    let (vx, vz, omega) = (step(0, body.metres_per_unit), step(1, body.metres_per_unit), step(2, 1.0));
    let (cos, sin) = (omega.clone().cos(), omega.sin());
    let axis = |v: &Tensor<4>, i: usize| v.clone().narrow(3, i, 1).reshape([b, frames - 1, 4]);
    let (x, y, z) = (axis(&q_next, 0), axis(&q_next, 1), axis(&q_next, 2));
    let turned_x = cos.clone() * x.clone() + sin.clone() * z.clone();
    let turned_z = cos * z - sin * x;
    let vel_x = vx + turned_x - axis(&q_now, 0);
    let vel_y = y - axis(&q_now, 1);
    let vel_z = vz + turned_z - axis(&q_now, 2);
    Tensor::stack::<4>(vec![vel_x, vel_y, vel_z], 3)
}

/// Contacts `[B, 4, T]` → the mask of frames 0..T−1, `[B, T−1, 4, 1]`.
fn mask(contacts: Tensor<3>) -> Tensor<4> {
    let [b, feet, frames] = contacts.dims();
    contacts.narrow(2, 0, frames - 1).swap_dims(1, 2).reshape([b, frames - 1, feet, 1])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testutil::{assert_close, floats, plain, t3};

    /// A pelvis with one child 1 m up its y axis and a grandchild 0.5 m along x; identity stats.
    fn chain() -> Body {
        Body {
            joints: vec![
                BodyJoint { parent: None, offset: [0.0; 3], rotation: JointRotation::Channels(0) },
                BodyJoint { parent: Some(0), offset: [0.0, 1.0, 0.0], rotation: JointRotation::Channels(1) },
                BodyJoint {
                    parent: Some(1),
                    offset: [0.5, 0.0, 0.0],
                    rotation: JointRotation::Fixed([1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]),
                },
            ],
            feet: [2, 2, 1, 1],
            rot_mean: vec![0.0; 12],
            rot_std: vec![1.0; 12],
            root_mean: [0.0; 4],
            root_std: [1.0; 4],
            metres_per_unit: 0.01,
            frames_per_second: 30.0,
        }
    }

    /// Root channels `[1, 4, 4]` that stand still in the plane at these four heights (units).
    fn heights(h: [f32; 4], d: &Device) -> Tensor<3> {
        t3(&[[0.0; 12].as_slice(), &h].concat(), [1, 4, 4], d)
    }

    /// 6-D of a rotation by `a` about z: columns (cos, sin, 0) and (−sin, cos, 0).
    fn about_z(a: f32) -> [f32; 6] {
        [a.cos(), a.sin(), 0.0, -a.sin(), a.cos(), 0.0]
    }

    /// `[1, 12, frames]` channels for per-frame (pelvis angle, child angle) about z.
    fn clip(angles: &[(f32, f32)], d: &Device) -> Tensor<3> {
        let frames = angles.len();
        let mut v = vec![0.0; 12 * frames];
        for (f, &(a, b)) in angles.iter().enumerate() {
            for (i, x) in about_z(a).iter().chain(about_z(b).iter()).enumerate() {
                v[i * frames + f] = *x;
            }
        }
        t3(&v, [1, 12, frames], d)
    }

    #[test]
    fn positions_follow_the_chain_by_hand() {
        let d = plain();
        let half_pi = std::f32::consts::FRAC_PI_2;
        // Frame 0: rest. Frame 1: pelvis turned 90° about z: the child goes to −x, the grandchild's
        // offset (x) turns to +y. Height 100 units = 1 m.
        let rot = clip(&[(0.0, 0.0), (half_pi, 0.0)], &d);
        let root = t3(&[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 100.0, 100.0], [1, 4, 2], &d);
        let p = floats(joint_positions(&chain(), rot, root));
        #[rustfmt::skip]
        let want = [
            0.0, 1.0, 0.0,   0.0, 2.0, 0.0,   0.5, 2.0, 0.0,
            0.0, 1.0, 0.0,  -1.0, 1.0, 0.0,  -1.0, 1.5, 0.0,
        ];
        assert_close(&p, &want, 1e-5);
    }

    #[test]
    fn six_d_of_a_scaled_rotation_orthonormalises() {
        let d = plain();
        let six = Tensor::<2>::from_floats([[2.0, 0.0, 0.0, 0.3, 3.0, 0.0]], &d);
        assert_close(&floats(rotation_from_6d(six)), &[1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0], 1e-6);
    }

    #[test]
    fn a_planted_foot_has_no_velocity_and_a_dragged_one_has() {
        let d = plain();
        // Standing still (no root motion): every term is 0 against itself.
        let rot = clip(&[(0.1, 0.2), (0.1, 0.2), (0.1, 0.2)], &d);
        let root = Tensor::<3>::zeros([1, 4, 3], &d);
        let contacts = Tensor::<3>::ones([1, 4, 3], &d);
        let l = geometric_losses(&chain(), rot.clone(), rot.clone(), root.clone(), root.clone(), contacts.clone());
        assert_close(&floats(l.position), &[0.0], 1e-10);
        assert_close(&floats(l.foot), &[0.0], 1e-10);
        // The root moves 3 cm forward per frame while the pose holds: every foot slides 3 cm/frame,
        // and the foot term is the mean of v² over (frames, feet, xyz) = 0.03² / 3.
        let moving = t3(&[0.0, 0.0, 0.0, 3.0, 3.0, 3.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0], [1, 4, 3], &d);
        let l = geometric_losses(&chain(), rot.clone(), rot.clone(), root.clone(), moving.clone(), contacts.clone());
        assert_close(&floats(l.foot), &[0.03 * 0.03 / 3.0], 1e-9);
        // The planted-feet norm is the slide itself, 3 cm per frame on every (frame, foot), less
        // its softening.
        assert_close(&floats(l.planted), &[(0.03f32.powi(2) + 1e-10).sqrt() - 1e-5], 1e-7);
        // It measures against the data's own foot velocity: where the data slides as well, nothing.
        let l = geometric_losses(&chain(), rot.clone(), rot.clone(), moving.clone(), moving.clone(), contacts);
        assert_close(&floats(l.planted), &[0.0], 1e-9);
        assert_close(&floats(l.foot), &[0.03 * 0.03 / 3.0], 1e-9);
        // No contact, no foot term.
        let free = Tensor::<3>::zeros([1, 4, 3], &d);
        let l = geometric_losses(&chain(), rot.clone(), rot, root, moving, free);
        assert_close(&floats(l.foot), &[0.0], 0.0);
        assert_close(&floats(l.planted), &[0.0], 0.0);
    }

    #[test]
    fn velocity_and_acceleration_terms_of_a_lift_by_hand() {
        let d = plain();
        // The pose holds and the predicted pelvis rises by t² units (1 cm) at frame t: every joint's
        // per-frame velocity is off by 1, 3, 5 cm and its acceleration by 2, 2 cm, along y only.
        let rot = clip(&[(0.1, 0.2); 4], &d);
        // Zeros serve as the data's root (standing still) and as its contacts (none).
        let still = Tensor::<3>::zeros([1, 4, 4], &d);
        let lifted = heights([0.0, 1.0, 4.0, 9.0], &d);
        let l = geometric_losses(&chain(), rot.clone(), rot.clone(), still.clone(), lifted, still.clone());
        let cm2 = 0.01f32 * 0.01;
        assert_close(&floats(l.velocity), &[cm2 * (1.0 + 9.0 + 25.0) / 3.0 / 3.0], 1e-9);
        assert_close(&floats(l.acceleration), &[cm2 * 4.0 / 3.0], 1e-9);
        // A rise at constant speed has no acceleration error.
        let steady = heights([0.0, 1.0, 2.0, 3.0], &d);
        let l = geometric_losses(&chain(), rot.clone(), rot, still.clone(), steady, still);
        assert_close(&floats(l.acceleration), &[0.0], 1e-10);
        assert_close(&floats(l.velocity), &[cm2 / 3.0], 1e-9);
    }

    #[test]
    fn dynamics_term_of_a_steady_rise_by_hand() {
        let d = plain();
        // The predicted pelvis rises 1 unit (1 cm) a frame, the data's stands still: every joint's
        // mean speed is 0.3 m/s against (nearly) none; neither accelerates nor jerks.
        let rot = clip(&[(0.1, 0.2); 4], &d);
        let still = Tensor::<3>::zeros([1, 4, 4], &d);
        let steady = heights([0.0, 1.0, 2.0, 3.0], &d);
        let l = geometric_losses(&chain(), rot.clone(), rot.clone(), still.clone(), steady.clone(), still.clone());
        let log_speed = |per_frame_sq: f32| ((per_frame_sq + NORM_SOFTENING).sqrt() * 30.0 + DYNAMICS_FLOOR).ln();
        let speed_gap = log_speed(1e-4) - log_speed(0.0);
        // Mean over (speed, acceleration, jerk) × 3 joints; only the speeds differ.
        assert_close(&floats(l.dynamics), &[speed_gap * speed_gap / 3.0], 1e-4);
        // Against itself, nothing; and a window moving at the data's pace but elsewhere costs
        // nothing either: the term sees magnitudes, not paths.
        let l = geometric_losses(&chain(), rot.clone(), rot.clone(), steady.clone(), steady.clone(), still.clone());
        assert_close(&floats(l.dynamics), &[0.0], 1e-10);
        let sinking = heights([3.0, 2.0, 1.0, 0.0], &d);
        let l = geometric_losses(&chain(), rot.clone(), rot, steady, sinking, still);
        assert_close(&floats(l.dynamics), &[0.0], 1e-6);
        assert!(floats(l.position)[0] > 0.0);
    }

    #[test]
    fn turning_in_place_keeps_a_foot_on_the_axis_still() {
        let d = plain();
        // The root turns by ω = 0.3 rad per frame while the pose (in the heading frame) holds: a
        // foot on the vertical axis (joint 1 at rest stands straight above the pelvis) does not move,
        // one off the axis does.
        let rot = clip(&[(0.0, 0.0), (0.0, 0.0)], &d);
        let root = t3(&[0.0, 0.0, 0.0, 0.0, 0.3, 0.3, 0.0, 0.0], [1, 4, 2], &d);
        let positions = joint_positions(&chain(), rot, root.clone());
        let v = floats(foot_velocities(&chain(), positions, root).square());
        // Feet [2, 2, 1, 1]: joint 2 sits 0.5 m off the axis: |v|² = (2·0.5·sin(0.15))².
        let chord = (2.0 * 0.5 * 0.15f32.sin()).powi(2);
        let per_foot: Vec<f32> = v.chunks(3).map(|c| c.iter().sum()).collect();
        assert_close(&per_foot, &[chord, chord, 0.0, 0.0], 1e-6);
    }

    /// The sum of the five terms is differentiated correctly through Gram-Schmidt, the chain of
    /// rotations and the feet's turn: autodiff against central differences, element by element.
    #[test]
    fn gradients_match_central_finite_differences() {
        let d = crate::testutil::autodiff();
        let mut body = Body::chain(18);
        body.joints[2].offset = [0.05, 0.1, -0.03];
        body.rot_std = (0..18).map(|i| 0.5 + 0.05 * i as f32).collect();
        body.rot_mean = (0..18).map(|i| if i % 6 == 0 || i % 6 == 4 { 1.0 } else { 0.0 }).collect();
        body.feet = [1, 2, 2, 1];
        let frames = 5;
        let wave = |n: usize, a: f32, b: f32| -> Vec<f32> { (0..n).map(|i| ((i as f32) * a + b).sin()).collect() };
        let x: Vec<f32> = wave(18 * frames, 0.7, 0.3).iter().map(|v| v * 0.4).collect();
        let data = t3(&wave(18 * frames, 1.3, 0.1).iter().map(|v| v * 0.3).collect::<Vec<_>>(), [1, 18, frames], &d);
        let root = t3(&wave(4 * frames, 0.9, 0.5), [1, 4, frames], &d);
        let contacts = t3(&[1.0, 1.0, 0.0, 1.0, 0.0].repeat(4), [1, 4, frames], &d);
        let loss = |x: Tensor<3>| {
            let g = geometric_losses(&body, x, data.clone(), root.clone(), root.clone(), contacts.clone());
            (g.position
                + g.velocity * 10.0
                + g.acceleration * 10.0
                + g.foot * 10.0
                + g.planted * 0.1
                + g.dynamics * 0.1)
                .sum()
        };
        let leaf = t3(&x, [1, 18, frames], &d).require_grad();
        let grads = loss(leaf.clone()).backward();
        let analytic = floats(leaf.grad(&grads).expect("a gradient for the input"));
        let h = 1e-2;
        for i in [0usize, 7, 23, 31, 44, 58, 66, 89] {
            let at = |delta: f32| {
                let mut v = x.clone();
                v[i] += delta;
                loss(t3(&v, [1, 18, frames], &d)).into_scalar::<f32>() as f64
            };
            let numeric = (at(h) - at(-h)) / (2.0 * h as f64);
            let a = analytic[i] as f64;
            assert!(
                (a - numeric).abs() <= 2e-2 * numeric.abs().max(1e-3),
                "element {i}: analytic {a}, numeric {numeric}"
            );
        }
    }
}
