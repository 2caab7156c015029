//! Finding which joint of a skeleton plays each role: built-in maps for the rigs stylemotion
//! knows by name (the CMU 31-joint skeleton of the Xia data, Mixamo, Bandai-Namco), a user's own
//! map (see [`super::map_file`]), and otherwise a guess from the joint names and the hierarchy.

use super::roles::{Role, RoleMap};
use crate::error::RigError;
use crate::skeleton::Side::{self, Left, Right};
use crate::skeleton::Skeleton;

/// A limb role of either side (`Role::Hand`), with the part's name on CMU/Mixamo and on
/// Bandai-Namco.
type LimbRole = fn(Side) -> Role;

/// A rig whose joint names stylemotion knows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum KnownRig {
    /// The CMU 31-joint skeleton (the Xia style data, as redistributed with Aberman et al.).
    Cmu,
    /// Mixamo's rig, with or without a `mixamorig:` prefix.
    Mixamo,
    /// Bandai-Namco's 22-joint rig (stylemotion's default model is trained on it).
    BandaiNamco,
}

impl KnownRig {
    pub const ALL: [KnownRig; 3] = [KnownRig::Cmu, KnownRig::Mixamo, KnownRig::BandaiNamco];

    pub fn label(self) -> &'static str {
        match self {
            KnownRig::Cmu => "CMU 31-joint",
            KnownRig::Mixamo => "Mixamo",
            KnownRig::BandaiNamco => "Bandai-Namco",
        }
    }

    /// The joint name of each role on this rig (without any namespace prefix).
    fn names(self) -> Vec<(Role, String)> {
        let centre: [(Role, &str); 5] = match self {
            KnownRig::Cmu => [
                (Role::Hips, "Hips"),
                (Role::Spine, "Spine"),
                (Role::Chest, "Spine1"),
                (Role::Neck, "Neck1"),
                (Role::Head, "Head"),
            ],
            KnownRig::Mixamo => [
                (Role::Hips, "Hips"),
                (Role::Spine, "Spine1"),
                (Role::Chest, "Spine2"),
                (Role::Neck, "Neck"),
                (Role::Head, "Head"),
            ],
            KnownRig::BandaiNamco => [
                (Role::Hips, "Hips"),
                (Role::Spine, "Spine"),
                (Role::Chest, "Chest"),
                (Role::Neck, "Neck"),
                (Role::Head, "Head"),
            ],
        };
        let mut names: Vec<(Role, String)> = centre.iter().map(|(r, n)| (*r, n.to_string())).collect();
        for side in [Left, Right] {
            let limb = |part: &str| match self {
                KnownRig::Cmu | KnownRig::Mixamo => format!("{}{part}", if side == Left { "Left" } else { "Right" }),
                KnownRig::BandaiNamco => format!("{part}_{}", if side == Left { "L" } else { "R" }),
            };
            let parts: [(LimbRole, &str, &str); 8] = [
                (Role::Shoulder, "Shoulder", "Shoulder"),
                (Role::UpperArm, "Arm", "UpperArm"),
                (Role::Forearm, "ForeArm", "LowerArm"),
                (Role::Hand, "Hand", "Hand"),
                (Role::UpperLeg, "UpLeg", "UpperLeg"),
                (Role::LowerLeg, "Leg", "LowerLeg"),
                (Role::Foot, "Foot", "Foot"),
                (Role::Toe, "ToeBase", "Toes"),
            ];
            for (role, cmu_or_mixamo, bandai_namco) in parts {
                let part = if self == KnownRig::BandaiNamco { bandai_namco } else { cmu_or_mixamo };
                names.push((role(side), limb(part)));
            }
        }
        names
    }

    /// The map of this rig onto `skeleton`, if every one of its joint names is there.
    fn map(self, skeleton: &Skeleton) -> Option<RoleMap> {
        let mut map = RoleMap::default();
        for (role, name) in self.names() {
            let joint = skeleton.joints.iter().position(|j| bare_name(&j.name) == name)?;
            map.set(role, Some(joint));
        }
        // The CMU skeleton is told from Mixamo's by its extra joints.
        let has = |n: &str| skeleton.joints.iter().any(|j| bare_name(&j.name) == n);
        match self {
            KnownRig::Cmu if !(has("LHipJoint") && has("LowerBack")) => None,
            _ => Some(map),
        }
    }
}

/// A joint name without a namespace prefix (`mixamorig:LeftArm` → `LeftArm`).
pub fn bare_name(name: &str) -> &str {
    name.rsplit(':').next().unwrap_or(name)
}

/// Where a skeleton's role map came from, for the report.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum MapSource {
    Known(KnownRig),
    Guessed,
    /// A map file (its path), with any roles it leaves out guessed.
    File(String),
}

/// A skeleton's role map and what the user should be told about it.
#[derive(Clone, Debug)]
pub struct RigMap {
    pub map: RoleMap,
    pub source: MapSource,
    /// Roles a map file named (the rest were guessed); empty otherwise.
    pub from_file: Vec<Role>,
}

