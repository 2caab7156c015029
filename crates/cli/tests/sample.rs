//! `stylemotion sample`, `labels` and `transfer` end to end on a tiny model trained for two steps
//! on synthetic clips: outputs, determinism and the error cases.

use std::path::PathBuf;
use std::process::Command;

use stylemotion_motion::bvh::to_bvh_string;
use stylemotion_motion::geom::Axis;
use stylemotion_motion::synthetic::{humanoid, wavy_motion, write_labelled_folder};

mod common;
use common::{failed, ok, run};

fn folder() -> PathBuf {
    let d = std::env::temp_dir().join(format!("stylemotion-cli-sample-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    let labels = [("walk", "proud"), ("walk", "old"), ("run", "old"), ("run", "proud")];
    write_labelled_folder(&d.join("data"), &labels, 80).unwrap();
    d
}

#[test]
fn sample_labels_and_transfer() {
    let d = folder();
    let s = |p: &str| d.join(p).to_str().unwrap().to_string();
    let (data, model) = (s("data"), s("run"));
    ok(&run(&d, &["train", "--data", &data, "--out", &model, "--preset", "tiny", "--batch", "4", "--steps", "2"]));

    let labels = ok(&run(&d, &["labels", "--model", &model]));
    assert!(labels.contains("contents: run, walk") && labels.contains("styles: old, proud"), "{labels}");

    let sample = |out: &str, seed: &str| {
        let o = s(out);
        let args = ["sample", "--model", &model, "--content", "walk", "--style", "old=0.5,proud=0.5", "-n", "2"];
        run(
            &d,
            &[&args[..], &["--frames", "40", "--sampler", "ddim", "--steps", "5", "--seed", seed, "--out", &o]]
                .concat(),
        )
    };
    let first = ok(&sample("a", "3"));
    assert!(first.contains("foot skating") && first.contains("after post-processing"), "{first}");
    ok(&sample("b", "3"));
    ok(&sample("c", "4"));
    let name = "walk_old-0.5_proud-0.5_seed3_001.bvh";
    let a = std::fs::read(d.join("a").join(name)).unwrap();
    assert_eq!(a, std::fs::read(d.join("b").join(name)).unwrap(), "same seed, same bytes");
    assert_ne!(a, std::fs::read(d.join("c/walk_old-0.5_proud-0.5_seed4_001.bvh")).unwrap());
    assert!(d.join("a/walk_old-0.5_proud-0.5_seed3_000.gif").exists());
    assert!(String::from_utf8_lossy(&a).contains("Frames: 40"));

    let e = failed(&run(&d, &["sample", "--model", &model, "--content", "walk", "--style", "happy"]));
    assert!(e.contains("unknown style `happy`") && e.contains("old, proud"), "{e}");
    let e = failed(&run(&d, &["sample", "--model", &model, "--content", "swim", "--style", "old"]));
    assert!(e.contains("unknown content `swim`") && e.contains("run, walk"), "{e}");
    let e = failed(&run(&d, &["sample", "--model", &s("nowhere"), "--content", "walk", "--style", "old"]));
    assert!(e.contains("does not exist"), "{e}");

    let input = s("data/clip1.bvh");
    let t = ["transfer", &input, "--model", &model, "--style", "proud", "--sampler", "ddim", "--steps", "5"];
    let e = failed(&run(&d, &[&t[..], &["--strength", "1.5"]].concat()));
    assert!(e.contains("'--strength <STRENGTH>'") && e.contains("must be between 0 and 1"), "{e}");
    let done = ok(&run(&d, &[&t[..], &["--strength", "0.4", "--out", &s("t"), "--no-preview"]].concat()));
    assert!(done.contains("root path distance to the input"), "{done}");
    assert!(d.join("t/clip1_to_proud.bvh").exists());
    // The restyling is conditioned on the input's own content by default; the built-in
    // classifiers read another skeleton than this model's, so without flags it is "none".
    assert!(
        done.contains("the input's labels: content none (the built-in classifiers read another skeleton"),
        "{done}"
    );
    let done = ok(&run(&d, &[&t[..], &["--method", "inversion", "--out", &s("t"), "--no-preview"]].concat()));
    assert!(done.contains("restyled 80 frames with inversion at strength 0.5"), "{done}");
    let given = ["--source-content", "walk", "--source-style", "old", "--out", &s("t"), "--no-preview"];
    let done = ok(&run(&d, &[&t[..], &["--method", "inversion"], &given[..]].concat()));
    assert!(done.contains("content walk (--source-content), style old (--source-style)"), "{done}");
    let e = failed(&run(&d, &[&t[..], &["--source-style", "sleepy"]].concat()));
    assert!(e.contains("sleepy"), "{e}");

    let mut other = humanoid([Axis::Z, Axis::X, Axis::Y]);
    other.joints[2].name = "Tail".into();
    std::fs::write(d.join("other.bvh"), to_bvh_string(&wavy_motion(&other, 40, 30.0, 1).to_bvh())).unwrap();
    let e = failed(&run(&d, &["transfer", &s("other.bvh"), "--model", &model, "--style", "old"]));
    // Another rig is retargeted when it can be mapped; this one has no head to map.
    assert!(e.contains("skeleton is not the model's") && e.contains("no head joint"), "{e}");
    std::fs::remove_dir_all(&d).unwrap();
}

/// With no `--model`, the commands use the model built into the binary (Bandai-Namco labels),
/// from any folder and with no dataset.
#[test]
fn the_built_in_model_samples_from_anywhere() {
    let d = std::env::temp_dir().join(format!("stylemotion-cli-builtin-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    let labels = ok(&run(&d, &["labels"]));
    assert!(labels.contains("built-in model") && labels.contains("walk") && labels.contains("angry"), "{labels}");
    let out = d.join("out");
    let args = ["sample", "--content", "walk", "--style", "angry", "--sampler", "ddim", "--steps", "5"];
    let printed = ok(&Command::new(env!("CARGO_BIN_EXE_stylemotion"))
        .args(args)
        .args(["--out", out.to_str().unwrap()])
        .current_dir(&d)
        .output()
        .unwrap());
    assert!(printed.contains("foot skating"), "{printed}");
    assert!(printed.contains("sampled 1 clip(s) of 96 frames with DDIM-5 (guidance 1)"), "{printed}");
    let bvh = out.join("walk_angry_seed0_000.bvh");
    let motion = stylemotion_motion::read_bvh(&bvh).unwrap();
    assert_eq!(motion.frames, 96, "three windows by default");
    assert!(out.join("walk_angry_seed0_000.gif").exists());
    // Stochastic DDIM says so, and draws another clip from the same seed.
    let stochastic = ok(&Command::new(env!("CARGO_BIN_EXE_stylemotion"))
        .args(args)
        .args(["--eta", "1", "--no-preview", "--out", d.join("eta").to_str().unwrap()])
        .current_dir(&d)
        .output()
        .unwrap());
    assert!(stochastic.contains("with DDIM-5 (guidance 1, η 1)"), "{stochastic}");
    let other = std::fs::read(d.join("eta/walk_angry_seed0_000.bvh")).unwrap();
    assert_ne!(other, std::fs::read(&bvh).unwrap());
    let err = failed(&run(&d, &["sample", "--content", "walk", "--style", "sleepy"]));
    assert!(err.contains("sleepy") && err.contains("angry"), "{err}");
    let _ = std::fs::remove_dir_all(&d);
}

/// On a real Bandai-Namco walk (skipped without `STYLEMOTION_DATA`): the built-in model restyles
/// it conditioned on the content its classifiers read, keeps the input's joint and frame counts,
/// and says what it kept.
#[test]
fn a_real_walk_is_restyled_with_its_estimated_labels() {
    let Some(data) = std::env::var_os("STYLEMOTION_DATA") else {
        eprintln!("skipped: set STYLEMOTION_DATA to the motion data folder to run the real-data tests");
        return;
    };
    let input = std::path::PathBuf::from(data).join("bandai-namco/dataset-2/data/dataset-2_walk_active_001.bvh");
    let d = std::env::temp_dir().join(format!("stylemotion-cli-real-transfer-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    let out = d.join("out");
    let args = ["transfer", input.to_str().unwrap(), "--style", "elderly", "--no-preview", "--steps", "10"];
    let printed = ok(&run(&d, &[&args[..], &["--out", out.to_str().unwrap()]].concat()));
    assert!(printed.contains("content walk (estimated by the built-in classifiers)"), "{printed}");
    assert!(printed.contains("kept of the input: foot contacts agree"), "{printed}");
    assert!(printed.contains("guidance: content 1, style 2"), "{printed}");
    let (a, b) = (
        stylemotion_motion::read_bvh(&input).unwrap(),
        stylemotion_motion::read_bvh(&out.join("dataset-2_walk_active_001_to_elderly.bvh")).unwrap(),
    );
    assert_eq!((b.frames, b.skeleton.len()), (a.frames, a.skeleton.len()));
    let _ = std::fs::remove_dir_all(&d);
}
