//! The full training checkpoint, `checkpoint.smck`: everything a resumed run needs to continue
//! bit for bit, in one file written atomically.
//!
//! Layout: one JSON header line ([`Header`]: format, version, step, seed, config, the run's data
//! description, the byte length of each section and the SHA-256 checksum of the contents, as in
//! model files), then the sections back to back, each in
//! burn's burnpack format: `model`, `ema`, `opt_model`, and `disc`, `opt_disc` when the
//! discriminator is on. Parameter ids are stored with the weights, which is what keys Adam's
//! moments and the EMA to their parameters after loading.

use std::path::Path;

use crate::error::{Result, RunError};
use burn::prelude::*;
use burn::store::ModuleRecord;
use burn::tensor::Bytes;
use serde::{Deserialize, Serialize};
use stylemotion_data::RunInfo;
use stylemotion_model::step::adam;
use stylemotion_model::{io, Discriminator, Ema, Model, ModelConfig, Trainer};

use crate::atomic::write_atomic;

/// The value of the header's `format` field.
pub const FORMAT: &str = "stylemotion-checkpoint";
/// Bumped whenever the layout or the meaning of a section changes.
pub const VERSION: u32 = 2;

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Header {
    pub format: String,
    pub version: u32,
    /// The model-file format version of the code that wrote it (the weights' meaning).
    pub model_format_version: u32,
    /// Steps completed.
    pub step: u64,
    pub seed: u64,
    pub ema_updates: u64,
    pub config: ModelConfig,
    pub info: RunInfo,
    /// `(name, byte length)` of each section, in file order.
    pub sections: Vec<(String, u64)>,
    /// [`io::seal`]'s checksum of this header and the sections (empty until written).
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub checksum: String,
}

/// A checkpoint read from disk, its sections still as bytes.
pub struct Checkpoint {
    pub header: Header,
    sections: Vec<(String, Vec<u8>)>,
}

fn module_bytes<M: Module>(m: &M) -> Result<Vec<u8>> {
    Ok(m.clone()
        .into_record()
        .into_bytes()
        .map_err(|e| RunError::Checkpoint(format!("serialising weights: {e}")))?
        .to_vec())
}

/// Writes the trainer's whole state to `path` atomically.
pub fn save(path: &Path, trainer: &Trainer, seed: u64, info: &RunInfo) -> Result<()> {
    let opt = |o: &burn::optim::ModuleOptimizer| -> Result<Vec<u8>> {
        Ok(o.into_bytes().map_err(|e| RunError::Checkpoint(format!("serialising optimizer state: {e}")))?.to_vec())
    };
    let mut sections = vec![
        ("model".to_string(), module_bytes(&trainer.model)?),
        ("ema".to_string(), module_bytes(trainer.ema.module())?),
        ("opt_model".to_string(), opt(&trainer.opt_model)?),
    ];
    if let (Some(d), Some(o)) = (&trainer.disc, &trainer.opt_disc) {
        sections.push(("disc".into(), module_bytes(d)?));
        sections.push(("opt_disc".into(), opt(o)?));
    }
    let header = Header {
        format: FORMAT.into(),
        version: VERSION,
        model_format_version: io::FORMAT_VERSION,
        step: trainer.steps,
        seed,
        ema_updates: trainer.ema.updates(),
        config: trainer.config.clone(),
        info: info.clone(),
        sections: sections.iter().map(|(n, b)| (n.clone(), b.len() as u64)).collect(),
        checksum: String::new(),
    };
    let body: Vec<u8> = sections.into_iter().flat_map(|(_, b)| b).collect();
    let mut bytes = io::seal(&serde_json::to_vec(&header).expect("a header serialises"), &body);
    bytes.push(b'\n');
    bytes.extend_from_slice(&body);
    write_atomic(path, &bytes)
}

