//! The frozen classifiers on disk: `classifiers.json` (labels, the dataset statistics and
//! prepare settings they expect, sizes, test accuracy, confusion matrices, training settings)
//! next to `content.bpk` and `style.bpk` (burnpack weights). [`Classifiers::load_from_bytes`]
//! reads the same three files from memory, for a build that embeds them.

use std::path::Path;

use crate::error::{EvalError, Result};
use burn::prelude::*;
use burn::store::ModuleRecord;
use burn::tensor::Bytes;
use serde::{Deserialize, Serialize};
use stylemotion_data::representation::FrameLayout;
use stylemotion_data::stats::NormStats;
use stylemotion_data::PrepareSettings;

use crate::classifier::{Classifier, ClassifierConfig};
use crate::input::{channels, push_window};

pub const FORMAT: &str = "stylemotion-classifiers";
/// Bumped whenever the network, its input or the file layout change.
pub const FORMAT_VERSION: u32 = 1;
pub const META_FILE: &str = "classifiers.json";
pub const CONTENT_FILE: &str = "content.bpk";
pub const STYLE_FILE: &str = "style.bpk";

/// How the classifiers were trained.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ClassifierTraining {
    pub epochs: usize,
    pub batch: usize,
    pub lr: f64,
    pub seed: u64,
    /// Classifiers that see the rotations only (root channels held at their mean), to separate
    /// what the root path carries of a clip's recognised style and content.
    #[serde(default)]
    pub rotations_only: bool,
}

impl Default for ClassifierTraining {
    fn default() -> Self {
        Self { epochs: 4, batch: 64, lr: 1e-3, seed: 0, rotations_only: false }
    }
}

/// One classifier's sizes and how well it does on the real test windows.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ClassifierReport {
    pub config: ClassifierConfig,
    pub labels: Vec<String>,
    pub train_accuracy: f64,
    pub test_accuracy: f64,
    pub test_windows: usize,
    /// `confusion[true][predicted]` over the test windows.
    pub confusion: Vec<Vec<usize>>,
    pub per_class_test_accuracy: Vec<Option<f64>>,
    /// Mean cross-entropy of each epoch.
    pub epoch_losses: Vec<f64>,
    pub train_seconds: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Meta {
    pub format: String,
    pub version: u32,
    /// The dataset folder the classifiers were trained on.
    pub source: String,
    pub contents: Vec<String>,
    pub styles: Vec<String>,
    /// The statistics inputs are normalised with (the training windows').
    pub stats: NormStats,
    pub frame_layout: FrameLayout,
    pub prepare: PrepareSettings,
    pub training: ClassifierTraining,
    pub train_windows: usize,
    pub content: ClassifierReport,
    pub style: ClassifierReport,
}

/// What the classifiers make of a set of windows.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Outputs {
    pub n: usize,
    /// The feature length of each classifier.
    pub d: usize,
    /// Penultimate features of the content classifier, `n × d` (FID, diversity, multimodality).
    pub content_features: Vec<f32>,
    pub style_features: Vec<f32>,
    pub content: Vec<usize>,
    pub style: Vec<usize>,
}

/// Both frozen classifiers on the inference device.
pub struct Classifiers {
    /// Where they were loaded from (a folder, or the name given to `load_from_bytes`).
    pub origin: String,
    pub meta: Meta,
    pub content: Classifier,
    pub style: Classifier,
    pub device: Device,
}

fn classifiers_error(origin: &str, message: String) -> EvalError {
    EvalError::Classifiers { origin: origin.to_string(), message }
}

fn weights(bytes: &[u8], config: &ClassifierConfig, device: &Device, name: &str) -> Result<Classifier> {
    let record = ModuleRecord::from_bytes(Bytes::from_bytes_vec(bytes.to_vec()))
        .map_err(|e| classifiers_error(name, format!("not burnpack weights ({e})")))?;
    Classifier::new(config, device)
        .try_load_record(record)
        .map_err(|e| classifiers_error(name, format!("the weights do not fit the classifier in {META_FILE} ({e})")))
}

pub fn to_bytes(net: &Classifier) -> Result<Vec<u8>> {
    stylemotion_model::io::with_path_ids(net.clone())
        .into_record()
        .into_bytes()
        .map(|b| b.to_vec())
        .map_err(|e| classifiers_error("the classifier", format!("serialising its weights: {e}")))
}

