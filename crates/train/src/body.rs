//! The skeleton of a run as the geometric losses need it ([`Body`]): the rig's pelvis subtree with
//! its bone offsets in metres, which joints the rotation channels animate, the feet, and the
//! normalisation of the rotation and root channels.

use crate::error::{Result, RunError};
use stylemotion_data::representation::ROOT_CHANNELS;
use stylemotion_data::rig::Rig;
use stylemotion_data::stats::NormStats;
use stylemotion_data::RunInfo;
use stylemotion_model::{Body, BodyJoint, JointRotation};

/// The body of the run's stored rig and statistics.
pub fn body_of(info: &RunInfo) -> Result<Body> {
    let rig = Rig::from_bvh_text(&info.rig_bvh, info.units_per_metre)
        .map_err(|e| RunError::Mismatch(format!("the run's stored skeleton does not load: {e}")))?;
    Ok(body_from_rig(&rig, &info.stats, info.prepare.fps))
}

/// The pelvis and its descendants in skeleton order (parents first), animated joints reading
/// their 6-D block, the others holding their first-frame rotation.
pub fn body_from_rig(rig: &Rig, stats: &NormStats, fps: f64) -> Body {
    let sk = &rig.skeleton;
    let pelvis = rig.keys.pelvis;
    let members: Vec<usize> = (0..sk.len()).filter(|&j| j == pelvis || sk.ancestors(j).contains(&pelvis)).collect();
    let index = |j: usize| members.iter().position(|&m| m == j).expect("a member of the pelvis subtree");
    let metres_per_unit = 1.0 / rig.units_per_metre;
    let joints = members
        .iter()
        .map(|&j| {
            let o = sk.joints[j].offset;
            BodyJoint {
                parent: if j == pelvis { None } else { sk.joints[j].parent.map(index) },
                offset: [o.x(), o.y(), o.z()].map(|v| (v * metres_per_unit) as f32),
                rotation: match rig.animated.iter().position(|&a| a == j) {
                    Some(k) => JointRotation::Channels(k),
                    None => {
                        let m = rig.fixed_rotations[j].to_mat3().0;
                        JointRotation::Fixed(std::array::from_fn(|i| m[i / 3][i % 3] as f32))
                    }
                },
            }
        })
        .collect();
    let n_rot = rig.rotation_channels();
    let root = |v: &[f32]| -> [f32; ROOT_CHANNELS] { std::array::from_fn(|c| v[n_rot + c]) };
    Body {
        joints,
        feet: rig.keys.feet.map(index),
        rot_mean: stats.mean[..n_rot].to_vec(),
        rot_std: stats.std[..n_rot].to_vec(),
        root_mean: root(&stats.mean),
        root_std: root(&stats.std),
        metres_per_unit: metres_per_unit as f32,
        frames_per_second: fps as f32,
    }
}

#[cfg(test)]
mod tests {
    use burn::prelude::*;
    use stylemotion_data::representation::{decode, encode, EncodeSettings, Start};
    use stylemotion_motion::kinematics::world_positions;
    use stylemotion_motion::synthetic::{humanoid, wavy_motion};
    use stylemotion_motion::{Axis, Quat, Vec3};

    use super::*;

    /// Burn's forward kinematics of the encoded clip equals the motion crate's world positions of
    /// the decoded clip, brought into each frame's heading frame.
    #[test]
    fn differentiable_kinematics_match_the_motion_crate() {
        let motion = wavy_motion(&humanoid([Axis::Z, Axis::X, Axis::Y]), 12, 30.0, 5);
        let rig = Rig::from_motion(&motion, Some(100.0)).unwrap();
        let enc = encode(&motion, &rig, &EncodeSettings::default()).unwrap();
        let (w, frames) = (enc.layout.width(), enc.frames);
        let rows: Vec<f32> = enc.values.iter().map(|&v| v as f32).collect();
        let stats = NormStats::from_rows(rows.chunks(w), w, 4);
        let body = body_from_rig(&rig, &stats, 30.0);

        let mut normalised = rows.clone();
        normalised.chunks_mut(w).for_each(|row| stats.normalise(row));
        let n_rot = enc.layout.rotations;
        let channels = |from: usize, count: usize| -> Tensor<3> {
            let v: Vec<f32> = (from..from + count)
                .flat_map(|c| (0..frames).map(move |f| (c, f)))
                .map(|(c, f)| normalised[f * w + c])
                .collect();
            Tensor::from_data(TensorData::new(v, [1, count, frames]), &Device::flex())
        };
        let p = stylemotion_model::geometric::joint_positions(&body, channels(0, n_rot), channels(n_rot, 4));
        let p: Vec<f32> = p.into_data().try_into_vec::<f32>().unwrap();

        let decoded = decode(&enc.values, &rig, Start::default(), 30.0);
        let world = world_positions(&decoded);
        let n = rig.skeleton.len();
        let members: Vec<usize> =
            (0..n).filter(|&j| j == rig.keys.pelvis || rig.skeleton.ancestors(j).contains(&rig.keys.pelvis)).collect();
        assert_eq!(members.len(), body.joints.len());
        let (mut heading, mut at) = (0.0f64, Vec3::ZERO);
        let mut worst = 0.0f64;
        for f in 0..frames {
            let h = Quat::from_axis_angle(Vec3::Y, heading);
            for (k, &j) in members.iter().enumerate() {
                let local = h.conjugate().rotate(world[f * n + j] - at) * 0.01;
                let ours = &p[(f * members.len() + k) * 3..][..3];
                for (a, b) in [local.x(), local.y(), local.z()].iter().zip(ours) {
                    worst = worst.max((a - *b as f64).abs());
                }
            }
            let root = &enc.frame(f)[n_rot..n_rot + 4];
            at = at + h.rotate(Vec3::new(root[0], 0.0, root[1]));
            heading += root[2];
        }
        assert!(worst < 1e-4, "largest difference {worst} m");
    }
}
