//! Retargeting: carrying a clip from one rig to another by joint correspondence, so that motion
//! on a user's rig (the CMU skeleton, Mixamo, a studio rig) can be restyled by a model trained on
//! another, and written back onto the user's rig.
//!
//! - [`roles`]: the body parts rigs are matched on;
//! - [`maps`]: which joint plays which role (built-in maps, a guess, the report);
//! - [`map_file`]: a user's own map as a TOML file;
//! - [`reference`](mod@reference): the T-pose every rig is brought to, which corrects for rest poses and local
//!   frames that differ;
//! - [`retargeter`]: the per-frame transfer of rotations and the scaled root path;
//! - [`round_trip`](mod@round_trip): what a trip to another rig and back changes.
//!
//! docs/retargeting.md describes the method and what it measured on real clips.

pub mod fixtures;
pub mod map_file;
pub mod maps;
pub mod reference;
pub mod retargeter;
pub mod roles;
pub mod round_trip;

pub use map_file::read_map_file;
pub use maps::{KnownRig, MapSource, RigMap};
pub use reference::Pose;
pub use retargeter::{first_frame, Retargeter, Rig};
pub use roles::{Role, RoleMap};
pub use round_trip::{contact_agreement, round_trip, RoundTrip};

#[cfg(test)]
mod tests {
    use super::fixtures::{bandai_namco_like, bandai_namco_like_standing, blender_like, cmu_like, mixamo_like};
    use super::*;
    use crate::geom::{Axis, Quat, Vec3};
    use crate::kinematics::world_transforms;
    use crate::motion::Motion;
    use crate::skeleton::Skeleton;
    use crate::synthetic::{humanoid, wavy_motion};

    fn rig(sk: &Skeleton, standing: Option<Pose>) -> Rig {
        Rig::new(sk, RigMap::find(sk).unwrap(), standing).unwrap()
    }

    /// A smooth clip on `sk` that moves every joint; the stacked helper joints of the CMU rig
    /// held at rest, as the roles do not carry them.
    fn moving(sk: &Skeleton, frames: usize) -> Motion {
        let mut m = wavy_motion(sk, frames, 30.0, 7);
        let map = RigMap::find(sk).unwrap();
        for (j, joint) in sk.joints.iter().enumerate() {
            if map.map.role_of(j).is_none() && joint.parent.is_some() {
                for f in 0..frames {
                    m.rotations[f * sk.len() + j] = Quat::IDENTITY;
                }
            }
        }
        m
    }

    fn world(m: &Motion, j: usize, f: usize) -> (Quat, Vec3) {
        let (r, p) = world_transforms(m);
        (r[f * m.skeleton.len() + j], p[f * m.skeleton.len() + j])
    }

    #[test]
    fn every_bone_points_where_its_counterpart_points() {
        let (cmu, bn) = (cmu_like(), bandai_namco_like());
        let (from, to) = (rig(&cmu, None), rig(&bn, Some(bandai_namco_like_standing())));
        let clip = moving(&cmu, 12);
        let out = Retargeter::new(&from, &to).unwrap().retarget(&clip, None).unwrap();
        let (src_pos, dst_pos) = (world_transforms(&clip).1, world_transforms(&out).1);
        let mut checked = 0;
        for role in Role::ALL {
            let Some(next) = role.chain_below().first() else { continue };
            let pair = |m: &RoleMap| Some((m.get(role)?, m.get(*next)?));
            let (Some((a, b)), Some((c, d))) = (pair(&from.map.map), pair(&to.map.map)) else { continue };
            for f in 0..clip.frames() {
                let dir =
                    |p: &[Vec3], n: usize, x: usize, y: usize| (p[f * n + y] - p[f * n + x]).normalized().unwrap();
                let (u, v) = (dir(&src_pos, cmu.len(), a, b), dir(&dst_pos, bn.len(), c, d));
                assert!((u - v).norm() < 1e-9, "{} frame {f}: {u:?} vs {v:?}", role.name());
            }
            checked += 1;
        }
        assert_eq!(checked, 12, "hips, spine, chest, neck, two upper arms and forearms, four leg bones");
        // The feet keep their orientation relative to the shins: toes point where the source's do.
        let toe_dir = |m: &Motion, foot: &str, toe: &str, f: usize| {
            let (a, b) = (m.skeleton.find(foot).unwrap(), m.skeleton.find(toe).unwrap());
            (world(m, b, f).1 - world(m, a, f).1).normalized().unwrap()
        };
        for f in [0, 5, 11] {
            let (u, v) = (toe_dir(&clip, "LeftFoot", "LeftToeBase", f), toe_dir(&out, "Foot_L", "Toes_L", f));
            assert!((u - v).norm() < 1e-9, "frame {f}");
        }
    }

