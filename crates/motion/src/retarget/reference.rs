//! The reference pose: every rig brought to the same T-pose (Y up, facing +Z, the body's left
//! towards +X), so that a joint's rotation on one rig can be carried to the joint that plays its
//! role on another.
//!
//! Rigs differ in their rest poses (T-pose, A-pose, or, as Bandai-Namco's, a rest pose that is no
//! pose at all, every bone along its joint's X axis) and in their joints' local frames. Each rig
//! starts from a pose in which it *stands*: its rest pose when that is a standing body, else a
//! frame of its own motion. That pose's body is turned to face +Z, and each limb and spine bone is
//! turned onto its reference direction by the smallest rotation, so that the twist about the bone
//! stays the one the rig has when it stands, the natural one for the rig's own frames.

use super::roles::{Role, RoleMap};
use crate::error::RigError;
use crate::geom::{Mat3, Quat, Vec3};
use crate::kinematics::forward_frame;
use crate::skeleton::Side::{Left, Right};
use crate::skeleton::Skeleton;

/// A rig in the reference pose.
#[derive(Clone, Debug)]
pub struct Reference {
    /// World rotation of every joint in the reference pose.
    pub world: Vec<Quat>,
    /// Local rotation of every joint in the reference pose.
    pub local: Vec<Quat>,
    /// Hip-to-ankle length (knee included), in the rig's units: what the root path is scaled by.
    pub leg_length: f64,
}

/// A pose of a rig: local rotations and translations of every joint.
#[derive(Clone, Debug)]
pub struct Pose {
    pub rotations: Vec<Quat>,
    pub translations: Vec<Vec3>,
}

impl Pose {
    /// The rest pose: identity rotations, the offsets as translations.
    pub fn rest(skeleton: &Skeleton) -> Pose {
        Pose {
            rotations: vec![Quat::IDENTITY; skeleton.len()],
            translations: skeleton.joints.iter().map(|j| j.offset).collect(),
        }
    }

    fn world(&self, skeleton: &Skeleton) -> (Vec<Quat>, Vec<Vec3>) {
        let n = skeleton.len();
        let (mut rot, mut pos) = (vec![Quat::IDENTITY; n], vec![Vec3::ZERO; n]);
        forward_frame(skeleton, &self.rotations, &self.translations, &mut rot, &mut pos);
        (rot, pos)
    }
}

/// Whether `pose` is a standing body: the feet well below the hips and the head well above them.
pub fn stands(skeleton: &Skeleton, map: &RoleMap, pose: &Pose) -> bool {
    let (_, pos) = pose.world(skeleton);
    let Ok(turn) = body_turn(map, &pos) else { return false };
    let j = |r: Role| map.get(r).expect("required roles are mapped");
    let leg = leg_length(map, &pos);
    let height = |r: Role| turn.rotate(pos[j(r)] - pos[j(Role::Hips)]).y();
    leg > 0.0
        && [Role::Foot(Left), Role::Foot(Right)].iter().all(|&f| height(f) < -0.6 * leg)
        && height(Role::Head) > 0.3 * leg
}

/// The rig brought to the reference pose from `standing`, a pose in which it stands.
pub fn reference_pose(skeleton: &Skeleton, map: &RoleMap, standing: &Pose) -> Result<Reference, RigError> {
    let (world, pos) = standing.world(skeleton);
    let turn = body_turn(map, &pos)?;
    let mut reference = vec![Quat::IDENTITY; skeleton.len()];
    for (j, joint) in skeleton.joints.iter().enumerate() {
        let kept = match joint.parent {
            // Joints that are not turned onto a direction keep their local rotation of `standing`.
            Some(p) => reference[p] * world[p].conjugate() * world[j],
            None => turn * world[j],
        };
        reference[j] = match map.role_of(j).and_then(|r| bone_direction(r, j, map, &pos).map(|d| (r, d))) {
            Some((role, bone)) => {
                let target = role.reference_direction().expect("roles with a chain have a direction");
                arc(turn.rotate(bone), target) * turn * world[j]
            }
            None => kept,
        };
    }
    let local = skeleton
        .joints
        .iter()
        .enumerate()
        .map(|(j, joint)| match joint.parent {
            Some(p) => reference[p].conjugate() * reference[j],
            None => reference[j],
        })
        .collect();
    Ok(Reference { world: reference, local, leg_length: leg_length(map, &pos) })
}

