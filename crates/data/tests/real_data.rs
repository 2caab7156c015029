//! Tests on the real motion data under `$STYLEMOTION_DATA` (skipped, with a message, when unset):
//! every clip parses, forward kinematics keeps bone lengths, the representation round-trips every
//! clip within 1 mm, and the prepared datasets hold their invariants.

use std::collections::HashSet;
use std::path::PathBuf;

use stylemotion_data::check::round_trip;
use stylemotion_data::prepare::{load_clip, parallel_map};
use stylemotion_data::representation::{decode, EncodeSettings};
use stylemotion_data::rig::Rig;
use stylemotion_data::sizes::BANDAI_NAMCO;
use stylemotion_data::sources::{known_units_per_metre, list_clips};
use stylemotion_data::{load_or_prepare, Layout, PrepareSettings, Split};
use stylemotion_motion::bvh::{parse_bvh, to_bvh_string};
use stylemotion_motion::kinematics::world_positions;
use stylemotion_motion::{read_bvh, Mat3, Motion, Vec3};

fn data_dir(sub: &str) -> Option<PathBuf> {
    match std::env::var_os("STYLEMOTION_DATA") {
        Some(d) => Some(PathBuf::from(d).join(sub)),
        None => {
            eprintln!("skipped: set STYLEMOTION_DATA to the motion data folder to run the real-data tests");
            None
        }
    }
}

/// World positions by 4×4-free matrix products, independent of the quaternion FK under test.
fn matrix_fk(m: &Motion, f: usize) -> Vec<Vec3> {
    let n = m.skeleton.len();
    let mut rot = vec![Mat3::IDENTITY; n];
    let mut pos = vec![Vec3::ZERO; n];
    for j in 0..n {
        let local = m.rotation(f, j).to_mat3();
        match m.skeleton.joints[j].parent {
            None => {
                rot[j] = local;
                pos[j] = m.translation(f, j);
            }
            Some(p) => {
                rot[j] = rot[p] * local;
                pos[j] = pos[p] + rot[p].mul_vec(m.translation(f, j));
            }
        }
    }
    pos
}

fn check_folder(sub: &str, expect_layout: Layout, min_clips: usize) {
    let Some(dir) = data_dir(sub) else { return };
    let (layout, list) = list_clips(&dir).unwrap();
    assert_eq!(layout, expect_layout);
    assert!(list.problems.is_empty(), "{:?}", list.problems);
    assert!(list.clips.len() >= min_clips, "{} clips", list.clips.len());
    let upm = known_units_per_metre(layout);
    let results = parallel_map(&list.clips, |src| -> Result<(f64, f64), String> {
        let bvh = read_bvh(&src.path).map_err(|e| e.to_string())?;
        // The writer's text reads back to the same file contents.
        let again = parse_bvh(&to_bvh_string(&bvh), &src.path).map_err(|e| e.to_string())?;
        if again != bvh {
            return Err(format!("{}: BVH write/read round trip differs", src.path.display()));
        }
        let m = Motion::from_bvh(&bvh);
        let pos = world_positions(&m);
        let n = m.skeleton.len();
        // FK agrees with an independent matrix FK, and keeps every bone's length in every frame.
        let mut fk_err = 0.0f64;
        for f in (0..m.frames()).step_by(7) {
            let mpos = matrix_fk(&m, f);
            for j in 0..n {
                fk_err = fk_err.max((mpos[j] - pos[f * n + j]).norm());
                if let Some(p) = m.skeleton.joints[j].parent {
                    let bone = (pos[f * n + j] - pos[f * n + p]).norm();
                    fk_err = fk_err.max((bone - m.translation(f, j).norm()).abs());
                }
            }
        }
        let clip = load_clip(src, 30.0).map_err(|e| e.to_string())?;
        let rt = round_trip(&clip.motion, upm, &EncodeSettings::default()).map_err(|e| e.to_string())?;
        Ok((fk_err, rt.max_joint_error_mm))
    });
    let mut worst = (0.0f64, 0.0f64);
    for (src, r) in list.clips.iter().zip(results) {
        let (fk, rt) = r.unwrap_or_else(|e| panic!("{}: {e}", src.path.display()));
        worst = (worst.0.max(fk), worst.1.max(rt));
        assert!(fk < 1e-6, "{}: FK differs by {fk}", src.path.display());
        assert!(rt <= 1.0, "{}: round trip {rt} mm", src.path.display());
    }
    eprintln!(
        "{sub}: {} clips, FK max deviation {:.2e} units, round trip max {:.2e} mm",
        list.clips.len(),
        worst.0,
        worst.1
    );
}

