//! # stylemotion-eval
//!
//! The evaluation protocol of design.md §7 (definitions in research/peers.md §3):
//!
//! - [`fid`]: feature statistics and the Fréchet distance (symmetric eigen-decomposition).
//! - [`metrics`]: recognition accuracy, diversity, multimodality, foot skating, jitter, mean ± CI.

pub mod fid;
pub mod metrics;
