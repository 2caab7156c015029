//! Round-trip checks of the representation: encode → f32 (what training sees) → decode, compared
//! joint by joint in world space.

use stylemotion_motion::contacts::contact_ratio;
use stylemotion_motion::kinematics::world_positions;
use stylemotion_motion::Motion;

use crate::error::DataError;
use crate::representation::{decode, encode, EncodeSettings, CONTACT_CHANNELS};
use crate::rig::Rig;

/// Errors in millimetres, and the share of foot-contact labels that are on.
///
/// The body is the pelvis and every joint below it. Joints above the pelvis (Bandai-Namco's
/// `joint_Root` ground marker) carry no pose: the representation folds them into the pelvis and
/// decoding holds them at their first-frame pose, so they are measured apart, as how far they
/// move in the source.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RoundTrip {
    pub frames: usize,
    /// Largest world-position error of any body joint in any frame.
    pub max_joint_error_mm: f64,
    /// Largest error of a joint relative to the pelvis (the pose, without trajectory drift).
    pub max_pose_error_mm: f64,
    /// Largest pelvis position error: how far the integrated trajectory drifts.
    pub root_drift_mm: f64,
    /// Largest distance a joint above the pelvis moves from its first-frame position in the source.
    pub above_pelvis_motion_mm: f64,
    pub contact_ratio: f64,
}

/// Encodes `motion` with its own rig, rounds the features to f32 and decodes them again.
pub fn round_trip(
    motion: &Motion,
    units_per_metre: Option<f64>,
    settings: &EncodeSettings,
) -> Result<RoundTrip, DataError> {
    let rig = Rig::from_motion(motion, units_per_metre)?;
    let enc = encode(motion, &rig, settings)?;
    let rounded: Vec<f64> = enc.values.iter().map(|&v| v as f32 as f64).collect();
    let decoded = decode(&rounded, &rig, enc.start, motion.fps());
    let (a, b) = (world_positions(motion), world_positions(&decoded));
    let n = rig.skeleton.len();
    let pelvis = rig.keys.pelvis;
    let mm = 1000.0 / rig.units_per_metre;
    let body: Vec<usize> = (0..n).filter(|&j| rig.skeleton.ancestors(j).contains(&pelvis)).collect();
    let above: Vec<usize> = (0..n).filter(|j| !body.contains(j)).collect();
    let (mut joint, mut pose, mut drift, mut above_motion) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for f in 0..enc.frames {
        let (pa, pb) = (a[f * n + pelvis], b[f * n + pelvis]);
        drift = drift.max((pa - pb).norm());
        for &j in &body {
            let (qa, qb) = (a[f * n + j], b[f * n + j]);
            joint = joint.max((qa - qb).norm());
            pose = pose.max(((qa - pa) - (qb - pb)).norm());
        }
        for &j in &above {
            above_motion = above_motion.max((a[f * n + j] - a[j]).norm());
        }
    }
    let w = enc.layout.width();
    let contacts: Vec<Vec<bool>> = (0..enc.frames)
        .map(|f| (0..CONTACT_CHANNELS).map(|k| enc.values[f * w + enc.layout.contact_start() + k] > 0.5).collect())
        .collect();
    Ok(RoundTrip {
        frames: enc.frames,
        max_joint_error_mm: joint * mm,
        max_pose_error_mm: pose * mm,
        root_drift_mm: drift * mm,
        above_pelvis_motion_mm: above_motion * mm,
        contact_ratio: contact_ratio(&contacts),
    })
}
