//! Writing a generated or restyled clip: decode on the model's skeleton, post-process (printing
//! the foot-skating ratio before and after), write the BVH and, optionally, a GIF preview.

use std::path::Path;

use anyhow::{Context, Result};
use stylemotion_data::representation::FrameLayout;
use stylemotion_generate::{Clip, Loaded};
use stylemotion_motion::contacts::{floor_levels, foot_skating_ratio_on_floors};
use stylemotion_motion::foot_sliding::{foot_sliding, FootSliding};
use stylemotion_motion::kinematics::world_positions;
use stylemotion_motion::postprocess::{postprocess_no_worse, Kept, PostProcess};
use stylemotion_motion::{write_bvh, Motion};
use stylemotion_preview::{write_pair_preview, write_preview, Scene};

/// The flags `sample` and `transfer` share: guidance, seed and what is written.
#[derive(clap::Args)]
pub struct ClipFlags {
    /// Classifier-free guidance scale; 1 is the plain conditional model. With --style-guidance,
    /// the weight of the content term (content against nothing).
    #[arg(long, default_value_t = 1.0, value_parser = crate::choices::finite)]
    pub guidance: f32,
    /// Separated guidance: the style term's own weight (style against the content alone;
    /// docs/sampling.md). Default: plain guidance for `sample`, 2 for `transfer`.
    #[arg(long, value_parser = crate::choices::finite)]
    pub style_guidance: Option<f32>,
    /// Seed of the sampler's noise: the same seed gives byte-identical files.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Write the network's output as decoded, without smoothing and foot clean-up.
    #[arg(long)]
    pub no_postprocess: bool,
    #[command(flatten)]
    pub smoothing: crate::choices::SmoothingArgs,
    /// Skip the GIF previews.
    #[arg(long)]
    pub no_preview: bool,
}

impl ClipFlags {
    /// The post-processing to apply, `None` with `--no-postprocess`.
    pub fn post_process(&self) -> Option<PostProcess> {
        (!self.no_postprocess).then(|| self.smoothing.post_process())
    }
}

/// The sampler's settings as `sample` and `transfer` print them beside the method: the guidance
/// weights, and DDIM's η when it is not 0.
pub fn describe_sampling(settings: &stylemotion_generate::SamplerSettings) -> String {
    let guidance = match settings.style_guidance {
        Some(ws) if ws != settings.guidance => format!("guidance: content {}, style {ws}", settings.guidance),
        _ => format!("guidance {}", settings.guidance),
    };
    match settings.method {
        stylemotion_generate::Method::Ddim { .. } if settings.eta > 0.0 => format!("{guidance}, η {}", settings.eta),
        _ => guidance,
    }
}

/// DDIM steps when `--steps` is not given to `sample` or `transfer`: 20, chosen by the sampler
/// table of docs/sampling.md.
pub const DEFAULT_DDIM_STEPS: usize = 20;

/// Foot-skating ratio of `motion` on the model's skeleton, with the training thresholds, on the
/// floor levels of `reference` (the clip before post-processing), so that before and after are
/// measured with the same yardstick.
pub fn skating(loaded: &Loaded, motion: &Motion, reference: &Motion) -> f64 {
    let rig = &loaded.rig;
    let (n, feet) = (rig.skeleton.len(), &rig.keys.feet);
    let reference = world_positions(reference);
    let floors = floor_levels(&reference, n, feet);
    let th = loaded.info.prepare.encode.contacts;
    foot_skating_ratio_on_floors(&world_positions(motion), n, feet, &floors, motion.fps(), rig.units_per_metre, th)
}

/// Sliding of `motion`'s planted feet, with the contact head's contacts.
fn sliding(loaded: &Loaded, motion: &Motion, contacts: &[[f64; 4]]) -> FootSliding {
    let rig = &loaded.rig;
    foot_sliding(
        &world_positions(motion),
        rig.skeleton.len(),
        &rig.keys.feet,
        contacts,
        motion.fps(),
        rig.units_per_metre,
    )
}

fn show_sliding(s: &FootSliding) -> String {
    format!(
        "{:.1} cm per contact, {} of {} contacts slide > 2.5 cm",
        s.cm_per_contact(),
        s.sliding_contacts,
        s.contacts
    )
}

/// Carries a finished clip from the model's skeleton onto the user's rig before it is written.
pub type OntoRig<'a> = &'a dyn Fn(&Motion) -> Result<Motion>;

/// The clip as written: finished on the model's skeleton, and as the BVH file holds it (on the
/// user's rig when it was carried there).
pub struct Written {
    pub on_model: Motion,
    pub in_file: Motion,
}

