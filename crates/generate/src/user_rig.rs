//! A user's rig other than the model's: clips are retargeted onto the model's skeleton to be
//! restyled, and the result back onto the user's skeleton, hierarchy, channels and frame time.

use std::path::Path;

use crate::error::{GenerateError, Result};
use stylemotion_motion::resample::resample_to_frames;
use stylemotion_motion::retarget::{first_frame, read_map_file, Pose, Retargeter, Rig, RigMap};
use stylemotion_motion::{Motion, Skeleton};

use crate::Loaded;

/// The two-way bridge between a user's rig and the model's.
pub struct UserRig {
    user: Rig,
    model: Rig,
    into_model: Retargeter,
    out_of_model: Retargeter,
}

impl UserRig {
    /// The bridge for `clip`'s skeleton; its joints are matched by `map_file` where given, else by
    /// a built-in map or the guess. `clip`'s first frame stands in for a rest pose that is no
    /// standing body.
    pub fn new(loaded: &Loaded, clip: &Motion, map_file: Option<&Path>) -> Result<UserRig> {
        let sk = &clip.skeleton;
        let map = match map_file {
            Some(path) => read_map_file(path, sk).map_err(|e| e.to_string()),
            None => RigMap::find(sk).map_err(|e| format!("{e}; a rig map file can name the joints")),
        }
        .map_err(|e| {
            GenerateError::Input(format!(
                "the input's skeleton is not the model's, and its rig cannot be mapped onto it: {e}"
            ))
        })?;
        let user = Rig::new(sk, map, first_frame(clip)).map_err(GenerateError::rig("the input's rig"))?;
        let model = model_rig(loaded)?;
        let into_model = Retargeter::new(&user, &model).map_err(GenerateError::rig("onto the model's rig"))?;
        let out_of_model = Retargeter::new(&model, &user).map_err(GenerateError::rig("onto the input's rig"))?;
        Ok(UserRig { user, model, into_model, out_of_model })
    }

    /// What was matched, for the user to check.
    pub fn report(&self) -> String {
        format!(
            "the input's rig ({} joints): {}\n  the model's rig: {}",
            self.user.skeleton.len(),
            self.user.map.report(&self.user.skeleton),
            self.model.map.report(&self.model.skeleton).lines().next().unwrap_or_default()
        )
    }

    /// `clip` on the model's skeleton, at the clip's own frame rate.
    pub fn to_model(&self, clip: &Motion) -> Result<Motion> {
        self.into_model.retarget(clip, None).map_err(GenerateError::rig("onto the model's rig"))
    }

    /// `motion` (on the model's skeleton) on the user's rig, frame for frame with `input`, the
    /// user's clip it was made from: its frame time and frame count, and the motion of the joints
    /// the model does not have (fingers, helper joints).
    pub fn from_model(&self, motion: &Motion, input: &Motion) -> Result<Motion> {
        let timed = resample_to_frames(motion, input.fps(), input.frames());
        self.out_of_model.retarget(&timed, Some(input)).map_err(GenerateError::rig("onto the input's rig"))
    }

    /// `motion` (on the model's skeleton) on the user's rig at the model's frame rate, the joints
    /// the model does not have held in their reference pose: for generated clips, which have no
    /// input to take them from.
    pub fn onto_rig(&self, motion: &Motion) -> Result<Motion> {
        self.out_of_model.retarget(motion, None).map_err(GenerateError::rig("onto the input's rig"))
    }

    /// Which of the user's joints plays which role.
    pub fn user_map(&self) -> &RigMap {
        &self.user.map
    }

    pub fn skeleton(&self) -> &Skeleton {
        &self.user.skeleton
    }
}

/// The model's skeleton as a retargeting rig: its fixed pose (the first frame of the clip the rig
/// was read from) stands in for Bandai-Namco's rest pose, which is no standing body.
fn model_rig(loaded: &Loaded) -> Result<Rig> {
    let sk = &loaded.rig.skeleton;
    let map = RigMap::find(sk).map_err(GenerateError::rig("the model's rig"))?;
    let pose = Pose {
        rotations: loaded.rig.fixed_rotations.clone(),
        translations: sk.joints.iter().map(|j| j.offset).collect(),
    };
    Rig::new(sk, map, Some(pose)).map_err(GenerateError::rig("the model's rig"))
}
