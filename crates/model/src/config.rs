//! Every size, loss weight and optimiser setting of a model, in one TOML-loadable struct of two
//! halves: [`NetworkConfig`], what the weights need, and [`TrainingConfig`], how they are trained.
//!
//! A config is saved inside every model file, and loading refuses a file whose config
//! differs, so nothing that changes the network or its training may live outside it.

use serde::{Deserialize, Serialize};

use crate::error::ModelError;

/// Default weights of the geometric terms (position, joint velocity, foot velocity), chosen so
/// that each is of the order of the denoising term on real batches (docs/training.md
/// "Geometric losses").
pub const GEOMETRIC_WEIGHTS: [f64; 3] = [30.0, 300.0, 300.0];

/// Which network and which losses are trained (paper Table 2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Variant {
    /// The paper's multi-task model: noise, root and contact outputs; every loss of eq. 11.
    Full,
    /// Ho et al.'s DDPM on the same U-Net body: the noise loss only, no extra heads.
    Ddpm,
    /// Findlay et al. 2022's barebone prototype: DDPM plus the discriminator on the small
    /// plain network of [`barebone`], no extra heads.
    Findlay,
}

/// How the velocity and acceleration terms (paper eqs. 9–10) read x̂0.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PhysicalForm {
    /// The paper as written: penalise the first/second temporal differences of x̂0 themselves.
    Literal,
    /// Penalise the difference between x̂0's temporal differences and x0's.
    Matched,
}

/// Sizes of one 1-D U-Net over time (channels = features).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NetConfig {
    /// Channels of the first level; level `l` has `base_channels * channel_mult[l]`.
    pub base_channels: usize,
    /// One multiplier per level; `len - 1` stride-2 downsamplings, so the clip length must be
    /// divisible by `2^(len - 1)`.
    pub channel_mult: Vec<usize>,
    /// Residual blocks per level, in the encoder and again in the decoder.
    pub res_blocks: usize,
    /// Levels (0 = full resolution) that get a self-attention block after each residual block.
    pub attention_levels: Vec<usize>,
    /// Attention heads; must divide every attended level's channel count.
    pub heads: usize,
    /// Width of the sinusoidal timestep features (even).
    pub time_embed_dim: usize,
    /// Width of the conditioning vector (time MLP output + content + style embeddings).
    pub cond_dim: usize,
    /// GroupNorm groups; must divide every channel count.
    pub groups: usize,
    /// Hidden channels of the small root and contact heads; 0 = no heads.
    pub head_channels: usize,
    /// The output layer: GN → conv with the conv zero-initialised (`true`; a signed, linear path
    /// whose first prediction is the data mean), or the older GN → SiLU → conv (`false`), whose
    /// SiLU can hardly carry a signed linear gain (docs/training.md "Output path").
    #[serde(default)]
    pub linear_output: bool,
}

/// Discriminator sizes (see `discriminator.rs`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DiscConfig {
    /// Channels of the first conv; doubled at every stride-2 layer.
    pub channels: usize,
    /// Number of stride-2 layers (the score map has `T / 2^down` frames).
    pub down: usize,
}

/// Weights of the terms of paper eq. 11.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LossWeights {
    pub noise: f64,
    pub foot: f64,
    pub root: f64,
    pub adv: f64,
    pub vel: f64,
    pub acc: f64,
    /// Joint positions of x̂0 through forward kinematics (metres², `geometric.rs`).
    #[serde(default)]
    pub position: f64,
    /// Joint velocities of x̂0 (metres per frame, squared).
    #[serde(default)]
    pub joint_velocity: f64,
    /// Foot velocity where the data's contacts are on (metres per frame, squared).
    #[serde(default)]
    pub foot_velocity: f64,
    /// Joint accelerations of x̂0 (metres per frame², squared); 0 in files written before it.
    #[serde(default)]
    pub joint_acceleration: f64,
    /// Foot velocity error where the data's contacts are on, as a norm (metres per frame, not
    /// squared: it keeps pushing on a standing foot's millimetre drift); 0 in files written before it.
    #[serde(default)]
    pub planted_feet: f64,
    /// Per window and joint, the log of the mean speed, acceleration and jerk of x̂0's joints
    /// against the data's, squared (`geometric::GeometricLosses::dynamics`): a magnitude, not a
    /// path, so an uncertain x̂0 is not pulled towards the smooth mean; 0 in files written before it.
    #[serde(default)]
    pub joint_dynamics: f64,
}

