//! Tests of the written previews, read back as a viewer would: GIF frames decoded to pixels, the
//! HTML page's embedded data parsed.

use stylemotion_motion::geom::Axis;
use stylemotion_motion::synthetic::{humanoid, walking_clip, wavy_motion};
use stylemotion_motion::{Motion, Side};

use super::*;
use crate::look::{self, Part};

/// Decoded frames of a GIF as RGB rows, with the image size and the frame delays.
struct Decoded {
    width: usize,
    height: usize,
    frames: Vec<Vec<[u8; 3]>>,
    delays: Vec<u16>,
}

fn decode(bytes: &[u8]) -> Decoded {
    let mut options = gif::DecodeOptions::new();
    options.set_color_output(gif::ColorOutput::RGBA);
    let mut d = options.read_info(bytes).unwrap();
    let (width, height) = (d.width() as usize, d.height() as usize);
    let (mut frames, mut delays) = (Vec::new(), Vec::new());
    while let Some(f) = d.read_next_frame().unwrap() {
        assert_eq!((f.width as usize, f.height as usize), (width, height), "every frame is whole");
        frames.push(f.buffer.chunks(4).map(|p| [p[0], p[1], p[2]]).collect());
        delays.push(f.delay);
    }
    Decoded { width, height, frames, delays }
}

fn gif_of(views: &[View], width: usize, height: usize) -> Decoded {
    let mut bytes = Vec::new();
    write_gif(views, &mut bytes, GifOptions { width, height, max_fps: 30.0 }).unwrap();
    decode(&bytes)
}

/// The colours the figure's bones and head are filled or edged with.
fn figure_colours() -> Vec<[u8; 3]> {
    let parts = [Part::Limb(Some(Side::Left)), Part::Limb(Some(Side::Right)), Part::Limb(None), Part::Head];
    parts.iter().flat_map(|&p| (0..look::DEPTH_LEVELS).flat_map(move |l| <[_; 2]>::from(look::part(p, l)))).collect()
}

/// First and last rows holding a figure pixel.
fn figure_rows(frame: &[[u8; 3]], width: usize) -> Option<(usize, usize)> {
    let colours = figure_colours();
    let rows: Vec<usize> = frame
        .chunks(width)
        .enumerate()
        .filter(|(_, row)| row.iter().any(|p| colours.contains(p)))
        .map(|(y, _)| y)
        .collect();
    Some((*rows.first()?, *rows.last()?))
}

#[test]
fn gif_has_one_frame_per_clip_frame_and_decodes() {
    let m = wavy_motion(&humanoid([Axis::Z, Axis::X, Axis::Y]), 12, 30.0, 1);
    let scene = Scene::new(&m, None);
    let gif = gif_of(&[View { scene: &scene, label: "wavy" }], 64, 64);
    assert_eq!(gif.frames.len(), 12);
    assert_eq!(gif.delays.iter().map(|&d| d as u32).sum::<u32>(), 40, "12 frames at 30 fps last 0.4 s");
    assert!(gif.frames.iter().all(|f| figure_rows(f, gif.width).is_some()), "the figure is drawn in every frame");
}

#[test]
fn clips_faster_than_30_fps_drop_frames_but_keep_their_duration() {
    let m = wavy_motion(&humanoid([Axis::Z, Axis::X, Axis::Y]), 24, 60.0, 1);
    let scene = Scene::new(&m, None);
    let gif = gif_of(&[View { scene: &scene, label: "60 fps" }], 48, 48);
    assert_eq!(gif.frames.len(), 12);
    assert_eq!(gif.delays.iter().map(|&d| d as u32).sum::<u32>(), 40, "24 frames at 60 fps last 0.4 s");
}

#[test]
fn the_figure_fills_at_least_60_percent_of_the_height_in_every_frame_of_a_walk() {
    // Four seconds at 1.6 m/s: the walker ends 6.4 m from where it started.
    let scene = Scene::new(&walking_clip(120), None);
    let gif = gif_of(&[View { scene: &scene, label: "walk" }], 120, 120);
    for (f, frame) in gif.frames.iter().enumerate() {
        let (top, bottom) = figure_rows(frame, gif.width).expect("the figure is in the frame");
        let share = (bottom + 1 - top) as f64 / gif.height as f64;
        assert!(share >= MIN_FILL, "frame {f}: the figure is {:.0} % of the height", 100.0 * share);
        assert!(top > 0 && bottom < gif.height - 1, "frame {f}: the figure touches the edge ({top}..{bottom})");
    }
}

#[test]
fn only_the_frame_counter_changes_between_frames_of_a_still_clip() {
    let still = Motion::rest(&humanoid([Axis::Z, Axis::X, Axis::Y]), 12, 1.0 / 30.0);
    let scene = Scene::new(&still, None);
    let (w, h) = (160, 160);
    let gif = gif_of(&[View { scene: &scene, label: "still" }], w, h);
    let changed: Vec<(usize, usize)> =
        (0..w * h).filter(|&i| gif.frames[0][i] != gif.frames[1][i]).map(|i| (i % w, i / w)).collect();
    assert!(!changed.is_empty(), "the counter (1/12, 2/12) differs between frames");
    // The counter sits in the top-right corner, clear of the label at the top left.
    assert!(changed.iter().all(|&(x, y)| x > w / 2 && y < 40), "only the counter changes: {changed:?}");
    // The label is drawn: text-coloured pixels at the top left.
    let text =
        (0..40).flat_map(|y| (0..w / 2).map(move |x| (x, y))).filter(|&(x, y)| gif.frames[0][y * w + x] == look::TEXT);
    assert!(text.count() > 10, "the label is in the image");
}

