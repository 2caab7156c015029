//! Foot contacts from foot height *and* speed, with thresholds in metres and metres per second
//! converted by the skeleton's scale and the frame rate.

use crate::geom::Vec3;

#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ContactThresholds {
    /// Height above the joint's own floor level, in metres.
    pub height_m: f64,
    /// Speed, in metres per second.
    pub speed_m_s: f64,
}

impl Default for ContactThresholds {
    fn default() -> Self {
        ContactThresholds { height_m: 0.05, speed_m_s: 0.5 }
    }
}

/// A joint's floor level: the 5th percentile of its height over the clip. Feet differ in how high
/// their joint sits above the sole (ankle vs toe), and datasets differ in where the floor is.
pub fn floor_level(positions: &[Vec3], joints: usize, j: usize) -> f64 {
    let mut heights: Vec<f64> = positions.iter().skip(j).step_by(joints.max(1)).map(|p| p.y()).collect();
    heights.sort_by(f64::total_cmp);
    heights.get(heights.len() / 20).copied().unwrap_or(0.0)
}

/// [`floor_level`] of each of `feet`.
pub fn floor_levels(positions: &[Vec3], joints: usize, feet: &[usize]) -> Vec<f64> {
    feet.iter().map(|&j| floor_level(positions, joints, j)).collect()
}

/// Contacts of the given joints (frame-major `[frame][k]`), from world positions (`[frame * joints + joint]`).
/// Heights are measured from each joint's [`floor_level`].
pub fn foot_contacts(
    positions: &[Vec3],
    joints: usize,
    feet: &[usize],
    fps: f64,
    units_per_metre: f64,
    th: ContactThresholds,
) -> Vec<Vec<bool>> {
    let frames = positions.len() / joints.max(1);
    let max_h = th.height_m * units_per_metre;
    let max_step = th.speed_m_s * units_per_metre / fps;
    let mut out = vec![vec![false; feet.len()]; frames];
    for (k, &j) in feet.iter().enumerate() {
        let p = |f: usize| positions[f * joints + j];
        let floor = floor_level(positions, joints, j);
        for (f, row) in out.iter_mut().enumerate() {
            let (a, b) = (f.saturating_sub(1), (f + 1).min(frames - 1));
            let step = if b > a { (p(b) - p(a)).norm() / (b - a) as f64 } else { 0.0 };
            row[k] = p(f).y() - floor < max_h && step < max_step;
        }
    }
    out
}

/// Foot-skating ratio (GMD's definition, docs/design.md §7): a foot skates in frame t when it
/// is below `height_m` above its floor level in frames t and t+1 while its planar speed, and the
/// 5-frame moving average of that speed, exceed `speed_m_s`. A frame skates if any foot does; the
/// ratio is over the clip's T − 1 frame pairs. Floor levels are per joint, as for the contacts.
pub fn foot_skating_ratio(
    positions: &[Vec3],
    joints: usize,
    feet: &[usize],
    fps: f64,
    units_per_metre: f64,
    th: ContactThresholds,
) -> f64 {
    let floors = floor_levels(positions, joints, feet);
    foot_skating_ratio_on_floors(positions, joints, feet, &floors, fps, units_per_metre, th)
}

/// [`foot_skating_ratio`] with given floor levels (one per foot joint) instead of the clip's own.
/// Comparing a clip before and after an edit on the *same* floors keeps the edit from moving the
/// yardstick: smoothing lifts a jittery foot's lowest frames, which would raise its floor level and
/// count more frames as low.
pub fn foot_skating_ratio_on_floors(
    positions: &[Vec3],
    joints: usize,
    feet: &[usize],
    floors: &[f64],
    fps: f64,
    units_per_metre: f64,
    th: ContactThresholds,
) -> f64 {
    let frames = positions.len() / joints.max(1);
    if frames < 2 {
        return 0.0;
    }
    let max_h = th.height_m * units_per_metre;
    let max_speed = th.speed_m_s * units_per_metre;
    let mut skating = vec![false; frames - 1];
    for (&j, &floor) in feet.iter().zip(floors) {
        let p = |f: usize| positions[f * joints + j];
        let speed: Vec<f64> = (0..frames - 1)
            .map(|f| {
                let d = p(f + 1) - p(f);
                (d.x() * d.x() + d.z() * d.z()).sqrt() * fps
            })
            .collect();
        for (t, skate) in skating.iter_mut().enumerate() {
            let (lo, hi) = (t.saturating_sub(2), (t + 3).min(frames - 1));
            let avg = speed[lo..hi].iter().sum::<f64>() / (hi - lo) as f64;
            let low = p(t).y() - floor < max_h && p(t + 1).y() - floor < max_h;
            *skate |= low && speed[t] > max_speed && avg > max_speed;
        }
    }
    skating.iter().filter(|s| **s).count() as f64 / skating.len() as f64
}