/// Writes `stem.bvh` (and `stem.gif` unless `preview` is false), post-processed by `post` when
/// given, on the user's rig when `onto` is given.
pub fn write_clip(
    loaded: &Loaded,
    clip: &Clip,
    stem: &Path,
    post: Option<PostProcess>,
    preview: bool,
    onto: Option<OntoRig>,
) -> Result<Written> {
    let raw = clip.decode(loaded);
    let contacts = clip.contacts(&FrameLayout { rotations: loaded.config.network.n_rot });
    let (motion, skate) = if let Some(settings) = &post {
        let (rig, th) = (&loaded.rig, loaded.info.prepare.encode.contacts);
        let (motion, kept, before, after) =
            postprocess_no_worse(&raw, &rig.keys, &contacts, settings, rig.units_per_metre, th);
        let note = match kept {
            Kept::Full => String::new(),
            Kept::FeetOnly => "; smoothing left out: it made the feet slide".into(),
            Kept::Partial { left, runs } => {
                format!("; {left} of {runs} ankle and toe contacts left unpinned: pinning them made the feet slide")
            }
            Kept::Raw => "; clean-up left out: it made the feet slide".into(),
        };
        (motion, format!("foot skating {:.1} % → {:.1} % after post-processing{note}", 100.0 * before, 100.0 * after))
    } else {
        let before = skating(loaded, &raw, &raw);
        (raw.clone(), format!("foot skating {:.1} % (no post-processing)", 100.0 * before))
    };
    let written = match onto {
        Some(onto) => onto(&motion)?,
        None => motion.clone(),
    };
    let bvh = with_suffix(stem, "bvh");
    write_bvh(&written.to_bvh(), &bvh).with_context(|| format!("writing {}", bvh.display()))?;
    let rig =
        if onto.is_some() { format!(", on the user's rig: {} joints", written.skeleton.len()) } else { String::new() };
    println!("wrote {} ({} frames at {:.0} fps{rig}; {skate})", bvh.display(), written.frames(), written.fps());
    let raw_sliding = show_sliding(&sliding(loaded, &raw, &contacts));
    if post.is_some() {
        let written = show_sliding(&sliding(loaded, &motion, &contacts));
        println!("  planted feet: {raw_sliding}; after post-processing {written}");
    } else {
        println!("  planted feet: {raw_sliding}");
    }
    if preview {
        let gif = with_suffix(stem, "gif");
        let flags = contacts.iter().map(|c| c.iter().map(|&p| p > 0.5).collect()).collect();
        let title = preview_title(stem);
        // A clip on the user's rig has its own frame rate: its contacts are read from its motion.
        let scene = if onto.is_some() { Scene::new(&written, None) } else { Scene::new(&motion, Some(flags)) };
        write_preview(&scene, &gif, &title).map_err(anyhow::Error::msg)?;
        println!("wrote {}", gif.display());
    }
    Ok(Written { on_model: motion, in_file: written })
}

/// Writes `stem.gif`: the restyled clip beside its input, both as the user gave and gets them.
pub fn write_transfer_preview(input: &Motion, output: &Motion, stem: &Path, style: &str) -> Result<()> {
    let gif = with_suffix(stem, "gif");
    let name = stem.file_name().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let source = name.rsplit_once("_to_").map_or(name.as_str(), |(input, _)| input).to_string();
    let labels = [format!("input: {source}"), format!("restyled: {style}")];
    write_pair_preview(input, output, [labels[0].as_str(), labels[1].as_str()], &gif).map_err(anyhow::Error::msg)?;
    println!("wrote {} (the input beside the restyled clip)", gif.display());
    Ok(())
}

/// The label drawn on a clip's preview, read from its file stem:
/// `walk_active_seed1_000_to_elderly` → `walk · active · seed1 · 000 → elderly`.
fn preview_title(stem: &Path) -> String {
    let name = stem.file_name().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    name.split("_to_").map(|part| part.replace('_', " · ")).collect::<Vec<_>>().join(" → ")
}

/// A file-name-safe form of a label spec (`angry=0.5,old=0.5` → `angry-0.5_old-0.5`).
/// `stem` + `.ext`, keeping any dots already in the stem (`old-0.5` is not an extension).
fn with_suffix(stem: &std::path::Path, ext: &str) -> std::path::PathBuf {
    let mut name = stem.as_os_str().to_os_string();
    name.push(".");
    name.push(ext);
    name.into()
}

pub fn file_safe(spec: &str) -> String {
    spec.chars()
        .map(|c| match c {
            '=' => '-',
            ',' => '_',
            c if c.is_ascii_alphanumeric() || c == '.' || c == '-' || c == '_' => c,
            _ => '_',
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn preview_titles_read_the_stem() {
        assert_eq!(preview_title(Path::new("out/walk_elderly_seed1_000")), "walk · elderly · seed1 · 000");
        assert_eq!(
            preview_title(Path::new("walk_active_seed1_000_to_elderly")),
            "walk · active · seed1 · 000 → elderly"
        );
    }
}
