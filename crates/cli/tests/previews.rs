//! `stylemotion view` end to end: the GIF decodes with one frame per clip frame, and the HTML page
//! renders the figure in headless Chromium (opt-in: runs where `chromium` is installed).

use std::path::PathBuf;
use std::process::Command;

use stylemotion_motion::bvh::to_bvh_string;
use stylemotion_motion::geom::Axis;
use stylemotion_motion::synthetic::{humanoid, wavy_motion};

fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("stylemotion-view-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn clip(dir: &std::path::Path) -> PathBuf {
    let path = dir.join("walk.bvh");
    std::fs::write(&path, to_bvh_string(&wavy_motion(&humanoid([Axis::Z, Axis::X, Axis::Y]), 45, 30.0, 3).to_bvh()))
        .unwrap();
    path
}

#[test]
fn view_writes_a_gif_and_an_html_page() {
    let d = temp_dir("both");
    let bvh = clip(&d);
    let (gif, html) = (d.join("walk.gif"), d.join("walk.html"));
    let o = Command::new(env!("CARGO_BIN_EXE_stylemotion"))
        .args(["view", bvh.to_str().unwrap(), "--out", gif.to_str().unwrap(), "--out", html.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let bytes = std::fs::read(&gif).unwrap();
    assert_eq!(&bytes[..6], b"GIF89a");
    // One image descriptor (0x2C after a graphic control block) per frame.
    let frames = bytes.windows(2).filter(|w| w[0] == 0x00 && w[1] == 0x2C).count();
    assert!(frames >= 45, "{frames} frames");
    let page = std::fs::read_to_string(&html).unwrap();
    assert!(page.contains("\"frames\":45"));
    // Bad input: a missing file and an unknown extension fail cleanly.
    let o = Command::new(env!("CARGO_BIN_EXE_stylemotion"))
        .args(["view", "/no/such.bvh", "--out", "x.gif"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("/no/such.bvh"));
    let o = Command::new(env!("CARGO_BIN_EXE_stylemotion"))
        .args(["view", bvh.to_str().unwrap(), "--out", d.join("x.png").to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn view_writes_two_clips_side_by_side_with_their_labels() {
    let d = temp_dir("pair");
    let first = clip(&d);
    let second = d.join("old.bvh");
    std::fs::write(&second, to_bvh_string(&wavy_motion(&humanoid([Axis::Z, Axis::X, Axis::Y]), 30, 30.0, 4).to_bvh()))
        .unwrap();
    let (single, pair, html) = (d.join("single.gif"), d.join("pair.gif"), d.join("pair.html"));
    let view = |args: &[&str]| {
        let o = Command::new(env!("CARGO_BIN_EXE_stylemotion")).arg("view").args(args).output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    };
    view(&[first.to_str().unwrap(), "--out", single.to_str().unwrap()]);
    let (a, b) = (first.to_str().unwrap(), second.to_str().unwrap());
    view(&[
        a,
        b,
        "--label",
        "input",
        "--label",
        "walk → old",
        "--out",
        pair.to_str().unwrap(),
        "--out",
        html.to_str().unwrap(),
    ]);
    // The logical screen width is bytes 6..8 of the GIF header.
    let width = |p: &PathBuf| {
        let bytes = std::fs::read(p).unwrap();
        u16::from_le_bytes([bytes[6], bytes[7]])
    };
    assert_eq!(width(&pair), 2 * width(&single));
    let page = std::fs::read_to_string(&html).unwrap();
    assert!(page.contains("\"label\":\"input\"") && page.contains("walk → old"));
    assert!(page.contains("\"frames\":45") && page.contains("\"frames\":30"));
    // A third label has no clip to go on.
    let o = Command::new(env!("CARGO_BIN_EXE_stylemotion"))
        .args(["view", a, "--label", "x", "--label", "y", "--out", single.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    std::fs::remove_dir_all(&d).unwrap();
}

/// Opt-in: renders the page in headless Chromium and checks that the figure's colours are drawn.
#[test]
fn html_preview_renders_in_headless_chromium_when_installed() {
    if Command::new("chromium").arg("--version").output().is_err() {
        eprintln!("skipped: chromium is not installed (apt install chromium)");
        return;
    }
    let d = temp_dir("chromium");
    let bvh = clip(&d);
    let html = d.join("walk.html");
    let o = Command::new(env!("CARGO_BIN_EXE_stylemotion"))
        .args(["view", bvh.to_str().unwrap(), "--out", html.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success());
    let shot = d.join("shot.png");
    let o = Command::new("chromium")
        .args(["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run"])
        .args(["--disable-background-networking", "--disable-component-update", "--disable-sync"])
        .arg(format!("--user-data-dir={}", d.join("profile").display()))
        .args(["--window-size=480,360", "--virtual-time-budget=1500"])
        .arg(format!("--screenshot={}", shot.display()))
        .arg(format!("file://{}", html.display()))
        .output()
        .unwrap();
    assert!(shot.exists(), "no screenshot: {}", String::from_utf8_lossy(&o.stderr));
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&shot).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    let px = info.color_type.samples();
    // A limb's colour at any depth: its base colour faded up to halfway to the background.
    let count = |rgb: [u8; 3]| {
        let shades: Vec<[f64; 3]> = (0..=10)
            .map(|k| {
                let t = 0.05 * k as f64;
                std::array::from_fn(|i| rgb[i] as f64 + ([247.0, 247.0, 243.0][i] - rgb[i] as f64) * t)
            })
            .collect();
        buf.chunks(px)
            .filter(|p| shades.iter().any(|s| p[..3].iter().zip(s).all(|(a, b)| (*a as f64 - b).abs() < 12.0)))
            .count()
    };
    // Left limbs (#1e6ec8) and right limbs (#e1731e) appear on the canvas.
    assert!(count([0x1e, 0x6e, 0xc8]) > 50, "no left-limb pixels");
    assert!(count([0xe1, 0x73, 0x1e]) > 50, "no right-limb pixels");
    std::fs::remove_dir_all(&d).unwrap();
}