/// Fraction of (frame, foot) entries in contact.
pub fn contact_ratio(contacts: &[Vec<bool>]) -> f64 {
    let total = contacts.iter().map(|r| r.len()).sum::<usize>().max(1);
    contacts.iter().flatten().filter(|c| **c).count() as f64 / total as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn skating_on_given_floors_counts_only_feet_near_those_floors() {
        // One joint sliding at 1 m/s (units = cm, 30 fps), 10 cm above y = 0.
        let pos: Vec<Vec3> = (0..30).map(|f| Vec3::new(f as f64 * 100.0 / 30.0, 10.0, 0.0)).collect();
        let th = ContactThresholds::default();
        assert_eq!(foot_skating_ratio_on_floors(&pos, 1, &[0], &[0.0], 30.0, 100.0, th), 0.0);
        assert_eq!(foot_skating_ratio_on_floors(&pos, 1, &[0], &[8.0], 30.0, 100.0, th), 1.0);
        // The clip's own floor is its 5th-percentile height, 10 cm here: the slide counts.
        assert_eq!(foot_skating_ratio(&pos, 1, &[0], 30.0, 100.0, th), 1.0);
    }

    #[test]
    fn a_planted_foot_is_in_contact_and_a_swinging_one_is_not() {
        // Two joints; joint 0 rests on the floor, joint 1 lifts and moves fast in the middle.
        let frames = 40;
        let mut pos = Vec::new();
        for f in 0..frames {
            pos.push(Vec3::new(0.0, 2.0, 0.0));
            let swing = (10..30).contains(&f);
            pos.push(Vec3::new(0.0, if swing { 30.0 } else { 2.0 }, if swing { f as f64 * 5.0 } else { 0.0 }));
        }
        let c = foot_contacts(&pos, 2, &[0, 1], 30.0, 100.0, ContactThresholds::default());
        assert!(c.iter().all(|r| r[0]));
        assert!(c[5][1] && c[35][1]);
        assert!(!c[20][1]);
        // Sliding on the floor faster than 0.5 m/s (here 0.9 m/s) is not a contact either.
        let slide: Vec<Vec3> = (0..10).map(|f| Vec3::new(f as f64 * 3.0, 0.0, 0.0)).collect();
        let c = foot_contacts(&slide, 1, &[0], 30.0, 100.0, ContactThresholds::default());
        assert!(c.iter().all(|r| !r[0]));
        assert_eq!(contact_ratio(&c), 0.0);
    }

    #[test]
    fn skating_counts_frames_where_a_low_foot_slides() {
        // One foot on the floor: still for 10 frames, then sliding at 0.9 m/s for 10 frames.
        let pos: Vec<Vec3> =
            (0..20).map(|f| Vec3::new(if f < 10 { 0.0 } else { (f - 9) as f64 * 3.0 }, 1.0, 0.0)).collect();
        let r = foot_skating_ratio(&pos, 1, &[0], 30.0, 100.0, ContactThresholds::default());
        // Pairs 9..18 move 3 cm per frame (0.9 m/s); the centred 5-frame average at pair 9 is
        // 3 × 0.9 / 5 = 0.54 m/s, also above 0.5: 10 of the 19 pairs skate.
        assert!((r - 10.0 / 19.0).abs() < 1e-9, "{r}");
        // Lifted off the floor, the same slide is not skating.
        let lifted: Vec<Vec3> =
            pos.iter().enumerate().map(|(f, p)| if f >= 10 { Vec3::new(p.x(), 30.0, 0.0) } else { *p }).collect();
        let r = foot_skating_ratio(&lifted, 1, &[0], 30.0, 100.0, ContactThresholds::default());
        assert_eq!(r, 0.0);
    }
}
