//! Hand-built rigs with the hierarchies and naming schemes of real ones, for tests across the
//! workspace (no data file needed): the CMU 31-joint skeleton, Mixamo's, Bandai-Namco's (whose
//! rest pose is no pose: every bone along its joint's X axis) and a Blender-named rig without toes.
//! All share one body, so that a clip carried between them can be compared joint by joint.

use super::reference::{arc, Pose};
use crate::geom::{Axis, Quat, Vec3};
use crate::skeleton::{Channel, Joint, Skeleton};

/// One joint of a fixture: name, parent's name, world position in a T-pose (cm, Y up, facing
/// +Z, left +X), and an End Site position.
type Spec = (&'static str, Option<&'static str>, [f64; 3], Option<[f64; 3]>);

/// A [`Spec`] with owned names (mirrored and prefixed joints).
type Owned = (String, Option<String>, [f64; 3], Option<[f64; 3]>);

/// How a fixture's local frames lie.
#[derive(Clone, Copy, PartialEq)]
enum Frames {
    /// Every frame along the world axes: the rest pose is the T-pose.
    World,
    /// Each joint's X axis along its bone, turned about it by a different angle per joint: the
    /// rest pose (identity rotations) is no standing body.
    AlongBones,
}

fn mirror(specs: &[Spec], rename: impl Fn(&str) -> String) -> Vec<Owned> {
    specs
        .iter()
        .map(|(n, p, pos, end)| {
            (rename(n), p.map(&rename), [-pos[0], pos[1], pos[2]], end.map(|e| [-e[0], e[1], e[2]]))
        })
        .collect()
}

/// The body's joints for one side (left), in the shared body's positions.
const ARM: [[f64; 3]; 4] = [[17.0, 140.0, 0.0], [45.0, 140.0, 0.0], [70.0, 140.0, 0.0], [78.0, 140.0, 0.0]];
const LEG: [[f64; 3]; 5] = [[9.0, 90.0, 0.0], [9.0, 50.0, 0.0], [9.0, 9.0, 0.0], [9.0, 1.0, 13.0], [9.0, 1.0, 18.0]];

fn build(joints: Vec<Owned>, frames: Frames, six_channels: bool) -> (Skeleton, Pose) {
    let index = |name: &str| joints.iter().position(|j| j.0 == name).expect("fixture parents come first");
    // World orientation of each joint's frame in the T-pose.
    let frame: Vec<Quat> = (0..joints.len())
        .map(|j| {
            if frames == Frames::World {
                return Quat::IDENTITY;
            }
            let pos = Vec3(joints[j].2);
            let child =
                joints.iter().find(|c| c.1.as_deref() == Some(joints[j].0.as_str()) && (Vec3(c.2) - pos).norm() > 1e-9);
            let target = child.map(|c| Vec3(c.2)).or(joints[j].3.map(Vec3));
            let bone = target.and_then(|t| (t - pos).normalized()).unwrap_or(Vec3::Y);
            Quat::from_axis_angle(bone, 0.4 * j as f64 + 0.3) * arc(Vec3::X, bone)
        })
        .collect();
    let order = [Axis::Z, Axis::Y, Axis::X];
    let mut sk = Skeleton { joints: Vec::new() };
    let mut standing = Pose { rotations: Vec::new(), translations: Vec::new() };
    for (j, (name, parent, pos, end)) in joints.iter().enumerate() {
        let parent = parent.as_deref().map(index);
        let (parent_frame, parent_pos) =
            parent.map(|p| (frame[p], Vec3(joints[p].2))).unwrap_or((Quat::IDENTITY, Vec3::ZERO));
        let offset = parent_frame.conjugate().rotate(Vec3(*pos) - parent_pos);
        let mut channels: Vec<Channel> = order.iter().map(|a| Channel::Rotation(*a)).collect();
        if parent.is_none() || six_channels {
            channels.splice(0..0, [Axis::X, Axis::Y, Axis::Z].map(Channel::Position));
        }
        let end_sites = end.map(|e| vec![frame[j].conjugate().rotate(Vec3(e) - Vec3(*pos))]).unwrap_or_default();
        sk.joints.push(Joint { name: name.clone(), parent, offset, channels, end_sites });
        standing.rotations.push(parent_frame.conjugate() * frame[j]);
        standing.translations.push(offset);
    }
    (sk, standing)
}

fn owned(specs: &[Spec]) -> Vec<Owned> {
    specs.iter().map(|(n, p, pos, e)| (n.to_string(), p.map(str::to_string), *pos, *e)).collect()
}