impl RigMap {
    /// The built-in map when the skeleton is a rig stylemotion knows, else a guess.
    pub fn find(skeleton: &Skeleton) -> Result<RigMap, RigError> {
        for rig in KnownRig::ALL {
            if let Some(map) = rig.map(skeleton) {
                return Ok(RigMap { map, source: MapSource::Known(rig), from_file: Vec::new() });
            }
        }
        Ok(RigMap { map: guess(skeleton)?, source: MapSource::Guessed, from_file: Vec::new() })
    }

    /// Joints that play no role (they keep their own motion, or their rest pose).
    pub fn unmapped<'a>(&self, skeleton: &'a Skeleton) -> Vec<&'a str> {
        (0..skeleton.len())
            .filter(|&j| self.map.role_of(j).is_none())
            .map(|j| skeleton.joints[j].name.as_str())
            .collect()
    }

    /// A few lines that say which joint plays which role, and which joints play none.
    pub fn report(&self, skeleton: &Skeleton) -> String {
        let how = match &self.source {
            MapSource::Known(rig) => format!("the built-in {} map", rig.label()),
            MapSource::Guessed => "a guess from the joint names and hierarchy".into(),
            MapSource::File(path) => {
                let named = self.from_file.len();
                let guessed = self.map.pairs().count() - named;
                format!("{path} ({named} roles named, {guessed} guessed)")
            }
        };
        let pairs: Vec<String> =
            self.map.pairs().map(|(r, j)| format!("{}={}", r.name(), skeleton.joints[j].name)).collect();
        let absent: Vec<String> = Role::ALL.iter().filter(|r| self.map.get(**r).is_none()).map(|r| r.name()).collect();
        let unmapped = self.unmapped(skeleton);
        let mut out = format!("{} joints mapped by {how}: {}", pairs.len(), pairs.join(", "));
        if !absent.is_empty() {
            out.push_str(&format!("\n  roles this rig lacks: {}", absent.join(", ")));
        }
        if !unmapped.is_empty() {
            out.push_str(&format!("\n  joints that play no role: {}", unmapped.join(", ")));
        }
        out
    }
}

/// Guesses the role map of a skeleton from its structure: the pelvis, feet, toes, hands and head
/// are found by name ([`Skeleton::key_joints`]), the joints between them by the hierarchy, so
/// that a rig with any naming scheme maps as long as those five are recognisable.
pub fn guess(skeleton: &Skeleton) -> Result<RoleMap, RigError> {
    let keys = skeleton.key_joints()?;
    let mut map = RoleMap::default();
    let hips = keys.pelvis;
    map.set(Role::Hips, Some(hips));
    let head = skeleton
        .joints
        .iter()
        .enumerate()
        .filter(|(_, j)| crate::skeleton::side_of(&j.name).is_none() && j.name.to_ascii_lowercase().contains("head"))
        .min_by_key(|(i, _)| skeleton.depth(*i))
        .map(|(i, _)| i)
        .ok_or("no head joint found")?;
    map.set(Role::Head, Some(head));
    let below = |a: usize, j: usize| a != j && skeleton.ancestors(j).contains(&a);
    let mut upper_arms = Vec::new();
    for (side, ankle, toe, shoulder_key) in [
        (Left, keys.feet[0], keys.feet[1], keys.left_shoulder),
        (Right, keys.feet[2], keys.feet[3], keys.right_shoulder),
    ] {
        let hand = hand_of(skeleton, side, shoulder_key)?;
        let forearm = bone_parent(skeleton, hand).ok_or("a hand without a forearm")?;
        let upper_arm = bone_parent(skeleton, forearm).ok_or("a forearm without an upper arm")?;
        upper_arms.push((side, upper_arm));
        map.set(Role::Hand(side), Some(hand));
        map.set(Role::Forearm(side), Some(forearm));
        map.set(Role::UpperArm(side), Some(upper_arm));
        let lower_leg = bone_parent(skeleton, ankle).ok_or("a foot without a lower leg")?;
        let upper_leg = bone_parent(skeleton, lower_leg).ok_or("a lower leg without an upper leg")?;
        map.set(Role::Foot(side), Some(ankle));
        map.set(Role::LowerLeg(side), Some(lower_leg));
        map.set(Role::UpperLeg(side), Some(upper_leg));
        if toe != ankle {
            map.set(Role::Toe(side), Some(toe));
        }
    }
    let chest = skeleton.common_ancestor(&[upper_arms[0].1, upper_arms[1].1]);
    if below(hips, chest) {
        map.set(Role::Chest, Some(chest));
        for (side, upper_arm) in upper_arms {
            let shoulder = bone_parent(skeleton, upper_arm).filter(|&s| below(chest, s));
            map.set(Role::Shoulder(side), shoulder);
        }
        let spine = bone_parent(skeleton, chest).filter(|&s| below(hips, s));
        map.set(Role::Spine, spine);
        let neck = bone_parent(skeleton, head).filter(|&n| below(chest, n));
        map.set(Role::Neck, neck);
    }
    if let Some(role) = map.missing_required().first() {
        return Err(format!("no joint found for {}", role.name()).into());
    }
    Ok(map)
}

