//! Previews of motion clips: an animated GIF and a self-contained HTML page that plays the clip
//! in 3-D. Both show the figure (bones paler with depth, a head) large in the frame, a camera that
//! follows it, the floor with the root path, footprints and the feet planted now, a label and a
//! frame counter; two clips (a transfer's input and output) can play side by side on one clock.

mod animated;
mod camera;
mod floor;
mod font;
mod framing;
mod html;
mod look;
mod palette;
mod raster;
mod render;
mod scene;

pub use animated::{write_gif, GifOptions};
pub use framing::{FILL, MIN_FILL};
pub use html::html_page;
pub use scene::{Scene, Step};

use std::path::Path;

use stylemotion_motion::Motion;

/// A scene and the label drawn with it ("input", "walk → elderly").
#[derive(Clone, Copy)]
pub struct View<'a> {
    pub scene: &'a Scene,
    pub label: &'a str,
}

/// Writes a preview of `scene` to `path`: `.gif` or `.html` by extension.
pub fn write_preview(scene: &Scene, path: &Path, title: &str) -> Result<(), String> {
    write_views(&[View { scene, label: title }], path, title, GifOptions::default())
}

/// Writes a restyled clip beside its input, each with its label (`["input", "walk → elderly"]`),
/// on one clock: a GIF twice as wide as a single preview, or an HTML page with two synchronised
/// panels, by `path`'s extension. Foot contacts are read from each motion. Made for `transfer`.
pub fn write_pair_preview(input: &Motion, output: &Motion, labels: [&str; 2], path: &Path) -> Result<(), String> {
    let (a, b) = (Scene::new(input, None), Scene::new(output, None));
    let views = [View { scene: &a, label: labels[0] }, View { scene: &b, label: labels[1] }];
    write_views(&views, path, &labels.join(" | "), GifOptions::default())
}

/// Writes `views` side by side to `path` (`.gif` or `.html`); `title` names the HTML page. The
/// file appears whole or not at all (written beside it, then renamed).
pub fn write_views(views: &[View], path: &Path, title: &str, gif: GifOptions) -> Result<(), String> {
    let ext = path.extension().map(|e| e.to_string_lossy().to_ascii_lowercase()).unwrap_or_default();
    let err = |e: &dyn std::fmt::Display| format!("{}: {e}", path.display());
    if let Some(empty) = views.iter().find(|v| v.scene.frames == 0) {
        return Err(err(&format!("`{}` has no frames", empty.label)));
    }
    let tmp = path.with_extension(format!("{ext}.tmp"));
    match ext.as_str() {
        "gif" => {
            let file = std::fs::File::create(&tmp).map_err(|e| err(&e))?;
            write_gif(views, std::io::BufWriter::new(file), gif).map_err(|e| err(&e))?;
        }
        "html" | "htm" => std::fs::write(&tmp, html_page(views, title)).map_err(|e| err(&e))?,
        _ => return Err(format!("{}: the preview must be a .gif or .html file", path.display())),
    }
    std::fs::rename(&tmp, path).map_err(|e| err(&e))
}

#[cfg(test)]
mod tests;
