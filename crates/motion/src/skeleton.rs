//! A joint hierarchy as a BVH file describes it, plus the lookups the rest of stylemotion needs:
//! which joints are feet, hands and the pelvis, and which joint mirrors which.

use crate::error::RigError;
use crate::geom::{Axis, Vec3};

/// One BVH channel.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Channel {
    Position(Axis),
    Rotation(Axis),
}

impl Channel {
    pub fn bvh_name(self) -> String {
        match self {
            Channel::Position(a) => format!("{}position", a.letter()),
            Channel::Rotation(a) => format!("{}rotation", a.letter()),
        }
    }

    pub fn parse(name: &str) -> Option<Channel> {
        let axis = match name.as_bytes().first()?.to_ascii_uppercase() {
            b'X' => Axis::X,
            b'Y' => Axis::Y,
            b'Z' => Axis::Z,
            _ => return None,
        };
        match name[1..].to_ascii_lowercase().as_str() {
            "position" => Some(Channel::Position(axis)),
            "rotation" => Some(Channel::Rotation(axis)),
            _ => None,
        }
    }
}

/// One joint. Joints are stored parents-first (the order of the BVH file).
#[derive(Clone, Debug, PartialEq)]
pub struct Joint {
    pub name: String,
    pub parent: Option<usize>,
    pub offset: Vec3,
    pub channels: Vec<Channel>,
    /// Offsets of the `End Site` blocks under this joint (usually zero or one).
    pub end_sites: Vec<Vec3>,
}

impl Joint {
    /// The rotation order of this joint's rotation channels, if it has all three.
    pub fn rotation_order(&self) -> Option<[Axis; 3]> {
        let axes: Vec<Axis> = self
            .channels
            .iter()
            .filter_map(|c| match c {
                Channel::Rotation(a) => Some(*a),
                Channel::Position(_) => None,
            })
            .collect();
        match axes.as_slice() {
            [a, b, c] => Some([*a, *b, *c]),
            _ => None,
        }
    }

    pub fn has_position(&self) -> bool {
        self.channels.iter().any(|c| matches!(c, Channel::Position(_)))
    }

    pub fn has_rotation(&self) -> bool {
        self.channels.iter().any(|c| matches!(c, Channel::Rotation(_)))
    }
}

/// Which side of the body a joint is on, read from its name.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    Left,
    Right,
}

/// The joints that stylemotion's representation needs to find by role.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct KeyJoints {
    /// The joint that carries the body's world motion (deepest common ancestor of feet and head).
    pub pelvis: usize,
    /// Left ankle, left toe, right ankle, right toe: the foot-contact joints, in this order (a rig
    /// without toe joints has its ankle in the toe's place).
    pub feet: [usize; 4],
    /// Left and right upper legs and upper arms, used for the facing direction.
    pub left_hip: usize,
    pub right_hip: usize,
    pub left_shoulder: usize,
    pub right_shoulder: usize,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Skeleton {
    pub joints: Vec<Joint>,
}

impl Skeleton {
    pub fn len(&self) -> usize {
        self.joints.len()
    }
    pub fn is_empty(&self) -> bool {
        self.joints.is_empty()
    }

    /// Total number of channels per frame.
    pub fn channel_count(&self) -> usize {
        self.joints.iter().map(|j| j.channels.len()).sum()
    }

    pub fn find(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    pub fn children(&self, j: usize) -> impl Iterator<Item = usize> + '_ {
        self.joints.iter().enumerate().filter(move |(_, c)| c.parent == Some(j)).map(|(i, _)| i)
    }

    /// `j` and its ancestors, from `j` up to the root.
    pub fn ancestors(&self, j: usize) -> Vec<usize> {
        let mut chain = vec![j];
        let mut cur = j;
        while let Some(p) = self.joints[cur].parent {
            chain.push(p);
            cur = p;
        }
        chain
    }

    pub fn depth(&self, j: usize) -> usize {
        self.ancestors(j).len() - 1
    }

    /// True when both skeletons have the same joints, in the same order and hierarchy.
    pub fn same_topology(&self, other: &Skeleton) -> bool {
        self.len() == other.len()
            && self.joints.iter().zip(&other.joints).all(|(a, b)| a.name == b.name && a.parent == b.parent)
    }

    /// For every joint, its mirror joint (itself for centre joints), matched by swapping the
    /// left/right marker in its name (`Left`/`Right`, `_L`/`_R`, `L`/`R` prefixes).
    pub fn mirror_map(&self) -> Vec<usize> {
        (0..self.len()).map(|j| swap_side(&self.joints[j].name).and_then(|n| self.find(&n)).unwrap_or(j)).collect()
    }

