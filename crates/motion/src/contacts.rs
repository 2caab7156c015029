//! Foot contacts from foot height *and* speed, with thresholds in metres and metres per second
//! converted by the skeleton's scale and the frame rate.

use serde::{Deserialize, Serialize};
use stylemotion_motion::Vec3;

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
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

/// Contacts of the given joints (frame-major `[frame][k]`), from world positions (`[frame * joints + joint]`).
///
/// A joint's floor level is the 5th percentile of its height over the clip: feet differ in how
/// high their joint sits above the sole (ankle vs toe), and datasets differ in where the floor is.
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
        let mut heights: Vec<f64> = (0..frames).map(|f| p(f).y()).collect();
        heights.sort_by(f64::total_cmp);
        let floor = heights.get(frames / 20).copied().unwrap_or(0.0);
        for (f, row) in out.iter_mut().enumerate() {
            let (a, b) = (f.saturating_sub(1), (f + 1).min(frames - 1));
            let step = if b > a { (p(b) - p(a)).norm() / (b - a) as f64 } else { 0.0 };
            row[k] = p(f).y() - floor < max_h && step < max_step;
        }
    }
    out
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
}
