//! One module per verb of the command line.

mod clip_out;
pub mod data;
pub mod eval;
pub mod eval_transfer;
mod model_source;
pub mod retarget;
pub mod sample;
pub mod train;
pub mod train_classifiers;
pub mod transfer;
pub mod view;
