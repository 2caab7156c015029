//! Checkpoints are never seen half-written, and a diverging run stops at the first non-finite
//! loss with its last good checkpoint intact.

mod common;

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use common::{dataset, options, temp_dir};
use stylemotion_model::ModelConfig;
use stylemotion_model::RunPaths;
use stylemotion_train::{checkpoint, train};

#[test]
fn a_reader_never_observes_a_partial_checkpoint() {
    let root = temp_dir("atomic");
    dataset(&root);
    let paths = RunPaths::new(&root.join("run"));
    let done = Arc::new(AtomicBool::new(false));
    let reader = {
        let (done, ck) = (done.clone(), paths.checkpoint.clone());
        std::thread::spawn(move || {
            let (mut complete, mut steps) = (0, std::collections::BTreeSet::new());
            while !done.load(Ordering::SeqCst) {
                if ck.exists() {
                    // Every read sees a whole file whose sections add up (checked by `read`).
                    let c = checkpoint::read(&ck).expect("a checkpoint that exists is complete");
                    steps.insert(c.header.step);
                    complete += 1;
                }
            }
            (complete, steps)
        })
    };
    // A checkpoint at every step: many renames over the file while it is being read.
    train(&options(&root, "run", 12, 1)).unwrap();
    done.store(true, Ordering::SeqCst);
    let (complete, steps) = reader.join().unwrap();
    assert!(complete > 0 && steps.len() > 1, "the reader saw {complete} reads of steps {steps:?}");
    std::fs::remove_dir_all(&root).unwrap();
}

#[test]
fn a_non_finite_loss_stops_the_run_and_keeps_the_last_good_checkpoint() {
    let root = temp_dir("nan");
    let data = dataset(&root);
    // Learn the dataset's sizes from a first short run, then blow the learning rate up.
    train(&options(&root, "probe", 1, 1)).unwrap();
    let text = std::fs::read_to_string(RunPaths::new(&root.join("probe")).config).unwrap();
    let mut config = ModelConfig::from_toml(&text).unwrap();
    config.training.train.lr = 1e30;
    let file = root.join("diverge.toml");
    std::fs::write(&file, config.to_toml()).unwrap();
    let mut opts = options(&root, "run", 20, 1);
    (opts.preset, opts.config_file, opts.data) = (None, Some(file), data);
    let e = format!("{:#}", train(&opts).unwrap_err());
    assert!(e.contains("loss is NaN") || e.contains("loss is inf"), "{e}");
    let failed: u64 = e.strip_prefix("step ").and_then(|s| s.split(':').next()).unwrap().parse().unwrap();
    assert!(failed > 1, "{e}");
    let kept = checkpoint::read(&RunPaths::new(&root.join("run")).checkpoint).unwrap();
    assert_eq!(kept.header.step, failed - 1, "{e}");
    assert!(e.contains(&format!("checkpoint, step {}", failed - 1)), "{e}");
    // The log ends at the last finite step.
    let logged = common::losses(&root.join("run"));
    assert_eq!(logged.last().unwrap().0, failed - 1);
    std::fs::remove_dir_all(&root).unwrap();
}
