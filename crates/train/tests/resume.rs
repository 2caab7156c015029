//! Resuming is exact: a run stopped at a checkpoint and resumed logs bit for bit the losses of
//! an uninterrupted run with the same seed; mismatched resumes are refused with the reason.

mod common;

use burn::module::{ModuleVisitor, Param};
use burn::prelude::*;
use common::{dataset, losses, options, temp_dir};
use stylemotion_model::RunPaths;
use stylemotion_model::{io, ModelConfig};
use stylemotion_train::{checkpoint, train, RunError};

/// Every float parameter of a model file, in module order.
fn weights(path: &std::path::Path) -> Vec<Vec<f32>> {
    struct Collect(Vec<Vec<f32>>);
    impl ModuleVisitor for Collect {
        fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
            self.0.push(param.val().into_data().try_to_vec::<f32>().unwrap());
        }
    }
    let (model, _) = io::load_model(path, "ema", &Device::flex()).unwrap();
    let mut c = Collect(Vec::new());
    model.visit(&mut c);
    c.0
}

#[test]
fn stopped_and_resumed_run_matches_an_uninterrupted_one() {
    let root = temp_dir("resume");
    dataset(&root);
    let full = train(&options(&root, "full", 8, 3)).unwrap();
    assert_eq!((full.started_at, full.finished_at), (0, 8));

    // Stopped after 5 steps (its last checkpoint is the end of that process), then resumed.
    let first = train(&options(&root, "split", 5, 3)).unwrap();
    assert_eq!(first.finished_at, 5);
    let resumed = train(&options(&root, "split", 8, 3).with_resume()).unwrap();
    assert_eq!((resumed.started_at, resumed.finished_at), (5, 8));

    let (a, b) = (losses(&root.join("full")), losses(&root.join("split")));
    assert_eq!(a.len(), 8);
    assert_eq!(a, b, "resumed losses differ from the uninterrupted run's");
    // The terms are live: every full-model term is non-zero and the steps differ. The two foot
    // terms are 0 in a batch whose synthetic windows have no foot contact, so they need only be
    // live in some step.
    let names = stylemotion_train::metrics::terms(&Default::default()).map(|(name, _)| name);
    let feet: Vec<usize> = ["foot_velocity", "planted_feet"]
        .iter()
        .map(|foot| names.iter().position(|name| name == foot).expect("a logged term"))
        .collect();
    assert!(
        a.iter().all(|(_, t)| t.iter().enumerate().all(|(i, v)| (*v != 0.0 || feet.contains(&i)) && v.is_finite())),
        "{a:?}"
    );
    assert!(feet.iter().all(|&k| a.iter().any(|(_, t)| t[k] > 0.0)), "{a:?}");
    assert_ne!(a[0].1, a[1].1);

    // Both runs end in the same state.
    let (ca, cb) = (
        checkpoint::read(&RunPaths::new(&root.join("full")).checkpoint).unwrap(),
        checkpoint::read(&RunPaths::new(&root.join("split")).checkpoint).unwrap(),
    );
    assert_eq!(ca.header.step, 8);
    // Parameter ids are random per process, but model files take theirs from the parameters'
    // paths: the same weights make the same file, byte for byte.
    let weights = |run: &str| weights(&RunPaths::new(&root.join(run)).model);
    assert_eq!(weights("full"), weights("split"));
    let bytes = |run: &str| std::fs::read(RunPaths::new(&root.join(run)).model).unwrap();
    assert!(bytes("full") == bytes("split"), "the model files differ");
    // The checksum covers the weights' bytes, ids included.
    let strip = |h: &checkpoint::Header| checkpoint::Header { sections: vec![], checksum: String::new(), ..h.clone() };
    assert_eq!(strip(&ca.header), strip(&cb.header));
    std::fs::remove_dir_all(&root).unwrap();
}

#[test]
fn run_folder_holds_a_loadable_model_file_and_the_plot() {
    let root = temp_dir("folder");
    dataset(&root);
    let run = root.join("run");
    train(&options(&root, "run", 2, 1)).unwrap();
    let paths = RunPaths::new(&run);
    for p in [&paths.checkpoint, &paths.model, &paths.metrics, &paths.plot, &paths.config] {
        assert!(p.is_file(), "{} missing", p.display());
    }
    assert!(std::fs::read(&paths.plot).unwrap().starts_with(b"\x89PNG"));
    let leftovers: Vec<_> = std::fs::read_dir(&run)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".tmp"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");

    // The sampler's file: EMA weights, its config, and the data description to decode with.
    let (_, header) = io::load_model(&paths.model, "ema", &burn::prelude::Device::flex()).unwrap();
    let info = &header.extra["info"];
    assert_eq!(info["contents"], serde_json::json!(["run", "walk"]));
    assert_eq!(info["styles"], serde_json::json!(["old", "proud"]));
    assert!(info["rig_bvh"].as_str().unwrap().starts_with("HIERARCHY"));
    assert!(info["stats"]["mean"].as_array().unwrap().len() > 100);
    assert_eq!(header.extra["step"], 2);
    // config.toml is the run's config and can be passed back with --config.
    let text = std::fs::read_to_string(&paths.config).unwrap();
    assert_eq!(ModelConfig::from_toml(&text).unwrap(), header.config);
    std::fs::remove_dir_all(&root).unwrap();
}

