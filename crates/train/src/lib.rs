//! # stylemotion-train
//!
//! Training runs of stylemotion's multi-task motion DDPM: the loop around
//! `stylemotion_model::Trainer` that makes runs reproducible, resumable and observable.
//!
//! - [`draws`]: every random draw of step k as a function of (seed, k).
//! - [`run`]: [`train`], the loop; [`RunPaths`], the run folder.
//! - [`checkpoint`]: the full training state in one atomically written file.
//! - [`info`]: [`RunInfo`], what a sampler needs besides the weights.
//! - [`metrics`]: the JSON-lines log; [`plot`] (with [`canvas`] and [`font`]): the loss-curve PNG.
//! - [`options`], [`setup`]: the flags and the model config they build.
//! - [`atomic`]: temp file + rename; [`progress`]: the progress bar.

pub mod atomic;
pub mod body;
pub mod checkpoint;
pub mod draws;
pub mod error;
pub mod metrics;
pub mod options;
pub mod plot;
pub mod progress;
pub mod run;
pub mod setup;
pub mod warm_start;

pub use error::RunError;
pub use options::{Ablation, TrainOptions};
pub use run::{train, Summary};
