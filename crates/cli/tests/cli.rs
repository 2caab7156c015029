//! The `stylemotion` binary end to end, on dataset folders the tests write themselves.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use stylemotion_motion::bvh::to_bvh_string;
use stylemotion_motion::geom::Axis;
use stylemotion_motion::synthetic::{humanoid, wavy_motion};

fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("stylemotion-cli-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn run(args: &[&str], cache: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_stylemotion")).args(args).env("STYLEMOTION_CACHE", cache).output().unwrap()
}

fn text(o: &Output) -> (String, String) {
    (String::from_utf8_lossy(&o.stdout).into_owned(), String::from_utf8_lossy(&o.stderr).into_owned())
}

/// A labelled folder of three synthetic clips.
fn csv_folder(tag: &str) -> PathBuf {
    let d = temp_dir(tag);
    let sk = humanoid([Axis::Z, Axis::X, Axis::Y]);
    for (i, name) in ["a", "b", "c"].iter().enumerate() {
        std::fs::write(d.join(format!("{name}.bvh")), to_bvh_string(&wavy_motion(&sk, 50, 30.0, i as u64).to_bvh()))
            .unwrap();
    }
    std::fs::write(d.join("labels.csv"), "file,content,style\na.bvh,walk,proud\nb.bvh,walk,old\nc.bvh,run,old\n")
        .unwrap();
    d
}

#[test]
fn inspect_prints_the_content_style_table() {
    let d = csv_folder("inspect");
    let o = run(&["data", "inspect", d.to_str().unwrap(), "--timings"], &d.join("cache"));
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert!(out.contains("3 clips, 150 frames"), "{out}");
    assert!(out.contains("Skeleton: 17 joints"), "{out}");
    assert!(out.lines().any(|l| l.starts_with("walk") && l.contains("proud") && l.contains("50")), "{out}");
    assert!(out.contains("preparing from the BVHs") && out.contains("loading the cache"), "{out}");
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn check_passes_good_clips_and_export_writes_a_readable_bvh() {
    let d = csv_folder("check");
    let o = run(&["data", "check", d.to_str().unwrap()], &d.join("cache"));
    let (out, err) = text(&o);
    assert!(o.status.success(), "{out}\n{err}");
    assert!(out.contains("All 3 clips pass."), "{out}");
    let bvh = d.join("out.bvh");
    let o =
        run(&["data", "export", d.to_str().unwrap(), "--clip", "b", "--out", bvh.to_str().unwrap()], &d.join("cache"));
    assert!(o.status.success(), "{:?}", text(&o));
    let back = stylemotion_motion::read_bvh(&bvh).unwrap();
    assert_eq!((back.skeleton.len(), back.frames), (17, 50));
    let o = run(
        &["data", "export", d.to_str().unwrap(), "--clip", "zzz", "--out", bvh.to_str().unwrap()],
        &d.join("cache"),
    );
    assert!(!o.status.success());
    assert!(text(&o).1.contains("no clip named `zzz`"), "{:?}", text(&o));
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn bad_bvh_files_fail_with_file_and_line_and_never_panic() {
    let d = temp_dir("bad");
    let good = to_bvh_string(&wavy_motion(&humanoid([Axis::Z, Axis::X, Axis::Y]), 10, 30.0, 1).to_bvh());
    let lines: Vec<&str> = good.lines().collect();
    let cases = [
        ("empty.bvh", String::new(), ":1:"),
        ("truncated.bvh", lines[..lines.len() - 3].join("\n"), &*format!(":{}:", lines.len() - 3)),
        ("garbled.bvh", good.replacen("OFFSET", "OFFSTE", 2), ":"),
    ];
    for (name, body, line_marker) in cases {
        let path = d.join(name);
        std::fs::write(&path, body).unwrap();
        let o = run(&["data", "check", path.to_str().unwrap()], &d.join("cache"));
        let (_, err) = text(&o);
        assert_eq!(o.status.code(), Some(1), "{name}: {err}");
        assert!(err.contains(&format!("{}{line_marker}", path.display())), "{name}: {err}");
        assert!(!err.contains("panicked"), "{name}: {err}");
    }
    let o = run(&["data", "inspect", d.to_str().unwrap()], &d.join("cache"));
    assert_eq!(o.status.code(), Some(1));
    assert!(text(&o).1.contains("no dataset found"), "{:?}", text(&o));
    std::fs::remove_dir_all(&d).unwrap();
}

/// Opt-in: runs only where Blender is installed (`apt install blender`); it imports a BVH that
/// stylemotion decoded and wrote, and compares the bone and frame counts.
#[test]
fn exported_bvh_imports_in_blender_when_blender_is_installed() {
    let Ok(status) = Command::new("blender").arg("--version").output() else {
        eprintln!("skipped: Blender is not installed");
        return;
    };
    assert!(status.status.success());
    let d = csv_folder("blender");
    let bvh = d.join("exported.bvh");
    let o =
        run(&["data", "export", d.to_str().unwrap(), "--clip", "a", "--out", bvh.to_str().unwrap()], &d.join("cache"));
    assert!(o.status.success(), "{:?}", text(&o));
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tools/blender_import_check.py");
    let o = Command::new("blender")
        .args(["--background", "--factory-startup", "--python"])
        .arg(&script)
        .arg("--")
        .arg(&bvh)
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("bones=17 frames=50"), "{out}");
    std::fs::remove_dir_all(&d).unwrap();
}