    #[test]
    fn a_round_trip_through_another_rig_gives_the_clip_back() {
        let (cmu, bn) = (cmu_like(), bandai_namco_like());
        let (a, b) = (rig(&cmu, None), rig(&bn, Some(bandai_namco_like_standing())));
        // The helpers move too: on the way back they come from the input itself.
        let clip = wavy_motion(&cmu, 10, 30.0, 3);
        let there = Retargeter::new(&a, &b).unwrap().retarget(&clip, None).unwrap();
        let back = Retargeter::new(&b, &a).unwrap().retarget(&there, Some(&clip)).unwrap();
        let (p, q) = (world_transforms(&clip).1, world_transforms(&back).1);
        let worst = p.iter().zip(&q).map(|(x, y)| (*x - *y).norm()).fold(0.0, f64::max);
        assert!(worst < 1e-9, "round trip moved a joint by {worst}");
        assert_eq!(back.skeleton, cmu, "the clip comes back on its own skeleton");
    }

    #[test]
    fn rest_poses_that_differ_are_corrected() {
        // The same body with its arms down by 45° in the rest pose (an A-pose).
        let t_pose = humanoid([Axis::Z, Axis::X, Axis::Y]);
        let mut a_pose = t_pose.clone();
        let down = |side: f64| Quat::from_axis_angle(Vec3::Z, -side * std::f64::consts::FRAC_PI_4);
        for j in &mut a_pose.joints {
            let side = if j.name.starts_with("Left") { 1.0 } else { -1.0 };
            if j.name.ends_with("ForeArm") || j.name.ends_with("Hand") {
                j.offset = down(side).rotate(j.offset);
                j.end_sites = j.end_sites.iter().map(|e| down(side).rotate(*e)).collect();
            }
        }
        let clip = wavy_motion(&t_pose, 8, 30.0, 11);
        let out = Retargeter::new(&rig(&t_pose, None), &rig(&a_pose, None)).unwrap().retarget(&clip, None).unwrap();
        let (p, q) = (world_transforms(&clip).1, world_transforms(&out).1);
        let worst = p.iter().zip(&q).map(|(x, y)| (*x - *y).norm()).fold(0.0, f64::max);
        assert!(worst < 1e-9, "the A-pose rig strays from the T-pose rig's joints by {worst}");
        // Not the same rotations: the A-pose rig's upper arms are raised by 45° more.
        let arm = t_pose.find("LeftArm").unwrap();
        let angle = clip.rotation(0, arm).angle_to(out.rotation(0, arm));
        assert!((angle - std::f64::consts::FRAC_PI_4).abs() < 1e-9, "{angle}");
    }

