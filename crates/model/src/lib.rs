//! # stylemotion-model
//!
//! The network, diffusion process, losses and training step of stylemotion's multi-task motion
//! DDPM (Chang et al. 2023, "Unifying Human Motion Synthesis and Style Transfer with Denoising
//! Diffusion Probabilistic Models"), on burn 0.22 (`flex` CPU backend by default; `wgpu` and
//! `cuda` behind cargo features of the same names).
//!
//! Tensors are channels-first, `[B, C, T]`. Only the joint rotations x are diffused; the model
//! predicts the diffusion's target (ε, x0 or v; x0 by default), the root r̂ and the contact
//! probabilities f̂.
//!
//! - [`config`]: [`ModelConfig`], every size and weight, with presets `tiny`, `cpu`, `paper`
//!   and the baselines of paper Table 2 ([`Variant`]).
//! - [`unet`]: [`Model`], the 1-D U-Net denoiser (`blocks`, `embedding`, `attention` hold its
//!   parts).
//! - [`diffusion`]: [`Diffusion`], the process and all of its maths: β/ᾱ (linear or cosine),
//!   q(x_t | x0), the ε/x0/v conversions, the posterior, the DDPM and DDIM steps.
//! - [`discriminator`]: [`Discriminator`], the LSGAN critic D(x, r, f).
//! - [`losses`]: each term of paper eq. 11 (element means).
//! - [`geometric`]: differentiable forward kinematics and the geometric terms on x̂0.
//! - [`ema`]: [`Ema`], the warm-up EMA of the weights, and [`init_params`].
//! - [`step`]: [`Trainer`] and [`Batch`]: one D step + one G step, with condition dropout.
//! - [`shards`]: the step with its batch cut into shards on their own cores, gradients summed;
//!   forward passes in shards for sampling.
//! - [`conv`], [`norm`]: the CPU's conv1d with a one-GEMM weight gradient and the fused GroupNorm +
//!   scale/shift + SiLU, each a burn backend extension with its own backward.
//! - [`backend`]: the device by name (`flex`, `wgpu`, `cuda`).
//! - [`io`]: model files (JSON header with config and format version + burnpack weights).
//!
//! ```
//! use burn::prelude::*;
//! use stylemotion_model::{Batch, ModelConfig, SplitMix64, Trainer};
//!
//! let config = ModelConfig::tiny(12, 3, 4);
//! let device = Device::flex().autodiff();
//! let mut trainer = Trainer::new(&config, &device, 42);
//! // The geometric terms need a skeleton; training uses the dataset's, this a stand-in.
//! trainer.body = Some(stylemotion_model::Body::chain(12));
//! let mut rng = SplitMix64::new(7);
//! let zeros = |c| Tensor::<3>::zeros([8, c, 32], &device);
//! let ones = |c| Tensor::<3>::ones([8, c, 32], &device);
//! let batch = Batch::with_random_noise(
//!     &config, ones(12), zeros(4), zeros(4), vec![0; 8], vec![1; 8], &mut rng,
//! );
//! let losses = trainer.step(&batch, &mut rng);
//! assert!(losses.noise > 0.0 && losses.total.is_finite());
//! ```
//!
//! ## Sizes and speed
//!
//! With Bandai-Namco sizes (126 rotation channels, 10 contents, 17 styles), parameters of the
//! denoiser / discriminator: `tiny` 40,182 / 14,417; `cpu` 3,646,982 / 149,825; `paper`
//! 21,436,934 / 545,409. One full training step at batch 64 of the `cpu` preset took ~0.9 s on
//! the project's 2-core machine (release build, before the geometric terms); the first level is as
//! wide as the rotations it carries. The presets predict x0 (docs/training.md, "What the network
//! predicts"); ε-models add the noise skip in the diffusion (`DiffusionConfig::noise_skip`).
//!
//! ## Choices made here (where the paper and the design notes are silent)
//!
//! - Losses are element means (see [`losses`]); ᾱ_t weighting of the physical and adversarial
//!   terms is a per-sample weighted mean, `Σ ᾱ_b L_b / Σ ᾱ_b`, on by default (chosen by the
//!   comparison table, docs/results.md), and the physical terms default to the matched form. Without it the
//!   literal physical terms are dominated by large t: x̂0 − x0 = −√((1−ᾱ)/ᾱ)(ε̂ − ε), so an
//!   error in ε̂ is amplified up to ~157× at t = 999 (the benchmark example prints the terms).
//! - Conditioning: time MLP + content row + style row, then SiLU, into every residual block as
//!   GroupNorm scale and shift.
//! - The discriminator is unconditional (it judges whether x, r and f fit together) and has no
//!   normalisation layers.
//! - Baselines (`ddpm`, `findlay`) have no root/contact heads; they diffuse rotations, root and
//!   contacts (mapped to ±1) together, so they still generate whole clips for evaluation.
//! - The `findlay` network is the same U-Net code at half width, two levels, one block per level
//!   and no attention (the paper gives no sizes; its authors' code is not public).
//!
//! Seeding: burn creates parameters lazily. [`Trainer::new`] seeds the device, builds the
//! model, initialises its parameters ([`init_params`]), then builds the discriminator, so the
//! init depends only on the seed.

pub mod attention;
pub mod backend;
pub mod blocks;
pub mod config;
pub mod conv;
pub mod diffusion;
pub mod discriminator;
pub mod ema;
pub mod embedding;
pub mod error;
pub mod geometric;
pub mod io;
pub mod losses;
pub mod norm;
pub mod run_folder;
pub mod seeding;
pub mod shards;
mod simd;
pub mod step;
pub mod unet;

#[cfg(test)]
mod diffused_root_tests;
#[cfg(test)]
mod model_tests;
#[cfg(test)]
mod testutil;

pub use config::{
    BetaSchedule, DenoiseWeighting, FkRoot, LrDecay, ModelConfig, NetworkConfig, PhysicalForm, PredictionTarget,
    TrainingConfig, Variant,
};
pub use diffusion::Diffusion;
pub use discriminator::Discriminator;
pub use ema::{init_params, Ema};
pub use error::ModelError;
pub use geometric::{Body, BodyJoint, JointRotation};
pub use run_folder::RunPaths;
pub use seeding::{seeded, seeded_module};
pub use step::{Batch, Prediction, StepLosses, Trainer};
pub use stylemotion_motion::rng::SplitMix64;
pub use unet::{Heads, Model, ModelOutput};
