//! Fixtures: a toy ε-model with a closed form, and an untrained tiny model saved as a model file
//! with the labels, statistics and skeleton of a synthetic dataset.

#![allow(dead_code)]

use std::path::{Path, PathBuf};

use burn::prelude::*;
use stylemotion_data::RunInfo;
use stylemotion_data::{load_or_prepare, PrepareSettings};
use stylemotion_generate::{load, Conditions, Denoiser, Loaded};
use stylemotion_model::{io, Heads, Model, ModelConfig, ModelOutput};
use stylemotion_motion::synthetic::write_labelled_folder;

pub fn floats(t: Tensor<3>) -> Vec<f32> {
    t.into_data().try_to_vec::<f32>().unwrap()
}

/// ε(x, t, c) = k_t · x + 0.1 · (content + 1): smooth in x and t, and condition dependent.
pub struct Toy;

pub fn toy_k(t: usize) -> f64 {
    0.3 + 0.2 * (t as f64 * 0.01).sin()
}

impl Denoiser for Toy {
    fn predict_with(&self, x: Tensor<3>, t: usize, cond: &Conditions, _heads: Heads) -> ModelOutput {
        let [b, c, f] = x.dims();
        let shift: Vec<f32> =
            cond.content.iter().flat_map(|&k| std::iter::repeat_n(0.1 * (k as f32 + 1.0), c * f)).collect();
        let shift = Tensor::<3>::from_data(TensorData::new(shift, [b, c, f]), &x.device());
        ModelOutput { pred: x * toy_k(t) as f32 + shift, root: None, contacts: None }
    }
    fn none_content(&self) -> usize {
        2
    }
}

pub fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("stylemotion-generate-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Four synthetic clips, two contents × two styles, in a labels.csv folder.
pub fn dataset(root: &Path) -> PathBuf {
    let d = root.join("data");
    write_labelled_folder(&d, &[("walk", "proud"), ("walk", "old"), ("run", "old"), ("run", "proud")], 80).unwrap();
    d
}

/// An untrained tiny model (seeded init) saved as `root/model.smm` with the dataset's info, loaded back.
pub fn tiny_loaded(root: &Path) -> Loaded {
    tiny_loaded_with(root, |_| {})
}

/// [`tiny_loaded`] with its config changed by `edit` first.
pub fn tiny_loaded_with(root: &Path, edit: impl FnOnce(&mut ModelConfig)) -> Loaded {
    let data = dataset(root);
    let (ds, _) = load_or_prepare(&data, &PrepareSettings::default(), &root.join("cache")).unwrap();
    let info = RunInfo::of(&ds);
    let mut config = ModelConfig::tiny(ds.frame_layout.rotations, ds.contents.len(), ds.styles.len());
    // The presets' zero-initialised output predicts the data mean for any input and label; the
    // older random output layer makes an untrained model whose predictions depend on both.
    config.network.net.linear_output = false;
    edit(&mut config);
    let device = Device::flex();
    let model = stylemotion_model::seeded_module(&device, 3, || Model::new(&config, &device));
    let path = root.join("model.smm");
    io::save_model(&path, &model, "ema", &config, serde_json::json!({ "step": 0, "info": info })).unwrap();
    load(root, &device).unwrap()
}
