//! # stylemotion-eval
//!
//! The evaluation protocol of docs/design.md §7 (details in docs/evaluation.md):
//!
//! - [`fid`]: feature statistics and the Fréchet distance (symmetric eigen-decomposition).
//! - [`classifier`]: the 1-D conv content and style classifiers; [`input`]: what they see;
//!   [`training`]: how they are trained; [`store`]: the frozen classifiers on disk or in memory.
//! - [`metrics`]: recognition accuracy, diversity, multimodality, foot skating, jitter, mean ± CI;
//!   [`dynamics_gap`]: the dynamics FID taken apart per joint; [`dynamics_table`]: its rows;
//!   [`feet`]: foot sliding, penetration and float of a set; [`kept`]: what restyled clips keep;
//!   [`reference`](mod@reference): all of these on real data, per subset and split.
//! - [`eval`]: the protocol ([`evaluate`]) with [`settings`]; [`sampling`]: label-per-sample generation;
//!   [`report`]: `report.json` / `report.md`; [`figure`]: `per_style_accuracy.png`.

pub mod classifier;
pub mod dynamics_gap;
pub mod dynamics_table;
pub mod error;
pub mod eval;
pub mod feet;
pub mod fid;
pub mod figure;
pub mod input;
pub mod kept;
pub mod metrics;
pub mod reference;
pub mod report;
pub mod sampling;
pub mod settings;
pub mod store;
pub mod training;
pub mod transfer_curve;
pub mod transfer_set;
pub mod vocab;

pub use error::EvalError;
pub use eval::evaluate;
pub use report::Report;
pub use settings::EvalSettings;
pub use store::{ClassifierTraining, Classifiers};
pub use training::train_classifiers;
