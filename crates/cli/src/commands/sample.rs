//! `stylemotion sample` and `stylemotion labels`: new clips of a content in a style from a
//! trained model, one BVH (and GIF) per sample; the model's label vocabulary.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;
use stylemotion_generate::jump::border_jump;
use stylemotion_generate::labels::{content_index, style_weights};
use stylemotion_generate::windows::default_overlap;
use stylemotion_generate::{sample, Request, SamplerSettings, UserRig};
use stylemotion_motion::{read_bvh, Motion};

use crate::commands::clip_out::{file_safe, write_clip, ClipFlags, DEFAULT_DDIM_STEPS};
use crate::commands::model_source::{load_model, ModelArgs};

#[derive(Args)]
pub struct SampleArgs {
    #[command(flatten)]
    model: ModelArgs,
    /// Content label (`stylemotion labels` lists them; `none` for unconditional).
    #[arg(long)]
    content: String,
    /// Style label, or a blend such as `angry=0.5,old=0.5`.
    #[arg(long)]
    style: String,
    /// Number of samples (one batch).
    #[arg(short = 'n', long, default_value_t = 1, value_parser = crate::choices::at_least_one)]
    n: usize,
    /// Frames per clip (default: three of the model's windows, 96 frames = 3.2 s for the built-in
    /// model); clips longer than a window are stitched from overlapping windows.
    #[arg(long, value_parser = crate::choices::at_least_one)]
    frames: Option<usize>,
    /// Frames each later window shares with the previous one (default: a quarter window).
    #[arg(long)]
    overlap: Option<usize>,
    /// How windows are stitched: `joint` (all denoised together, their predictions averaged
    /// over the overlaps at every step) or `sequential` (each inpaints the one before, the two
    /// cross-faded over the overlap).
    #[arg(long, value_enum, default_value = "joint")]
    stitch: crate::choices::StitchArg,
    #[command(flatten)]
    sampler: crate::choices::SamplerArgs,
    /// Write the clips on this BVH file's rig (its skeleton, channels and joint names; the CMU
    /// skeleton, Mixamo, a rig whose joint names say what they are) instead of the model's.
    #[arg(long)]
    rig: Option<PathBuf>,
    /// A TOML file naming the --rig file's joints (`left_forearm = "elbow_L"`; docs/retargeting.md).
    #[arg(long, requires = "rig")]
    rig_map: Option<PathBuf>,
    /// Output folder.
    #[arg(long, default_value = "samples")]
    out: PathBuf,
    #[command(flatten)]
    flags: ClipFlags,
}

/// A default clip of a few seconds: what a user expects to look at, now that the output is smooth
/// enough to stitch (docs/sampling.md).
const DEFAULT_WINDOWS: usize = 3;

pub fn run(args: &SampleArgs) -> Result<()> {
    let method = args.sampler.method(DEFAULT_DDIM_STEPS)?;
    let loaded = args.model.load()?;
    let content = content_index(&loaded.info.contents, &args.content)?;
    let style_weights = style_weights(&loaded.info.styles, &args.style)?;
    // Read the user's rig before sampling, so that a bad file fails at once.
    let bridge = match &args.rig {
        Some(path) => {
            let rig = Motion::from_bvh(&read_bvh(path)?);
            let bridge =
                UserRig::new(&loaded, &rig, args.rig_map.as_deref()).with_context(|| format!("{}", path.display()))?;
            println!("{}", bridge.report());
            Some(bridge)
        }
        None => None,
    };
    let onto = bridge.as_ref().map(|b| move |m: &Motion| Ok(b.onto_rig(m)?));
    let onto_rig = onto.as_ref().map(|f| f as &dyn Fn(&Motion) -> Result<Motion>);
    let window = loaded.config.network.window;
    let req = Request {
        content,
        style_weights,
        n: args.n,
        frames: args.frames.unwrap_or(DEFAULT_WINDOWS * window),
        overlap: args.overlap.unwrap_or(default_overlap(window)),
        stitching: args.stitch.into(),
        settings: SamplerSettings {
            method,
            guidance: args.flags.guidance,
            style_guidance: args.flags.style_guidance,
            clamp_x0: None,
            eta: args.sampler.eta as f32,
            root_from: args.sampler.root_from.into(),
            spacing: args.sampler.spacing.into(),
        },
        seed: args.flags.seed,
    };
    let clock = std::time::Instant::now();
    let samples = sample(&loaded, &req)?;
    println!(
        "sampled {} clip(s) of {} frames with {} ({}) in {:.1} s",
        args.n,
        req.frames,
        method,
        crate::commands::clip_out::describe_sampling(&req.settings),
        clock.elapsed().as_secs_f64()
    );
    std::fs::create_dir_all(&args.out).with_context(|| format!("creating {}", args.out.display()))?;
    let tag = format!("{}_{}_seed{}", file_safe(&args.content), file_safe(&args.style), args.flags.seed);
    for (i, clip) in samples.clips.iter().enumerate() {
        let stem = args.out.join(format!("{tag}_{i:03}"));
        write_clip(&loaded, clip, &stem, args.flags.post_process(), !args.flags.no_preview, onto_rig)?;
        report_borders(&loaded, clip, &samples.borders);
    }
    Ok(())
}

/// For clips stitched from windows: how visible the borders are in the decoded (not yet
/// post-processed) motion, against the clip's own median velocity change.
pub fn report_borders(loaded: &stylemotion_generate::Loaded, clip: &stylemotion_generate::Clip, borders: &[usize]) {
    let raw = clip.decode(loaded);
    let positions = stylemotion_motion::kinematics::world_positions(&raw);
    if let Some(j) = border_jump(&positions, raw.skeleton.len(), borders) {
        let shown: Vec<String> = borders.iter().take(6).map(|b| b.to_string()).collect();
        let more = if borders.len() > shown.len() { ", …" } else { "" };
        println!(
            "  window seams (cross-fades begin or end) at {} frames ({}{more}): velocity change {:.3} vs the \
             clip's median {:.3} per frame² (ratio {:.2})",
            borders.len(),
            shown.join(", "),
            j.border,
            j.median,
            j.ratio
        );
    }
}

/// `stylemotion labels`: what a model can be asked for.
pub fn labels(model: Option<&std::path::Path>) -> Result<()> {
    let loaded = load_model(model, &burn::prelude::Device::flex())?;
    let c = &loaded.config;
    println!(
        "{} ({:?} model, {} training steps, {}-frame windows at {} fps)",
        loaded.path.display(),
        c.network.variant,
        loaded.step,
        c.network.window,
        loaded.info.prepare.fps
    );
    println!("contents: {}", loaded.info.contents.join(", "));
    println!("styles: {}", loaded.info.styles.join(", "));
    Ok(())
}
