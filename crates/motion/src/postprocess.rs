//! Post-processing of generated motion (paper §4.1): a Gaussian filter along time on the joint
//! rotations, then foot clean-up — feet pinned during contact by two-bone IK on each leg, blended
//! in and out over a few frames at the ends of every contact.

use crate::contacts::{floor_levels, foot_skating_ratio_on_floors, ContactThresholds};
use crate::filter::gaussian_kernel;
use crate::geom::{Mat3, Quat, Vec3};
use crate::kinematics::world_transforms;
use crate::motion::Motion;
use crate::skeleton::KeyJoints;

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

/// Contact runs `[start, end)` of one foot, thresholded at 0.5.
fn contact_runs(contacts: &[[f64; 4]], k: usize) -> Vec<(usize, usize)> {
    let mut runs = Vec::new();
    let mut start = None;
    for (f, c) in contacts.iter().enumerate() {
        match (c[k] > 0.5, start) {
            (true, None) => start = Some(f),
            (false, Some(s)) => {
                runs.push((s, f));
                start = None;
            }
            _ => {}
        }
    }
    if let Some(s) = start {
        runs.push((s, contacts.len()));
    }
    runs
}

/// Contact gaps this short (frames) are taken as flicker of the contact head around its
/// threshold, not as a step: the runs on both sides are pinned as one.
const FLICKER_GAP: usize = 2;

/// `runs` with the gaps of at most [`FLICKER_GAP`] frames closed.
fn merge_flicker(runs: &[(usize, usize)]) -> Vec<(usize, usize)> {
    let mut out: Vec<(usize, usize)> = Vec::with_capacity(runs.len());
    for &(s, e) in runs {
        match out.last_mut() {
            Some(last) if s - last.1 <= FLICKER_GAP => last.1 = e,
            _ => out.push((s, e)),
        }
    }
    out
}

/// Where each foot joint should be in each frame: during a contact run, the run's mean position
/// plus the joint's own motion faster than a Gaussian of `detail` frames (none at 0);
/// within `blend` frames of a run, a cubic blend (2t³ − 3t² + 1) from the pinned position back to
/// the joint's own path; elsewhere `None` (leave it alone). Where the blends of two runs overlap
/// in a gap, the target is the weighted mean of both pulls, so it does not jump from one pin to
/// the other in mid-gap; a contact's own frames keep its pin exactly.
///
/// The blend pulls the foot towards the pin across the floor, but in height only by the pin's
/// offset at the contact's edge: the foot lifts off and comes down as its own path does. Pulling
/// the height towards the pin as well flattened the first and last frames of every swing onto
/// the floor while the foot moved on, which counted as skating (docs/generation.md). Across the
/// floor it pulls by the pin's offset at the edge plus `hold_back` × the path's distance from
/// the edge ([`PostProcess::hold_back`]).
fn foot_targets(
    path: &[Vec3],
    runs: &[(usize, usize)],
    blend: usize,
    detail: f64,
    hold_back: f64,
) -> Vec<Option<Vec3>> {
    let frames = path.len();
    let mut pinned: Vec<Option<Vec3>> = vec![None; frames];
    // Per gap frame: the summed weight and the summed weighted pull towards the pins.
    let mut weight = vec![0.0f64; frames];
    let mut pull = vec![Vec3::ZERO; frames];
    for (s, e) in merge_flicker(runs) {
        let pin = path[s..e].iter().fold(Vec3::ZERO, |a, p| a + *p) * (1.0 / (e - s) as f64);
        let slow = slow_part(&path[s..e], detail);
        for ((slot, own), slow) in pinned[s..e].iter_mut().zip(&path[s..e]).zip(&slow) {
            *slot = Some(pin + (*own - *slow));
        }
        let mut add = |f: usize, edge: usize, w: f64| {
            let across = pin - path[edge] + (path[edge] - path[f]) * hold_back;
            weight[f] += w;
            pull[f] = pull[f] + Vec3::new(across.x(), pin.y() - path[edge].y(), across.z()) * w;
        };
        for d in 1..=blend {
            let t = d as f64 / (blend + 1) as f64;
            let w = 2.0 * t.powi(3) - 3.0 * t.powi(2) + 1.0;
            if let Some(f) = s.checked_sub(d) {
                add(f, s, w);
            }
            if let Some(f) = Some(e - 1 + d).filter(|f| *f < frames) {
                add(f, e - 1, w);
            }
        }
    }
    (0..frames)
        .map(|f| pinned[f].or_else(|| (weight[f] > 0.0).then(|| path[f] + pull[f] * (1.0 / weight[f].max(1.0)))))
        .collect()
}

