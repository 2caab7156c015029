//! Carrying a clip from one rig to another: each joint that plays a role on both rigs takes the
//! world rotation of its counterpart, corrected by the fixed rotation between the two rigs'
//! reference poses; the root path is scaled by the ratio of the legs.

use super::maps::RigMap;
use super::reference::{reference_pose, stands, Pose, Reference};
use super::roles::Role;
use crate::error::RigError;
use crate::geom::{Quat, Vec3};
use crate::kinematics::world_transforms;
use crate::motion::Motion;
use crate::skeleton::Skeleton;

/// A rig ready to be retargeted from or to: its skeleton, role map and reference pose.
#[derive(Clone, Debug)]
pub struct Rig {
    pub skeleton: Skeleton,
    pub map: RigMap,
    /// The pose it stands in (its rest pose, or a frame of its motion when the rest pose is no
    /// standing body); joints above the pelvis hold it.
    pub standing: Pose,
    pub reference: Reference,
}

impl Rig {
    /// The rig of `skeleton` with its role map. `frame` is a pose of the rig's own motion, used
    /// when the rest pose is not a standing body (as Bandai-Namco's, whose bones all lie along X).
    pub fn new(skeleton: &Skeleton, map: RigMap, frame: Option<Pose>) -> Result<Rig, RigError> {
        if let Some(role) = map.map.missing_required().first() {
            return Err(format!("no joint plays {}", role.name()).into());
        }
        let rest = Pose::rest(skeleton);
        let standing = if stands(skeleton, &map.map, &rest) {
            rest
        } else {
            match frame {
                Some(f) if stands(skeleton, &map.map, &f) => f,
                _ => {
                    return Err("neither the rest pose nor the clip's first frame is a standing body \
                                (feet below the hips, head above them)"
                        .into())
                }
            }
        };
        let reference = reference_pose(skeleton, &map.map, &standing)?;
        Ok(Rig { skeleton: skeleton.clone(), map, standing, reference })
    }

    /// [`Rig::new`] with the map found for the skeleton ([`RigMap::find`]) and the first frame of
    /// `motion` as the fallback standing pose.
    pub fn of_motion(motion: &Motion) -> Result<Rig, RigError> {
        let map = RigMap::find(&motion.skeleton)?;
        Rig::new(&motion.skeleton, map, first_frame(motion))
    }

    fn pelvis(&self) -> usize {
        self.map.map.get(Role::Hips).expect("a rig maps its hips")
    }
}

/// The first frame of a clip as a pose.
pub fn first_frame(motion: &Motion) -> Option<Pose> {
    (motion.frames() > 0).then(|| Pose {
        rotations: motion.frame_rotations(0).to_vec(),
        translations: motion.frame_translations(0).to_vec(),
    })
}

/// The correspondence from one rig to another.
pub struct Retargeter {
    source: Rig,
    target: Rig,
    /// For every target joint: its source joint and the rotation that follows the source's world
    /// rotation, for the joints that play a role on both rigs.
    from_source: Vec<Option<(usize, Quat)>>,
    /// Target units per source unit.
    scale: f64,
}

impl Retargeter {
    pub fn new(source: &Rig, target: &Rig) -> Result<Retargeter, RigError> {
        let from_source = (0..target.skeleton.len())
            .map(|j| {
                let role = target.map.map.role_of(j)?;
                let s = source.map.map.get(role)?;
                // In the reference pose the two joints match: target = source · correction.
                Some((s, source.reference.world[s].conjugate() * target.reference.world[j]))
            })
            .collect();
        let (a, b) = (source.reference.leg_length, target.reference.leg_length);
        if !(a > 0.0 && b > 0.0) {
            return Err(RigError::new("a rig's legs have no length"));
        }
        Ok(Retargeter { source: source.clone(), target: target.clone(), from_source, scale: b / a })
    }

    /// Target units per source unit (the ratio of the legs).
    pub fn scale(&self) -> f64 {
        self.scale
    }

    /// `motion` (on the source rig) on the target rig, frame for frame. Joints that play no role
    /// on the source take their local rotation and translation from `base` (a clip on the target
    /// rig with as many frames, such as the clip that was retargeted in), else their reference
    /// pose; joints above the target's pelvis hold its standing pose.
    pub fn retarget(&self, motion: &Motion, base: Option<&Motion>) -> Result<Motion, RigError> {
        if !motion.skeleton.same_topology(&self.source.skeleton) {
            return Err(RigError::new("the clip is not on the rig it is retargeted from"));
        }
        let frames = motion.frames();
        if let Some(b) = base {
            if !b.skeleton.same_topology(&self.target.skeleton) || b.frames() != frames {
                return Err(format!(
                    "the base clip has {} frames on its rig, the retargeted clip {frames}",
                    b.frames()
                )
                .into());
            }
        }
        let (sk, n_src) = (&self.target.skeleton, self.source.skeleton.len());
        let n = sk.len();
        let (src_rot, src_pos) = world_transforms(motion);
        let (pelvis, src_pelvis) = (self.target.pelvis(), self.source.pelvis());
        let above_pelvis: Vec<bool> = (0..n).map(|j| j != pelvis && sk.ancestors(pelvis).contains(&j)).collect();
        let carrier = position_carrier(sk, pelvis).or(Some(pelvis));
        let mut out = Motion::rest(sk, frames, motion.frame_time);
        let mut world_rot = vec![Quat::IDENTITY; n];
        let mut world_pos = vec![Vec3::ZERO; n];
        for f in 0..frames {
            for (j, joint) in sk.joints.iter().enumerate() {
                let (parent_rot, parent_pos) = match joint.parent {
                    Some(p) => (world_rot[p], world_pos[p]),
                    None => (Quat::IDENTITY, Vec3::ZERO),
                };
                let (own_rot, own_trans) = match base {
                    Some(b) => (b.rotation(f, j), b.translation(f, j)),
                    None if above_pelvis[j] => {
                        (self.target.standing.rotations[j], self.target.standing.translations[j])
                    }
                    None => (self.target.reference.local[j], self.target.standing.translations[j]),
                };
                let rot = match self.from_source[j] {
                    Some((s, correction)) => src_rot[f * n_src + s] * correction,
                    None => parent_rot * own_rot,
                };
                let trans = if j == pelvis && carrier == Some(pelvis) {
                    let p = src_pos[f * n_src + src_pelvis] * self.scale;
                    parent_rot.conjugate().rotate(p - parent_pos)
                } else {
                    own_trans
                };
                world_rot[j] = rot;
                world_pos[j] = parent_pos + parent_rot.rotate(trans);
                out.rotations[f * n + j] = parent_rot.conjugate() * rot;
                out.translations[f * n + j] = trans;
            }
            // A pelvis without position channels is moved by the joint above it that has them.
            if let Some(a) = carrier.filter(|&a| a != pelvis) {
                let shift = src_pos[f * n_src + src_pelvis] * self.scale - world_pos[pelvis];
                let above = sk.joints[a].parent.map_or(Quat::IDENTITY, |p| world_rot[p]);
                out.translations[f * n + a] = out.translations[f * n + a] + above.conjugate().rotate(shift);
            }
        }
        Ok(out)
    }
}

/// The joint whose position channels carry the pelvis's world position: the pelvis itself, else
/// its nearest ancestor with position channels (`None` when no joint above it has any).
fn position_carrier(sk: &Skeleton, pelvis: usize) -> Option<usize> {
    sk.ancestors(pelvis).into_iter().find(|&j| sk.joints[j].has_position())
}
