//! A self-contained HTML page that plays one clip, or several side by side on one clock, in 3-D in
//! a browser: no network, no library, one file that works when opened from disk. The camera path
//! is the GIF's ([`crate::framing::Shot`]), so both previews frame the figure alike.

use stylemotion_motion::{Side, Vec3};

use crate::framing::Shot;
use crate::scene::HEAD_RADIUS_M;
use crate::View;

const TEMPLATE: &str = include_str!("player.html");

/// The width over height each panel of the page is framed for: a single clip fills a wide
/// window, a pair shares it in square panels.
fn panel_aspect(panels: usize) -> f64 {
    if panels == 1 {
        1.5
    } else {
        1.0
    }
}

/// The page for `views`, titled `title`.
pub fn html_page(views: &[View], title: &str) -> String {
    let aspect = panel_aspect(views.len());
    let clips: Vec<serde_json::Value> = views.iter().map(|v| clip_json(v, aspect)).collect();
    let data = serde_json::json!({ "clips": clips });
    // `</` cannot appear inside the JSON script element.
    let json = data.to_string().replace("</", "<\\/");
    TEMPLATE.replace("__TITLE__", &escape(title)).replace("__DATA__", &json)
}

fn clip_json(view: &View, aspect: f64) -> serde_json::Value {
    let scene = view.scene;
    let m = 1.0 / scene.units_per_metre;
    // Millimetre precision keeps the page small.
    let round = |v: f64| (v * m * 1000.0).round() / 1000.0;
    let xyz = |p: &Vec3| [round(p.x()), round(p.y()), round(p.z())];
    let positions: Vec<f64> = scene.positions.iter().flatten().flat_map(xyz).collect();
    let bones: Vec<serde_json::Value> = scene
        .bones
        .iter()
        .map(|(p, c, side)| {
            let side = match side {
                Some(Side::Left) => "left",
                Some(Side::Right) => "right",
                None => "centre",
            };
            serde_json::json!([p, c, side])
        })
        .collect();
    let contacts: Vec<u8> = scene.contacts.iter().flat_map(|r| r.iter().map(|c| *c as u8)).collect();
    let heads: Vec<f64> = (0..scene.frames).filter_map(|f| scene.head_at(f)).flat_map(|(c, _)| xyz(&c)).collect();
    let steps: Vec<serde_json::Value> = scene
        .steps()
        .iter()
        .map(|s| serde_json::json!([s.foot, s.start, s.end, round(s.at.x()), round(s.at.z())]))
        .collect();
    let shot = Shot::new(scene, aspect);
    let targets: Vec<f64> = shot.targets.iter().flat_map(xyz).collect();
    let distances: Vec<f64> = shot.distances.iter().map(|&d| round(d)).collect();
    serde_json::json!({
        "label": view.label,
        "frames": scene.frames,
        "fps": (scene.fps * 1000.0).round() / 1000.0,
        "joints": scene.positions.first().map(|f| f.len()).unwrap_or(0),
        "positions": positions,
        "bones": bones,
        "feet": scene.feet,
        "contacts": contacts,
        "pelvis": scene.pelvis,
        "floor": round(scene.floor),
        "heads": heads,
        "headRadius": scene.head.map(|_| HEAD_RADIUS_M),
        "hips": scene.hips.map(|(l, r)| [l, r]),
        "steps": steps,
        "camera": { "yaw": shot.yaw, "pitch": shot.pitch, "aspect": aspect, "targets": targets, "distances": distances },
    })
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}
