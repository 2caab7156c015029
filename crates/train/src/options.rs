//! What a training run is asked to do: the command line's flags, as plain data.

use std::path::PathBuf;

use anyhow::{bail, Result};
use stylemotion_data::PrepareSettings;
use stylemotion_model::{BetaSchedule, DenoiseWeighting, PhysicalForm, PredictionTarget, Variant};

/// A loss term (or group) that `--ablate` switches off (paper Table 3).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Ablation {
    Foot,
    Root,
    Physical,
    Disc,
    /// The geometric terms through forward kinematics (not a term of the paper).
    Geometric,
}

impl Ablation {
    /// Parses a comma-separated list such as `foot,disc`.
    pub fn parse_list(text: &str) -> Result<Vec<Ablation>> {
        text.split(',')
            .map(str::trim)
            .filter(|s| !s.is_empty())
            .map(|s| match s {
                "foot" => Ok(Ablation::Foot),
                "root" => Ok(Ablation::Root),
                "physical" => Ok(Ablation::Physical),
                "disc" => Ok(Ablation::Disc),
                "geometric" => Ok(Ablation::Geometric),
                other => bail!("unknown ablation `{other}` (expected foot, root, physical, disc or geometric)"),
            })
            .collect()
    }
}

/// Parses `--physical-form`: `literal` (the paper's eqs. 9–10 as written) or `matched`.
pub fn parse_physical_form(text: &str) -> Result<PhysicalForm> {
    match text.trim() {
        "literal" => Ok(PhysicalForm::Literal),
        "matched" => Ok(PhysicalForm::Matched),
        other => bail!("unknown physical-loss form `{other}` (expected literal or matched)"),
    }
}

/// Parses a closed choice by its config name (`x0`, `cosine`, `min-snr`, …), listing the names
/// in the error.
pub fn parse_choice<T: serde::de::DeserializeOwned>(what: &str, text: &str, names: &[&str]) -> Result<T> {
    serde_json::from_value(serde_json::Value::String(text.to_string()))
        .map_err(|_| anyhow::anyhow!("unknown {what} `{text}` (expected {})", names.join(", ")))
}

/// Parses `--baseline`: `ddpm` or `findlay` (paper Table 2).
pub fn parse_baseline(text: &str) -> Result<Variant> {
    match text {
        "ddpm" => Ok(Variant::Ddpm),
        "findlay" => Ok(Variant::Findlay),
        other => bail!("unknown baseline `{other}` (expected ddpm or findlay)"),
    }
}

/// Every setting of `stylemotion train`. The `Option` fields shape the model config; on
/// `--resume` any that are given must agree with the checkpoint's config.
#[derive(Clone, Debug)]
pub struct TrainOptions {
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
    /// Overrides the config's batch size.
    pub batch: Option<usize>,
    /// A new run starts from this model file's averaged weights (same network required).
    pub init_from: Option<PathBuf>,
    /// Total steps of the run (a resumed run continues up to it).
    pub steps: u64,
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

impl TrainOptions {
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
            || self.batch.is_some()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_ablations_and_baselines_with_clear_errors() {
        assert_eq!(Ablation::parse_list("foot, disc").unwrap(), vec![Ablation::Foot, Ablation::Disc]);
        assert!(Ablation::parse_list("").unwrap().is_empty());
        let e = Ablation::parse_list("foot,feet").unwrap_err().to_string();
        assert!(e.contains("`feet`") && e.contains("physical"), "{e}");
        assert_eq!(parse_baseline("findlay").unwrap(), Variant::Findlay);
        assert_eq!(parse_physical_form("matched").unwrap(), PhysicalForm::Matched);
        assert!(parse_physical_form("both").unwrap_err().to_string().contains("literal or matched"));
        assert!(parse_baseline("gan").unwrap_err().to_string().contains("ddpm or findlay"));
        let v: PredictionTarget = parse_choice("prediction target", "v", &["eps", "x0", "v"]).unwrap();
        assert_eq!(v, PredictionTarget::V);
        let w: DenoiseWeighting = parse_choice("weighting", "min-snr", &["uniform"]).unwrap();
        assert_eq!(w, DenoiseWeighting::MinSnr);
        let e = parse_choice::<BetaSchedule>("schedule", "sigmoid", &["linear", "cosine"]).unwrap_err();
        assert_eq!(e.to_string(), "unknown schedule `sigmoid` (expected linear, cosine)");
    }
}
