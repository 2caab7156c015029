//! Synthetic skeletons and motions with known structure, for tests across the workspace (no
//! real data needed): a small humanoid and a smooth, turning walk-like motion.

use std::path::Path;

use crate::bvh::to_bvh_string;
use crate::geom::{Axis, Quat, Vec3};
use crate::motion::Motion;
use crate::rng::SplitMix64;
use crate::skeleton::{Channel, Joint, Skeleton};

fn rot_channels(order: [Axis; 3]) -> Vec<Channel> {
    order.iter().map(|a| Channel::Rotation(*a)).collect()
}

fn pos_rot(order: [Axis; 3]) -> Vec<Channel> {
    let mut c = vec![Channel::Position(Axis::X), Channel::Position(Axis::Y), Channel::Position(Axis::Z)];
    c.extend(rot_channels(order));
    c
}

/// A 15-joint humanoid (Y up, facing +Z, left = +X). The root has 6 channels, the others 3, all
/// with the given rotation order; the head and hands end in End Sites.
pub fn humanoid(order: [Axis; 3]) -> Skeleton {
    let mut joints: Vec<Joint> = Vec::new();
    let mut add = |name: &str, parent: Option<usize>, offset: [f64; 3], end: Option<[f64; 3]>| {
        let channels = if parent.is_none() { pos_rot(order) } else { rot_channels(order) };
        joints.push(Joint {
            name: name.into(),
            parent,
            offset: Vec3(offset),
            channels,
            end_sites: end.map(|e| vec![Vec3(e)]).unwrap_or_default(),
        });
        joints.len() - 1
    };
    let hips = add("Hips", None, [0.0, 0.0, 0.0], None);
    let spine = add("Spine", Some(hips), [0.0, 10.0, 0.0], None);
    add("Head", Some(spine), [0.0, 40.0, 0.0], Some([0.0, 15.0, 0.0]));
    // Parents first and depth first, as a BVH file lists joints: arms under the spine, then legs.
    for (side, sx) in [("Left", 1.0), ("Right", -1.0)] {
        let arm = add(&format!("{side}Arm"), Some(spine), [sx * 18.0, 35.0, 0.0], None);
        let fore = add(&format!("{side}ForeArm"), Some(arm), [sx * 28.0, 0.0, 0.0], None);
        add(&format!("{side}Hand"), Some(fore), [sx * 25.0, 0.0, 0.0], Some([sx * 8.0, 0.0, 0.0]));
    }
    for (side, sx) in [("Left", 1.0), ("Right", -1.0)] {
        let up = add(&format!("{side}UpLeg"), Some(hips), [sx * 10.0, -5.0, 0.0], None);
        let leg = add(&format!("{side}Leg"), Some(up), [0.0, -40.0, 0.0], None);
        let foot = add(&format!("{side}Foot"), Some(leg), [0.0, -40.0, 0.0], None);
        add(&format!("{side}ToeBase"), Some(foot), [0.0, -5.0, 12.0], Some([0.0, 0.0, 5.0]));
    }
    Skeleton { joints }
}

/// [`humanoid`] whose legs end at the ankles: no toe joints (the feet end in End Sites), as
/// many public BVH files are.
pub fn humanoid_without_toes(order: [Axis; 3]) -> Skeleton {
    let full = humanoid(order);
    let kept: Vec<usize> = (0..full.len()).filter(|&j| !full.joints[j].name.contains("Toe")).collect();
    let joints = kept
        .iter()
        .map(|&j| {
            let mut joint = full.joints[j].clone();
            joint.parent = joint.parent.map(|p| kept.iter().position(|&k| k == p).expect("a kept parent"));
            if joint.name.ends_with("Foot") {
                joint.end_sites = vec![Vec3::new(0.0, -5.0, 12.0)];
            }
            joint
        })
        .collect();
    Skeleton { joints }
}

/// A smooth walking-like motion: sinusoidal joint rotations and a root moving and turning.
pub fn wavy_motion(skeleton: &Skeleton, frames: usize, fps: f64, seed: u64) -> Motion {
    let mut rng = SplitMix64::new(seed);
    let n = skeleton.len();
    let params: Vec<[f64; 6]> = (0..n).map(|_| std::array::from_fn(|_| rng.uniform_in(-1.0, 1.0))).collect();
    let mut m = Motion::rest(skeleton, frames, 1.0 / fps);
    for f in 0..frames {
        let t = f as f64 / fps;
        for (j, p) in params.iter().enumerate() {
            let angles = [
                0.6 * p[0] * (2.0 * t + p[3]).sin(),
                0.5 * p[1] * (3.0 * t + p[4]).sin(),
                0.4 * p[2] * (1.5 * t + p[5]).cos(),
            ];
            let q = Quat::from_euler([Axis::Z, Axis::X, Axis::Y], angles);
            m.rotations[f * n + j] = q;
        }
        // The root walks forward along a curve and turns slowly; its height bobs.
        let heading = 0.4 * t;
        m.rotations[f * n] = Quat::from_axis_angle(Vec3::Y, heading) * m.rotations[f * n];
        m.translations[f * n] = Vec3::new(50.0 * (0.3 * t).sin(), 90.0 + 2.0 * (6.0 * t).sin(), 100.0 * t);
    }
    m
}

/// A pendulum walk on [`humanoid`] at 30 fps: the root moves along +Z at 1.6 m/s while the
/// legs swing in opposite phase (0.3 rad, one stride per second), so that each foot is slow
/// near the middle of its stance and fast in its swing: contacts alternate between the feet.
pub fn walking_clip(frames: usize) -> Motion {
    let skeleton = humanoid([Axis::Z, Axis::X, Axis::Y]);
    let n = skeleton.len();
    let leg = |name: &str| skeleton.joints.iter().position(|j| j.name == name).expect("humanoid leg");
    let (left, right) = (leg("LeftUpLeg"), leg("RightUpLeg"));
    let fps = 30.0;
    let mut m = Motion::rest(&skeleton, frames, 1.0 / fps);
    for f in 0..frames {
        let t = f as f64 / fps;
        let swing = 0.3 * (std::f64::consts::TAU * t).sin();
        m.rotations[f * n + left] = Quat::from_axis_angle(Vec3::X, swing);
        m.rotations[f * n + right] = Quat::from_axis_angle(Vec3::X, -swing);
        m.translations[f * n] = Vec3::new(0.0, 90.0, 160.0 * t);
    }
    m
}

/// Writes a labelled dataset folder into `dir`: one wavy clip of `frames` frames at 30 fps per
/// (content, style) pair, named `clip{i}.bvh`, and the `labels.csv` that lists them.
pub fn write_labelled_folder(dir: &Path, labels: &[(&str, &str)], frames: usize) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)?;
    let sk = humanoid([Axis::Z, Axis::X, Axis::Y]);
    let mut csv = String::from("file,content,style\n");
    for (i, (content, style)) in labels.iter().enumerate() {
        let name = format!("clip{i}.bvh");
        std::fs::write(dir.join(&name), to_bvh_string(&wavy_motion(&sk, frames, 30.0, i as u64).to_bvh()))?;
        csv.push_str(&format!("{name},{content},{style}\n"));
    }
    std::fs::write(dir.join("labels.csv"), csv)
}
