//! How much of one clip another keeps: what a restyled clip should share with its input beyond
//! its content label. Three measures, each 0 (or 1) for a clip compared with itself:
//! - foot-contact timing: the share of (frame, foot) entries whose contact state (from the same
//!   rule on both) agrees;
//! - gait phase: the correlation of the feet's fore-aft alternation, and the lag (frames) that
//!   best lines the two up — a copy shifted by k frames scores lag k;
//! - pose: joint-position distance after aligning each frame's root (pelvis ground position and
//!   facing), over the body and per part (legs, arms, torso and head).
//!
//! Both clips must be on the same skeleton; the shorter one's frame count is used.

use crate::contacts::{foot_contacts, ContactThresholds};
use crate::geom::{Quat, Vec3};
use crate::skeleton::{KeyJoints, Skeleton};

/// Largest lag searched when lining up two gaits, in frames.
pub const MAX_GAIT_LAG: usize = 8;

/// A clip's world positions with what the measures need to read them.
#[derive(Clone, Copy)]
pub struct Posed<'a> {
    /// `[frame * joints + joint]`, skeleton units.
    pub positions: &'a [Vec3],
    pub skeleton: &'a Skeleton,
    pub keys: &'a KeyJoints,
    pub fps: f64,
    pub units_per_metre: f64,
}

impl Posed<'_> {
    fn frames(&self) -> usize {
        self.positions.len() / self.skeleton.len().max(1)
    }
    fn at(&self, f: usize, j: usize) -> Vec3 {
        self.positions[f * self.skeleton.len() + j]
    }
}

/// Body parts of the pose distance.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Part {
    Legs,
    Arms,
    Torso,
}

/// What `b` keeps of `a`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MotionKept {
    /// Share of (frame, foot) entries with the same contact state, in [0, 1].
    pub contact_agreement: f64,
    /// Pearson correlation of the fore-aft foot alternation; `None` when either clip's feet do
    /// not alternate (standing, gestures: under 2 cm of spread).
    pub gait_correlation: Option<f64>,
    /// Lag in frames (|lag| ≤ [`MAX_GAIT_LAG`]) at which the alternations correlate best.
    pub gait_lag_frames: Option<usize>,
    /// Mean root-aligned joint distance over frames and body joints, metres.
    pub joint_distance_m: f64,
    /// The same per part: legs, arms, torso and head.
    pub part_distance_m: [f64; 3],
}

/// Which part joint `j` belongs to; `None` for joints above the pelvis (ground projections and
/// the like, not part of the body).
pub fn part_of(skeleton: &Skeleton, keys: &KeyJoints, j: usize) -> Option<Part> {
    let chain = skeleton.ancestors(j);
    let under = |root: usize| j == root || chain.contains(&root);
    if !under(keys.pelvis) {
        None
    } else if under(keys.left_hip) || under(keys.right_hip) {
        Some(Part::Legs)
    } else if under(keys.left_shoulder) || under(keys.right_shoulder) {
        Some(Part::Arms)
    } else {
        Some(Part::Torso)
    }
}

/// The facing of frame `f` as a rotation about +Y that turns world axes into the body's:
/// `across` (right → left hips and shoulders) is mapped onto +X.
fn facing(p: &Posed, f: usize) -> Quat {
    let k = p.keys;
    let across = (p.at(f, k.left_hip) - p.at(f, k.right_hip)) + (p.at(f, k.left_shoulder) - p.at(f, k.right_shoulder));
    let yaw = if across.x().abs() + across.z().abs() > 0.0 { (-across.z()).atan2(across.x()) } else { 0.0 };
    Quat::from_axis_angle(Vec3::Y, -yaw)
}

/// Joint positions of frame `f` in the body's ground frame: the pelvis's ground point at the
/// origin, facing aligned.
fn root_aligned(p: &Posed, f: usize) -> Vec<Vec3> {
    let pelvis = p.at(f, p.keys.pelvis);
    let ground = Vec3::new(pelvis.x(), 0.0, pelvis.z());
    let turn = facing(p, f);
    (0..p.skeleton.len()).map(|j| turn.rotate(p.at(f, j) - ground)).collect()
}

