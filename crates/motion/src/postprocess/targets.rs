//! Where the foot clean-up puts each foot joint, frame by frame: pinned over its predicted
//! contact runs (flicker between them closed), blended back to its own path around them, left
//! alone elsewhere.

use crate::filter::gaussian_kernel;
use crate::geom::Vec3;

/// Contact runs `[start, end)` of one foot, thresholded at 0.5.
pub(super) fn contact_runs(contacts: &[[f64; 4]], k: usize) -> Vec<(usize, usize)> {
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

/// `contacts` with the short runs whose foot joint stays within `max_drift` (world units) of
/// where it landed set to 0: that foot already holds still, and its pin would only add the
/// blend's jerk. Runs of at least `always_pinned` frames keep their contacts whatever their
/// drift: over a long contact even a slow drift adds up (a standing body's feet wander). The
/// runs judged are the ones the clean-up pins, flicker gaps closed ([`merge_flicker`]), so a
/// long contact broken by a flickering frame counts as long. A `max_drift` of 0 leaves every
/// run. `positions` are the clip's world joint positions, `joints`
/// per frame.
pub(super) fn leave_held_contacts(
    positions: &[Vec3],
    joints: usize,
    feet: &[usize; 4],
    contacts: &[[f64; 4]],
    max_drift: f64,
    always_pinned: usize,
) -> Vec<[f64; 4]> {
    let mut out = contacts.to_vec();
    if max_drift <= 0.0 {
        return out;
    }
    let frames = contacts.len().min(positions.len() / joints);
    for (k, &foot) in feet.iter().enumerate() {
        let at = |f: usize| positions[f * joints + foot];
        for (s, e) in merge_flicker(&contact_runs(&contacts[..frames], k)) {
            let drift = (s..e).map(|f| (at(f) - at(s)).norm()).fold(0.0, f64::max);
            if drift < max_drift && e - s < always_pinned {
                out[s..e].iter_mut().for_each(|c| c[k] = 0.0);
            }
        }
    }
    out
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
/// the edge ([`super::PostProcess::hold_back`]).
pub(super) fn foot_targets(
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

#[cfg(test)]
mod tests {
    use super::*;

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
    fn short_contacts_that_already_hold_are_left_unpinned_and_long_or_sliding_ones_kept() {
        // One joint per foot, in cm: foot 0 holds over a short contact (0.5 cm), foot 1 slides
        // 5 cm over one, foot 2 holds over a long one, foot 3 never touches the ground.
        let frames = 40;
        let positions: Vec<Vec3> = (0..frames)
            .flat_map(|f| {
                let t = f as f64 / 10.0;
                [
                    Vec3::new(0.5 * t.min(1.0), 0.0, 0.0),
                    Vec3::new(5.0 * t.min(1.0), 0.0, 0.0),
                    Vec3::new(0.01 * t, 0.0, 0.0),
                    Vec3::ZERO,
                ]
            })
            .collect();
        let contacts: Vec<[f64; 4]> =
            (0..frames).map(|f| [(f < 10) as u8 as f64, (f < 10) as u8 as f64, (f < 30) as u8 as f64, 0.0]).collect();
        let held = leave_held_contacts(&positions, 4, &[0, 1, 2, 3], &contacts, 2.5, 24);
        for (f, (got, had)) in held.iter().zip(&contacts).enumerate() {
            assert_eq!(got[0], 0.0, "frame {f}: the holding foot's short contact is left");
            assert_eq!(got[1..], had[1..], "frame {f}: the sliding, the long and the absent contacts stay");
        }
        assert_eq!(leave_held_contacts(&positions, 4, &[0, 1, 2, 3], &contacts, 0.0, 24), contacts);
        assert_eq!(
            leave_held_contacts(&positions, 4, &[0, 1, 2, 3], &contacts, 2.5, 10),
            contacts,
            "10 frames is long"
        );
    }

    #[test]
    fn a_long_held_contact_broken_by_flicker_counts_as_long() {
        // One foot holds still over frames 0..31, its contact flickering off at frame 15: two
        // 15-frame runs, one 31-frame contact once the flicker is closed. A second foot's two
        // short contacts 5 frames apart stay two short runs and are left unpinned.
        let frames = 40;
        let positions = vec![Vec3::ZERO; frames * 2];
        let contacts: Vec<[f64; 4]> = (0..frames)
            .map(|f| [(f < 31 && f != 15) as u8 as f64, (f < 8 || (13..21).contains(&f)) as u8 as f64, 0.0, 0.0])
            .collect();
        let held = leave_held_contacts(&positions, 2, &[0, 1, 0, 0], &contacts, 2.5, 24);
        for (f, (got, had)) in held.iter().zip(&contacts).enumerate() {
            assert_eq!(got[0], had[0], "frame {f}: the long contact stays pinned");
            assert_eq!(got[1], 0.0, "frame {f}: the two short held contacts are left");
        }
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
