//! Post-processing of generated motion (paper §4.1): a Gaussian filter along time on the joint
//! rotations, then foot clean-up — feet pinned during contact by two-bone IK on each leg, blended
//! in and out over a few frames at the ends of every contact (`targets` says where each foot
//! goes, `leg_ik` moves the legs there).

use crate::contacts::{floor_levels, foot_skating_ratio_on_floors, ContactThresholds};
use crate::filter::gaussian_kernel;
use crate::geom::{Mat3, Quat, Vec3};
use crate::kinematics::world_transforms;
use crate::motion::Motion;
use crate::skeleton::KeyJoints;

mod leg_ik;
mod targets;

use leg_ik::pin_feet;
use targets::{contact_runs, foot_targets};

/// Which joints the Gaussian filter smooths.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SmoothScope {
    /// Every joint's rotation and the pelvis path (the paper's §4.1 filter).
    All,
    /// Every joint as [`SmoothScope::All`], then each ankle and toe put back on the network's own
    /// path by the clean-up's IK: the body is smoothed, the feet go where they went.
    KeepFeet,
}

/// Settings of [`postprocess`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PostProcess {
    /// Gaussian σ in frames; 0 turns smoothing off. Default 0 (foot clean-up only), chosen by
    /// `stylemotion eval` on the default model: its own output is as smooth as real motion, and
    /// any filter took its dynamics away from real motion's (docs/generation.md). The paper's
    /// filter is σ 1.5 on [`SmoothScope::All`].
    pub sigma: f64,
    /// The joints it smooths.
    pub scope: SmoothScope,
    /// Pin feet during predicted contacts.
    pub foot_cleanup: bool,
    /// Frames over which a pinned foot blends back to its own path after (and before) a contact.
    pub blend_frames: usize,
    /// A pinned foot keeps its own motion faster than a Gaussian of this σ (frames): the pin
    /// takes out the drift over the contact, not the small movements of a planted foot. 0 holds
    /// it still at the pin. Default 1, chosen by `stylemotion eval` on the default model: a still
    /// foot is stiller than any captured one, and held still the dynamics FID after
    /// post-processing was 20 against the network's own 3.2; with σ 1 it is 3.1, for the same
    /// skating (docs/generation.md).
    pub pin_detail_sigma: f64,
    /// How far the blend holds a swinging foot back towards its pin across the floor, 0 to 1:
    /// 1 pulls it by the share of the blend weight of all the distance between it and the pin
    /// (the foot lands early and waits: up to 8 cm off a walk's swing, and twice its jerk); 0
    /// moves it only by the pin's offset at the contact's edge (the swing keeps its shape).
    /// Default 0.5, chosen by `stylemotion eval` on the stage-25 model: at 1 (before) the clean-up
    /// raised the jitter from 0.99 to 1.15 × real; at 0.5 to 1.07 ×, with the skating still below
    /// the network's own and real motion's, and on long walks too (docs/generation.md).
    pub hold_back: f64,
}

impl Default for PostProcess {
    fn default() -> Self {
        PostProcess {
            sigma: 0.0,
            scope: SmoothScope::KeepFeet,
            foot_cleanup: true,
            blend_frames: 5,
            pin_detail_sigma: 1.0,
            hold_back: 0.5,
        }
    }
}

/// Smoothing then foot clean-up. `contacts[f][k]` is the probability (or 0/1 label) that foot
/// joint `keys.feet[k]` (left ankle, left toe, right ankle, right toe) touches the ground in frame
/// `f`; it is thresholded at 0.5.
pub fn postprocess(motion: &Motion, keys: &KeyJoints, contacts: &[[f64; 4]], settings: &PostProcess) -> Motion {
    let mut out = if settings.sigma > 0.0 {
        match settings.scope {
            SmoothScope::All => smooth(motion, settings.sigma),
            SmoothScope::KeepFeet => {
                let (_, raw) = world_transforms(motion);
                let n = motion.skeleton.len();
                let paths: Vec<Vec<Option<Vec3>>> =
                    keys.feet.iter().map(|&j| (0..motion.frames()).map(|f| Some(raw[f * n + j])).collect()).collect();
                pin_feet(&smooth(motion, settings.sigma), keys, &paths)
            }
        }
    } else {
        motion.clone()
    };
    if settings.foot_cleanup {
        out = clean_feet(&out, keys, contacts, settings);
    }
    out
}

