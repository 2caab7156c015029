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
    RoundTrip {
        mean_m: sum / (frames * joints.len()).max(1) as f64,
        max_m: max,
        contact_agreement: contact_agreement((original, feet, units_per_metre), (back, feet, units_per_metre)),
    }
}

/// Share of (frame, foot joint) pairs whose contact (the data's rule) is the same in two clips of
/// the same frame rate, each given with its foot joints and units per metre: the clips may be
/// on different rigs.
pub fn contact_agreement(a: (&Motion, &[usize; 4], f64), b: (&Motion, &[usize; 4], f64)) -> f64 {
    let th = ContactThresholds::default();
    let contacts = |(m, feet, units): (&Motion, &[usize; 4], f64)| {
        foot_contacts(&world_positions(m), m.skeleton.len(), feet, m.fps(), units, th)
    };
    let (ca, cb) = (contacts(a), contacts(b));
    let frames = ca.len().min(cb.len());
    let same = (0..frames).map(|f| (0..4).filter(|&k| ca[f][k] == cb[f][k]).count()).sum::<usize>();
    if frames == 0 {
        1.0
    } else {
        same as f64 / (4 * frames) as f64
    }
}
