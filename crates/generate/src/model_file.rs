//! Loading what `stylemotion train` writes for sampling: the run folder's `model.smm` (EMA
//! weights, config, and in the header's `extra.info` the label vocabulary, normalisation
//! statistics and reference skeleton; see `stylemotion_data::RunInfo`).

use std::path::{Path, PathBuf};

use crate::error::{GenerateError, Result};
use crate::expert::{Expert, Staged};
use burn::prelude::*;
use stylemotion_data::rig::Rig;
use stylemotion_data::RunInfo;
use stylemotion_model::RunPaths;
use stylemotion_model::{io, Diffusion, Model, ModelConfig};

/// A trained model ready to sample from.
pub struct Loaded {
    pub path: PathBuf,
    pub model: Model,
    pub config: ModelConfig,
    pub diffusion: Diffusion,
    pub info: RunInfo,
    pub rig: Rig,
    /// Training steps behind the weights (from the header; 0 when absent).
    pub step: u64,
    pub device: Device,
    /// The low-noise expert that takes the last timesteps, if one was given ([`Loaded::with_expert`]).
    pub expert: Option<Expert>,
}

impl Loaded {
    /// The same model with the expert at `path` taking timesteps `0..=below` (default: those
    /// it was trained on).
    pub fn with_expert(self, path: &Path, below: Option<usize>) -> Result<Self> {
        let expert = Expert::load_for(&self, path, below)?;
        Ok(Self { expert: Some(expert), ..self })
    }

    /// What the samplers call: the model, and the expert at its timesteps.
    pub fn denoiser(&self) -> Staged<'_> {
        Staged { main: &self.model, main_diffusion: &self.diffusion, expert: self.expert.as_ref() }
    }
}

/// The model file of `run`: the folder's `model.smm`, or `run` itself when it is a file.
pub fn model_path(run: &Path) -> Result<PathBuf> {
    if run.is_dir() {
        let p = RunPaths::new(run).model;
        if !p.exists() {
            return Err(file_error(
                run,
                "has no model.smm (a run folder holds one once its training has written a checkpoint)",
            ));
        }
        return Ok(p);
    }
    if !run.exists() {
        return Err(file_error(run, "does not exist (give a run folder or its model.smm)"));
    }
    Ok(run.to_path_buf())
}

pub(crate) fn file_error(path: &Path, message: impl Into<String>) -> GenerateError {
    GenerateError::ModelFile { path: path.to_path_buf(), message: message.into() }
}

/// Loads the EMA weights and everything needed to decode from a run folder or model file.
pub fn load(run: &Path, device: &Device) -> Result<Loaded> {
    let path = model_path(run)?;
    let (model, header) =
        io::load_model(&path, "ema", device).map_err(|error| GenerateError::Load { path: path.clone(), error })?;
    finish(path, model, header, device)
}

/// [`load`] from the bytes of a model file, e.g. one built into the binary; `name` stands for
/// the file in messages.
pub fn load_bytes(name: &Path, bytes: &[u8], device: &Device) -> Result<Loaded> {
    let (model, header) = io::load_model_bytes(name, bytes, "ema", device)
        .map_err(|error| GenerateError::Load { path: name.to_path_buf(), error })?;
    finish(name.to_path_buf(), model, header, device)
}

/// Checks the header's vocabulary, statistics and skeleton against the config.
fn finish(path: PathBuf, model: Model, header: io::Header, device: &Device) -> Result<Loaded> {
    let info: RunInfo = header
        .extra
        .get("info")
        .cloned()
        .ok_or_else(|| file_error(&path, "the header has no `info` (labels, statistics, skeleton)"))
        .and_then(|v| {
            serde_json::from_value(v).map_err(|e| file_error(&path, format!("bad `info` in the header: {e}")))
        })?;
    let config = header.config;
    let sizes = (config.network.n_contents, config.network.n_styles);
    if sizes != (info.contents.len(), info.styles.len()) {
        return Err(file_error(
            &path,
            format!(
                "the config has {} contents and {} styles but the vocabulary {} and {}",
                sizes.0,
                sizes.1,
                info.contents.len(),
                info.styles.len()
            ),
        ));
    }
    let rig = Rig::from_bvh_text(&info.rig_bvh, info.units_per_metre)
        .map_err(|e| file_error(&path, format!("the stored skeleton does not load: {e}")))?;
    if rig.rotation_channels() != config.network.n_rot || info.stats.mean.len() != config.network.n_rot + 8 {
        return Err(file_error(
            &path,
            format!("the skeleton or statistics do not match the config's {} rotation channels", config.network.n_rot),
        ));
    }
    let step = header.extra.get("step").and_then(|s| s.as_u64()).unwrap_or(0);
    let diffusion = Diffusion::new(&config.network.diffusion);
    Ok(Loaded { path, model, config, diffusion, info, rig, step, device: device.clone(), expert: None })
}