/// Which clean-up [`postprocess_no_worse`] kept.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kept {
    /// Smoothing and foot clean-up, as [`postprocess`].
    Full,
    /// Foot clean-up on the unsmoothed clip: smoothing had made the feet slide.
    FeetOnly,
    /// Smoothing and foot clean-up with `left` of the clip's `runs` predicted contacts not
    /// pinned: easing the foot onto or off those pins made it skate.
    Partial { left: usize, runs: usize },
    /// Nothing: every variant made the feet slide more than the raw clip.
    Raw,
}

/// [`postprocess`], kept only where it does not raise the foot-skating ratio (on the raw clip's
/// floor levels, with the data's contact thresholds): else the foot clean-up alone, else
/// [`postprocess`] with the fewest predicted contacts left unpinned that brings the ratio back
/// (each contact tried in turn, left unpinned where that lowers the ratio), else the raw clip.
/// Smoothing turns a jittering foot into a sliding one outside the predicted contacts, and on
/// long clips that can outweigh what the clean-up pins; a pin whose ease-in or ease-out crosses
/// the floor's low band fast can add a frame of skating. This guarantees that the written clip
/// skates no more than the network's output, while keeping every pin it can (a single added
/// frame would otherwise cost the clip all of its clean-up). Returns the clip, what was kept and
/// the skating ratios (raw, written).
pub fn postprocess_no_worse(
    motion: &Motion,
    keys: &KeyJoints,
    contacts: &[[f64; 4]],
    settings: &PostProcess,
    units_per_metre: f64,
    thresholds: ContactThresholds,
) -> (Motion, Kept, f64, f64) {
    let n = motion.skeleton.len();
    let raw_positions = world_transforms(motion).1;
    let floors = floor_levels(&raw_positions, n, &keys.feet);
    let skating = |m: &Motion| {
        let positions = world_transforms(m).1;
        foot_skating_ratio_on_floors(&positions, n, &keys.feet, &floors, m.fps(), units_per_metre, thresholds)
    };
    let before = skating(motion);
    let full = postprocess(motion, keys, contacts, settings);
    let after = skating(&full);
    if after <= before {
        return (full, Kept::Full, before, after);
    }
    if settings.foot_cleanup {
        let feet = clean_feet(motion, keys, contacts, settings);
        let after = skating(&feet);
        if after <= before {
            return (feet, Kept::FeetOnly, before, after);
        }
        if let Some((out, left, runs, after)) = unpin_until_no_worse(motion, keys, contacts, settings, before, &skating)
        {
            return (out, Kept::Partial { left, runs }, before, after);
        }
    }
    (motion.clone(), Kept::Raw, before, before)
}

/// Greedy search for [`postprocess_no_worse`]: every predicted contact run in time order is
/// left unpinned (its frames' probabilities set to 0) where that lowers the skating ratio,
/// until the ratio is at most `before`. Returns the clip, the runs left, the runs in all and
/// the ratio; `None` when even every helpful run unpinned leaves it above `before`.
fn unpin_until_no_worse(
    motion: &Motion,
    keys: &KeyJoints,
    contacts: &[[f64; 4]],
    settings: &PostProcess,
    before: f64,
    skating: &dyn Fn(&Motion) -> f64,
) -> Option<(Motion, usize, usize, f64)> {
    let mut runs: Vec<(usize, usize, usize)> =
        (0..4).flat_map(|k| contact_runs(contacts, k).into_iter().map(move |(s, e)| (s, k, e))).collect();
    runs.sort_unstable();
    let mut kept = contacts.to_vec();
    let mut current = skating(&postprocess(motion, keys, &kept, settings));
    let mut left = 0;
    for &(s, k, e) in &runs {
        let mut trial = kept.clone();
        trial[s..e].iter_mut().for_each(|c| c[k] = 0.0);
        let out = postprocess(motion, keys, &trial, settings);
        let after = skating(&out);
        if after < current {
            (kept, current, left) = (trial, after, left + 1);
            if current <= before {
                return Some((out, left, runs.len(), current));
            }
        }
    }
    None
}