    #[test]
    fn the_root_path_scales_with_the_legs_and_the_frame_time_is_kept() {
        let cmu = cmu_like();
        let mut metres = cmu.clone();
        for j in &mut metres.joints {
            j.offset = j.offset * 0.01;
            j.end_sites = j.end_sites.iter().map(|e| *e * 0.01).collect();
        }
        let mut clip = moving(&metres, 6);
        clip.frame_time = 1.0 / 120.0;
        let bn = bandai_namco_like();
        let r = Retargeter::new(&rig(&metres, None), &rig(&bn, Some(bandai_namco_like_standing()))).unwrap();
        assert!((r.scale() - 100.0).abs() < 1e-9, "{}", r.scale());
        let out = r.retarget(&clip, None).unwrap();
        let hips = (metres.find("Hips").unwrap(), bn.find("Hips").unwrap());
        for f in 0..6 {
            let (a, b) = (world(&clip, hips.0, f).1, world(&out, hips.1, f).1);
            assert!((a * 100.0 - b).norm() < 1e-9, "frame {f}: {a:?} vs {b:?}");
        }
        assert_eq!(out.frame_time, clip.frame_time);
    }

    #[test]
    fn a_rig_without_toes_drives_one_with_toes_and_back() {
        let (blender, mixamo) = (blender_like(), mixamo_like("mixamorig:"));
        let (a, b) = (rig(&blender, None), rig(&mixamo, None));
        let clip = moving(&blender, 5);
        let out = Retargeter::new(&a, &b).unwrap().retarget(&clip, None).unwrap();
        // The toes hold their reference pose relative to the foot.
        let (foot, toe) = (mixamo.find("mixamorig:LeftFoot").unwrap(), mixamo.find("mixamorig:LeftToeBase").unwrap());
        for f in 0..5 {
            assert!(out.rotation(f, toe).angle_to(b.reference.local[toe]) < 1e-9);
        }
        let turned = (1..5).any(|f| world(&out, foot, f).0.angle_to(world(&out, foot, 0).0) > 0.01);
        assert!(turned, "the feet themselves follow the source's");
        let back = Retargeter::new(&b, &a).unwrap().retarget(&out, Some(&clip)).unwrap();
        let (p, q) = (world_transforms(&clip).1, world_transforms(&back).1);
        let worst = p.iter().zip(&q).map(|(x, y)| (*x - *y).norm()).fold(0.0, f64::max);
        assert!(worst < 1e-9, "{worst}");
    }

    #[test]
    fn a_pelvis_without_position_channels_is_moved_by_the_root_above_it() {
        // A game rig: `root` on the ground with six channels, the hips below it with rotations only.
        let walk = crate::synthetic::walking_clip(8);
        let mut game = walk.skeleton.clone();
        for j in &mut game.joints {
            j.parent = Some(j.parent.map_or(0, |p| p + 1));
        }
        game.joints[0].channels.drain(0..3);
        let root = crate::Joint {
            name: "root".into(),
            parent: None,
            offset: Vec3::ZERO,
            channels: walk.skeleton.joints[0].channels.clone(),
            end_sites: Vec::new(),
        };
        game.joints.insert(0, root);
        game.joints[1].offset = Vec3::new(0.0, 90.0, 0.0);
        let out =
            Retargeter::new(&rig(&walk.skeleton, None), &rig(&game, None)).unwrap().retarget(&walk, None).unwrap();
        // Through a BVH file, which keeps only the channels: the hips still walk the path.
        let read = Motion::from_bvh(
            &crate::bvh::parse_bvh(&crate::bvh::to_bvh_string(&out.to_bvh()), std::path::Path::new("game.bvh"))
                .unwrap(),
        );
        for f in 0..8 {
            let (a, b) = (world(&walk, 0, f).1, world(&read, 1, f).1);
            assert!((a - b).norm() < 1e-6, "frame {f}: {a:?} vs {b:?}");
        }
    }

    #[test]
    fn a_rig_that_never_stands_is_refused() {
        let bn = bandai_namco_like();
        let e = Rig::new(&bn, RigMap::find(&bn).unwrap(), None).unwrap_err();
        assert!(e.message.contains("standing body"), "{e}");
        let clip = moving(&cmu_like(), 3);
        let r = Retargeter::new(&rig(&cmu_like(), None), &rig(&bn, Some(bandai_namco_like_standing()))).unwrap();
        let e = r.retarget(&clip, Some(&clip)).unwrap_err();
        assert!(e.message.contains("base clip"), "{e}");
    }
}
