//! Dataset folders built by the tests: the three layouts, problems reported per file, and the
//! prepared-dataset cache (hit, invalidation, corruption).

use std::path::{Path, PathBuf};

use stylemotion_data::sources::list_clips;
use stylemotion_data::{load_or_prepare, DataError, Layout, PrepareSettings, Split};
use stylemotion_motion::bvh::to_bvh_string;
use stylemotion_motion::geom::Axis;
use stylemotion_motion::synthetic::{humanoid, wavy_motion};

fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("stylemotion-test-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn clip_text(seed: u64, frames: usize) -> String {
    to_bvh_string(&wavy_motion(&humanoid([Axis::Z, Axis::X, Axis::Y]), frames, 30.0, seed).to_bvh())
}

/// Two Bandai-Namco-style parts whose label tables use `dataset-N_` prefixes.
fn bandai_fixture(root: &Path) {
    for (part, contents, styles) in [
        ("dataset-1", "dataset-1_walk\ndataset-1_bow\n", "dataset-1_normal\ndataset-1_proud\n"),
        ("dataset-2", "dataset-2_walk\n", "dataset-2_normal\ndataset-2_elderly"),
    ] {
        let d = root.join(part);
        std::fs::create_dir_all(d.join("cfg")).unwrap();
        std::fs::create_dir_all(d.join("data")).unwrap();
        std::fs::write(d.join("cfg/content_label.txt"), contents).unwrap();
        std::fs::write(d.join("cfg/style_label.txt"), styles).unwrap();
    }
    let clips = [
        ("dataset-1", "dataset-1_walk_normal_001", 0, 0),
        ("dataset-1", "dataset-1_walk_proud_001", 0, 1),
        ("dataset-1", "dataset-1_bow_proud_001", 1, 1),
        ("dataset-2", "dataset-2_walk_normal_001", 0, 0),
        ("dataset-2", "dataset-2_walk_normal_002", 0, 0),
        ("dataset-2", "dataset-2_walk_elderly_001", 0, 1),
    ];
    for (i, (part, name, c, s)) in clips.iter().enumerate() {
        let data = root.join(part).join("data");
        std::fs::write(data.join(format!("{name}.bvh")), clip_text(i as u64, 60)).unwrap();
        std::fs::write(data.join(format!("{name}.json")), format!("{{\"content\": {c}, \"style\": {s}}}")).unwrap();
    }
    // A clip without labels and a clip that is not a BVH.
    std::fs::write(root.join("dataset-2/data/dataset-2_walk_normal_003.bvh"), clip_text(9, 60)).unwrap();
    std::fs::write(
        root.join("dataset-2/data/dataset-2_walk_normal_004.bvh"),
        "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0\n",
    )
    .unwrap();
    std::fs::write(root.join("dataset-2/data/dataset-2_walk_normal_004.json"), "{\"content\": 0, \"style\": 0}")
        .unwrap();
}

#[test]
fn bandai_layout_merges_vocabularies_and_reports_bad_clips() {
    let root = temp_dir("bandai");
    bandai_fixture(&root);
    let (layout, list) = list_clips(&root).unwrap();
    assert_eq!(layout, Layout::BandaiNamco);
    assert_eq!(list.clips.len(), 7);
    assert_eq!(list.problems.len(), 1);
    assert!(list.problems[0].contains("dataset-2_walk_normal_003.json"), "{:?}", list.problems);

    let cache = root.join("cache");
    let (ds, outcome) = load_or_prepare(&root, &PrepareSettings::default(), &cache).unwrap();
    assert!(!outcome.hit);
    assert_eq!(ds.contents, vec!["bow", "walk"]);
    assert_eq!(ds.styles, vec!["elderly", "normal", "proud"]);
    assert_eq!(ds.clips.len(), 6);
    // The garbled BVH is reported with its file and line.
    assert!(ds.problems.iter().any(|p| p.contains("dataset-2_walk_normal_004.bvh:4:")), "{:?}", ds.problems);
    // walk/normal has three clips: one goes to test; single-clip pairs stay in train.
    let test: Vec<&str> = ds.clips.iter().filter(|c| c.split == Split::Test).map(|c| c.name.as_str()).collect();
    assert_eq!(test.len(), 1, "{test:?}");
    assert!(test[0].contains("walk_normal"));
    // 60 frames, windows of 32 with stride 8: starts 0, 8, 16, 24.
    assert_eq!(ds.windows.len(), 6 * 4);
    let batch = ds.batch(&ds.train_windows()[..3]);
    assert_eq!(batch.rotations.len(), 3 * ds.frame_layout.rotations * 32);
    assert!(batch.contacts.iter().all(|c| *c == 0.0 || *c == 1.0));

    // The second load comes from the cache and equals the first.
    let (again, outcome2) = load_or_prepare(&root, &PrepareSettings::default(), &cache).unwrap();
    assert!(outcome2.hit);
    assert_eq!(again.clips, ds.clips);
    assert_eq!(again.stats, ds.stats);

    // Changing a source file rebuilds it.
    std::thread::sleep(std::time::Duration::from_millis(20));
    std::fs::write(root.join("dataset-1/data/dataset-1_walk_normal_001.bvh"), clip_text(42, 64)).unwrap();
    let (changed, outcome3) = load_or_prepare(&root, &PrepareSettings::default(), &cache).unwrap();
    assert!(!outcome3.hit);
    assert_ne!(changed.clips, ds.clips);

    // Other settings use another cache file; a corrupt cache file is rebuilt, not trusted.
    let mirrored = PrepareSettings { mirror: true, ..PrepareSettings::default() };
    let (m, o) = load_or_prepare(&root, &mirrored, &cache).unwrap();
    assert!(!o.hit && o.path != outcome3.path);
    assert!(m.clips.iter().any(|c| c.mirrored));
    assert!(m.clips.iter().filter(|c| c.mirrored).all(|c| c.split == Split::Train));
    std::fs::write(&o.path, b"SMDS garbage").unwrap();
    let (_, o2) = load_or_prepare(&root, &mirrored, &cache).unwrap();
    assert!(!o2.hit);
    std::fs::remove_dir_all(&root).unwrap();
}

#[test]
fn labels_csv_folders_load() {
    let root = temp_dir("csv");
    std::fs::write(root.join("a.bvh"), clip_text(1, 40)).unwrap();
    std::fs::write(root.join("b.bvh"), clip_text(2, 40)).unwrap();
    std::fs::write(root.join("labels.csv"), "file,content,style\na.bvh,walk,proud\nb.bvh,walk,old\n").unwrap();
    let (ds, _) = load_or_prepare(&root, &PrepareSettings::default(), &root.join("cache")).unwrap();
    assert_eq!(ds.layout, Layout::LabelsCsv);
    assert_eq!(ds.styles, vec!["old", "proud"]);
    // The scale is estimated from the legs: the synthetic hip-to-ankle length is 80 units.
    assert!((ds.units_per_metre - 100.0).abs() < 1e-9, "{}", ds.units_per_metre);
    std::fs::remove_dir_all(&root).unwrap();
}

#[test]
fn folders_without_a_dataset_say_what_they_expected() {
    let root = temp_dir("empty");
    let e = list_clips(&root).unwrap_err().to_string();
    assert!(e.contains("labels.csv") && e.contains("xia_dataset.yml"), "{e}");
    let missing = root.join("missing");
    let e = list_clips(&missing).unwrap_err();
    assert!(
        matches!(&e, DataError::File { path, line: None, message } if *path == missing && message == "not a folder"),
        "{e}"
    );
    std::fs::remove_dir_all(&root).unwrap();
}
