//! How much of a clip survives a trip to another rig and back: the yardstick for retargeting.

use crate::contacts::{foot_contacts, ContactThresholds};
use crate::kinematics::world_positions;
use crate::motion::Motion;

/// Position error of a round trip, and how many foot contacts it kept.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RoundTrip {
    /// Mean and largest distance of the compared joints from where they were, in metres.
    pub mean_m: f64,
    pub max_m: f64,
    /// Share of (frame, foot joint) pairs whose contact (the data's rule) is unchanged.
    pub contact_agreement: f64,
}

/// Compares `back` with `original` (same skeleton and frame count) on `joints`, with the
/// contacts of the `feet` joints (left ankle, left toe, right ankle, right toe).
pub fn round_trip(
    original: &Motion,
    back: &Motion,
    joints: &[usize],
    feet: &[usize; 4],
    units_per_metre: f64,
) -> RoundTrip {
    let n = original.skeleton.len();
    let (a, b) = (world_positions(original), world_positions(back));
    let frames = original.frames().min(back.frames());
    let mut sum = 0.0;
    let mut max: f64 = 0.0;
    for f in 0..frames {
        for &j in joints {
            let d = (a[f * n + j] - b[f * n + j]).norm() / units_per_metre;
            sum += d;
            max = max.max(d);
        }
    }
    let th = ContactThresholds::default();
    let ca = foot_contacts(&a, n, feet, original.fps(), units_per_metre, th);
    let cb = foot_contacts(&b, n, feet, back.fps(), units_per_metre, th);
    let pairs = frames * 4;
    let same = (0..frames).map(|f| (0..4).filter(|&k| ca[f][k] == cb[f][k]).count()).sum::<usize>();
    RoundTrip {
        mean_m: sum / (frames * joints.len()).max(1) as f64,
        max_m: max,
        contact_agreement: if pairs == 0 { 1.0 } else { same as f64 / pairs as f64 },
    }
}
