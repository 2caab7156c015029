//! stylemotion's data layer: datasets on disk, the learned motion representation, training
//! windows, the train/test split, normalisation statistics and the prepared-dataset cache.

pub mod cache;
pub mod check;
pub mod dataset;
pub mod error;
pub mod prepare;
pub mod representation;
pub mod rig;
pub mod run_info;
pub mod sizes;
pub mod sources;
pub mod split;
pub mod stats;

pub use cache::{default_cache_dir, load_or_prepare};
pub use dataset::{PrepareSettings, PreparedClip, PreparedDataset, Window, WindowBatch};
pub use error::DataError;
pub use run_info::RunInfo;
pub use sources::{list_clips, ClipSource, Layout};
pub use split::Split;
