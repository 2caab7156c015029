//! Model files: a one-line JSON header, then the weights in burn's burnpack format.
//!
//! The header carries a format name and version, the kind of module, the full [`ModelConfig`],
//! a free `extra` object where the trainer puts what belongs with the weights (label
//! vocabulary, normalisation statistics, step count), and the SHA-256 checksum of the file's
//! contents. Loading refuses a file whose checksum, format, version, kind or network differs from
//! what the caller expects, and says what differs.
//!
//! Version 1 files (before the checksum and the prediction target) still load: their config is
//! upgraded by [`crate::config::upgrade`] (they are ε-models with the noise skip).

use std::path::Path;

use burn::module::{ModuleMapper, Param, ParamId};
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
pub const FORMAT_VERSION: u32 = 2;
/// The oldest version this build still reads.
pub const OLDEST_VERSION: u32 = 1;

const CHECKSUM_KEY: &[u8] = b",\"checksum\":\"";

fn sha256_hex(header: &[u8], body: &[u8]) -> String {
    use sha2::{Digest, Sha256};
    let mut hasher = Sha256::new();
    hasher.update(header);
    hasher.update(b"\n");
    hasher.update(body);
    hasher.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

/// The header line for `header_json` (a JSON object without a `checksum` field) followed by
/// `body`: the same object with `"checksum"` appended as its last field, the SHA-256 (hex) of the
/// original bytes, a newline and the body. Hashing the bytes as written (not a re-serialised
/// value) keeps the digest exact whatever JSON's float parsing does.
pub fn seal(header_json: &[u8], body: &[u8]) -> Vec<u8> {
    assert!(header_json.len() > 2 && header_json.ends_with(b"}"), "a header is a non-empty JSON object");
    let mut line = header_json[..header_json.len() - 1].to_vec();
    line.extend_from_slice(CHECKSUM_KEY);
    line.extend_from_slice(sha256_hex(header_json, body).as_bytes());
    line.extend_from_slice(b"\"}");
    line
}

/// Why a sealed file's checksum does not hold.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum ChecksumError {
    #[error("the header has no checksum")]
    Missing,
    #[error("the header's checksum is not its last field")]
    NotLast,
    #[error(
        "damaged: the contents' checksum is {actual}, the header says {stored} (the file was changed or cut after it \
         was written)"
    )]
    Mismatch { actual: String, stored: String },
}