    /// Finds the pelvis, feet, hips and shoulders by name and hierarchy. The error names what is
    /// missing, for skeletons that lack a recognisable pair of legs or arms.
    pub fn key_joints(&self) -> Result<KeyJoints, RigError> {
        let find_role = |side: Side, role: &dyn Fn(&str) -> bool, what: &str| -> Result<usize, RigError> {
            // The shallowest joint of that side whose name plays the role (`LeftHand` over `LeftHandIndex1`).
            self.joints
                .iter()
                .enumerate()
                .filter(|(_, j)| side_of(&j.name) == Some(side) && role(&j.name.to_ascii_lowercase()))
                .min_by_key(|(i, _)| self.depth(*i))
                .map(|(i, _)| i)
                .ok_or_else(|| format!("no {side:?} {what} joint found among {}", self.joint_names().join(", ")).into())
        };
        let is_toe = |n: &str| n.contains("toe");
        let is_ankle = |n: &str| (n.contains("foot") || n.contains("ankle")) && !n.contains("toe");
        let is_hand =
            |n: &str| (n.contains("hand") || n.contains("wrist")) && !n.contains("index") && !n.contains("thumb");
        let is_head = |n: &str| n.contains("head");
        let la = find_role(Side::Left, &is_ankle, "ankle/foot")?;
        let ra = find_role(Side::Right, &is_ankle, "ankle/foot")?;
        // A rig whose legs end at the ankles (no toe joint) plants the ankle in the toe's place:
        // its contacts are the ankle's, and it has no toe rotation to generate.
        let lt = find_role(Side::Left, &is_toe, "toe").unwrap_or(la);
        let rt = find_role(Side::Right, &is_toe, "toe").unwrap_or(ra);
        let lh = find_role(Side::Left, &is_hand, "hand")?;
        let rh = find_role(Side::Right, &is_hand, "hand")?;
        let head = self
            .joints
            .iter()
            .position(|j| side_of(&j.name).is_none() && is_head(&j.name.to_ascii_lowercase()))
            .ok_or_else(|| RigError::new("no head joint found"))?;
        let grandparent = |j: usize, what: &str| -> Result<usize, RigError> {
            self.joints[j]
                .parent
                .and_then(|p| self.joints[p].parent)
                .ok_or_else(|| format!("{what} `{}` has no grandparent", self.joints[j].name).into())
        };
        Ok(KeyJoints {
            pelvis: self.common_ancestor(&[la, ra, head]),
            feet: [la, lt, ra, rt],
            left_hip: grandparent(la, "left ankle")?,
            right_hip: grandparent(ra, "right ankle")?,
            left_shoulder: grandparent(lh, "left hand")?,
            right_shoulder: grandparent(rh, "right hand")?,
        })
    }

    /// The deepest joint that is an ancestor of (or equal to) every joint given.
    pub fn common_ancestor(&self, joints: &[usize]) -> usize {
        let chains: Vec<Vec<usize>> = joints.iter().map(|&j| self.ancestors(j)).collect();
        chains[0].iter().copied().find(|a| chains[1..].iter().all(|c| c.contains(a))).unwrap_or(0)
    }

    /// Distance units per metre, estimated from the legs: an adult's hip-to-ankle length is taken
    /// as 0.8 m. For skeletons whose scale is not known otherwise.
    pub fn estimate_units_per_metre(&self, keys: &KeyJoints) -> f64 {
        let leg = |ankle: usize, hip: usize| -> f64 {
            self.ancestors(ankle).iter().take_while(|&&j| j != hip).map(|&j| self.joints[j].offset.norm()).sum()
        };
        let len = 0.5 * (leg(keys.feet[0], keys.left_hip) + leg(keys.feet[2], keys.right_hip));
        if len > 0.0 {
            len / 0.8
        } else {
            1.0
        }
    }

    pub fn joint_names(&self) -> Vec<&str> {
        self.joints.iter().map(|j| j.name.as_str()).collect()
    }
}

