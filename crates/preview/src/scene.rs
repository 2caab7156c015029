//! What a preview shows, independent of the output format: world positions per frame, the bones,
//! foot contacts, and the scale.

use stylemotion_motion::contacts::{foot_contacts, ContactThresholds};
use stylemotion_motion::kinematics::world_positions;
use stylemotion_motion::{Motion, Side, Vec3};

/// A clip ready to draw.
pub struct Scene {
    pub frames: usize,
    pub fps: f64,
    /// `positions[frame][joint]`.
    pub positions: Vec<Vec<Vec3>>,
    /// (parent, child) joint pairs, plus a side for colouring.
    pub bones: Vec<(usize, usize, Option<Side>)>,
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
        let bones = sk
            .joints
            .iter()
            .enumerate()
            .filter_map(|(j, joint)| joint.parent.map(|p| (p, j, stylemotion_motion::skeleton::side_of(&joint.name))))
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
            feet,
            contacts,
            pelvis,
            units_per_metre,
            floor: if floor.is_finite() { floor } else { 0.0 },
        }
    }
}