/// Which terms are on (the ablations of paper Table 3). Off means not computed at all.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Terms {
    pub foot: bool,
    pub root: bool,
    /// Velocity and acceleration together.
    pub physical: bool,
    /// The discriminator: its own step and the generator's L_adv.
    pub disc: bool,
    /// The geometric terms through forward kinematics (positions, joint and foot velocities).
    #[serde(default)]
    pub geometric: bool,
}

/// Which root the geometric terms put under x̂0's rotations (its height places the joints, its
/// planar velocity and turn carry the feet's path).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FkRoot {
    /// The root head's r̂ where the model has one (the data's otherwise): the foot terms also pull
    /// r̂ towards what the legs say. Files written before the choice train this way.
    #[default]
    Predicted,
    /// The data's root: the terms judge the rotations alone, so the legs must keep the feet where
    /// the data's are under the pelvis's real sway, which is what the sampler's stance root reads
    /// back from them (docs/training.md, "The root under the geometric terms").
    Data,
    /// The root as the sampler's stance root makes it: the data's planar velocity (which the
    /// stance root recovers from the legs) with the root head's turn and height (which it keeps),
    /// so the foot terms ask the legs to keep the feet still under the height and heading they
    /// will be sampled with; the data's root where the model has no head.
    Stance,
}

/// How β grows over the steps.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum BetaSchedule {
    /// β linear from `beta_start` to `beta_end` (the paper).
    #[default]
    Linear,
    /// Nichol & Dhariwal 2021's cosine ᾱ (ignores `beta_start` and `beta_end`).
    Cosine,
}

/// What the network's diffused output predicts.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PredictionTarget {
    /// The noise ε (the paper, and Ho et al.).
    #[default]
    Eps,
    /// The clean clip x0 (MDM, EDGE and most motion diffusion models).
    X0,
    /// v = √ᾱ ε − √(1 − ᾱ) x0 (Salimans & Ho 2022).
    V,
}

/// The forward process: T steps, the β schedule, and what the network predicts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DiffusionConfig {
    pub steps: usize,
    pub beta_start: f64,
    pub beta_end: f64,
    #[serde(default)]
    pub schedule: BetaSchedule,
    #[serde(default)]
    pub prediction: PredictionTarget,
    /// ε-prediction only: read the network's output as the residual on √(1 − ᾱ_t)·x_t, the best
    /// linear denoiser of unit-variance data. Without it a first level narrower than the diffused
    /// channels cannot pass the noise through (on i.i.d. N(0, 1) clips such a net stalls at
    /// L_noise ≈ 0.94 against an optimum of 0.28), but it leaves a per-frame noise floor in the
    /// samples (docs/training.md "The noise skip"). Ignored for the x0 and v targets.
    #[serde(default)]
    pub noise_skip: bool,
}

impl DiffusionConfig {
    /// The paper's process: 1000 steps, linear β from 1e-4 to 0.02, ε-prediction.
    pub fn paper() -> Self {
        Self {
            steps: 1000,
            beta_start: 1e-4,
            beta_end: 0.02,
            schedule: BetaSchedule::Linear,
            prediction: PredictionTarget::Eps,
            noise_skip: false,
        }
    }
}

/// How the denoising term (L_noise, or its x0/v counterpart) weights each sample's step t.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DenoiseWeighting {
    /// Every t alike (the paper's L_simple).
    #[default]
    Uniform,
    /// Weighted by ᾱ_t.
    AlphaBar,
    /// Min-SNR-γ (Hang et al. 2023): the x0 error weighted by min(SNR_t, γ), written in the
    /// prediction's own space (`train.min_snr_gamma`).
    MinSnr,
}

