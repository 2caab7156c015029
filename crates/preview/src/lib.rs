//! Previews of motion clips: an animated GIF of a stick figure on a floor grid (camera following
//! the pelvis, contacts marked) and a self-contained HTML page that plays the clip in 3-D.

mod animated;
mod camera;
mod html;
mod raster;
mod scene;

pub use animated::{write_gif, GifOptions};
pub use html::html_page;
pub use scene::Scene;

use std::path::Path;

/// Writes a preview of `scene` to `path`: `.gif` or `.html` by extension.
pub fn write_preview(scene: &Scene, path: &Path, title: &str) -> Result<(), String> {
    let ext = path.extension().map(|e| e.to_string_lossy().to_ascii_lowercase()).unwrap_or_default();
    let err = |e: &dyn std::fmt::Display| format!("{}: {e}", path.display());
    let tmp = path.with_extension(format!("{ext}.tmp"));
    match ext.as_str() {
        "gif" => {
            let file = std::fs::File::create(&tmp).map_err(|e| err(&e))?;
            write_gif(scene, std::io::BufWriter::new(file), GifOptions::default()).map_err(|e| err(&e))?;
        }
        "html" | "htm" => std::fs::write(&tmp, html_page(scene, title)).map_err(|e| err(&e))?,
        _ => return Err(format!("{}: the preview must be a .gif or .html file", path.display())),
    }
    std::fs::rename(&tmp, path).map_err(|e| err(&e))
}

#[cfg(test)]
mod tests {
    use super::*;
    use stylemotion_motion::geom::Axis;
    use stylemotion_motion::synthetic::{humanoid, wavy_motion};

    #[test]
    fn gif_has_one_frame_per_clip_frame_and_decodes() {
        let m = wavy_motion(&humanoid([Axis::Z, Axis::X, Axis::Y]), 12, 30.0, 1);
        let scene = Scene::new(&m, None);
        let mut bytes = Vec::new();
        write_gif(&scene, &mut bytes, GifOptions { width: 64, height: 64 }).unwrap();
        let mut decoder = gif::DecodeOptions::new();
        decoder.set_color_output(gif::ColorOutput::Indexed);
        let mut d = decoder.read_info(bytes.as_slice()).unwrap();
        let mut frames = 0;
        let mut delays = 0u32;
        while let Some(f) = d.read_next_frame().unwrap() {
            frames += 1;
            delays += f.delay as u32;
            // The figure is drawn: some pixels are bone colours.
            assert!(f.buffer.iter().any(|&p| (2..=4).contains(&p)));
        }
        assert_eq!(frames, 12);
        assert_eq!(delays, 40, "12 frames at 30 fps last 0.4 s");
    }

    #[test]
    fn html_page_embeds_the_clip() {
        let m = wavy_motion(&humanoid([Axis::Z, Axis::X, Axis::Y]), 5, 30.0, 1);
        let page = html_page(&Scene::new(&m, None), "walk <proud>");
        assert!(page.contains("walk &lt;proud&gt;"));
        assert!(!page.contains("__DATA__") && !page.contains("__TITLE__"));
        let start = page.find("application/json\">").unwrap() + "application/json\">".len();
        let end = page[start..].find("</script>").unwrap() + start;
        let data: serde_json::Value = serde_json::from_str(&page[start..end]).unwrap();
        assert_eq!(data["frames"], 5);
        assert_eq!(data["positions"].as_array().unwrap().len(), 5 * 17 * 3);
        assert!(!page.contains("http://") && !page.contains("https://"), "the page must work offline");
    }

    #[test]
    fn other_extensions_are_refused() {
        let m = wavy_motion(&humanoid([Axis::Z, Axis::X, Axis::Y]), 2, 30.0, 1);
        let e = write_preview(&Scene::new(&m, None), Path::new("/tmp/x.png"), "x").unwrap_err();
        assert!(e.contains(".gif or .html"));
    }
}
