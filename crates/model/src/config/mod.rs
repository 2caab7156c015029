//! Every size, loss weight and optimiser setting of a model, in one TOML-loadable struct of two
//! halves: [`NetworkConfig`], what the weights need, and [`TrainingConfig`], how they are trained.
//!
//! A config is saved inside every model file, and loading refuses a file whose config
//! differs, so nothing that changes the network or its training may live outside it.

mod files;
mod sections;
#[cfg(test)]
mod tests;

use serde::{Deserialize, Serialize};

use crate::error::ModelError;
use files::diff_serialised;
pub use files::upgrade;
use sections::default_min_snr_gamma;
pub use sections::*;

/// What the weights need, and the only part a model file must match: the data's sizes, the
/// network and the diffusion process it was trained in.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NetworkConfig {
    /// Joint-rotation channels (6 × animated joints); the diffused channels of the full model.
    pub n_rot: usize,
    /// Root channels: planar velocity (2), heading angular velocity, height.
    pub n_root: usize,
    /// Foot-contact channels: left/right ankle and toe.
    pub n_contact: usize,
    /// Content labels; the embedding has one extra "none" row at index `n_contents`.
    pub n_contents: usize,
    /// Style labels; the embedding has one extra "none" row at index `n_styles`.
    pub n_styles: usize,
    /// Training window length in frames.
    pub window: usize,
    pub variant: Variant,
    /// The network the variant trains: the preset's U-Net, or for `findlay` its barebone
    /// version ([`barebone`]).
    pub net: NetConfig,
    pub diffusion: DiffusionConfig,
    /// The full model diffuses the root channels with the rotations, its root head predicting
    /// their x̂0 from the same decoder features, so that the denoiser sees the noisy pelvis path
    /// beside the legs at every step instead of a head regressing it once (docs/training.md
    /// "The root diffused with the rotations"). Needs x0-prediction without the noise skip.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub diffuse_root: bool,
}

impl NetworkConfig {
    /// Field-by-field differences, as `path: ours != theirs` lines (empty when equal).
    pub fn diff(&self, other: &Self) -> Vec<String> {
        diff_serialised(self, other)
    }
}

/// How the network is trained: the loss terms on and their weights, the discriminator, the
/// optimiser and the per-step draws. A run may change all of it and keep the weights (a warm
/// start from a model file).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainingConfig {
    pub disc: DiscConfig,
    pub weights: LossWeights,
    pub terms: Terms,
    pub physical_form: PhysicalForm,
    /// The root under x̂0 in the geometric terms.
    #[serde(default)]
    pub fk_root: FkRoot,
    pub train: OptimConfig,
}

/// The whole model: what the weights need ([`NetworkConfig`]) and how they are trained
/// ([`TrainingConfig`]). Stored flat, the two halves' fields side by side, as files were before
/// the halves were named.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelConfig {
    #[serde(flatten)]
    pub network: NetworkConfig,
    #[serde(flatten)]
    pub training: TrainingConfig,
}

/// The barebone network of the `findlay` baseline from a preset's: half the channels, two
/// levels, one block, no attention, no heads.
pub fn barebone(net: &NetConfig) -> NetConfig {
    NetConfig {
        base_channels: (net.base_channels / 2).max(net.groups),
        channel_mult: vec![1, 2],
        res_blocks: 1,
        attention_levels: vec![],
        head_channels: 0,
        ..net.clone()
    }
}

impl ModelConfig {
    /// For tests: well under 1 M parameters, a step in milliseconds on a CPU.
    pub fn tiny(n_rot: usize, n_contents: usize, n_styles: usize) -> Self {
        Self::with_net(
            n_rot,
            n_contents,
            n_styles,
            NetConfig {
                base_channels: 16,
                channel_mult: vec![1, 2],
                res_blocks: 1,
                attention_levels: vec![1],
                heads: 2,
                time_embed_dim: 16,
                cond_dim: 32,
                groups: 4,
                head_channels: 16,
                linear_output: true,
            },
            DiscConfig { channels: 16, down: 2 },
        )
    }

