//! Previews of motion clips: an animated GIF and a self-contained HTML page that plays the clip
//! in 3-D. Both show the figure (bones paler with depth, a head) large in the frame, a camera that
//! follows it, the floor with the root path, footprints and the feet planted now, a label and a
//! frame counter; two clips (a transfer's input and output) can play side by side on one clock.

mod animated;
mod camera;
pub mod chart;
mod error;
mod floor;
mod font;
mod framing;
mod html;
mod look;
mod palette;
mod raster;
mod render;
mod scene;
pub mod table;

pub use animated::{write_gif, GifOptions};
pub use error::PreviewError;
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
pub fn write_preview(scene: &Scene, path: &Path, title: &str) -> Result<(), PreviewError> {
    write_views(&[View { scene, label: title }], path, title, GifOptions::default())
}

/// Writes a restyled clip beside its input, each with its label (`["input", "walk → elderly"]`),
/// on one clock: a GIF twice as wide as a single preview, or an HTML page with two synchronised
/// panels, by `path`'s extension. Foot contacts are read from each motion. Made for `transfer`.
pub fn write_pair_preview(input: &Motion, output: &Motion, labels: [&str; 2], path: &Path) -> Result<(), PreviewError> {
    let (a, b) = (Scene::new(input, None), Scene::new(output, None));
    let views = [View { scene: &a, label: labels[0] }, View { scene: &b, label: labels[1] }];
    write_views(&views, path, &labels.join(" | "), GifOptions::default())
}

/// Writes `views` side by side to `path` (`.gif` or `.html`); `title` names the HTML page. The
/// file appears whole or not at all (written beside it, then renamed).
pub fn write_views(views: &[View], path: &Path, title: &str, gif: GifOptions) -> Result<(), PreviewError> {
    let ext = path.extension().map(|e| e.to_string_lossy().to_ascii_lowercase()).unwrap_or_default();
    if !matches!(ext.as_str(), "gif" | "html" | "htm") {
        return Err(PreviewError::Extension(path.to_path_buf()));
    }
    let tmp = path.with_extension(format!("{ext}.tmp"));
    let write = || -> Result<(), PreviewError> {
        if let Some(empty) = views.iter().find(|v| v.scene.frames == 0) {
            return Err(PreviewError::NoFrames(empty.label.to_string()));
        }
        if ext == "gif" {
            let file = std::fs::File::create(&tmp)?;
            write_gif(views, std::io::BufWriter::new(file), gif)?;
        } else {
            std::fs::write(&tmp, html_page(views, title))?;
        }
        Ok(std::fs::rename(&tmp, path)?)
    };
    write().map_err(|e| PreviewError::Writing { path: path.to_path_buf(), error: Box::new(e) })
}

#[cfg(test)]
mod tests;
