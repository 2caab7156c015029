//! Foot sliding, penetration and float, measured the way motion-generation papers do: per
//! planted foot, how far it travels along the floor while it is planted, and how far its joints
//! sink below or hover above the heights at which real feet are planted.
//!
//! Unlike [`crate::contacts::foot_skating_ratio`] (any low, fast foot counts, so normal heel
//! strike and toe-off do and real capture scores ~30–45 %), this reads only the frames a contact
//! label calls planted: real capture scores near zero on it, and a model whose planted feet slide
//! does not.
//!
//! Figures are sums, so that the clips of a set pool by [`FootSliding::add`] and means are taken
//! once over all contacts (a short clip does not weigh as much as a long one).

use crate::geom::Vec3;

/// A contact span that travels further than this along the floor counts as sliding (2.5 cm).
pub const SLIDING_CONTACT_M: f64 = 0.025;

/// `contacts[f][k]`, a probability or a 0/1 label, counts as planted above this.
const PLANTED: f64 = 0.5;

/// Sliding of planted feet, pooled over contact spans: runs of ≥ 2 frames in which a foot (its
/// ankle or its toe joint) is planted; a single planted frame has no duration to slide over.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FootSliding {
    /// Contact spans.
    pub contacts: usize,
    /// Spans whose horizontal travel exceeds [`SLIDING_CONTACT_M`].
    pub sliding_contacts: usize,
    /// Total time in those spans, in seconds (a span of `k` frames lasts `k − 1` frame steps).
    pub contact_s: f64,
    /// Total horizontal travel of the planted feet over their spans, in metres.
    pub travel_m: f64,
}

impl FootSliding {
    /// Pools `other` into `self`.
    pub fn add(&mut self, other: &FootSliding) {
        self.contacts += other.contacts;
        self.sliding_contacts += other.sliding_contacts;
        self.contact_s += other.contact_s;
        self.travel_m += other.travel_m;
    }

    /// Mean horizontal travel per contact, in cm (0 with no contact).
    pub fn cm_per_contact(&self) -> f64 {
        if self.contacts == 0 {
            0.0
        } else {
            100.0 * self.travel_m / self.contacts as f64
        }
    }

    /// Horizontal travel per second of contact, in cm/s: the mean speed of a planted foot.
    pub fn cm_per_second(&self) -> f64 {
        if self.contact_s == 0.0 {
            0.0
        } else {
            100.0 * self.travel_m / self.contact_s
        }
    }

    /// Share of contacts sliding further than [`SLIDING_CONTACT_M`].
    pub fn sliding_share(&self) -> f64 {
        if self.contacts == 0 {
            0.0
        } else {
            self.sliding_contacts as f64 / self.contacts as f64
        }
    }
}

/// Foot sliding of one clip: world positions `[frame * joints + joint]` in skeleton units,
/// `contacts[f][k]` for foot joint `feet[k]` (left ankle, left toe, right ankle, right toe;
/// planted above 0.5).
///
/// A foot is planted while its ankle or its toe is. It travels, from one frame to the next, as
/// far as the least-moving of its joints planted in both frames: a foot rolling over its heel or
/// its toes pivots there, and the joint above the pivot (the ankle at heel strike, the ankle
/// again at toe-off) moves without the foot sliding.
pub fn foot_sliding(
    positions: &[Vec3],
    joints: usize,
    feet: &[usize; 4],
    contacts: &[[f64; 4]],
    fps: f64,
    units_per_metre: f64,
) -> FootSliding {
    let frames = (positions.len() / joints.max(1)).min(contacts.len());
    let planar_step = |g: usize, k: usize| {
        let d = positions[(g + 1) * joints + feet[k]] - positions[g * joints + feet[k]];
        (d.x() * d.x() + d.z() * d.z()).sqrt()
    };
    let mut out = FootSliding::default();
    for foot in [[0, 1], [2, 3]] {
        let planted_joint = |f: usize, k: usize| contacts[f][k] > PLANTED;
        let planted = |f: usize| foot.iter().any(|&k| planted_joint(f, k));
        let step = |g: usize| {
            let both: Vec<f64> = foot
                .iter()
                .filter(|&&k| planted_joint(g, k) && planted_joint(g + 1, k))
                .map(|&k| planar_step(g, k))
                .collect();
            let steps = if both.is_empty() { foot.iter().map(|&k| planar_step(g, k)).collect() } else { both };
            steps.into_iter().fold(f64::INFINITY, f64::min)
        };
        let mut f = 0;
        while f < frames {
            if !planted(f) {
                f += 1;
                continue;
            }
            let start = f;
            while f < frames && planted(f) {
                f += 1;
            }
            if f - start < 2 {
                continue;
            }
            let travel = (start..f - 1).map(step).sum::<f64>() / units_per_metre;
            out.contacts += 1;
            out.sliding_contacts += usize::from(travel > SLIDING_CONTACT_M);
            out.contact_s += (f - 1 - start) as f64 / fps;
            out.travel_m += travel;
        }
    }
    out
}

