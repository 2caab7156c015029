//! The training crate's one error type. The refusals a caller can act on have their own variants,
//! so that the command line can say which of its flags to change (the library does not know its
//! flags). Wrapped errors are part of the message, not a `source`, so that chain printers
//! (anyhow's `{:#}`) say each once.

use std::path::PathBuf;

use stylemotion_data::DataError;
use stylemotion_model::ModelError;
use stylemotion_preview::PreviewError;

#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// Resuming was asked for, but the folder holds no checkpoint.
    #[error("{} has no checkpoint to resume from", .0.display())]
    NothingToResume(PathBuf),
    /// A new run was asked for in a folder that holds one.
    #[error("{} already holds a run (checkpoint.smck)", .0.display())]
    AlreadyHoldsRun(PathBuf),
    /// Resuming with another seed than the run's.
    #[error("{} was started with seed {run}, not {asked}; resuming keeps the run's seed", dir.display())]
    SeedDiffers { dir: PathBuf, run: u64, asked: u64 },
    #[error("a run takes its network from a config file or from a preset, not both")]
    ConfigAndPreset,
    #[error("the batch size must be at least 1")]
    EmptyBatch,
    #[error("--lr-decay {decay} must be between 1 and the run's --steps ({steps})")]
    LrDecay { decay: u64, steps: u64 },
    #[error("the checkpoint interval must be at least 1 step")]
    NoCheckpointInterval,
    /// A file of the run that cannot be read or written; `what` says which and how.
    #[error("{what}: {error}")]
    Io { what: String, error: std::io::Error },
    /// A checkpoint that does not hold a usable training state.
    #[error("{0}")]
    Checkpoint(String),
    /// A line of the metrics log that does not parse.
    #[error("{}:{line}: not a metrics record: {message}", path.display())]
    Metrics { path: PathBuf, line: usize, message: String },
    /// The run's config, its dataset and its checkpoint do not fit each other.
    #[error("{0}")]
    Mismatch(String),
    /// A model file a warm start cannot use.
    #[error("warm start from {}: {message}", path.display())]
    WarmStart { path: PathBuf, message: String },
    /// A loss left the finite numbers; training stopped.
    #[error("{0}")]
    NotFinite(String),
    /// A model file, config or weights that the model crate refuses; `what` says which.
    #[error("{what}: {error}")]
    Model { what: String, error: ModelError },
    /// What the model crate refuses on its own terms (an invalid config; its message says why).
    #[error(transparent)]
    Config(#[from] ModelError),
    #[error(transparent)]
    Data(#[from] DataError),
    #[error(transparent)]
    Preview(#[from] PreviewError),
    #[error(transparent)]
    Json(#[from] serde_json::Error),
}

impl RunError {
    /// An I/O error said of `what` ("reading metrics.jsonl").
    pub fn io(what: impl Into<String>) -> impl FnOnce(std::io::Error) -> RunError {
        let what = what.into();
        move |error| RunError::Io { what, error }
    }

    /// A model-crate error said of `what` ("loading model.smm").
    pub fn model(what: impl Into<String>) -> impl FnOnce(ModelError) -> RunError {
        let what = what.into();
        move |error| RunError::Model { what, error }
    }
}

pub type Result<T, E = RunError> = std::result::Result<T, E>;