    /// Sized for about two hours of training on 2 CPU cores: a 128→128→256-channel U-Net (the
    /// first level as wide as the 126 rotation channels it must carry; see `noise_skip`) whose
    /// full step takes ~0.9 s at batch 64 there, so ~8,000 steps, on the order of the authors'
    /// early 9,000-step schedule (at batch 64).
    pub fn cpu(n_rot: usize, n_contents: usize, n_styles: usize) -> Self {
        Self::with_net(
            n_rot,
            n_contents,
            n_styles,
            NetConfig {
                base_channels: 128,
                channel_mult: vec![1, 1, 2],
                res_blocks: 2,
                attention_levels: vec![2],
                heads: 4,
                time_embed_dim: 64,
                cond_dim: 256,
                groups: 16,
                head_channels: 64,
                linear_output: true,
            },
            DiscConfig { channels: 64, down: 2 },
        )
    }

    /// The authors' scale (about 20 M parameters), for a GPU.
    pub fn paper(n_rot: usize, n_contents: usize, n_styles: usize) -> Self {
        Self::with_net(
            n_rot,
            n_contents,
            n_styles,
            NetConfig {
                base_channels: 128,
                channel_mult: vec![1, 2, 3, 4],
                res_blocks: 2,
                attention_levels: vec![2, 3],
                heads: 8,
                time_embed_dim: 128,
                cond_dim: 512,
                groups: 32,
                head_channels: 128,
                linear_output: true,
            },
            DiscConfig { channels: 128, down: 2 },
        )
    }

    /// A preset by name: `tiny`, `cpu` or `paper`.
    pub fn preset(name: &str, n_rot: usize, n_contents: usize, n_styles: usize) -> Result<Self, ModelError> {
        match name {
            "tiny" => Ok(Self::tiny(n_rot, n_contents, n_styles)),
            "cpu" => Ok(Self::cpu(n_rot, n_contents, n_styles)),
            "paper" => Ok(Self::paper(n_rot, n_contents, n_styles)),
            other => Err(ModelError::Config(format!("unknown preset `{other}` (expected tiny, cpu or paper)"))),
        }
    }

    fn with_net(n_rot: usize, n_contents: usize, n_styles: usize, net: NetConfig, disc: DiscConfig) -> Self {
        let network = NetworkConfig {
            n_rot,
            n_root: 4,
            n_contact: 4,
            n_contents,
            n_styles,
            window: 32,
            variant: Variant::Full,
            diffuse_root: false,
            net,
            // x0-prediction with Min-SNR-5 (docs/training.md "What the network predicts": at equal compute it removes
            // 97 % of the ε + noise-skip model's jitter and improves FID and both accuracies);
            // `with_prediction(PredictionTarget::Eps)` gives the paper's form back.
            diffusion: DiffusionConfig { prediction: PredictionTarget::X0, ..DiffusionConfig::paper() },
        };
        let training = TrainingConfig {
            disc,
            weights: LossWeights {
                noise: 1.0,
                foot: 1.0,
                root: 1.0,
                adv: 1.0,
                vel: 0.01,
                acc: 0.01,
                position: GEOMETRIC_WEIGHTS[0],
                joint_velocity: GEOMETRIC_WEIGHTS[1],
                foot_velocity: GEOMETRIC_WEIGHTS[2],
                // Off in the presets, as in every model trained before it; stage 9's config sets it.
                joint_acceleration: 0.0,
                // Off in the presets too; stage 12's config sets it.
                planted_feet: 0.0,
                // Off in the presets too; stage 24's config sets it.
                joint_dynamics: 0.0,
            },
            terms: Terms { foot: true, root: true, physical: true, disc: true, geometric: true },
            // Chosen by docs/results.md: with the ᾱ_t weighting both forms score alike; `matched`
            // does not pull generated motion towards standing still.
            physical_form: PhysicalForm::Matched,
            fk_root: FkRoot::Predicted,
            train: OptimConfig {
                lr: 2e-4,
                disc_lr: 1e-4,
                adam_beta1: 0.9,
                adam_beta2: 0.999,
                adam_eps: 1e-8,
                batch_size: 128,
                ema_decay: 0.9999,
                cond_dropout: 0.1,
                both_dropout: 0.1,
                alpha_bar_weighting: true,
                denoise_weighting: DenoiseWeighting::MinSnr,
                min_snr_gamma: default_min_snr_gamma(),
                style_balance: 0.0,
                content_balance: 0.0,
                max_timestep: None,
                lr_decay: None,
            },
        };
        Self { network, training }
    }