/// How far the feet sink below, and hover above, the heights at which feet are planted,
/// pooled like [`FootSliding`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FloorContact {
    pub frames: usize,
    /// Sum over frames of the depth of the deepest foot joint below its planted height, metres.
    pub penetration_m: f64,
    /// (frame, foot joint) entries labelled planted.
    pub planted: usize,
    /// Sum over planted entries of the joint's height above its planted height, metres.
    pub float_m: f64,
}

impl FloorContact {
    pub fn add(&mut self, other: &FloorContact) {
        self.frames += other.frames;
        self.penetration_m += other.penetration_m;
        self.planted += other.planted;
        self.float_m += other.float_m;
    }

    /// Mean depth of the deepest foot below its planted height per frame, in cm.
    pub fn penetration_cm(&self) -> f64 {
        if self.frames == 0 {
            0.0
        } else {
            100.0 * self.penetration_m / self.frames as f64
        }
    }

    /// Mean height of a planted foot joint above its planted height, in cm.
    pub fn float_cm(&self) -> f64 {
        if self.planted == 0 {
            0.0
        } else {
            100.0 * self.float_m / self.planted as f64
        }
    }
}

/// Penetration and float of one clip against `planted_heights` (one per foot joint, in skeleton
/// units: see [`planted_heights`]).
pub fn floor_contact(
    positions: &[Vec3],
    joints: usize,
    feet: &[usize; 4],
    contacts: &[[f64; 4]],
    planted_heights: &[f64; 4],
    units_per_metre: f64,
) -> FloorContact {
    let frames = (positions.len() / joints.max(1)).min(contacts.len());
    let mut out = FloorContact { frames, ..FloorContact::default() };
    for (f, row) in contacts.iter().enumerate().take(frames) {
        let height = |k: usize| positions[f * joints + feet[k]].y() - planted_heights[k];
        let deepest = (0..4).map(height).fold(f64::INFINITY, f64::min);
        out.penetration_m += (-deepest).max(0.0) / units_per_metre;
        for (k, &c) in row.iter().enumerate() {
            if c > PLANTED {
                out.planted += 1;
                out.float_m += height(k).max(0.0) / units_per_metre;
            }
        }
    }
    out
}

