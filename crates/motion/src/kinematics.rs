//! Forward kinematics: world rotations and positions of every joint.

use crate::geom::{Quat, Vec3};
use crate::motion::Motion;
use crate::skeleton::Skeleton;

/// World rotations and positions of every joint of one frame, from its local transforms.
/// Joints must be stored parents-first, as a BVH file stores them.
pub fn forward_frame(
    skeleton: &Skeleton,
    local_rot: &[Quat],
    local_trans: &[Vec3],
    world_rot: &mut [Quat],
    world_pos: &mut [Vec3],
) {
    for (j, joint) in skeleton.joints.iter().enumerate() {
        match joint.parent {
            None => {
                world_rot[j] = local_rot[j];
                world_pos[j] = local_trans[j];
            }
            Some(p) => {
                world_rot[j] = world_rot[p] * local_rot[j];
                world_pos[j] = world_pos[p] + world_rot[p].rotate(local_trans[j]);
            }
        }
    }
}

/// World positions of every joint, frame-major (`[frame * joints + joint]`).
pub fn world_positions(motion: &Motion) -> Vec<Vec3> {
    world_transforms(motion).1
}

/// World rotations and positions of every joint, frame-major.
pub fn world_transforms(motion: &Motion) -> (Vec<Quat>, Vec<Vec3>) {
    let n = motion.skeleton.len();
    let frames = motion.frames();
    let mut rot = vec![Quat::IDENTITY; frames * n];
    let mut pos = vec![Vec3::ZERO; frames * n];
    for f in 0..frames {
        let r = f * n..(f + 1) * n;
        let (wr, wp) = (&mut rot[r.clone()], &mut pos[r]);
        forward_frame(&motion.skeleton, motion.frame_rotations(f), motion.frame_translations(f), wr, wp);
    }
    (rot, pos)
}

/// Largest distance between corresponding joints of two equal-shape position arrays.
pub fn max_position_error(a: &[Vec3], b: &[Vec3]) -> f64 {
    a.iter().zip(b).map(|(p, q)| (*p - *q).norm()).fold(0.0, f64::max)
}
