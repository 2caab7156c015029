//! Refusals of a run that the caller can act on, typed so that the command line can say which of
//! its flags to change (the library does not know its flags).

use std::path::PathBuf;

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
    #[error("the checkpoint interval must be at least 1 step")]
    NoCheckpointInterval,
}