#[test]
fn mismatched_resumes_are_refused_with_the_reason() {
    let root = temp_dir("refuse");
    dataset(&root);
    train(&options(&root, "run", 2, 2)).unwrap();

    let e = train(&options(&root, "run", 4, 2)).unwrap_err();
    assert!(matches!(&e, RunError::AlreadyHoldsRun(dir) if *dir == root.join("run")), "{e:#}");
    assert!(!format!("{e:#}").contains("--"), "library errors do not name flags: {e:#}");

    let mut other = options(&root, "run", 4, 2).with_resume();
    other.batch = Some(2);
    let e = format!("{:#}", train(&other).unwrap_err());
    assert!(e.contains("config differs") && e.contains("train.batch_size: 2 != 4"), "{e}");

    let mut other = options(&root, "run", 4, 2).with_resume();
    other.seed = Some(12);
    let e = train(&other).unwrap_err();
    assert!(matches!(e, RunError::SeedDiffers { run: 11, asked: 12, .. }), "{e:#}");
    assert!(format!("{e:#}").contains("seed 11, not 12"), "{e:#}");

    let e = format!("{:#}", train(&options(&root, "fresh", 4, 2).with_resume()).unwrap_err());
    assert!(e.contains("no checkpoint to resume"), "{e}");

    // A checkpoint from another format version is refused, saying which.
    let ck = RunPaths::new(&root.join("run")).checkpoint;
    let bytes = std::fs::read(&ck).unwrap();
    let text = String::from_utf8_lossy(&bytes[..200]).replace("\"version\":2", "\"version\":7");
    let mut patched = text.into_bytes();
    patched.extend_from_slice(&bytes[200..]);
    std::fs::write(&ck, patched).unwrap();
    let e = format!("{:#}", train(&options(&root, "run", 4, 2).with_resume()).unwrap_err());
    assert!(e.contains("version is 7, this build reads 2"), "{e}");
    std::fs::remove_dir_all(&root).unwrap();
}

/// `--init-from`: a new run (other seed, discriminator off) starts from another run's averaged
/// weights instead of its own random init.
#[test]
fn a_warm_started_run_begins_at_the_other_runs_weights() {
    let root = temp_dir("warm-start");
    dataset(&root);
    train(&options(&root, "first", 3, 3)).unwrap();
    let first = RunPaths::new(&root.join("first")).model;
    let second = |name: &str, init: bool| {
        let mut o = options(&root, name, 1, 1);
        o.seed = Some(99);
        o.ablate = vec![stylemotion_train::Ablation::Disc];
        o.init_from = init.then(|| first.clone());
        train(&o).unwrap();
        weights(&RunPaths::new(&root.join(name)).model)
    };
    let max_diff = |a: &[Vec<f32>], b: &[Vec<f32>]| {
        a.iter().flatten().zip(b.iter().flatten()).map(|(x, y)| (x - y).abs()).fold(0.0f32, f32::max)
    };
    let reference = weights(&first);
    // One Adam step (lr 2e-4) from the loaded weights stays next to them; a fresh init does not.
    assert!(max_diff(&second("warm", true), &reference) < 2e-3);
    assert!(max_diff(&second("cold", false), &reference) > 0.05);
}

