//! The reference skeleton of a dataset, with what the representation needs to know about it.

use stylemotion_motion::bvh::{parse_bvh, to_bvh_string};
use stylemotion_motion::{Bvh, KeyJoints, Motion, Quat, Skeleton, Vec3};

use crate::error::DataError;

/// A skeleton prepared for encoding and decoding.
///
/// Its offsets are the *bone translations* of a clip (a joint with position channels that hold
/// still, as on Bandai-Namco where every joint has them, keeps the held value). The joints above
/// the pelvis (Bandai-Namco's `joint_Root`) are folded into the pelvis's world transform and hold
/// their first-frame pose when decoding.
#[derive(Clone, Debug)]
pub struct Rig {
    pub skeleton: Skeleton,
    pub keys: KeyJoints,
    /// Joints whose local rotation is a feature: the pelvis and its descendants with rotation
    /// channels, in skeleton order. The pelvis comes first.
    pub animated: Vec<usize>,
    /// Local rotation of every joint in the first frame: the pose of joints that are not animated.
    pub fixed_rotations: Vec<Quat>,
    pub units_per_metre: f64,
}

impl Rig {
    /// The rig of a clip, with the skeleton's scale in units per metre (estimated from the legs
    /// when `None`: an adult's hip-to-ankle length is taken as 0.8 m).
    pub fn from_motion(motion: &Motion, units_per_metre: Option<f64>) -> Result<Rig, DataError> {
        let sk = &motion.skeleton;
        if motion.frames() == 0 {
            return Err(DataError::Clip("the clip has no frames".into()));
        }
        let keys = sk.key_joints()?;
        let mut skeleton = sk.clone();
        for (j, joint) in skeleton.joints.iter_mut().enumerate() {
            joint.offset = motion.translation(0, j);
        }
        let fixed_rotations = motion.frame_rotations(0).to_vec();
        let mut animated: Vec<usize> = (0..sk.len())
            .filter(|&j| j != keys.pelvis && sk.ancestors(j).contains(&keys.pelvis) && sk.joints[j].has_rotation())
            .collect();
        animated.insert(0, keys.pelvis);
        let units_per_metre = units_per_metre.unwrap_or_else(|| skeleton.estimate_units_per_metre(&keys));
        Ok(Rig { skeleton, keys, animated, fixed_rotations, units_per_metre })
    }

    pub fn rotation_channels(&self) -> usize {
        6 * self.animated.len()
    }

    /// The rig as BVH text (one rest frame), to store it in prepared datasets and model files.
    pub fn to_bvh_text(&self) -> String {
        let mut m = Motion::rest(&self.skeleton, 1, 1.0 / 30.0);
        m.rotations.copy_from_slice(&self.fixed_rotations);
        to_bvh_string(&m.to_bvh())
    }

    pub fn from_bvh_text(text: &str, units_per_metre: f64) -> Result<Rig, DataError> {
        let bvh: Bvh = parse_bvh(text, std::path::Path::new("<stored rig>"))?;
        Rig::from_motion(&Motion::from_bvh(&bvh), Some(units_per_metre))
    }

    /// World rotation and position of the pelvis's parent in the fixed pose (identity at the root).
    pub fn above_pelvis(&self) -> (Quat, Vec3) {
        let mut rot = Quat::IDENTITY;
        let mut pos = Vec3::ZERO;
        let Some(parent) = self.skeleton.joints[self.keys.pelvis].parent else {
            return (rot, pos);
        };
        let mut chain = self.skeleton.ancestors(parent);
        chain.reverse();
        for j in chain {
            pos = pos + rot.rotate(self.skeleton.joints[j].offset);
            rot = rot * self.fixed_rotations[j];
        }
        (rot, pos)
    }
}