/// Checks a sealed header line (see [`seal`]) against the body that follows it.
pub fn verify_checksum(line: &[u8], body: &[u8]) -> Result<(), ChecksumError> {
    let at = line.windows(CHECKSUM_KEY.len()).rposition(|w| w == CHECKSUM_KEY).ok_or(ChecksumError::Missing)?;
    let stored = &line[at + CHECKSUM_KEY.len()..];
    let stored = stored.strip_suffix(b"\"}").ok_or(ChecksumError::NotLast)?;
    let mut original = line[..at].to_vec();
    original.push(b'}');
    let actual = sha256_hex(&original, body);
    if stored != actual.as_bytes() {
        return Err(ChecksumError::Mismatch { actual, stored: String::from_utf8_lossy(stored).into_owned() });
    }
    Ok(())
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Header {
    pub format: String,
    pub version: u32,
    /// What the weights are: `model`, `ema`, `discriminator`, …
    pub kind: String,
    pub config: ModelConfig,
    #[serde(default)]
    pub extra: serde_json::Value,
    /// See [`seal`]; `None` only in version 1 files.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub checksum: Option<String>,
}

impl Header {
    pub fn new(kind: &str, config: &ModelConfig, extra: serde_json::Value) -> Self {
        Self {
            format: FORMAT.into(),
            version: FORMAT_VERSION,
            kind: kind.into(),
            config: config.clone(),
            extra,
            checksum: None,
        }
    }
}

fn file_err(path: &Path, message: impl Into<String>) -> ModelError {
    ModelError::File { path: path.display().to_string(), message: message.into() }
}

/// `module` with every parameter's id derived from its path in the module (`encoder.0.conv.weight`)
/// instead of the random id burn draws for it in each process, so that a file's bytes depend only
/// on what it holds: two runs that end with the same weights write the same model file. The ids
/// stay unique (distinct paths) and unlike any random id in practice (a 64-bit hash).
pub fn with_path_ids<M: Module>(module: M) -> M {
    struct PathIds {
        path: Vec<String>,
    }
    impl PathIds {
        fn id(&self) -> ParamId {
            // FNV-1a over the dotted path: stable across builds and platforms.
            let hash = self
                .path
                .join(".")
                .bytes()
                .fold(0xcbf2_9ce4_8422_2325u64, |h, b| (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3));
            ParamId::from(hash)
        }
    }
    impl ModuleMapper for PathIds {
        fn enter_module(&mut self, name: &str, _container: &str) {
            self.path.push(name.to_string());
        }
        fn exit_module(&mut self, _name: &str, _container: &str) {
            self.path.pop();
        }
        fn map_float<const D: usize>(&mut self, mut param: Param<Tensor<D>>) -> Param<Tensor<D>> {
            param.id = self.id();
            param
        }
        fn map_int<const D: usize>(&mut self, mut param: Param<Tensor<D, Int>>) -> Param<Tensor<D, Int>> {
            param.id = self.id();
            param
        }
        fn map_bool<const D: usize>(&mut self, mut param: Param<Tensor<D, Bool>>) -> Param<Tensor<D, Bool>> {
            param.id = self.id();
            param
        }
    }
    module.map(&mut PathIds { path: Vec::new() })
}

/// Writes `header` and `module`'s weights to `path`, with ids from the parameters' paths
/// ([`with_path_ids`]).
pub fn save_module<M: Module>(path: &Path, module: &M, header: &Header) -> Result<(), ModelError> {
    let weights =
        with_path_ids(module.clone()).into_record().into_bytes().map_err(|e| file_err(path, e.to_string()))?;
    let header = Header { checksum: None, ..header.clone() };
    let mut bytes = seal(&serde_json::to_vec(&header).expect("a header always serialises"), &weights);
    bytes.push(b'\n');
    bytes.extend_from_slice(&weights);
    std::fs::write(path, bytes).map_err(|error| ModelError::Io { path: path.display().to_string(), error })
}

/// Reads only the header of a model file (e.g. to build the module from its own config).
pub fn read_header(path: &Path) -> Result<Header, ModelError> {
    Ok(read_parts(path)?.0)
}

fn read_parts(path: &Path) -> Result<(Header, Vec<u8>), ModelError> {
    let bytes = std::fs::read(path).map_err(|error| ModelError::Io { path: path.display().to_string(), error })?;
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
    let readable = OLDEST_VERSION as u64..=FORMAT_VERSION as u64;
    if !version.is_some_and(|v| readable.contains(&v)) {
        return Err(file_err(
            path,
            format!(
                "format version {}, this build reads versions {OLDEST_VERSION} to {FORMAT_VERSION}",
                version.map_or("missing".to_string(), |v| v.to_string())
            ),
        ));
    }
    let weights = &bytes[split + 1..];
    if version != Some(1) {
        verify_checksum(&bytes[..split], weights).map_err(|m| file_err(path, m.to_string()))?;
    }
    // Any version's config may hold fields an older build wrote (`findlay_net` in version 2).
    let mut value = value;
    if let Some(config) = value.get_mut("config") {
        crate::config::upgrade(config);
    }
    let header: Header = serde_json::from_value(value).map_err(|e| file_err(path, format!("bad header: {e}")))?;
    Ok((header, weights.to_vec()))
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
    // The weights need the network half; how they were trained may differ.
    let diff = expected.network.diff(&header.config.network);
    if !diff.is_empty() {
        return Err(file_err(path, format!("network differs (expected != file):\n  {}", diff.join("\n  "))));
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
