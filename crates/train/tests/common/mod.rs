//! Test fixtures: a labelled folder of synthetic clips and tiny-preset run options.

use std::path::{Path, PathBuf};

use stylemotion_data::PrepareSettings;
use stylemotion_motion::bvh::to_bvh_string;
use stylemotion_motion::geom::Axis;
use stylemotion_motion::synthetic::{humanoid, wavy_motion};
use stylemotion_train::TrainOptions;

pub fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("stylemotion-train-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Six synthetic clips of 80 frames, two contents × two styles, in a labels.csv folder.
pub fn dataset(root: &Path) -> PathBuf {
    let d = root.join("data");
    std::fs::create_dir_all(&d).unwrap();
    let sk = humanoid([Axis::Z, Axis::X, Axis::Y]);
    let mut labels = String::from("file,content,style\n");
    for (i, (content, style)) in
        [("walk", "proud"), ("walk", "old"), ("run", "old"), ("run", "proud"), ("walk", "proud"), ("run", "old")]
            .iter()
            .enumerate()
    {
        let name = format!("clip{i}.bvh");
        std::fs::write(d.join(&name), to_bvh_string(&wavy_motion(&sk, 80, 30.0, i as u64).to_bvh())).unwrap();
        labels.push_str(&format!("{name},{content},{style}\n"));
    }
    std::fs::write(d.join("labels.csv"), labels).unwrap();
    d
}

/// A tiny-preset run of `steps` steps, batch 4, into `root/<run>`.
pub fn options(root: &Path, run: &str, steps: u64, every: u64) -> TrainOptions {
    TrainOptions {
        data: root.join("data"),
        cache_dir: root.join("cache"),
        prepare: PrepareSettings::default(),
        preset: Some("tiny".into()),
        config_file: None,
        ablate: vec![],
        baseline: None,
        batch: Some(4),
        steps,
        out: root.join(run),
        resume: false,
        seed: Some(11),
        device: "flex".into(),
        checkpoint_every: every,
        progress: false,
    }
}

/// The logged losses of a run folder, without the wall-clock seconds.
pub fn losses(run: &Path) -> Vec<(u64, [f32; 8])> {
    stylemotion_train::metrics::read(&run.join("metrics.jsonl"))
        .unwrap()
        .iter()
        .map(|r| (r.step, stylemotion_train::metrics::terms(&r.losses()).map(|(_, v)| v)))
        .collect()
}