#[test]
fn a_pair_is_twice_as_wide_and_its_left_half_is_the_single_preview() {
    let input = Scene::new(&walking_clip(20), None);
    let output = Scene::new(&wavy_motion(&humanoid([Axis::Z, Axis::X, Axis::Y]), 14, 30.0, 2), None);
    let (w, h) = (80, 80);
    let single = gif_of(&[View { scene: &input, label: "input" }], w, h);
    let pair =
        gif_of(&[View { scene: &input, label: "input" }, View { scene: &output, label: "walk → elderly" }], w, h);
    assert_eq!((pair.width, pair.height), (2 * w, h));
    assert_eq!(pair.frames.len(), 20, "the longer clip sets the length");
    for (f, (p, s)) in pair.frames.iter().zip(&single.frames).enumerate() {
        let left: Vec<[u8; 3]> = p.chunks(2 * w).flat_map(|row| row[..w].to_vec()).collect();
        assert_eq!(&left, s, "frame {f}: the left panel is the input's own preview");
        let right: Vec<[u8; 3]> = p.chunks(2 * w).flat_map(|row| row[w..].to_vec()).collect();
        assert!(figure_rows(&right, w).is_some(), "frame {f}: the output is drawn on the right");
    }
    // The shorter clip holds its last frame: its panel stops changing after frame 14.
    let right =
        |f: usize| -> Vec<[u8; 3]> { pair.frames[f].chunks(2 * w).flat_map(|row| row[w + w / 2..].to_vec()).collect() };
    assert_eq!(right(15), right(19));
}

#[test]
fn clips_whose_frame_rates_differ_by_rounding_step_together() {
    // A BVH frame time of 0.0333333 s (30.00003 fps) beside the same motion at exactly 30 fps,
    // as `transfer` pairs an input file with its restyled clip: every frame alike in both panels,
    // counters included.
    let mut read = wavy_motion(&humanoid([Axis::Z, Axis::X, Axis::Y]), 12, 30.0, 1);
    read.frame_time = 0.0333333;
    let exact = Motion { frame_time: 1.0 / 30.0, ..read.clone() };
    let (a, b) = (Scene::new(&read, None), Scene::new(&exact, None));
    let w = 96;
    let pair = gif_of(&[View { scene: &a, label: "clip" }, View { scene: &b, label: "clip" }], w, 96);
    assert_eq!(pair.frames.len(), 12);
    for (f, frame) in pair.frames.iter().enumerate() {
        let half = |from: usize| -> Vec<[u8; 3]> {
            frame.chunks(2 * w).flat_map(|row| row[from + 1..from + w].to_vec()).collect()
        };
        assert!(half(0) == half(w), "frame {f}: the panels differ");
    }
}

#[test]
fn html_page_embeds_every_clip_and_works_offline() {
    let m = wavy_motion(&humanoid([Axis::Z, Axis::X, Axis::Y]), 5, 30.0, 1);
    let n = walking_clip(7);
    let (a, b) = (Scene::new(&m, None), Scene::new(&n, None));
    let page =
        html_page(&[View { scene: &a, label: "input" }, View { scene: &b, label: "walk → old" }], "walk <proud>");
    assert!(page.contains("walk &lt;proud&gt;"));
    assert!(!page.contains("__DATA__") && !page.contains("__TITLE__"));
    let start = page.find("application/json\">").unwrap() + "application/json\">".len();
    let end = page[start..].find("</script>").unwrap() + start;
    let data: serde_json::Value = serde_json::from_str(&page[start..end]).unwrap();
    let clips = data["clips"].as_array().unwrap();
    assert_eq!(clips.len(), 2);
    assert_eq!(clips[1]["label"], "walk → old");
    for (clip, frames) in clips.iter().zip([5, 7]) {
        assert_eq!(clip["frames"], frames);
        assert_eq!(clip["positions"].as_array().unwrap().len(), frames * 17 * 3);
        assert_eq!(clip["heads"].as_array().unwrap().len(), frames * 3);
        assert_eq!(clip["camera"]["distances"].as_array().unwrap().len(), frames);
    }
    assert!(!page.contains("http://") && !page.contains("https://"), "the page must work offline");
}

#[test]
fn other_extensions_and_empty_clips_are_refused() {
    let m = wavy_motion(&humanoid([Axis::Z, Axis::X, Axis::Y]), 2, 30.0, 1);
    let e = write_preview(&Scene::new(&m, None), Path::new("/tmp/x.png"), "x").unwrap_err();
    assert!(matches!(&e, PreviewError::Extension(p) if p == Path::new("/tmp/x.png")), "{e}");
    assert!(e.to_string().contains(".gif or .html"), "{e}");
    let empty = Motion::rest(&humanoid([Axis::Z, Axis::X, Axis::Y]), 0, 1.0 / 30.0);
    let e = write_preview(&Scene::new(&empty, None), Path::new("/tmp/x.gif"), "empty").unwrap_err();
    assert!(e.to_string().starts_with("/tmp/x.gif: `empty` has no frames"), "{e}");
}