/// The height at which each foot joint is planted: the median of its height over the frames
/// labelled planted in `clips` (world positions and contacts, as [`foot_sliding`] takes them).
/// `None` for a joint that is never planted.
pub fn planted_heights<'a>(
    clips: impl IntoIterator<Item = (&'a [Vec3], &'a [[f64; 4]])>,
    joints: usize,
    feet: &[usize; 4],
) -> [Option<f64>; 4] {
    let mut heights: [Vec<f64>; 4] = Default::default();
    for (positions, contacts) in clips {
        let frames = (positions.len() / joints.max(1)).min(contacts.len());
        for (f, row) in contacts.iter().enumerate().take(frames) {
            for k in 0..4 {
                if row[k] > PLANTED {
                    heights[k].push(positions[f * joints + feet[k]].y());
                }
            }
        }
    }
    heights.map(|mut h| {
        h.sort_by(f64::total_cmp);
        h.get(h.len() / 2).copied()
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const FEET: [usize; 4] = [0, 1, 2, 3];

    /// Four foot joints at rest 2 cm above y = 0 (units cm) for `frames` frames; `edit` moves them.
    fn feet(frames: usize, edit: impl Fn(usize, usize) -> Vec3) -> Vec<Vec3> {
        let edit = &edit;
        (0..frames).flat_map(|f| (0..4).map(move |k| Vec3::new(10.0 * k as f64, 2.0, 0.0) + edit(f, k))).collect()
    }

    #[test]
    fn a_still_planted_foot_does_not_slide() {
        let pos = feet(30, |_, _| Vec3::ZERO);
        let s = foot_sliding(&pos, 4, &FEET, &vec![[1.0; 4]; 30], 30.0, 100.0);
        assert_eq!((s.contacts, s.sliding_contacts), (2, 0));
        assert_eq!(s.cm_per_contact(), 0.0);
        assert!((s.contact_s - 2.0 * 29.0 / 30.0).abs() < 1e-12);
    }

    #[test]
    fn a_foot_dragged_3_cm_during_its_contact_slides_3_cm() {
        // The left foot (joints 0 and 1) planted in frames 5..15 and dragged 3 cm along x over
        // them, in 0.33 cm steps; the right foot is planted and still for the whole clip.
        let drag = |f: usize| Vec3::new(3.0 * (f.clamp(5, 14) - 5) as f64 / 9.0, 0.0, 0.0);
        let pos = feet(20, |f, k| if k < 2 { drag(f) } else { Vec3::ZERO });
        let left = |f: usize| if (5..15).contains(&f) { 0.9 } else { 0.1 };
        let contacts: Vec<[f64; 4]> = (0..20).map(|f| [left(f), left(f), 1.0, 1.0]).collect();
        let s = foot_sliding(&pos, 4, &FEET, &contacts, 30.0, 100.0);
        assert_eq!((s.contacts, s.sliding_contacts), (2, 1));
        assert!((s.travel_m - 0.03).abs() < 1e-12, "{}", s.travel_m);
        assert!((s.cm_per_contact() - 1.5).abs() < 1e-9);
        assert!((s.sliding_share() - 0.5).abs() < 1e-12);
        // 3 cm over 9 + 19 frame steps of contact.
        assert!((s.cm_per_second() - 3.0 / (28.0 / 30.0)).abs() < 1e-9, "{}", s.cm_per_second());
        // Vertical motion is not sliding: lifting the foot 3 cm while "planted" travels nothing.
        let lifted = feet(20, |f, k| if k < 2 { Vec3::new(0.0, drag(f).x(), 0.0) } else { Vec3::ZERO });
        assert_eq!(foot_sliding(&lifted, 4, &FEET, &contacts, 30.0, 100.0).travel_m, 0.0);
    }

    #[test]
    fn a_foot_rolling_over_its_planted_toe_does_not_slide() {
        // The left ankle moves 4 cm forward while the left toe, planted with it, stays: the foot
        // pivots on its toe. Planted alone, the same ankle path is a 4 cm slide.
        let pos = feet(10, |f, k| if k == 0 { Vec3::new(0.0, 0.0, 4.0 * f as f64 / 9.0) } else { Vec3::ZERO });
        let both = vec![[1.0, 1.0, 0.0, 0.0]; 10];
        assert_eq!(foot_sliding(&pos, 4, &FEET, &both, 30.0, 100.0).travel_m, 0.0);
        let ankle = vec![[1.0, 0.0, 0.0, 0.0]; 10];
        let s = foot_sliding(&pos, 4, &FEET, &ankle, 30.0, 100.0);
        assert!((s.travel_m - 0.04).abs() < 1e-12 && s.sliding_contacts == 1, "{s:?}");
    }

    #[test]
    fn sets_pool_over_contacts() {
        let mut a = FootSliding { contacts: 1, sliding_contacts: 1, contact_s: 0.5, travel_m: 0.04 };
        a.add(&FootSliding { contacts: 3, sliding_contacts: 0, contact_s: 1.5, travel_m: 0.0 });
        assert!((a.cm_per_contact() - 1.0).abs() < 1e-12);
        assert!((a.cm_per_second() - 2.0).abs() < 1e-12);
        assert_eq!(a.sliding_share(), 0.25);
        assert_eq!(FootSliding::default().cm_per_contact(), 0.0);
    }

    #[test]
    fn penetration_and_float_against_planted_heights() {
        // All feet planted at 2 cm for 10 frames, then foot 2 sinks 1.5 cm for 10 frames while
        // foot 3 hovers 4 cm above its height.
        let pos = feet(20, |f, k| match (f >= 10, k) {
            (true, 2) => Vec3::new(0.0, -1.5, 0.0),
            (true, 3) => Vec3::new(0.0, 4.0, 0.0),
            _ => Vec3::ZERO,
        });
        let contacts = vec![[1.0; 4]; 20];
        let clips = [(pos.as_slice(), contacts.as_slice())];
        // Median of foot 2's heights (ten at 2 cm, ten at 0.5 cm) is the upper middle one.
        assert_eq!(planted_heights(clips, 4, &FEET), [Some(2.0), Some(2.0), Some(2.0), Some(6.0)]);
        let g = floor_contact(&pos, 4, &FEET, &contacts, &[2.0; 4], 100.0);
        assert!((g.penetration_cm() - 0.75).abs() < 1e-9, "{}", g.penetration_cm());
        assert!((g.float_cm() - 4.0 * 10.0 / 80.0).abs() < 1e-9, "{}", g.float_cm());
        // Unplanted frames do not float.
        let free = floor_contact(&pos, 4, &FEET, &vec![[0.0; 4]; 20], &[2.0; 4], 100.0);
        assert_eq!((free.planted, free.float_cm()), (0, 0.0));
        assert_eq!(planted_heights([(pos.as_slice(), &[[0.0; 4]; 20][..])], 4, &FEET), [None; 4]);
    }
}
