//! The foot clean-up's inverse kinematics: two-bone IK on each leg to put the ankle on its
//! target, and a turn of the ankle to put the toe on its own.

use crate::geom::{Quat, Vec3};
use crate::motion::Motion;
use crate::skeleton::KeyJoints;

/// Moves each foot joint onto its target in every frame that has one (`targets[k][f]` for
/// `keys.feet[k]`): the ankles by two-bone IK, the toes by turning the ankle.
pub(super) fn pin_feet(motion: &Motion, keys: &KeyJoints, targets: &[Vec<Option<Vec3>>]) -> Motion {
    let mut out = motion.clone();
    for (ankle_k, toe_k) in [(0usize, 1usize), (2, 3)] {
        let (ankle, toe) = (keys.feet[ankle_k], keys.feet[toe_k]);
        for (f, (ankle_goal, toe_goal)) in targets[ankle_k].iter().zip(&targets[toe_k]).enumerate() {
            if let Some(goal) = ankle_goal {
                solve_leg(&mut out, f, ankle, *goal);
            }
            // A rig without toes has its ankle in the toe's place: nothing to aim.
            if let Some(goal) = toe_goal.filter(|_| toe != ankle) {
                aim_joint(&mut out, f, ankle, toe, goal);
            }
        }
    }
    out
}

/// World rotation of every joint's parent chain in one frame, and positions.
fn frame_world(m: &Motion, f: usize) -> (Vec<Quat>, Vec<Vec3>) {
    let n = m.skeleton.len();
    let mut rot = vec![Quat::IDENTITY; n];
    let mut pos = vec![Vec3::ZERO; n];
    crate::kinematics::forward_frame(&m.skeleton, m.frame_rotations(f), m.frame_translations(f), &mut rot, &mut pos);
    (rot, pos)
}

/// The shortest rotation taking direction `a` to direction `b`.
fn rotation_between(a: Vec3, b: Vec3) -> Quat {
    let (Some(a), Some(b)) = (a.normalized(), b.normalized()) else { return Quat::IDENTITY };
    let axis = a.cross(b);
    let s = axis.norm();
    if s < 1e-12 {
        return Quat::IDENTITY;
    }
    Quat::from_axis_angle(axis, s.atan2(a.dot(b)))
}

/// Sets joint `j`'s world rotation in frame `f` to `world`, by changing its local rotation.
fn set_world_rotation(m: &mut Motion, f: usize, j: usize, world: Quat, rot: &[Quat]) {
    let parent = m.skeleton.joints[j].parent.map(|p| rot[p]).unwrap_or(Quat::IDENTITY);
    let n = m.skeleton.len();
    m.rotations[f * n + j] = (parent.conjugate() * world).normalized();
}

/// Two-bone IK: bends the knee so that hip–ankle has the goal's distance, then swings the hip so
/// that the ankle reaches the goal. The ankle's world rotation is kept. Near full extension the
/// reach is softened ([`soft_reach`]), so the knee does not snap straight.
fn solve_leg(m: &mut Motion, f: usize, ankle: usize, goal: Vec3) {
    let Some(knee) = m.skeleton.joints[ankle].parent else { return };
    let Some(hip) = m.skeleton.joints[knee].parent else { return };
    let (rot, pos) = frame_world(m, f);
    let ankle_world = rot[ankle];
    let (h, k, a) = (pos[hip], pos[knee], pos[ankle]);
    let (l1, l2) = ((k - h).norm(), (a - k).norm());
    if l1 < 1e-9 || l2 < 1e-9 {
        return;
    }
    let d = soft_reach((goal - h).norm(), l1 + l2).max((l1 - l2).abs() + 1e-6);
    let current = angle_between(h - k, a - k);
    let wanted = ((l1 * l1 + l2 * l2 - d * d) / (2.0 * l1 * l2)).clamp(-1.0, 1.0).acos();
    // The knee bends in the leg's plane; a straight leg bends about the hip's local X axis.
    let axis = (h - k).cross(a - k).normalized().unwrap_or_else(|| rot[hip].rotate(Vec3::X));
    let bend = Quat::from_axis_angle(axis, wanted - current);
    set_world_rotation(m, f, knee, bend * rot[knee], &rot);
    let (rot, pos) = frame_world(m, f);
    let swing = rotation_between(pos[ankle] - pos[hip], goal - pos[hip]);
    set_world_rotation(m, f, hip, swing * rot[hip], &rot);
    let (rot, _) = frame_world(m, f);
    set_world_rotation(m, f, ankle, ankle_world, &rot);
}

/// Share of the leg's length over which [`soft_reach`] eases into full extension.
const SOFT_REACH: f64 = 0.05;

/// The hip–ankle distance the IK aims for when the goal is `d` from the hip and the leg `length`
/// long: `d` itself up to the last [`SOFT_REACH`] of the length, then an exponential ease that
/// never quite straightens the leg. Near full extension the knee angle changes fastest with the
/// distance (the law of cosines' arc cosine), and a hard clamp there jerks the knee every
/// time a pinned foot's hip passes over it. The ease leaves the ankle short of a goal at full
/// extension by 0.37 of the eased span (1.5 cm on an 80 cm leg).
pub(super) fn soft_reach(d: f64, length: f64) -> f64 {
    let soft = SOFT_REACH * length;
    let start = length - soft;
    if d <= start {
        d
    } else {
        start + soft * (1.0 - (-(d - start) / soft).exp())
    }
}

/// Turns joint `j` so that its child `c` points at `goal`.
fn aim_joint(m: &mut Motion, f: usize, j: usize, c: usize, goal: Vec3) {
    let (rot, pos) = frame_world(m, f);
    let turn = rotation_between(pos[c] - pos[j], goal - pos[j]);
    set_world_rotation(m, f, j, turn * rot[j], &rot);
}

fn angle_between(a: Vec3, b: Vec3) -> f64 {
    a.cross(b).norm().atan2(a.dot(b))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::Axis;
    use crate::kinematics::world_positions;
    use crate::synthetic::{humanoid, wavy_motion};

    #[test]
    fn two_bone_ik_reaches_reachable_goals() {
        let sk = humanoid([Axis::Z, Axis::X, Axis::Y]);
        let keys = sk.key_joints().unwrap();
        let mut m = wavy_motion(&sk, 1, 30.0, 3);
        let ankle = keys.feet[0];
        let before = world_positions(&m)[ankle];
        let goal = before + Vec3::new(6.0, 8.0, -5.0);
        solve_leg(&mut m, 0, ankle, goal);
        let after = world_positions(&m)[ankle];
        assert!((after - goal).norm() < 1e-6, "{:?} vs {:?}", after, goal);
    }

    #[test]
    fn soft_reach_eases_into_full_extension() {
        let length = 80.0;
        let start = length * (1.0 - SOFT_REACH);
        assert_eq!(soft_reach(50.0, length), 50.0);
        assert_eq!(soft_reach(start, length), start);
        // Continuous with slope 1 where the ease begins, increasing, and never straight.
        let h = 1e-6;
        assert!(((soft_reach(start + h, length) - start) / h - 1.0).abs() < 1e-4);
        let mut last = start;
        for k in 1..200 {
            let r = soft_reach(start + k as f64 * 0.1, length);
            assert!(r > last && r < length, "{r}");
            last = r;
        }
    }
}