/// Each joint's local rotation filtered in the 6-D form and re-orthonormalised; the translations
/// of joints whose translation moves (the pelvis) filtered too.
pub fn smooth(motion: &Motion, sigma: f64) -> Motion {
    let kernel = gaussian_kernel(sigma);
    let r = (kernel.len() / 2) as i64;
    let frames = motion.frames();
    let n = motion.skeleton.len();
    let mut out = motion.clone();
    let six: Vec<[f64; 6]> = motion.rotations.iter().map(|q| q.to_mat3().to_6d()).collect();
    for f in 0..frames {
        for j in 0..n {
            let mut acc = [0.0; 6];
            let mut t = Vec3::ZERO;
            for (o, w) in kernel.iter().enumerate() {
                let g = (f as i64 + o as i64 - r).clamp(0, frames as i64 - 1) as usize;
                for (a, v) in acc.iter_mut().zip(six[g * n + j]) {
                    *a += w * v;
                }
                t = t + motion.translation(g, j) * *w;
            }
            out.rotations[f * n + j] = Quat::from_mat3(&Mat3::from_6d(&acc));
            out.translations[f * n + j] = t;
        }
    }
    out
}

/// Pins the feet: the ankles by two-bone IK on hip, knee and ankle; the toes by turning the ankle
/// so that the toe lands on its target. The ankle keeps its world orientation otherwise, so the
/// foot does not tilt with the leg, as `settings`' `blend_frames`, `pin_detail_sigma` and
/// `hold_back` ask.
pub fn clean_feet(motion: &Motion, keys: &KeyJoints, contacts: &[[f64; 4]], settings: &PostProcess) -> Motion {
    let frames = motion.frames().min(contacts.len());
    let n = motion.skeleton.len();
    let (_, world_pos) = world_transforms(motion);
    let path = |j: usize| -> Vec<Vec3> { (0..frames).map(|f| world_pos[f * n + j]).collect() };
    let targets: Vec<Vec<Option<Vec3>>> = (0..4)
        .map(|k| {
            let runs = contact_runs(&contacts[..frames], k);
            foot_targets(
                &path(keys.feet[k]),
                &runs,
                settings.blend_frames,
                settings.pin_detail_sigma,
                settings.hold_back,
            )
        })
        .collect();
    pin_feet(motion, keys, &targets)
}

#[cfg(test)]
mod tests {
    use super::leg_ik::soft_reach;
    use super::*;
    use crate::contacts::{foot_skating_ratio, ContactThresholds};
    use crate::geom::{Axis, Quat};
    use crate::kinematics::world_positions;
    use crate::synthetic::{humanoid, wavy_motion};

    #[test]
    fn smoothing_keeps_rotations_valid_and_constant_clips_unchanged() {
        let sk = humanoid([Axis::Z, Axis::X, Axis::Y]);
        let still = Motion::rest(&sk, 10, 1.0 / 30.0);
        let s = smooth(&still, 2.0);
        assert!(still.max_rotation_difference(&s) < 1e-12);
        let m = wavy_motion(&sk, 40, 30.0, 2);
        let s = smooth(&m, 2.0);
        for q in &s.rotations {
            assert!(((q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z) - 1.0).abs() < 1e-9);
        }
        // Smoothing moves a wavy clip, but only a little.
        let d = m.max_rotation_difference(&s);
        assert!(d > 1e-4 && d < 0.2, "{d}");
    }

