//! Motion on the user's own rig, end to end with the built-in model: `transfer` restyles clips on
//! Mixamo's rig, on a rig without toes and on the CMU skeleton of the Xia data and writes them back
//! on the input's rig; `sample --rig` writes generated motion on a user's rig; `retarget` measures
//! the round trip.

use std::path::{Path, PathBuf};

use stylemotion_motion::bvh::to_bvh_string;
use stylemotion_motion::retarget::fixtures::{blender_like, mixamo_like};
use stylemotion_motion::retarget::{Retargeter, Rig, RigMap};
use stylemotion_motion::synthetic::walking_clip;
use stylemotion_motion::{read_bvh, Bvh, Skeleton};

mod common;
use common::{failed, ok, run};

fn folder(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("stylemotion-cli-rigs-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A two-second synthetic walk carried onto `skeleton`, written to `path`.
fn walk_on(skeleton: &Skeleton, path: &Path) {
    let walk = walking_clip(60);
    let from = Rig::of_motion(&walk).unwrap();
    let onto = Rig::new(skeleton, RigMap::find(skeleton).unwrap(), None).unwrap();
    let clip = Retargeter::new(&from, &onto).unwrap().retarget(&walk, None).unwrap();
    std::fs::write(path, to_bvh_string(&clip.to_bvh())).unwrap();
}

fn same_rig(a: &Bvh, b: &Bvh) {
    assert_eq!(a.skeleton.joint_names(), b.skeleton.joint_names());
    for (x, y) in a.skeleton.joints.iter().zip(&b.skeleton.joints) {
        assert_eq!((x.parent, &x.channels), (y.parent, &y.channels), "{}", x.name);
        assert!((x.offset - y.offset).norm() < 1e-4, "{}", x.name);
    }
    assert_eq!(a.frames, b.frames, "the input's duration");
    assert!((a.frame_time - b.frame_time).abs() < 1e-6);
}

#[test]
fn clips_on_mixamo_and_toe_less_rigs_are_restyled_onto_their_own_rigs() {
    let d = folder("transfer");
    for (name, skeleton) in [("mixamo", mixamo_like("mixamorig:")), ("no_toes", blender_like())] {
        let input = d.join(format!("{name}.bvh"));
        walk_on(&skeleton, &input);
        let out = d.join(format!("out_{name}"));
        let args = ["transfer", input.to_str().unwrap(), "--style", "elderly", "--steps", "5", "--no-preview"];
        let printed = ok(&run(&d, &[&args[..], &["--out", out.to_str().unwrap()]].concat()));
        assert!(printed.contains("on the user's rig"), "{printed}");
        let written = read_bvh(&out.join(format!("{name}_to_elderly.bvh"))).unwrap();
        same_rig(&read_bvh(&input).unwrap(), &written);
    }
    // Generated motion on a user's rig.
    let rig = d.join("mixamo.bvh");
    let out = d.join("sampled");
    let args = ["sample", "--content", "walk", "--style", "proud", "--steps", "5", "--no-preview", "--rig"];
    let printed = ok(&run(&d, &[&args[..], &[rig.to_str().unwrap(), "--out", out.to_str().unwrap()]].concat()));
    assert!(printed.contains("the built-in Mixamo map"), "{printed}");
    let sampled = read_bvh(&out.join("walk_proud_seed0_000.bvh")).unwrap();
    assert_eq!(sampled.skeleton.joint_names(), read_bvh(&rig).unwrap().skeleton.joint_names());
    assert_eq!(sampled.frames, 96);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn rigs_that_cannot_be_mapped_are_refused_with_their_reason() {
    let d = folder("refused");
    let input = d.join("paws.bvh");
    let text = to_bvh_string(&walking_clip(10).to_bvh()).replace("Hand", "Paw");
    std::fs::write(&input, text).unwrap();
    let e = failed(&run(&d, &["transfer", input.to_str().unwrap(), "--style", "elderly"]));
    assert!(e.contains("paws.bvh") && e.contains("hand"), "{e}");
    // A map file can name what the guess could not find; its mistakes name the line.
    let map = d.join("paws.toml");
    std::fs::write(&map, "left_hand = \"LeftPaw\"\nright_hand = \"RightClaw\"\n").unwrap();
    let e = failed(&run(
        &d,
        &["transfer", input.to_str().unwrap(), "--style", "elderly", "--rig-map", map.to_str().unwrap()],
    ));
    assert!(e.contains("paws.toml: line 2: the rig has no joint `RightClaw`"), "{e}");
    // The guess cannot start without hands: the file names every role the body needs.
    let mut full = String::from("hips = \"Hips\"\nhead = \"Head\"\n");
    for side in ["Left", "Right"] {
        let lower = side.to_ascii_lowercase();
        for (role, joint) in [("upper_arm", "Arm"), ("forearm", "ForeArm"), ("hand", "Paw")] {
            full.push_str(&format!("{lower}_{role} = \"{side}{joint}\"\n"));
        }
        for (role, joint) in [("upper_leg", "UpLeg"), ("lower_leg", "Leg"), ("foot", "Foot"), ("toe", "ToeBase")] {
            full.push_str(&format!("{lower}_{role} = \"{side}{joint}\"\n"));
        }
    }
    std::fs::write(&map, full).unwrap();
    let out = d.join("out");
    let args = ["transfer", input.to_str().unwrap(), "--style", "elderly", "--steps", "3", "--no-preview"];
    let printed =
        ok(&run(&d, &[&args[..], &["--rig-map", map.to_str().unwrap(), "--out", out.to_str().unwrap()]].concat()));
    assert!(printed.contains("paws.toml (16 roles named, 0 guessed)"), "{printed}");
    let _ = std::fs::remove_dir_all(&d);
}

/// On the Xia data's CMU skeleton (skipped without `STYLEMOTION_DATA`): the restyled clip comes
/// back on the input's 31 joints and duration, and the round trip through the model's rig keeps
/// the body within a millimetre.
#[test]
fn a_real_cmu_clip_is_restyled_on_its_own_rig() {
    let Some(data) = std::env::var_os("STYLEMOTION_DATA") else {
        eprintln!("skipped: set STYLEMOTION_DATA to the motion data folder to run the real-data tests");
        return;
    };
    let input = PathBuf::from(data).join("xia-sample/neutral_01_000.bvh");
    let d = folder("xia");
    let out = d.join("out");
    let args = ["transfer", input.to_str().unwrap(), "--style", "elderly", "--content", "walk", "--steps", "5"];
    let printed = ok(&run(&d, &[&args[..], &["--out", out.to_str().unwrap()]].concat()));
    assert!(printed.contains("the built-in CMU 31-joint map"), "{printed}");
    let written = read_bvh(&out.join("neutral_01_000_to_elderly.bvh")).unwrap();
    assert_eq!(written.skeleton.len(), 31);
    same_rig(&read_bvh(&input).unwrap(), &written);
    assert!(out.join("neutral_01_000_to_elderly.gif").exists());

    let printed = ok(&run(&d, &["retarget", input.to_str().unwrap(), "--out", out.to_str().unwrap()]));
    let moved = |after: &str| -> f64 {
        let line = printed.lines().find(|l| l.starts_with(after)).unwrap_or_else(|| panic!("{printed}"));
        let rest = &line[line.find("moved ").unwrap() + 6..];
        rest.split(' ').next().unwrap().parse().unwrap()
    };
    assert!(moved("there and back") < 0.01, "{printed}");
    assert!(moved("through the model's representation") < 1.0, "{printed}");
    let on_model = read_bvh(&out.join("neutral_01_000_retargeted.bvh")).unwrap();
    assert_eq!(on_model.skeleton.len(), 22, "the model's Bandai-Namco rig");
    let _ = std::fs::remove_dir_all(&d);
}
