//! `stylemotion view`: a GIF or HTML preview of a BVH file.

use std::path::{Path, PathBuf};

use anyhow::{bail, Result};
use stylemotion_motion::{read_bvh, Motion};
use stylemotion_preview::{write_preview, Scene};

/// Writes one preview per output path (`.gif` or `.html`).
pub fn view(input: &Path, outputs: &[PathBuf]) -> Result<()> {
    if outputs.is_empty() {
        bail!("give at least one --out FILE.gif or --out FILE.html");
    }
    let bvh = read_bvh(input)?;
    if bvh.frames == 0 {
        bail!("{}: the clip has no frames", input.display());
    }
    let motion = Motion::from_bvh(&bvh);
    let scene = Scene::new(&motion, None);
    let title = input.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    for out in outputs {
        write_preview(&scene, out, &title).map_err(anyhow::Error::msg)?;
        println!("wrote {} ({} frames at {:.0} fps)", out.display(), scene.frames, scene.fps);
    }
    Ok(())
}