    /// Switch the prediction target, with the companions each was measured with: ε with the
    /// noise skip and uniform weighting (the paper's form as stylemotion first trained it), x0
    /// and v with Min-SNR-γ and no skip.
    pub fn with_prediction(mut self, prediction: PredictionTarget) -> Self {
        self.network.diffusion.prediction = prediction;
        self.network.diffusion.noise_skip = prediction == PredictionTarget::Eps;
        self.training.train.denoise_weighting =
            if prediction == PredictionTarget::Eps { DenoiseWeighting::Uniform } else { DenoiseWeighting::MinSnr };
        self
    }

    /// Switch a preset's config to a baseline of paper Table 2, setting the terms that baseline
    /// trains; `findlay` replaces the network by its [`barebone`] version.
    pub fn with_variant(mut self, variant: Variant) -> Self {
        if variant == Variant::Findlay && self.network.variant != Variant::Findlay {
            self.network.net = barebone(&self.network.net);
        }
        self.network.variant = variant;
        let full = variant == Variant::Full;
        self.training.terms =
            Terms { foot: full, root: full, physical: full, disc: variant != Variant::Ddpm, geometric: full };
        self
    }

    /// Whether the network has root and contact heads. Only the full model does; the baselines
    /// diffuse root and contacts together with the rotations instead (see `diffused_channels`).
    pub fn has_heads(&self) -> bool {
        self.network.variant == Variant::Full
    }

    /// Channels of the diffused tensor x: the rotations for the full model (as in the paper),
    /// followed by the root channels under `diffuse_root`; rotations, root and contacts (mapped
    /// to ±1) for the baselines, which have no heads and would otherwise generate no trajectory.
    pub fn diffused_channels(&self) -> usize {
        if self.has_heads() {
            self.network.n_rot + if self.network.diffuse_root { self.network.n_root } else { 0 }
        } else {
            self.network.n_rot + self.network.n_root + self.network.n_contact
        }
    }

    /// Channels the discriminator reads: rotations, root and contacts.
    pub fn disc_channels(&self) -> usize {
        self.network.n_rot + self.network.n_root + self.network.n_contact
    }

    /// Frames must be divisible by this.
    pub fn frame_multiple(&self) -> usize {
        let net = 1usize << (self.network.net.channel_mult.len() - 1);
        let disc = if self.training.terms.disc { 1usize << self.training.disc.down } else { 1 };
        net.max(disc)
    }

