//! `stylemotion train-classifiers` and `stylemotion eval` end to end on synthetic clips with a
//! tiny model trained for a few steps: the files they write, what the reports hold, loading the
//! classifiers from bytes, and the error cases.

use std::path::PathBuf;

use stylemotion_eval::Classifiers;
use stylemotion_motion::synthetic::write_labelled_folder;

mod common;
use common::{failed, ok, run};

fn folder() -> PathBuf {
    let d = std::env::temp_dir().join(format!("stylemotion-cli-eval-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    let pairs = [("walk", "proud"), ("walk", "old"), ("run", "old"), ("run", "proud")];
    let labels: Vec<(&str, &str)> = pairs.iter().cycle().take(20).copied().collect();
    write_labelled_folder(&d.join("data"), &labels, 64).unwrap();
    d
}

/// `eval --dynamics-table`'s rows: 12 of each generated and floor set per repeat with the
/// synthetic skeleton's 17 joints, and the generated rows of each repeat against the test rows
/// give the report's dynamics FID (to the table's five decimals).
fn dynamics_table_gives_the_reports_dynamics_fid(path: &std::path::Path, report: &serde_json::Value) {
    use stylemotion_eval::fid::{frechet_distance, Gaussian};
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header[..4], ["set", "repeat", "content", "style"]);
    assert_eq!(header.len(), 4 + 3 * 17, "{header:?}");
    assert!(header[4].ends_with("_speed") && header[6].ends_with("_jerk"), "{header:?}");
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    let features = |set: &str, repeat: &str| -> Vec<f32> {
        rows.iter()
            .filter(|r| r[0] == set && r[1] == repeat)
            .flat_map(|r| r[4..].iter().map(|v| v.parse::<f32>().unwrap()))
            .collect()
    };
    let test = Gaussian::of(&features("test", "0"), 51);
    for set in ["floor", "generated", "post-processed"] {
        assert_eq!(rows.iter().filter(|r| r[0] == set).count(), 24, "{set}: two repeats of 12");
    }
    let reported = report["generated"]["fid_dynamics"]["values"].as_array().unwrap();
    for (r, value) in reported.iter().enumerate() {
        let fid = frechet_distance(&Gaussian::of(&features("generated", &r.to_string()), 51), &test);
        let want = value.as_f64().unwrap();
        assert!((fid - want).abs() < 1e-3 * want.max(1.0), "repeat {r}: {fid} from the table, {want} reported");
    }
}

#[test]
fn classifiers_and_eval_end_to_end() {
    let d = folder();
    let s = |p: &str| d.join(p).to_str().unwrap().to_string();
    let (data, model, cls) = (s("data"), s("run"), s("cls"));
    ok(&run(&d, &["train", "--data", &data, "--out", &model, "--preset", "tiny", "--batch", "4", "--steps", "2"]));

    let trained = ok(&run(&d, &["train-classifiers", "--data", &data, "--out", &cls, "--epochs", "2", "--batch", "8"]));
    assert!(trained.contains("content classifier: test accuracy"), "{trained}");
    let meta: serde_json::Value =
        serde_json::from_slice(&std::fs::read(d.join("cls/classifiers.json")).unwrap()).unwrap();
    assert_eq!(meta["contents"], serde_json::json!(["run", "walk"]));
    let content = &meta["content"];
    let tested = content["test_windows"].as_u64().unwrap();
    assert!(tested > 0);
    let confusion: u64 = content["confusion"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|r| r.as_array().unwrap())
        .map(|v| v.as_u64().unwrap())
        .sum();
    assert_eq!(confusion, tested, "the confusion matrix counts every test window");
    assert_eq!(content["epoch_losses"].as_array().unwrap().len(), 2);

    // The same files from memory give the same classifiers.
    let read = |f: &str| std::fs::read(d.join("cls").join(f)).unwrap();
    let device = burn::prelude::Device::flex();
    let from_bytes = Classifiers::load_from_bytes(
        &read("classifiers.json"),
        &read("content.bpk"),
        &read("style.bpk"),
        "test",
        &device,
    )
    .unwrap();
    let from_dir = Classifiers::load(&d.join("cls"), &device).unwrap();
    let window = vec![0.1f32; 32 * from_dir.meta.frame_layout.width()];
    let (a, b) = (from_bytes.classify(&[&window]), from_dir.classify(&[&window]));
    assert_eq!(a.content_features, b.content_features);
    assert_eq!(a.content_features.len(), 128);

    let eval = |out: &str, extra: &[&str]| {
        let o = s(out);
        let base = ["eval", "--model", &model, "--data", &data, "--classifiers", &cls, "-n", "12", "--repeats", "2"];
        run(&d, &[&base[..], &["--steps", "3", "--transfer", "4", "--out", &o], extra].concat())
    };
    let done = ok(&eval("e1", &[]));
    assert!(done.contains("FID test") && done.contains("report.json"), "{done}");
    for f in ["report.json", "report.md", "per_style_accuracy.png"] {
        assert!(d.join("e1").join(f).exists(), "{f} missing");
    }
    let report: serde_json::Value = serde_json::from_slice(&std::fs::read(d.join("e1/report.json")).unwrap()).unwrap();
    let keys: Vec<&str> = report.as_object().unwrap().keys().map(|k| k.as_str()).collect();
    for k in ["generated", "real", "transfer", "per_style_accuracy", "settings", "timings"] {
        assert!(keys.contains(&k), "{k} missing from {keys:?}");
    }
    let gen = &report["generated"];
    for m in ["fid_test", "fid_train", "content_accuracy", "style_accuracy", "diversity", "multimodality"] {
        let values = gen[m]["values"].as_array().unwrap();
        assert_eq!(values.len(), 2, "{m}: one value per repeat");
        assert!(values.iter().all(|v| v.as_f64().unwrap().is_finite()), "{m}: {values:?}");
    }
    // Post-processed figures exist for generated clips only, one value per repeat.
    for m in ["foot_skating", "jitter"] {
        assert_eq!(gen["post_processed"][m]["values"].as_array().unwrap().len(), 2, "{m}");
    }
    assert!(report["real"].get("post_processed").is_none());
    // The post-processing scored is named; its outcomes' shares add up to one.
    // (The default since the stage-9 model: the foot clean-up without the Gaussian filter, whose
    // pins keep the foot's own movements faster than σ 1 frame since stage 15's, and whose blends
    // hold a swinging foot back half as far since stage 25's, and which leaves short contacts whose
    // foot holds within 1.5 cm unpinned since then, within 1 cm since stage 37's.)
    assert_eq!(
        report["settings"]["post_processing"],
        "no smoothing, then foot clean-up (pins keep the feet's movements faster than σ 1 frames; swinging feet held back towards their pins by 0.5; contacts shorter than 24 frames whose foot stays within 0.01 m left unpinned)",
        "{report}"
    );
    let kept = &gen["post_processed"]["kept"];
    let shares: f64 = ["full", "feet_only", "partial", "raw"].iter().map(|k| kept[k].as_f64().unwrap()).sum();
    assert!((shares - 1.0).abs() < 1e-9, "{kept}");
    // The dynamics FID taken apart for the generated set and for the label-matched floor's
    // training windows: a row per joint of the synthetic skeleton (17), terms adding up.
    for gap in [&gen["dynamics_gap"], &gen["post_processed"]["dynamics_gap"], &report["real"]["dynamics_gap"]] {
        let joints = gap["joints"].as_array().unwrap();
        assert_eq!(joints.len(), 17, "{gap}");
        let (fid, mean, cov) = (
            gap["fid"].as_f64().unwrap(),
            gap["mean_term"].as_f64().unwrap(),
            gap["covariance_term"].as_f64().unwrap(),
        );
        assert!(mean >= 0.0 && (fid - mean - cov).abs() < 1e-6 * fid.max(1.0), "{gap}");
        assert!(joints.iter().all(|j| j["jerk_ratio"].as_f64().unwrap() > 0.0), "{gap}");
    }
    // Only the generated set is post-processed.
    assert!(report["real"].get("post_processed").and_then(|p| p.get("dynamics_gap")).is_none(), "{report}");
    // The label-matched FID floor is a real-set figure, one value per repeat.
    assert_eq!(report["real"]["fid_floor_label_matched"]["values"].as_array().unwrap().len(), 2);
    assert!(gen.get("fid_floor_label_matched").is_none());
    let acc = gen["style_accuracy"]["mean"].as_f64().unwrap();
    assert!((0.0..=1.0).contains(&acc));
    assert!(report["real"]["fid_test"]["mean"].as_f64().unwrap() >= 0.0);
    let md = std::fs::read_to_string(d.join("e1/report.md")).unwrap();
    assert!(md.contains("| FID vs test") && md.contains("## Style transfer"), "{md}");
    assert!(md.contains("jitter after post-processing"), "{md}");
    assert!(md.contains("(the matched floor): ") && md.contains("| floor's shift |"), "{md}");
    // Foot sliding for real, generated and post-processed clips, and what transfer keeps beside
    // its "another clip of the same content" reference, one value per repeat.
    let transfer = &report["transfer"];
    for feet in [
        &gen["feet"],
        &report["real"]["feet"],
        &gen["post_processed"]["feet"],
        &transfer["feet"],
        &transfer["post_processed_feet"],
    ] {
        for m in ["sliding_cm_per_contact", "sliding_contacts", "penetration_cm", "float_cm"] {
            let values = feet[m]["values"].as_array().unwrap_or_else(|| panic!("{m} missing from {feet}"));
            assert_eq!(values.len(), 2, "{m}");
            assert!(values.iter().all(|v| v.as_f64().unwrap() >= 0.0), "{m}: {values:?}");
        }
    }
    for kept in ["kept", "same_content_reference"] {
        let a = report["transfer"][kept]["contact_agreement"]["mean"].as_f64().unwrap();
        assert!((0.0..=1.0).contains(&a), "{kept}: {a}");
    }
    assert!(md.contains("| motion kept |") && md.contains("foot sliding per contact"), "{md}");
    // The restyled clips' feet after the clean-up `transfer` writes them with: the IK pins
    // every predicted contact, so they slide no more than the raw output.
    let sliding = |f: &serde_json::Value| f["sliding_cm_per_contact"]["mean"].as_f64().unwrap();
    assert!(sliding(&transfer["post_processed_feet"]) <= sliding(&transfer["feet"]) + 1e-9, "{transfer}");
    assert!(md.contains("foot sliding per contact after post-processing (cm) ↓ |"), "{md}");

    // Same seed, same report figures; strength 0 returns the inputs, so the restyled clips are
    // classified exactly as the inputs are. (e2 also writes the dynamics table, which changes
    // nothing else.)
    let done = ok(&eval("e2", &["--dynamics-table"]));
    assert!(done.contains("dynamics.csv"), "{done}");
    let again: serde_json::Value = serde_json::from_slice(&std::fs::read(d.join("e2/report.json")).unwrap()).unwrap();
    assert_eq!(again["generated"], report["generated"]);
    assert!(!d.join("e1/dynamics.csv").exists(), "the table is written only when asked for");
    dynamics_table_gives_the_reports_dynamics_fid(&d.join("e2/dynamics.csv"), &report);
    // Each content of a generated set says what it costs; the real set's do not.
    let costs = |gap: &serde_json::Value| -> Vec<Option<f64>> {
        gap["by_content"].as_array().unwrap().iter().map(|c| c["fid_with_floor_windows"].as_f64()).collect()
    };
    assert!(costs(&gen["post_processed"]["dynamics_gap"]).iter().all(|c| c.is_some_and(f64::is_finite)), "{gen}");
    assert!(costs(&report["real"]["dynamics_gap"]).iter().all(Option::is_none), "{report}");
    assert!(md.contains("| FID with the floor's windows in its place |"), "{md}");
    // (e3 also samples with stochastic DDIM: the report says so, where e1's says nothing.)
    ok(&eval("e3", &["--strength", "0", "--eta", "1"]));
    let zero: serde_json::Value = serde_json::from_slice(&std::fs::read(d.join("e3/report.json")).unwrap()).unwrap();
    assert_eq!(zero["settings"]["ddim_eta"].as_f64(), Some(1.0), "{}", zero["settings"]);
    assert!(report["settings"].get("ddim_eta").is_none(), "{}", report["settings"]);
    let md3 = std::fs::read_to_string(d.join("e3/report.md")).unwrap();
    assert!(md3.contains("steps at η 1,") && !md.contains(" at η "), "{md3}");
    let t = &zero["transfer"];
    assert_eq!(t["content_accuracy"], t["input_content_accuracy"]);
    assert_eq!(t["root_distance_m"]["mean"].as_f64().unwrap(), 0.0);
    // ... and keep all of their inputs: the near end of the motion-kept scale.
    assert_eq!(t["kept"]["contact_agreement"]["mean"].as_f64().unwrap(), 1.0);
    assert_eq!(t["kept"]["joint_distance_cm"]["mean"].as_f64().unwrap(), 0.0);

    // The dynamics diagnostic smooths every clip before its dynamics features only: the same
    // samples (the content FID and the jitter unchanged), other dynamics figures, and the
    // report names it.
    ok(&eval("e4s", &["--dynamics-sigma", "1"]));
    let smoothed: serde_json::Value =
        serde_json::from_slice(&std::fs::read(d.join("e4s/report.json")).unwrap()).unwrap();
    assert_eq!(smoothed["settings"]["dynamics_sigma"].as_f64(), Some(1.0), "{}", smoothed["settings"]);
    assert!(report["settings"].get("dynamics_sigma").is_none(), "{}", report["settings"]);
    let (g4, g1) = (&smoothed["generated"], &report["generated"]);
    assert_eq!(g4["fid_test"], g1["fid_test"]);
    assert_eq!(g4["jitter"], g1["jitter"]);
    assert_ne!(g4["fid_dynamics"], g1["fid_dynamics"]);
    assert_ne!(smoothed["real"]["fid_dynamics_label_matched"], report["real"]["fid_dynamics_label_matched"]);
    let md4 = std::fs::read_to_string(d.join("e4s/report.md")).unwrap();
    assert!(md4.contains("smoothed by a Gaussian of σ 1 frames before its dynamics features"), "{md4}");

    // Rotations-only classifiers score the restyled clips a second time; classifiers that see the
    // root are refused in their place.
    let rot = s("cls-rot");
    ok(&run(
        &d,
        &["train-classifiers", "--data", &data, "--out", &rot, "--epochs", "1", "--batch", "8", "--rotations-only"],
    ));
    ok(&eval("e5", &["--rotations-classifiers", &rot]));
    let both: serde_json::Value = serde_json::from_slice(&std::fs::read(d.join("e5/report.json")).unwrap()).unwrap();
    let r = &both["transfer"]["rotations_only"];
    assert_eq!(r["style_accuracy"]["values"].as_array().map(Vec::len), Some(2), "{r}");
    assert!(r["input_content_accuracy"]["mean"].as_f64().is_some_and(|v| (0.0..=1.0).contains(&v)), "{r}");
    let e = failed(&eval("e6", &["--rotations-classifiers", &cls]));
    assert!(e.contains("train them with --rotations-only"), "{e}");

    // The transfer curve: every setting on the same pairs, so strength 0 is the inputs exactly.
    let curve_dir = s("curve");
    let grid = [
        "eval-transfer",
        "--model",
        &model,
        "--data",
        &data,
        "--classifiers",
        &cls,
        "--pairs",
        "6",
        "--steps",
        "3",
        "--strengths",
        "0,0.6",
        "--guidance",
        "1",
        "--style-guidance",
        "1,2",
        "--content",
        "none",
        "--min-target-clips",
        "0",
        "--out",
        &curve_dir,
    ];
    ok(&run(&d, &grid));
    let curve: serde_json::Value =
        serde_json::from_slice(&std::fs::read(d.join("curve/transfer_curve.json")).unwrap()).unwrap();
    let points = curve["points"].as_array().unwrap();
    assert_eq!(points.len(), 2 * 2 * 2, "methods × style weights × strengths");
    for p in points.iter().filter(|p| p["strength"].as_f64() == Some(0.0)) {
        assert_eq!(p["content_accuracy"], curve["input_content_accuracy"], "{p}");
        assert_eq!(p["contact_agreement"].as_f64(), Some(1.0), "{p}");
    }
    assert!(d.join("curve/transfer_curve.png").exists() && d.join("curve/transfer_curve.md").exists());
    let e = failed(&run(&d, &[&grid[..11], &["--strengths", "1.5"]].concat()));
    assert!(e.contains("between 0 and 1"), "{e}");

    // A folder with fewer labels than the model and the classifiers: the shared ones are scored,
    // the others named.
    let walks: Vec<(&str, &str)> = [("walk", "proud"), ("walk", "old")].iter().cycle().take(10).copied().collect();
    write_labelled_folder(&d.join("walks"), &walks, 64).unwrap();
    let fewer = ok(&run(
        &d,
        &["eval", "--model", &model, "--data", &s("walks"), "--classifiers", &cls, "-n", "8", "--repeats", "1"],
    ));
    assert!(fewer.contains("left out: content run"), "{fewer}");
    let report: serde_json::Value =
        serde_json::from_slice(&std::fs::read(d.join("run/eval/report.json")).unwrap()).unwrap();
    assert_eq!(report["labels_left_out"], serde_json::json!(["content run"]));
    assert!(report["generated"]["content_accuracy"]["mean"].as_f64().unwrap().is_finite());

    let e = failed(&run(&d, &["eval", "--model", &model, "--data", &data, "--classifiers", &s("nowhere")]));
    assert!(e.contains("nowhere/classifiers.json"), "{e}");
    let e = failed(&run(&d, &["eval", "--model", &s("nowhere"), "--data", &data, "--classifiers", &cls]));
    assert!(e.contains("nowhere") && e.contains("does not exist"), "{e}");
    std::fs::write(d.join("cls/classifiers.json"), "{not json").unwrap();
    let e = failed(&run(&d, &["eval", "--model", &model, "--data", &data, "--classifiers", &cls]));
    assert!(e.contains("classifiers.json is not JSON"), "{e}");
    let e = failed(&eval("e4", &["--sampler", "euler"]));
    assert!(e.contains("invalid value 'euler' for '--sampler <SAMPLER>'") && e.contains("ddpm, ddim"), "{e}");
    std::fs::remove_dir_all(&d).unwrap();
}