/// `--init-from` onto a dataset with one more content: the shared labels keep their embedding
/// rows (matched by name, whatever their index), the new one starts from the "none" row, and the
/// rest of the network is carried over.
#[test]
fn a_warm_start_grows_the_label_tables_by_name() {
    let root = temp_dir("grow");
    dataset(&root);
    train(&options(&root, "first", 2, 2)).unwrap();
    let grown = root.join("grown-data");
    let labels =
        [("walk", "proud"), ("walk", "old"), ("run", "old"), ("jump", "proud"), ("run", "proud"), ("jump", "old")];
    stylemotion_motion::synthetic::write_labelled_folder(&grown, &labels, 80).unwrap();
    let mut o = options(&root, "second", 1, 1);
    o.data = grown;
    o.init_from = Some(RunPaths::new(&root.join("first")).model);
    o.ablate = vec![stylemotion_train::Ablation::Disc];
    train(&o).unwrap();

    let contents = |run: &str| -> Vec<String> {
        let h = io::read_header(&RunPaths::new(&root.join(run)).model).unwrap();
        h.extra["info"]["contents"].as_array().unwrap().iter().map(|v| v.as_str().unwrap().to_string()).collect()
    };
    let (old, new) = (contents("first"), contents("second"));
    assert_eq!((old.len(), new.len()), (2, 3), "{old:?} {new:?}");
    let (a, b) =
        (weights(&RunPaths::new(&root.join("first")).model), weights(&RunPaths::new(&root.join("second")).model));
    // Conditioning comes first: time_in (weight, bias), time_out (weight, bias), then the content table.
    let dim = a[4].len() / (old.len() + 1);
    let row = |w: &[f32], i: usize| w[i * dim..(i + 1) * dim].to_vec();
    let close = |x: &[f32], y: &[f32]| x.iter().zip(y).all(|(p, q)| (p - q).abs() < 2e-3);
    for (i, label) in new.iter().enumerate() {
        let from = old.iter().position(|l| l == label).unwrap_or(old.len());
        assert!(close(&row(&b[4], i), &row(&a[4], from)), "{label}: not carried from row {from}");
    }
    assert!(close(&row(&b[4], new.len()), &row(&a[4], old.len())), "the none row");
    assert_eq!(a.len(), b.len());
    assert!(a.iter().zip(&b).skip(6).all(|(x, y)| close(x, y)), "the rest of the network is carried over");
    std::fs::remove_dir_all(&root).unwrap();
}

#[test]
fn a_decaying_learning_rate_is_logged_recorded_and_kept_on_resume() {
    use stylemotion_train::RunOptions;
    let root = temp_dir("lr-decay");
    dataset(&root);
    train(&RunOptions { lr_decay: Some(4), ..options(&root, "full", 6, 3) }).unwrap();
    // The same schedule from the first run's config.toml, stopped after step 3 and resumed
    // without a flag that shapes the config: the checkpoint's config carries the decay.
    let config = root.join("full").join("config.toml");
    train(&RunOptions { config_file: Some(config), preset: None, ..options(&root, "split", 3, 3) }).unwrap();
    train(&RunOptions { preset: None, batch: None, ..options(&root, "split", 6, 3) }.with_resume()).unwrap();
    let lrs = |run: &str| -> Vec<f64> {
        let log = stylemotion_train::metrics::read(&root.join(run).join("metrics.jsonl")).unwrap();
        log.iter().map(|r| r.lr.unwrap()).collect()
    };
    let lr = ModelConfig::preset("tiny", 1, 1, 1).unwrap().training.train.lr;
    // Constant up to step 2, then falling by a quarter per step, never to zero.
    let expected: Vec<f64> = [1.0, 1.0, 1.0, 0.75, 0.5, 0.25].iter().map(|s| s * lr).collect();
    for run in ["full", "split"] {
        let logged = lrs(run);
        assert!(
            logged.len() == 6 && logged.iter().zip(&expected).all(|(a, b)| (a - b).abs() < 1e-12 * lr),
            "{logged:?}"
        );
    }
    assert_eq!(losses(&root.join("full")), losses(&root.join("split")));
    let config = checkpoint::read(&RunPaths::new(&root.join("split")).checkpoint).unwrap().header.config;
    assert_eq!(config.training.train.lr_decay, Some(stylemotion_model::LrDecay { from: 2, to: 6 }));
    // A decay longer than the run is refused before anything is trained.
    let e = train(&RunOptions { lr_decay: Some(7), ..options(&root, "long", 6, 3) }).unwrap_err();
    assert!(e.to_string().contains("--lr-decay 7 must be between 1 and the run's --steps (6)"), "{e}");
    assert!(!root.join("long").join("checkpoint.smck").exists());
    std::fs::remove_dir_all(&root).unwrap();
}

#[test]
fn a_balanced_run_is_recorded_and_resumes_exactly() {
    use stylemotion_train::RunOptions;
    let root = temp_dir("balance");
    dataset(&root);
    let balanced = |run: &str, steps: u64| RunOptions {
        style_balance: Some(1.0),
        content_balance: Some(0.5),
        ..options(&root, run, steps, 2)
    };
    train(&balanced("full", 4)).unwrap();
    train(&balanced("split", 2)).unwrap();
    train(&balanced("split", 4).with_resume()).unwrap();
    assert_eq!(losses(&root.join("full")), losses(&root.join("split")), "a balanced run resumes bit for bit");
    let config = checkpoint::read(&RunPaths::new(&root.join("split")).checkpoint).unwrap().header.config;
    assert_eq!(config.training.train.style_balance, 1.0);
    assert_eq!(config.training.train.content_balance, 0.5);
    // The balanced draws are not the epoch permutation's: the same seed without balance trains
    // on other batches. (This folder's labels are evenly spread, so what each balance does to the
    // shares is the unit tests' part, in draws.rs.)
    train(&options(&root, "plain", 4, 2)).unwrap();
    assert_ne!(losses(&root.join("full")), losses(&root.join("plain")));
    std::fs::remove_dir_all(&root).unwrap();
}
