//! `stylemotion transfer`: restyle a BVH clip with a trained model (SDEdit or DDIM inversion),
//! keeping its root path; prints how far the result's path is from the input's.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;
use stylemotion_eval::kept::kept_between;
use stylemotion_generate::labels::{content_index, style_weights};
use stylemotion_generate::transfer::{noising_steps, root_path_distance};
use stylemotion_generate::{transfer, Input, Method, Settings, TransferMethod, TransferRequest};
use stylemotion_model::backend;
use stylemotion_motion::{read_bvh, Motion};

use crate::commands::clip_out::{file_safe, write_clip, ClipFlags};
use crate::commands::model_source::load_model;

#[derive(Args)]
pub struct TransferArgs {
    /// The clip to restyle, on the model's skeleton.
    input: PathBuf,
    /// A run folder (or its model.smm); default: the model built into stylemotion.
    #[arg(long)]
    model: Option<PathBuf>,
    /// Target style, or a blend such as `angry=0.5,old=0.5`.
    #[arg(long)]
    style: String,
    /// How much to change, 0..1: the input is noised to t0 = strength·T.
    #[arg(long, default_value_t = 0.5)]
    strength: f64,
    /// sdedit or inversion (DDIM inversion under the unconditional style, then DDIM back).
    #[arg(long, default_value = "sdedit")]
    method: String,
    /// Content label to condition on (default: none, so the input itself carries its content).
    #[arg(long)]
    content: Option<String>,
    /// Reverse process for SDEdit: ddpm or ddim (inversion always uses DDIM).
    #[arg(long, default_value = "ddim")]
    sampler: String,
    /// DDIM steps over the whole schedule's span up to t0 (default 20: within noise of 1000 DDPM steps for the x0 model, docs/sampling.md).
    #[arg(long)]
    steps: Option<usize>,
    /// Frames each later window shares with the previous one, for inputs longer than a window.
    #[arg(long)]
    overlap: Option<usize>,
    /// Output folder.
    #[arg(long, default_value = "transfer")]
    out: PathBuf,
    #[command(flatten)]
    flags: ClipFlags,
}

pub fn run(args: &TransferArgs) -> Result<()> {
    // Refuse a bad strength before loading anything.
    noising_steps(args.strength, 1)?;
    let method = TransferMethod::parse(&args.method)?;
    let sampler =
        Method::parse(&args.sampler, args.steps.or(crate::commands::clip_out::default_ddim_steps(&args.sampler)))?;
    let device = backend::device(&args.flags.device)?;
    let loaded = load_model(args.model.as_deref(), &device)?;
    let content = match &args.content {
        Some(c) => content_index(&loaded.info.contents, c)?,
        None => loaded.config.n_contents,
    };
    let style_weights = style_weights(&loaded.info.styles, &args.style)?;
    let bvh = read_bvh(&args.input)?;
    if bvh.frames < 2 {
        anyhow::bail!("{}: a clip needs at least 2 frames", args.input.display());
    }
    let input = Input::encode(&loaded, &Motion::from_bvh(&bvh)).with_context(|| format!("{}", args.input.display()))?;
    let req = TransferRequest {
        content,
        style_weights,
        strength: args.strength,
        method,
        settings: Settings { method: sampler, guidance: args.flags.guidance, clamp_x0: None },
        overlap: args.overlap.unwrap_or(loaded.config.window / 4),
        seed: args.flags.seed,
    };
    let clock = std::time::Instant::now();
    let clip = transfer(&loaded, &input, &req)?;
    println!(
        "restyled {} frames with {:?} at strength {} in {:.1} s",
        input.frames,
        method,
        args.strength,
        clock.elapsed().as_secs_f64()
    );
    std::fs::create_dir_all(&args.out).with_context(|| format!("creating {}", args.out.display()))?;
    let stem_in = args.input.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "clip".into());
    let stem = args.out.join(format!("{stem_in}_to_{}", file_safe(&args.style)));
    let motion = write_clip(&loaded, &clip, &stem, !args.flags.no_postprocess, !args.flags.no_preview)?;
    let d = root_path_distance(&motion, &input.motion, loaded.rig.keys.pelvis) / loaded.rig.units_per_metre;
    println!("root path distance to the input: {:.1} mm (mean over frames, ground plane)", 1000.0 * d);
    let kept = kept_between(&input.motion, &motion, &loaded.rig, loaded.info.prepare.encode.contacts);
    let gait = match (kept.gait_correlation, kept.gait_lag_frames) {
        (Some(r), Some(lag)) => format!("gait correlation {r:.2} (best lag {lag} frames)"),
        _ => "no alternating gait in both clips".into(),
    };
    println!(
        "kept of the input: foot contacts agree in {:.0} % of frames, {gait}, root-aligned joint distance {:.1} cm \
         (legs {:.1}, arms {:.1}, torso {:.1})",
        100.0 * kept.contact_agreement,
        100.0 * kept.joint_distance_m,
        100.0 * kept.part_distance_m[0],
        100.0 * kept.part_distance_m[1],
        100.0 * kept.part_distance_m[2]
    );
    Ok(())
}
