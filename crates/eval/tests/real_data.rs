//! On the real Bandai-Namco data under `$STYLEMOTION_DATA` (skipped, with a message, when unset):
//! the classifiers trained for one epoch already recognise the real test windows far above
//! chance, their features are finite, and the real train-vs-test FID floor is finite and far
//! below the FID of noise windows.

use std::path::PathBuf;

use stylemotion_data::{default_cache_dir, load_or_prepare, PrepareSettings};
use stylemotion_eval::fid::fid;
use stylemotion_eval::{train_classifiers, TrainSettings};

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
    let settings = TrainSettings { epochs: 1, ..TrainSettings::default() };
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