#[test]
fn the_bandai_namco_sizes_match_the_data() {
    let Some(dir) = data_dir("bandai-namco") else { return };
    let (_, list) = list_clips(&dir).unwrap();
    let count = |label: fn(&stylemotion_data::ClipSource) -> &String| {
        list.clips.iter().map(label).collect::<HashSet<_>>().len()
    };
    let clip = load_clip(&list.clips[0], 30.0).unwrap();
    let rig = Rig::from_motion(&clip.motion, None).unwrap();
    assert_eq!(rig.rotation_channels(), BANDAI_NAMCO.rotation_channels);
    assert_eq!(count(|c| &c.content), BANDAI_NAMCO.contents);
    assert_eq!(count(|c| &c.style), BANDAI_NAMCO.styles);
}

#[test]
fn every_bandai_namco_clip_parses_and_round_trips() {
    check_folder("bandai-namco", Layout::BandaiNamco, 1000);
}

#[test]
fn every_xia_clip_parses_and_round_trips() {
    check_folder("xia-sample", Layout::Xia, 9);
}

#[test]
fn xia_labels_and_resampling() {
    let Some(dir) = data_dir("xia-sample") else { return };
    let (_, list) = list_clips(&dir).unwrap();
    assert_eq!(list.clips.len(), 9);
    let angry = list.clips.iter().find(|c| c.name == "angry_13_000").unwrap();
    assert_eq!((angry.content.as_str(), angry.style.as_str()), ("run", "angry"));
    let punch = list.clips.iter().find(|c| c.name == "depressed_18_000").unwrap();
    assert_eq!(punch.content, "punch");
    let clip = load_clip(angry, 30.0).unwrap();
    let raw = read_bvh(&angry.path).unwrap();
    assert!((clip.source_fps - 120.0).abs() < 0.01);
    assert_eq!(clip.motion.frames(), (raw.frames - 1) / 4 + 1);
    let m = Motion::from_bvh(&raw);
    assert_eq!(clip.motion.rotation(5, 3), m.rotation(20, 3));
}

