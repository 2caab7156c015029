//! `stylemotion train-classifiers`: the frozen content and style classifiers that `eval` scores
//! models with, trained on a dataset's real training windows and tested on its test windows.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result};
use clap::Args;
use stylemotion_data::{default_cache_dir, load_or_prepare};
use stylemotion_eval::{train_classifiers, ClassifierTraining};

#[derive(Args)]
pub struct TrainClassifiersArgs {
    /// The dataset folder (the same one the models are trained on).
    #[arg(long)]
    data: PathBuf,
    /// Folder to write classifiers.json, content.bpk and style.bpk into.
    #[arg(long)]
    out: PathBuf,
    /// Passes over the training windows.
    #[arg(long, default_value_t = ClassifierTraining::default().epochs)]
    epochs: usize,
    #[arg(long, default_value_t = ClassifierTraining::default().batch)]
    batch: usize,
    #[arg(long, default_value_t = ClassifierTraining::default().lr)]
    lr: f64,
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Classifiers that see the rotations only (root channels held at their mean), for
    /// `eval --rotations-classifiers`: what of a clip's style and content the root path carries.
    #[arg(long)]
    rotations_only: bool,
    #[command(flatten)]
    prep: crate::PrepArgs,
}

pub fn run(args: &TrainClassifiersArgs) -> Result<()> {
    let settings = ClassifierTraining {
        epochs: args.epochs,
        batch: args.batch,
        lr: args.lr,
        seed: args.seed,
        rotations_only: args.rotations_only,
    };
    if !args.lr.is_finite() || args.lr <= 0.0 {
        anyhow::bail!("--lr must be a positive number");
    }
    let cache = args.prep.cache.clone().unwrap_or_else(default_cache_dir);
    let (ds, _) = load_or_prepare(&args.data, &args.prep.settings(), &cache)
        .map_err(anyhow::Error::msg)
        .with_context(|| format!("preparing {}", args.data.display()))?;
    println!(
        "{}: {} training and {} test windows, {} contents, {} styles",
        args.data.display(),
        ds.train_windows().len(),
        ds.test_windows().len(),
        ds.contents.len(),
        ds.styles.len()
    );
    let clock = Instant::now();
    let classifiers = train_classifiers(&ds, &settings, &mut |line| println!("{line}"))?;
    classifiers.save(&args.out)?;
    let m = &classifiers.meta;
    for (name, r) in [("content", &m.content), ("style", &m.style)] {
        println!(
            "{name} classifier: test accuracy {:.1} % on {} windows (train {:.1} %), trained in {:.0} s",
            100.0 * r.test_accuracy,
            r.test_windows,
            100.0 * r.train_accuracy,
            r.train_seconds
        );
    }
    println!("wrote {} in {:.0} s", args.out.display(), clock.elapsed().as_secs_f64());
    Ok(())
}
