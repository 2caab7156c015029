//! `stylemotion eval-transfer`: style transfer over a grid of settings, every setting on the same
//! pairs, written as transfer_curve.json/.md/.png (docs/sampling.md, "Choosing the transfer
//! settings").

use std::path::PathBuf;

use anyhow::{bail, Result};
use clap::Args;
use stylemotion_eval::transfer_curve::transfer_curve;
use stylemotion_eval::transfer_set::TransferSettings;
use stylemotion_generate::{Method, RootFrom, SamplerSettings, TransferMethod};

use crate::commands::model_source::{ModelArgs, ScoringArgs};

#[derive(Args)]
pub struct EvalTransferArgs {
    #[command(flatten)]
    model: ModelArgs,
    #[command(flatten)]
    scoring: ScoringArgs,
    /// Methods, comma-separated: sdedit, inversion.
    #[arg(long, value_enum, value_delimiter = ',', default_value = "sdedit,inversion")]
    methods: Vec<crate::choices::Transfer>,
    /// Strengths, comma-separated, each in 0..1.
    #[arg(long, default_value = "0.3,0.5,0.8")]
    strengths: String,
    /// Guidance weights, comma-separated (with --style-guidance: the content term's).
    #[arg(long, default_value = "1,3")]
    guidance: String,
    /// Separated guidance's style weights, comma-separated (default: plain guidance).
    #[arg(long)]
    style_guidance: Option<String>,
    /// Content conditioning, comma-separated: none, input.
    #[arg(long, default_value = "none,input")]
    content: String,
    /// Let the model choose the root (speed and path) instead of keeping the input's.
    #[arg(long, conflicts_with = "retime_root")]
    free_root: bool,
    /// Walk the input's route at the restyled clip's own pace.
    #[arg(long)]
    retime_root: bool,
    /// Weights of the kept path's guidance, comma-separated (0: off).
    #[arg(long, default_value = "0")]
    path_guidance: String,
    /// Pairs of test window and target style, the same for every setting.
    #[arg(long, default_value_t = 100)]
    pairs: usize,
    /// DDIM steps.
    #[arg(long, default_value_t = 20, value_parser = crate::choices::at_least_one)]
    steps: usize,
    /// Training clips a target needs of the input's content.
    #[arg(long, default_value_t = 3)]
    min_target_clips: usize,
    /// The post-processing whose foot sliding is reported beside the raw output's.
    #[command(flatten)]
    smoothing: crate::choices::SmoothingArgs,
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Output folder.
    #[arg(long, default_value = "eval-transfer")]
    out: PathBuf,
}

fn list<T>(flag: &str, text: &str, parse: impl Fn(&str) -> Result<T>) -> Result<Vec<T>> {
    let items: Vec<T> = text.split(',').map(|s| parse(s.trim())).collect::<Result<_>>()?;
    if items.is_empty() {
        bail!("--{flag} needs at least one value");
    }
    Ok(items)
}

fn number<T: std::str::FromStr>(flag: &'static str) -> impl Fn(&str) -> Result<T> {
    move |s| s.parse().map_err(|_| anyhow::anyhow!("--{flag}: `{s}` is not a number"))
}

pub fn run(args: &EvalTransferArgs) -> Result<()> {
    let methods: Vec<TransferMethod> = args.methods.iter().map(|&m| m.into()).collect();
    if methods.is_empty() {
        bail!("--methods needs at least one value");
    }
    let strengths = list("strengths", &args.strengths, number::<f64>("strengths"))?;
    if let Some(s) = strengths.iter().find(|s| !(0.0..=1.0).contains(*s)) {
        bail!("--strengths must be between 0 and 1 (got {s})");
    }
    let guidance = list("guidance", &args.guidance, number::<f32>("guidance"))?;
    let style_guidance: Vec<Option<f32>> = match &args.style_guidance {
        Some(text) => list("style-guidance", text, number::<f32>("style-guidance"))?.into_iter().map(Some).collect(),
        None => vec![None],
    };
    if guidance.iter().chain(style_guidance.iter().flatten()).any(|w| !w.is_finite()) {
        bail!("guidance weights must be finite numbers");
    }
    let contents = list("content", &args.content, |s| match s {
        "none" => Ok(false),
        "input" => Ok(true),
        other => bail!("--content: unknown `{other}` (known: none, input)"),
    })?;
    let path_weights = list("path-guidance", &args.path_guidance, number::<f32>("path-guidance"))?;
    if path_weights.iter().any(|w| !w.is_finite() || *w < 0.0) {
        bail!("--path-guidance weights must be finite and not negative");
    }
    let root = crate::choices::root_path(args.free_root, args.retime_root);
    let method = Method::Ddim { steps: args.steps };
    let mut grid = Vec::new();
    for &m in &methods {
        for &content_known in &contents {
            for &w in &guidance {
                for &ws in &style_guidance {
                    for (&strength, &path_guidance) in
                        strengths.iter().flat_map(|s| path_weights.iter().map(move |p| (s, p)))
                    {
                        grid.push(TransferSettings {
                            path_guidance,
                            pairs: args.pairs,
                            strength,
                            method: m,
                            content_known,
                            root,
                            sampler: SamplerSettings {
                                method,
                                guidance: w,
                                style_guidance: ws,
                                clamp_x0: None,
                                eta: 0.0,
                                root_from: RootFrom::default(),
                                ..SamplerSettings::default()
                            },
                            min_target_clips: args.min_target_clips,
                            post: args.smoothing.post_process(),
                        });
                    }
                }
            }
        }
    }
    let (classifiers, ds) = args.scoring.load()?;
    let loaded = args.model.load()?;
    println!("{} settings × {} pairs", grid.len(), args.pairs);
    let curve = transfer_curve(&loaded, &classifiers, &ds, &grid, args.seed, &mut |line| println!("{line}"))?;
    curve.write(&args.out)?;
    println!("wrote {}/transfer_curve.json, .md and .png", args.out.display());
    Ok(())
}
