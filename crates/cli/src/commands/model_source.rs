//! Which model a command uses: `--model RUN`, or the default model built into the binary
//! (trained on Bandai-Namco; docs/model-card.md), so that an installed `stylemotion` makes
//! motion from any folder with no dataset and no training; likewise the evaluation classifiers.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use burn::prelude::Device;
use stylemotion_data::{default_cache_dir, load_or_prepare, PreparedDataset};
use stylemotion_eval::{Classifiers, EvalError};
use stylemotion_generate::{load, load_bytes, Loaded};
use stylemotion_model::backend;

/// `--model` and `--device`, as every command that runs a model takes them.
#[derive(clap::Args, Clone, Debug)]
pub struct ModelArgs {
    /// A run folder (or its model.smm); default: the model built into stylemotion.
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Backend: flex (CPU), or wgpu / cuda when built with them.
    #[arg(long, value_enum, default_value_t = crate::choices::Device::Flex)]
    pub device: crate::choices::Device,
    /// A low-noise expert (a run trained with `train.max_timestep`) that takes the sampler's last
    /// timesteps from the model.
    #[arg(long)]
    pub expert: Option<PathBuf>,
    /// The highest timestep the expert takes (default: the highest it was trained on).
    #[arg(long, requires = "expert")]
    pub expert_below: Option<usize>,
}

impl ModelArgs {
    /// The model on its device, with its expert if one is given.
    pub fn load(&self) -> Result<Loaded> {
        let loaded = load_model(self.model.as_deref(), &backend::device(self.device.name())?)?;
        match &self.expert {
            Some(path) => Ok(loaded.with_expert(path, self.expert_below)?),
            None => Ok(loaded),
        }
    }
}

/// `--data`, `--classifiers` and `--cache`: the real data a model is scored against and the
/// frozen classifiers that score it.
#[derive(clap::Args, Clone, Debug)]
pub struct ScoringArgs {
    /// The dataset folder the model and the classifiers were trained on.
    #[arg(long)]
    pub data: PathBuf,
    /// Folder written by `stylemotion train-classifiers`; default: the classifiers built into
    /// stylemotion (trained on the Bandai-Namco training split).
    #[arg(long)]
    pub classifiers: Option<PathBuf>,
    /// Folder for prepared-dataset caches (default: $STYLEMOTION_CACHE or ~/.cache/stylemotion).
    #[arg(long)]
    pub cache: Option<PathBuf>,
}

impl ScoringArgs {
    /// The classifiers (on the CPU) and the dataset, prepared as the classifiers were trained.
    pub fn load(&self) -> Result<(Classifiers, PreparedDataset)> {
        let classifiers = load_classifiers(self.classifiers.as_deref(), &Device::flex())?;
        let cache = self.cache.clone().unwrap_or_else(default_cache_dir);
        let (ds, _) = load_or_prepare(&self.data, &classifiers.meta.prepare, &cache)
            .map_err(anyhow::Error::msg)
            .with_context(|| format!("preparing {}", self.data.display()))?;
        Ok((classifiers, ds))
    }
}

/// What messages call the built-in model.
pub const BUILTIN_NAME: &str = "built-in model (models/default/model.smm)";

/// The default model's file, compiled in.
static BUILTIN_MODEL: &[u8] = include_bytes!(concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/default/model.smm"));

/// Loads `--model` when given, else the built-in model.
pub fn load_model(model: Option<&Path>, device: &Device) -> Result<Loaded> {
    match model {
        Some(run) => Ok(load(run, device)?),
        None => Ok(load_bytes(Path::new(BUILTIN_NAME), BUILTIN_MODEL, device)?),
    }
}

/// What messages call the built-in classifiers.
pub const BUILTIN_CLASSIFIERS: &str = "built-in classifiers (models/default/classifiers)";

macro_rules! classifier_file {
    ($name:literal) => {
        include_bytes!(concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/default/classifiers/", $name))
    };
}

/// Loads `--classifiers` when given, else the content and style classifiers shipped with the
/// default model (trained on the Bandai-Namco training split only).
pub fn load_classifiers(dir: Option<&Path>, device: &Device) -> Result<Classifiers> {
    match dir {
        Some(dir) => Classifiers::load(dir, device).map_err(|e| match e {
            // A folder without the files: say how to make them.
            EvalError::Io { .. } => anyhow::anyhow!("{e} (train classifiers with `stylemotion train-classifiers`)"),
            e => e.into(),
        }),
        None => Ok(Classifiers::load_from_bytes(
            classifier_file!("classifiers.json"),
            classifier_file!("content.bpk"),
            classifier_file!("style.bpk"),
            BUILTIN_CLASSIFIERS,
            device,
        )?),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_built_in_model_and_classifiers_load_and_share_one_vocabulary() {
        let device = Device::flex();
        let model = load_model(None, &device).unwrap();
        let classifiers = load_classifiers(None, &device).unwrap();
        assert_eq!(model.info.contents, classifiers.meta.contents);
        assert_eq!(model.info.styles, classifiers.meta.styles);
        assert!(model.step > 0, "the built-in model is trained");
    }
}
