//! `stylemotion view`: a GIF or HTML preview of a BVH file, or of two side by side.

use std::path::{Path, PathBuf};

use anyhow::{bail, Result};
use stylemotion_motion::{read_bvh, Motion};
use stylemotion_preview::{write_views, GifOptions, Scene, View};

#[derive(clap::Args)]
pub struct ViewArgs {
    /// The BVH file.
    pub input: PathBuf,
    /// A second BVH file, played beside the first on the same clock (a restyled clip next to its
    /// input).
    pub beside: Option<PathBuf>,
    /// Output file(s): `.gif` or `.html`; repeat for both.
    #[arg(long, required = true)]
    pub out: Vec<PathBuf>,
    /// The label drawn on each clip, in order (default: the file names); repeat for the second.
    #[arg(long, alias = "title")]
    pub label: Vec<String>,
    /// Width and height of each clip's panel in the GIF, in pixels.
    #[arg(long, default_value_t = 360)]
    pub size: usize,
    /// The GIF's highest frame rate: frames of faster clips are dropped (15 halves the file).
    #[arg(long, default_value_t = 30.0)]
    pub max_fps: f64,
}

/// Writes one preview per output path (`.gif` or `.html`).
pub fn view(args: &ViewArgs) -> Result<()> {
    let inputs: Vec<&PathBuf> = std::iter::once(&args.input).chain(args.beside.as_ref()).collect();
    if args.label.len() > inputs.len() {
        bail!("{} --label given for {} clip(s)", args.label.len(), inputs.len());
    }
    let scenes = inputs.iter().map(|p| load(p)).collect::<Result<Vec<_>>>()?;
    let labels: Vec<String> =
        inputs.iter().enumerate().map(|(i, p)| args.label.get(i).cloned().unwrap_or_else(|| file_label(p))).collect();
    let views: Vec<View> = scenes.iter().zip(&labels).map(|(scene, label)| View { scene, label }).collect();
    let title = labels.join(" | ");
    if !(16..=4096).contains(&args.size) || args.max_fps.is_nan() || args.max_fps < 1.0 {
        bail!("--size must be 16 to 4096 pixels and --max-fps at least 1");
    }
    let gif = GifOptions { width: args.size, height: args.size, max_fps: args.max_fps };
    for out in &args.out {
        write_views(&views, out, &title, gif).map_err(anyhow::Error::msg)?;
        let frames: Vec<String> = scenes.iter().map(|s| format!("{} frames at {:.0} fps", s.frames, s.fps)).collect();
        println!("wrote {} ({})", out.display(), frames.join(" beside "));
    }
    Ok(())
}

fn load(path: &Path) -> Result<Scene> {
    let bvh = read_bvh(path)?;
    if bvh.frames == 0 {
        bail!("{}: the clip has no frames", path.display());
    }
    Ok(Scene::new(&Motion::from_bvh(&bvh), None))
}

fn file_label(path: &Path) -> String {
    path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default()
}
