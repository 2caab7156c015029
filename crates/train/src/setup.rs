//! The model config of a run, from a preset or a TOML file, the dataset's sizes, the baseline,
//! the ablations, the batch size and the learning rates' decay, checked against the dataset.

use crate::error::{Result, RunError};
use stylemotion_data::PreparedDataset;
use stylemotion_model::{LrDecay, ModelConfig};

use crate::options::{Ablation, RunOptions};

/// Builds the config the options ask for on dataset `ds`.
pub fn build_config(opts: &RunOptions, ds: &PreparedDataset) -> Result<ModelConfig> {
    let (n_rot, n_contents, n_styles) = (ds.frame_layout.rotations, ds.contents.len(), ds.styles.len());
    let mut config = match (&opts.config_file, &opts.preset) {
        (Some(_), Some(_)) => return Err(RunError::ConfigAndPreset),
        (Some(path), None) => {
            let text = std::fs::read_to_string(path).map_err(RunError::io(format!("reading {}", path.display())))?;
            let c = ModelConfig::from_toml(&text).map_err(RunError::model(format!("config {}", path.display())))?;
            let ours = (c.network.n_rot, c.network.n_contents, c.network.n_styles);
            if ours != (n_rot, n_contents, n_styles) {
                return Err(RunError::Mismatch(format!(
                    "config {} is for {} rotation channels, {} contents and {} styles; the dataset has {n_rot}, \
                     {n_contents} and {n_styles}",
                    path.display(),
                    ours.0,
                    ours.1,
                    ours.2
                )));
            }
            c
        }
        (None, preset) => ModelConfig::preset(preset.as_deref().unwrap_or("cpu"), n_rot, n_contents, n_styles)?,
    };
    if let Some(v) = opts.baseline {
        config = config.with_variant(v);
    }
    for a in &opts.ablate {
        let terms = &mut config.training.terms;
        match a {
            Ablation::Foot => terms.foot = false,
            Ablation::Root => terms.root = false,
            Ablation::Physical => terms.physical = false,
            Ablation::Disc => terms.disc = false,
            Ablation::Geometric => terms.geometric = false,
        }
    }
    if let Some(form) = opts.physical_form {
        config.training.physical_form = form;
    }
    if let Some(target) = opts.prediction {
        config = config.with_prediction(target);
    }
    if let Some(schedule) = opts.schedule {
        config.network.diffusion.schedule = schedule;
    }
    if let Some(weighting) = opts.denoise_weighting {
        config.training.train.denoise_weighting = weighting;
    }
    if let Some(p) = opts.style_balance {
        config.training.train.style_balance = p;
    }
    if let Some(p) = opts.content_balance {
        config.training.train.content_balance = p;
    }
    if let Some(on) = opts.alpha_bar_weighting {
        config.training.train.alpha_bar_weighting = on;
    }
    if let Some(b) = opts.batch {
        if b == 0 {
            return Err(RunError::EmptyBatch);
        }
        config.training.train.batch_size = b;
    }
    if let Some(n) = opts.lr_decay {
        if n == 0 || n > opts.steps {
            return Err(RunError::LrDecay { decay: n, steps: opts.steps });
        }
        config.training.train.lr_decay = Some(LrDecay { from: opts.steps - n, to: opts.steps });
    }
    config.validate()?;
    check_fits(&config, ds)?;
    Ok(config)
}

/// Refuses a config whose sizes do not match the dataset, or a dataset with nothing to train on.
pub fn check_fits(config: &ModelConfig, ds: &PreparedDataset) -> Result<()> {
    if config.network.window != ds.settings.window {
        return Err(RunError::Mismatch(format!(
            "the model's window is {} frames, the dataset's windows are {}",
            config.network.window, ds.settings.window
        )));
    }
    let sizes = (ds.frame_layout.rotations, ds.contents.len(), ds.styles.len());
    if (config.network.n_rot, config.network.n_contents, config.network.n_styles) != sizes {
        return Err(RunError::Mismatch(format!(
            "the model has {} rotation channels, {} contents and {} styles; the dataset has {}, {} and {}",
            config.network.n_rot, config.network.n_contents, config.network.n_styles, sizes.0, sizes.1, sizes.2
        )));
    }
    if ds.train_windows().is_empty() {
        return Err(RunError::Mismatch(format!("the dataset at {} has no training windows", ds.source.display())));
    }
    Ok(())
}
