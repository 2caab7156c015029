//! What a training run is asked to do, as plain data (the command line fills it from its flags).

use std::path::PathBuf;

use stylemotion_data::PrepareSettings;
use stylemotion_model::{BetaSchedule, DenoiseWeighting, PhysicalForm, PredictionTarget, Variant};

/// A loss term (or group) that a run switches off (paper Table 3).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Ablation {
    Foot,
    Root,
    Physical,
    Disc,
    /// The geometric terms through forward kinematics (not a term of the paper).
    Geometric,
}

/// Every setting of `stylemotion train`. The `Option` fields shape the model config; on
/// `--resume` any that are given must agree with the checkpoint's config.
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// The dataset folder.
    pub data: PathBuf,
    /// Where prepared datasets are cached.
    pub cache_dir: PathBuf,
    pub prepare: PrepareSettings,
    /// `tiny`, `cpu` or `paper`; `cpu` when neither this nor `config_file` is given.
    pub preset: Option<String>,
    /// A TOML model config (see `ModelConfig::to_toml`), instead of a preset.
    pub config_file: Option<PathBuf>,
    pub ablate: Vec<Ablation>,
    pub baseline: Option<Variant>,
    /// Overrides the config's form of the velocity and acceleration terms.
    pub physical_form: Option<PhysicalForm>,
    /// Overrides the config's ᾱ_t weighting of the adversarial and physical terms.
    pub alpha_bar_weighting: Option<bool>,
    /// Overrides the prediction target (with its companions, `ModelConfig::with_prediction`).
    pub prediction: Option<PredictionTarget>,
    /// Overrides the β schedule.
    pub schedule: Option<BetaSchedule>,
    /// Overrides the denoising term's weighting (after `prediction`).
    pub denoise_weighting: Option<DenoiseWeighting>,
    /// Overrides the config's style balance of the batches (`OptimConfig::style_balance`).
    pub style_balance: Option<f64>,
    /// Overrides the config's content balance of the batches (`OptimConfig::content_balance`).
    pub content_balance: Option<f64>,
    /// Overrides the config's batch size.
    pub batch: Option<usize>,
    /// A new run starts from this model file's averaged weights (same network required).
    pub init_from: Option<PathBuf>,
    /// Total steps of the run (a resumed run continues up to it).
    pub steps: u64,
    /// The learning rates fall linearly to zero over the run's last this many steps (`LrDecay`);
    /// `None` keeps the config's schedule.
    pub lr_decay: Option<u64>,
    /// The run folder.
    pub out: PathBuf,
    pub resume: bool,
    /// The run's seed; 0 when not given (a resumed run keeps its checkpoint's).
    pub seed: Option<u64>,
    /// `flex`, `wgpu` or `cuda`.
    pub device: String,
    pub checkpoint_every: u64,
    /// Shards of each batch trained in parallel (`Trainer::shards`); 1 trains the whole batch
    /// at once. The losses are the same up to float rounding.
    pub shards: usize,
    /// Show the progress bar (hidden anyway when stderr is not a terminal).
    pub progress: bool,
}

impl RunOptions {
    /// The same run, continued from its checkpoint.
    pub fn with_resume(mut self) -> Self {
        self.resume = true;
        self
    }

    /// Whether any flag that shapes the model config was given.
    pub fn shapes_config(&self) -> bool {
        self.preset.is_some()
            || self.config_file.is_some()
            || !self.ablate.is_empty()
            || self.baseline.is_some()
            || self.physical_form.is_some()
            || self.alpha_bar_weighting.is_some()
            || self.prediction.is_some()
            || self.schedule.is_some()
            || self.denoise_weighting.is_some()
            || self.style_balance.is_some()
            || self.content_balance.is_some()
            || self.batch.is_some()
            || self.lr_decay.is_some()
    }
}