/// The side a joint name marks: `LeftArm`, `Hand_L`, `l_hand`, `LThumb`, `hand.L` are left.
pub fn side_of(name: &str) -> Option<Side> {
    let lower = name.to_ascii_lowercase();
    if lower.contains("left") {
        return Some(Side::Left);
    }
    if lower.contains("right") {
        return Some(Side::Right);
    }
    for (marker, side) in [('l', Side::Left), ('r', Side::Right)] {
        let sep = |c: char| c == '_' || c == '.' || c == '-' || c == ' ';
        let ends = lower.len() >= 2 && lower.ends_with(marker) && lower[..lower.len() - 1].ends_with(sep);
        let starts = lower.len() >= 2 && lower.starts_with(marker) && lower[1..].starts_with(sep);
        // `LHipJoint`: a capital L or R followed by another capital.
        let bytes = name.as_bytes();
        let camel = bytes.len() >= 2
            && bytes[0].to_ascii_lowercase() == marker as u8
            && bytes[0].is_ascii_uppercase()
            && bytes[1].is_ascii_uppercase();
        if ends || starts || camel {
            return Some(side);
        }
    }
    None
}

/// The name of the mirror joint, or `None` for a centre joint.
pub fn swap_side(name: &str) -> Option<String> {
    let side = side_of(name)?;
    let swaps: [(&str, &str); 2] = [("Left", "Right"), ("left", "right")];
    for (l, r) in swaps.iter().chain([("LEFT", "RIGHT")].iter()) {
        let (from, to) = if side == Side::Left { (l, r) } else { (r, l) };
        if name.contains(from) {
            return Some(name.replacen(from, to, 1));
        }
    }
    let (from, to) = if side == Side::Left { ('L', 'R') } else { ('R', 'L') };
    let (from_l, to_l) = (from.to_ascii_lowercase(), to.to_ascii_lowercase());
    let chars: Vec<char> = name.chars().collect();
    let n = chars.len();
    let mut out = chars.clone();
    if n >= 2 && (chars[n - 1] == from || chars[n - 1] == from_l) && !chars[n - 2].is_alphanumeric() {
        out[n - 1] = if chars[n - 1] == from { to } else { to_l };
    } else if n >= 2 && (chars[0] == from || chars[0] == from_l) {
        out[0] = if chars[0] == from { to } else { to_l };
    } else {
        return None;
    }
    Some(out.into_iter().collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_rig_without_toes_plants_its_ankles() {
        use crate::synthetic::{humanoid, humanoid_without_toes};
        let order = [crate::Axis::Z, crate::Axis::X, crate::Axis::Y];
        let sk = humanoid_without_toes(order);
        assert!(sk.joints.iter().all(|j| !j.name.contains("Toe")));
        let keys = sk.key_joints().unwrap();
        let [la, lt, ra, rt] = keys.feet;
        assert_eq!((sk.joints[la].name.as_str(), lt), ("LeftFoot", la));
        assert_eq!((sk.joints[ra].name.as_str(), rt), ("RightFoot", ra));
        // With toes, the toe joints.
        let full = humanoid(order).key_joints().unwrap();
        assert_ne!(full.feet[0], full.feet[1]);
        // Without ankles there is nothing to plant: the error names what is missing.
        let mut no_feet = sk.clone();
        for j in &mut no_feet.joints {
            j.name = j.name.replace("Foot", "Paw");
        }
        let e = no_feet.key_joints().unwrap_err();
        assert!(e.message.contains("no Left ankle/foot joint found"), "{e}");
    }

    #[test]
    fn sides_are_read_from_common_naming_schemes() {
        for n in ["LeftArm", "Hand_L", "l_hand", "LThumb", "hand.L", "LHipJoint", "Toes_L"] {
            assert_eq!(side_of(n), Some(Side::Left), "{n}");
        }
        for n in ["RightUpLeg", "Foot_R", "RHipJoint", "r_foot"] {
            assert_eq!(side_of(n), Some(Side::Right), "{n}");
        }
        for n in ["Hips", "LowerBack", "Spine1", "Head", "joint_Root", "Neck", "Chest"] {
            assert_eq!(side_of(n), None, "{n}");
        }
    }

    #[test]
    fn mirror_names_swap_sides() {
        assert_eq!(swap_side("LeftArm").as_deref(), Some("RightArm"));
        assert_eq!(swap_side("Hand_R").as_deref(), Some("Hand_L"));
        assert_eq!(swap_side("LHipJoint").as_deref(), Some("RHipJoint"));
        assert_eq!(swap_side("hand.l").as_deref(), Some("hand.r"));
        assert_eq!(swap_side("Hips"), None);
    }

    #[test]
    fn channels_parse_case_insensitively() {
        assert_eq!(Channel::parse("Xposition"), Some(Channel::Position(Axis::X)));
        assert_eq!(Channel::parse("zROTATION"), Some(Channel::Rotation(Axis::Z)));
        assert_eq!(Channel::parse("Wrotation"), None);
        assert_eq!(Channel::parse(""), None);
        assert_eq!(Channel::Rotation(Axis::Y).bvh_name(), "Yrotation");
    }
}
