//! Test fixtures: a labelled folder of synthetic clips and tiny-preset run options.

use std::path::{Path, PathBuf};

use stylemotion_data::PrepareSettings;
use stylemotion_motion::synthetic::write_labelled_folder;
use stylemotion_train::RunOptions;

pub fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("stylemotion-train-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Six synthetic clips of 80 frames, two contents × two styles, in a labels.csv folder.
pub fn dataset(root: &Path) -> PathBuf {
    let d = root.join("data");
    let labels =
        [("walk", "proud"), ("walk", "old"), ("run", "old"), ("run", "proud"), ("walk", "proud"), ("run", "old")];
    write_labelled_folder(&d, &labels, 80).unwrap();
    d
}

/// A tiny-preset run of `steps` steps, batch 4, into `root/<run>`.
pub fn options(root: &Path, run: &str, steps: u64, every: u64) -> RunOptions {
    RunOptions {
        data: root.join("data"),
        cache_dir: root.join("cache"),
        prepare: PrepareSettings::default(),
        preset: Some("tiny".into()),
        config_file: None,
        ablate: vec![],
        baseline: None,
        physical_form: None,
        alpha_bar_weighting: None,
        prediction: None,
        schedule: None,
        denoise_weighting: None,
        style_balance: None,
        content_balance: None,
        batch: Some(4),
        init_from: None,
        steps,
        lr_decay: None,
        out: root.join(run),
        resume: false,
        seed: Some(11),
        device: "flex".into(),
        checkpoint_every: every,
        shards: 2,
        progress: false,
    }
}

/// The logged losses of a run folder, without the wall-clock seconds.
pub fn losses(run: &Path) -> Vec<(u64, [f32; stylemotion_train::metrics::TERM_COUNT])> {
    stylemotion_train::metrics::read(&run.join("metrics.jsonl"))
        .unwrap()
        .iter()
        .map(|r| (r.step, stylemotion_train::metrics::terms(&r.losses()).map(|(_, v)| v)))
        .collect()
}