#[test]
fn prepared_bandai_namco_dataset_holds_its_invariants() {
    let Some(dir) = data_dir("bandai-namco") else { return };
    let cache = std::env::temp_dir().join(format!("stylemotion-real-cache-{}", std::process::id()));
    let (ds, _) = load_or_prepare(&dir, &PrepareSettings::default(), &cache).unwrap();
    assert!(ds.clips.len() > 1000);
    // Both datasets' vocabularies merged by name: `walk` and `normal` appear once.
    assert_eq!(ds.contents.iter().filter(|c| *c == "walk").count(), 1);
    assert_eq!(ds.styles.iter().filter(|s| *s == "normal").count(), 1);
    assert!(ds.styles.contains(&"elderly".to_string()) && ds.styles.contains(&"chimpira".to_string()));
    // About 10 % of clips in test, no clip on both sides, split stratified by pair.
    let test = ds.clips.iter().filter(|c| c.split == Split::Test).count();
    let frac = test as f64 / ds.clips.len() as f64;
    assert!((0.05..0.2).contains(&frac), "test fraction {frac}");
    let names: HashSet<&str> = ds.clips.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names.len(), ds.clips.len());
    for w in ds.test_windows() {
        assert_eq!(ds.clips[w.clip as usize].split, Split::Test);
    }
    assert!(ds.stats.mean.iter().chain(&ds.stats.std).all(|v| v.is_finite()));
    assert!(ds.stats.std.iter().all(|s| *s >= 1e-3));
    // A decoded clip from the prepared features becomes a BVH on the reference skeleton, which
    // our reader reads back with the same joints and frames.
    let rig = ds.rig().unwrap();
    let clip = &ds.clips[0];
    let values: Vec<f64> = clip.features.iter().map(|v| *v as f64).collect();
    let decoded = decode(&values, &rig, clip.start, 30.0);
    let text = to_bvh_string(&decoded.to_bvh());
    let back = parse_bvh(&text, std::path::Path::new("decoded.bvh")).unwrap();
    assert_eq!(back.skeleton.len(), 22);
    assert_eq!(back.frames, clip.frames);
    // And it matches the source clip's body within 1 mm.
    let src =
        load_clip(&list_clips(&dir).unwrap().1.clips.into_iter().find(|c| c.name == clip.name).unwrap(), 30.0).unwrap();
    let (a, b) = (world_positions(&src.motion), world_positions(&Motion::from_bvh(&back)));
    let n = rig.skeleton.len();
    let err =
        (0..clip.frames).flat_map(|f| (1..n).map(move |j| f * n + j)).map(|i| (a[i] - b[i]).norm()).fold(0.0, f64::max);
    assert!(err * 1000.0 / ds.units_per_metre < 1.0, "{err}");
    let _ = std::fs::remove_dir_all(&cache);
}

/// Post-processing real clips with their own contact labels (what the encoder computes) must
/// leave the foot-skating ratio near the data's: within 3 points (measured: 43.8 % → 46.6 %; the
/// Gaussian filter alone raises it by spreading each landing's deceleration over more frames, the
/// foot clean-up alone lowers it; see docs/sampling.md).
#[test]
fn foot_cleanup_leaves_real_skating_near_the_data() {
    use stylemotion_motion::contacts::{
        floor_levels, foot_contacts, foot_skating_ratio, foot_skating_ratio_on_floors, ContactThresholds,
    };
    use stylemotion_motion::postprocess::{postprocess, PostProcess};
    let Some(dir) = data_dir("bandai-namco") else { return };
    let (layout, list) = list_clips(&dir).unwrap();
    let upm = known_units_per_metre(layout).unwrap();
    let th = ContactThresholds::default();
    // Every 20th clip: about 50 clips of every content and style.
    let sample: Vec<_> = list.clips.iter().step_by(20).cloned().collect();
    let pairs = parallel_map(&sample, |src| {
        let motion = load_clip(src, 30.0).unwrap().motion;
        let keys = motion.skeleton.key_joints().unwrap();
        let (n, fps) = (motion.skeleton.len(), motion.fps());
        let pos = world_positions(&motion);
        let labels = foot_contacts(&pos, n, &keys.feet, fps, upm, th);
        let probs: Vec<[f64; 4]> = labels.iter().map(|c| [0, 1, 2, 3].map(|k| if c[k] { 1.0 } else { 0.0 })).collect();
        let cleaned = postprocess(&motion, &keys, &probs, &PostProcess::default());
        let before = foot_skating_ratio(&pos, n, &keys.feet, fps, upm, th);
        // Measured on the recorded clip's floor levels, as `sample` and `transfer` do.
        let floors = floor_levels(&pos, n, &keys.feet);
        let after = foot_skating_ratio_on_floors(&world_positions(&cleaned), n, &keys.feet, &floors, fps, upm, th);
        (before, after)
    });
    let mean = |f: fn(&(f64, f64)) -> f64| pairs.iter().map(f).sum::<f64>() / pairs.len() as f64;
    let (before, after) = (mean(|p| p.0), mean(|p| p.1));
    eprintln!(
        "{} real clips: foot skating {:.2} % as recorded, {:.2} % after post-processing",
        pairs.len(),
        100.0 * before,
        100.0 * after
    );
    assert!(after <= before + 0.03, "post-processing raised skating from {before:.4} to {after:.4}");
}