/// Optimisers, batch, EMA, condition dropout and the denoising term's weighting over t: the
/// `train` section of a config.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OptimConfig {
    pub lr: f64,
    pub disc_lr: f64,
    pub adam_beta1: f64,
    pub adam_beta2: f64,
    /// burn's default is 1e-5; the paper (and PyTorch) use 1e-8.
    pub adam_eps: f64,
    pub batch_size: usize,
    pub ema_decay: f64,
    /// Probability that content, and independently style, is replaced by "none" (for
    /// classifier-free guidance). An extension of the paper.
    pub cond_dropout: f64,
    /// Probability that both are replaced together, drawn before the independent drops: the
    /// unconditional branch of guidance, which independent drops alone reach in p² of the
    /// samples (1 % at p = 0.1). With 0.1 and `cond_dropout` 0.1 the (none, none), (content,
    /// none) and (none, style) branches see 10.9, 8.1 and 8.1 % of the samples (separated
    /// guidance, docs/sampling.md). 0 (files written before it) draws as before.
    #[serde(default)]
    pub both_dropout: f64,
    /// Weight each sample's adversarial and physical terms by ᾱ_t: x̂0 at large t is mostly
    /// noise, so its realism says little. On by default, chosen by the comparison table
    /// (docs/results.md: FID 26 against 192 without it on the tiny preset); the paper has no such
    /// weight (`--alpha-bar-weighting false` trains as written).
    pub alpha_bar_weighting: bool,
    /// The denoising term's per-sample weighting; weights are normalised to mean 1 per batch.
    #[serde(default)]
    pub denoise_weighting: DenoiseWeighting,
    /// γ of [`DenoiseWeighting::MinSnr`].
    #[serde(default = "default_min_snr_gamma")]
    pub min_snr_gamma: f64,
    /// Draws each training window with probability ∝ (its style's window count)^−p, so that the
    /// styles with few clips (dataset 1's, about 1 % of the windows each) are seen more often: 0
    /// (the default, and files written before it) visits every window once per epoch; 1 draws
    /// every style equally often. An extension of the paper.
    #[serde(default)]
    pub style_balance: f64,
    /// The same over contents, multiplied into the style balance's weights: (its content's window
    /// count)^−p, so that a content with few clips (dataset 1's slash, call and punch, two clips
    /// each and in one style only, which the style balance does not lift) is seen more often. 0
    /// (the default, and files written before it) leaves the contents' shares as the data's.
    #[serde(default)]
    pub content_balance: f64,
    /// Both learning rates fall linearly to zero over these steps (`None`: constant, as in the
    /// paper and in files written before it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lr_decay: Option<LrDecay>,
}

/// The decay phase of a warmup-stable-decay schedule: the learning rates hold until step `from`
/// and fall linearly to zero at step `to` (the run's last). Constant-rate iterates keep a noise
/// floor that the EMA only partly averages away; annealing the rate removes it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct LrDecay {
    pub from: u64,
    pub to: u64,
}

impl LrDecay {
    /// The factor on the learning rates for the update after `steps_done` steps: 1 before
    /// `from`, then `(to − steps_done) / (to − from)`, so the run's last update still moves
    /// (by 1 / (to − from)) and updates past `to` do not.
    pub fn scale(&self, steps_done: u64) -> f64 {
        if steps_done < self.from || self.to <= self.from {
            return 1.0;
        }
        self.to.saturating_sub(steps_done) as f64 / (self.to - self.from) as f64
    }
}

fn default_min_snr_gamma() -> f64 {
    5.0
}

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

/// Rewrites a config written by an older build into today's fields, in place:
/// - `net.noise_skip` (and `findlay_net.noise_skip`) moved to `diffusion.noise_skip` when the
///   diffusion took over the skip; such files predate the prediction choice, so they are ε-models.
/// - `findlay_net` is gone: a `findlay` config's network is its `net`, the others never used it.
///
/// Fields added since (the schedule, the prediction target, the output path, the denoising
/// weighting) have serde defaults that mean what those older builds did.
pub fn upgrade(value: &mut serde_json::Value) {
    let mut skip = None;
    for net in ["net", "findlay_net"] {
        if let Some(old) = value.get_mut(net).and_then(|n| n.as_object_mut()).and_then(|n| n.remove("noise_skip")) {
            skip = skip.or(old.as_bool());
        }
    }
    if let (Some(skip), Some(diffusion)) = (skip, value.get_mut("diffusion").and_then(|d| d.as_object_mut())) {
        diffusion.entry("noise_skip").or_insert(serde_json::Value::Bool(skip));
    }
    // `findlay_net` was carried by every config; the `findlay` baseline now holds its network in `net`.
    if let Some(config) = value.as_object_mut() {
        if let Some(findlay_net) = config.remove("findlay_net") {
            if config.get("variant").and_then(|v| v.as_str()) == Some("findlay") {
                config.insert("net".into(), findlay_net);
            }
        }
    }
}

/// Field-by-field differences of two values' JSON forms.
fn diff_serialised<T: Serialize>(a: &T, b: &T) -> Vec<String> {
    let a = serde_json::to_value(a).expect("serialisable");
    let b = serde_json::to_value(b).expect("serialisable");
    let mut out = Vec::new();
    diff_values("", &a, &b, &mut out);
    out
}

