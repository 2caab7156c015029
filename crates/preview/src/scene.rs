//! What a preview shows, independent of the output format: world positions per frame, the bones,
//! the head, foot contacts, and the scale.

use stylemotion_motion::contacts::{foot_contacts, ContactThresholds};
use stylemotion_motion::kinematics::world_positions;
use stylemotion_motion::skeleton::side_of;
use stylemotion_motion::{Motion, Side, Skeleton, Vec3};

/// Radius of the drawn head, in metres.
pub const HEAD_RADIUS_M: f64 = 0.11;
/// How far the head's centre sits beyond the head joint (which rigs put at the base of the skull),
/// along the neck, in metres.
const HEAD_CENTRE_M: f64 = 0.08;

/// A clip ready to draw.
pub struct Scene {
    pub frames: usize,
    pub fps: f64,
    /// `positions[frame][joint]`.
    pub positions: Vec<Vec<Vec3>>,
    /// (parent, child) joint pairs, plus a side for colouring.
    pub bones: Vec<(usize, usize, Option<Side>)>,
    /// The joints of the figure: the pelvis and everything under it.
    pub body: Vec<usize>,
    /// The head joint and its parent (the neck's direction places the head), when the rig has one.
    pub head: Option<(usize, usize)>,
    /// The hips, left then right, which give the direction the figure faces.
    pub hips: Option<(usize, usize)>,
    /// Foot joints and their contact flags per frame (empty when the skeleton has no feet).
    pub feet: Vec<usize>,
    pub contacts: Vec<Vec<bool>>,
    pub pelvis: usize,
    pub units_per_metre: f64,
    /// Height of the floor (lowest foot or joint height in the clip).
    pub floor: f64,
}

impl Scene {
    /// Builds the scene; contacts are computed from the motion unless given (`contacts[f][k]`
    /// for the skeleton's left ankle, left toe, right ankle, right toe).
    pub fn new(motion: &Motion, contacts: Option<Vec<Vec<bool>>>) -> Scene {
        let sk = &motion.skeleton;
        let n = sk.len();
        let flat = world_positions(motion);
        let frames = motion.frames();
        let positions: Vec<Vec<Vec3>> = (0..frames).map(|f| flat[f * n..(f + 1) * n].to_vec()).collect();
        let keys = sk.key_joints().ok();
        let units_per_metre = keys.map(|k| sk.estimate_units_per_metre(&k)).unwrap_or(100.0);
        // Only the body's bones: joints above the pelvis (a ground marker such as Bandai-Namco's
        // `joint_Root`) are not part of the figure.
        let pelvis = keys.map(|k| k.pelvis).unwrap_or(0);
        let in_body = |j: usize| sk.ancestors(j).contains(&pelvis);
        let body: Vec<usize> = (0..n).filter(|&j| in_body(j)).collect();
        let bones = sk
            .joints
            .iter()
            .enumerate()
            .filter_map(|(j, joint)| joint.parent.map(|p| (p, j, side_of(&joint.name))))
            .filter(|(p, j, _)| {
                // Zero-length bones (stacked joints) draw nothing.
                in_body(*p) && positions.first().is_some_and(|f0| (f0[*p] - f0[*j]).norm() > 1e-9)
            })
            .collect();
        let (feet, contacts) = match keys {
            Some(k) => {
                let c = contacts.unwrap_or_else(|| {
                    foot_contacts(&flat, n, &k.feet, motion.fps(), units_per_metre, ContactThresholds::default())
                });
                (k.feet.to_vec(), c)
            }
            None => (Vec::new(), Vec::new()),
        };
        let floor_joints: Vec<usize> = if feet.is_empty() { (0..n).collect() } else { feet.clone() };
        let floor =
            positions.iter().flat_map(|f| floor_joints.iter().map(move |&j| f[j].y())).fold(f64::INFINITY, f64::min);
        Scene {
            frames,
            fps: motion.fps(),
            positions,
            bones,
            body,
            head: head_joint(sk).filter(|&(h, _)| in_body(h)),
            hips: keys.map(|k| (k.left_hip, k.right_hip)),
            feet,
            contacts,
            pelvis,
            units_per_metre,
            floor: if floor.is_finite() { floor } else { 0.0 },
        }
    }