    #[test]
    fn smoothing_that_keeps_the_feet_smooths_the_body_and_leaves_the_feet_on_their_paths() {
        let sk = humanoid([Axis::Z, Axis::X, Axis::Y]);
        let keys = sk.key_joints().unwrap();
        let n = sk.len();
        let m = wavy_motion(&sk, 40, 30.0, 5);
        let settings =
            PostProcess { sigma: 0.75, scope: SmoothScope::KeepFeet, foot_cleanup: false, ..PostProcess::default() };
        let out = postprocess(&m, &keys, &vec![[0.0; 4]; 40], &settings);
        let (raw, kept, smoothed) =
            (world_positions(&m), world_positions(&out), world_positions(&smooth(&m, settings.sigma)));
        let mut moved = 0.0f64;
        let slack = reach_slack(&sk, &keys);
        for f in 0..40 {
            for &foot in &keys.feet {
                let d = (raw[f * n + foot] - kept[f * n + foot]).norm();
                assert!(d <= slack, "frame {f}, joint {foot}: {d} > {slack}");
                moved = moved.max((raw[f * n + foot] - smoothed[f * n + foot]).norm());
            }
            // Above the legs, the clip is the smoothed one.
            let head = sk.joints.iter().position(|j| j.name == "Head").unwrap();
            assert!((kept[f * n + head] - smoothed[f * n + head]).norm() < 1e-9);
        }
        // The plain filter does move the feet (else this test shows nothing).
        assert!(moved > 0.1, "{moved}");
    }

    /// Whatever the clip and contacts, the kept clean-up skates no more than the raw clip, and
    /// the ratios it reports are the ones measured on what it returns.
    #[test]
    fn postprocess_no_worse_never_raises_skating() {
        let sk = humanoid([Axis::Z, Axis::X, Axis::Y]);
        let keys = sk.key_joints().unwrap();
        let th = ContactThresholds::default();
        let mut kinds = Vec::new();
        for seed in 0..6 {
            let m = wavy_motion(&sk, 60, 30.0, seed);
            let contacts: Vec<[f64; 4]> = (0..60)
                .map(|f| {
                    std::array::from_fn(|k| if (f / (4 + k + seed as usize)).is_multiple_of(2) { 0.9 } else { 0.1 })
                })
                .collect();
            let (out, kept, before, after) =
                postprocess_no_worse(&m, &keys, &contacts, &PostProcess::default(), 100.0, th);
            assert!(after <= before, "seed {seed}: {before} → {after}");
            let floors = floor_levels(&world_positions(&m), sk.len(), &keys.feet);
            let measured =
                foot_skating_ratio_on_floors(&world_positions(&out), sk.len(), &keys.feet, &floors, 30.0, 100.0, th);
            assert_eq!(after, measured);
            if kept == Kept::Raw {
                assert_eq!(out.rotations, m.rotations);
            }
            kinds.push(kept);
        }
        assert!(kinds.contains(&Kept::Full), "{kinds:?}");
    }