/// The fore-aft alternation of the feet: left ankle minus right ankle along the body's forward
/// axis (`up × across`), per frame, metres.
fn alternation(p: &Posed, frames: usize) -> Vec<f64> {
    let [left, _, right, _] = p.keys.feet;
    (0..frames)
        .map(|f| {
            let turn = facing(p, f);
            turn.rotate(p.at(f, left) - p.at(f, right)).z() / p.units_per_metre
        })
        .collect()
}

fn correlation(a: &[f64], b: &[f64]) -> Option<f64> {
    let n = a.len().min(b.len());
    if n < 3 {
        return None;
    }
    let mean = |v: &[f64]| v[..n].iter().sum::<f64>() / n as f64;
    let (ma, mb) = (mean(a), mean(b));
    let (mut ab, mut aa, mut bb) = (0.0, 0.0, 0.0);
    for i in 0..n {
        let (x, y) = (a[i] - ma, b[i] - mb);
        ab += x * y;
        aa += x * x;
        bb += y * y;
    }
    (aa > 0.0 && bb > 0.0).then(|| ab / (aa * bb).sqrt())
}

fn spread(v: &[f64]) -> f64 {
    let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    hi - lo
}

/// What `b` keeps of `a`; contacts of both come from `thresholds` (the data's rule).
pub fn motion_kept(a: &Posed, b: &Posed, thresholds: ContactThresholds) -> MotionKept {
    let frames = a.frames().min(b.frames());
    let n = a.skeleton.len();
    let contacts =
        |p: &Posed| foot_contacts(&p.positions[..frames * n], n, &p.keys.feet, p.fps, p.units_per_metre, thresholds);
    let (ca, cb) = (contacts(a), contacts(b));
    let entries = (frames * 4).max(1);
    let same = ca.iter().zip(&cb).flat_map(|(x, y)| x.iter().zip(y)).filter(|(x, y)| x == y).count();

    let (ga, gb) = (alternation(a, frames), alternation(b, frames));
    let walking = frames >= 3 && spread(&ga) >= 0.02 && spread(&gb) >= 0.02;
    let gait_correlation = walking.then(|| correlation(&ga, &gb)).flatten();
    let gait_lag_frames = walking
        .then(|| {
            let max_lag = MAX_GAIT_LAG.min(frames / 2);
            (0..=max_lag)
                .flat_map(|lag| [(lag, correlation(&ga[lag..], &gb)), (lag, correlation(&ga, &gb[lag..]))])
                .filter_map(|(lag, r)| r.map(|r| (lag, r)))
                .max_by(|x, y| x.1.total_cmp(&y.1).then(y.0.cmp(&x.0)))
                .map(|(lag, _)| lag)
        })
        .flatten();

    let parts: Vec<Option<Part>> = (0..n).map(|j| part_of(a.skeleton, a.keys, j)).collect();
    let (mut sum, mut count) = ([0.0; 3], [0usize; 3]);
    for f in 0..frames {
        let (pa, pb) = (root_aligned(a, f), root_aligned(b, f));
        for (j, part) in parts.iter().enumerate() {
            if let Some(part) = part {
                let i = *part as usize;
                sum[i] += (pa[j] - pb[j]).norm() / a.units_per_metre;
                count[i] += 1;
            }
        }
    }
    let mean = |i: usize| if count[i] == 0 { 0.0 } else { sum[i] / count[i] as f64 };
    let total = count.iter().sum::<usize>().max(1);
    MotionKept {
        contact_agreement: same as f64 / entries as f64,
        gait_correlation,
        gait_lag_frames,
        joint_distance_m: sum.iter().sum::<f64>() / total as f64,
        part_distance_m: [mean(0), mean(1), mean(2)],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::world_positions;
    use crate::synthetic::walking_clip;

    fn posed<'a>(positions: &'a [Vec3], skeleton: &'a Skeleton, keys: &'a KeyJoints) -> Posed<'a> {
        Posed { positions, skeleton, keys, fps: 30.0, units_per_metre: 100.0 }
    }

    #[test]
    fn a_clip_keeps_all_of_itself() {
        let m = walking_clip(90);
        let keys = m.skeleton.key_joints().unwrap();
        let pos = world_positions(&m);
        let p = posed(&pos, &m.skeleton, &keys);
        let k = motion_kept(&p, &p, ContactThresholds::default());
        assert_eq!(k.contact_agreement, 1.0);
        assert!((k.gait_correlation.unwrap() - 1.0).abs() < 1e-9, "{k:?}");
        assert_eq!(k.gait_lag_frames, Some(0));
        assert_eq!((k.joint_distance_m, k.part_distance_m), (0.0, [0.0; 3]));
    }

    #[test]
    fn a_time_shifted_copy_agrees_less_and_lags_by_the_shift() {
        let m = walking_clip(100);
        let keys = m.skeleton.key_joints().unwrap();
        let pos = world_positions(&m);
        let n = m.skeleton.len();
        let (frames, shift) = (80, 4);
        let a = &pos[..frames * n];
        let b = &pos[shift * n..(shift + frames) * n];
        let k = motion_kept(&posed(a, &m.skeleton, &keys), &posed(b, &m.skeleton, &keys), ContactThresholds::default());
        assert_eq!(k.gait_lag_frames, Some(shift));
        assert!(k.gait_correlation.unwrap() < 0.99, "{k:?}");
        assert!(k.joint_distance_m > 0.0 && k.part_distance_m[Part::Legs as usize] > 0.0);
        // Each contact change moves by the shift: with c changes among the 4 feet, about
        // c × shift of the 4 × frames entries disagree.
        let contacts = foot_contacts(a, n, &keys.feet, 30.0, 100.0, ContactThresholds::default());
        let changes: usize = (0..4).map(|k| contacts.windows(2).filter(|w| w[0][k] != w[1][k]).count()).sum();
        assert!(changes > 0);
        let expected = 1.0 - (changes * shift) as f64 / (4 * frames) as f64;
        assert!(k.contact_agreement < 0.9);
        assert!((k.contact_agreement - expected).abs() < 0.05, "agreement {} vs {expected}", k.contact_agreement);
    }

    #[test]
    fn pose_distance_ignores_where_the_root_walks_and_faces() {
        // The same clip turned 90° about Y and moved 3 m away has the same root-aligned pose.
        let m = walking_clip(40);
        let keys = m.skeleton.key_joints().unwrap();
        let pos = world_positions(&m);
        let turn = Quat::from_axis_angle(Vec3::Y, std::f64::consts::FRAC_PI_2);
        let moved: Vec<Vec3> = pos.iter().map(|p| turn.rotate(*p) + Vec3::new(300.0, 0.0, -120.0)).collect();
        let k = motion_kept(
            &posed(&pos, &m.skeleton, &keys),
            &posed(&moved, &m.skeleton, &keys),
            ContactThresholds::default(),
        );
        assert!(k.joint_distance_m < 1e-9, "{k:?}");
        assert_eq!(k.contact_agreement, 1.0);
        assert!((k.gait_correlation.unwrap() - 1.0).abs() < 1e-9);
    }

    #[test]
    fn body_parts_follow_the_hierarchy() {
        let m = walking_clip(2);
        let sk = &m.skeleton;
        let keys = sk.key_joints().unwrap();
        assert_eq!(part_of(sk, &keys, keys.feet[0]), Some(Part::Legs));
        assert_eq!(part_of(sk, &keys, keys.left_hip), Some(Part::Legs));
        assert_eq!(part_of(sk, &keys, keys.right_shoulder), Some(Part::Arms));
        assert_eq!(part_of(sk, &keys, keys.pelvis), Some(Part::Torso));
    }
}
