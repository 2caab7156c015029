//! The files of a run folder: what `stylemotion train` writes there and a sampler reads.

use std::path::{Path, PathBuf};

/// The files of a run folder.
#[derive(Clone, Debug)]
pub struct RunPaths {
    pub dir: PathBuf,
    /// The full training state (written by `stylemotion-train`'s checkpoint module).
    pub checkpoint: PathBuf,
    /// The EMA weights with everything needed to decode: what a sampler loads.
    pub model: PathBuf,
    pub metrics: PathBuf,
    pub plot: PathBuf,
    /// The model config as TOML, for reading and for `--config`.
    pub config: PathBuf,
}

impl RunPaths {
    pub fn new(dir: &Path) -> Self {
        Self {
            dir: dir.to_path_buf(),
            checkpoint: dir.join("checkpoint.smck"),
            model: dir.join("model.smm"),
            metrics: dir.join("metrics.jsonl"),
            plot: dir.join("loss.png"),
            config: dir.join("config.toml"),
        }
    }
}
