//! `stylemotion retarget`: carry a BVH clip onto the model's rig (or another rig's skeleton), say
//! which joint was matched to which, and measure the round trip back onto the input's rig.

use std::path::PathBuf;

use anyhow::{anyhow, Context, Result};
use clap::Args;
use stylemotion_generate::{Clip, Input, UserRig};
use stylemotion_model::backend;
use stylemotion_motion::retarget::{
    contact_agreement, first_frame, read_map_file, round_trip, Retargeter, Rig, RigMap, RoundTrip,
};
use stylemotion_motion::{read_bvh, write_bvh, Motion};

use crate::commands::model_source::load_model;

#[derive(Args)]
pub struct RetargetArgs {
    /// The clip to retarget.
    input: PathBuf,
    /// A BVH file whose skeleton to retarget onto (its rest pose, or its first frame when the rest
    /// pose is no standing body); default: the model's rig.
    #[arg(long)]
    to: Option<PathBuf>,
    /// A TOML file naming the input rig's joints (`left_forearm = "elbow_L"`); default: a built-in
    /// map, else a guess from the joint names.
    #[arg(long)]
    rig_map: Option<PathBuf>,
    /// The same for the --to rig.
    #[arg(long)]
    to_map: Option<PathBuf>,
    /// A run folder (or its model.smm) whose rig is the default target; default: the built-in model.
    #[arg(long)]
    model: Option<PathBuf>,
    /// Output folder.
    #[arg(long, default_value = "retarget")]
    out: PathBuf,
}

pub fn run(args: &RetargetArgs) -> Result<()> {
    let input = Motion::from_bvh(&read_bvh(&args.input)?);
    if input.frames() == 0 {
        anyhow::bail!("{}: the clip has no frames", args.input.display());
    }
    let stem = args.input.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "clip".into());
    std::fs::create_dir_all(&args.out).with_context(|| format!("creating {}", args.out.display()))?;
    let sk = &input.skeleton;
    let keys = sk.key_joints().map_err(|e| anyhow!("{}: {e}", args.input.display()))?;
    let units = sk.estimate_units_per_metre(&keys);
    let (there, back, joints, feet) = match &args.to {
        None => {
            let loaded = load_model(args.model.as_deref(), &backend::device("flex")?)?;
            let bridge = UserRig::new(&loaded, &input, args.rig_map.as_deref())
                .with_context(|| format!("{}", args.input.display()))?;
            println!("{}", bridge.report());
            let on_model = bridge.to_model(&input)?;
            // Through the model's representation too, as `transfer` sees the clip (at strength 0).
            let encoded = Input::encode(&loaded, &on_model)?;
            let decoded =
                Clip { frames: encoded.frames, rows: encoded.rows.clone(), start: encoded.start }.decode(&loaded);
            let through = bridge.from_model(&decoded, &input)?;
            let (joints, feet) = (mapped_joints(bridge.user_map()), keys.feet);
            let via = round_trip(&input, &through, &joints, &feet, units);
            println!(
                "through the model's representation ({} fps) and back: {}",
                loaded.info.prepare.fps,
                describe(&via)
            );
            (on_model.clone(), bridge.from_model(&on_model, &input)?, joints, feet)
        }
        Some(to) => {
            let target = Motion::from_bvh(&read_bvh(to)?);
            let rig = |m: &Motion, map: &Option<PathBuf>, path: &PathBuf| -> Result<Rig> {
                let found = match map {
                    Some(file) => read_map_file(file, &m.skeleton).map_err(anyhow::Error::from),
                    None => RigMap::find(&m.skeleton).map_err(anyhow::Error::from),
                }
                .map_err(|e| anyhow!("{}: {e}", path.display()))?;
                println!("{}: {}", path.display(), found.report(&m.skeleton));
                Rig::new(&m.skeleton, found, first_frame(m)).map_err(|e| anyhow!("{}: {e}", path.display()))
            };
            let (from, onto) = (rig(&input, &args.rig_map, &args.input)?, rig(&target, &args.to_map, to)?);
            let there = Retargeter::new(&from, &onto)
                .map_err(anyhow::Error::msg)?
                .retarget(&input, None)
                .map_err(anyhow::Error::msg)?;
            let back = Retargeter::new(&onto, &from)
                .map_err(anyhow::Error::msg)?
                .retarget(&there, Some(&input))
                .map_err(anyhow::Error::msg)?;
            let (joints, feet) = (mapped_joints(&from.map), keys.feet);
            (there, back, joints, feet)
        }
    };
    let out = args.out.join(format!("{stem}_retargeted.bvh"));
    write_bvh(&there.to_bvh(), &out).with_context(|| format!("writing {}", out.display()))?;
    println!(
        "wrote {} ({} joints, {} frames at {:.1} fps)",
        out.display(),
        there.skeleton.len(),
        there.frames(),
        there.fps()
    );
    let there_keys = there.skeleton.key_joints().map_err(anyhow::Error::msg)?;
    let there_units = there.skeleton.estimate_units_per_metre(&there_keys);
    let agree = contact_agreement((&input, &feet, units), (&there, &there_keys.feet, there_units));
    println!("foot contacts on the new rig agree with the input's in {:.1} % of frames", 100.0 * agree);
    println!("there and back onto the input's rig: {}", describe(&round_trip(&input, &back, &joints, &feet, units)));
    Ok(())
}

/// The joints that play a role: the body the round trip is measured on.
fn mapped_joints(map: &RigMap) -> Vec<usize> {
    map.map.pairs().map(|(_, j)| j).collect()
}

fn describe(r: &RoundTrip) -> String {
    format!(
        "body joints moved {:.2} mm on average (largest {:.1} mm), foot contacts kept in {:.1} % of frames",
        1000.0 * r.mean_m,
        1000.0 * r.max_m,
        100.0 * r.contact_agreement
    )
}