/// The direction of the bone of `joint` (playing `role`): towards the nearest joint further down
/// its chain that the rig has, when that is not on top of it.
fn bone_direction(role: Role, joint: usize, map: &RoleMap, pos: &[Vec3]) -> Option<Vec3> {
    let next = role.chain_below().iter().find_map(|&r| map.get(r))?;
    (pos[next] - pos[joint]).normalized()
}

/// The rotation that turns the whole body to stand up along +Y and face +Z: its up is hips to
/// head, its left from the right hip and shoulder to the left ones.
fn body_turn(map: &RoleMap, pos: &[Vec3]) -> Result<Quat, RigError> {
    let p = |r: Role| map.get(r).map(|j| pos[j]).ok_or_else(|| format!("no joint plays {}", r.name()));
    let up = (p(Role::Head)? - p(Role::Hips)?).normalized().ok_or("the head is on the hips")?;
    let across =
        (p(Role::UpperLeg(Left))? - p(Role::UpperLeg(Right))?) + (p(Role::UpperArm(Left))? - p(Role::UpperArm(Right))?);
    let left = (across - up * across.dot(up)).normalized().ok_or("the body has no left and right")?;
    let forward = left.cross(up);
    // Rows are the body's axes: the matrix takes them to X, Y and Z.
    Ok(Quat::from_mat3(&Mat3([left.0, up.0, forward.0])))
}

/// Hip-to-knee plus knee-to-ankle length, averaged over both legs.
fn leg_length(map: &RoleMap, pos: &[Vec3]) -> f64 {
    let side = |up: Role, low: Role, foot: Role| -> f64 {
        match (map.get(up), map.get(low), map.get(foot)) {
            (Some(a), Some(b), Some(c)) => (pos[b] - pos[a]).norm() + (pos[c] - pos[b]).norm(),
            _ => 0.0,
        }
    };
    0.5 * (side(Role::UpperLeg(Left), Role::LowerLeg(Left), Role::Foot(Left))
        + side(Role::UpperLeg(Right), Role::LowerLeg(Right), Role::Foot(Right)))
}

/// The smallest rotation taking direction `from` to direction `to` (both unit vectors). Opposite
/// directions turn about any axis perpendicular to them.
pub fn arc(from: Vec3, to: Vec3) -> Quat {
    let axis = from.cross(to);
    let (sin, cos) = (axis.norm(), from.dot(to));
    if sin < 1e-12 && cos < 0.0 {
        let other = if from.x().abs() < 0.9 { Vec3::X } else { Vec3::Y };
        return Quat::from_axis_angle(from.cross(other), std::f64::consts::PI);
    }
    Quat::from_axis_angle(axis, sin.atan2(cos))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arc_turns_one_direction_onto_the_other() {
        let cases = [(Vec3::X, Vec3::Y), (Vec3::Y, Vec3::Y), (Vec3::X, -Vec3::X), (Vec3::new(0.6, 0.8, 0.0), -Vec3::Z)];
        for (a, b) in cases {
            let r = arc(a, b).rotate(a);
            assert!((r - b).norm() < 1e-12, "{a:?} -> {b:?} gave {r:?}");
        }
        // The smallest rotation leaves the axis perpendicular to both directions alone.
        assert!((arc(Vec3::X, Vec3::Y).rotate(Vec3::Z) - Vec3::Z).norm() < 1e-12);
    }

    #[test]
    fn a_t_pose_rig_is_its_own_reference_and_a_scrambled_rest_pose_does_not_stand() {
        use crate::retarget::fixtures::{bandai_namco_like, bandai_namco_like_standing};
        use crate::retarget::maps::RigMap;
        // The synthetic humanoid's bones lie along the reference directions already.
        let sk = crate::synthetic::humanoid([crate::Axis::Z, crate::Axis::X, crate::Axis::Y]);
        let map = RigMap::find(&sk).unwrap().map;
        let rest = Pose::rest(&sk);
        assert!(stands(&sk, &map, &rest));
        let reference = reference_pose(&sk, &map, &rest).unwrap();
        for (j, q) in reference.world.iter().enumerate() {
            assert!(q.angle_to(Quat::IDENTITY) < 1e-9, "{} turned in its own T-pose", sk.joints[j].name);
        }
        let bn = bandai_namco_like();
        let bn_map = RigMap::find(&bn).unwrap().map;
        assert!(!stands(&bn, &bn_map, &Pose::rest(&bn)), "every bone along X is no standing pose");
        assert!(stands(&bn, &bn_map, &bandai_namco_like_standing()));
    }
}