/// Reads and checks a checkpoint: its format, both versions, and that its sections add up.
pub fn read(path: &Path) -> Result<Checkpoint> {
    let bytes = std::fs::read(path).map_err(RunError::io(format!("reading {}", path.display())))?;
    let bad = |m: String| RunError::Checkpoint(format!("checkpoint {}: {m}", path.display()));
    let split = bytes.iter().position(|&b| b == b'\n').ok_or_else(|| bad("no header line".into()))?;
    let value: serde_json::Value =
        serde_json::from_slice(&bytes[..split]).map_err(|_| bad("the header is not JSON".into()))?;
    let format = value.get("format").and_then(|f| f.as_str()).unwrap_or("");
    if format != FORMAT {
        return Err(bad(format!("format is `{format}`, expected `{FORMAT}`")));
    }
    for (field, ours) in [("version", VERSION), ("model_format_version", io::FORMAT_VERSION)] {
        let theirs = value.get(field).and_then(|v| v.as_u64());
        if theirs != Some(ours as u64) {
            let theirs = theirs.map_or("missing".into(), |v| v.to_string());
            return Err(bad(format!("{field} is {theirs}, this build reads {ours}")));
        }
    }
    io::verify_checksum(&bytes[..split], &bytes[split + 1..]).map_err(|e| bad(e.to_string()))?;
    // A checkpoint's config may hold fields an older build wrote (`findlay_net`).
    let mut value = value;
    if let Some(config) = value.get_mut("config") {
        stylemotion_model::config::upgrade(config);
    }
    let header: Header = serde_json::from_value(value).map_err(|e| bad(format!("bad header: {e}")))?;
    let mut at = split + 1;
    let mut sections = Vec::new();
    for (name, len) in &header.sections {
        let end = at + *len as usize;
        if end > bytes.len() {
            return Err(bad(format!("section `{name}` is cut short (file has {} bytes)", bytes.len())));
        }
        sections.push((name.clone(), bytes[at..end].to_vec()));
        at = end;
    }
    if at != bytes.len() {
        return Err(bad(format!("{} bytes after the last section", bytes.len() - at)));
    }
    Ok(Checkpoint { header, sections })
}

impl Checkpoint {
    /// The raw bytes of section `name`.
    pub fn section(&self, name: &str) -> Result<&[u8]> {
        self.sections
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, b)| b.as_slice())
            .ok_or_else(|| RunError::Checkpoint(format!("checkpoint has no `{name}` section")))
    }

    fn load<M: Module>(&self, name: &str, module: M) -> Result<M> {
        let record = ModuleRecord::from_bytes(Bytes::from_bytes_vec(self.section(name)?.to_vec()))
            .map_err(|e| RunError::Checkpoint(format!("checkpoint section `{name}`: {e}")))?;
        module.try_load_record(record).map_err(|e| RunError::Checkpoint(format!("checkpoint section `{name}`: {e}")))
    }

    /// Builds a trainer on `device` holding exactly the saved state. Refuses a checkpoint
    /// whose config differs from `expected`, naming every differing field.
    pub fn restore(&self, expected: &ModelConfig, device: &Device) -> Result<Trainer> {
        let diff = expected.diff(&self.header.config);
        if !diff.is_empty() {
            return Err(RunError::Mismatch(format!(
                "the checkpoint's config differs (expected != checkpoint):\n  {}",
                diff.join("\n  ")
            )));
        }
        let config = &self.header.config;
        let mut trainer = Trainer::new(config, device, self.header.seed);
        trainer.model = self.load("model", trainer.model)?;
        let ema = self.load("ema", Model::new(config, device))?;
        trainer.ema = Ema::from_parts(ema, config.training.train.ema_decay, self.header.ema_updates);
        let opt = |name: &str| -> Result<burn::optim::ModuleOptimizer> {
            adam(config)
                .from_bytes(Bytes::from_bytes_vec(self.section(name)?.to_vec()))
                .map_err(|e| RunError::Checkpoint(format!("checkpoint section `{name}`: {e}")))
        };
        trainer.opt_model = opt("opt_model")?;
        if config.training.terms.disc {
            trainer.disc = Some(self.load("disc", Discriminator::new(config, device))?);
            trainer.opt_disc = Some(opt("opt_disc")?);
        }
        trainer.steps = self.header.step;
        Ok(trainer)
    }
}
