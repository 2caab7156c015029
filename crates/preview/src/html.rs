//! A self-contained HTML page that plays a clip in 3-D in a browser: no network, no library,
//! one file that works when opened from disk.

use stylemotion_motion::Side;

use crate::scene::Scene;

const TEMPLATE: &str = include_str!("player.html");

/// The page for `scene`, titled `title`.
pub fn html_page(scene: &Scene, title: &str) -> String {
    let m = 1.0 / scene.units_per_metre;
    // Millimetre precision keeps the page small.
    let round = |v: f64| (v * m * 1000.0).round() / 1000.0;
    let positions: Vec<f64> =
        scene.positions.iter().flatten().flat_map(|p| [round(p.x()), round(p.y()), round(p.z())]).collect();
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
    let data = serde_json::json!({
        "frames": scene.frames,
        "fps": (scene.fps * 1000.0).round() / 1000.0,
        "joints": scene.positions.first().map(|f| f.len()).unwrap_or(0),
        "positions": positions,
        "bones": bones,
        "feet": scene.feet,
        "contacts": contacts,
        "pelvis": scene.pelvis,
        "floor": round(scene.floor),
    });
    // `</` cannot appear inside the JSON script element.
    let json = data.to_string().replace("</", "<\\/");
    TEMPLATE.replace("__TITLE__", &escape(title)).replace("__DATA__", &json)
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}
