//! The sections of a config: the network's sizes, the diffusion process, the loss weights and
//! switches, the optimiser, and the choices among them (variant, prediction target, schedule,
//! weighting, the root under the geometric terms).

use serde::{Deserialize, Serialize};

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
    /// plain network of [`barebone`](super::barebone), no extra heads.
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
    /// x0-prediction only: the standard deviation d (normalised units) of the fine detail that
    /// x̂0 takes from x_t itself, x̂0 = (1 − λ_t)·net + λ_t·x_t/√ᾱ_t with λ_t = d²/(d² + (1 −
    /// ᾱ_t)/ᾱ_t) (EDM's c_skip for data of deviation d), so that detail the noise has not yet
    /// covered passes through instead of through the network, which smooths it
    /// (docs/evaluation.md, "What each content costs the dynamics FID"). Tried and not kept: with
    /// one d for every channel it hands the sampler's own noise through too (docs/training.md,
    /// "The detail skip"). 0, the default: off.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub detail_skip: f64,
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

impl DiffusionConfig {
    /// This process with `other`'s noise schedule (β range and shape) and detail skip; its steps
    /// and target kept.
    pub fn with_schedule_of(&self, other: &Self) -> Self {
        Self {
            beta_start: other.beta_start,
            beta_end: other.beta_end,
            schedule: other.schedule,
            detail_skip: other.detail_skip,
            ..self.clone()
        }
    }

    /// How this process's noise schedule differs from `other`'s, as `path: ours != theirs` lines.
    pub fn diff_schedule(&self, other: &Self) -> Vec<String> {
        super::files::diff_serialised(self, &self.with_schedule_of(other))
            .into_iter()
            .map(|line| format!("diffusion.{line}"))
            .collect()
    }

    /// The paper's process: 1000 steps, linear β from 1e-4 to 0.02, ε-prediction.
    pub fn paper() -> Self {
        Self {
            steps: 1000,
            beta_start: 1e-4,
            beta_end: 0.02,
            schedule: BetaSchedule::Linear,
            prediction: PredictionTarget::Eps,
            noise_skip: false,
            detail_skip: 0.0,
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
    /// Train on timesteps 0..=this only (`None`: every timestep, as in files written before it):
    /// a low-noise expert, which the sampler hands the last steps to (`--expert`), so that a
    /// network of its own may learn the frame-level detail a model of every noise level leaves
    /// out (eDiff-I's expert denoisers; the one tried learned nothing, docs/training.md).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_timestep: Option<usize>,
}

impl OptimConfig {
    /// How many timesteps training draws from, uniformly from 0, under a process of `steps`.
    pub fn timestep_range(&self, steps: usize) -> usize {
        self.max_timestep.map_or(steps, |m| (m + 1).min(steps))
    }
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

pub(crate) fn default_min_snr_gamma() -> f64 {
    5.0
}