    /// Centre and radius of the head in frame `f`, in scene units.
    pub fn head_at(&self, f: usize) -> Option<(Vec3, f64)> {
        let (h, p) = self.head?;
        let pos = &self.positions[f];
        let along = (pos[h] - pos[p]).normalized().unwrap_or(Vec3::Y);
        let upm = self.units_per_metre;
        Some((pos[h] + along * (HEAD_CENTRE_M * upm), HEAD_RADIUS_M * upm))
    }

    /// The horizontal direction the hips face in frame `f` (the figure's front), when the rig
    /// has hips.
    pub fn facing_at(&self, f: usize) -> Option<Vec3> {
        let (l, r) = self.hips?;
        let across = self.positions[f][l] - self.positions[f][r];
        Vec3::new(-across.z(), 0.0, across.x()).normalized()
    }

    /// The pelvis on the floor in frame `f`: the root path.
    pub fn ground(&self, f: usize) -> Vec3 {
        let p = self.positions[f][self.pelvis];
        Vec3::new(p.x(), self.floor, p.z())
    }

    /// Every planted foot: each run of consecutive contact frames of a foot joint, where it stood.
    pub fn steps(&self) -> Vec<Step> {
        let mut steps = Vec::new();
        for (k, &j) in self.feet.iter().enumerate() {
            let planted = |f: usize| self.contacts.get(f).and_then(|r| r.get(k)).copied().unwrap_or(false);
            let mut f = 0;
            while f < self.frames {
                if !planted(f) {
                    f += 1;
                    continue;
                }
                let start = f;
                while f < self.frames && planted(f) {
                    f += 1;
                }
                let sum = (start..f).fold(Vec3::new(0.0, 0.0, 0.0), |s, g| s + self.positions[g][j]);
                let at = sum * (1.0 / (f - start) as f64);
                steps.push(Step { foot: k, start, end: f - 1, at: Vec3::new(at.x(), self.floor, at.z()) });
            }
        }
        steps
    }

    /// Duration in seconds.
    pub fn duration(&self) -> f64 {
        self.frames as f64 / self.fps
    }
}

/// A foot planted from frame `start` to `end` (inclusive), at `at` on the floor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Step {
    /// Which of [`Scene::feet`].
    pub foot: usize,
    pub start: usize,
    pub end: usize,
    pub at: Vec3,
}

/// The head joint as [`Skeleton::key_joints`] finds it (the first centre joint named `head`), and
/// its parent.
fn head_joint(sk: &Skeleton) -> Option<(usize, usize)> {
    let h =
        sk.joints.iter().position(|j| side_of(&j.name).is_none() && j.name.to_ascii_lowercase().contains("head"))?;
    Some((h, sk.joints[h].parent?))
}

#[cfg(test)]
mod tests {
    use super::*;
    use stylemotion_motion::synthetic::walking_clip;

    #[test]
    fn the_head_sits_above_the_head_joint_in_a_standing_pose() {
        let scene = Scene::new(&walking_clip(4), None);
        let (h, _) = scene.head.expect("the humanoid has a head");
        let (centre, radius) = scene.head_at(0).unwrap();
        assert!(centre.y() > scene.positions[0][h].y());
        assert!((radius / scene.units_per_metre - HEAD_RADIUS_M).abs() < 1e-12);
        assert!(scene.body.contains(&h) && scene.body.contains(&scene.pelvis));
        // The humanoid faces +Z.
        assert!((scene.facing_at(0).unwrap() - Vec3::new(0.0, 0.0, 1.0)).norm() < 1e-9);
    }

    #[test]
    fn steps_are_the_runs_of_contact_frames() {
        let clip = walking_clip(4);
        let flags =
            vec![vec![true, false, false, false], vec![true, false, true, false], vec![false; 4], vec![true; 4]];
        let scene = Scene::new(&clip, Some(flags));
        let steps: Vec<(usize, usize, usize)> = scene.steps().iter().map(|s| (s.foot, s.start, s.end)).collect();
        assert_eq!(steps, vec![(0, 0, 1), (0, 3, 3), (1, 3, 3), (2, 1, 1), (2, 3, 3), (3, 3, 3)]);
        assert!(scene.steps().iter().all(|s| s.at.y() == scene.floor));
    }
}