/// `path` smoothed by a Gaussian of `sigma` frames, its ends extended by point reflection
/// (2 p_end − p_mirrored), so that a steady slide is all slow part: what is left over is the
/// foot's quick movement, not the run's ends cut off a drift.
fn slow_part(path: &[Vec3], sigma: f64) -> Vec<Vec3> {
    let kernel = gaussian_kernel(sigma);
    let (r, last) = ((kernel.len() / 2) as i64, path.len() as i64 - 1);
    let at = |i: i64| -> Vec3 {
        let mirrored = |edge: i64, j: i64| path[edge as usize] * 2.0 - path[j.clamp(0, last) as usize];
        if i < 0 {
            mirrored(0, -i)
        } else if i > last {
            mirrored(last, 2 * last - i)
        } else {
            path[i as usize]
        }
    };
    (0..=last)
        .map(|f| kernel.iter().enumerate().fold(Vec3::ZERO, |acc, (o, w)| acc + at(f + o as i64 - r) * *w))
        .collect()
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

/// Moves each foot joint onto its target in every frame that has one (`targets[k][f]` for
/// `keys.feet[k]`): the ankles by two-bone IK, the toes by turning the ankle.
fn pin_feet(motion: &Motion, keys: &KeyJoints, targets: &[Vec<Option<Vec3>>]) -> Motion {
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
fn soft_reach(d: f64, length: f64) -> f64 {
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
    use crate::contacts::{foot_skating_ratio, ContactThresholds};
    use crate::geom::Axis;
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

    #[test]
    fn flicker_gaps_are_closed_and_overlapping_blends_do_not_jump() {
        assert_eq!(merge_flicker(&[(0, 3), (5, 8), (12, 14)]), vec![(0, 8), (12, 14)]);
        // Two contacts 6 frames apart with pins 10 apart, blends of 5 frames that overlap in the
        // gap: the target moves from one pin to the other without a step larger than the pins'
        // distance over the gap's frames.
        let path: Vec<Vec3> = (0..20).map(|f| Vec3::new(if f < 10 { 0.0 } else { 10.0 }, 0.0, 0.0)).collect();
        let t = foot_targets(&path, &[(0, 7), (13, 20)], 5, 0.0, 1.0);
        assert!(t.iter().all(Option::is_some));
        assert!(t[..7].iter().all(|p| *p == Some(Vec3::new(0.0, 0.0, 0.0))));
        assert!(t[13..].iter().all(|p| *p == Some(Vec3::new(10.0, 0.0, 0.0))));
        let steps: Vec<f64> = (1..20).map(|f| (t[f].unwrap() - t[f - 1].unwrap()).norm()).collect();
        let largest = steps.iter().cloned().fold(0.0, f64::max);
        assert!(largest < 5.0, "{steps:?}");
    }

    #[test]
    fn a_pin_with_detail_takes_out_the_drift_and_keeps_the_feet_s_own_quick_movements() {
        // A foot labelled planted for 20 frames that drifts 0.5 per frame and shakes by ±0.3.
        let shake = |f: usize| if f.is_multiple_of(2) { 0.3 } else { -0.3 };
        let path: Vec<Vec3> = (0..20).map(|f| Vec3::new(0.5 * f as f64 + shake(f), 0.0, 0.0)).collect();
        let pin = path.iter().fold(Vec3::ZERO, |a, p| a + *p) * (1.0 / 20.0);
        let held = foot_targets(&path, &[(0, 20)], 5, 0.0, 1.0);
        assert!(held.iter().all(|t| *t == Some(pin)));
        let kept = foot_targets(&path, &[(0, 20)], 5, 1.0, 1.0);
        // Away from the run's ends the target is the pin plus the shake (a Gaussian of σ 1
        // passes 0.7 % of a two-frame period); at the ends it is off by at most the shake.
        for (f, target) in kept.iter().enumerate() {
            let off = target.unwrap() - pin;
            let tolerance = if (3..17).contains(&f) { 0.01 } else { 0.3 + 1e-9 };
            assert!((off.x() - shake(f)).abs() <= tolerance && off.y() == 0.0, "frame {f}: {off:?}");
        }
        // A steady slide is all drift: reflected at the run's ends, it leaves the pin exact
        // there too, where a clamped edge would let part of the slide through.
        let slide: Vec<Vec3> = (0..20).map(|f| Vec3::new(0.5 * f as f64, 0.0, 0.0)).collect();
        let slide_pin = Vec3::new(0.5 * 9.5, 0.0, 0.0);
        for (f, target) in foot_targets(&slide, &[(0, 20)], 5, 1.0, 1.0).iter().enumerate() {
            assert!((target.unwrap() - slide_pin).norm() < 1e-9, "frame {f}: {target:?}");
        }
        // Over the whole run the foot stays near its pin, where its path moved 9.5.
        let far = kept.iter().map(|t| (t.unwrap() - pin).norm()).fold(0.0, f64::max);
        assert!(far < 1.0, "{far}");
    }

    #[test]
    fn the_blend_holds_the_foot_back_across_the_floor_but_lets_it_lift_as_its_path_does() {
        // Planted at the origin for frames 0..4, then lifting 2 cm and moving 3 cm per frame.
        let path: Vec<Vec3> = (0..12usize)
            .map(|f| {
                let up = f.saturating_sub(3) as f64;
                Vec3::new(3.0 * up, 2.0 * up, 0.0)
            })
            .collect();
        let t = foot_targets(&path, &[(0, 4)], 5, 0.0, 1.0);
        for f in 4..=8 {
            let goal = t[f].unwrap();
            assert!((goal.y() - path[f].y()).abs() < 1e-12, "frame {f}: height {} against {}", goal.y(), path[f].y());
            assert!(goal.x() < path[f].x() && goal.x() > 0.0, "frame {f}: held back to {}", goal.x());
        }
        assert!(t[9].is_none());
        // Off a pin above the contact's last frame (the run's mean height is 0.75), the height
        // eases back from that offset to the path's own.
        let mut raised = path.clone();
        raised[..3].iter_mut().for_each(|p| *p = Vec3::new(0.0, 1.0, 0.0));
        let t = foot_targets(&raised, &[(0, 4)], 5, 0.0, 1.0);
        let lifts: Vec<f64> = (4..=8).map(|f| t[f].unwrap().y() - raised[f].y()).collect();
        assert!(lifts[0] > 0.6 && lifts[0] < 0.75, "{lifts:?}");
        assert!(lifts.windows(2).all(|w| w[1] < w[0] && w[1] > 0.0), "{lifts:?}");
    }

    #[test]
    fn hold_back_zero_keeps_the_swing_and_a_half_pulls_half_way() {
        // Drifting 0.5 cm a frame over the contact of frames 0..4 (pin x 0.75, the run's mean;
        // 1.5 at its last frame), then moving 3 cm a frame along x.
        let x_at = |f: usize| if f < 4 { 0.5 * f as f64 } else { 1.5 + 3.0 * (f - 3) as f64 };
        let path: Vec<Vec3> = (0..12usize).map(|f| Vec3::new(x_at(f), 0.0, 0.0)).collect();
        let (full, none, half) = [1.0, 0.0, 0.5].map(|h| foot_targets(&path, &[(0, 4)], 5, 0.0, h)).into();
        let edge_offset = 0.75 - path[3].x();
        for f in 4..=8 {
            let t = (f - 3) as f64 / 6.0;
            let w = 2.0 * t.powi(3) - 3.0 * t.powi(2) + 1.0;
            let x = |targets: &[Option<Vec3>]| targets[f].unwrap().x();
            // Hold-back 0: the path shifted by the weighted edge offset, its speed kept.
            assert!((x(&none) - (path[f].x() + w * edge_offset)).abs() < 1e-12, "frame {f}: {}", x(&none));
            // Hold-back 1: the weighted pull all the way to the pin; a half is half-way between.
            assert!((x(&full) - (path[f].x() + w * (0.75 - path[f].x()))).abs() < 1e-12, "frame {f}");
            assert!((x(&half) - 0.5 * (x(&full) + x(&none))).abs() < 1e-12, "frame {f}");
        }
        assert!((none[5].unwrap().x() - none[4].unwrap().x()) > (full[5].unwrap().x() - full[4].unwrap().x()));
    }

    #[test]
    fn contact_runs_and_blends() {
        let c: Vec<[f64; 4]> = [0.0, 0.9, 0.8, 0.1, 0.7].iter().map(|&v| [v, 0.0, 0.0, 0.0]).collect();
        assert_eq!(contact_runs(&c, 0), vec![(1, 3), (4, 5)]);
        let path: Vec<Vec3> = (0..5).map(|f| Vec3::new(f as f64, 0.0, 0.0)).collect();
        let t = foot_targets(&path, &[(1, 3)], 1, 0.0, 1.0);
        assert_eq!(t[1], Some(Vec3::new(1.5, 0.0, 0.0)));
        assert_eq!(t[2], Some(Vec3::new(1.5, 0.0, 0.0)));
        assert!(t[0].is_some() && t[3].is_some() && t[4].is_none());
    }
}
