//! BVH reading and writing: exact round trips, every layout, and clear errors on bad input.

use std::path::Path;

use proptest::prelude::*;
use stylemotion_motion::bvh::{parse_bvh, to_bvh_string};
use stylemotion_motion::geom::{Axis, TAIT_BRYAN_ORDERS};
use stylemotion_motion::kinematics::{max_position_error, world_positions};
use stylemotion_motion::synthetic::{humanoid, wavy_motion};
use stylemotion_motion::{Bvh, Motion};

const ORDERS: [[Axis; 3]; 6] = TAIT_BRYAN_ORDERS;

fn parse(text: &str) -> Result<Bvh, stylemotion_motion::BvhError> {
    parse_bvh(text, Path::new("test.bvh"))
}

fn sample_bvh(order: [Axis; 3], fps: f64) -> Bvh {
    wavy_motion(&humanoid(order), 12, fps, 1).to_bvh()
}

#[test]
fn written_files_read_back_identically_in_every_rotation_order() {
    for order in ORDERS {
        for fps in [30.0, 120.0, 24.0] {
            let bvh = sample_bvh(order, fps);
            let text = to_bvh_string(&bvh);
            let back = parse(&text).unwrap();
            assert!(back == bvh, "{order:?} at {fps} fps");
            // The writer's output is a fixed point.
            assert_eq!(to_bvh_string(&back), text);
        }
    }
}

#[test]
fn euler_channels_survive_the_motion_round_trip() {
    for order in ORDERS {
        let bvh = sample_bvh(order, 30.0);
        let motion = Motion::from_bvh(&bvh);
        let again = Motion::from_bvh(&motion.to_bvh());
        let err = max_position_error(&world_positions(&motion), &world_positions(&again));
        assert!(err < 1e-9, "{order:?}: {err}");
    }
}

const SMALL: &str = "HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT Spine
  {
    OFFSET 0 10 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET 0 5 0
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.0083333
0 90 0 0 0 0 90 0 0
1 90 0 0 0 0 0 45 0
";

#[test]
fn parses_a_small_file_with_end_sites_and_mixed_layouts() {
    let bvh = parse(SMALL).unwrap();
    assert_eq!(bvh.skeleton.len(), 2);
    assert_eq!(bvh.skeleton.joints[1].end_sites.len(), 1);
    assert_eq!(bvh.frames, 2);
    assert!((bvh.fps() - 120.0).abs() < 0.01);
    let m = Motion::from_bvh(&bvh);
    let p = world_positions(&m);
    // Frame 0: the spine is rotated, but its own position is just the root + offset.
    assert!((p[1].y() - 100.0).abs() < 1e-9);
    // Tabs, braces on the joint line and lower-case keywords parse the same.
    let compact = SMALL.replace("  ", "\t").replace("ROOT Hips\n{", "root Hips {");
    assert_eq!(parse(&compact).unwrap(), bvh);
}

fn error_of(text: &str) -> String {
    parse(text).unwrap_err().to_string()
}

#[test]
fn empty_file_is_an_error_with_a_line() {
    let e = error_of("");
    assert!(e.starts_with("test.bvh:1: "), "{e}");
    assert!(e.contains("HIERARCHY"), "{e}");
}

#[test]
fn truncated_files_name_the_last_line() {
    let lines: Vec<&str> = SMALL.lines().collect();
    // Cut after the first frame row: the header promised two.
    let cut = lines[..19].join("\n");
    let e = error_of(&cut);
    assert!(e.starts_with("test.bvh:19: ") && e.contains("found only 1"), "{e}");
    // Cut inside the hierarchy.
    let cut = lines[..8].join("\n");
    let e = error_of(&cut);
    assert!(e.starts_with("test.bvh:8: ") && e.contains("ends early"), "{e}");
}

#[test]
fn garbled_values_name_their_line() {
    let e = error_of(&SMALL.replace("1 90 0 0 0 0 0 45 0", "1 90 0 zero 0 0 0 45 0"));
    assert!(e.starts_with("test.bvh:20: ") && e.contains("`zero`"), "{e}");
    let e = error_of(&SMALL.replace("1 90 0 0 0 0 0 45 0", "1 90 0 0 0 0 0 45"));
    assert!(e.starts_with("test.bvh:20: ") && e.contains("8 values, expected 9"), "{e}");
    let e = error_of(&SMALL.replace("OFFSET 0 10 0", "OFFSET 0 nan 0"));
    assert!(e.starts_with("test.bvh:8: "), "{e}");
    let e =
        error_of(&SMALL.replace("Zrotation Xrotation Yrotation\n    End", "Zrotation Xrotation Wrotation\n    End"));
    assert!(e.starts_with("test.bvh:9: ") && e.contains("Wrotation"), "{e}");
    let e = error_of(&SMALL.replace("CHANNELS 3 Zrotation Xrotation Yrotation", "CHANNELS 2 Zrotation Xrotation"));
    assert!(e.starts_with("test.bvh:9: ") && e.contains("2 rotation channels"), "{e}");
    let e = error_of(&SMALL.replace("Frame Time: 0.0083333", "Frame Time: -1"));
    assert!(e.starts_with("test.bvh:18: "), "{e}");
}

#[test]
fn missing_files_are_reported_with_their_path() {
    let e = stylemotion_motion::read_bvh(Path::new("/no/such/clip.bvh")).unwrap_err();
    assert!(e.to_string().starts_with("/no/such/clip.bvh: cannot read file"), "{e}");
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    #[test]
    fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..600)) {
        let _ = parse(&String::from_utf8_lossy(&bytes));
    }

    #[test]
    fn random_tokens_never_panic(words in proptest::collection::vec(
        prop_oneof![
            Just("HIERARCHY"), Just("ROOT"), Just("JOINT"), Just("End"), Just("Site"), Just("{"), Just("}"),
            Just("OFFSET"), Just("CHANNELS"), Just("3"), Just("6"), Just("Xrotation"), Just("Yposition"),
            Just("MOTION"), Just("Frames:"), Just("Frame Time:"), Just("0.5"), Just("-1e9"), Just("\n"), Just("x"),
        ], 0..120)) {
        let _ = parse(&words.join(" "));
    }

    #[test]
    fn mutated_files_never_panic(cut in 0usize..400, pos in 0usize..400, byte in any::<u8>(), delete in 0usize..20) {
        let mut bytes = SMALL.as_bytes().to_vec();
        let pos = pos % bytes.len();
        bytes[pos] = byte;
        let end = (pos + delete).min(bytes.len());
        bytes.drain(pos..end);
        bytes.truncate(cut.max(1).min(bytes.len()));
        let text = String::from_utf8_lossy(&bytes);
        if let Err(e) = parse(&text) {
            // Every error names the file and a line.
            prop_assert!(e.to_string().starts_with("test.bvh:"));
            prop_assert!(e.line.is_some());
        }
    }
}