fn with_mirrored(centre: &[Spec], left: &[Spec], rename: impl Fn(&str) -> String) -> Vec<Owned> {
    let mut all = owned(centre);
    all.extend(owned(left));
    all.extend(mirror(left, rename));
    all
}

/// Re-orders joints parents-first, depth-first (as a BVH file lists them).
fn depth_first(joints: Vec<Owned>) -> Vec<Owned> {
    fn visit(name: &str, all: &[Owned], out: &mut Vec<Owned>) {
        let me = all.iter().find(|j| j.0 == name).expect("a listed joint");
        out.push(me.clone());
        for child in all.iter().filter(|j| j.1.as_deref() == Some(name)) {
            visit(&child.0, all, out);
        }
    }
    let root = joints.iter().find(|j| j.1.is_none()).expect("a root").0.clone();
    let mut out = Vec::new();
    visit(&root, &joints, &mut out);
    out
}

fn side_swap<'a>(from: &'a str, to: &'a str) -> impl Fn(&str) -> String + 'a {
    move |n: &str| n.replacen(from, to, 1)
}

/// The CMU 31-joint skeleton (the Xia data's): stacked helper joints (`LHipJoint`, `LowerBack`,
/// `Neck`, finger bases) with zero offsets, frames along the world axes, a T-pose rest.
pub fn cmu_like() -> Skeleton {
    let centre: [Spec; 7] = [
        ("Hips", None, [0.0, 95.0, 0.0], None),
        ("LowerBack", Some("Hips"), [0.0, 95.0, 0.0], None),
        ("Spine", Some("LowerBack"), [0.0, 107.0, 0.0], None),
        ("Spine1", Some("Spine"), [0.0, 125.0, 0.0], None),
        ("Neck", Some("Spine1"), [0.0, 125.0, 0.0], None),
        ("Neck1", Some("Neck"), [0.0, 140.0, 0.0], None),
        ("Head", Some("Neck1"), [0.0, 155.0, 0.0], Some([0.0, 172.0, 0.0])),
    ];
    let left: [Spec; 12] = [
        ("LeftShoulder", Some("Spine1"), [0.0, 125.0, 0.0], None),
        ("LeftArm", Some("LeftShoulder"), ARM[0], None),
        ("LeftForeArm", Some("LeftArm"), ARM[1], None),
        ("LeftHand", Some("LeftForeArm"), ARM[2], None),
        ("LeftFingerBase", Some("LeftHand"), ARM[2], None),
        ("LeftHandIndex1", Some("LeftFingerBase"), [74.0, 140.0, 0.0], Some(ARM[3])),
        ("LThumb", Some("LeftHand"), ARM[2], Some([72.0, 140.0, 3.0])),
        ("LHipJoint", Some("Hips"), [0.0, 95.0, 0.0], None),
        ("LeftUpLeg", Some("LHipJoint"), LEG[0], None),
        ("LeftLeg", Some("LeftUpLeg"), LEG[1], None),
        ("LeftFoot", Some("LeftLeg"), LEG[2], None),
        ("LeftToeBase", Some("LeftFoot"), LEG[3], Some(LEG[4])),
    ];
    // `LeftArm` → `RightArm`, `LHipJoint` → `RHipJoint`, `LThumb` → `RThumb`.
    let rename = |n: &str| match (n.strip_prefix("Left"), n.strip_prefix('L')) {
        (Some(rest), _) => format!("Right{rest}"),
        (None, Some(rest)) => format!("R{rest}"),
        _ => n.to_string(),
    };
    build(depth_first(with_mirrored(&centre, &left, rename)), Frames::World, false).0
}