/// The shallowest hand joint below the shoulder [`Skeleton::key_joints`] found (the upper arm's
/// parent): the hand itself, not a finger.
fn hand_of(skeleton: &Skeleton, side: Side, shoulder_key: usize) -> Result<usize, RigError> {
    skeleton
        .joints
        .iter()
        .enumerate()
        .filter(|(i, j)| {
            let n = j.name.to_ascii_lowercase();
            crate::skeleton::side_of(&j.name) == Some(side)
                && (n.contains("hand") || n.contains("wrist"))
                && !n.contains("index")
                && !n.contains("thumb")
                && skeleton.ancestors(*i).contains(&shoulder_key)
        })
        .min_by_key(|(i, _)| skeleton.depth(*i))
        .map(|(i, _)| i)
        .ok_or_else(|| format!("no {side:?} hand joint found").into())
}

/// The joint whose bone ends at `j`: its nearest ancestor that `j` is not stacked on (a zero
/// offset) and that is not a twist or roll helper.
fn bone_parent(skeleton: &Skeleton, j: usize) -> Option<usize> {
    let mut child = j;
    let mut parent = skeleton.joints[j].parent?;
    loop {
        let name = skeleton.joints[parent].name.to_ascii_lowercase();
        let helper = name.contains("twist") || name.contains("roll");
        if skeleton.joints[child].offset.norm() > 1e-9 && !helper {
            return Some(parent);
        }
        child = parent;
        parent = skeleton.joints[parent].parent?;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::retarget::fixtures::{bandai_namco_like, cmu_like, mixamo_like};

    #[test]
    fn known_rigs_are_recognised_and_the_guess_agrees_with_their_maps() {
        for (skeleton, rig) in [
            (cmu_like(), KnownRig::Cmu),
            (mixamo_like("mixamorig:"), KnownRig::Mixamo),
            (mixamo_like(""), KnownRig::Mixamo),
            (bandai_namco_like(), KnownRig::BandaiNamco),
        ] {
            let found = RigMap::find(&skeleton).unwrap();
            assert_eq!(found.source, MapSource::Known(rig));
            assert_eq!(guess(&skeleton).unwrap(), found.map, "{rig:?}: the guess differs from the built-in map");
            assert!(found.map.missing_required().is_empty());
        }
    }

    #[test]
    fn the_cmu_map_names_its_spine_and_leaves_the_helpers_out() {
        let sk = cmu_like();
        let m = RigMap::find(&sk).unwrap();
        let name = |r: Role| sk.joints[m.map.get(r).unwrap()].name.as_str();
        assert_eq!(name(Role::Chest), "Spine1");
        assert_eq!(name(Role::Neck), "Neck1");
        assert_eq!(name(Role::Toe(Left)), "LeftToeBase");
        let unmapped = m.unmapped(&sk);
        for helper in ["LHipJoint", "LowerBack", "Neck", "LeftFingerBase", "RThumb"] {
            assert!(unmapped.contains(&helper), "{helper} should play no role: {unmapped:?}");
        }
        let report = m.report(&sk);
        assert!(
            report.contains("built-in CMU 31-joint map") && report.contains("left_forearm=LeftForeArm"),
            "{report}"
        );
    }

    #[test]
    fn an_unknown_naming_scheme_is_guessed_from_the_hierarchy() {
        // Blender-style names: `thigh.L`, `shin.L`, twist helpers between forearm and hand.
        let sk = crate::retarget::fixtures::blender_like();
        let m = RigMap::find(&sk).unwrap();
        assert_eq!(m.source, MapSource::Guessed);
        let name = |r: Role| m.map.get(r).map(|j| sk.joints[j].name.as_str());
        assert_eq!(name(Role::UpperLeg(Left)), Some("thigh.L"));
        assert_eq!(name(Role::LowerLeg(Right)), Some("shin.R"));
        assert_eq!(name(Role::Forearm(Left)), Some("forearm.L"), "the twist helper is skipped");
        assert_eq!(name(Role::Shoulder(Left)), Some("shoulder.L"));
        assert_eq!(name(Role::Toe(Left)), None, "this rig has no toes");
        let report = m.report(&sk);
        assert!(report.contains("a guess") && report.contains("forearm_twist.L"), "{report}");
    }

    #[test]
    fn a_rig_without_hands_cannot_be_mapped() {
        let mut sk = cmu_like();
        for j in &mut sk.joints {
            j.name = j.name.replace("Hand", "Paw");
        }
        let e = RigMap::find(&sk).unwrap_err();
        assert!(e.message.contains("hand"), "{e}");
    }
}
