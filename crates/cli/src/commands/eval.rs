//! `stylemotion eval`: scores a trained model against real data with the frozen classifiers of
//! `train-classifiers` (docs/evaluation.md) and writes report.json, report.md and
//! per_style_accuracy.png.

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;
use stylemotion_eval::{evaluate, EvalSettings};
use stylemotion_generate::{SamplerSettings, TransferMethod};

use crate::commands::model_source::{load_classifiers, ModelArgs, ScoringArgs};

#[derive(Args)]
pub struct EvalArgs {
    #[command(flatten)]
    model: ModelArgs,
    #[command(flatten)]
    scoring: ScoringArgs,
    /// The post-processing scored beside the network's output.
    #[command(flatten)]
    smoothing: crate::choices::SmoothingArgs,
    /// Classifiers trained with `train-classifiers --rotations-only`: the style transfer is
    /// scored a second time with them, to separate what the (copied) root path carries.
    #[arg(long)]
    rotations_classifiers: Option<PathBuf>,
    /// Generated (and real) samples per repeat.
    #[arg(short = 'n', long, default_value_t = EvalSettings::default().n, value_parser = at_least_two)]
    n: usize,
    /// Repeats with different seeds; figures are mean ± 1.96·σ/√R.
    #[arg(long, default_value_t = EvalSettings::default().repeats, value_parser = crate::choices::at_least_one)]
    repeats: usize,
    #[command(flatten)]
    sampler: crate::choices::SamplerArgs,
    /// Classifier-free guidance (with --style-guidance: the content term's weight).
    #[arg(long, default_value_t = 1.0, value_parser = crate::choices::finite)]
    guidance: f32,
    /// Separated guidance's style weight for generation (style against the content alone).
    #[arg(long, value_parser = crate::choices::finite)]
    style_guidance: Option<f32>,
    /// Separated guidance's style weight for the style transfer (default: transfer's, 2; `none`
    /// for the sampler's own guidance).
    #[arg(long, default_value = "2")]
    transfer_style_guidance: String,
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Real test windows restyled per repeat (0 skips style transfer).
    #[arg(long, default_value_t = EvalSettings::default().transfer_pairs)]
    transfer: usize,
    /// SDEdit strength of the style transfer (for inversion: how far it inverts).
    #[arg(long, default_value_t = EvalSettings::default().strength, value_parser = crate::choices::unit_interval)]
    strength: f64,
    /// Weight of the guidance that generates the restyled rotations for the kept root path.
    #[arg(long, default_value_t = 0.0)]
    path_guidance: f32,
    /// Walk each input's route at the restyled clip's own pace.
    #[arg(long)]
    retime_root: bool,
    /// Let the restyled clips keep the model's own root (speed and path) instead of the input's.
    #[arg(long, conflicts_with = "retime_root")]
    free_root: bool,
    /// Transfer targets need this many training clips of the input's content in that style (0:
    /// any other style, the protocol before this rule).
    #[arg(long, default_value_t = EvalSettings::default().min_target_clips)]
    min_target_clips: usize,
    /// Style-transfer method: sdedit, or inversion (DDIB, under each input's own labels).
    #[arg(long, value_enum, default_value_t = crate::choices::Transfer::Sdedit)]
    transfer_method: crate::choices::Transfer,
    /// What the style transfer is conditioned on for content: `input` (each input's own label,
    /// as `transfer` does by default) or `none`.
    #[arg(long, default_value = "input")]
    transfer_content: String,
    /// Smooth every clip, real and generated, by a Gaussian of this σ (frames) before its
    /// dynamics features: a diagnostic of how much of a dynamics gap is at the frame-to-frame
    /// scale (0, the default: as they are).
    #[arg(long, default_value_t = 0.0, value_parser = crate::choices::non_negative)]
    dynamics_sigma: f64,
    /// Also write dynamics.csv: every window's dynamics features (test windows, the matched
    /// floor's training windows, the generated clips raw and post-processed, with repeat and
    /// labels), to take the dynamics FID apart elsewhere.
    #[arg(long)]
    dynamics_table: bool,
    /// Output folder (default: `eval` inside the run folder).
    #[arg(long)]
    out: Option<PathBuf>,
}

/// `-n`: FID and diversity need two samples.
fn at_least_two(text: &str) -> Result<usize, String> {
    match text.parse::<usize>() {
        Ok(n) if n < 2 => Err("must be at least 2".into()),
        Ok(n) => Ok(n),
        Err(e) => Err(e.to_string()),
    }
}

pub fn run(args: &EvalArgs) -> Result<()> {
    let method = args.sampler.method(50)?;
    let (classifiers, ds) = args.scoring.load()?;
    let loaded = args.model.load()?;
    let settings =
        EvalSettings {
            n: args.n,
            repeats: args.repeats,
            sampler: SamplerSettings {
                method,
                guidance: args.guidance,
                style_guidance: args.style_guidance,
                clamp_x0: None,
                eta: args.sampler.eta as f32,
                root_from: args.sampler.root_from.into(),
                spacing: args.sampler.spacing.into(),
            },
            transfer_method: TransferMethod::from(args.transfer_method),
            seed: args.seed,
            transfer_pairs: args.transfer,
            strength: args.strength,
            transfer_content: match args.transfer_content.as_str() {
                "input" => true,
                "none" => false,
                other => anyhow::bail!("--transfer-content: unknown `{other}` (known: input, none)"),
            },
            root: crate::choices::root_path(args.free_root, args.retime_root),
            path_guidance: args.path_guidance,
            min_target_clips: args.min_target_clips,
            transfer_style_guidance: match args.transfer_style_guidance.as_str() {
                "none" => None,
                w => Some(w.parse().ok().filter(|w: &f32| w.is_finite()).ok_or_else(|| {
                    anyhow::anyhow!("--transfer-style-guidance: `{w}` is neither a number nor `none`")
                })?),
            },
            post: args.smoothing.post_process(),
            dynamics_sigma: args.dynamics_sigma,
            ..EvalSettings::default()
        };
    let out = args.out.clone().unwrap_or_else(|| match &args.model.model {
        Some(run) if run.is_dir() => run.join("eval"),
        _ => PathBuf::from("eval"),
    });
    let rotations_only = args
        .rotations_classifiers
        .as_deref()
        .map(|dir| load_classifiers(Some(dir), &burn::prelude::Device::flex()))
        .transpose()?;
    if rotations_only.as_ref().is_some_and(|c| !c.meta.training.rotations_only) {
        anyhow::bail!("--rotations-classifiers: these classifiers see the root too (train them with --rotations-only)");
    }
    let report =
        evaluate(&loaded, &classifiers, rotations_only.as_ref(), &ds, &settings, &mut |line| println!("{line}"))?;
    report.write(&out)?;
    if args.dynamics_table {
        let path = out.join("dynamics.csv");
        report.dynamics_table.write_csv(&path, &ds.contents, &ds.styles)?;
        println!("wrote {} ({} windows)", path.display(), report.dynamics_table.len());
    }
    let (g, r) = (&report.generated, &report.real);
    println!(
        "FID test {} (floor {}), FID train {}, content acc {} (real {}), style acc {} (real {})",
        g.fid_test.show(3),
        r.fid_test.show(3),
        g.fid_train.show(3),
        g.content_accuracy.show(3),
        r.content_accuracy.show(3),
        g.style_accuracy.show(3),
        r.style_accuracy.show(3)
    );
    println!(
        "wrote {}/report.json, report.md and per_style_accuracy.png in {:.0} s",
        out.display(),
        report.timings.total_s
    );
    Ok(())
}