    /// A crouched figure gliding along the floor at 0.4 m/s (below the skating speed) for 20
    /// frames, then standing still. A predicted contact while it glides is pinned at the run's
    /// mean position, so easing onto and off the pin drags the foot along the floor faster than
    /// the glide: skating the raw clip does not have. A contact of the other foot while it
    /// stands is harmless. Only the first is left unpinned.
    #[test]
    fn a_pin_that_adds_skating_is_left_out_and_the_others_kept() {
        let sk = humanoid([Axis::Z, Axis::X, Axis::Y]);
        let keys = sk.key_joints().unwrap();
        let (frames, n) = (40, sk.len());
        let mut m = Motion::rest(&sk, frames, 1.0 / 30.0);
        let joint = |name: &str| sk.joints.iter().position(|j| j.name == name).unwrap();
        for f in 0..frames {
            for side in ["Left", "Right"] {
                for (name, angle) in [("UpLeg", -0.5), ("Leg", 1.0), ("Foot", -0.5)] {
                    m.rotations[f * n + joint(&format!("{side}{name}"))] = Quat::from_axis_angle(Vec3::X, angle);
                }
            }
            m.translations[f * n] = Vec3::new(0.0, 80.0, 40.0 / 30.0 * f.min(20) as f64);
        }
        let contacts: Vec<[f64; 4]> = (0..frames)
            .map(|f| [if (8..14).contains(&f) { 0.9 } else { 0.1 }, 0.1, if f >= 25 { 0.9 } else { 0.1 }, 0.1])
            .collect();
        let th = ContactThresholds::default();
        let (out, kept, before, after) = postprocess_no_worse(&m, &keys, &contacts, &PostProcess::default(), 100.0, th);
        let floors = floor_levels(&world_positions(&m), n, &keys.feet);
        let skating = |c: &[[f64; 4]]| {
            let p = world_positions(&postprocess(&m, &keys, c, &PostProcess::default()));
            foot_skating_ratio_on_floors(&p, n, &keys.feet, &floors, 30.0, 100.0, th)
        };
        assert!(
            skating(&contacts) > before,
            "pinning the gliding foot adds skating: {} vs {before}",
            skating(&contacts)
        );
        assert_eq!(kept, Kept::Partial { left: 1, runs: 2 });
        assert!(after <= before, "{before} → {after}");
        // What is written is the whole post-processing with the standing foot's contact alone.
        let mut standing_only = contacts.clone();
        standing_only.iter_mut().for_each(|c| c[0] = 0.1);
        assert_eq!(out.rotations, postprocess(&m, &keys, &standing_only, &PostProcess::default()).rotations);
    }

    #[test]
    fn foot_cleanup_removes_skating_during_contacts() {
        // The pelvis stands still while the left hip swings the straight leg forward at 1.2 m/s:
        // the foot slides along the floor while it is labelled in contact.
        let sk = humanoid([Axis::Z, Axis::X, Axis::Y]);
        let keys = sk.key_joints().unwrap();
        let n = sk.len();
        let mut m = Motion::rest(&sk, 20, 1.0 / 30.0);
        for f in 0..20 {
            m.translations[f * n] = Vec3::new(0.0, 85.0, 0.0);
            let angle = (-0.25 + 0.05 * (f as f64 - 5.0)).clamp(-0.25, 0.25);
            m.rotations[f * n + keys.left_hip] = Quat::from_axis_angle(Vec3::X, angle);
        }
        let contacts = vec![[1.0, 0.0, 0.0, 0.0]; 20];
        let th = ContactThresholds::default();
        let ankle = keys.feet[0];
        let before = world_positions(&m);
        let skate_before = foot_skating_ratio(&before, n, &[ankle], 30.0, 100.0, th);
        let cleaned =
            clean_feet(&m, &keys, &contacts, &PostProcess { pin_detail_sigma: 0.0, ..PostProcess::default() });
        let after = world_positions(&cleaned);
        let skate_after = foot_skating_ratio(&after, n, &[ankle], 30.0, 100.0, th);
        assert!(skate_before > 0.3, "{skate_before}");
        assert_eq!(skate_after, 0.0);
        // Pinned: the ankle stays at one spot (the mean of its path) in every frame, up to the
        // soft reach's slack where the straight leg would have to be at full extension.
        let pin = (0..20).fold(Vec3::ZERO, |a, f| a + before[f * n + ankle]) * (1.0 / 20.0);
        let slack = reach_slack(&sk, &keys);
        for f in 0..20 {
            let d = (after[f * n + ankle] - pin).norm();
            assert!(d <= slack, "frame {f}: {d} > {slack}");
        }
        // The other leg is untouched.
        let right = keys.feet[2];
        assert!((after[7 * n + right] - before[7 * n + right]).norm() < 1e-9);
    }

    /// How far short of a goal at the leg's full length the soft reach leaves the ankle (the
    /// synthetic humanoid's legs stand straight, so its pinned feet are near full extension).
    fn reach_slack(sk: &crate::skeleton::Skeleton, keys: &KeyJoints) -> f64 {
        let ankle = keys.feet[0];
        let knee = sk.joints[ankle].parent.unwrap();
        let length = sk.joints[ankle].offset.norm() + sk.joints[knee].offset.norm();
        length - soft_reach(length, length) + 1e-6
    }
}