    /// Checks what the network code assumes; every constructor calls it.
    pub fn validate(&self) -> Result<(), ModelError> {
        let bad = |m: String| Err(ModelError::Config(m));
        let net = &self.network.net;
        if self.network.n_rot == 0 || self.network.n_contents == 0 || self.network.n_styles == 0 {
            return bad("n_rot, n_contents and n_styles must be positive".into());
        }
        if net.channel_mult.is_empty() {
            return bad("channel_mult needs at least one level".into());
        }
        if net.time_embed_dim == 0 || !net.time_embed_dim.is_multiple_of(2) {
            return bad(format!("time_embed_dim must be even and positive, got {}", net.time_embed_dim));
        }
        for (level, m) in net.channel_mult.iter().enumerate() {
            let ch = net.base_channels * m;
            if ch == 0 || net.groups == 0 || !ch.is_multiple_of(net.groups) {
                return bad(format!("level {level}: {ch} channels not divisible by {} groups", net.groups));
            }
            if net.attention_levels.contains(&level) && (net.heads == 0 || !ch.is_multiple_of(net.heads)) {
                return bad(format!("level {level}: {ch} channels not divisible by {} heads", net.heads));
            }
        }
        if let Some(l) = net.attention_levels.iter().find(|&&l| l >= net.channel_mult.len()) {
            return bad(format!("attention level {l} but only {} levels", net.channel_mult.len()));
        }
        if self.has_heads() && net.head_channels == 0 {
            return bad("the full model needs head_channels > 0".into());
        }
        let d = &self.network.diffusion;
        if self.network.diffuse_root && (!self.has_heads() || d.prediction != PredictionTarget::X0 || d.noise_skip) {
            return bad("diffuse_root needs the full model, prediction = \"x0\" and no noise skip: its root \
                        head's output is read as the root's x̂0"
                .into());
        }
        let skip_ok = d.detail_skip == 0.0
            || (d.prediction == PredictionTarget::X0 && d.detail_skip.is_finite() && d.detail_skip > 0.0);
        if !skip_ok {
            return bad(format!(
                "detail_skip needs prediction = \"x0\" and a positive deviation, got {} with {:?}",
                d.detail_skip, d.prediction
            ));
        }
        if !self.network.window.is_multiple_of(self.frame_multiple()) {
            return bad(format!("window {} not divisible by {}", self.network.window, self.frame_multiple()));
        }
        let d = &self.network.diffusion;
        if d.steps == 0 || !(0.0 < d.beta_start && d.beta_start <= d.beta_end && d.beta_end < 1.0) {
            return bad(format!(
                "need steps > 0 and 0 < beta_start <= beta_end < 1, got {} steps, {}..{}",
                d.steps, d.beta_start, d.beta_end
            ));
        }
        if self.training.train.min_snr_gamma.is_nan() || self.training.train.min_snr_gamma <= 0.0 {
            return bad(format!("min_snr_gamma must be positive, got {}", self.training.train.min_snr_gamma));
        }
        if !(0.0..1.0).contains(&self.training.train.cond_dropout) {
            return bad(format!("cond_dropout must be in [0, 1), got {}", self.training.train.cond_dropout));
        }
        for (name, p) in [
            ("style_balance", self.training.train.style_balance),
            ("content_balance", self.training.train.content_balance),
        ] {
            if !(0.0..=1.0).contains(&p) {
                return bad(format!("{name} must be in [0, 1], got {p}"));
            }
        }
        if self.training.train.max_timestep.is_some_and(|m| m >= d.steps) {
            return bad(format!(
                "max_timestep must be below the process's {} steps, got {:?}",
                d.steps, self.training.train.max_timestep
            ));
        }
        if !(0.0..1.0).contains(&self.training.train.both_dropout) {
            return bad(format!("both_dropout must be in [0, 1), got {}", self.training.train.both_dropout));
        }
        Ok(())
    }

    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a ModelConfig always serialises")
    }

    pub fn from_toml(text: &str) -> Result<Self, ModelError> {
        let value: serde_json::Value = toml::from_str(text).map_err(|e| ModelError::Config(e.to_string()))?;
        Self::from_value(value)
    }

    /// A config from its JSON form, written by this build or an older one (see [`upgrade`]).
    pub fn from_value(mut value: serde_json::Value) -> Result<Self, ModelError> {
        upgrade(&mut value);
        let config: Self = serde_json::from_value(value).map_err(|e| ModelError::Config(e.to_string()))?;
        config.validate()?;
        Ok(config)
    }

    /// Reads and validates a TOML config file.
    pub fn load(path: &std::path::Path) -> Result<Self, ModelError> {
        let text = std::fs::read_to_string(path)
            .map_err(|error| ModelError::Io { path: path.display().to_string(), error })?;
        Self::from_toml(&text)
            .map_err(|e| ModelError::File { path: path.display().to_string(), message: e.to_string() })
    }

    /// Writes the config as TOML.
    pub fn save(&self, path: &std::path::Path) -> Result<(), ModelError> {
        std::fs::write(path, self.to_toml()).map_err(|error| ModelError::Io { path: path.display().to_string(), error })
    }

    /// Field-by-field differences, as `path: ours != theirs` lines (empty when equal).
    pub fn diff(&self, other: &Self) -> Vec<String> {
        diff_serialised(self, other)
    }
}
