//! `stylemotion train`: the flags of a training run, handed to `stylemotion_train::train`.

use std::io::IsTerminal;
use std::path::PathBuf;

use anyhow::Result;
use clap::Args;
use stylemotion_data::default_cache_dir;
use stylemotion_model::RunPaths;
use stylemotion_train::{train, Ablation, RunOptions};

use crate::choices::{Ablate, Baseline, Device, Physical, Prediction, Preset, Schedule, Weighting};

#[derive(Args)]
pub struct TrainArgs {
    /// The dataset folder (Bandai-Namco, Xia, or BVH files with a labels.csv).
    #[arg(long)]
    data: PathBuf,
    /// Model preset (default cpu).
    #[arg(long, value_enum)]
    preset: Option<Preset>,
    /// A TOML model config (as written to a run's config.toml) instead of a preset.
    #[arg(long, conflicts_with = "preset")]
    config: Option<PathBuf>,
    /// Total training steps (a resumed run continues up to this).
    #[arg(long, default_value_t = 10_000)]
    steps: u64,
    /// The run folder: checkpoint, model file, metrics log, loss plot.
    #[arg(long, default_value = "runs/train")]
    out: PathBuf,
    /// Continue the run in --out from its checkpoint.
    #[arg(long)]
    resume: bool,
    /// Seed of the init, the batches, t, the noise and the condition dropout (default 0).
    #[arg(long)]
    seed: Option<u64>,
    /// Loss terms to switch off, comma-separated.
    #[arg(long, value_enum, value_delimiter = ',')]
    ablate: Vec<Ablate>,
    /// Train a baseline of paper Table 2 instead.
    #[arg(long, value_enum)]
    baseline: Option<Baseline>,
    /// Form of the velocity and acceleration losses: literal (the paper's eqs. 9–10) or matched
    /// (x̂0's differences against x0's). Default: the config's (the presets': matched).
    #[arg(long, value_enum)]
    physical_form: Option<Physical>,
    /// Weight each sample's adversarial and physical terms by ᾱ_t: true or false (default: the
    /// config's; the presets' is true). `--alpha-bar-weighting` alone means true.
    #[arg(long, num_args = 0..=1, default_missing_value = "true")]
    alpha_bar_weighting: Option<bool>,
    /// What the network predicts: x0 (the presets'), eps (the paper's; with the noise skip and
    /// uniform weighting) or v.
    #[arg(long, value_enum)]
    prediction: Option<Prediction>,
    /// β schedule: linear (the paper's, the presets') or cosine.
    #[arg(long, value_enum)]
    schedule: Option<Schedule>,
    /// Weighting of the denoising term over t: uniform, alpha-bar or min-snr (default: the
    /// target's; min-snr with γ = 5 for x0 and v, uniform for eps).
    #[arg(long, value_enum)]
    denoise_weighting: Option<Weighting>,
    /// Draw each window with probability ∝ (its style's window count)^−P, P in 0..=1: 0 visits
    /// every window once per epoch, 1 draws every style equally often (default: the config's;
    /// the presets' is 0).
    #[arg(long)]
    style_balance: Option<f64>,
    /// The same over contents, multiplied in: ∝ (its content's window count)^−P, P in 0..=1
    /// (default: the config's; the presets' is 0).
    #[arg(long)]
    content_balance: Option<f64>,
    /// Compute device: flex (CPU), or wgpu / cuda when built with those features.
    #[arg(long, value_enum, default_value_t = Device::Flex)]
    device: Device,
    /// Windows per step (default: the config's, 128).
    #[arg(long, value_parser = crate::choices::at_least_one)]
    batch: Option<usize>,
    /// Start a new run from this model file's (or run folder's) averaged weights; the network must
    /// be the same, the losses and training settings may differ (e.g. a second stage without the
    /// discriminator). Adam starts fresh.
    #[arg(long)]
    init_from: Option<PathBuf>,
    /// The learning rates fall linearly to zero over the run's last N steps (the decay phase of a
    /// warmup-stable-decay schedule; default: constant). Recorded in the run's config, so a
    /// resume keeps it.
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
    lr_decay: Option<u64>,
    /// Write a checkpoint every N steps (and always at the end).
    #[arg(long, default_value_t = 500, value_parser = clap::value_parser!(u64).range(1..))]
    checkpoint_every: u64,
    /// Cut each batch into N shards whose forward and backward passes run in parallel, one per
    /// core (default: the number of cores on the CPU device, 1 on a GPU). The losses are the same
    /// up to float rounding; 1 trains the whole batch at once.
    #[arg(long)]
    shards: Option<usize>,
    #[command(flatten)]
    prep: crate::PrepArgs,
}

pub fn run(args: &TrainArgs) -> Result<()> {
    let opts = RunOptions {
        data: args.data.clone(),
        cache_dir: args.prep.cache.clone().unwrap_or_else(default_cache_dir),
        prepare: args.prep.settings(),
        preset: args.preset.map(|p| p.name().to_string()),
        config_file: args.config.clone(),
        ablate: args.ablate.iter().map(|&a| Ablation::from(a)).collect(),
        baseline: args.baseline.map(Into::into),
        physical_form: args.physical_form.map(Into::into),
        alpha_bar_weighting: args.alpha_bar_weighting,
        prediction: args.prediction.map(Into::into),
        schedule: args.schedule.map(Into::into),
        denoise_weighting: args.denoise_weighting.map(Into::into),
        style_balance: args.style_balance,
        content_balance: args.content_balance,
        batch: args.batch,
        init_from: args.init_from.as_ref().map(|p| if p.is_dir() { RunPaths::new(p).model } else { p.clone() }),
        steps: args.steps,
        lr_decay: args.lr_decay,
        out: args.out.clone(),
        resume: args.resume,
        seed: args.seed,
        device: args.device.name().to_string(),
        checkpoint_every: args.checkpoint_every,
        shards: match args.shards {
            Some(0) => anyhow::bail!("--shards must be at least 1"),
            Some(n) => n,
            None if args.device == Device::Flex => std::thread::available_parallelism().map_or(1, usize::from),
            None => 1,
        },
        progress: std::io::stderr().is_terminal(),
    };
    let summary = train(&opts)?;
    let paths = RunPaths::new(&opts.out);
    if let (Some(first), Some(last)) = (summary.first, summary.last) {
        println!(
            "steps {}..{} in {:.1} s ({:.2} steps/s); total loss {:.4} -> {:.4}",
            summary.started_at + 1,
            summary.finished_at,
            summary.seconds,
            (summary.finished_at - summary.started_at) as f64 / summary.seconds.max(1e-9),
            first.total,
            last.total
        );
    }
    println!("run folder {}: model file {}", paths.dir.display(), paths.model.display());
    Ok(())
}
