//! Model files: a one-line JSON header, then the weights in burn's burnpack format.
//!
//! The header carries a format name and version, the kind of module, the full [`ModelConfig`]
//! and a free `extra` object where the trainer puts what belongs with the weights (label
//! vocabulary, normalisation statistics, step count). Loading refuses a file whose format,
//! version, kind or config differs from what the caller expects, and says what differs.

use std::path::Path;

use burn::prelude::*;
use burn::store::ModuleRecord;
use burn::tensor::Bytes;
use serde::{Deserialize, Serialize};

use crate::config::ModelConfig;
use crate::error::ModelError;
use crate::unet::Model;

/// The value of the header's `format` field.
pub const FORMAT: &str = "stylemotion-model";
/// Bumped whenever the file layout or the meaning of the weights changes.
pub const FORMAT_VERSION: u32 = 1;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Header {
    pub format: String,
    pub version: u32,
    /// What the weights are: `model`, `ema`, `discriminator`, …
    pub kind: String,
    pub config: ModelConfig,
    #[serde(default)]
    pub extra: serde_json::Value,
}

impl Header {
    pub fn new(kind: &str, config: &ModelConfig, extra: serde_json::Value) -> Self {
        Self { format: FORMAT.into(), version: FORMAT_VERSION, kind: kind.into(), config: config.clone(), extra }
    }
}

fn file_err(path: &Path, message: impl Into<String>) -> ModelError {
    ModelError::File { path: path.display().to_string(), message: message.into() }
}

/// Writes `header` and `module`'s weights to `path`.
pub fn save_module<M: Module>(path: &Path, module: &M, header: &Header) -> Result<(), ModelError> {
    let mut bytes = serde_json::to_vec(header).expect("a header always serialises");
    bytes.push(b'\n');
    let weights = module.clone().into_record().into_bytes().map_err(|e| file_err(path, e.to_string()))?;
    bytes.extend_from_slice(&weights);
    std::fs::write(path, bytes).map_err(|source| ModelError::Io { path: path.display().to_string(), source })
}

/// Reads only the header of a model file (e.g. to build the module from its own config).
pub fn read_header(path: &Path) -> Result<Header, ModelError> {
    Ok(read_parts(path)?.0)
}

fn read_parts(path: &Path) -> Result<(Header, Vec<u8>), ModelError> {
    let bytes = std::fs::read(path).map_err(|source| ModelError::Io { path: path.display().to_string(), source })?;
    split_parts(path, &bytes)
}

/// Header and weights of a model file's bytes; `path` names the file in errors.
fn split_parts(path: &Path, bytes: &[u8]) -> Result<(Header, Vec<u8>), ModelError> {
    let split = bytes
        .iter()
        .position(|&b| b == b'\n')
        .ok_or_else(|| file_err(path, "not a stylemotion model file (no header line)"))?;
    let value: serde_json::Value = serde_json::from_slice(&bytes[..split])
        .map_err(|_| file_err(path, "not a stylemotion model file (header is not JSON)"))?;
    let format = value.get("format").and_then(|f| f.as_str()).unwrap_or("");
    if format != FORMAT {
        return Err(file_err(path, format!("format is `{format}`, expected `{FORMAT}`")));
    }
    let version = value.get("version").and_then(|v| v.as_u64());
    if version != Some(FORMAT_VERSION as u64) {
        return Err(file_err(
            path,
            format!(
                "format version {}, this build reads version {FORMAT_VERSION}",
                version.map_or("missing".to_string(), |v| v.to_string())
            ),
        ));
    }
    let header: Header = serde_json::from_value(value).map_err(|e| file_err(path, format!("bad header: {e}")))?;
    Ok((header, bytes[split + 1..].to_vec()))
}

/// Loads weights into `module` after checking that the file holds `kind` weights made with
/// exactly `expected` config; returns the loaded module and the header.
pub fn load_module<M: Module>(
    path: &Path,
    module: M,
    kind: &str,
    expected: &ModelConfig,
) -> Result<(M, Header), ModelError> {
    let (header, weights) = read_parts(path)?;
    load_parts(path, module, kind, expected, header, weights)
}

fn load_parts<M: Module>(
    path: &Path,
    module: M,
    kind: &str,
    expected: &ModelConfig,
    header: Header,
    weights: Vec<u8>,
) -> Result<(M, Header), ModelError> {
    if header.kind != kind {
        return Err(file_err(path, format!("holds `{}` weights, expected `{kind}`", header.kind)));
    }
    let diff = expected.diff(&header.config);
    if !diff.is_empty() {
        return Err(file_err(path, format!("config differs (expected != file):\n  {}", diff.join("\n  "))));
    }
    let record = ModuleRecord::from_bytes(Bytes::from_bytes_vec(weights)).map_err(|e| file_err(path, e.to_string()))?;
    let module = module.try_load_record(record).map_err(|e| file_err(path, e.to_string()))?;
    Ok((module, header))
}

/// Saves a denoiser (kind `model`, or `ema` for the averaged weights).
pub fn save_model(
    path: &Path,
    model: &Model,
    kind: &str,
    config: &ModelConfig,
    extra: serde_json::Value,
) -> Result<(), ModelError> {
    save_module(path, model, &Header::new(kind, config, extra))
}

/// Builds a denoiser from the file's own config on `device` and loads its weights.
pub fn load_model(path: &Path, kind: &str, device: &Device) -> Result<(Model, Header), ModelError> {
    let header = read_header(path)?;
    header.config.validate()?;
    load_module(path, Model::new(&header.config, device), kind, &header.config)
}

/// [`load_model`] from a model file's bytes (e.g. one built into the binary); `name` stands for
/// the file in errors.
pub fn load_model_bytes(name: &Path, bytes: &[u8], kind: &str, device: &Device) -> Result<(Model, Header), ModelError> {
    let (header, weights) = split_parts(name, bytes)?;
    header.config.validate()?;
    let config = header.config.clone();
    load_parts(name, Model::new(&config, device), kind, &config, header, weights)
}