/// Mixamo's rig, its names behind `prefix` (`"mixamorig:"` or `""`): a T-pose rest.
pub fn mixamo_like(prefix: &str) -> Skeleton {
    let centre: [Spec; 7] = [
        ("Hips", None, [0.0, 95.0, 0.0], None),
        ("Spine", Some("Hips"), [0.0, 105.0, 0.0], None),
        ("Spine1", Some("Spine"), [0.0, 115.0, 0.0], None),
        ("Spine2", Some("Spine1"), [0.0, 128.0, 0.0], None),
        ("Neck", Some("Spine2"), [0.0, 145.0, 0.0], None),
        ("Head", Some("Neck"), [0.0, 155.0, 0.0], None),
        ("HeadTop_End", Some("Head"), [0.0, 175.0, 0.0], Some([0.0, 176.0, 0.0])),
    ];
    let left: [Spec; 10] = [
        ("LeftShoulder", Some("Spine2"), [5.0, 140.0, 0.0], None),
        ("LeftArm", Some("LeftShoulder"), ARM[0], None),
        ("LeftForeArm", Some("LeftArm"), ARM[1], None),
        ("LeftHand", Some("LeftForeArm"), ARM[2], None),
        ("LeftHandIndex1", Some("LeftHand"), ARM[3], Some([80.0, 140.0, 0.0])),
        ("LeftUpLeg", Some("Hips"), LEG[0], None),
        ("LeftLeg", Some("LeftUpLeg"), LEG[1], None),
        ("LeftFoot", Some("LeftLeg"), LEG[2], None),
        ("LeftToeBase", Some("LeftFoot"), LEG[3], None),
        ("LeftToe_End", Some("LeftToeBase"), LEG[4], Some([9.0, 1.0, 19.0])),
    ];
    let mut joints = depth_first(with_mirrored(&centre, &left, side_swap("Left", "Right")));
    for j in &mut joints {
        j.0 = format!("{prefix}{}", j.0);
        j.1 = j.1.as_ref().map(|p| format!("{prefix}{p}"));
    }
    build(joints, Frames::World, false).0
}

fn bandai_namco_joints() -> Vec<Owned> {
    let centre: [Spec; 6] = [
        ("joint_Root", None, [0.0, 0.0, 0.0], None),
        ("Hips", Some("joint_Root"), [0.0, 95.0, 0.0], None),
        ("Spine", Some("Hips"), [0.0, 110.0, 0.0], None),
        ("Chest", Some("Spine"), [0.0, 122.0, 0.0], None),
        ("Neck", Some("Chest"), [0.0, 140.0, 0.0], None),
        ("Head", Some("Neck"), [0.0, 150.0, 0.0], Some([0.0, 165.0, 0.0])),
    ];
    let left: [Spec; 8] = [
        ("Shoulder_L", Some("Chest"), [5.0, 138.0, 0.0], None),
        ("UpperArm_L", Some("Shoulder_L"), ARM[0], None),
        ("LowerArm_L", Some("UpperArm_L"), ARM[1], None),
        ("Hand_L", Some("LowerArm_L"), ARM[2], Some(ARM[3])),
        ("UpperLeg_L", Some("Hips"), LEG[0], None),
        ("LowerLeg_L", Some("UpperLeg_L"), LEG[1], None),
        ("Foot_L", Some("LowerLeg_L"), LEG[2], None),
        ("Toes_L", Some("Foot_L"), LEG[3], Some(LEG[4])),
    ];
    depth_first(with_mirrored(&centre, &left, side_swap("_L", "_R")))
}

/// Bandai-Namco's 22-joint rig: a ground joint above the hips, six channels on every joint, and
/// every joint's X axis along its bone, so that its rest pose is no standing body.
pub fn bandai_namco_like() -> Skeleton {
    build(bandai_namco_joints(), Frames::AlongBones, true).0
}

/// [`bandai_namco_like`]'s T-pose, as local rotations and translations.
pub fn bandai_namco_like_standing() -> Pose {
    build(bandai_namco_joints(), Frames::AlongBones, true).1
}

/// A rig named the way Blender's human meta-rig names its bones (`thigh.L`, `shin.L`), with a
/// twist helper in each forearm and no toe joints: its names match no built-in map.
pub fn blender_like() -> Skeleton {
    let centre: [Spec; 5] = [
        ("pelvis", None, [0.0, 95.0, 0.0], None),
        ("spine.001", Some("pelvis"), [0.0, 108.0, 0.0], None),
        ("chest", Some("spine.001"), [0.0, 124.0, 0.0], None),
        ("neck", Some("chest"), [0.0, 142.0, 0.0], None),
        ("head", Some("neck"), [0.0, 152.0, 0.0], Some([0.0, 170.0, 0.0])),
    ];
    let left: [Spec; 8] = [
        ("shoulder.L", Some("chest"), [4.0, 139.0, 0.0], None),
        ("upper_arm.L", Some("shoulder.L"), ARM[0], None),
        ("forearm.L", Some("upper_arm.L"), ARM[1], None),
        ("forearm_twist.L", Some("forearm.L"), [57.0, 140.0, 0.0], None),
        ("hand.L", Some("forearm_twist.L"), ARM[2], Some(ARM[3])),
        ("thigh.L", Some("pelvis"), LEG[0], None),
        ("shin.L", Some("thigh.L"), LEG[1], None),
        ("foot.L", Some("shin.L"), LEG[2], Some(LEG[3])),
    ];
    build(depth_first(with_mirrored(&centre, &left, side_swap(".L", ".R"))), Frames::World, false).0
}