impl Classifiers {
    /// Reads `classifiers.json`, `content.bpk` and `style.bpk` from memory; `origin` names
    /// where they came from in error messages.
    pub fn load_from_bytes(meta: &[u8], content: &[u8], style: &[u8], origin: &str, device: &Device) -> Result<Self> {
        let value: serde_json::Value = serde_json::from_slice(meta).map_err(|e| {
            classifiers_error(origin, format!("{META_FILE} is not JSON (is this a classifiers folder?): {e}"))
        })?;
        let format = value.get("format").and_then(|f| f.as_str()).unwrap_or("");
        if format != FORMAT {
            return Err(classifiers_error(origin, format!("{META_FILE}: format is `{format}`, expected `{FORMAT}`")));
        }
        let version = value.get("version").and_then(|v| v.as_u64());
        if version != Some(FORMAT_VERSION as u64) {
            return Err(classifiers_error(
                origin,
                format!("{META_FILE}: format version {version:?}, this build reads {FORMAT_VERSION}; retrain them"),
            ));
        }
        let meta: Meta = serde_json::from_value(value)
            .map_err(|e| classifiers_error(origin, format!("{META_FILE}: bad fields: {e}")))?;
        let content = weights(content, &meta.content.config, device, &format!("{origin}/{CONTENT_FILE}"))?;
        let style = weights(style, &meta.style.config, device, &format!("{origin}/{STYLE_FILE}"))?;
        Ok(Self { origin: origin.to_string(), meta, content, style, device: device.clone() })
    }

    /// Loads a folder written by [`Classifiers::save`].
    pub fn load(dir: &Path, device: &Device) -> Result<Self> {
        let read = |name: &str| {
            let p = dir.join(name);
            std::fs::read(&p).map_err(EvalError::io("reading", &p))
        };
        let (meta, content, style) = (read(META_FILE)?, read(CONTENT_FILE)?, read(STYLE_FILE)?);
        Self::load_from_bytes(&meta, &content, &style, &dir.display().to_string(), device)
    }

    pub fn save(&self, dir: &Path) -> Result<()> {
        std::fs::create_dir_all(dir).map_err(EvalError::io("creating", dir))?;
        let write = |name: &str, bytes: &[u8]| {
            let p = dir.join(name);
            std::fs::write(&p, bytes).map_err(EvalError::io("writing", &p))
        };
        write(CONTENT_FILE, &to_bytes(&self.content)?)?;
        write(STYLE_FILE, &to_bytes(&self.style)?)?;
        write(META_FILE, &serde_json::to_vec_pretty(&self.meta)?)
    }

    /// Input channels the classifiers expect.
    pub fn channels(&self) -> usize {
        channels(&self.meta.frame_layout)
    }

    /// Runs both classifiers on windows given as raw rows (`frames × width` each, all of one length).
    pub fn classify(&self, windows: &[&[f32]]) -> Outputs {
        let layout = self.meta.frame_layout;
        let mut out = Outputs { n: windows.len(), d: self.meta.content.config.features, ..Outputs::default() };
        for chunk in windows.chunks(512) {
            let mut x = Vec::new();
            for rows in chunk {
                push_window(rows, &layout, &self.meta.stats, self.meta.training.rotations_only, &mut x);
            }
            let (b, c) = (chunk.len(), self.channels());
            let t = x.len() / (b * c);
            let x = Tensor::<3>::from_data(TensorData::new(x, [b, c, t]), &self.device);
            for (net, feats, preds) in [
                (&self.content, &mut out.content_features, &mut out.content),
                (&self.style, &mut out.style_features, &mut out.style),
            ] {
                let f = net.features(x.clone());
                let logits: Vec<f32> =
                    net.logits(f.clone()).into_data().convert::<f32>().try_to_vec::<f32>().expect("f32");
                let k = logits.len() / b;
                preds.extend(logits.chunks_exact(k).map(argmax));
                feats.extend(f.into_data().convert::<f32>().try_to_vec::<f32>().expect("f32"));
            }
        }
        out
    }
}

fn argmax(v: &[f32]) -> usize {
    v.iter().enumerate().fold((0, f32::NEG_INFINITY), |(bi, bv), (i, &x)| if x > bv { (i, x) } else { (bi, bv) }).0
}
