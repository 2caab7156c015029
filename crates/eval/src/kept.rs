//! What a restyled clip keeps of its input (the motion crate's
//! [`motion_kept`](stylemotion_motion::motion_kept)), averaged over the pairs of a repeat and
//! reported over repeats, for the restyled clips and for the two ends of the scale: the input
//! itself (agreement 1, distance 0 by definition) and another real clip of the same content.

use serde::{Deserialize, Serialize};
use stylemotion_data::rig::Rig;
use stylemotion_motion::contacts::ContactThresholds;
use stylemotion_motion::kinematics::world_positions;
use stylemotion_motion::motion_kept::{motion_kept, MotionKept, Posed};
use stylemotion_motion::Motion;

use crate::metrics::MeanCi;

/// What `b` keeps of `a`, both on `rig`'s skeleton.
pub fn kept_between(a: &Motion, b: &Motion, rig: &Rig, thresholds: ContactThresholds) -> MotionKept {
    let (pa, pb) = (world_positions(a), world_positions(b));
    let posed = |positions| Posed {
        positions,
        skeleton: &rig.skeleton,
        keys: &rig.keys,
        fps: a.fps(),
        units_per_metre: rig.units_per_metre,
    };
    motion_kept(&posed(&pa), &posed(&pb), thresholds)
}

/// The "motion kept" figures over the repeats: each value is the mean over a repeat's pairs
/// (the gait figures over the pairs whose clips both alternate their feet).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct KeptMetrics {
    /// Share of (frame, foot) entries with the same contact state (data's rule on both).
    pub contact_agreement: MeanCi,
    /// Correlation of the feet's fore-aft alternation.
    pub gait_correlation: MeanCi,
    /// Lag (frames) that lines the two gaits up best.
    pub gait_lag_frames: MeanCi,
    /// Root-aligned joint distance, cm: whole body, legs, arms, torso and head.
    pub joint_distance_cm: MeanCi,
    pub legs_cm: MeanCi,
    pub arms_cm: MeanCi,
    pub torso_cm: MeanCi,
    /// Share of pairs with a gait in both clips (mean over repeats).
    pub gait_pairs: f64,
}

/// Pairs of one repeat, then repeats.
#[derive(Default)]
pub struct KeptRepeats {
    repeats: Vec<Vec<MotionKept>>,
}

impl KeptRepeats {
    pub fn start_repeat(&mut self) {
        self.repeats.push(Vec::new());
    }

    pub fn push(&mut self, kept: MotionKept) {
        if self.repeats.is_empty() {
            self.start_repeat();
        }
        self.repeats.last_mut().expect("a repeat").push(kept);
    }

    pub fn finish(&self) -> KeptMetrics {
        let mean = |pairs: &[MotionKept], f: &dyn Fn(&MotionKept) -> Option<f64>| {
            let v: Vec<f64> = pairs.iter().filter_map(f).collect();
            if v.is_empty() {
                0.0
            } else {
                v.iter().sum::<f64>() / v.len() as f64
            }
        };
        let of = |f: &dyn Fn(&MotionKept) -> Option<f64>| MeanCi::of(self.repeats.iter().map(|r| mean(r, f)).collect());
        let gait_pairs = self
            .repeats
            .iter()
            .map(|r| r.iter().filter(|k| k.gait_correlation.is_some()).count() as f64 / r.len().max(1) as f64)
            .sum::<f64>()
            / self.repeats.len().max(1) as f64;
        KeptMetrics {
            contact_agreement: of(&|k| Some(k.contact_agreement)),
            gait_correlation: of(&|k| k.gait_correlation),
            gait_lag_frames: of(&|k| k.gait_lag_frames.map(|l| l as f64)),
            joint_distance_cm: of(&|k| Some(100.0 * k.joint_distance_m)),
            legs_cm: of(&|k| Some(100.0 * k.part_distance_m[0])),
            arms_cm: of(&|k| Some(100.0 * k.part_distance_m[1])),
            torso_cm: of(&|k| Some(100.0 * k.part_distance_m[2])),
            gait_pairs,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn kept(agreement: f64, gait: Option<f64>, distance_m: f64) -> MotionKept {
        MotionKept {
            contact_agreement: agreement,
            gait_correlation: gait,
            gait_lag_frames: gait.map(|_| 2),
            joint_distance_m: distance_m,
            part_distance_m: [distance_m; 3],
        }
    }

    #[test]
    fn repeats_average_their_pairs_and_gaits_only_where_defined() {
        let mut r = KeptRepeats::default();
        r.start_repeat();
        r.push(kept(1.0, Some(0.5), 0.1));
        r.push(kept(0.5, None, 0.3));
        r.start_repeat();
        r.push(kept(0.75, Some(1.0), 0.2));
        let m = r.finish();
        assert_eq!(m.contact_agreement.values, vec![0.75, 0.75]);
        assert_eq!(m.gait_correlation.values, vec![0.5, 1.0]);
        assert!((m.joint_distance_cm.values[0] - 20.0).abs() < 1e-9);
        assert!((m.gait_pairs - 0.75).abs() < 1e-12);
        assert_eq!(m.gait_lag_frames.mean, 2.0);
    }
}
