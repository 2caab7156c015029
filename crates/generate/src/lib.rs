//! # stylemotion-generate
//!
//! Sampling and editing with a trained stylemotion model (docs/design.md §6).
//!
//! - [`model_file`]: [`load`] a run folder's `model.smm` (EMA weights, labels, statistics, skeleton).
//! - [`sampler`]: DDPM ancestral sampling (paper eq. 3), DDIM (η = 0) with any number of steps,
//!   classifier-free guidance, inpainting, DDIM inversion; [`denoiser`]: what a sampler needs
//!   from a network; [`noise`]: seeded host-side noise.
//! - [`windows`]: clips of any length from overlapping, inpainted windows; [`jump`]: how visible
//!   their borders are; [`joint`]: the same windows denoised together, their predictions
//!   averaged over the overlaps at every step.
//! - [`generate`]: [`sample`] clips; [`transfer`](mod@transfer): restyle an input clip (SDEdit or DDIB, with
//!   [`path_guide`] steering towards the kept root path and [`retime`] walking the input's route at
//!   the new style's pace); [`clip`]: tensors ↔ feature rows ↔ motion; [`labels`]: label names and
//!   style blends to indices and weights.
//! - [`user_rig`]: clips on a user's rig retargeted onto the model's skeleton and back.

pub mod clip;
pub mod denoiser;
pub mod error;
pub mod expert;
pub mod generate;
pub mod joint;
pub mod jump;
pub mod labels;
pub mod model_file;
pub mod noise;
pub mod path_guide;
pub mod retime;
pub mod sampler;
pub mod transfer;
pub mod user_rig;
pub mod windows;

pub use clip::{Clip, Input};
pub use denoiser::{Conditions, Denoiser};
pub use error::GenerateError;
pub use expert::{Expert, Staged};
pub use generate::{sample, Request, Samples, Stitching};
pub use model_file::{load, load_bytes, Loaded};
pub use noise::Noise;
pub use sampler::{denoise, Method, RootFrom, SamplerSettings, Spacing};
pub use transfer::{transfer, RootPath, TransferMethod, TransferRequest};
pub use user_rig::UserRig;