fn diff_values(path: &str, a: &serde_json::Value, b: &serde_json::Value, out: &mut Vec<String>) {
    use serde_json::Value;
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            let mut keys: Vec<&String> = x.keys().chain(y.keys()).collect();
            keys.sort();
            keys.dedup();
            for k in keys {
                let p = if path.is_empty() { k.clone() } else { format!("{path}.{k}") };
                match (x.get(k), y.get(k)) {
                    (Some(u), Some(v)) => diff_values(&p, u, v, out),
                    (u, v) => out.push(format!("{p}: {u:?} != {v:?}")),
                }
            }
        }
        _ if a != b => out.push(format!("{path}: {a} != {b}")),
        _ => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_validate_and_round_trip_through_toml() {
        for name in ["tiny", "cpu", "paper"] {
            let c = ModelConfig::preset(name, 126, 10, 17).unwrap();
            c.validate().unwrap();
            let back = ModelConfig::from_toml(&c.to_toml()).unwrap();
            assert_eq!(back, c, "{name}");
            for v in [Variant::Ddpm, Variant::Findlay] {
                c.clone().with_variant(v).validate().unwrap();
            }
        }
        assert!(ModelConfig::preset("huge", 126, 10, 17).is_err());
    }

    #[test]
    fn toml_files() {
        let path = std::env::temp_dir().join(format!("stylemotion-config-{}.toml", std::process::id()));
        let c = ModelConfig::paper(126, 10, 17).with_variant(Variant::Findlay);
        c.save(&path).unwrap();
        assert_eq!(ModelConfig::load(&path).unwrap(), c);
        std::fs::write(&path, "n_rot = 3").unwrap();
        let err = ModelConfig::load(&path).unwrap_err().to_string();
        assert!(err.contains("missing field"), "{err}");
        std::fs::remove_file(&path).unwrap();
    }

    #[test]
    fn paper_defaults_and_the_two_measured_departures() {
        let c = ModelConfig::cpu(126, 10, 17);
        let w = &c.training.weights;
        assert_eq!((w.noise, w.foot, w.root, w.adv, w.vel, w.acc), (1.0, 1.0, 1.0, 1.0, 0.01, 0.01));
        let t = &c.training.train;
        assert_eq!((t.lr, t.disc_lr, t.batch_size), (2e-4, 1e-4, 128));
        assert_eq!((t.adam_beta1, t.adam_beta2, t.adam_eps), (0.9, 0.999, 1e-8));
        assert_eq!((t.ema_decay, t.cond_dropout), (0.9999, 0.1));
        // The defaults chosen by measurement instead of taken from the paper (results.md,
        // training.md "What the network predicts").
        assert!(t.alpha_bar_weighting);
        assert_eq!((t.denoise_weighting, t.min_snr_gamma), (DenoiseWeighting::MinSnr, 5.0));
        assert_eq!(
            (c.network.diffusion.steps, c.network.diffusion.beta_start, c.network.diffusion.beta_end),
            (1000, 1e-4, 0.02)
        );
        assert_eq!(
            (c.network.diffusion.schedule, c.network.diffusion.prediction),
            (BetaSchedule::Linear, PredictionTarget::X0)
        );
        assert!(!c.network.diffusion.noise_skip && c.network.net.linear_output);
        let eps = c.clone().with_prediction(PredictionTarget::Eps);
        assert!(eps.network.diffusion.noise_skip && eps.training.train.denoise_weighting == DenoiseWeighting::Uniform);
        assert_eq!((c.network.n_root, c.network.n_contact, c.network.window), (4, 4, 32));
        assert_eq!(c.training.physical_form, PhysicalForm::Matched);
    }

    #[test]
    fn variants_set_their_terms_and_channels() {
        let full = ModelConfig::tiny(12, 3, 4);
        assert_eq!(full.diffused_channels(), 12);
        let ddpm = full.clone().with_variant(Variant::Ddpm);
        assert_eq!(
            ddpm.training.terms,
            Terms { foot: false, root: false, physical: false, disc: false, geometric: false }
        );
        assert_eq!(ddpm.diffused_channels(), 20);
        assert_eq!(ddpm.network.net, full.network.net);
        let findlay = full.clone().with_variant(Variant::Findlay);
        assert!(findlay.training.terms.disc && !findlay.training.terms.physical);
        assert_eq!(findlay.network.net, barebone(&full.network.net));
        assert!(findlay.network.net.attention_levels.is_empty());
        assert_eq!(findlay.clone().with_variant(Variant::Findlay), findlay, "the network is replaced once");
    }

    #[test]
    fn invalid_configs_say_why() {
        let mut c = ModelConfig::tiny(12, 3, 4);
        c.network.net.groups = 5;
        let msg = c.validate().unwrap_err().to_string();
        assert!(msg.contains("not divisible by 5 groups"), "{msg}");
        let mut c = ModelConfig::tiny(12, 3, 4);
        c.network.window = 30;
        assert!(c.validate().unwrap_err().to_string().contains("window 30"));
        let mut c = ModelConfig::tiny(12, 3, 4);
        c.training.train.style_balance = 1.5;
        assert!(c.validate().unwrap_err().to_string().contains("style_balance must be in [0, 1], got 1.5"));
        let mut c = ModelConfig::tiny(12, 3, 4);
        c.training.train.content_balance = -0.5;
        assert!(c.validate().unwrap_err().to_string().contains("content_balance must be in [0, 1], got -0.5"));
        let text = ModelConfig::tiny(12, 3, 4).to_toml().replace("groups = 4", "groups = 3");
        assert!(ModelConfig::from_toml(&text).is_err());
    }

    /// A config as the first builds wrote it: the noise skip in the network, no prediction target.
    #[test]
    fn older_configs_upgrade_to_eps_with_the_skip_in_the_diffusion() {
        let today = ModelConfig::cpu(126, 10, 17).with_prediction(PredictionTarget::Eps);
        let mut old = serde_json::to_value(&today).unwrap();
        old["findlay_net"] = serde_json::to_value(barebone(&today.network.net)).unwrap();
        for net in ["net", "findlay_net"] {
            let net = old[net].as_object_mut().unwrap();
            net.remove("linear_output");
            net.insert("noise_skip".into(), true.into());
        }
        let d = old["diffusion"].as_object_mut().unwrap();
        for field in ["schedule", "prediction", "noise_skip"] {
            d.remove(field);
        }
        let t = old["train"].as_object_mut().unwrap();
        t.remove("denoise_weighting");
        t.remove("min_snr_gamma");
        t.remove("style_balance");
        t.remove("content_balance");
        old.as_object_mut().unwrap().remove("fk_root");
        let back = ModelConfig::from_value(old).unwrap();
        assert_eq!(back.training.train.style_balance, 0.0);
        assert_eq!(back.training.train.content_balance, 0.0);
        assert_eq!(back.training.fk_root, FkRoot::Predicted);
        assert_eq!(back.network.diffusion.prediction, PredictionTarget::Eps);
        assert!(back.network.diffusion.noise_skip);
        assert!(!back.network.net.linear_output);
        assert_eq!(back.training.train.denoise_weighting, DenoiseWeighting::Uniform);
        let mut expected = today;
        expected.network.net.linear_output = false;
        assert_eq!(back, expected);
        // An old `findlay` config held its network in `findlay_net`.
        let findlay = ModelConfig::tiny(12, 3, 4).with_variant(Variant::Findlay);
        let mut old = serde_json::to_value(&findlay).unwrap();
        old["findlay_net"] = old["net"].clone();
        old["net"] = serde_json::to_value(&ModelConfig::tiny(12, 3, 4).network.net).unwrap();
        assert_eq!(ModelConfig::from_value(old).unwrap(), findlay);
    }

    #[test]
    fn the_stored_form_is_flat() {
        // The two halves' fields side by side, as in files written before they were named.
        let value = serde_json::to_value(ModelConfig::tiny(12, 3, 4)).unwrap();
        let keys: Vec<&str> = value.as_object().unwrap().keys().map(String::as_str).collect();
        for key in ["n_rot", "net", "diffusion", "disc", "weights", "terms", "physical_form", "train"] {
            assert!(keys.contains(&key), "{key} missing from {keys:?}");
        }
        assert!(!keys.contains(&"network") && !keys.contains(&"training"), "{keys:?}");
    }

    #[test]
    fn diff_names_the_fields() {
        let a = ModelConfig::tiny(12, 3, 4);
        let mut b = a.clone();
        assert!(a.diff(&b).is_empty());
        b.network.net.base_channels = 32;
        b.training.train.lr = 1e-3;
        let d = a.diff(&b);
        assert_eq!(d.len(), 2, "{d:?}");
        assert!(d[0].starts_with("net.base_channels: 16 != 32"), "{d:?}");
        assert!(d[1].starts_with("train.lr"), "{d:?}");
    }
}
