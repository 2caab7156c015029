//! # stylemotion-train
//!
//! Training runs of stylemotion's multi-task motion DDPM: the loop around
//! `stylemotion_model::Trainer` that makes runs reproducible, resumable and observable.
//!
//! - [`draws`]: every random draw of step k as a function of (seed, k).
//! - [`run`]: [`train`], the loop, writing the run folder of `stylemotion_model::RunPaths`.
//! - [`checkpoint`]: the full training state in one atomically written file.
//! - [`metrics`]: the JSON-lines log; [`plot`]: the loss-curve PNG (on `stylemotion_preview`'s chart).
//! - [`options`], [`setup`]: what a run is asked to do and the model config it builds;
//!   [`error`]: the refusals a caller can act on.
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
pub use options::{Ablation, RunOptions};
pub use run::{train, Summary};
