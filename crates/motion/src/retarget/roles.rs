//! The body parts retargeting matches between rigs: every rig names its joints its own way, so
//! each rig is mapped onto the same set of roles, and two rigs correspond through them.

use crate::geom::Vec3;
use crate::skeleton::Side;

/// A body part that a joint plays. Left and right limbs are separate roles.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    Hips,
    Spine,
    Chest,
    Neck,
    Head,
    Shoulder(Side),
    UpperArm(Side),
    Forearm(Side),
    Hand(Side),
    UpperLeg(Side),
    LowerLeg(Side),
    Foot(Side),
    Toe(Side),
}

use Role::*;
use Side::{Left, Right};

impl Role {
    /// Every role, parents before children.
    pub const ALL: [Role; 21] = [
        Hips,
        Spine,
        Chest,
        Neck,
        Head,
        Shoulder(Left),
        UpperArm(Left),
        Forearm(Left),
        Hand(Left),
        Shoulder(Right),
        UpperArm(Right),
        Forearm(Right),
        Hand(Right),
        UpperLeg(Left),
        LowerLeg(Left),
        Foot(Left),
        Toe(Left),
        UpperLeg(Right),
        LowerLeg(Right),
        Foot(Right),
        Toe(Right),
    ];

    /// The roles every rig must have for its motion to be retargeted: a body with a head, two
    /// arms and two legs. Spine, chest, neck, shoulders and toes are optional.
    pub fn is_required(self) -> bool {
        !matches!(self, Spine | Chest | Neck | Shoulder(_) | Toe(_))
    }

    /// Position in [`Role::ALL`].
    pub fn index(self) -> usize {
        Role::ALL.iter().position(|&r| r == self).expect("every role is in ALL")
    }

    /// The role's name in map files and reports: `hips`, `left_forearm`, `right_toe`.
    pub fn name(self) -> String {
        let (side, part) = match self {
            Hips => (None, "hips"),
            Spine => (None, "spine"),
            Chest => (None, "chest"),
            Neck => (None, "neck"),
            Head => (None, "head"),
            Shoulder(s) => (Some(s), "shoulder"),
            UpperArm(s) => (Some(s), "upper_arm"),
            Forearm(s) => (Some(s), "forearm"),
            Hand(s) => (Some(s), "hand"),
            UpperLeg(s) => (Some(s), "upper_leg"),
            LowerLeg(s) => (Some(s), "lower_leg"),
            Foot(s) => (Some(s), "foot"),
            Toe(s) => (Some(s), "toe"),
        };
        match side {
            Some(Left) => format!("left_{part}"),
            Some(Right) => format!("right_{part}"),
            None => part.to_string(),
        }
    }

    pub fn parse(name: &str) -> Option<Role> {
        Role::ALL.into_iter().find(|r| r.name() == name)
    }

    /// The roles further down this role's chain, nearest first: the joint's bone points at the
    /// first of them that a rig has. Empty for the chain ends (head, hands, feet, toes) and the
    /// shoulders (a clavicle's slope differs between rigs), whose orientation is kept relative to
    /// their parent's.
    pub fn chain_below(self) -> &'static [Role] {
        match self {
            Hips => &[Spine, Chest, Neck, Head],
            Spine => &[Chest, Neck, Head],
            Chest => &[Neck, Head],
            Neck => &[Head],
            UpperArm(Left) => &[Forearm(Left)],
            UpperArm(Right) => &[Forearm(Right)],
            Forearm(Left) => &[Hand(Left)],
            Forearm(Right) => &[Hand(Right)],
            UpperLeg(Left) => &[LowerLeg(Left)],
            UpperLeg(Right) => &[LowerLeg(Right)],
            LowerLeg(Left) => &[Foot(Left)],
            LowerLeg(Right) => &[Foot(Right)],
            Head | Shoulder(_) | Hand(_) | Foot(_) | Toe(_) => &[],
        }
    }

    /// Where the role's bone points in the reference pose every rig is brought to (a T-pose, Y up,
    /// facing +Z, the body's left towards +X): the torso up, arms out to the sides, legs down.
    /// `None` for the chain ends.
    pub fn reference_direction(self) -> Option<Vec3> {
        let out = |s: Side| if s == Left { Vec3::X } else { -Vec3::X };
        match self {
            Hips | Spine | Chest | Neck => Some(Vec3::Y),
            UpperArm(s) | Forearm(s) => Some(out(s)),
            UpperLeg(_) | LowerLeg(_) => Some(-Vec3::Y),
            Head | Shoulder(_) | Hand(_) | Foot(_) | Toe(_) => None,
        }
    }
}

/// Which joint of one skeleton plays each role (at most one joint per role).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct RoleMap {
    joints: [Option<usize>; 21],
}

impl RoleMap {
    pub fn get(&self, role: Role) -> Option<usize> {
        self.joints[role.index()]
    }

    pub fn set(&mut self, role: Role, joint: Option<usize>) {
        self.joints[role.index()] = joint;
    }

    /// The role of `joint`, if it plays one.
    pub fn role_of(&self, joint: usize) -> Option<Role> {
        Role::ALL.into_iter().find(|&r| self.get(r) == Some(joint))
    }

    /// (role, joint) for every mapped role, in [`Role::ALL`]'s order.
    pub fn pairs(&self) -> impl Iterator<Item = (Role, usize)> + '_ {
        Role::ALL.into_iter().filter_map(|r| self.get(r).map(|j| (r, j)))
    }

    /// The required roles without a joint.
    pub fn missing_required(&self) -> Vec<Role> {
        Role::ALL.into_iter().filter(|r| r.is_required() && self.get(*r).is_none()).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn role_names_round_trip_and_are_unique() {
        let names: Vec<String> = Role::ALL.iter().map(|r| r.name()).collect();
        for (i, n) in names.iter().enumerate() {
            assert_eq!(Role::parse(n), Some(Role::ALL[i]));
            assert_eq!(names.iter().filter(|m| *m == n).count(), 1, "{n}");
        }
        assert_eq!(Role::parse("left_forearm"), Some(Forearm(Left)));
        assert_eq!(Role::parse("forearm"), None);
    }

    #[test]
    fn chains_point_to_roles_further_down() {
        for r in Role::ALL {
            for below in r.chain_below() {
                assert!(below.index() > r.index(), "{} -> {}", r.name(), below.name());
            }
            assert_eq!(r.chain_below().is_empty(), r.reference_direction().is_none(), "{}", r.name());
        }
    }
}
