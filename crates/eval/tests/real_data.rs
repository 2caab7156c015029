//! On the real Bandai-Namco data under `$STYLEMOTION_DATA` (skipped, with a message, when unset):
//! the classifiers trained for one epoch already recognise the real test windows far above
//! chance, their features are finite, and the real train-vs-test FID floor is finite and far
//! below the FID of noise windows; the foot and motion-kept yardsticks read as real capture should.

use std::path::PathBuf;

use stylemotion_data::{default_cache_dir, load_or_prepare, PrepareSettings};
use stylemotion_eval::fid::fid;
use stylemotion_eval::{train_classifiers, ClassifierTraining};

fn data_dir(sub: &str) -> Option<PathBuf> {
    match std::env::var_os("STYLEMOTION_DATA") {
        Some(d) => Some(PathBuf::from(d).join(sub)),
        None => {
            eprintln!("skipped: set STYLEMOTION_DATA to the motion data folder to run the real-data tests");
            None
        }
    }
}

#[test]
fn one_epoch_classifiers_recognise_real_test_windows() {
    let Some(dir) = data_dir("bandai-namco") else { return };
    let (ds, _) = load_or_prepare(&dir, &PrepareSettings::default(), &default_cache_dir()).unwrap();
    let settings = ClassifierTraining { epochs: 1, ..ClassifierTraining::default() };
    let classifiers = train_classifiers(&ds, &settings, &mut |line| eprintln!("{line}")).unwrap();
    let m = &classifiers.meta;
    eprintln!("test accuracy: content {:.3}, style {:.3}", m.content.test_accuracy, m.style.test_accuracy);
    // Chance is 1/18 and 1/19; a working classifier is far above it after one epoch.
    assert!(m.content.test_accuracy > 0.5, "{}", m.content.test_accuracy);
    assert!(m.style.test_accuracy > 0.5, "{}", m.style.test_accuracy);

    let rows = |ws: &[stylemotion_data::Window]| ws.iter().map(|w| ds.window_frames(*w)).collect::<Vec<_>>();
    let (train, test) = (ds.train_windows(), ds.test_windows());
    // 2000 training windows spread over all clips (the windows are stored clip by clip).
    let spread: Vec<_> = train.iter().copied().step_by((train.len() / 2000).max(1)).collect();
    let train_out = classifiers.classify(&rows(&spread));
    let test_out = classifiers.classify(&rows(&test));
    assert!(test_out.content_features.iter().all(|v| v.is_finite()));
    let floor = fid(&train_out.content_features, &test_out.content_features, test_out.d);
    // Windows that hold one constant raw value throughout are nothing like motion.
    let width = ds.frame_layout.width();
    let still: Vec<Vec<f32>> = (0..200).map(|i| vec![(i % 7) as f32 * 0.01; 32 * width]).collect();
    let still_out = classifiers.classify(&still.iter().map(|v| v.as_slice()).collect::<Vec<_>>());
    let far = fid(&still_out.content_features, &test_out.content_features, test_out.d);
    eprintln!("FID floor {floor:.3}, still windows {far:.3}");
    assert!(floor.is_finite() && floor < far, "{floor} vs {far}");
}

/// The yardsticks calibrated on real capture: planted feet barely slide (docs/evaluation.md,
/// "Real-data reference"), and another real clip of the same content keeps far less of a clip
/// than the clip itself does.
#[test]
fn real_feet_barely_slide_and_another_clip_is_the_far_end_of_the_kept_scale() {
    use stylemotion_eval::reference::{real_reference, ReferenceSettings};
    let Some(dir) = data_dir("bandai-namco") else { return };
    let (ds, _) = load_or_prepare(&dir, &PrepareSettings::default(), &default_cache_dir()).unwrap();
    let reference = real_reference(&ds, &ReferenceSettings { n: 300, repeats: 1, seed: 0 }).unwrap();
    let all = reference.groups.iter().find(|g| g.group == "all").expect("an `all` row beside the subsets");
    assert!(reference.groups.iter().any(|g| g.group == "dataset-2"), "{:?}", reference.groups);
    for split in [&all.train, &all.test] {
        let feet = &split.as_ref().unwrap().feet;
        eprintln!("{feet:?}");
        // Measured: 1.2–1.3 cm per contact (a walk's stance lasts ~0.8 s), 11–13 % over 2.5 cm.
        assert!(feet.sliding_cm_per_contact.mean < 2.0, "{feet:?}");
        assert!(feet.sliding_contacts.mean < 0.2, "{feet:?}");
        assert!(feet.penetration_cm.mean < 0.5 && feet.float_cm.mean < 1.0, "{feet:?}");
    }
    let other = all.test_vs_test.as_ref().unwrap();
    eprintln!("{other:?}");
    assert!(other.contact_agreement.mean < 0.85 && other.joint_distance_cm.mean > 5.0, "{other:?}");
    assert!(other.gait_correlation.mean.abs() < 0.3, "{other:?}");
}
